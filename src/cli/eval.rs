//! `touchless eval SEQ`: track a sequence, score it against its truth as the spec says,
//! time every stage, and write the report and plots.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use touchless::depth::{self, DepthFrame};
use touchless::engine::Engine;
use touchless::eval::{plot, time_stat, TimeStat, TipReport, TipScorer};
use touchless::track::TrackedFrame;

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
    pub timing: Timing,
    pub filter_resets: u64,
}

#[derive(Debug, Serialize)]
pub struct Timing {
    /// Whole pipeline, depth frame to tracked tips, per frame.
    pub frame: Option<TimeStat>,
    /// Whole pipeline per frame divided by the hands in it (frames with hands).
    pub per_hand: Option<TimeStat>,
    pub segment: Option<TimeStat>,
    pub fingertips: Option<TimeStat>,
    pub split: Option<TimeStat>,
    pub geodesic: Option<TimeStat>,
    pub reject: Option<TimeStat>,
    pub track: Option<TimeStat>,
    pub mean_hands: f64,
}

pub fn evaluate(seq: &str, config: &ConfigArg) -> anyhow::Result<(Report, TipScorer)> {
    let cfg = config.load()?;
    let mut reader = depth::open(seq).with_context(|| format!("cannot open {seq}"))?;
    let m = reader.meta().clone();
    let mut engine = Engine::new(cfg);
    let mut frame = DepthFrame::new(m.width, m.height, m.depth_scale_mm as f32);
    let mut tracked = TrackedFrame::default();
    let mut scorer = TipScorer::default();
    let mut t: [Vec<u64>; 8] = Default::default();
    let mut tips: Vec<[f64; 3]> = Vec::new();
    let mut hands_sum = 0usize;
    for i in 0..reader.len() {
        reader.read_frame(i, &mut frame).with_context(|| format!("frame {i}"))?;
        engine.process(&frame, &m.intrinsics, reader.time_ms(i), &mut tracked);
        let s = engine.times;
        for (k, v) in
            [s.total_ns, s.segment_ns, s.fingertips_ns, s.split_ns, s.geodesic_ns, s.reject_ns, s.track_ns].into_iter().enumerate()
        {
            t[k].push(v);
        }
        if s.hands > 0 {
            t[7].push(s.total_ns / s.hands as u64);
        }
        hands_sum += s.hands as usize;
        if let Some(truth) = reader.truth(i) {
            tips.clear();
            for h in tracked.hands() {
                tips.extend(h.tips.iter().map(|p| p.pos_mm.map(|v| v as f64)));
            }
            scorer.add(truth, &tips);
        }
    }
    let n = reader.len();
    let report = Report {
        sequence: seq.to_string(),
        format: reader.format_name(),
        frames: n,
        width: m.width,
        height: m.height,
        fingertips: (scorer.truth_tips > 0 || reader.has_truth()).then(|| scorer.report()),
        timing: Timing {
            frame: time_stat(&t[0]),
            per_hand: time_stat(&t[7]),
            segment: time_stat(&t[1]),
            fingertips: time_stat(&t[2]),
            split: time_stat(&t[3]),
            geodesic: time_stat(&t[4]),
            reject: time_stat(&t[5]),
            track: time_stat(&t[6]),
            mean_hands: hands_sum as f64 / n.max(1) as f64,
        },
        filter_resets: engine.filter_resets(),
    };
    Ok((report, scorer))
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
    let (report, scorer) = evaluate(&seq, &a.config)?;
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
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{} ({}, {} frames, {}x{})", report.sequence, report.format, report.frames, report.width, report.height);
        match &report.fingertips {
            Some(f) => {
                println!(
                    "  fingertips  recall {} precision {} (within 10 mm; {} truth, {} output, {} TP)",
                    fmt(f.recall, 100.0, "%"),
                    fmt(f.precision, 100.0, "%"),
                    f.truth_tips,
                    f.output_tips,
                    f.true_positives
                );
                println!(
                    "  error       mean {} median {} p80 {} (pairs within 50 mm: {})",
                    fmt(f.error_mean_mm, 1.0, " mm"),
                    fmt(f.error_median_mm, 1.0, " mm"),
                    fmt(f.error_p80_mm, 1.0, " mm"),
                    f.pairs_within_50mm
                );
            }
            None => println!("  fingertips  no ground truth"),
        }
        let t = &report.timing;
        println!("  per frame   {} ({:.2} hands on average)", fmt_t(&t.frame), t.mean_hands);
        println!("  per hand    {}", fmt_t(&t.per_hand));
        println!("  segment     {}", fmt_t(&t.segment));
        println!(
            "  fingertips  {}  [split {}; geodesic {}; reject {}]",
            fmt_t(&t.fingertips),
            fmt_t(&t.split),
            fmt_t(&t.geodesic),
            fmt_t(&t.reject)
        );
        println!("  track       {}", fmt_t(&t.track));
        if !a.no_files {
            println!("  wrote       {}/report.json and plots", dir.display());
        }
    }
    for n in notes {
        eprintln!("note: {n}");
    }
    Ok(())
}

/// Several sequences: one line each, then the pooled fingertip scores (true positives, truth
/// and output tips summed; errors over all pairs).
fn run_pooled(a: &EvalArgs) -> anyhow::Result<()> {
    let mut pooled = TipScorer::default();
    let mut rows = Vec::new();
    for seq in &a.seqs {
        let (report, scorer) = evaluate(seq, &a.config)?;
        pooled.truth_tips += scorer.truth_tips;
        pooled.output_tips += scorer.output_tips;
        pooled.true_positives += scorer.true_positives;
        pooled.pair_mm.extend_from_slice(&scorer.pair_mm);
        if !a.json {
            let f = report.fingertips.as_ref();
            println!(
                "{:<40} recall {:>7} precision {:>7} median {:>8} per hand {}",
                seq,
                fmt(f.and_then(|f| f.recall), 100.0, "%"),
                fmt(f.and_then(|f| f.precision), 100.0, "%"),
                fmt(f.and_then(|f| f.error_median_mm), 1.0, " mm"),
                report.timing.per_hand.as_ref().map_or("n/a".into(), |t| format!("{:.3} ms", t.median_ms))
            );
        }
        rows.push(report);
    }
    let total = pooled.report();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "sequences": rows, "pooled_fingertips": total }))?);
    } else {
        println!(
            "POOLED over {} sequences: recall {} precision {} (within 10 mm; {} truth, {} output), error median {} p80 {}",
            a.seqs.len(),
            fmt(total.recall, 100.0, "%"),
            fmt(total.precision, 100.0, "%"),
            total.truth_tips,
            total.output_tips,
            fmt(total.error_median_mm, 1.0, " mm"),
            fmt(total.error_p80_mm, 1.0, " mm")
        );
    }
    Ok(())
}
