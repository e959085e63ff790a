//! `touchless track SEQ --out FILE`: run the tracker over a sequence (or a live camera, until
//! it ends) and write `touchless-track/1` JSON lines. A corrupt frame stops the run after
//! every frame before it has been written, and the error names it.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use touchless::depth::DepthFrame;
use touchless::engine::EngineConfig;
use touchless::pipeline::Pipeline;
use touchless::protocol::track_json::TrackLine;
use touchless::source::{self, SeqSource, Source, SourceError};

#[derive(Debug, Args)]
pub struct TrackArgs {
    /// The sequence (any supported format; see `touchless info`), or a live camera
    /// (`kinect`, `openni2`, `realsense`, as `touchless serve --source` takes them).
    pub seq: String,
    /// Where to write the JSON lines (`-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub config: ConfigArg,
}

/// `--config FILE`: a TOML file with `[segment]`, `[fingertips]`, `[track]` and
/// `[gestures.*]` tables. One file serves every command: its `[server]` table, for
/// `touchless serve`, is checked and otherwise left aside.
#[derive(Debug, Args, Clone)]
pub struct ConfigArg {
    /// Engine configuration (TOML); see docs/configuration.md.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Hand-part forest to label hands with instead of the shipped one
    /// (`touchless train forest`).
    #[arg(long)]
    pub forest: Option<PathBuf>,
}

impl ConfigArg {
    pub fn load(&self) -> anyhow::Result<EngineConfig> {
        match &self.config {
            None => Ok(EngineConfig::default()),
            Some(p) => {
                let text = std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
                let file = touchless::serve::ServeFile::from_toml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
                Ok(file.engine())
            }
        }
    }

    /// A pipeline with this configuration for a sensor whose nearest reading is
    /// `min_range_mm`, labelling hands with `--forest` when given.
    pub fn pipeline(&self, min_range_mm: Option<f32>) -> anyhow::Result<Pipeline> {
        let mut p = Pipeline::new(self.load()?.for_sensor(min_range_mm));
        if let Some(path) = &self.forest {
            p.engine.set_forest(std::sync::Arc::new(touchless::forest::Forest::load(path)?));
        }
        Ok(p)
    }
}

pub fn run(a: TrackArgs) -> anyhow::Result<()> {
    let mut src: Box<dyn Source> = if source::is_live(&a.seq) {
        source::open(&a.seq, false)?
    } else {
        Box::new(SeqSource::new(&a.seq, false).context("cannot open the sequence")?)
    };
    let info = src.info().clone();
    let out: Box<dyn Write> = if a.out.as_os_str() == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(std::fs::File::create(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?)
    };
    let mut out = BufWriter::new(out);
    let mut pipeline = a.config.pipeline(info.min_range_mm)?;
    let mut frame = DepthFrame::new(info.width, info.height, info.depth_scale_mm as f32);
    let mut i = 0;
    loop {
        let t = match src.next(&mut frame) {
            Ok(Some(t)) => t,
            Ok(None) => break,
            Err(e) => {
                out.flush()?;
                let e = match e {
                    SourceError::Frame { message, .. } => anyhow::anyhow!(message),
                    e => anyhow::Error::new(e),
                };
                return Err(e.context(format!("frame {i}: tracking stopped; frames 0..{i} were written")));
            }
        };
        pipeline.process(&frame, &info.intrinsics, t);
        serde_json::to_writer(&mut out, &TrackLine { frame: i, t_ms: t, tracked: &pipeline.tracked, events: &pipeline.events })?;
        out.write_all(b"\n")?;
        i += 1;
    }
    out.flush()?;
    Ok(())
}
