//! `touchless serve`: sources → engine threads → [`hub`] → transports. Each source has its
//! own engine thread ([`runner`]), which also writes its frames to the `/ws` clients without
//! ever waiting on a socket ([`fanout`]); the other transports ([`transport`]) run on tokio
//! and read the hub's bounded channels, so no client can slow the engine or another client.

pub mod fanout;
pub mod hub;
pub mod leap;
pub mod mqtt;
pub mod pace;
pub mod room;
pub mod runner;
pub mod transport;

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::engine::EngineConfig;
use crate::fingertips::FingertipConfig;
use crate::protocol::ws_json::SourceDesc;
use crate::segment::SegmentConfig;
use crate::source;
use crate::track::TrackConfig;

/// The `[server]` table of the configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServerConfig {
    /// Sources (`synth:NAME[:SENSOR]`, `seq:DIR`, ...).
    pub sources: Vec<String>,
    /// Replay recorded sequences in a loop.
    pub loop_sequences: bool,
    /// HTTP and WebSocket address.
    pub http: String,
    /// TUIO 1.1 UDP targets.
    pub tuio: Vec<String>,
    /// TUIO 2.0 UDP targets.
    pub tuio2: Vec<String>,
    /// Required from clients when set (URL `?token=` or `Authorization: Bearer`).
    pub token: Option<String>,
    /// Allow a non-loopback address without a token.
    pub insecure: bool,
    /// Browser origins allowed to connect (`*` for any); empty: any origin on loopback.
    pub allowed_origins: Vec<String>,
    /// Folder served at `/` (the web demo); empty: `web-demo` next to the working directory.
    pub web_root: Option<PathBuf>,
    /// Largest client message, bytes.
    pub max_message_bytes: usize,
    /// Frames a client may fall behind before the oldest are dropped.
    pub client_queue_frames: usize,
    /// Gesture messages a client may fall behind.
    pub client_queue_gestures: usize,
    /// A client whose send stays blocked this long, or that has read nothing sent this long
    /// ago, is disconnected.
    pub stall_timeout_ms: u64,
    /// How far behind a client may read: past half of it, the client gets one frame at a
    /// time and the rest are dropped, so what it reads stays fresh.
    pub client_max_lag_ms: u64,
    /// The LeapJS endpoint's address (the Leap service's `/v6.json`); none turns it off.
    pub leap: Option<String>,
    /// Where the Leap device would sit in the camera frame.
    pub leap_space: crate::protocol::leap_json::LeapSpace,
    /// Rate of the depth preview channel.
    pub preview_fps: f64,
    /// Start even when a camera is missing, and open it when it appears (else refuse to start).
    pub wait_for_cameras: bool,
    /// Publish to, and serve other nodes from, an MQTT broker; none: no MQTT.
    pub mqtt: Option<mqtt::MqttConfig>,
    /// The sources' poses in a shared room frame, and the `room` channel.
    pub room: room::RoomConfig,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            sources: vec!["synth:demo".into()],
            loop_sequences: true,
            http: "127.0.0.1:6450".into(),
            tuio: vec!["127.0.0.1:3333".into()],
            tuio2: Vec::new(),
            token: None,
            insecure: false,
            allowed_origins: Vec::new(),
            web_root: None,
            max_message_bytes: 16 * 1024,
            client_queue_frames: 8,
            client_queue_gestures: 256,
            stall_timeout_ms: 3000,
            client_max_lag_ms: 250,
            leap: Some("127.0.0.1:6437".into()),
            leap_space: crate::protocol::leap_json::LeapSpace::default(),
            preview_fps: 5.0,
            wait_for_cameras: true,
            mqtt: None,
            room: room::RoomConfig::default(),
        }
    }
}

/// The whole configuration file of `touchless serve`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServeFile {
    pub segment: SegmentConfig,
    pub fingertips: FingertipConfig,
    pub forest: crate::forest::stage::ForestConfig,
    pub track: TrackConfig,
    pub gestures: touchless_gestures::GestureConfig,
    pub server: ServerConfig,
}

impl ServeFile {
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let f: ServeFile = toml::from_str(text).map_err(|e| ConfigError::parse(text, &e))?;
        f.engine().validate()?;
        Ok(f)
    }
    pub fn engine(&self) -> EngineConfig {
        EngineConfig { segment: self.segment, fingertips: self.fingertips, forest: self.forest, track: self.track, gestures: self.gestures }
    }
}

/// The shortest token accepted (bytes).
pub const MIN_TOKEN_BYTES: usize = 16;

/// A running server (for tests and embedding): its address and a handle to stop it.
pub struct Running {
    pub addr: SocketAddr,
    /// The LeapJS endpoint's address, when it runs.
    pub leap_addr: Option<SocketAddr>,
    stop: Arc<AtomicBool>,
    shutdown: tokio::sync::watch::Sender<bool>,
    pub hub: Arc<hub::Hub>,
    threads: Vec<std::thread::JoinHandle<()>>,
    server: tokio::task::JoinHandle<()>,
    leap_server: Option<tokio::task::JoinHandle<()>>,
    mqtt: Option<tokio::task::JoinHandle<()>>,
    room: Option<tokio::task::JoinHandle<()>>,
}

impl Running {
    pub async fn stop(self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.shutdown.send(true);
        let _ = self.server.await;
        if let Some(l) = self.leap_server {
            let _ = l.await;
        }
        for t in [self.mqtt, self.room].into_iter().flatten() {
            let _ = t.await;
        }
        for t in self.threads {
            let _ = tokio::task::spawn_blocking(move || t.join()).await;
        }
    }
}

fn resolve(list: &[String]) -> anyhow::Result<Vec<SocketAddr>> {
    use std::net::ToSocketAddrs;
    list.iter()
        .map(|s| {
            s.to_socket_addrs()
                .with_context(|| format!("bad TUIO target {s:?}"))?
                .next()
                .with_context(|| format!("TUIO target {s:?} resolves to nothing"))
        })
        .collect()
}

/// Start everything; returns once listening.
pub async fn start(file: ServeFile) -> anyhow::Result<Running> {
    let mut sources = Vec::new();
    for spec in &file.server.sources {
        match source::open(spec, file.server.loop_sequences) {
            Ok(s) => sources.push(s),
            // A camera not plugged in yet: the server starts and waits for it.
            Err(e) if source::is_live(spec) && file.server.wait_for_cameras => sources.push(Box::new(source::Pending::new(spec, &e))),
            Err(e) => return Err(anyhow::Error::new(e).context(format!("source {spec}"))),
        }
    }
    start_with_sources(file, sources).await
}

/// Start with sources already opened (embedding, tests, custom sources); the file's
/// `server.sources` is ignored.
pub async fn start_with_sources(file: ServeFile, sources: Vec<Box<dyn source::Source>>) -> anyhow::Result<Running> {
    let c = &file.server;
    let addr: SocketAddr = c.http.parse().with_context(|| format!("server.http: {:?} is not an address like 127.0.0.1:6450", c.http))?;
    let loopback = match addr.ip() {
        IpAddr::V4(a) => a.is_loopback(),
        IpAddr::V6(a) => a.is_loopback(),
    };
    if let Some(t) = c.token.as_ref().filter(|t| t.len() < MIN_TOKEN_BYTES) {
        // An empty `--token "$UNSET"` must not open the server.
        anyhow::bail!("server.token is {} bytes long: a token needs at least {MIN_TOKEN_BYTES}", t.len());
    }
    if !loopback && c.token.is_none() && !c.insecure {
        anyhow::bail!("listening on {addr} (not loopback) needs a token (--token or server.token) or an explicit --insecure");
    }
    if !loopback && c.token.is_none() {
        tracing::warn!("--insecure: listening on {addr} beyond loopback with no token; anyone who reaches it can connect");
    }
    anyhow::ensure!(!sources.is_empty(), "no source: give --source or server.sources");
    let (tuio1, tuio2) = (resolve(&c.tuio)?, resolve(&c.tuio2)?);
    let hub = hub::Hub::new(c.client_queue_frames, c.client_queue_gestures);
    let ws_fanout = fanout::Fanout::new(Duration::from_millis(c.stall_timeout_ms), c.room.sources.clone().into());
    let stop = Arc::new(AtomicBool::new(false));
    let mut threads = Vec::new();
    let host = addr.ip().to_string();
    for (i, src) in sources.into_iter().enumerate() {
        let info = src.info().clone();
        if let Ok(mut d) = hub.descs.lock() {
            let k = info.intrinsics;
            d.push(SourceDesc {
                id: i as u32,
                name: info.name.clone(),
                width: info.width,
                height: info.height,
                fps: info.fps,
                fx: k.fx,
                fy: k.fy,
                cx: k.cx,
                cy: k.cy,
            });
        }
        if let Ok(mut s) = hub.sources.lock() {
            s.push(hub::SourceStatus {
                id: i as u32,
                name: info.name.clone(),
                state: hub::SourceState::Starting,
                last_error: None,
                frames: 0,
                hands: 0,
                fps: info.fps,
                engine_ms: 0.0,
                segment_ms: 0.0,
                fingertips_ms: 0.0,
                track_ms: 0.0,
                gestures_ms: 0.0,
                publish_ms: 0.0,
            });
        }
        let opts = runner::RunOpts {
            preview_fps: c.preview_fps,
            host: host.clone(),
            pose: c.room.pose(i as u32).copied(),
            fanout: ws_fanout.clone(),
        };
        threads.push(runner::spawn(i as u32, src, file.engine(), hub.clone(), stop.clone(), opts)?);
    }
    let (shutdown, shutdown_rx) = tokio::sync::watch::channel(false);
    let web_root = c.web_root.clone().or_else(|| Some(PathBuf::from("web-demo")).filter(|p| p.is_dir()));
    let st = transport::AppState {
        hub: hub.clone(),
        token: c.token.clone(),
        allowed_origins: c.allowed_origins.clone(),
        max_message_bytes: c.max_message_bytes,
        stall_timeout: Duration::from_millis(c.stall_timeout_ms),
        max_lag: Duration::from_millis(c.client_max_lag_ms),
        leap_space: c.leap_space,
        gestures: file.gestures,
        fanout: ws_fanout,
        shutdown: shutdown_rx.clone(),
    };
    let listener = tokio::net::TcpListener::bind(addr).await.with_context(|| format!("cannot listen on {addr}"))?;
    let addr = listener.local_addr()?;
    tokio::spawn(transport::udp_sender(hub.clone(), tuio1, tuio2, shutdown_rx.clone()));
    let app = transport::router(st.clone(), web_root);
    // Small messages must leave at once: no Nagle delay.
    use axum::serve::ListenerExt;
    let listener = listener.tap_io(|tcp| {
        if let Err(e) = tcp.set_nodelay(true) {
            tracing::debug!("TCP_NODELAY: {e}");
        }
    });
    let (leap_addr, leap_server) = match c.leap.as_deref().filter(|a| !a.is_empty()) {
        Some(a) => {
            let (addr, task) = start_leap(a, c.insecure, st.clone(), shutdown_rx.clone()).await?;
            (Some(addr), Some(task))
        }
        None => (None, None),
    };
    let mqtt = match c.mqtt.as_ref().filter(|m| !m.url.is_empty()) {
        Some(m) => Some(mqtt::start(m, hub.clone(), st.fanout.clone(), file.gestures.touch, shutdown_rx.clone())?),
        None => None,
    };
    let room = {
        let (fanout, h, mut clients) = (st.fanout.clone(), hub.clone(), fanout::Clients::default());
        room::start(&c.room, hub.clone(), move |m| fanout.frame(&mut clients, m, &h), shutdown_rx.clone())
    };
    let server = spawn_http(listener, app, shutdown_rx, "HTTP server");
    Ok(Running { addr, leap_addr, stop, shutdown, hub, threads, server, leap_server, mqtt, room })
}

/// The LeapJS endpoint on its own listener. LeapJS sends no token, so beyond loopback it
/// needs `--insecure`.
async fn start_leap(
    addr: &str,
    insecure: bool,
    st: transport::AppState,
    shutdown: tokio::sync::watch::Receiver<bool>,
) -> anyhow::Result<(SocketAddr, tokio::task::JoinHandle<()>)> {
    let addr: SocketAddr = addr.parse().with_context(|| format!("server.leap: {addr:?} is not an address like 127.0.0.1:6437"))?;
    if !addr.ip().is_loopback() && !insecure {
        anyhow::bail!("server.leap: {addr} is not loopback; LeapJS sends no token, so that needs --insecure (or --no-leap)");
    }
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .with_context(|| format!("cannot listen for LeapJS on {addr} (another Leap service or touchless? --leap ADDR or --no-leap)"))?;
    let addr = listener.local_addr()?;
    Ok((addr, spawn_http(listener, leap::router(st), shutdown, "LeapJS server")))
}

/// Serve `app` on `listener` until `shutdown` turns true; errors are logged as `what`'s.
fn spawn_http<L>(
    listener: L,
    app: axum::Router,
    mut shutdown: tokio::sync::watch::Receiver<bool>,
    what: &'static str,
) -> tokio::task::JoinHandle<()>
where
    L: axum::serve::Listener,
    L::Addr: std::fmt::Debug,
{
    tokio::spawn(async move {
        let r = axum::serve(listener, app)
            .with_graceful_shutdown(async move {
                let _ = shutdown.wait_for(|v| *v).await;
            })
            .await;
        if let Err(e) = r {
            tracing::error!("{what}: {e}");
        }
    })
}

/// Wait for Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}
