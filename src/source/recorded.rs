//! `seq:DIR` and the other reader specs of `touchless info`: a recorded sequence, replayed
//! at its recorded rate, looping or not.

use super::{Source, SourceError, SourceInfo};
use crate::depth::{self, DepthFrame, SequenceReader};

pub struct SeqSource {
    spec: String,
    info: SourceInfo,
    reader: Box<dyn SequenceReader>,
    i: usize,
    lap: u64,
    looping: bool,
}

impl SeqSource {
    pub fn new(spec: &str, looping: bool) -> Result<Self, SourceError> {
        let reader = depth::open(spec).map_err(|e| SourceError::Sequence(e.to_string()))?;
        let info = SourceInfo::from_meta(spec, reader.meta());
        Ok(SeqSource { spec: spec.into(), info, reader, i: 0, lap: 0, looping })
    }
}

impl Source for SeqSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        let n = self.reader.len();
        if n == 0 {
            return Ok(None);
        }
        if self.i >= n {
            if !self.looping {
                return Ok(None);
            }
            self.i = 0;
            self.lap += 1;
        }
        let i = self.i;
        self.i += 1;
        self.reader.read_frame(i, out).map_err(|e| SourceError::Frame { spec: self.spec.clone(), frame: i, message: e.to_string() })?;
        let span = self.reader.time_ms(n - 1) - self.reader.time_ms(0) + 1000.0 / self.info.fps.max(1.0);
        Ok(Some(self.lap as f64 * span + self.reader.time_ms(i)))
    }
    fn reopen(&mut self) -> Result<(), SourceError> {
        // Skip the frame that failed: the next call reads the one after it.
        Ok(())
    }
}
