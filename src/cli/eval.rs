//! `touchless eval SEQ`: track a sequence, score it against its truth as the spec says,
//! time every stage, and write the report and plots.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use touchless::depth::{self, DepthFrame, GestureLabel};
use touchless::engine::Stage;
use touchless::eval::gestures::{self as gscore, GestureReport, Onset};
use touchless::eval::parts::{LetterReport, LetterScorer, PartReport, PartScorer};
use touchless::eval::{plot, time_stat, TimeStat, TipReport, TipScorer};
use touchless::forest::PARTS;
use touchless::hand::{part, LETTERS};

use super::track::ConfigArg;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The sequence(s) (any supported format) with ground truth. With several, each is
    /// reported on one line and the fingertip scores are pooled over all of them.
    #[arg(required = true)]
    pub seqs: Vec<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Folder for report.json and the plots [default: touchless-eval/<sequence name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write no files, only print.
    #[arg(long)]
    pub no_files: bool,
    /// Score another tracker's output instead of running touchless: `DIR/<name>.jsonl`, in
    /// `touchless-track/1`, for each sequence folder `<name>` (fingertips and gestures only).
    #[arg(long, value_name = "DIR")]
    pub tracks: Option<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArg,
}

#[derive(Debug, Serialize)]
pub struct Report {
    pub sequence: String,
    pub format: &'static str,
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    pub fingertips: Option<TipReport>,
    /// Present when the sequence has `gestures.json`.
    pub gestures: Option<GestureReport>,
    /// The forest's labels on the pixels it labelled, when the sequence has label images.
    pub parts: Option<PartReport>,
    /// Letter accuracy, when the sequence's truth has letters.
    pub letters: Option<LetterReport>,
    pub timing: Timing,
    pub filter_resets: u64,
}

#[derive(Debug, Serialize)]
pub struct Timing {
    /// Whole pipeline, depth frame to tracked tips, per frame.
    pub frame: Option<TimeStat>,
    /// Whole pipeline per frame divided by the hands in it (frames with hands).
    pub per_hand: Option<TimeStat>,
    /// Each engine stage, by its name (`engine::Stage`).
    #[serde(flatten)]
    pub stages: BTreeMap<&'static str, Option<TimeStat>>,
    /// The gesture layer (tracked hands to events and touches).
    pub gestures: Option<TimeStat>,
    pub mean_hands: f64,
}

/// What pooling needs besides the report.
pub struct Raw {
    pub tips: TipScorer,
    pub labels: Option<Vec<GestureLabel>>,
    pub onsets: Vec<Onset>,
    pub duration_ms: f64,
    pub parts: PartScorer,
    pub letters: LetterScorer,
}

/// Score `seq`: with `tracks`, the output file there; else touchless tracking it.
fn score(seq: &str, a: &EvalArgs) -> anyhow::Result<(Report, Raw)> {
    match &a.tracks {
        Some(dir) => score_tracks(seq, dir),
        None => evaluate(seq, &a.config),
    }
}

/// Another tracker's `touchless-track/1` output for `seq`, read from `dir/<name>.jsonl` and
/// scored as `evaluate` scores touchless (no timings).
fn score_tracks(seq: &str, dir: &std::path::Path) -> anyhow::Result<(Report, Raw)> {
    let reader = depth::open(seq).context("cannot open the sequence")?;
    let name = std::path::Path::new(seq.rsplit(':').next().unwrap_or(seq))
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let path = dir.join(format!("{name}.jsonl"));
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    anyhow::ensure!(lines.len() == reader.len(), "{}: {} lines for {} frames", path.display(), lines.len(), reader.len());
    let (mut scorer, mut onsets, mut tips) = (TipScorer::default(), Vec::new(), Vec::new());
    for (i, line) in lines.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).with_context(|| format!("{} line {}: not JSON", path.display(), i + 1))?;
        anyhow::ensure!(v["frame"].as_u64() == Some(i as u64), "{} line {}: frame {} where {i} was due", path.display(), i + 1, v["frame"]);
        let t_ms = v["t_ms"].as_f64().unwrap_or_else(|| reader.time_ms(i));
        onsets.extend(v["events"].as_array().into_iter().flatten().filter_map(|e| Onset::from_json(e, t_ms)));
        if let Some(truth) = reader.truth(i) {
            tips.clear();
            for h in v["hands"].as_array().into_iter().flatten() {
                for t in h["tips"].as_array().into_iter().flatten() {
                    let p = &t["pos"];
                    if let (Some(x), Some(y), Some(z)) = (p[0].as_f64(), p[1].as_f64(), p[2].as_f64()) {
                        tips.push([x, y, z]);
                    }
                }
            }
            scorer.add(truth, &tips);
        }
    }
    let (report, labels, duration_ms) = base_report(seq, reader.as_ref(), &scorer, &onsets);
    let raw = Raw { tips: scorer, labels, onsets, duration_ms, parts: PartScorer::default(), letters: LetterScorer::default() };
    Ok((report, raw))
}

/// What every way of scoring a sequence reports alike: the sequence, its fingertips and its
/// gestures; the parts, letters and timings are left empty. Also the labels and duration.
fn base_report(
    seq: &str,
    reader: &dyn depth::SequenceReader,
    scorer: &TipScorer,
    onsets: &[Onset],
) -> (Report, Option<Vec<GestureLabel>>, f64) {
    let (m, n) = (reader.meta(), reader.len());
    let duration_ms = if n > 0 { reader.time_ms(n - 1) - reader.time_ms(0) + 1000.0 / m.fps.max(1.0) } else { 0.0 };
    let labels = reader.gestures().map(|g| g.to_vec());
    let report = Report {
        sequence: seq.to_string(),
        format: reader.format_name(),
        frames: n,
        width: m.width,
        height: m.height,
        fingertips: (scorer.truth_tips > 0 || reader.has_truth()).then(|| scorer.report()),
        gestures: labels.as_ref().map(|l| gscore::score(l, onsets, duration_ms)),
        parts: None,
        letters: None,
        timing: Timing { frame: None, per_hand: None, stages: BTreeMap::new(), gestures: None, mean_hands: 0.0 },
        filter_resets: 0,
    };
    (report, labels, duration_ms)
}

pub fn evaluate(seq: &str, config: &ConfigArg) -> anyhow::Result<(Report, Raw)> {
    let mut reader = depth::open(seq).context("cannot open the sequence")?;
    let m = reader.meta().clone();
    let mut pipeline = config.pipeline(m.min_range_mm())?;
    let (mut parts, mut letters, mut label_image) = (PartScorer::default(), LetterScorer::default(), Vec::new());
    let mut labelled = false;
    let mut frame = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
    let mut scorer = TipScorer::default();
    let mut onsets = Vec::new();
    // The whole frame, each stage, per hand, the gesture layer.
    let mut t: [Vec<u64>; Stage::COUNT + 3] = Default::default();
    let (per_hand, gestures) = (Stage::COUNT + 1, Stage::COUNT + 2);
    let mut tips: Vec<[f64; 3]> = Vec::new();
    let mut hands_sum = 0usize;
    for i in 0..reader.len() {
        reader.read_frame(i, &mut frame).with_context(|| format!("frame {i}"))?;
        pipeline.process(&frame, &m.intrinsics, reader.time_ms(i));
        onsets.extend(pipeline.events.iter().filter_map(Onset::from_event));
        t[gestures].push(pipeline.gestures_ns);
        let tracked = &pipeline.tracked;
        let s = pipeline.engine.times;
        t[0].push(s.total_ns);
        for stage in Stage::ALL {
            t[1 + stage as usize].push(s.get(stage));
        }
        if s.hands > 0 {
            t[per_hand].push(s.total_ns / s.hands as u64);
        }
        hands_sum += s.hands as usize;
        if let Some(truth) = reader.truth(i) {
            tips.clear();
            for h in tracked.hands() {
                tips.extend(h.tips.iter().map(|p| p.pos_mm.map(|v| v as f64)));
            }
            scorer.add(truth, &tips);
            if truth.hands.iter().any(|h| h.letter.is_some()) {
                letters.add(truth, tracked.hands());
            }
        }
        if reader.read_labels(i, &mut label_image).with_context(|| format!("frame {i}: labels"))? {
            labelled = true;
            parts.add(&label_image, pipeline.engine.estimates().flat_map(|h| h.parts.iter()));
        }
    }
    let n = reader.len();
    let forest = pipeline.engine.forest().is_some();
    let (mut report, labels, duration_ms) = base_report(seq, reader.as_ref(), &scorer, &onsets);
    report.parts = (forest && labelled).then(|| parts.report());
    report.letters = (forest && letters.report().hands > 0).then(|| letters.report());
    report.timing = Timing {
        frame: time_stat(&t[0]),
        per_hand: time_stat(&t[per_hand]),
        stages: Stage::ALL.iter().map(|&s| (s.name(), time_stat(&t[1 + s as usize]))).collect(),
        gestures: time_stat(&t[gestures]),
        mean_hands: hands_sum as f64 / n.max(1) as f64,
    };
    report.filter_resets = pipeline.engine.filter_resets();
    Ok((report, Raw { tips: scorer, labels, onsets, duration_ms, parts, letters }))
}

fn fmt(v: Option<f64>, scale: f64, unit: &str) -> String {
    v.map_or("n/a".into(), |x| format!("{:.1}{unit}", x * scale))
}

fn fmt_t(s: &Option<TimeStat>) -> String {
    s.as_ref().map_or("n/a".into(), |s| format!("median {:.3} ms, p99 {:.3} ms", s.median_ms, s.p99_ms))
}

pub fn run(a: EvalArgs) -> anyhow::Result<()> {
    if a.seqs.len() > 1 {
        return run_pooled(&a);
    }
    let seq = a.seqs[0].clone();
    let (report, raw) = score(&seq, &a)?;
    let scorer = raw.tips;
    let dir = a.out.clone().unwrap_or_else(|| {
        let name = std::path::Path::new(seq.rsplit(':').next().unwrap_or(&seq))
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sequence".into());
        PathBuf::from("touchless-eval").join(name)
    });
    let mut notes = Vec::new();
    if !a.no_files {
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        std::fs::write(dir.join("report.json"), serde_json::to_string_pretty(&report)?)?;
        if report.fingertips.is_some() {
            let errs: Vec<f64> = scorer.pair_mm.iter().copied().filter(|&d| d <= 50.0).collect();
            let th: Vec<f64> = (0..=100).map(|i| i as f64 * 0.5).collect();
            let rc = scorer.recall_curve(&th);
            let title = format!("{} ({} frames)", report.sequence, report.frames);
            let t1 = plot::error_histogram(&dir.join("error_histogram.png"), &errs, &title).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
            plot::recall_curve(&dir.join("recall_vs_threshold.png"), &th, &rc, &title).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
            if !t1 {
                notes.push("no TrueType font found: plots have no labels".to_string());
            }
        }
        write_confusions(&dir, &report)?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        outln!("{} ({}, {} frames, {}x{})", report.sequence, report.format, report.frames, report.width, report.height);
        match &report.fingertips {
            Some(f) => {
                outln!(
                    "  fingertips  recall {} precision {} (within 10 mm; {} truth, {} output, {} TP)",
                    fmt(f.recall, 100.0, "%"),
                    fmt(f.precision, 100.0, "%"),
                    f.truth_tips,
                    f.output_tips,
                    f.true_positives
                );
                outln!(
                    "  error       mean {} median {} p80 {} (pairs within 50 mm: {})",
                    fmt(f.error_mean_mm, 1.0, " mm"),
                    fmt(f.error_median_mm, 1.0, " mm"),
                    fmt(f.error_p80_mm, 1.0, " mm"),
                    f.pairs_within_50mm
                );
            }
            None => outln!("  fingertips  no ground truth"),
        }
        let t = &report.timing;
        outln!("  per frame   {} ({:.2} hands on average)", fmt_t(&t.frame), t.mean_hands);
        outln!("  per hand    {}", fmt_t(&t.per_hand));
        for stage in Stage::ALL {
            let stat = t.stages.get(stage.name()).and_then(|s| s.as_ref());
            let indent = if stage.part_of().is_some() { "  " } else { "" };
            outln!("  {indent}{:<width$} {}", stage.name(), fmt_t(&stat.cloned()), width = 11 - indent.len());
        }
        outln!("  gestures    {}", fmt_t(&t.gestures));
        if let Some(g) = &report.gestures {
            print_gestures(g);
        }
        print_parts(report.parts.as_ref(), report.letters.as_ref());
        if !a.no_files {
            outln!("  wrote       {}/report.json and plots", dir.display());
        }
    }
    for n in notes {
        eprintln!("note: {n}");
    }
    Ok(())
}

/// The pixel and letter confusion matrices as PNGs, where the report has them.
fn write_confusions(dir: &std::path::Path, report: &Report) -> anyhow::Result<()> {
    let title = format!("{} ({} frames)", report.sequence, report.frames);
    if let Some(p) = &report.parts {
        let names: Vec<String> = (0..PARTS).map(|c| part::name(c as u8)).collect();
        plot::confusion(&dir.join("parts_confusion.png"), &p.confusion[1..], &names[1..], &names, &title)
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    if let Some(l) = &report.letters {
        let rows: Vec<String> = LETTERS.iter().map(|c| c.to_string()).collect();
        let mut cols = rows.clone();
        cols.push("none".into());
        plot::confusion(&dir.join("letters_confusion.png"), &l.confusion, &rows, &cols, &title)
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    Ok(())
}

fn print_parts(parts: Option<&PartReport>, letters: Option<&LetterReport>) {
    if let Some(p) = parts {
        let recall: Vec<String> =
            p.recall.iter().enumerate().filter_map(|(i, r)| r.map(|r| format!("{}:{:.0}", i + 1, 100.0 * r))).collect();
        outln!("  parts       pixel accuracy {} over {} labelled hand pixels", fmt(p.accuracy, 100.0, "%"), p.pixels);
        outln!("              recall per part % {}", recall.join(" "));
    }
    if let Some(l) = letters {
        outln!(
            "  letters     accuracy {} over {} hands showing a letter ({} unanswered)",
            fmt(l.accuracy, 100.0, "%"),
            l.hands,
            l.unanswered
        );
    }
}

fn print_gestures(g: &GestureReport) {
    outln!(
        "  gestures    {:<8} {:>6} {:>6} {:>6} {:>9} {:>9} {:>7} {:>13}",
        "kind",
        "labels",
        "events",
        "match",
        "precision",
        "recall",
        "F1",
        "latency med"
    );
    let row = |k: &str, s: &gscore::KindScore| {
        outln!(
            "              {:<8} {:>6} {:>6} {:>6} {:>9} {:>9} {:>7} {:>13}",
            k,
            s.labels,
            s.events,
            s.matched,
            fmt(s.precision, 100.0, "%"),
            fmt(s.recall, 100.0, "%"),
            s.f1.map_or("n/a".into(), |f| format!("{f:.3}")),
            fmt(s.latency_median_ms, 1.0, " ms")
        )
    };
    for (k, s) in &g.per_kind {
        row(k, s);
    }
    row("overall", &g.overall);
    outln!(
        "              false positives {} ({:.2} per minute over {:.1} s){}",
        g.false_positives,
        g.false_per_minute,
        g.duration_ms / 1000.0,
        if g.unscored.is_empty() { String::new() } else { format!("; unscored onsets {:?}", g.unscored) }
    );
}

/// Several sequences: one line each, then the pooled fingertip scores (true positives, truth
/// and output tips summed; errors over all pairs) and the pooled gesture scores (sequences
/// laid end to end in time, each label and event shifted with its sequence).
fn run_pooled(a: &EvalArgs) -> anyhow::Result<()> {
    let mut pooled = TipScorer::default();
    let (mut parts, mut letters, mut any_parts, mut any_letters) = (PartScorer::default(), LetterScorer::default(), false, false);
    let mut rows = Vec::new();
    let (mut labels, mut onsets, mut offset, mut any_labels) = (Vec::new(), Vec::new(), 0.0, false);
    for seq in &a.seqs {
        let (report, raw) = score(seq, a)?;
        let scorer = raw.tips;
        if let Some(l) = raw.labels {
            any_labels = true;
            labels.extend(l.into_iter().map(|mut l| {
                l.start_ms += offset;
                l.end_ms += offset;
                l
            }));
            onsets.extend(raw.onsets.into_iter().map(|mut o| {
                o.t_ms += offset;
                o
            }));
            offset += raw.duration_ms + 10_000.0;
        }
        any_parts |= report.parts.is_some();
        any_letters |= report.letters.is_some();
        parts.merge(&raw.parts);
        letters.merge(&raw.letters);
        pooled.truth_tips += scorer.truth_tips;
        pooled.output_tips += scorer.output_tips;
        pooled.true_positives += scorer.true_positives;
        pooled.pair_mm.extend_from_slice(&scorer.pair_mm);
        if !a.json {
            let f = report.fingertips.as_ref();
            outln!(
                "{:<40} recall {:>7} precision {:>7} median {:>8} per hand {}",
                seq,
                fmt(f.and_then(|f| f.recall), 100.0, "%"),
                fmt(f.and_then(|f| f.precision), 100.0, "%"),
                fmt(f.and_then(|f| f.error_median_mm), 1.0, " mm"),
                report.timing.per_hand.as_ref().map_or("n/a".into(), |t| format!("{:.3} ms", t.median_ms))
            );
            if let Some(g) = &report.gestures {
                outln!(
                    "{:<40} gestures F1 {} ({} labels, {} events, {} matched, {} false)",
                    "",
                    g.overall.f1.map_or("n/a".into(), |f| format!("{f:.3}")),
                    g.overall.labels,
                    g.overall.events,
                    g.overall.matched,
                    g.false_positives
                );
            }
        }
        rows.push(report);
    }
    let total = pooled.report();
    // Pooled duration: the labelled sequences only, without the gaps between them.
    let dur: f64 = rows.iter().filter_map(|r| r.gestures.as_ref().map(|g| g.duration_ms)).sum();
    let gtotal = any_labels.then(|| {
        let mut g = gscore::score(&labels, &onsets, offset);
        g.duration_ms = dur;
        g.false_per_minute = if dur > 0.0 { g.false_positives as f64 / (dur / 60_000.0) } else { 0.0 };
        g
    });
    if a.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "sequences": rows,
                "pooled_fingertips": total,
                "pooled_gestures": gtotal,
                "pooled_parts": any_parts.then(|| parts.report()),
                "pooled_letters": any_letters.then(|| letters.report()),
            }))?
        );
    } else {
        outln!(
            "POOLED over {} sequences: recall {} precision {} (within 10 mm; {} truth, {} output), error median {} p80 {}",
            a.seqs.len(),
            fmt(total.recall, 100.0, "%"),
            fmt(total.precision, 100.0, "%"),
            total.truth_tips,
            total.output_tips,
            fmt(total.error_median_mm, 1.0, " mm"),
            fmt(total.error_p80_mm, 1.0, " mm")
        );
        if let Some(g) = &gtotal {
            outln!("POOLED gestures:");
            print_gestures(g);
        }
        if any_parts || any_letters {
            outln!("POOLED parts and letters:");
            print_parts(any_parts.then(|| parts.report()).as_ref(), any_letters.then(|| letters.report()).as_ref());
        }
    }
    Ok(())
}
