//! What the engine threads publish and the transports read: per-frame messages, encoded once
//! and shared, on bounded broadcast channels, plus the counters behind `/metrics` and
//! `/api/status`. A receiver that falls behind loses the oldest frames (broadcast lag); gesture
//! events have their own, longer channel so that a slow client keeps them.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use axum::body::Bytes;
use axum::extract::ws::Utf8Bytes;
use tokio::sync::broadcast;
use touchless_gestures::{GestureEvent, Touch};

use crate::protocol::ws_json::SourceDesc;
use crate::track::TrackedHand;

/// One frame of one source, ready to send.
#[derive(Debug)]
pub struct FrameMsg {
    pub source: u32,
    pub frame: u64,
    pub t_ms: f64,
    /// The engine finished the frame (for the latency the server adds).
    pub done: Instant,
    pub hands_json: Utf8Bytes,
    pub touches_json: Utf8Bytes,
    /// For clients that filter by user: the data to encode again.
    pub hands: Vec<TrackedHand>,
    pub touches: Vec<Touch>,
}

/// A depth preview of one source's frame, encoded after the frame's own messages are written
/// (it is the largest, and no client of the hands should wait for it); only `/ws` clients
/// get it.
#[derive(Debug)]
pub struct PreviewMsg {
    pub source: u32,
    pub json: Utf8Bytes,
}

/// One frame of one source in TUIO, encoded after the JSON frame is published (so the
/// WebSocket JSON clients do not wait for it) and only while a TUIO transport listens.
#[derive(Debug)]
pub struct TuioMsg {
    /// TUIO 1.1: one bundle per profile (`2Dcur`, `3Dcur`, `2Dblb`).
    pub tuio1: Vec<Bytes>,
    pub tuio2: Bytes,
}

#[derive(Debug)]
pub struct GestureMsg {
    pub source: u32,
    pub frame: u64,
    pub t_ms: f64,
    pub json: Utf8Bytes,
    pub events: Vec<GestureEvent>,
}

/// Upper bounds (µs) of the send-latency histogram buckets.
pub const SEND_BUCKETS_US: [u64; 12] = [50, 100, 200, 300, 500, 750, 1000, 2000, 5000, 10_000, 50_000, u64::MAX];

/// Time from a frame leaving the engine to its messages being written to a client's socket.
#[derive(Debug, Default)]
pub struct SendLatency {
    pub buckets: [AtomicU64; 12],
    pub sum_us: AtomicU64,
    pub count: AtomicU64,
}

impl SendLatency {
    pub fn record(&self, us: u64) {
        let i = SEND_BUCKETS_US.iter().position(|&b| us <= b).unwrap_or(SEND_BUCKETS_US.len() - 1);
        self.buckets[i].fetch_add(1, Ordering::Relaxed);
        self.sum_us.fetch_add(us, Ordering::Relaxed);
        self.count.fetch_add(1, Ordering::Relaxed);
    }
    /// The bucket bound below which fraction `q` of the sends fall (µs).
    pub fn quantile_us(&self, q: f64) -> Option<u64> {
        let n = self.count.load(Ordering::Relaxed);
        if n == 0 {
            return None;
        }
        let want = (q * n as f64).ceil() as u64;
        let mut acc = 0;
        for (i, b) in self.buckets.iter().enumerate() {
            acc += b.load(Ordering::Relaxed);
            if acc >= want {
                return Some(SEND_BUCKETS_US[i]);
            }
        }
        None
    }
    pub fn reset(&self) {
        for b in &self.buckets {
            b.store(0, Ordering::Relaxed);
        }
        self.sum_us.store(0, Ordering::Relaxed);
        self.count.store(0, Ordering::Relaxed);
    }
}

#[derive(Debug, Default)]
pub struct Counters {
    pub frames: AtomicU64,
    pub frame_errors: AtomicU64,
    pub ws_clients: AtomicU64,
    pub tuio_ws_clients: AtomicU64,
    pub messages_sent: AtomicU64,
    pub dropped_messages: AtomicU64,
    pub slow_disconnects: AtomicU64,
    pub bad_client_messages: AtomicU64,
    pub udp_packets: AtomicU64,
    pub udp_errors: AtomicU64,
    pub gesture_events: AtomicU64,
    pub mqtt_published: AtomicU64,
    pub mqtt_dropped: AtomicU64,
    pub send_latency: SendLatency,
}

/// Where a source's engine thread stands (`/api/status` gives it in lower case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceState {
    Starting,
    Running,
    /// Its last frame failed; it is being reopened.
    Error,
    /// A sequence that does not loop has played to its end.
    Ended,
}

/// Per-source state for `/api/status`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SourceStatus {
    pub id: u32,
    pub name: String,
    pub state: SourceState,
    pub last_error: Option<String>,
    pub frames: u64,
    pub hands: usize,
    pub fps: f64,
    /// Medians over the last frames (ms).
    pub engine_ms: f64,
    pub segment_ms: f64,
    pub fingertips_ms: f64,
    pub track_ms: f64,
    pub gestures_ms: f64,
    /// Encoding the frame's messages and writing them to the `/ws` clients.
    pub publish_ms: f64,
}

/// Source ids of other nodes' frames in this node's hub start here (this node's own sources
/// are numbered from 0), so they are never published again.
pub const REMOTE_SOURCE_BASE: u32 = 1 << 16;

/// The room channel's messages carry this source id; only clients subscribed to `room` get
/// them.
pub const ROOM_SOURCE: u32 = u32::MAX;

/// Frames whose publish time is remembered, per source (for latency measurement).
pub const DONE_RING: usize = 1024;

pub struct Hub {
    /// Publish time of frame `n` of source 0 at `n % DONE_RING`, nanoseconds since `started`
    /// (the latency benchmark reads it).
    pub done_ns: Vec<AtomicU64>,
    pub frames: broadcast::Sender<Arc<FrameMsg>>,
    pub gestures: broadcast::Sender<Arc<GestureMsg>>,
    pub tuio: broadcast::Sender<Arc<TuioMsg>>,
    pub counters: Counters,
    pub sources: Mutex<Vec<SourceStatus>>,
    pub descs: Mutex<Vec<SourceDesc>>,
    pub started: Instant,
}

impl Hub {
    pub fn new(frame_queue: usize, gesture_queue: usize) -> Arc<Self> {
        Arc::new(Hub {
            done_ns: (0..DONE_RING).map(|_| AtomicU64::new(0)).collect(),
            frames: broadcast::channel(frame_queue.max(1)).0,
            gestures: broadcast::channel(gesture_queue.max(1)).0,
            tuio: broadcast::channel(frame_queue.max(1)).0,
            counters: Counters::default(),
            sources: Mutex::new(Vec::new()),
            descs: Mutex::new(Vec::new()),
            started: Instant::now(),
        })
    }

    pub fn with_source<R>(&self, id: u32, f: impl FnOnce(&mut SourceStatus) -> R) -> Option<R> {
        let mut s = self.sources.lock().ok()?;
        s.iter_mut().find(|s| s.id == id).map(f)
    }

    pub fn inc(c: &AtomicU64, n: u64) {
        c.fetch_add(n, Ordering::Relaxed);
    }

    /// Prometheus text format.
    pub fn metrics(&self) -> String {
        use std::fmt::Write;
        let c = &self.counters;
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let mut out = String::new();
        let mut put = |name: &str, kind: &str, help: &str, v: String| {
            let _ = writeln!(out, "# HELP touchless_{name} {help}\n# TYPE touchless_{name} {kind}\ntouchless_{name} {v}");
        };
        put("frames_total", "counter", "Frames processed by all engines.", g(&c.frames).to_string());
        put("frame_errors_total", "counter", "Frames a source failed to deliver.", g(&c.frame_errors).to_string());
        put("ws_clients", "gauge", "Connected WebSocket JSON clients.", g(&c.ws_clients).to_string());
        put("tuio_ws_clients", "gauge", "Connected TUIO-over-WebSocket clients.", g(&c.tuio_ws_clients).to_string());
        put("messages_sent_total", "counter", "WebSocket messages sent.", g(&c.messages_sent).to_string());
        put("dropped_messages_total", "counter", "Messages dropped for clients that fell behind.", g(&c.dropped_messages).to_string());
        put("slow_disconnects_total", "counter", "Clients disconnected for staying stalled.", g(&c.slow_disconnects).to_string());
        put("bad_client_messages_total", "counter", "Malformed or unknown client messages.", g(&c.bad_client_messages).to_string());
        put("udp_packets_total", "counter", "TUIO UDP packets sent.", g(&c.udp_packets).to_string());
        put("udp_errors_total", "counter", "TUIO UDP send errors.", g(&c.udp_errors).to_string());
        put("gesture_events_total", "counter", "Gesture events emitted.", g(&c.gesture_events).to_string());
        put("mqtt_published_total", "counter", "Messages queued for the MQTT broker.", g(&c.mqtt_published).to_string());
        put("mqtt_dropped_total", "counter", "MQTT messages dropped (queue full or lagging).", g(&c.mqtt_dropped).to_string());
        put("uptime_seconds", "gauge", "Seconds since start.", format!("{:.1}", self.started.elapsed().as_secs_f64()));
        let sl = &c.send_latency;
        let _ = writeln!(
            out,
            "# HELP touchless_send_latency_seconds From a frame leaving the engine to its messages written to a WebSocket client.\n# TYPE touchless_send_latency_seconds histogram"
        );
        let mut acc = 0;
        for (i, b) in sl.buckets.iter().enumerate() {
            acc += b.load(Ordering::Relaxed);
            let le = if SEND_BUCKETS_US[i] == u64::MAX { "+Inf".to_string() } else { format!("{}", SEND_BUCKETS_US[i] as f64 / 1e6) };
            let _ = writeln!(out, "touchless_send_latency_seconds_bucket{{le=\"{le}\"}} {acc}");
        }
        let _ = writeln!(out, "touchless_send_latency_seconds_sum {}", g(&sl.sum_us) as f64 / 1e6);
        let _ = writeln!(out, "touchless_send_latency_seconds_count {}", g(&sl.count));
        if let Ok(s) = self.sources.lock() {
            let _ = writeln!(out, "# HELP touchless_stage_ms Median per-frame time of each stage (ms).\n# TYPE touchless_stage_ms gauge");
            for s in s.iter() {
                for (stage, v) in [
                    ("engine", s.engine_ms),
                    ("segment", s.segment_ms),
                    ("fingertips", s.fingertips_ms),
                    ("track", s.track_ms),
                    ("gestures", s.gestures_ms),
                    ("publish", s.publish_ms),
                ] {
                    let _ = writeln!(out, "touchless_stage_ms{{source=\"{}\",stage=\"{stage}\"}} {v:.4}", s.id);
                }
            }
            let _ = writeln!(out, "# HELP touchless_source_up Whether the source delivers frames.\n# TYPE touchless_source_up gauge");
            for s in s.iter() {
                let _ = writeln!(out, "touchless_source_up{{source=\"{}\"}} {}", s.id, (s.state == SourceState::Running) as u8);
            }
        }
        out
    }
}
