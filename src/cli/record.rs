//! `touchless record --source SPEC --out DIR`: write any source to `touchless-seq/1` frame by
//! frame as it runs. Every frame is complete on disk (its PNG, then `sequence.json` rewritten
//! atomically) before the next is read, so a crash, Ctrl-C or a pulled cable leaves a valid,
//! readable recording of everything before it.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;

use touchless::depth::seq::{SequenceMeta, SequenceWriter};
use touchless::depth::DepthFrame;
use touchless::source;

#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The source: synth:NAME[:SENSOR][@FPS], seq:DIR, icvl:, msra:, nyu:.
    #[arg(long)]
    pub source: String,
    /// Output folder (must not hold a sequence already).
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many frames.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub seconds: Option<f64>,
}

pub fn run(a: RecordArgs) -> anyhow::Result<()> {
    let mut src = source::open(&a.source, false).with_context(|| format!("source {}", a.source))?;
    let info = src.info().clone();
    let meta = SequenceMeta::new(info.width, info.height, info.intrinsics, info.depth_scale_mm, info.fps, info.name.clone());
    let mut w = SequenceWriter::create(&a.out, meta, false).with_context(|| format!("cannot record into {}", a.out.display()))?;
    let mut frame = DepthFrame::new(info.width, info.height, info.depth_scale_mm as f32);
    let t0 = Instant::now();
    let limit = a.seconds.map(Duration::from_secs_f64);
    let mut n = 0usize;
    let mut errors = 0u32;
    loop {
        if a.frames.is_some_and(|f| n >= f) || limit.is_some_and(|l| t0.elapsed() >= l) {
            break;
        }
        match src.next(&mut frame) {
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) => {
                // A source that fails keeps what was recorded; it is retried a few times.
                errors += 1;
                eprintln!("touchless record: {e}");
                if errors > 10 {
                    eprintln!("touchless record: giving up after {errors} errors; {n} frames are in {}", a.out.display());
                    break;
                }
                std::thread::sleep(Duration::from_millis(200));
                let _ = src.reopen();
                continue;
            }
        }
        w.push(&frame.raw, None, None).with_context(|| format!("writing frame {n}"))?;
        n += 1;
    }
    let m = w.finish()?;
    eprintln!("touchless record: {} frames ({}x{}, {} fps) in {}", m.frames, m.width, m.height, m.fps, a.out.display());
    Ok(())
}
