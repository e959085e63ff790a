//! `synth:NAME[:SENSOR][@FPS]`: a built-in script rendered live, looping.

use super::{Source, SourceError, SourceInfo};
use crate::depth::DepthFrame;
use crate::synth::library;
use crate::synth::sensor::{SensorKind, SensorModel};
use crate::synth::Synth;

pub struct SynthSource {
    info: SourceInfo,
    synth: Synth,
    i: usize,
    lap: u64,
    depth: Vec<u16>,
    labels: Vec<u8>,
    present: Vec<(usize, Option<char>)>,
}

impl SynthSource {
    /// `fps` renders the script at another frame rate (the motion keeps its timing).
    pub fn new(spec: &str, name: &str, kind: SensorKind, fps: Option<f64>) -> Result<Self, SourceError> {
        let sensor = SensorModel::new(kind);
        let mut script = library::builtin(name, &sensor).ok_or_else(|| SourceError::NoScript { name: name.into() })?;
        if let Some(f) = fps {
            script.fps = f;
        }
        let synth = Synth::new(script, sensor, 0).map_err(|message| SourceError::Open { spec: spec.into(), message })?;
        let info = SourceInfo::from_meta(spec, &synth.meta());
        Ok(SynthSource { info, synth, i: 0, lap: 0, depth: Vec::new(), labels: Vec::new(), present: Vec::new() })
    }
}

impl Source for SynthSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        let n = self.synth.frames().max(1);
        if self.i >= n {
            self.i = 0;
            self.lap += 1;
        }
        self.synth.render_frame(self.i, &mut self.depth, &mut self.labels, &mut self.present);
        out.reset(self.info.width, self.info.height, 1.0);
        out.raw.copy_from_slice(&self.depth);
        let lap_ms = n as f64 * 1000.0 / self.info.fps.max(1.0);
        let t = self.lap as f64 * lap_ms + self.synth.time_ms(self.i);
        self.i += 1;
        Ok(Some(t))
    }
}
