use super::*;
use crate::depth::{DepthFrame, FrameTruth};
use crate::segment::{SegmentConfig, Segmenter};
use crate::synth::library::builtin;
use crate::synth::sensor::{SensorKind, SensorModel};
use crate::synth::Synth;

/// Detect on every `step`-th frame of a built-in script; returns (truth tips, found within
/// 10 mm, detections).
pub(crate) fn detect_script(name: &str, kind: SensorKind, seed: u64, step: usize) -> (usize, usize, usize) {
    detect_script_with(SegmentConfig::default(), name, kind, seed, step)
}

/// `detect_script` with segmentation settings `seg_cfg`; every blob pixel is checked to lie
/// on the lattice they set.
fn detect_script_with(seg_cfg: SegmentConfig, name: &str, kind: SensorKind, seed: u64, step: usize) -> (usize, usize, usize) {
    let sensor = SensorModel::new(kind);
    let script = builtin(name, &sensor).expect("builtin");
    let (script, _) = script.randomised(seed, None);
    let mut s = Synth::new(script, sensor, seed).expect("synth");
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut seg = Segmenter::new(seg_cfg);
    let mut det = Detector::new(FingertipConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    let mut obs: Vec<HandObservation> = Vec::new();
    let (mut truth_n, mut hit, mut dets) = (0, 0, 0);
    let (lat, w) = (seg_cfg.lattice_px as u32, sensor.width);
    for i in (0..s.frames()).step_by(step) {
        let truth: FrameTruth = s.render_frame(i, &mut d, &mut l, &mut p);
        let f = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
        seg.run(&f, &sensor.intrinsics, &mut sgm);
        assert_eq!(sgm.lattice, lat);
        assert!(sgm.pixels.iter().all(|&q| (q % w) % lat == 0 && (q / w) % lat == 0), "blob pixels off the lattice");
        let mut found: Vec<[f32; 3]> = Vec::new();
        let mut n = 0;
        for b in sgm.blobs.clone() {
            det.run(&sgm, f.depth_mm(), &sensor.intrinsics, &b, &mut obs, &mut n);
        }
        for o in &obs[..n] {
            assert!(o.hand.tips.len() <= 5, "a hand has five fingers: {} tips", o.hand.tips.len());
            found.extend(o.hand.tips.iter().map(|t| t.pos_mm));
        }
        dets += found.len();
        for h in &truth.hands {
            for (_, tp) in h.scored_tips() {
                truth_n += 1;
                let near = found
                    .iter()
                    .any(|q| ((q[0] as f64 - tp[0]).powi(2) + (q[1] as f64 - tp[1]).powi(2) + (q[2] as f64 - tp[2]).powi(2)).sqrt() < 10.0);
                hit += near as usize;
            }
        }
    }
    (truth_n, hit, dets)
}

/// Render every `step`-th frame of built-in script `name` (randomised with `seed`, and hand
/// scale `scale`, when `randomise`), segment it, detect on every blob with `cfg`, and give
/// `f` the frame's index, its truth and the observations.
fn observe_script(
    script: (&str, SensorKind, u64),
    randomise: (bool, Option<f32>),
    step: usize,
    cfg: FingertipConfig,
    f: impl FnMut(usize, &FrameTruth, &[HandObservation]),
) {
    observe_script_on(SegmentConfig::default(), script, randomise, step, cfg, f)
}

/// `observe_script` with segmentation settings `seg_cfg`.
fn observe_script_on(
    seg_cfg: SegmentConfig,
    (name, kind, seed): (&str, SensorKind, u64),
    (randomise, scale): (bool, Option<f32>),
    step: usize,
    cfg: FingertipConfig,
    f: impl FnMut(usize, &FrameTruth, &[HandObservation]),
) {
    let sensor = SensorModel::new(kind);
    let mut script = builtin(name, &sensor).expect("builtin");
    if randomise {
        script = script.randomised(seed, scale).0;
    }
    observe_synth(seg_cfg, Synth::new(script, sensor, seed).expect("synth"), step, cfg, f)
}

/// `observe_script_on` over any synthetic scene.
fn observe_synth(
    seg_cfg: SegmentConfig,
    mut s: Synth,
    step: usize,
    cfg: FingertipConfig,
    mut f: impl FnMut(usize, &FrameTruth, &[HandObservation]),
) {
    let sensor = s.sensor;
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut seg = Segmenter::new(seg_cfg);
    let mut sgm = crate::segment::Segmentation::default();
    let mut det = Detector::new(cfg);
    let mut obs: Vec<HandObservation> = Vec::new();
    for i in (0..s.frames()).step_by(step) {
        let truth = s.render_frame(i, &mut d, &mut l, &mut p);
        let frame = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
        seg.run(&frame, &sensor.intrinsics, &mut sgm);
        let mut n = 0;
        for b in sgm.blobs.clone() {
            det.run(&sgm, frame.depth_mm(), &sensor.intrinsics, &b, &mut obs, &mut n);
        }
        f(i, &truth, &obs[..n]);
    }
}

/// One frame's tips, scored as `touchless eval` scores them but without the one-to-one
/// pairing: (scored truth tips, those with an observed tip within 10 mm, observed tips).
fn frame_tips(truth: &FrameTruth, obs: &[HandObservation]) -> (usize, usize, usize) {
    let tips: Vec<[f32; 3]> = obs.iter().flat_map(|o| o.hand.tips.iter().map(|t| t.pos_mm)).collect();
    let (mut n, mut hit) = (0, 0);
    for (_, p) in truth.hands.iter().flat_map(|h| h.scored_tips()) {
        n += 1;
        hit += tips.iter().any(|&q| super::dist3(q, [p[0] as f32, p[1] as f32, p[2] as f32]) < 10.0) as usize;
    }
    (n, hit, tips.len())
}

/// A regression floor, just under what the detector finds here (recall 0.86, precision
/// 0.79 on this sequence, frame by frame without tracking). Accuracy is measured with
/// `touchless eval` on held-out sequences, not here.
#[test]
fn finds_most_tips_on_a_clean_counting_sequence() {
    let (n, hit, dets) = detect_script("counting", SensorKind::Clean, 11, 5);
    let recall = hit as f64 / n as f64;
    let precision = hit as f64 / dets.max(1) as f64;
    eprintln!("counting/clean: {n} truth tips, recall {recall:.3}, precision {precision:.3}");
    assert!(recall > 0.80 && precision > 0.74, "recall {recall}, precision {precision}");
}

/// The default 3-px segmentation lattice (`segment.lattice_px`: about half the work per
/// frame of the 2-px one) still finds the fingertips; a regression floor just under what it
/// finds, next to the 2-px lattice's on the same frames.
#[test]
fn a_coarser_lattice_still_finds_the_fingertips() {
    let coarse = SegmentConfig::default();
    assert_eq!(coarse.lattice_px, 3);
    let (n, hit, dets) = detect_script_with(coarse, "counting", SensorKind::Tof, 11, 5);
    let fine = SegmentConfig { lattice_px: 2, ..Default::default() };
    let (n2, hit2, dets2) = detect_script_with(fine, "counting", SensorKind::Tof, 11, 5);
    let (recall, precision) = (hit as f64 / n as f64, hit as f64 / dets.max(1) as f64);
    let (recall2, precision2) = (hit2 as f64 / n2 as f64, hit2 as f64 / dets2.max(1) as f64);
    eprintln!("counting/tof, lattice 3: recall {recall:.3}, precision {precision:.3}; lattice 2: {recall2:.3}, {precision2:.3}");
    // Lattice 3 finds about 0.96 / 0.96 here, lattice 2 about 0.97 / 0.98.
    assert!(recall > 0.93 && precision > 0.95, "recall {recall}, precision {precision}");
}

/// Hands far from the sensor (two users standing back from the time-of-flight camera,
/// hands at about 70 cm, fingers two or three 3-px lattice points wide) are segmented on
/// the 2-px lattice (`segment.fine_lattice_mm`), and more of their tips found.
#[test]
fn far_hands_are_looked_at_on_the_fine_lattice() {
    let run = |seg: SegmentConfig| {
        let mut sum = (0usize, 0usize, 0usize);
        observe_script_on(seg, ("two-users", SensorKind::Tof, 61), (true, Some(1.0)), 3, FingertipConfig::default(), |_, truth, obs| {
            let (n, hit, out) = frame_tips(truth, obs);
            sum = (sum.0 + n, sum.1 + hit, sum.2 + out);
        });
        sum
    };
    let on = run(SegmentConfig::default());
    let off = run(SegmentConfig { fine_lattice_mm: 0.0, ..Default::default() });
    eprintln!("two users standing back (truth, found, output): fine lattice {on:?}, coarse only {off:?}");
    assert!(on.0 >= 1000, "{on:?}");
    // About 1140 and 1100 of 1260 are found, frame by frame; hands just past the switch
    // gain little.
    assert!(on.1 >= off.1 + on.0 / 50, "found with the fine lattice {on:?}, without {off:?}");
    let precision = |(_, hit, out): (usize, usize, usize)| hit as f64 / out.max(1) as f64;
    assert!(precision(on) >= precision(off) - 0.02, "precision with the fine lattice {on:?}, without {off:?}");
}

/// The bucket queue gives the binary heap's shortest paths: same candidates, same geodesic
/// distances, on every hand of rendered frames (one hand tof, four hands Kinect).
#[test]
fn bucket_queue_matches_the_binary_heap() {
    for (name, kind) in [("counting", SensorKind::Tof), ("two-users", SensorKind::Kinect)] {
        let (frames, k) = crate::synth::sample_frames(name, kind, 5, 12).expect("frames");
        let mut seg = Segmenter::new(SegmentConfig::default());
        let mut sgm = crate::segment::Segmentation::default();
        let (mut heap, mut bucket) = (Detector::new(FingertipConfig::default()), Detector::new(FingertipConfig::default()));
        heap.geo.use_buckets = false;
        bucket.geo.use_buckets = true;
        let (mut oh, mut ob): (Vec<HandObservation>, Vec<HandObservation>) = (Vec::new(), Vec::new());
        let mut compared = 0;
        for f in &frames {
            seg.run(f, &k, &mut sgm);
            let (mut nh, mut nb) = (0, 0);
            for b in &sgm.blobs {
                heap.run(&sgm, f.depth_mm(), &k, b, &mut oh, &mut nh);
                bucket.run(&sgm, f.depth_mm(), &k, b, &mut ob, &mut nb);
            }
            assert_eq!(nh, nb);
            for (a, b) in oh[..nh].iter().zip(&ob[..nb]) {
                assert_eq!(a.candidates.len(), b.candidates.len());
                for (x, y) in a.candidates.iter().zip(&b.candidates) {
                    assert_eq!(x.pos_mm, y.pos_mm, "{name}: same extremum");
                    assert!((x.geodesic_mm - y.geodesic_mm).abs() < 1e-2, "{name}: {} vs {}", x.geodesic_mm, y.geodesic_mm);
                    assert_eq!(x.verdict, y.verdict);
                    compared += 1;
                }
            }
        }
        assert!(compared > 50, "{name}: compared {compared} candidates");
    }
}

/// A blob whose every node is a boundary node near the cut (a noisy patch at the back of
/// the interaction volume, holes everywhere) makes every node an arm exit: the exits kept
/// for the quadratic arm clustering are capped, the arms stay at most 8, and the frame is
/// processed (it used to take minutes).
#[test]
fn exits_everywhere_are_capped() {
    let (w, h) = (640u32, 480u32);
    let k = crate::depth::Intrinsics { fx: 575.0, fy: 575.0, cx: 320.0, cy: 240.0 };
    let mut f = DepthFrame::new(w, h, 1.0);
    let mut x = 12345u32;
    for v in 100..350 {
        for u in 200..450 {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let p = (v * w + u) as usize;
            // Depth just in front of the far plane, and a hole every few pixels.
            f.raw[p] = if (x >> 16) % 5 == 0 { 0 } else { 600 + ((x >> 8) % 19) as u16 };
        }
    }
    let cfg =
        SegmentConfig { mode: crate::segment::SegmentMode::Volume, volume_near_mm: 100.0, volume_far_mm: 620.0, ..Default::default() };
    let mut seg = Segmenter::new(cfg);
    let mut sgm = crate::segment::Segmentation::default();
    seg.run(&f, &k, &mut sgm);
    assert!(!sgm.blobs.is_empty(), "the patch is a blob");
    let mut det = Detector::new(FingertipConfig::default());
    let mut obs: Vec<HandObservation> = Vec::new();
    let mut n = 0;
    for b in sgm.blobs.clone() {
        det.run(&sgm, f.depth_mm(), &k, &b, &mut obs, &mut n);
        assert!(det.sources.len() <= super::palm::MAX_EXITS, "{} exits kept", det.sources.len());
        assert!(det.arms.len() <= 8);
    }
    assert!(n <= 8 * sgm.blobs.len());
    for o in &obs[..n] {
        assert!(o.hand.tips.iter().all(|t| t.pos_mm.iter().all(|c| c.is_finite())));
    }
}

#[test]
fn a_fist_reaches_less_far_than_an_open_hand() {
    // The grasp script's frames, by their truth: an open hand (five extended fingers) and a
    // fist (none). The fist's extent must be well below the open hand's.
    let (mut open, mut fist) = (Vec::new(), Vec::new());
    observe_script(("grasp", SensorKind::Tof, 3), (false, None), 3, FingertipConfig::default(), |i, truth, obs| {
        let Some(ext) = truth.hands.first().and_then(|h| h.extended) else { return };
        if obs.len() != 1 {
            return;
        }
        let e = obs[0].hand.facts.extent_mm;
        assert!(e.is_finite() && e > 0.0, "frame {i}: extent {e}");
        // The hand's mean surface depth lies on the hand, near its palm.
        let (dz, pz) = (obs[0].hand.facts.depth_mm, obs[0].hand.palm_mm[2]);
        assert!(dz.is_finite() && (dz - pz).abs() < 60.0, "frame {i}: surface depth {dz}, palm depth {pz}");
        match ext.iter().filter(|&&x| x).count() {
            5 => open.push(e),
            0 => fist.push(e),
            _ => {}
        }
    });
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    assert!(open.len() >= 5 && fist.len() >= 5, "open {} fist {}", open.len(), fist.len());
    assert!(mean(&fist) < 0.75 * mean(&open), "fist {:.0} mm, open {:.0} mm", mean(&fist), mean(&open));
}

#[test]
fn a_hand_near_enough_to_run_off_the_image_on_every_side_is_one_hand() {
    // The end of a push, a large hand 160-250 mm from the sensor: the fingers run off the
    // top, the thumb off the side and the forearm off the bottom, and the body behind is
    // hidden, so no exit crosses the cut. Every border would make an arm (and a hand) of
    // its own; the forearm, the deepest, is the only one.
    let sensor = SensorModel::new(SensorKind::Tof);
    let script = builtin("push", &sensor).expect("builtin");
    let (mut script, _) = script.randomised(1225, Some(1.15));
    for h in &mut script.hands {
        h.shape.scale = 1.15;
    }
    let mut s = Synth::new(script, sensor, 1225).expect("synth");
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    // Its forearm seen behind it stays a blob of its own (no join across the steep step), so
    // the hand's blob has no exit at all.
    let mut seg = Segmenter::new(SegmentConfig { floating_attach_mm: 0.0, ..Default::default() });
    let mut det = Detector::new(FingertipConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    let mut obs: Vec<HandObservation> = Vec::new();
    let (mut near, mut one, mut counted) = (0, 0, 0);
    for i in 0..s.frames() {
        let truth = s.render_frame(i, &mut d, &mut l, &mut p);
        let f = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
        seg.run(&f, &sensor.intrinsics, &mut sgm);
        // The hand's own blob (the elbow behind it may make another).
        let Some(b) = sgm.blobs.iter().copied().min_by(|a, b| a.z_min_mm.total_cmp(&b.z_min_mm)) else { continue };
        if truth.hands.len() != 1 || b.exit_range.0 != b.exit_range.1 || b.z_min_mm > 250.0 {
            continue;
        }
        let mut n = 0;
        det.run(&sgm, f.depth_mm(), &sensor.intrinsics, &b, &mut obs, &mut n);
        near += 1;
        one += (n == 1) as usize;
        // The fingers running off the top are counted, though their tips are not seen.
        if n == 1 {
            let o = &obs[0];
            let off = o.candidates.iter().filter(|c| c.verdict == Verdict::Border).count();
            assert_eq!(o.hand.facts.border_tips as usize, off);
            // Where they leave the image: near its border, at the hand's depth.
            for b in &o.hand.facts.border_mm[..(o.hand.facts.border_tips as usize).min(5)] {
                let px = sensor.intrinsics.image_from_camera(*b).expect("in front of the sensor");
                let edge = px[0].min(px[1]).min(sensor.width as f32 - 1.0 - px[0]).min(sensor.height as f32 - 1.0 - px[1]);
                assert!(edge <= 6.0 && (b[2] - o.hand.palm_mm[2]).abs() < 150.0, "border point {b:?} at {px:?}");
            }
            counted += (o.hand.facts.border_tips > 0) as usize;
        }
    }
    assert!(near >= 10, "only {near} near frames");
    assert!(one as f32 >= 0.9 * near as f32, "one hand in {one} of {near} near frames");
    assert!(counted as f32 >= 0.5 * near as f32, "fingers off the image counted in {counted} of {near} near frames");
}

/// Over frames `frames` of built-in script `name` (randomised with `seed` and hand scale
/// `scale`) in which two truth hands fall in one blob (fewer blobs than hands), detect with
/// each of `cfgs` on every blob: returns how many such frames there are, and per config in
/// how many every truth wrist has a palm within 80 mm.
fn both_palms_in_one_blob<const N: usize>(
    (name, kind, seed, scale): (&str, SensorKind, u64, f32),
    frames: std::ops::Range<usize>,
    cfgs: [FingertipConfig; N],
) -> (usize, [usize; N]) {
    let sensor = SensorModel::new(kind);
    let (script, _) = builtin(name, &sensor).expect("builtin").randomised(seed, Some(scale));
    let mut s = Synth::new(script, sensor, seed).expect("synth");
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut seg = Segmenter::new(SegmentConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    let mut obs: Vec<HandObservation> = Vec::new();
    let mut dets = cfgs.map(Detector::new);
    let (mut merged, mut found) = (0usize, [0usize; N]);
    for i in frames.start..frames.end.min(s.frames()) {
        let truth = s.render_frame(i, &mut d, &mut l, &mut p);
        let f = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
        seg.run(&f, &sensor.intrinsics, &mut sgm);
        if sgm.blobs.is_empty() || sgm.blobs.len() >= truth.hands.len() {
            continue;
        }
        merged += 1;
        for (det, found) in dets.iter_mut().zip(&mut found) {
            let mut n = 0;
            for b in &sgm.blobs {
                det.run(&sgm, f.depth_mm(), &sensor.intrinsics, b, &mut obs, &mut n);
            }
            let near = |w: [f32; 3]| obs[..n].iter().any(|o| (0..3).map(|c| (o.hand.palm_mm[c] - w[c]).powi(2)).sum::<f32>() < 80.0 * 80.0);
            let wrist =
                |h: &crate::depth::HandTruth| h.joints.as_ref().and_then(|j| j.first().copied().flatten()).map(|w| w.map(|c| c as f32));
            *found += truth.hands.iter().all(|h| wrist(h).is_some_and(near)) as usize;
        }
    }
    (merged, found)
}

#[test]
fn two_touching_hands_with_one_arm_exit_are_two_hands() {
    // Two hands swiping together, thumbs touching, forearms hanging in front of the body:
    // one forearm's end lies within the cut's band (an exit), the other's just in front of
    // it. The second forearm's end is then the furthest point from the only exit, and was
    // taken for a hand; it is an arm's exit of its own (wide, and as deep as the exit).
    let cfgs = [FingertipConfig { second_arm_mm: 0.0, ..Default::default() }, FingertipConfig::default()];
    let (_, found) = both_palms_in_one_blob(("swipe-two-hands", SensorKind::Kinect, 1321, 0.9), 0..usize::MAX, cfgs);
    assert!(found[1] as f32 >= 1.2 * found[0] as f32, "without / with the second-arm rule: {found:?}");
}

#[test]
fn a_second_arm_that_runs_off_the_image_is_an_arm() {
    // Two users before the time-of-flight camera (seed 53905, scale 0.85), the
    // second user's two hands touching in the image in frames 151-161: one forearm crosses
    // the cut, the other runs off the image's side. The far end from the cut's exit was that
    // forearm's end at the border, which the border cuts to a sliver too thin for the
    // second-arm rule's width; a hand was sought there, on the forearm, and both hands' nine
    // tips were lost. Measured across the border, the forearm is an arm's width.
    let (merged, [found]) = both_palms_in_one_blob(("two-users", SensorKind::Tof, 53905, 0.85), 151..162, [FingertipConfig::default()]);
    eprintln!("{found} of {merged} frames with two hands in one blob have every palm");
    assert!(merged >= 8, "only {merged} frames with two hands in one blob");
    // 8 of 11 frames have every palm; none without measuring across the border.
    assert!(found * 3 >= merged * 2, "every palm found in {found} of {merged} frames");
}

#[test]
fn a_forearm_along_the_image_border_does_not_size_the_hand() {
    // The edge script drawn from seed 41904 (scale 1.2, time-of-flight): in frames
    // 48-89 the hand stands at the image's right side, only its ring and little fingers in
    // view, its forearm running down along the border. The border cut the forearm to a
    // slice 8 mm in half-width; sized by that, the fist tests took both fingers for curled
    // ones. The forearm's width is not measured where it runs off the image.
    let (mut hit, mut n) = (0usize, 0usize);
    observe_script(("edge", SensorKind::Tof, 41904), (true, Some(1.2)), 1, FingertipConfig::default(), |i, truth, obs| {
        if (48..90).contains(&i) {
            let (truths, hits, _) = frame_tips(truth, obs);
            (n, hit) = (n + truths, hit + hits);
        }
    });
    eprintln!("{hit} of {n} tips found in frames 48-89");
    assert!(n >= 60, "only {n} scored tips");
    // 84 of 84 are found, and 40 with the forearm's slice as its width.
    assert!(hit * 10 >= n * 9, "{hit} of {n} tips found");
}

#[test]
fn stranded_exits_without_a_border_give_way_to_the_arms_deepest_nodes() {
    // The push drawn from seed 42901 (scale 0.9, time-of-flight), frames 238-251: an open hand
    // pushed to 330 mm, its forearm ending at 510 mm in front of nothing (the body's lower
    // part is out of range). No exit crosses the cut or the border; a few readings at the
    // hand's silhouette that mix hand and body, 655-674 mm deep, were taken for the arm's
    // end, and its exit reached only themselves. The hand's palm was sought from there and
    // the hand lost. The stranded nodes' own deepest ones, the forearm's end, are the exit.
    let (mut hit, mut n) = (0usize, 0usize);
    observe_script(("push", SensorKind::Tof, 42901), (true, Some(0.9)), 1, FingertipConfig::default(), |i, truth, obs| {
        if (238..252).contains(&i) {
            let (truths, hits, _) = frame_tips(truth, obs);
            (n, hit) = (n + truths, hit + hits);
        }
    });
    eprintln!("{hit} of {n} tips found in frames 238-251");
    assert!(n >= 50, "only {n} scored tips");
    // 65 of 70 are found, and 35 with the stranded exits kept.
    assert!(hit * 20 >= n * 17, "{hit} of {n} tips found");
}

#[test]
fn two_hands_whose_forearms_cross_are_two_hands() {
    // Two hands held apart, their forearms crossing in front of the body: the two arms meet
    // before they reach the cut and leave the blob through one exit. One arm, two far ends:
    // the second hand was lost. The Y's second branch is a hand's (`fork_mm`). (The rule
    // for hands that touch, off here, finds some of these too.)
    let cfgs = [
        FingertipConfig { fork_mm: 0.0, touch_palm_ratio: 0.0, ..Default::default() },
        FingertipConfig { touch_palm_ratio: 0.0, ..Default::default() },
    ];
    let (merged, found) = both_palms_in_one_blob(("two-hands", SensorKind::Tof, 701, 1.0), 200..230, cfgs);
    eprintln!("{merged} frames with both hands in one blob; both palms found without / with the fork: {found:?}");
    assert!(merged >= 5, "only {merged} frames with both hands in one blob");
    assert!(found[1] >= found[0] + merged / 2, "without / with the fork: {found:?} of {merged}");
    // Two hands drawn from seed 39900 (scale 0.8), frames 236-249: the forearms meet in a V
    // below the hands, whose far ends lie about 250 mm apart and as far from the exit. A
    // straight-line test of the fork's excess skips them: one hand in all 14 frames.
    let (merged, found) = both_palms_in_one_blob(("two-hands", SensorKind::Tof, 39900, 0.8), 236..250, cfgs);
    eprintln!("the V: {merged} frames with both hands in one blob; both palms found without / with the fork: {found:?}");
    assert!(merged >= 10 && found[1] >= found[0] + merged * 3 / 4, "the V, without / with the fork: {found:?} of {merged}");
}

#[test]
fn an_arm_folded_back_on_itself_is_one_hand() {
    // Letters signed with the forearm raised from a low elbow, the upper arm beside it: a V
    // whose two branches touch, a bent arm's longest detour short of a second hand's branch.
    // The fork adds no one-hand frame seen as two hands (a 200 mm fork added 15 here).
    let mut extra = [0usize; 2];
    for (k, cfg) in [FingertipConfig { fork_mm: 0.0, ..Default::default() }, FingertipConfig::default()].into_iter().enumerate() {
        observe_script(("letters", SensorKind::Kinect, 1), (true, None), 2, cfg, |_, truth, obs| {
            extra[k] += (truth.hands.len() == 1 && obs.len() > 1) as usize;
        });
    }
    assert!(extra[1] <= extra[0], "one-hand frames seen as two hands without / with the fork: {extra:?}");
}

#[test]
fn the_finger_direction_from_its_base_finds_the_tip() {
    // The refinement moves each tip to the full-resolution pixel furthest along its finger.
    // Taken over the last 18 mm, the direction was tilted in depth by the noise on two
    // readings, and the tip stayed short of the fingertip; from 50 mm back it is the finger's.
    let hits = |cfg: FingertipConfig| {
        let (mut hit, mut n) = (0usize, 0usize);
        observe_script(("edge", SensorKind::Tof, 708), (true, Some(1.2)), 2, cfg, |_, truth, obs| {
            for h in &truth.hands {
                for (_, tp) in h.scored_tips() {
                    n += 1;
                    let d = |q: [f32; 3]| (0..3).map(|i| (q[i] as f64 - tp[i]).powi(2)).sum::<f64>().sqrt();
                    hit += obs.iter().flat_map(|o| &o.hand.tips).any(|t| d(t.pos_mm) <= 10.0) as usize;
                }
            }
        });
        (hit, n)
    };
    let short = hits(FingertipConfig { finger_axis_mm: 18.0, ..Default::default() });
    let long = hits(FingertipConfig::default());
    eprintln!("tips within 10 mm: {short:?} with an 18 mm axis, {long:?} with the default");
    assert!(long.1 > 300, "too few truth tips: {}", long.1);
    // 653 and 661 of 677 are found.
    assert!(long.0 as f64 >= short.0 as f64 + 0.008 * long.1 as f64, "18 mm: {short:?}, default: {long:?}");
}

/// A star-shaped grid: arms of `lens` nodes leaving a centre node along the four axes, 1 mm
/// apart; returns the grid and each arm's end node.
fn star(lens: [usize; 4]) -> (Grid, [usize; 4]) {
    let r = *lens.iter().max().unwrap_or(&1);
    let gw = 2 * r + 1;
    let mut g = Grid { gw, gh: gw, stride: 1, ..Default::default() };
    g.cell_node = vec![-1; gw * gw];
    let add = |g: &mut Grid, x: usize, y: usize| {
        if g.cell_node[y * gw + x] < 0 {
            g.cell_node[y * gw + x] = g.node_pos.len() as i32;
            g.node_cell.push((y * gw + x) as u32);
            g.node_pos.push([x as f32, y as f32, 500.0]);
            g.node_px.push([x as f32, y as f32]);
        }
        g.cell_node[y * gw + x] as usize
    };
    add(&mut g, r, r);
    let dirs = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)];
    let mut ends = [0; 4];
    for (a, &(dx, dy)) in dirs.iter().enumerate() {
        for s in 1..=lens[a] as i64 {
            ends[a] = add(&mut g, (r as i64 + s * dx) as usize, (r as i64 + s * dy) as usize);
        }
    }
    let nn = g.node_pos.len();
    for i in 0..nn {
        let (cx, cy) = ((g.node_cell[i] as usize % gw) as i64, (g.node_cell[i] as usize / gw) as i64);
        let (mut nb, mut ed) = ([i as u32; 8], [0.0f32; 8]);
        for (k, (dx, dy)) in [(-1i64, -1i64), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)].into_iter().enumerate() {
            let (x, y) = (cx + dx, cy + dy);
            if (0..gw as i64).contains(&x) && (0..gw as i64).contains(&y) && g.cell_node[y as usize * gw + x as usize] >= 0 {
                nb[k] = g.cell_node[y as usize * gw + x as usize] as u32;
                ed[k] = ((dx * dx + dy * dy) as f32).sqrt();
            }
        }
        g.node_nbr.push(nb);
        g.node_edge.push(ed);
    }
    g.node_excluded = vec![false; nn];
    g.min_edge = 1.0;
    g.max_edge = 2f32.sqrt();
    (g, ends)
}

/// A full `gw` x `gh` grid of nodes `pitch` mm apart at 500 mm, padded as `palm::build`
/// pads it, with its 8-neighbour edges.
fn filled(gw: usize, gh: usize, pitch: f32) -> Grid {
    let pw = gw + 2;
    let mut g = Grid { gw, gh, stride: 1, ..Default::default() };
    g.cell_node = vec![-1; pw * (gh + 2)];
    for y in 0..gh {
        for x in 0..gw {
            g.cell_node[(y + 1) * pw + x + 1] = g.node_pos.len() as i32;
            g.node_cell.push(((y + 1) * pw + x + 1) as u32);
            g.node_pos.push([x as f32 * pitch, y as f32 * pitch, 500.0]);
            g.node_px.push([x as f32, y as f32]);
        }
    }
    for i in 0..g.node_pos.len() {
        let c = g.node_cell[i] as i64;
        let (mut nb, mut ed) = ([i as u32; 8], [0.0f32; 8]);
        for (k, (dx, dy)) in [(-1i64, -1i64), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)].into_iter().enumerate() {
            let v = g.cell_node[(c + dy * pw as i64 + dx) as usize];
            if v >= 0 {
                nb[k] = v as u32;
                ed[k] = pitch * ((dx * dx + dy * dy) as f32).sqrt();
            }
        }
        g.node_nbr.push(nb);
        g.node_edge.push(ed);
    }
    g.node_excluded = vec![false; g.node_pos.len()];
    g.min_edge = pitch;
    g.max_edge = pitch * 2f32.sqrt();
    g
}

/// An arm's exit is a forearm's cross-section, a line at least `min_arm_exit_mm` long. On
/// the 3-px lattice a compact patch of exits (a bent finger's knuckle dipping behind the
/// cut, on a real SR305 capture) has as many nodes as such a line, and was taken for a
/// second arm, labelling the fingers forearm: it is no arm, and no exit either. A second
/// exit line is still a second arm (two touching hands).
#[test]
fn a_compact_patch_of_exits_is_not_an_arm() {
    let (gw, gh, pitch) = (20usize, 40usize, 3.0f32);
    let node = |x: usize, y: usize| (y * gw + x) as u32;
    let forearm: Vec<u32> = (0..gw).map(|x| node(x, gh - 1)).collect();
    let patch: Vec<u32> = (9..12).flat_map(|y| (8..11).map(move |x| node(x, y))).collect();
    // 18 mm of 3-mm nodes: 6, which the patch's 9 exceed.
    let min_nodes = (18.0f32 / pitch).ceil() as usize;
    assert!(patch.len() >= min_nodes);
    let run = |sources: &[u32]| {
        let mut det = Detector::new(FingertipConfig::default());
        det.grid = filled(gw, gh, pitch);
        det.sources = sources.to_vec();
        palm::arms(&mut det, (30.0 / pitch).ceil() as i64, min_nodes, pitch);
        det
    };
    let det = run(&[forearm.clone(), patch.clone()].concat());
    assert_eq!(det.arms.len(), 1, "arms {:?}", det.arms);
    assert!(patch.iter().all(|p| !det.sources.contains(p)), "a node of the patch is still an exit");
    // Its nodes are as far from the exit as the forearm's far end is.
    assert!(patch.iter().all(|&p| det.grid.node_exit_dist[p as usize] >= 25.0 * pitch));
    // A second line of exits, across the top: two arms.
    let top: Vec<u32> = (0..gw).map(|x| node(x, 0)).collect();
    let det = run(&[forearm, top, patch].concat());
    assert_eq!(det.arms.len(), 2, "arms {:?}", det.arms);
}

/// Extrema the search is told to skip (forearm pieces) do not use up its budget: asked for
/// two, it still returns the two longest arms that are not skipped.
#[test]
fn skipped_extrema_do_not_count_towards_the_candidates() {
    let (g, ends) = star([12, 10, 8, 6]);
    let mut geo = geodesic::Geodesic::new();
    let mut out = Vec::new();
    geo.run(&g, 0, 2, 1.0, &mut out, |_| false);
    assert_eq!(out.iter().map(|e| e.node).collect::<Vec<_>>(), vec![ends[0], ends[1]]);
    geo.run(&g, 0, 2, 1.0, &mut out, |n| n == ends[0]);
    assert_eq!(out.iter().map(|e| e.node).collect::<Vec<_>>(), vec![ends[0], ends[1], ends[2]]);
    assert_eq!(out[2].distance_mm, 8.0);
    // Every extremum skipped: the search still ends, after MAX_SKIPPED extra ones.
    geo.run(&g, 0, 1, 1.0, &mut out, |_| true);
    assert_eq!(out.len(), 1 + geodesic::MAX_SKIPPED);
}

#[test]
fn a_fist_pointed_at_the_sensor_looks_closed() {
    // A small hand (0.85) closing to a fist pointed at the sensor, its forearm reaching back
    // and down. The fist is shorter than the palm window and no wider than the forearm, so in
    // many frames the palm is found on the forearm and the fist's front taken for a
    // fingertip. Its wide far end says it is closed; the open hand's fingers do not.
    // The case is seen on the 2-px lattice; on the default 3-px one only 6 of the 89 fist
    // frames showed a tip at all when that became the default (4 of those 6 looked closed).
    let (mut fists, mut tipped, mut closed, mut open, mut open_closed) = (0, 0, 0, 0, 0);
    let seg = SegmentConfig { lattice_px: 2, ..Default::default() };
    let script = ("grasp", SensorKind::Tof, 1705);
    observe_script_on(seg, script, (true, Some(0.85)), 1, FingertipConfig { palm_first: 0.0, ..Default::default() }, |_, truth, obs| {
        let Some(ext) = truth.hands.first().and_then(|h| h.extended) else { return };
        if obs.len() != 1 {
            return;
        }
        match ext.iter().filter(|&&x| x).count() {
            0 => {
                fists += 1;
                tipped += (!obs[0].hand.tips.is_empty()) as usize;
                closed += (obs[0].hand.facts.closed && !obs[0].hand.tips.is_empty()) as usize;
            }
            5 => {
                open += 1;
                open_closed += obs[0].hand.facts.closed as usize;
            }
            _ => {}
        }
    });
    eprintln!("fists {fists}, with a tip {tipped}, of those closed {closed}; open {open}, closed {open_closed}");
    assert!(fists >= 20 && tipped >= 10, "fists {fists}, with a tip {tipped}");
    // 18 of the 25 fist frames with a tip look closed.
    assert!(closed as f32 >= 0.6 * tipped as f32, "closed in {closed} of {tipped} fist frames with a tip");
    assert_eq!(open_closed, 0, "an open hand is never closed");
}

/// Mean signed error (mm) along the viewing ray, and count, of the detected tips within
/// 10 mm of a scored truth tip on `name` (time-of-flight), every 3rd frame.
fn ray_bias(name: &str, seed: u64, cfg: FingertipConfig) -> (f64, usize) {
    let (mut sum, mut n) = (0.0f64, 0usize);
    observe_script((name, SensorKind::Tof, seed), (true, None), 3, cfg, |_, truth, obs| {
        for h in &truth.hands {
            for (_, tp) in h.scored_tips() {
                let near = obs.iter().flat_map(|o| &o.hand.tips).map(|t| t.pos_mm).min_by(|a, b| {
                    let d = |q: &[f32; 3]| (0..3).map(|i| (q[i] as f64 - tp[i]).powi(2)).sum::<f64>();
                    d(a).total_cmp(&d(b))
                });
                let Some(q) = near else { continue };
                let e: Vec<f64> = (0..3).map(|i| q[i] as f64 - tp[i]).collect();
                if e.iter().map(|x| x * x).sum::<f64>().sqrt() > 10.0 {
                    continue;
                }
                let len = (tp[0] * tp[0] + tp[1] * tp[1] + tp[2] * tp[2]).sqrt();
                sum += (0..3).map(|i| e[i] * tp[i] / len).sum::<f64>();
                n += 1;
            }
        }
    });
    (sum / n.max(1) as f64, n)
}

#[test]
fn tips_are_reported_at_the_fingertip_not_its_front_surface() {
    // The nearest reading on a rounded fingertip lies in front of the tip's extreme point,
    // which sits on the silhouette at about the depth of the finger's axis: without the
    // correction the tips come out nearer the sensor than the truth.
    let raw = ray_bias("counting", 21, FingertipConfig { tip_depth_mm: 0.0, ..FingertipConfig::default() });
    let fixed = ray_bias("counting", 21, FingertipConfig::default());
    eprintln!(
        "mean error along the viewing ray: {:.2} mm uncorrected ({} tips), {:.2} mm corrected ({} tips)",
        raw.0, raw.1, fixed.0, fixed.1
    );
    assert!(raw.1 > 100 && fixed.1 > 100, "too few tips matched: {} and {}", raw.1, fixed.1);
    // Measured: -3.22 mm uncorrected and -1.25 corrected on the full grid; -3.23 and -1.26
    // with the quincunx some of this hand's frames are on. The correction removes well over
    // half of the bias.
    assert!(raw.0 < -1.5, "uncorrected tips lie {:.2} mm along the ray", raw.0);
    assert!(fixed.0.abs() < 0.45 * raw.0.abs(), "corrected tips lie {:.2} mm along the ray, uncorrected {:.2}", fixed.0, raw.0);
}

#[test]
fn a_small_far_fist_keeps_its_palm_off_the_forearm() {
    // A small hand (0.8) closing to a fist 1.05 m from a Kinect, its forearm reaching back to
    // an elbow wider than the fist. The palm window then reaches the forearm, and without
    // the fist's own window the palm is found there, 80-100 mm down the arm (in most of the
    // frames when the segmentation kept 20 mm more forearm). Open hands keep their palm.
    let palm_err = |cfg: FingertipConfig| {
        let (mut fist, mut fist_off, mut open, mut open_off) = (0, 0, 0, 0);
        observe_script(("grasp", SensorKind::Kinect, 3825), (true, Some(0.8)), 1, cfg, |_, truth, obs| {
            let Some(h) = truth.hands.first() else { return };
            let (Some(ext), Some(p)) = (h.extended, h.palm_estimate()) else { return };
            if obs.len() != 1 {
                return;
            }
            let q = obs[0].hand.palm_mm;
            let off = ((q[0] as f64 - p[0]).powi(2) + (q[1] as f64 - p[1]).powi(2)).sqrt() > 50.0;
            match ext.iter().filter(|&&x| x).count() {
                0 => (fist, fist_off) = (fist + 1, fist_off + off as usize),
                5 => (open, open_off) = (open + 1, open_off + off as usize),
                _ => {}
            }
        });
        (fist, fist_off, open, open_off)
    };
    // Links between surfaces (`surface_jump_mm`) take part in the case too: without the
    // fist's window the palm is off in 20 of 91 fist frames, and in 52 without the surface
    // rule as well. The case is measured with neither.
    let on = palm_err(FingertipConfig::default());
    let off = palm_err(FingertipConfig { fist_palm_back_mm: 0.0, surface_jump_mm: 0.0, ..FingertipConfig::default() });
    eprintln!("(fist frames, palm off by 50 mm, open frames, off): with the fist window {on:?}, without it and the surface rule {off:?}");
    assert!(on.0 >= 20, "fist frames {}", on.0);
    assert!(off.1 * 3 >= off.0, "the case this guards: without, the palm is off in {} of {} fist frames", off.1, off.0);
    assert!(on.1 * 5 <= on.0, "palm off in {} of {} fist frames", on.1, on.0);
    assert!(on.3 <= off.3, "open hands: palm off in {} frames, {} without", on.3, off.3);
}

#[test]
fn a_wide_forearm_does_not_raise_the_prominence_above_a_short_finger() {
    // Measured on a small hand (0.85) at 400 mm whose forearm, seen obliquely, measured wider
    // than its palm: 4 forearm half-widths asked 112 mm of every finger, and its ring and
    // little fingers (110 mm) were lost. The cap of 4 palm radii asks 106 mm.
    let split = |arm: Option<f32>| palm::Split {
        centre: 0,
        radius_mm: 26.4,
        arm_dir: None,
        wrist: None,
        arm_radius_mm: arm,
        far_node: None,
        front_radius_mm: 0.0,
        partial: false,
    };
    let cfg = FingertipConfig::default();
    let uncapped = FingertipConfig { prominence_palm_cap: 0.0, ..cfg };
    assert!((reject::prominence_mm(&uncapped, &split(Some(28.0))) - 112.0).abs() < 1e-3);
    assert!((reject::prominence_mm(&cfg, &split(Some(28.0))) - 105.6).abs() < 1e-3);
    // A forearm narrower than that keeps its own limit, and without one the palm's holds.
    assert!((reject::prominence_mm(&cfg, &split(Some(20.0))) - 80.0).abs() < 1e-3);
    assert!((reject::prominence_mm(&cfg, &split(None)) - 0.9 * 26.4).abs() < 1e-3);
}

#[test]
fn a_hand_held_beside_the_body_shows_its_fingers() {
    // The hand of `segment::tests::hand_beside_the_body`: followed up to the far cut near the
    // body, its palm lies 15 mm in front of that cut, its fingers 20-45 mm. One hand, its four fingertips, and the
    // palm on the palm.
    let (f, _) = crate::segment::tests::hand_beside_the_body();
    let k = crate::depth::Intrinsics::TOF_320X240;
    let mut seg = Segmenter::new(SegmentConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    seg.run(&f, &k, &mut sgm);
    assert_eq!(sgm.blobs.len(), 1);
    // With the sensor's minimum range known too (150 mm; the hand reads 615-645 mm): the
    // same. The rule judges only a hand that reaches the range. (Taking the hand's own
    // nearest reading for the range loses these four tips: fingertips at one depth beside
    // readings the sensor gives nothing for look like a hole's rims.)
    for sensor_min_mm in [0.0, 150.0] {
        let mut det = Detector::new(FingertipConfig { sensor_min_mm, ..Default::default() });
        let mut obs: Vec<HandObservation> = Vec::new();
        let mut n = 0;
        det.run(&sgm, f.depth_mm(), &k, &sgm.blobs[0], &mut obs, &mut n);
        assert_eq!(n, 1, "one hand");
        let o = &obs[0];
        assert!((60.0..90.0).contains(&o.hand.palm_px[0]) && (105.0..135.0).contains(&o.hand.palm_px[1]), "palm at {:?}", o.hand.palm_px);
        let mut rows: Vec<f32> = o.hand.tips.iter().filter(|t| t.px[0] < 42.0).map(|t| t.px[1]).collect();
        rows.sort_by(f32::total_cmp);
        assert_eq!(rows.len(), 4, "tips {:?}", o.hand.tips.iter().map(|t| t.px).collect::<Vec<_>>());
        for (r, y0) in rows.iter().zip([106.0, 114.0, 122.0, 130.0]) {
            assert!((r - (y0 + 2.0)).abs() <= 3.0, "fingertip rows {rows:?}");
        }
    }
}

/// Over every `step`-th frame of `script` with one hand observed: (frames, frames whose
/// palm lies more than 50 mm (in x and y) from the truth's).
fn palm_off(script: (&str, SensorKind, u64), scale: f32, step: usize, cfg: FingertipConfig) -> (usize, usize) {
    palm_off_on(SegmentConfig::default(), script, scale, step, cfg, 50.0)
}

/// `palm_off` with segmentation settings `seg_cfg` and a palm off by more than `limit_mm`.
fn palm_off_on(
    seg_cfg: SegmentConfig,
    script: (&str, SensorKind, u64),
    scale: f32,
    step: usize,
    cfg: FingertipConfig,
    limit_mm: f64,
) -> (usize, usize) {
    let (mut n, mut off) = (0, 0);
    observe_script_on(seg_cfg, script, (true, Some(scale)), step, cfg, |_, truth, obs| {
        let Some(p) = truth.hands.first().and_then(|h| h.palm_estimate()) else { return };
        if truth.hands.len() != 1 || obs.len() != 1 {
            return;
        }
        let q = obs[0].hand.palm_mm;
        n += 1;
        off += (((q[0] as f64 - p[0]).powi(2) + (q[1] as f64 - p[1]).powi(2)).sqrt() > limit_mm) as usize;
    });
    (n, off)
}

#[test]
fn the_palm_window_does_not_reach_the_forearm_beyond_the_wrist() {
    // A hand (0.9) pushed to 230 mm of the sensor, its forearm running off the image: the
    // forearm near the image border is as far from the arm's exit as a palm and wider, so
    // without the reach test the palm is found there, more than 50 mm from the truth, in
    // 11 of 136 frames (0 with it).
    let script = ("push", SensorKind::Tof, 27);
    let on = palm_off(script, 0.9, 2, FingertipConfig::default());
    // The forearm there lies beside the hand's edge in the image, deeper: with the edges
    // between surfaces left out (`surface_jump_mm`) the palm is off in none of them even
    // without the reach test. The case is measured with neither.
    let off = palm_off(script, 0.9, 2, FingertipConfig { palm_reach_mm: 0.0, surface_jump_mm: 0.0, ..FingertipConfig::default() });
    let surface_only = palm_off(script, 0.9, 2, FingertipConfig { palm_reach_mm: 0.0, ..FingertipConfig::default() });
    eprintln!(
        "(frames, palm off by 50 mm): with the reach test {on:?}, without it {surface_only:?}, without it and the surface rule {off:?}"
    );
    assert!(surface_only.1 <= 2, "the surface rule alone: palm off in {} of {} frames", surface_only.1, surface_only.0);
    assert!(on.0 >= 100, "frames with one hand {}", on.0);
    assert!(off.1 >= 6, "the case this guards: without, the palm is off in {} of {} frames", off.1, off.0);
    assert!(on.1 <= 2, "palm off in {} of {} frames", on.1, on.0);
}

#[test]
fn the_palm_radius_does_not_grow_with_the_grid_stride() {
    // The same frames on the default lattice (grid stride 2 px at these depths) and on a
    // 3-px one: the palm radii agree, where counting cells to the nearest outside cell
    // measured the coarser grid's a third of a cell wider (the grid's nodes sit on the
    // lattice, the hand's edge between them).
    let radii = |lattice_px: usize| {
        let mut r = Vec::new();
        let seg = SegmentConfig { lattice_px, ..Default::default() };
        observe_script_on(seg, ("counting", SensorKind::Clean, 4), (true, Some(1.0)), 4, FingertipConfig::default(), |_, _, obs| {
            r.push(obs.first().map(|o| (o.hand.facts.palm_radius_mm, o.hand.palm_mm[2])));
        });
        r
    };
    let (fine, coarse) = (radii(2), radii(3));
    let k = crate::depth::Intrinsics::TOF_320X240;
    let (mut ratio, mut old_ratio, mut n) = (0.0f64, 0.0f64, 0);
    for (a, b) in fine.iter().zip(&coarse) {
        let (Some((ra, _)), Some((rb, zb))) = (a, b) else { continue };
        ratio += (rb / ra) as f64;
        // The coarse grid's radius as the cell count gave it: one pixel (stride 3 less 2) wider.
        old_ratio += ((rb + zb / k.fx as f32) / ra) as f64;
        n += 1;
    }
    assert!(n >= 20, "frames with a hand on both lattices: {n}");
    let (ratio, old_ratio) = (ratio / n as f64, old_ratio / n as f64);
    eprintln!("palm radius, lattice 3 over lattice 2: {ratio:.3} (counting cells: {old_ratio:.3}), {n} frames");
    assert!((ratio - 1.0).abs() < 0.03, "lattice 3 over lattice 2: {ratio:.3}");
}

#[test]
fn fingers_reaching_in_from_the_border_give_their_tips() {
    // Two fingers reaching 50 and 40 px (73 and 58 mm) into the image from its left border,
    // their hand outside it: each partial blob gives one tip, at its finger's end, and is
    // marked partial.
    let f = crate::segment::tests::fingers_from_the_border(0);
    let k = crate::depth::Intrinsics::TOF_320X240;
    let mut seg = Segmenter::new(SegmentConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    seg.run(&f, &k, &mut sgm);
    assert_eq!(sgm.blobs.len(), 2);
    let mut det = Detector::new(FingertipConfig::default());
    let mut obs: Vec<HandObservation> = Vec::new();
    let mut n = 0;
    for b in sgm.blobs.clone() {
        det.run(&sgm, f.depth_mm(), &k, &b, &mut obs, &mut n);
    }
    assert_eq!(n, 2, "two partial hands");
    let mut ends: Vec<[f32; 2]> = obs[..n].iter().flat_map(|o| o.hand.tips.iter().map(|t| t.px)).collect();
    ends.sort_by(|a, b| a[1].total_cmp(&b[1]));
    assert!(
        obs[..n].iter().all(|o| o.hand.facts.partial && o.hand.tips.len() == 1),
        "{:?}",
        obs[..n].iter().map(|o| (o.hand.facts.partial, o.hand.tips.len())).collect::<Vec<_>>()
    );
    // At the square end of each finger (a corner of it is as far as its middle).
    for (e, (x, y0)) in ends.iter().zip([(49.0, 60.0), (39.0, 100.0)]) {
        assert!((e[0] - x).abs() <= 3.0 && e[1] >= y0 && e[1] <= y0 + 10.0, "tips at {ends:?}");
    }
}

/// A body 700 mm away, and at 350 mm a finger 14 px wide whose axis runs through each of
/// `axis` in turn (pixels), clipped by the image: only its part inside the image is seen.
fn finger_at_the_right_border(axis: &[(f32, f32)]) -> DepthFrame {
    let (w, h) = (320usize, 240usize);
    let mut f = DepthFrame::new(w as u32, h as u32, 1.0);
    for y in 20..240 {
        for x in 100..300 {
            f.raw[y * w + x] = 700;
        }
    }
    for y in 0..h {
        for x in 0..w {
            let p = (x as f32, y as f32);
            let near = axis.windows(2).any(|s| {
                let (a, b) = (s[0], s[1]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy) <= 7.0
            });
            if near {
                f.raw[y * w + x] = 350;
            }
        }
    }
    f
}

fn partial_tips(f: &DepthFrame) -> Vec<[f32; 2]> {
    let k = crate::depth::Intrinsics::TOF_320X240;
    let mut sgm = crate::segment::Segmentation::default();
    Segmenter::new(SegmentConfig::default()).run(f, &k, &mut sgm);
    assert_eq!(sgm.blobs.len(), 1, "one blob: {:?}", sgm.blobs);
    assert!(sgm.blobs[0].partial, "{:?}", sgm.blobs[0]);
    let mut det = Detector::new(FingertipConfig::default());
    let (mut obs, mut n) = (Vec::new(), 0);
    det.run(&sgm, f.depth_mm(), &k, &sgm.blobs[0].clone(), &mut obs, &mut n);
    obs[..n].iter().flat_map(|o| o.hand.tips.iter().map(|t| t.px)).collect()
}

#[test]
fn a_finger_lying_along_the_border_gives_its_tip() {
    // The finger's root lies off the image to the right; it runs up and left into it, its
    // side along the border for most of its length. From the middle of its border the tip
    // is nearer than the 45 mm a partial blob's tip must lie from its entry, and no tip is
    // found (checked by searching from there); from the entry's far end it is found.
    let tips = partial_tips(&finger_at_the_right_border(&[(326.0, 95.0), (310.0, 46.0)]));
    assert_eq!(tips.len(), 1, "tips {tips:?}");
    let d = (tips[0][0] - 306.0).hypot(tips[0][1] - 40.0);
    assert!(d <= 5.0, "tip at {:?}, {d:.1} px from the finger's end", tips[0]);
    // A finger whose end runs off the image again, through a strip of the border's last
    // column (narrower than the lattice, which has no point there), has no tip in the image:
    // its border lies on both sides of its far point.
    let mut f = finger_at_the_right_border(&[(326.0, 150.0), (310.0, 118.0)]);
    for y in 95..118 {
        f.raw[y * 320 + 319] = 350;
    }
    let tips = partial_tips(&f);
    assert!(tips.is_empty(), "tips {tips:?}");
}

#[test]
fn a_hand_nearer_than_the_sensor_measures_gives_no_tips_on_its_holes_rims() {
    // A push that brings the hand inside the time-of-flight sensor's 150 mm minimum range:
    // the sensor drops the nearest parts of the hand, and the holes' rims read 150-158 mm.
    // Their far ends are no fingertips. (Per frame: truth tips, found, and output tips more
    // than 10 mm from every truth tip.)
    let count = |cfg: FingertipConfig| {
        let (mut truth_n, mut hit, mut wrong, mut near_frames) = (0, 0, 0, 0);
        observe_script(("push", SensorKind::Tof, 25901), (true, Some(0.8)), 2, cfg, |_, truth, obs| {
            let tips: Vec<[f64; 3]> = truth.hands.iter().flat_map(|h| h.scored_tips().map(|(_, p)| p)).collect();
            let d = |q: [f32; 3], p: [f64; 3]| {
                ((q[0] as f64 - p[0]).powi(2) + (q[1] as f64 - p[1]).powi(2) + (q[2] as f64 - p[2]).powi(2)).sqrt()
            };
            let found: Vec<[f32; 3]> = obs.iter().flat_map(|o| o.hand.tips.iter().map(|t| t.pos_mm)).collect();
            truth_n += tips.len();
            hit += tips.iter().filter(|&&p| found.iter().any(|&q| d(q, p) < 10.0)).count();
            wrong += found.iter().filter(|&&q| tips.iter().all(|&p| d(q, p) >= 10.0)).count();
            near_frames += obs.iter().any(|o| o.candidates.iter().any(|c| c.verdict == Verdict::TooNear)) as usize;
        });
        (truth_n, hit, wrong, near_frames)
    };
    let (truth_n, hit, wrong, near) = count(FingertipConfig { sensor_min_mm: 150.0, ..Default::default() });
    let (_, hit_off, wrong_off, near_off) = count(FingertipConfig::default());
    eprintln!(
        "truth {truth_n}: found {hit} (rule off {hit_off}), wrong {wrong} (off {wrong_off}), frames with a rim {near} (off {near_off})"
    );
    assert_eq!(near_off, 0);
    assert!(near >= 10, "frames with a rim: {near}");
    // A range the hand's readings contradict (1 m: the hand reads 150-600 mm) judges nothing.
    let (_, hit_bad, wrong_bad, near_bad) = count(FingertipConfig { sensor_min_mm: 1000.0, ..Default::default() });
    assert_eq!((hit_bad, wrong_bad, near_bad), (hit_off, wrong_off, 0));
    // Measured: 18 wrong against 50; 318 of 334 found against 330. The tips it costs lie at
    // the range's edge, their caps partly dropped: they read like the rims. (Tracked, the
    // recall of the script's whole sequence, `eval`, is the same with and without the rule.)
    assert!(wrong * 2 <= wrong_off, "wrong tips: {wrong}, with the rule off {wrong_off}");
    assert!(hit + truth_n / 20 >= hit_off, "found {hit}, with the rule off {hit_off}");
}

#[test]
fn two_arms_never_share_a_palm() {
    // Two hands held together, thumbs touching, 1 m from a Kinect: one blob with two arms,
    // and the first arm's far end lies in the other hand: both arms' searches can lead to
    // the right hand's palm, and the tracker would hold that hand twice. Here 32 blobs with
    // two arms over the 30 frames looked at.
    let mut sensor = SensorModel::new(SensorKind::Kinect);
    let (script, v) = hands_held_together(74.0).randomised(9226, Some(0.9));
    sensor.noise_scale = v.noise_scale;
    let mut s = Synth::new(script, sensor, 9226).expect("synth");
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut seg = Segmenter::new(SegmentConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    let mut det = Detector::new(FingertipConfig::default());
    let mut obs: Vec<HandObservation> = Vec::new();
    let mut two_arms = 0;
    for i in (0..s.frames()).step_by(3) {
        s.render_frame(i, &mut d, &mut l, &mut p);
        let frame = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
        seg.run(&frame, &sensor.intrinsics, &mut sgm);
        let mut n = 0;
        for b in sgm.blobs.clone() {
            let n0 = n;
            det.run(&sgm, frame.depth_mm(), &sensor.intrinsics, &b, &mut obs, &mut n);
            two_arms += (det.arms.len() >= 2) as usize;
            for a in n0..n {
                for b in a + 1..n {
                    let dist = super::dist3(obs[a].hand.palm_mm, obs[b].hand.palm_mm);
                    assert!(
                        dist > obs[a].hand.facts.palm_radius_mm.max(obs[b].hand.facts.palm_radius_mm),
                        "frame {i}: palms {dist:.0} mm apart"
                    );
                }
            }
        }
    }
    eprintln!("blobs with two arms: {two_arms}");
    assert!(two_arms >= 1, "the case this guards: a blob with two arms");
}

/// Over consecutive frames of `script` with one hand observed: (pairs, median distance (mm,
/// in x and y) between the observed palm's motion and the truth's).
fn palm_jitter(script: (&str, SensorKind, u64), seg: SegmentConfig, cfg: FingertipConfig) -> (usize, f64) {
    let mut d = Vec::new();
    let mut last: Option<(usize, [f64; 3], [f32; 3])> = None;
    observe_script_on(seg, script, (true, None), 1, cfg, |i, truth, obs| {
        let p = truth.hands.first().and_then(|h| h.palm_estimate()).filter(|_| truth.hands.len() == 1 && obs.len() == 1);
        let Some(p) = p else {
            last = None;
            return;
        };
        let q = obs[0].hand.palm_mm;
        if let Some((_, p0, q0)) = last.filter(|l| l.0 + 1 == i) {
            let (dx, dy) = ((q[0] - q0[0]) as f64 - (p[0] - p0[0]), (q[1] - q0[1]) as f64 - (p[1] - p0[1]));
            d.push(dx.hypot(dy));
        }
        last = Some((i, p, q));
    });
    d.sort_by(f64::total_cmp);
    (d.len(), d.get(d.len() / 2).copied().unwrap_or(f64::NAN))
}

#[test]
fn the_reported_palm_moves_with_the_hand_not_between_grid_nodes() {
    // The distance transform's maximum is a plateau of nodes; its argmax hops between them
    // from frame to frame. The plateau's weighted mean moves with the hand. Median
    // frame-to-frame error of the palm's motion (plateau mean / the
    // maximum's node), on the 2-px lattice: swipe 1.14 / 2.84 mm, Kinect grasp 1.67 / 3.48
    // mm. On the default 3-px lattice the swipe's is 1.64 / 3.79 mm; the grasp's, a hand held
    // still while it closes, 1.94 / 0.50 mm: the coarser grid's maximum stays on one node,
    // while the plateau's mean follows the closing fingers.
    let (l2, l3) = (SegmentConfig { lattice_px: 2, ..Default::default() }, SegmentConfig::default());
    for (script, seg) in [(("swipe", SensorKind::Tof, 5), l3), (("swipe", SensorKind::Tof, 5), l2), (("grasp", SensorKind::Kinect, 7), l2)]
    {
        let on = palm_jitter(script, seg, FingertipConfig::default());
        let off = palm_jitter(script, seg, FingertipConfig { palm_point_radii: 0.0, ..FingertipConfig::default() });
        eprintln!("{script:?} palm jitter (pairs, median mm): plateau mean {on:?}, the maximum's node {off:?}");
        assert!(on.0 >= 150 && on.0 == off.0, "frame pairs with one hand: {} and {}", on.0, off.0);
        assert!(on.1 < 0.8 * off.1, "{script:?}: median palm jitter {:.2} mm, the maximum's node alone {:.2} mm", on.1, off.1);
    }
}

#[test]
fn on_the_coarse_lattice_the_palm_is_the_first_of_two_maxima() {
    // A hand pushed towards the sensor, on the 3-px lattice: the palm window's radius profile
    // has two nearly equal maxima, the palm and, further back, the wrist seen obliquely. The
    // wider one is often the wrist; the first behind the hand's far end is the palm.
    let count = |palm_first: f32| {
        let seg = SegmentConfig { lattice_px: 3, ..Default::default() };
        let cfg = FingertipConfig { palm_first, ..FingertipConfig::default() };
        palm_off_on(seg, ("push", SensorKind::Tof, 9901), 0.9, 1, cfg, 17.0)
    };
    // Off by more than 17 mm in 16 of 304 frames with the first maximum, in 40 with the
    // widest (a folded thumb then lies outside the fist sphere
    // and is taken for a tip).
    let (first, widest) = (count(0.9), count(0.0));
    eprintln!("(frames, palm off by 17 mm): first maximum {first:?}, widest {widest:?}");
    assert!(first.0 >= 250 && first.0 == widest.0, "frames with one hand: {} and {}", first.0, widest.0);
    assert!(widest.1 >= 25, "the case this guards: the widest maximum is off in {} frames", widest.1);
    assert!((first.1 as f64) <= 0.6 * widest.1 as f64, "palm off in {} frames, {} with the widest", first.1, widest.1);
}

/// `script_tips` with the default configuration and with `without` (a rule turned off),
/// both printed.
fn with_and_without(script: &str, seed: u64, scale: f32, without: FingertipConfig) -> ((f64, f64), (f64, f64)) {
    let on = script_tips(script, seed, scale, FingertipConfig::default());
    let off = script_tips(script, seed, scale, without);
    eprintln!("{script} script (seed {seed}): recall/precision with the rule {on:?}, without {off:?}");
    (on, off)
}

/// Recall and precision of the tips (within 10 mm of a scored truth tip) on every third
/// frame of time-of-flight `script` with `cfg`.
fn script_tips(script: &str, seed: u64, scale: f32, cfg: FingertipConfig) -> (f64, f64) {
    let (mut truth_n, mut hit, mut dets, mut good) = (0usize, 0usize, 0usize, 0usize);
    observe_script((script, SensorKind::Tof, seed), (true, Some(scale)), 3, cfg, |_, truth, obs| {
        let tips: Vec<[f32; 3]> = obs.iter().flat_map(|o| o.hand.tips.iter().map(|t| t.pos_mm)).collect();
        let scored: Vec<[f64; 3]> = truth.hands.iter().flat_map(|h| h.scored_tips().map(|(_, p)| p)).collect();
        let d =
            |q: [f32; 3], p: [f64; 3]| ((q[0] as f64 - p[0]).powi(2) + (q[1] as f64 - p[1]).powi(2) + (q[2] as f64 - p[2]).powi(2)).sqrt();
        truth_n += scored.len();
        hit += scored.iter().filter(|&&p| tips.iter().any(|&q| d(q, p) < 10.0)).count();
        dets += tips.len();
        good += tips.iter().filter(|&&q| scored.iter().any(|&p| d(q, p) < 10.0)).count();
    });
    (hit as f64 / truth_n.max(1) as f64, good as f64 / dets.max(1) as f64)
}

#[test]
fn a_palm_cut_by_the_image_edge_still_gives_the_fingers_tips() {
    // A large hand (scale 1.2) moved to the image's edges: in some frames the palm is
    // outside it and only fingers and forearm are seen.
    let (on, off) = with_and_without("edge", 15904, 1.2, FingertipConfig { edge_palm_min_mm: 0.0, ..Default::default() });
    assert!(on.0 >= off.0 + 0.02, "recall {:.3} with the rule, {:.3} without", on.0, off.0);
    assert!(on.1 >= off.1 - 0.01, "precision {:.3} with the rule, {:.3} without", on.1, off.1);
}

#[test]
fn a_thumb_held_up_beside_the_hand_is_no_wrist_point() {
    // Two hands held up, thumbs pointing up beside them: a thumb's path leaves the palm at
    // its base, next to the wrist, and goes deeper there, so its wrist penalty (eq. 3.9) can
    // pass the threshold; but the thumb ends on the far side of the palm centre from the arm.
    let (on, off) = with_and_without("two-hands", 12900, 0.8, FingertipConfig { wrist_arm_side: false, ..Default::default() });
    assert!(on.0 >= off.0 + 0.005, "recall {:.3} with the rule, {:.3} without", on.0, off.0);
    assert!(on.1 >= off.1 - 0.005, "precision {:.3} with the rule, {:.3} without", on.1, off.1);
}

#[test]
fn a_hand_pushed_inside_the_sensors_minimum_range_gives_no_tips() {
    // The push script brings the hand nearer than the time-of-flight model's 150 mm: its
    // middle reads as no depth, and the rim of valid pixels left around the hole and along
    // the forearm measures a "palm" 7-10 mm wide, whose extrema were reported as tips.
    // Measured: on the full grid 0.876 with the floor and 0.851 without; on the quincunx,
    // which this hand's nearness brings, 0.895 and 0.876.
    let (on, off) = with_and_without("push", 17901, 0.9, FingertipConfig { min_palm_mm: 0.0, ..Default::default() });
    assert!(on.1 >= off.1 + 0.015, "precision {:.3} with the floor, {:.3} without", on.1, off.1);
    assert!(on.0 >= off.0 - 0.002, "recall {:.3} with the floor, {:.3} without", on.0, off.0);
}

/// A 320x240 time-of-flight frame at 300 mm holding the lattice points `inside` gives true
/// for (on the 3-px lattice, each as its 3x3 pixels), segmented in a fixed volume, and the
/// detector after running on its blob.
fn lattice_blob(inside: impl Fn(u32, u32) -> bool) -> Detector {
    lattice_blob_with(inside, FingertipConfig::default()).0
}

/// `lattice_blob` with `cfg`, and the hands it observed.
fn lattice_blob_with(inside: impl Fn(u32, u32) -> bool, cfg: FingertipConfig) -> (Detector, Vec<HandObservation>) {
    depth_blob(|x, y| if inside(x, y) { 300 } else { 0 }, &[], 620.0, cfg)
}

/// A 320x240 frame of the time-of-flight model whose lattice point (x, y) reads `depth(x, y)`
/// (mm, 0 for none; each point as its 3x3 pixels), plus single pixels at `specks` reading
/// 300 mm, segmented in a fixed volume (100 mm to `far_mm`) into one blob, and the detector
/// with `cfg` after running on it, with the hands it observed.
fn depth_blob(
    depth: impl Fn(u32, u32) -> u16,
    specks: &[(u32, u32)],
    far_mm: f32,
    cfg: FingertipConfig,
) -> (Detector, Vec<HandObservation>) {
    let (w, h) = (320u32, 240u32);
    let k = crate::depth::Intrinsics { fx: 241.42, fy: 241.42, cx: 160.0, cy: 120.0 };
    let mut f = DepthFrame::new(w, h, 1.0);
    for v in 0..h {
        for u in 0..w {
            let z = depth((u + 1) / 3, (v + 1) / 3);
            f.raw[(v * w + u) as usize] = if z == 0 && specks.contains(&(u, v)) { 300 } else { z };
        }
    }
    let seg_cfg =
        SegmentConfig { mode: crate::segment::SegmentMode::Volume, volume_near_mm: 100.0, volume_far_mm: far_mm, ..Default::default() };
    let mut seg = Segmenter::new(seg_cfg);
    let mut sgm = crate::segment::Segmentation::default();
    seg.run(&f, &k, &mut sgm);
    assert_eq!(sgm.blobs.len(), 1, "one blob: {:?}", sgm.blobs);
    let mut det = Detector::new(cfg);
    let (mut obs, mut n) = (Vec::new(), 0);
    det.run(&sgm, f.depth_mm(), &k, &sgm.blobs[0].clone(), &mut obs, &mut n);
    obs.truncate(n);
    (det, obs)
}

#[test]
fn a_strip_one_point_wide_running_between_quincunx_nodes_still_joins_the_blob() {
    // Block A runs off the image's bottom (the arm's exit); block B is joined to it by a
    // diagonal strip one lattice point wide. At 300 mm the grid is a quincunx, whose nodes
    // are the points with an even column + row: a strip of odd points would have none, and B
    // would be cut off from the exit (or reached the long way round), but its points are
    // nodes too.
    let block_a = |x: u32, y: u32| (10..=29).contains(&x) && y >= 40;
    let block_b = |x: u32, y: u32| (50..=69).contains(&x) && (10..=29).contains(&y);
    for row0 in [39, 40] {
        let strip = |x: u32, y: u32| (30..50).contains(&x) && x + y == 30 + row0;
        let det = lattice_blob(|x, y| block_a(x, y) || block_b(x, y) || strip(x, y));
        let g = &det.grid;
        assert!(g.quincunx, "a blob at 300 mm is on the quincunx");
        let cut_off = g.node_exit_dist.iter().filter(|d| !d.is_finite()).count();
        assert_eq!(cut_off, 0, "strip from row {row0}: {cut_off} of {} nodes cut off from the exit", g.node_pos.len());
        // B's far corner is reached along the strip: up A, along the strip, across B (mm).
        let far = g.node_exit_dist.iter().copied().fold(0.0f32, f32::max);
        let mm_per_point = 3.0 * 300.0 / 241.42;
        let straight = (40.0 + 20.0 * std::f32::consts::SQRT_2 + 40.0) * mm_per_point;
        assert!(
            far < 1.2 * straight,
            "strip from row {row0}: the far corner lies {far:.0} mm from the exit, the path along the strip about {straight:.0}"
        );
        // About half the points are nodes.
        let points = (20 * 40 + 20 * 20 + 20) as f32;
        let share = g.node_pos.len() as f32 / points;
        assert!((0.45..0.6).contains(&share), "{} nodes for {points} points", g.node_pos.len());
    }
}

#[test]
fn a_gap_one_lattice_point_wide_parts_two_fingers_on_the_quincunx() {
    // Two fingers side by side, one lattice column (column 28) between them, joined below
    // row 60 by a palm that runs off the image's bottom.
    let det = lattice_blob(|x, y| ((20..=36).contains(&x) && x != 28 && y >= 20) || ((20..=36).contains(&x) && y > 60));
    let g = &det.grid;
    assert!(g.quincunx, "a hand at 300 mm is on the quincunx");
    let (gap_px, base_px) = (28.0 * 3.0, 60.0 * 3.0);
    for (i, nb) in g.node_nbr.iter().enumerate() {
        for &v in nb {
            let (a, b) = (g.node_px[i], g.node_px[v as usize]);
            let across = (a[0] - gap_px) * (b[0] - gap_px) < 0.0;
            assert!(!(across && a[1] < base_px && b[1] < base_px), "an edge from {a:?} to {b:?} crosses the gap");
        }
    }
}

#[test]
fn a_near_hand_on_the_quincunx_finds_its_tips_as_on_the_full_grid() {
    // The grasp script's hand, 340 mm from the sensor, has half the nodes on the quincunx.
    // The grids are compared without the curling-finger rule (`curl_path_ratio`): it
    // measures surface paths, and the quincunx's sparser nodes shorten the path over a
    // curled finger (ratios 1.3-1.4 where the full grid gives 1.5 and more), so the rule
    // removes fewer of the closing hand's knuckles there.
    let no_curl = FingertipConfig { curl_path_ratio: 0.0, curl_path_ratio_quincunx: 0.0, ..Default::default() };
    let (on, off) = with_and_without("grasp", 12902, 1.0, FingertipConfig { quincunx_mm: 0.0, ..no_curl });
    let quincunx = script_tips("grasp", 12902, 1.0, no_curl);
    eprintln!("quincunx without the curling-finger rule {quincunx:?}");
    assert!(quincunx.0 >= off.0 - 0.01, "recall {:.3} on the quincunx, {:.3} on the full grid", quincunx.0, off.0);
    assert!(quincunx.1 >= off.1 - 0.01, "precision {:.3} on the quincunx, {:.3} on the full grid", quincunx.1, off.1);
    // The rule, on the quincunx's ratio, still removes knuckles and no extended finger.
    assert!(on.1 > quincunx.1 && on.0 >= quincunx.0 - 0.01, "with the rule {on:?}, without {quincunx:?}");
}

#[test]
fn a_strip_too_thin_for_a_forearm_does_not_measure_the_hand() {
    // A palm-sized block whose "arm" is a strip two lattice points wide running off the
    // image's bottom: its half-width, a few millimetres, is no forearm's, and the fist
    // sphere and the neck limits would shrink with it.
    let shape = |x: u32, y: u32| ((20..=50).contains(&x) && (10..=40).contains(&y)) || ((34..=35).contains(&x) && y > 40);
    let (_, on) = lattice_blob_with(shape, FingertipConfig::default());
    let (_, off) = lattice_blob_with(shape, FingertipConfig { arm_palm_min: 0.0, ..Default::default() });
    assert_eq!((on.len(), off.len()), (1, 1), "one hand each");
    let strip = off[0].arm_radius_mm.expect("the strip is measured without the rule");
    assert!(
        strip < 0.25 * off[0].hand.facts.palm_radius_mm,
        "strip half-width {strip:.1} mm, palm {:.1} mm",
        off[0].hand.facts.palm_radius_mm
    );
    assert_eq!(on[0].arm_radius_mm, None, "with the rule the palm measures the hand");
}

#[test]
fn a_stray_reading_in_the_gap_between_two_fingers_does_not_join_them() {
    // Two fingers side by side, one lattice column (28) between them, joined below row 60
    // by a palm that runs off the image's bottom; one pixel in the gap, at a lattice point,
    // reads as the fingers do (a Kinect's stray return).
    let shape = |x: u32, y: u32| ((20..=36).contains(&x) && x != 28 && y >= 20) || ((20..=36).contains(&x) && y > 60);
    // Whether the left finger reaches the right one above the palm.
    let crosses = |det: &Detector| {
        let g = &det.grid;
        let (gap_px, base_px) = (28.0 * 3.0, 60.0 * 3.0);
        let above = |i: usize| g.node_px[i][1] < base_px;
        let mut seen = vec![false; g.node_px.len()];
        let mut stack: Vec<usize> = (0..g.node_px.len()).filter(|&i| above(i) && g.node_px[i][0] < gap_px).collect();
        while let Some(i) = stack.pop() {
            if std::mem::replace(&mut seen[i], true) {
                continue;
            }
            if g.node_px[i][0] > gap_px {
                return true;
            }
            stack.extend(g.node_nbr[i].iter().map(|&v| v as usize).filter(|&v| above(v) && !seen[v]));
        }
        false
    };
    let flat = |x, y| if shape(x, y) { 300 } else { 0 };
    let (with, _) = depth_blob(flat, &[(84, 120)], 620.0, FingertipConfig::default());
    let (without, _) = depth_blob(flat, &[(84, 120)], 620.0, FingertipConfig { speck_mm: 0.0, ..Default::default() });
    assert!(crosses(&without), "without the rule the stray pixel joins the fingers");
    assert!(!crosses(&with), "with the rule no edge crosses the gap");
}

/// Over every `step`-th frame of built-in script `script`, randomised with its seed and
/// hand scale `scale`: the scored truth tips with an observed tip within 10 mm, and the
/// observed tips (`frame_tips`, summed).
fn tips_found(script: (&str, SensorKind, u64), scale: f32, step: usize, cfg: FingertipConfig) -> (usize, usize) {
    let (mut hit, mut out) = (0, 0);
    observe_script(script, (true, Some(scale)), step, cfg, |_, truth, obs| {
        let (_, h, o) = frame_tips(truth, obs);
        hit += h;
        out += o;
    });
    (hit, out)
}

#[test]
fn flying_pixels_at_a_far_fingers_side_are_no_fingertips() {
    // Two users' hands 60-75 cm from the time-of-flight camera: fingers 5-6 px wide, each
    // side of them lined with readings that mix finger and background (the renderer's
    // time-of-flight model, as real ones do). Such a reading lies 50-200 mm behind the
    // finger, so the graph's 3D edge to it made it the hand's furthest point: a false tip,
    // and often the true one next to it suppressed.
    let count = |cfg| tips_found(("two-users", SensorKind::Tof, 56905), 0.85, 4, cfg);
    let (hit_off, out_off) = count(FingertipConfig { flying_mm: 0.0, ..Default::default() });
    let (hit_on, out_on) = count(FingertipConfig::default());
    // Measured: 768 of 834 without the rule (66 false), 789 of 821 with it (32 false).
    let (false_off, false_on) = (out_off - hit_off, out_on - hit_on);
    assert!(3 * false_on <= 2 * false_off, "false tips: {false_off} without the rule, {false_on} with it");
    assert!(hit_on >= hit_off + 10, "tips found: {hit_off} without the rule, {hit_on} with it");
}

#[test]
fn a_strip_of_forearm_beside_a_hand_inside_the_minimum_range_gives_no_tips() {
    // A hand pushed to 110-170 mm from the time-of-flight camera, inside its 150 mm minimum
    // range: it reads as a hole, and beside it a strip of the forearm, 370-490 mm deep,
    // reaches the image's bottom edge and looks like a finger reaching in from there (a
    // partial blob). Its far end lies 100 mm deeper than where it enters the image.
    let count = |cfg: FingertipConfig| {
        let (mut hit, mut partial_out) = (0, 0);
        observe_script(("push", SensorKind::Tof, 41901), (true, Some(0.9)), 2, cfg, |_, truth, obs| {
            hit += frame_tips(truth, obs).1;
            // Tips of partial blobs more than 10 mm from every scored truth tip.
            let scored: Vec<[f32; 3]> =
                truth.hands.iter().flat_map(|h| h.scored_tips()).map(|(_, p)| [p[0] as f32, p[1] as f32, p[2] as f32]).collect();
            partial_out += obs
                .iter()
                .filter(|o| o.hand.facts.partial)
                .flat_map(|o| o.hand.tips.iter())
                .filter(|t| scored.iter().all(|&p| super::dist3(t.pos_mm, p) >= 10.0))
                .count();
        });
        (hit, partial_out)
    };
    let (hit_off, out_off) = count(FingertipConfig { piece_recede_mm: 0.0, ..Default::default() });
    let (hit_on, out_on) = count(FingertipConfig::default());
    // Measured: 369 tips found either way; 41 false tips on partial blobs without the
    // rule, 31 with it.
    assert!(out_on + 8 <= out_off, "false tips on partial blobs: {out_off} without the rule, {out_on} with it");
    assert!(hit_on >= hit_off, "tips found: {hit_off} without the rule, {hit_on} with it");
}

#[test]
fn tips_far_behind_a_hand_inside_the_minimum_range_are_on_its_arm() {
    // The push of the test above: where the hole's rim (150-170 mm) and the strip of
    // forearm behind it (370-490 mm) form one blob, the strip's end was a hand's tip.
    let count = |cfg| tips_found(("push", SensorKind::Tof, 41901), 0.9, 2, cfg);
    // The engine sets the range from the sequence's sensor.
    let (hit_off, out_off) = count(FingertipConfig { sensor_min_mm: 150.0, near_reach_mm: 0.0, ..Default::default() });
    let (hit_on, out_on) = count(FingertipConfig { sensor_min_mm: 150.0, ..Default::default() });
    // Measured: 361 of 409 tips true without the rule, 361 of 392 with it.
    assert!(out_on + 12 <= out_off, "tips: {out_off} without the rule, {out_on} with it");
    assert!(hit_on >= hit_off, "tips found: {hit_off} without the rule, {hit_on} with it");
}

#[test]
fn fingers_held_together_give_both_tips() {
    // A palm on a forearm that runs off the image's bottom, and two fingers 4 lattice points
    // wide that touch from the palm up to row 16 and part above it (column 24 empty), ending
    // at rows 5 and 8. The index's tip is about 70 mm round the fork from the middle
    // finger's, under the search's prominence (4 forearm half-widths, 96 mm): the search
    // alone finds one of them.
    let shape = |x: u32, y: u32| {
        let palm = (14..=38).contains(&x) && (30..=51).contains(&y);
        let arm = (20..=32).contains(&x) && y > 51;
        let middle = (25..=28).contains(&x) && y >= 5;
        let index = (20..=23).contains(&x) && y >= 8;
        let joined = x == 24 && y >= 16;
        palm || arm || ((middle || index || joined) && y < 30)
    };
    let (_, on) = lattice_blob_with(shape, FingertipConfig::default());
    let (_, off) = lattice_blob_with(shape, FingertipConfig { fused_ratio: 0.0, ..Default::default() });
    assert_eq!((on.len(), off.len()), (1, 1), "one hand each");
    let near = |o: &HandObservation, x: f32, y: f32| o.hand.tips.iter().any(|t| (t.px[0] - x).abs() < 8.0 && (t.px[1] - y).abs() < 8.0);
    let (index, middle) = ((21.5 * 3.0, 8.0 * 3.0), (26.5 * 3.0, 5.0 * 3.0));
    eprintln!(
        "tips with the rule {:?}, without {:?}",
        on[0].hand.tips.iter().map(|t| t.px).collect::<Vec<_>>(),
        off[0].hand.tips.iter().map(|t| t.px).collect::<Vec<_>>()
    );
    assert!(near(&off[0], middle.0, middle.1) && !near(&off[0], index.0, index.1), "without the rule only the middle finger's tip");
    assert!(near(&on[0], middle.0, middle.1) && near(&on[0], index.0, index.1), "with the rule both tips");
    assert_eq!(on[0].hand.tips.len(), 2, "and nothing else");
}

#[test]
fn a_deeper_part_of_the_arm_beside_the_hand_in_the_image_is_not_linked_to_it() {
    // A hand and forearm at 300 mm (lattice columns 20-36, off the image's bottom), and
    // beside them a strip (column 19) that joins them at row 40 and recedes 8 mm per lattice
    // row below it, to 612 mm at the bottom: one blob (each step along the strip is
    // continuous), two surfaces side by side.
    let depth = |x: u32, y: u32| match (x, y) {
        (20..=36, 20..) => 300,
        (19, 40..) => 300 + 8 * (y as u16 - 40),
        _ => 0,
    };
    let widest = |cfg: FingertipConfig| {
        let (det, _) = depth_blob(depth, &[], 700.0, cfg);
        let g = &det.grid;
        let mut step = 0.0f32;
        for (i, nb) in g.node_nbr.iter().enumerate() {
            for &v in nb {
                step = step.max((g.node_pos[i][2] - g.node_pos[v as usize][2]).abs());
            }
        }
        step
    };
    let on = widest(FingertipConfig::default());
    let off = widest(FingertipConfig { surface_jump_mm: 0.0, ..Default::default() });
    assert!(off > 200.0, "without the rule an edge spans {off:.0} mm of depth");
    // At most 100 mm plus 3% of the depth for each of the two lattice steps of the
    // quincunx's long links.
    assert!(on <= 100.0 + 2.0 * 0.03 * 612.0, "with the rule an edge spans {on:.0} mm of depth");
}

#[test]
fn exits_round_a_hole_in_the_hand_are_no_arm() {
    // A hand and forearm at 300 mm whose forearm runs back, 25 mm per lattice row, beyond
    // the volume's far end (450 mm) below row 56, and a dip in the palm, 25 mm deeper per
    // lattice point towards its centre (a knuckle bending away behind the cut), whose middle
    // lies beyond the far end: both leave exits long enough for an arm's.
    let depth = |x: u32, y: u32| {
        let r = (x as i32 - 27).abs().max((y as i32 - 32).abs());
        if (14..=40).contains(&x) && (15..=50).contains(&y) {
            300 + 25 * (8 - r).max(0) as u16
        } else if (20..=34).contains(&x) && y > 50 {
            300 + 25 * (y as u16 - 50)
        } else {
            0
        }
    };
    let arms = |cfg: FingertipConfig| {
        let (det, obs) = depth_blob(depth, &[], 450.0, cfg);
        (det.arms.len(), obs.iter().map(|o| o.arm_dir_px).collect::<Vec<_>>())
    };
    let (on, on_dirs) = arms(FingertipConfig::default());
    let (off, _) = arms(FingertipConfig { outline_arms: false, ..Default::default() });
    assert_eq!(off, 2, "without the rule the hole's rim is an arm too");
    assert_eq!(on, 1, "with the rule only the forearm is");
    let down = on_dirs.first().copied().flatten().is_some_and(|d| d[1] > 0.8);
    assert!(down, "the hand's arm runs down the image: {on_dirs:?}");
}

#[test]
fn a_deeper_strip_at_the_border_does_not_take_the_arms_exit() {
    // A hand and forearm at 300 mm running off the image's bottom (no exit across the cut),
    // and beside the forearm a strip one lattice point wide (column 19) that joins them at
    // row 40 and recedes 8 mm per row to 612 mm at the bottom: the deepest border point, but
    // no forearm's cross-section. The arm's exit is the forearm's.
    let depth = |x: u32, y: u32| {
        let palm = (14..=40).contains(&x) && (20..=45).contains(&y);
        let arm = (20..=34).contains(&x) && y > 45;
        if palm || arm {
            300
        } else if x == 19 && y >= 40 {
            300 + 8 * (y as u16 - 40)
        } else {
            0
        }
    };
    let (det, _) = depth_blob(depth, &[], 700.0, FingertipConfig::default());
    // Without the rule the band starts at the strip's end, and it is the only exit.
    let exit_z: Vec<f32> = det.sources.iter().map(|&s| det.grid.node_pos[s as usize][2]).collect();
    // (The strip's own border point stays an exit too: it is deeper than the band's floor.)
    assert!(exit_z.iter().filter(|&&z| z < 350.0).count() >= 3, "exits at depths {exit_z:?}");
}

#[test]
fn a_forearm_held_across_the_body_is_the_arm_not_a_finger() {
    // An open right hand, palm to the camera, its forearm held out sideways and down almost
    // parallel to the image (20° away from it: 90 mm of depth over its 270 mm), ending in
    // the image with nothing behind it but a wall 1 m back: the blob crosses no cut and no
    // border, and spans less depth than `floating_arm_depth_mm`. The real SR305 capture's
    // open palm has this frame. Its deepest nodes are the forearm's end, 300 mm from the
    // hand's far side: they are the arm's exit, and the hand shows its five fingers.
    use crate::hand::{HandPose, HandShape};
    use crate::synth::render::{Prim, Renderer, Scene, NO_HAND};
    let k = crate::depth::Intrinsics::TOF_320X240;
    let pose = HandPose {
        wrist_mm: nalgebra::Vector3::new(90.0, 20.0, 450.0),
        forearm_pitch: 20f32.to_radians(),
        forearm_yaw: 60f32.to_radians(),
        ..Default::default()
    };
    let geo = pose.geometry(&HandShape::default(), crate::depth::Side::Right);
    let mut scene = Scene { wall_z_mm: Some(1450.0), ..Default::default() };
    for c in &geo.capsules {
        scene.prims.push(Prim { a: c.a, b: c.b, radius: c.radius, part: c.part, hand: NO_HAND });
    }
    let mut r = Renderer::new(320, 240, k);
    r.render(&scene);
    let raw: Vec<u16> = r.depth.iter().map(|&z| if z.is_finite() { z.round() as u16 } else { 0 }).collect();
    let f = DepthFrame { width: 320, height: 240, raw, scale_mm: 1.0 };
    let tips: Vec<[f32; 3]> = [4usize, 8, 12, 16, 20].iter().map(|&j| geo.joints[j].into()).collect();
    let elbow: [f32; 3] = geo.elbow.into();
    let mut seg = Segmenter::new(SegmentConfig::default());
    let mut sgm = crate::segment::Segmentation::default();
    seg.run(&f, &k, &mut sgm);
    assert_eq!(sgm.blobs.len(), 1, "one blob");
    let b = sgm.blobs[0];
    assert!(b.exit_range.0 == b.exit_range.1 && b.z_max_mm - b.z_min_mm < 150.0, "a floating, shallow blob: {b:?}");
    let mut found = [0usize; 2];
    let mut at_elbow = [0usize; 2];
    for (run, floating_arm_length_mm) in [0.0, 300.0].into_iter().enumerate() {
        let mut det = Detector::new(FingertipConfig { floating_arm_length_mm, ..Default::default() });
        let mut obs: Vec<HandObservation> = Vec::new();
        let mut n = 0;
        det.run(&sgm, f.depth_mm(), &k, &b, &mut obs, &mut n);
        assert_eq!(n, 1, "one hand");
        let near = |a: [f32; 3], b: [f32; 3], mm: f32| super::dist3(a, b) < mm;
        found[run] = tips.iter().filter(|&&t| obs[0].hand.tips.iter().any(|o| near(o.pos_mm, t, 15.0))).count();
        at_elbow[run] = obs[0].hand.tips.iter().filter(|o| near(o.pos_mm, elbow, 60.0)).count();
    }
    eprintln!("fingertips found without / with the rule: {found:?}; tips at the forearm's end: {at_elbow:?}");
    assert_eq!((found[1], at_elbow[1]), (5, 0), "with the rule: {found:?} found, {at_elbow:?} at the forearm's end");
    assert!(found[0] < 5 || at_elbow[0] > 0, "without the rule the hand is read right too: the test shows nothing");
}

#[test]
fn a_hand_pushed_near_the_sensor_beside_its_forearm_keeps_its_fingers() {
    // The push drawn from seed 31901 (scale 0.9) brings the hand to 18-20 cm, the forearm
    // running back beside it to the body: the segmentation joins that deeper strip to the
    // hand, whose grid does not link them (a 180 mm step). The strip's end at the cut was
    // the only exit, so the strip was taken for the hand and the hand for forearm: no tip in
    // frames 41-66. The hand's own forearm leaves the image at its bottom edge.
    let frames = |cfg: FingertipConfig| {
        let (mut truth_n, mut hit) = (0usize, 0usize);
        observe_script(("push", SensorKind::Tof, 31901), (true, Some(0.9)), 1, cfg, |i, truth, obs| {
            if (41..=66).contains(&i) {
                let (n, found, _) = frame_tips(truth, obs);
                truth_n += n;
                hit += found;
            }
        });
        (truth_n, hit)
    };
    let on = frames(FingertipConfig::default());
    let off = frames(FingertipConfig { stranded_exits: false, ..Default::default() });
    eprintln!("frames 41-66: (truth, found) with the rule {on:?}, without {off:?}");
    assert!(on.0 >= 100, "the hand is in view: {on:?}");
    assert!(on.1 as f64 >= 0.95 * on.0 as f64, "with the rule: {on:?}");
    assert!(off.1 as f64 <= 0.2 * off.0 as f64, "without the rule the hand is found too: the test shows nothing ({off:?})");
}

#[test]
fn a_palm_cut_by_the_edge_keeps_the_thumb_beside_it() {
    // The edge drawn from seed 34904 (scale 1.2), frames 139-177: the palm lies off the image's
    // left edge, with the index finger and the thumb in view. The palm found at the edge is
    // the index's base (judged cut by the edge: `edge_palm_min_mm`), and the thumb, nearer
    // the arm's exit than it, was split off as forearm, or judged a wrist point by an
    // ellipse measured from that false palm: one tip of two in most frames.
    let frames = |cfg: FingertipConfig| {
        let mut sum = (0usize, 0usize, 0usize);
        observe_script(("edge", SensorKind::Tof, 34904), (true, Some(1.2)), 1, cfg, |i, truth, obs| {
            if (139..=177).contains(&i) {
                let (n, hit, out) = frame_tips(truth, obs);
                sum = (sum.0 + n, sum.1 + hit, sum.2 + out);
            }
        });
        sum
    };
    let on = frames(FingertipConfig::default());
    let off = frames(FingertipConfig { edge_back_mm: 0.0, ..Default::default() });
    eprintln!("frames 139-177: (truth, found, output) with the rule {on:?}, without {off:?}");
    assert!(on.0 >= 60, "the fingers are in view: {on:?}");
    assert!(on.1 >= off.1 + on.0 / 4, "with the rule {on:?}, without {off:?}");
    // The forearm beyond the band stays forearm: the tips reported are as often right.
    let precision = |(_, hit, out): (usize, usize, usize)| hit as f64 / out.max(1) as f64;
    assert!(precision(on) >= precision(off), "precision with the rule {on:?}, without {off:?}");
}

#[test]
fn a_closing_hand_reports_no_tip_on_its_curling_fingers() {
    // The grasp drawn from seed 36902 (scale 1.0) closes and opens the hand towards the
    // sensor, four times. Half-way, the curling fingers stand 30-40 mm out of the palm,
    // their knuckles pointing at the sensor: beyond the fist sphere, and narrow. The surface
    // path to such a knuckle climbs over the finger, 1.6-2.2 times the straight distance
    // (`curl_path_ratio`), where an extended finger's runs nearly straight. Fingers curled
    // further, or seen side on, still pass: the rule removes about half of these tips
    // (89 -> 47 over the sequence, at the detector).
    let frames = |cfg: FingertipConfig| {
        let (mut truth_n, mut hit, mut far) = (0usize, 0usize, 0usize);
        observe_script(("grasp", SensorKind::Tof, 36902), (true, Some(1.0)), 1, cfg, |_, truth, obs| {
            let tips: Vec<[f32; 3]> = obs.iter().flat_map(|o| o.hand.tips.iter().map(|t| t.pos_mm)).collect();
            let scored: Vec<[f32; 3]> =
                truth.hands.iter().flat_map(|h| h.scored_tips()).map(|(_, p)| [p[0] as f32, p[1] as f32, p[2] as f32]).collect();
            truth_n += scored.len();
            hit += scored.iter().filter(|&&p| tips.iter().any(|&q| super::dist3(q, p) < 10.0)).count();
            // A tip 20 mm from every extended finger's is on no extended finger.
            far += tips.iter().filter(|&&q| scored.iter().all(|&p| super::dist3(q, p) > 20.0)).count();
        });
        (truth_n, hit, far)
    };
    let on = frames(FingertipConfig::default());
    let off = frames(FingertipConfig { curl_path_ratio: 0.0, curl_path_ratio_quincunx: 0.0, ..Default::default() });
    eprintln!("(truth, found, on no extended finger) with the rule {on:?}, without {off:?}");
    assert!(on.0 >= 400, "extended fingers are in view: {on:?}");
    // At least 40% fewer.
    assert!(5 * on.2 <= 3 * off.2, "tips on curling fingers: with the rule {on:?}, without {off:?}");
    assert!(on.1 + on.0 / 20 >= off.1, "extended fingers lost: with the rule {on:?}, without {off:?}");
}

#[test]
fn two_hands_ending_at_one_point_report_one_tip_there() {
    let tip = |x: f32, strength: f32| Tip { pos_mm: [x, 0.0, 800.0], px: [0.0, 0.0], strength, finger: None };
    let hand = |tips: Vec<Tip>| HandObservation { hand: HandEstimate { tips, ..Default::default() }, ..HandObservation::default() };
    // A shared end 3 mm apart, the second hand's the stronger; other tips 20 mm apart.
    let mut obs = vec![hand(vec![tip(0.0, 1.4), tip(40.0, 2.0)]), hand(vec![tip(3.0, 1.9), tip(60.0, 1.5)])];
    reject::one_tip_per_point(&mut obs, 6.0);
    let xs = |o: &HandObservation| o.hand.tips.iter().map(|t| t.pos_mm[0]).collect::<Vec<_>>();
    assert_eq!((xs(&obs[0]), xs(&obs[1])), (vec![40.0], vec![3.0, 60.0]));
    // The first hand's the stronger: the second loses it.
    let mut obs = vec![hand(vec![tip(0.0, 2.4)]), hand(vec![tip(3.0, 1.9), tip(20.0, 1.5)])];
    reject::one_tip_per_point(&mut obs, 6.0);
    assert_eq!((xs(&obs[0]), xs(&obs[1])), (vec![0.0], vec![20.0]));
    // 0 turns it off; one hand is left alone (its own tips merge in the detector).
    let mut obs = vec![hand(vec![tip(0.0, 2.4)]), hand(vec![tip(3.0, 1.9)])];
    reject::one_tip_per_point(&mut obs, 0.0);
    assert_eq!(obs.iter().map(|o| o.hand.tips.len()).sum::<usize>(), 2);
    let mut obs = vec![hand(vec![tip(0.0, 2.4), tip(3.0, 1.9)])];
    reject::one_tip_per_point(&mut obs, 6.0);
    assert_eq!(obs[0].hand.tips.len(), 2);
}

/// Two hands held together in front of the body, thumb and index out, the thumbs' tips
/// touching (the start of a selection window): `x_mm` each wrist from the middle, the pair
/// drifting a little up and down over three seconds.
fn hands_held_together(x_mm: f32) -> crate::synth::script::Script {
    let hand = |id: u32, side: &str, x: f32, y: f32, roll: f32| {
        format!(
            r#"[[hands]]
id = {id}
side = "{side}"
keys = [ {{ t_ms = 0, pos = [{x}, {y}, 0], rot = [{roll}, 0, 0], shape = "cursor" }},
         {{ t_ms = 1500, pos = [{x}, {y2}, 10], rot = [{roll}, 0, 0], shape = "cursor" }},
         {{ t_ms = 3000, pos = [{x}, {y}, 0], rot = [{roll}, 0, 0], shape = "cursor" }} ]
"#,
            y2 = y - 25.0
        )
    };
    let text = format!(
        "name = \"held-together\"\nduration_ms = 3000\n{}{}",
        hand(0, "right", -x_mm, 20.0, -15.0),
        hand(1, "left", x_mm, -20.0, 15.0)
    );
    crate::synth::script::Script::parse(&text).expect("script")
}

#[test]
fn two_hands_held_together_are_two_hands() {
    // One user's hands, thumb and index out, held side by side in front of the body, the
    // thumbs touching. Their forearms meet where they reach the body (one exit) and their
    // palms nearly touch: without the rule they are one hand, its palm on one of them and
    // the other hand's fingers judged from there.
    // 74 mm: the thumbs 1.4 mm apart at the closest, 8.6 mm at the furthest.
    let x_mm = 74.0;
    let sensor = SensorModel::new(SensorKind::Tof);
    let mut probe = Synth::new(hands_held_together(x_mm), sensor, 1).expect("synth");
    let gaps: Vec<f32> = (0..probe.frames()).filter_map(|i| probe.hand_gap_mm(i).map(|g| g.0)).collect();
    let (lo, hi) = gaps.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &g| (a.min(g), b.max(g)));
    assert!(gaps.len() == probe.frames() && lo > -2.0 && hi < 10.0, "the hands touch, not pass through: {lo:.1}..{hi:.1} mm");
    let run = |cfg: FingertipConfig| {
        let (mut both, mut two, mut truth_n, mut hit) = (0usize, 0usize, 0usize, 0usize);
        observe_synth(
            SegmentConfig::default(),
            Synth::new(hands_held_together(x_mm), sensor, 1).expect("synth"),
            1,
            cfg,
            |_, truth, obs| {
                if truth.hands.len() == 2 {
                    both += 1;
                    two += (obs.len() == 2) as usize;
                }
                let (n, found, _) = frame_tips(truth, obs);
                truth_n += n;
                hit += found;
            },
        );
        (both, two, truth_n, hit)
    };
    let on = run(FingertipConfig::default());
    let off = run(FingertipConfig { touch_palm_ratio: 0.0, hole_edge_mm2: 0.0, ..Default::default() });
    eprintln!("(two-hand frames, two hands found, scored tips, found) with the rule {on:?}, without {off:?}");
    assert!(on.0 >= 80, "{on:?}");
    assert!(on.1 >= on.0 * 9 / 10, "two hands found in {} of {} frames", on.1, on.0);
    assert!(off.1 + on.0 / 10 <= on.1, "the rule finds the second hand: with {on:?}, without {off:?}");
    assert!(on.3 >= off.3 + on.2 / 20, "and its tips: with {on:?}, without {off:?}");
    // One hand counting (seed 50904, scale 1.2: near the sensor, its palm narrower than the
    // wrist behind it, fingers curled beside it) stays one hand.
    let mut split = 0;
    observe_script(("counting", SensorKind::Tof, 50904), (true, Some(1.2)), 2, FingertipConfig::default(), |_, truth, obs| {
        split += (truth.hands.len() == 1 && obs.len() > 1) as usize;
    });
    assert_eq!(split, 0, "frames where one hand was taken for two");
}

/// Recall and precision (within 10 mm) of the engine's tracked tips over `script`
/// rendered on the measured Kinect model, with the verdict `verdict`.
fn kinect_tips(script: &crate::synth::script::Script, verdict: TipVerdict) -> (f64, f64) {
    use crate::synth::sensor::Profile;
    let sensor = SensorModel { profile: Profile::Measured, ..SensorModel::new(SensorKind::Kinect) };
    let mut s = Synth::new(script.clone(), sensor, 3).expect("renders");
    let mut cfg = crate::engine::EngineConfig::default();
    cfg.fingertips.verdict = verdict;
    let mut e = crate::engine::Engine::new(cfg);
    let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut out = crate::track::TrackedFrame::default();
    let (mut truths, mut found, mut right) = (0, 0, 0);
    for i in 0..s.frames() {
        let truth = s.render_frame(i, &mut d, &mut l, &mut p);
        let f = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
        e.process(&f, &sensor.intrinsics, i as f64 * 33.3, &mut out);
        let mut tips: Vec<[f64; 3]> = truth.hands.iter().flat_map(|h| h.scored_tips().map(|(_, t)| t)).collect();
        truths += tips.len();
        for t in out.hands().iter().flat_map(|h| h.tips.iter()) {
            found += 1;
            let p = t.pos_mm.map(f64::from);
            let near = |q: &[f64; 3]| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
            if let Some(k) = tips.iter().position(|q| near(q) <= 10.0) {
                tips.swap_remove(k);
                right += 1;
            }
        }
    }
    assert!(truths > 100, "{truths} truth tips");
    (right as f64 / truths as f64, right as f64 / found.max(1) as f64)
}

/// An open hand 1.3 m from the Kinect (its measured model), its fingers held together, blended into one surface
/// as real fingers held together are: a mitten with bumps, in which the rules' prominence
/// test sees one finger or two. With the forest's labels the search goes on to extrema a
/// finger's breadth apart and keeps those labelled distal, so it finds the fingers held
/// together, and most of what it finds is a tip.
#[test]
fn the_forests_labels_find_the_tips_of_fingers_held_together() {
    let script = crate::synth::script::Script::parse(
        r#"name = "flat-far"
duration_ms = 2000
[scene]
blend_mm = 8.0
body = false
[[hands]]
id = 0
side = "right"
keys = [ { t_ms = 0, pos = [0, 0, 250], rot = [0, 0, 0], shape = "flat" },
         { t_ms = 1000, pos = [30, -20, 260], rot = [8, 0, 0], shape = "flat" },
         { t_ms = 2000, pos = [0, 0, 250], rot = [0, 0, 0], shape = "flat" } ]
"#,
    )
    .expect("script");
    let (rules_recall, rules_precision) = kinect_tips(&script, TipVerdict::Rules);
    let (recall, precision) = kinect_tips(&script, TipVerdict::Labels);
    assert!(recall >= rules_recall + 0.2, "recall {recall:.2} with the labels, {rules_recall:.2} with the rules");
    assert!(precision >= 0.9, "precision {precision:.2} with the labels, {rules_precision:.2} with the rules");
}
