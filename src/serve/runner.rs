//! One engine thread per source: read a frame, run the pipeline, encode the frame's messages
//! once, publish them, keep the frame rate. The thread never waits for a client: publishing
//! is a broadcast send that never blocks. A source error is reported, counted and logged
//! (once per distinct message), and the source is reopened after a pause.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Bytes;
use rosc::OscTime;

use super::fanout::{Clients, Fanout};
use super::hub::{FrameMsg, GestureMsg, Hub, PreviewMsg, SourceState, TuioMsg};
use crate::depth::DepthFrame;
use crate::engine::{EngineConfig, Stage};
use crate::pipeline::Pipeline;
use crate::protocol::{tuio, ws_json};
use crate::source::Source;

pub struct RunOpts {
    pub preview_fps: f64,
    pub host: String,
    /// The source's pose in the room frame, when it has one.
    pub pose: Option<super::room::SourcePose>,
    /// The `/ws` clients, which the engine thread writes its own frames to.
    pub fanout: Arc<Fanout>,
}

/// The last [`Ring::LEN`] times of one stage (ms), for the status's medians.
#[derive(Clone, Copy)]
struct Ring {
    v: [f64; Ring::LEN],
    len: usize,
    next: usize,
}

impl Ring {
    const LEN: usize = 64;

    fn new() -> Self {
        Ring { v: [0.0; Ring::LEN], len: 0, next: 0 }
    }

    fn push(&mut self, x: f64) {
        self.v[self.next] = x;
        self.next = (self.next + 1) % Ring::LEN;
        self.len = (self.len + 1).min(Ring::LEN);
    }

    /// The median of what it holds (0 when empty), sorted in a copy.
    fn median(&self) -> f64 {
        let mut v = self.v;
        let v = &mut v[..self.len];
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
}

/// The preview's width at most (pixels): every second pixel of a 320-wide frame, every
/// fourth of a 640-wide one; sharp enough to see fingers, small enough for many clients.
const PREVIEW_WIDTH: u32 = 160;

/// Downsample the depth to about `PREVIEW_WIDTH` columns, one byte per pixel (255 near, 1
/// far, 0 none). The range is that of the sampled pixels, so the whole frame is never scanned.
fn preview(frame: &DepthFrame, out: &mut Vec<u8>) -> (u32, u32, f32, f32) {
    let step = (frame.width / PREVIEW_WIDTH).max(1);
    let (w, h) = (frame.width / step, frame.height / step);
    let samples = || (0..h).flat_map(move |y| (0..w).map(move |x| frame.mm(x * step, y * step)));
    let (near, far) = samples().filter(|&z| z > 0.0).fold((f32::MAX, 0.0f32), |(lo, hi), z| (lo.min(z), hi.max(z)));
    let (near, far) = if far > 0.0 { (near, far) } else { (0.0, 1.0) };
    let span = (far - near).max(1.0);
    out.clear();
    out.extend(samples().map(|z| if z > 0.0 { (255.0 - 254.0 * ((z - near) / span).clamp(0.0, 1.0)) as u8 } else { 0 }));
    (w, h, near, far)
}

/// One source's engine thread and everything it keeps between frames.
struct Runner {
    id: u32,
    src: Box<dyn Source>,
    config: EngineConfig,
    hub: Arc<Hub>,
    pipeline: Pipeline,
    /// The sensor range the engine was last given.
    source_range: Option<f32>,
    frame: DepthFrame,
    preview_every: u64,
    /// The whole engine, segment, fingertips, tracking (association and smoothing), gestures,
    /// and publishing (encoding the frame's messages and writing them to the `/ws` clients).
    times: [Ring; 6],
    n: u64,
    /// When the frame at source time `.1` (ms) was due, for pacing.
    clock: Option<(Instant, f64)>,
    last_error: String,
    prev_buf: Vec<u8>,
    source_name: String,
    pose: Option<super::room::SourcePose>,
    source1: String,
    fanout: Arc<Fanout>,
    /// This thread's list of the `/ws` clients.
    clients: Clients,
}

/// What reading a frame gave.
enum Read {
    Frame(f64),
    Failed,
    Ended,
}

pub fn spawn(
    id: u32,
    src: Box<dyn Source>,
    config: EngineConfig,
    hub: Arc<Hub>,
    stop: Arc<AtomicBool>,
    opts: RunOpts,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new().name(format!("engine-{id}")).spawn(move || Runner::new(id, src, config, hub, &opts).run(&stop))
}

impl Runner {
    fn new(id: u32, src: Box<dyn Source>, config: EngineConfig, hub: Arc<Hub>, opts: &RunOpts) -> Self {
        let info = src.info().clone();
        let fps = if info.fps > 0.0 { info.fps } else { 30.0 };
        Runner {
            id,
            pipeline: Pipeline::new(config.for_sensor(info.min_range_mm)),
            source_range: info.min_range_mm,
            frame: DepthFrame::new(info.width, info.height, info.depth_scale_mm as f32),
            preview_every: ((fps / opts.preview_fps.max(0.1)).round() as u64).max(1),
            times: [Ring::new(); 6],
            n: 0,
            clock: None,
            last_error: String::new(),
            prev_buf: Vec::new(),
            source_name: format!("touchless:{id}@{}", opts.host),
            pose: opts.pose,
            source1: format!("touchless@{}", opts.host),
            fanout: opts.fanout.clone(),
            clients: Clients::default(),
            src,
            config,
            hub,
        }
    }

    fn run(mut self, stop: &AtomicBool) {
        while !stop.load(Ordering::Relaxed) {
            let t_ms = match self.read() {
                Read::Frame(t) => t,
                Read::Failed => continue,
                Read::Ended => break,
            };
            self.pace(t_ms);
            // A source may only learn its intrinsics and its sensor once its device opens: ask
            // each frame.
            let k = self.src.info().intrinsics;
            if self.src.info().min_range_mm != self.source_range {
                self.source_range = self.src.info().min_range_mm;
                self.pipeline.engine.set_sensor_min_mm(self.config.for_sensor(self.source_range).fingertips.sensor_min_mm);
            }
            // A bug in a stage must not end the source for the rest of the day: the frame is
            // counted as failed and the engine starts afresh.
            let (pipeline, frame) = (&mut self.pipeline, &self.frame);
            if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| pipeline.process(frame, &k, t_ms))).is_err() {
                self.engine_failed();
                continue;
            }
            let done = Instant::now();
            self.keep_times();
            self.publish(t_ms, done);
            self.publish_tuio();
            self.times[5].push(done.elapsed().as_secs_f64() * 1000.0);
            Hub::inc(&self.hub.counters.frames, 1);
            self.n += 1;
            if self.n % 15 == 1 {
                self.report_status();
            }
        }
    }

    /// The engine panicked on a frame (a bug): counted, reported in the status, and the
    /// pipeline reset so the next frame starts afresh.
    fn engine_failed(&mut self) {
        Hub::inc(&self.hub.counters.frame_errors, 1);
        let msg = "the engine failed on a frame and was reset (a bug; the log has the panic)".to_string();
        tracing::error!(source = self.id, "{msg}");
        self.hub.with_source(self.id, |s| s.last_error = Some(msg));
        self.pipeline.reset();
    }

    /// The next frame; a failed read is reported, counted and logged (once per distinct
    /// message), and the source reopened after a pause.
    fn read(&mut self) -> Read {
        let (id, hub) = (self.id, &self.hub);
        match self.src.next(&mut self.frame) {
            Ok(Some(t)) => Read::Frame(t),
            Ok(None) => {
                hub.with_source(id, |s| s.state = SourceState::Ended);
                tracing::info!(source = id, "source ended");
                Read::Ended
            }
            Err(e) => {
                Hub::inc(&hub.counters.frame_errors, 1);
                let msg = e.to_string();
                if msg != self.last_error {
                    tracing::warn!(source = id, "{msg}; retrying");
                    self.last_error = msg.clone();
                }
                hub.with_source(id, |s| {
                    s.state = SourceState::Error;
                    s.last_error = Some(msg);
                });
                std::thread::sleep(Duration::from_millis(500));
                if let Err(e) = self.src.reopen() {
                    tracing::debug!(source = id, "reopen failed: {e}");
                }
                self.pipeline.reset();
                self.clock = None;
                Read::Failed
            }
        }
    }

    /// Keep the source's rate.
    fn pace(&mut self, t_ms: f64) {
        if !self.src.paced() {
            return;
        }
        let now = Instant::now();
        match self.clock {
            Some((t0, s0)) => {
                let due = t0 + Duration::from_secs_f64(((t_ms - s0) / 1000.0).max(0.0));
                if due > now {
                    std::thread::sleep(due - now);
                } else if now - due > Duration::from_secs(1) || t_ms < s0 {
                    self.clock = Some((now, t_ms)); // fell behind or looped: start again
                }
            }
            None => self.clock = Some((now, t_ms)),
        }
    }

    fn keep_times(&mut self) {
        let st = self.pipeline.engine.times;
        let track_ns = st.get(Stage::Associate) + st.get(Stage::Smooth);
        let stages = [st.total_ns, st.get(Stage::Segment), st.get(Stage::Fingertips), track_ns, self.pipeline.gestures_ns];
        for (ring, v) in self.times.iter_mut().zip(stages) {
            ring.push(v as f64 / 1e6);
        }
    }

    /// The frame's JSON messages (hands, touches), its gestures, then now and then a preview.
    fn publish(&mut self, t_ms: f64, done: Instant) {
        let (id, n, hub) = (self.id, self.n, &self.hub);
        let hands = self.pipeline.tracked.hands();
        let to_room = self.pose.map(|p| move |q| p.apply(q));
        let msg = FrameMsg {
            source: id,
            frame: n,
            t_ms,
            done,
            hands_json: ws_json::hands_msg(id, n, t_ms, hands, |_| true, to_room.as_ref().map(|f| f as &dyn Fn([f32; 3]) -> [f32; 3]))
                .into(),
            touches_json: ws_json::touches_msg(id, n, t_ms, &self.pipeline.touches, |_| true).into(),
            hands: hands.to_vec(),
            touches: self.pipeline.touches.clone(),
        };
        if id == 0 {
            let ns = done.saturating_duration_since(hub.started).as_nanos() as u64;
            if let Some(slot) = hub.done_ns.get(n as usize % super::hub::DONE_RING) {
                slot.store(ns, std::sync::atomic::Ordering::Relaxed);
            }
        }
        // The other transports (LeapJS, MQTT, the room) wake first; then this thread writes
        // the frame to the `/ws` clients itself, as the loopback floor's one writer does.
        let msg = Arc::new(msg);
        let _ = hub.frames.send(msg.clone());
        self.fanout.frame(&mut self.clients, &msg, hub);
        let events = &self.pipeline.events;
        if let Some(json) = ws_json::gestures_msg(id, n, t_ms, events, |_| true) {
            Hub::inc(&hub.counters.gesture_events, events.len() as u64);
            let g = Arc::new(GestureMsg { source: id, frame: n, t_ms, json: json.into(), events: events.clone() });
            let _ = hub.gestures.send(g.clone());
            self.fanout.gesture(&mut self.clients, &g, hub);
        }
        if n % self.preview_every == 0 {
            let (width, height, near_mm, far_mm) = preview(&self.frame, &mut self.prev_buf);
            let image = ws_json::Preview { width, height, near_mm, far_mm, depth: &self.prev_buf };
            let p = PreviewMsg { source: id, json: ws_json::preview_msg(id, n, t_ms, &image).into() };
            self.fanout.preview(&mut self.clients, &p, hub);
        }
    }

    /// TUIO after JSON, and only while a TUIO transport listens.
    fn publish_tuio(&self) {
        if self.hub.tuio.receiver_count() == 0 {
            return;
        }
        let (tracked, touches, n, cfg) = (&self.pipeline.tracked, &self.pipeline.touches, self.n as i32, &self.config.gestures.touch);
        let osc_time = OscTime::try_from(std::time::SystemTime::now()).unwrap_or(OscTime { seconds: 0, fractional: 1 });
        let size = (self.frame.width, self.frame.height);
        let _ = self.hub.tuio.send(Arc::new(TuioMsg {
            tuio1: tuio::tuio1_bundles(tracked, touches, n, &self.source1, cfg).into_iter().map(Bytes::from).collect(),
            tuio2: Bytes::from(tuio::tuio2_bundle(touches, n, osc_time, size, &self.source_name, cfg)),
        }));
    }

    /// The status `/api/status` shows: running, frames, hands, stage medians.
    fn report_status(&mut self) {
        let nh = self.pipeline.tracked.hands().len();
        let med = self.times.map(|r| r.median());
        let n = self.n;
        self.hub.with_source(self.id, |s| {
            s.state = SourceState::Running;
            s.frames = n;
            s.hands = nh;
            s.engine_ms = med[0];
            s.segment_ms = med[1];
            s.fingertips_ms = med[2];
            s.track_ms = med[3];
            s.gestures_ms = med[4];
            s.publish_ms = med[5];
        });
        self.last_error.clear();
    }
}
