//! End-to-end tests of the `touchless` binary: synth → info, foreign-written sequences,
//! and bad input that must fail with a message naming the problem.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn touchless(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchless")).args(args).output().expect("run touchless")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn synth_list_prints_every_builtin_name_first() {
    let o = touchless(&["synth", "--list"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    let names: Vec<&str> = out.lines().filter_map(|l| l.split_whitespace().next()).collect();
    for n in ["swipe", "zoom", "push", "select", "grasp", "window", "rotate", "letters", "counting", "two-users", "fast", "edge", "idle"] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let families: Vec<&str> = out.lines().filter(|l| l.contains(" family: ")).filter_map(|l| l.split_whitespace().next()).collect();
    for n in ["arm-bottom", "arm-side", "arm-top", "seated", "no-torso", "second-person", "clutter", "children", "letters"] {
        assert!(families.contains(&n), "family {n} missing from {families:?}");
    }
}

#[test]
fn synth_renders_a_family_mirrored_and_refuses_an_unknown_one() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("f");
    let o = touchless(&[
        "synth",
        "--family",
        "clutter",
        "--seed",
        "5",
        "--sensor",
        "kinect",
        "--mirror",
        "--frames",
        "3",
        "--out",
        out.to_str().expect("utf8"),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("depth/000002.png").exists() && out.join("labels/000002.png").exists());
    let o = touchless(&["synth", "--family", "garden", "--out", dir.path().join("g").to_str().expect("utf8")]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("garden") && t.contains("not a scene family"), "{t}");
}

#[test]
fn synth_then_info_round_trip_for_each_sensor() {
    let dir = tempfile::tempdir().expect("tmp");
    for sensor in ["tof", "kinect", "clean"] {
        let out = dir.path().join(sensor);
        let o = touchless(&[
            "synth",
            "--script",
            "zoom",
            "--out",
            out.to_str().expect("utf8"),
            "--sensor",
            sensor,
            "--seed",
            "5",
            "--frames",
            "12",
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let o = touchless(&["info", out.to_str().expect("utf8"), "--json"]);
        assert!(o.status.success(), "{}", text(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        assert_eq!(v["frames"], 12);
        assert_eq!(v["format"], "touchless-seq/1");
        assert_eq!(v["max_hands"], 2);
        assert_eq!(v["gestures"], 4);
        assert_eq!(v["labels"], 12);
        let w = if sensor == "kinect" { 640 } else { 320 };
        assert_eq!(v["width"], w);
    }
    // Refuses to overwrite without --force.
    let out = dir.path().join("tof");
    let o = touchless(&["synth", "--script", "zoom", "--out", out.to_str().expect("utf8"), "--frames", "3"]);
    assert!(!o.status.success() && text(&o).contains("--force"), "{}", text(&o));
}

/// Write `text` as a script file and render it with `touchless synth` into a temporary
/// folder: the folder (kept alive by the handle), the run's output, the sequence's path.
fn synth_script(text: &str) -> (tempfile::TempDir, Output, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("tmp");
    let script = dir.path().join("s.toml");
    fs::write(&script, text).expect("write");
    let out = dir.path().join("seq");
    let o = touchless(&["synth", "--script", script.to_str().expect("utf8"), "--out", out.to_str().expect("utf8")]);
    (dir, o, out)
}

#[test]
fn a_script_file_renders() {
    let (_dir, o, out) = synth_script(
        r#"name = "file"
duration_ms = 500
[[hands]]
id = 9
side = "left"
keys = [ { t_ms = 0, pos = [0, 0, 0], shape = "W" }, { t_ms = 500, pos = [50, 0, -50], shape = "W" } ]
"#,
    );
    assert!(o.status.success(), "{}", text(&o));
    let truth = fs::read_to_string(out.join("truth.jsonl")).expect("truth");
    let first: serde_json::Value = serde_json::from_str(truth.lines().next().expect("line")).expect("json");
    assert_eq!(first["hands"][0]["id"], 9);
    assert_eq!(first["hands"][0]["letter"], "W");
    assert_eq!(first["hands"][0]["side"], "left");
    assert!(!out.join("gestures.json").exists(), "a script without gestures claims none");
    assert!(!text(&o).contains("pass through"), "one hand clashes with nothing: {}", text(&o));
}

/// Two hands a script pushes into each other still render, but the warning names them: no
/// camera could see the scene, and its tips would be scored against it.
#[test]
fn a_script_whose_hands_pass_through_each_other_is_flagged() {
    let (_dir, o, _) = synth_script(
        r#"name = "clash"
duration_ms = 300
[[hands]]
id = 4
side = "right"
keys = [ { t_ms = 0, pos = [-40, 0, 0], shape = "open" }, { t_ms = 300, pos = [-40, 0, 0], shape = "open" } ]
[[hands]]
id = 7
side = "left"
keys = [ { t_ms = 0, pos = [40, 0, 0], shape = "open" }, { t_ms = 300, pos = [40, 0, 0], shape = "open" } ]
"#,
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("hands 4 and 7 pass through each other in 9 frames"), "{}", text(&o));
}

/// A sequence written by another tool: compact JSON with extra fields, 8-bit labels,
/// depth units of 0.125 mm and truth with unknown joints.
#[test]
fn a_foreign_sequence_passes_info() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    fs::create_dir_all(d.join("depth")).expect("mkdir");
    fs::write(d.join("sequence.json"), r#"{"format":"touchless-seq/1","width":4,"height":3,"intrinsics":{"fx":3.0,"fy":3.0,"cx":2.0,"cy":1.5},"depth_scale_mm":0.125,"fps":15,"frames":2,"sensor":"other","extra":{"x":1}}"#).expect("meta");
    for i in 0..2 {
        let depth: Vec<u16> = (0..12).map(|k| 4000 + 8 * k as u16 + i).collect();
        write_png16(&d.join(format!("depth/{i:06}.png")), 4, 3, &depth);
    }
    let mut joints = vec![serde_json::Value::Null; 21];
    joints[8] = serde_json::json!([1.0, 2.0, 500.0]);
    let lines: Vec<String> = (0..2)
        .map(|i| serde_json::json!({"frame": i, "t_ms": 70.0 * i as f64, "hands": [{"id": 0, "side": null, "joints": joints, "extended": [false, true, false, false, false], "visible_tips": [true, true, true, true, true], "letter": null, "note": "x"}]}).to_string())
        .collect();
    fs::write(d.join("truth.jsonl"), lines.join("\n") + "\n").expect("truth");
    let o = touchless(&["info", d.to_str().expect("utf8")]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("500-511 mm") && t.contains("2 scored fingertips") && t.contains("15 fps"), "{t}");
}

fn write_png16(path: &Path, w: u32, h: u32, data: &[u16]) {
    let f = fs::File::create(path).expect("create");
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    let mut wr = enc.write_header().expect("header");
    let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_be_bytes()).collect();
    wr.write_image_data(&bytes).expect("data");
}

#[test]
fn bad_sequences_fail_with_a_named_problem_and_no_panic() {
    let dir = tempfile::tempdir().expect("tmp");
    let seq = dir.path().join("s");
    let o = touchless(&["synth", "--script", "swipe", "--out", seq.to_str().expect("utf8"), "--frames", "4"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = seq.to_str().expect("utf8");

    let corrupt = |f: &dyn Fn(&Path)| {
        let copy = dir.path().join("copy");
        let _ = fs::remove_dir_all(&copy);
        copy_dir(&seq, &copy);
        f(&copy);
        let o = touchless(&["info", copy.to_str().expect("utf8")]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(!text(&o).contains("panicked"), "{}", text(&o));
        text(&o)
    };
    let t = corrupt(&|c| {
        let p = c.join("depth/000002.png");
        let b = fs::read(&p).expect("read");
        fs::write(&p, &b[..b.len() / 3]).expect("truncate");
    });
    assert!(t.contains("000002.png"), "truncated: {t}");
    let t = corrupt(&|c| fs::remove_file(c.join("depth/000003.png")).expect("rm"));
    assert!(t.contains("000003.png") && t.contains("missing frame 3"), "missing: {t}");
    let t = corrupt(&|c| write_png16(&c.join("depth/000001.png"), 10, 10, &[0; 100]));
    assert!(t.contains("000001.png") && t.contains("10x10"), "size: {t}");
    let t = corrupt(&|c| {
        let m = fs::read_to_string(c.join("sequence.json")).expect("meta").replace("touchless-seq/1", "touchless-seq/2");
        fs::write(c.join("sequence.json"), m).expect("meta");
    });
    assert!(t.contains("sequence.json") && t.contains("touchless-seq/2"), "version: {t}");
    let t = corrupt(&|c| {
        let lines: Vec<String> = fs::read_to_string(c.join("truth.jsonl")).expect("truth").lines().map(String::from).collect();
        let swapped = [lines[0].clone(), lines[1].replace("\"t_ms\":33.33", "\"t_ms\":-1.0"), lines[2].clone(), lines[3].clone()];
        fs::write(c.join("truth.jsonl"), swapped.join("\n")).expect("truth");
    });
    assert!(t.contains("truth.jsonl") && t.contains("not after"), "time: {t}");
    let o = touchless(&["info", &format!("{s}-nope")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("nope"), "{}", text(&o));
}

#[test]
fn an_8_bit_depth_frame_is_refused_like_any_other_kind() {
    let dir = tempfile::tempdir().expect("tmp");
    let seq = dir.path().join("s");
    let o = touchless(&["synth", "--script", "swipe", "--out", seq.to_str().expect("utf8"), "--frames", "2", "--no-labels"]);
    assert!(o.status.success(), "{}", text(&o));
    let (w, h) = (320u32, 240u32);
    let f = fs::File::create(seq.join("depth/000001.png")).expect("create");
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().expect("header").write_image_data(&vec![100u8; (w * h) as usize]).expect("data");
    for cmd in [vec!["info"], vec!["track", "--out", "-"]] {
        let mut args = vec![cmd[0], seq.to_str().expect("utf8")];
        args.extend_from_slice(&cmd[1..]);
        let o = touchless(&args);
        assert_eq!(o.status.code(), Some(1), "{cmd:?}: {}", text(&o));
        assert!(text(&o).contains("000001.png") && text(&o).contains("16-bit"), "{cmd:?}: {}", text(&o));
    }
}

#[test]
fn a_missing_path_names_its_error_once() {
    for cmd in [vec!["info", "/nonexistent/seq"], vec!["track", "/nonexistent/seq", "--out", "-"]] {
        let o = touchless(&cmd);
        assert_eq!(o.status.code(), Some(1), "{cmd:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.matches("os error 2").count(), 1, "{cmd:?}: {err}");
        assert_eq!(err.matches("/nonexistent/seq").count(), 1, "{cmd:?}: {err}");
    }
}

#[test]
fn one_configuration_file_serves_every_command_and_a_bad_one_is_one_line() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = dir.path().join("c.toml");
    fs::write(&cfg, "[server]\nhttp = \"127.0.0.1:7001\"\n\n[fingertips.arms]\nsecond_arm_mm = 52.0\n").expect("cfg");
    let o = touchless(&["config", "--config", cfg.to_str().expect("utf8")]);
    assert!(o.status.success(), "a [server] table is not refused: {}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("second_arm_mm = 52.0"), "{}", text(&o));
    fs::write(&cfg, "[track]\ntip_gate_mm = 40.0\n\n[fingertips]\nfist_factr = 2.0\n").expect("cfg");
    let o = touchless(&["config", "--config", cfg.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("c.toml: line 5") && err.contains("fist_factr"), "{err}");
    fs::write(&cfg, "[fingertips.palm]\nreach_mm = -1.0\n").expect("cfg");
    let o = touchless(&["config", "--config", cfg.to_str().expect("utf8")]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("fingertips.palm.reach_mm = -1"), "{}", text(&o));
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).expect("mkdir");
    for e in fs::read_dir(from).expect("read_dir") {
        let e = e.expect("entry");
        let dst = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            fs::copy(e.path(), dst).expect("copy");
        }
    }
}

#[test]
fn track_writes_one_spec_line_per_frame_and_stops_at_a_corrupt_frame() {
    let dir = tempfile::tempdir().expect("tmp");
    let seq = dir.path().join("s");
    let o = touchless(&["synth", "--script", "swipe", "--out", seq.to_str().expect("utf8"), "--frames", "30", "--seed", "3"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("t.jsonl");
    let o = touchless(&["track", seq.to_str().expect("utf8"), "--out", out.to_str().expect("utf8")]);
    assert!(o.status.success(), "{}", text(&o));
    let lines: Vec<serde_json::Value> =
        fs::read_to_string(&out).expect("out").lines().map(|l| serde_json::from_str(l).expect("json line")).collect();
    assert_eq!(lines.len(), 30);
    let mut tips = 0;
    for (i, l) in lines.iter().enumerate() {
        assert_eq!(l["frame"], i);
        assert!(l["t_ms"].as_f64().is_some() && l["events"].is_array());
        for h in l["hands"].as_array().expect("hands") {
            assert!(h["palm"].as_array().is_some_and(|p| p.len() == 3));
            assert!(h.get("side").is_some() && h.get("joints").is_some() && h.get("letter").is_some());
            for t in h["tips"].as_array().expect("tips") {
                assert!(
                    t["id"].as_u64().is_some()
                        && t["pos"].as_array().is_some_and(|p| p.len() == 3)
                        && t["px"].as_array().is_some_and(|p| p.len() == 2)
                );
                tips += 1;
            }
        }
    }
    assert!(tips > 90, "an open hand shows five tips a frame; the tracker reported {tips} in 30 frames");
    // Corrupt frame 20: frames 0..20 are written, the error names the frame and the file.
    let p = seq.join("depth/000020.png");
    fs::write(&p, b"not a png").expect("corrupt");
    let o = touchless(&["track", seq.to_str().expect("utf8"), "--out", out.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(1));
    let t = text(&o);
    assert!(t.contains("frame 20") && t.contains("000020.png"), "{t}");
    assert_eq!(fs::read_to_string(&out).expect("out").lines().count(), 20);
}

#[test]
fn eval_reports_scores_timings_and_plots() {
    let dir = tempfile::tempdir().expect("tmp");
    let seq = dir.path().join("s");
    let o = touchless(&["synth", "--script", "swipe", "--out", seq.to_str().expect("utf8"), "--frames", "40", "--seed", "8"]);
    assert!(o.status.success(), "{}", text(&o));
    let rep = dir.path().join("rep");
    let o = touchless(&["eval", seq.to_str().expect("utf8"), "--json", "--out", rep.to_str().expect("utf8")]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let f = &v["fingertips"];
    assert!(f["truth_tips"].as_u64().expect("truth") > 100);
    let (r, p) = (f["recall"].as_f64().expect("recall"), f["precision"].as_f64().expect("precision"));
    assert!((0.0..=1.0).contains(&r) && (0.0..=1.0).contains(&p));
    assert!(v["timing"]["per_hand"]["median_ms"].as_f64().is_some());
    for file in ["report.json", "error_histogram.png", "recall_vs_threshold.png"] {
        let b = fs::read(rep.join(file)).expect(file);
        assert!(b.len() > 100, "{file}");
    }
    // A bad configuration key is refused with its name.
    let cfg = dir.path().join("c.toml");
    fs::write(&cfg, "[fingertips]\nfist_factr = 2.0\n").expect("cfg");
    let o = touchless(&["eval", seq.to_str().expect("utf8"), "--no-files", "--config", cfg.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("fist_factr"), "{}", text(&o));
}

#[test]
fn eval_pools_several_sequences() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut seqs = Vec::new();
    for (i, s) in ["swipe", "counting"].iter().enumerate() {
        let p = dir.path().join(s);
        let o = touchless(&["synth", "--script", s, "--out", p.to_str().expect("utf8"), "--frames", "15", "--seed", &(20 + i).to_string()]);
        assert!(o.status.success(), "{}", text(&o));
        seqs.push(p.to_str().expect("utf8").to_string());
    }
    let o = touchless(&["eval", &seqs[0], &seqs[1], "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let rows = v["sequences"].as_array().expect("rows");
    let sum: u64 = rows.iter().map(|r| r["fingertips"]["truth_tips"].as_u64().expect("n")).sum();
    assert_eq!(v["pooled_fingertips"]["truth_tips"].as_u64(), Some(sum), "pooled counts are the sums");
    // A reader that has gone before the report (`touchless eval ... | head -0`) ends the
    // command quietly: no panic on the closed pipe.
    let mut child = Command::new(env!("CARGO_BIN_EXE_touchless"))
        .args(["eval", &seqs[0], &seqs[1], "--no-files"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run touchless");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    assert!(o.status.success(), "{:?}: {}", o.status, String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn record_writes_a_readable_sequence_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("rec");
    let o = touchless(&["record", "--source", "synth:counting", "--out", out.to_str().expect("utf8"), "--frames", "12"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = touchless(&["info", out.to_str().expect("utf8"), "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["frames"], 12, "{v}");
    // A second recording into the same folder is refused and the first stays readable.
    let o = touchless(&["record", "--source", "synth:counting", "--out", out.to_str().expect("utf8"), "--frames", "3"]);
    assert!(!o.status.success());
    assert!(touchless(&["info", out.to_str().expect("utf8")]).status.success());
    // An unknown source names itself.
    let o = touchless(&["record", "--source", "webcam:0", "--out", dir.path().join("x").to_str().expect("utf8")]);
    assert!(!o.status.success() && text(&o).contains("webcam:0"), "{}", text(&o));
}

const OPENNI2: &str = "/usr/lib/x86_64-linux-gnu/libOpenNI2.so.0";

/// On a machine without OpenNI2, the source says which library is missing.
#[test]
#[cfg_attr(touchless_openni2, ignore = "for a machine without libopenni2-0, which is installed here")]
fn openni2_without_its_library_names_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let o = touchless(&["record", "--source", "openni2", "--out", dir.path().join("r").to_str().expect("utf8"), "--frames", "2"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("cannot load libOpenNI2") && !text(&o).contains("panicked"), "{}", text(&o));
}

#[test]
#[cfg_attr(not(touchless_openni2), ignore = "needs libopenni2-0 (apt-get install libopenni2-0)")]
fn openni2_without_a_device_says_so_and_exits_cleanly() {
    assert!(std::path::Path::new(OPENNI2).exists(), "libopenni2-0 is missing: apt-get install libopenni2-0");
    let dir = tempfile::tempdir().expect("tmp");
    let o = touchless(&["record", "--source", "openni2", "--out", dir.path().join("r").to_str().expect("utf8"), "--frames", "2"]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(!t.contains("panicked"), "{t}");
    assert!(t.contains("no OpenNI2 device found"), "{t}");
    // Told to require its cameras, the server refuses to start on it and names the source.
    let o = touchless(&["serve", "--source", "openni2", "--http", "127.0.0.1:0", "--no-tuio", "--require-cameras"]);
    assert!(!o.status.success() && text(&o).contains("openni2"), "{}", text(&o));
}

/// `serve --insecure` beyond loopback logs a warning at start, and the startup line gives the
/// demo page's address first thing.
#[test]
fn serve_insecure_warns_and_names_the_demo_page() {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_touchless"))
        .args(["serve", "--http", "0.0.0.0:0", "--insecure", "--no-tuio", "--no-leap", "--source", "synth:idle"])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("run touchless serve");
    let stderr = child.stderr.take().expect("stderr");
    let mut lines = Vec::new();
    for line in std::io::BufReader::new(stderr).lines() {
        let line = line.expect("utf-8");
        let done = line.contains("serving on");
        lines.push(line);
        if done || lines.len() > 50 {
            break;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    let all = lines.join("\n");
    assert!(lines.iter().any(|l| l.contains("WARN") && l.contains("--insecure") && l.contains("no token")), "{all}");
    let serving = lines.last().expect("a line");
    assert!(serving.starts_with("touchless: serving on http://0.0.0.0:") && serving.contains("demo page"), "{all}");
}

/// `eval --tracks` scores another tracker's output as it scores touchless: the truth's own
/// tips score 100%, half of them 50% recall, and a file whose frames are out of order is
/// refused with the line named.
#[test]
fn eval_scores_another_trackers_output() {
    let dir = tempfile::tempdir().expect("tmp");
    let seq = dir.path().join("fam");
    let o = touchless(&["synth", "--family", "arm-side", "--seed", "3", "--frames", "20", "--out", seq.to_str().expect("utf8")]);
    assert!(o.status.success(), "{}", text(&o));
    let truth = std::fs::read_to_string(seq.join("truth.jsonl")).expect("truth");
    let tracks = dir.path().join("tracks");
    std::fs::create_dir_all(&tracks).expect("mkdir");
    // The scored truth tips (extended and visible), as a tracker's output; `keep` picks which.
    let write = |keep: &dyn Fn(usize) -> bool, swap: bool| {
        let mut lines: Vec<String> = truth
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).expect("truth JSON");
                let mut n = 0;
                let mut tips = Vec::new();
                for h in v["hands"].as_array().expect("hands") {
                    for f in 0..5 {
                        if h["extended"][f] == true && h["visible_tips"][f] == true {
                            if keep(n) {
                                tips.push(serde_json::json!({"id": n, "finger": null, "pos": h["joints"][4 + 4 * f], "px": [0, 0]}));
                            }
                            n += 1;
                        }
                    }
                }
                let hands = serde_json::json!([{"id": 0, "side": null, "palm": [0, 0, 500], "tips": tips, "joints": null, "letter": null}]);
                serde_json::json!({"frame": v["frame"], "t_ms": v["t_ms"], "hands": hands, "events": []}).to_string()
            })
            .collect();
        if swap {
            lines.swap(0, 1);
        }
        std::fs::write(tracks.join("fam.jsonl"), lines.join("\n") + "\n").expect("write");
    };
    let eval = || touchless(&["eval", "--no-files", "--tracks", tracks.to_str().expect("utf8"), seq.to_str().expect("utf8")]);
    write(&|_| true, false);
    let t = text(&eval());
    assert!(t.contains("recall 100.0% precision 100.0%"), "{t}");
    write(&|n| n % 2 == 0, false);
    let o = eval();
    let t = text(&o);
    let recall: f64 = t.split("recall ").nth(1).and_then(|s| s.split('%').next()).and_then(|s| s.parse().ok()).expect("a recall");
    assert!(recall > 40.0 && recall < 70.0 && t.contains("precision 100.0%"), "{t}");
    write(&|_| true, true);
    let o = eval();
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("fam.jsonl line 1") && t.contains("frame 1 where 0 was due"), "{t}");
}
