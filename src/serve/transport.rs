//! Transports: HTTP (`/health`, `/metrics`, `/api/status`, the web demo's files), the
//! WebSocket JSON stream at `/ws`, TUIO over WebSocket at `/tuio` and TUIO over UDP.
//!
//! The `/ws` clients are written by the threads that make the frames (`fanout`); each
//! TUIO-over-WebSocket and LeapJS client reads the shared broadcast channels itself: its queue is the channel's bound, and
//! when it falls behind the oldest frames are dropped (counted); gesture events have a longer
//! queue. Frames are paced by the client's own reading (`pace`): one that reads slowly gets
//! fewer frames, each fresh, and one that has read nothing, or whose send stays blocked, for
//! `stall_timeout` is disconnected. Client messages are size-limited; a malformed or unknown
//! one gets an `error` message and the connection stays.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::extract::ws::{close_code, CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::{broadcast, watch};
use tower_http::services::ServeDir;

use super::fanout::Fanout;
use super::hub::Hub;
use super::pace::{Pace, Pacer};
use crate::protocol::ws_json::{self, ClientMsg, Hello, Subscription};

#[derive(Clone)]
pub struct AppState {
    pub hub: Arc<Hub>,
    pub token: Option<String>,
    pub allowed_origins: Vec<String>,
    pub max_message_bytes: usize,
    pub stall_timeout: Duration,
    /// How far behind its reading a client may fall before its frames thin out.
    pub max_lag: Duration,
    /// Where the Leap device sits in the camera frame, for the LeapJS endpoint.
    pub leap_space: crate::protocol::leap_json::LeapSpace,
    /// The gesture configuration (its interaction box is LeapJS's).
    pub gestures: touchless_gestures::GestureConfig,
    /// The `/ws` clients.
    pub fanout: Arc<Fanout>,
    pub shutdown: watch::Receiver<bool>,
}

#[derive(serde::Deserialize)]
pub struct AuthQuery {
    token: Option<String>,
}

/// Token and Origin checks; `None` when allowed.
fn refuse(st: &AppState, q: &AuthQuery, headers: &HeaderMap) -> Option<Response> {
    if let Some(want) = &st.token {
        let header = headers
            .get("authorization")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .or_else(|| headers.get("x-touchless-token").and_then(|v| v.to_str().ok()));
        if q.token.as_deref() != Some(want.as_str()) && header != Some(want.as_str()) {
            return Some((StatusCode::UNAUTHORIZED, "a token is required (?token= or Authorization: Bearer)").into_response());
        }
    }
    if let Some(origin) = headers.get("origin").and_then(|v| v.to_str().ok()) {
        // The server's own pages (the demo it serves) are always allowed.
        let host = headers.get("host").and_then(|v| v.to_str().ok());
        let own = host.is_some_and(|h| origin.strip_prefix("http://").or_else(|| origin.strip_prefix("https://")) == Some(h));
        if !own && !st.allowed_origins.is_empty() && !st.allowed_origins.iter().any(|o| o == "*" || o == origin) {
            tracing::info!("refused a browser from origin {origin}");
            return Some((StatusCode::FORBIDDEN, "origin not allowed").into_response());
        }
    }
    None
}

pub fn router(st: AppState, web_root: Option<std::path::PathBuf>) -> Router {
    let r = Router::new()
        .route("/health", get(|| async { "ok\n" }))
        .route("/metrics", get(metrics))
        .route("/api/status", get(status))
        .route("/ws", get(ws_json_handler))
        .route("/tuio", get(tuio_ws_handler))
        .with_state(st);
    // Only the demo's own files, resolved inside its folder (a link out of it is not
    // followed; `package.json`, `node_modules/` and `test/` are not served).
    match web_root.and_then(|d| d.canonicalize().ok()) {
        Some(root) => r.fallback(move |req: axum::extract::Request| demo_file(root.clone(), req)),
        None => r,
    }
}

/// Whether a request path names one of the demo's own files: a page, script or style sheet
/// in the folder itself, a script under `vendor/` (d3), or anything under `data/`; no hidden
/// name, no `..`.
fn demo_path(path: &str) -> bool {
    let segs: Vec<&str> = path.trim_start_matches('/').split('/').collect();
    if segs.iter().any(|s| s.is_empty() || s.starts_with('.') || s.contains('\\')) {
        return path == "/";
    }
    match segs.as_slice() {
        [file] => [".html", ".js", ".css"].iter().any(|e| file.ends_with(e)),
        ["vendor", file] => file.ends_with(".js"),
        ["data", ..] => true,
        _ => false,
    }
}

async fn demo_file(root: std::path::PathBuf, req: axum::extract::Request) -> Response {
    use tower::ServiceExt;
    let path = req.uri().path().to_string();
    let inside = |p: &std::path::Path| p.canonicalize().is_ok_and(|c| c.starts_with(&root));
    let file = if path == "/" { root.join("index.html") } else { root.join(path.trim_start_matches('/')) };
    if !demo_path(&path) || !inside(&file) {
        return (StatusCode::NOT_FOUND, "not found").into_response();
    }
    match ServeDir::new(&root).oneshot(req).await {
        Ok(r) => r.into_response(),
        Err(e) => match e {},
    }
}

/// `/metrics` (Prometheus text); needs the token when one is set.
async fn metrics(State(st): State<AppState>, Query(q): Query<AuthQuery>, headers: HeaderMap) -> Response {
    if let Some(r) = refuse(&st, &q, &headers) {
        return r;
    }
    ([("content-type", "text/plain; version=0.0.4")], st.hub.metrics()).into_response()
}

/// `/api/status`; needs the token when one is set.
async fn status(State(st): State<AppState>, Query(q): Query<AuthQuery>, headers: HeaderMap) -> Response {
    use std::sync::atomic::Ordering;
    if let Some(r) = refuse(&st, &q, &headers) {
        return r;
    }
    let c = &st.hub.counters;
    let sources = st.hub.sources.lock().map(|s| s.clone()).unwrap_or_default();
    axum::Json(serde_json::json!({
        "protocol": ws_json::PROTOCOL,
        "version": env!("CARGO_PKG_VERSION"),
        "uptime_s": st.hub.started.elapsed().as_secs_f64(),
        "sources": sources,
        "clients": {"ws": c.ws_clients.load(Ordering::Relaxed), "tuio_ws": c.tuio_ws_clients.load(Ordering::Relaxed)},
        "frames": c.frames.load(Ordering::Relaxed),
        "dropped_messages": c.dropped_messages.load(Ordering::Relaxed),
    }))
    .into_response()
}

async fn ws_json_handler(State(st): State<AppState>, Query(q): Query<AuthQuery>, mut req: axum::extract::Request) -> Response {
    if let Some(r) = refuse(&st, &q, req.headers()) {
        return r;
    }
    let on_upgrade = req.extensions_mut().remove::<hyper::upgrade::OnUpgrade>();
    match super::fanout::handshake(req.method(), req.headers(), on_upgrade) {
        Ok((response, on_upgrade)) => {
            tokio::spawn(async move {
                match on_upgrade.await {
                    Ok(upgraded) => json_client(upgraded, st).await,
                    Err(e) => tracing::debug!("a WebSocket upgrade failed: {e}"),
                }
            });
            response
        }
        Err(refusal) => refusal,
    }
}

async fn tuio_ws_handler(ws: WebSocketUpgrade, State(st): State<AppState>, Query(q): Query<AuthQuery>, headers: HeaderMap) -> Response {
    if let Some(r) = refuse(&st, &q, &headers) {
        return r;
    }
    let max = st.max_message_bytes;
    ws_config(ws, max).on_upgrade(move |s| tuio_client(s, st))
}

/// The message limit, and a read buffer sized for client messages: tungstenite zeroes the
/// whole buffer on every poll of the read half, which a TUIO or LeapJS client's task does on
/// every frame it sends, and the default 128 KiB made that the server's largest per-client
/// cost.
pub(super) fn ws_config(ws: WebSocketUpgrade, max: usize) -> WebSocketUpgrade {
    ws.max_message_size(max).max_frame_size(max).read_buffer_size(super::fanout::READ_BUFFER)
}

/// What `send_all` and `read_failed` need of a WebSocket message type (axum's, and
/// tungstenite's under the fan-out).
pub(super) trait WsMessage: Sized {
    fn is_ping(&self) -> bool;
    fn is_close(&self) -> bool;
    /// The close frame for an over-long message (code 1009).
    fn close_too_long() -> Self;
}

impl WsMessage for Message {
    fn is_ping(&self) -> bool {
        matches!(self, Message::Ping(_))
    }
    fn is_close(&self) -> bool {
        matches!(self, Message::Close(_))
    }
    fn close_too_long() -> Self {
        Message::Close(Some(CloseFrame { code: close_code::SIZE, reason: "message too long".into() }))
    }
}

impl WsMessage for tungstenite::Message {
    fn is_ping(&self) -> bool {
        matches!(self, tungstenite::Message::Ping(_))
    }
    fn is_close(&self) -> bool {
        matches!(self, tungstenite::Message::Close(_))
    }
    fn close_too_long() -> Self {
        use tungstenite::protocol::frame::{coding::CloseCode, CloseFrame};
        tungstenite::Message::Close(Some(CloseFrame { code: CloseCode::Size, reason: "message too long".into() }))
    }
}

/// Send one message with the stall timeout; `false` when the client must go.
pub(super) async fn send<M: WsMessage>(tx: &mut (impl futures_util::Sink<M> + Unpin), m: M, st: &AppState) -> bool {
    send_all(tx, [Some(m), None, None, None], st).await
}

/// Send several messages with one flush (one write for the lot), under the stall timeout.
/// Pings are not counted as messages sent.
pub(super) async fn send_all<M: WsMessage>(tx: &mut (impl futures_util::Sink<M> + Unpin), msgs: [Option<M>; 4], st: &AppState) -> bool {
    let work = async {
        let mut n = 0;
        for m in msgs.into_iter().flatten() {
            n += u64::from(!m.is_ping());
            tx.feed(m).await?;
        }
        tx.flush().await.map(|_| n)
    };
    match tokio::time::timeout(st.stall_timeout, work).await {
        Ok(Ok(n)) => {
            Hub::inc(&st.hub.counters.messages_sent, n);
            true
        }
        Ok(Err(_)) => false,
        Err(_) => {
            Hub::inc(&st.hub.counters.slow_disconnects, 1);
            tracing::info!("disconnected a client stalled for {:?}", st.stall_timeout);
            false
        }
    }
}

struct Gauge(&'static str, Arc<Hub>);
impl Gauge {
    fn new(which: &'static str, hub: Arc<Hub>) -> Self {
        Gauge::counter(which, &hub).fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Gauge(which, hub)
    }
    fn counter<'a>(which: &str, hub: &'a Hub) -> &'a std::sync::atomic::AtomicU64 {
        if which == "ws" {
            &hub.counters.ws_clients
        } else {
            &hub.counters.tuio_ws_clients
        }
    }
}
impl Drop for Gauge {
    fn drop(&mut self) {
        Gauge::counter(self.0, &self.1).fetch_sub(1, std::sync::atomic::Ordering::Relaxed);
    }
}

/// A frame for a client paced by its reading.
pub(super) fn pace(p: &mut Pacer, st: &AppState) -> Pace {
    super::pace::pace_within(p, st.stall_timeout, &st.hub)
}

/// A Ping message after a paced frame, when one is due.
pub(super) fn ping_msg(ping: Option<&'static [u8]>) -> Option<Message> {
    ping.map(|p| Message::Ping(Bytes::from_static(p)))
}

/// One `/ws` client's task: its hello, then what it sends (subscriptions, pings, Pongs);
/// the fan-out's writers send it its frames and gesture events.
async fn json_client(upgraded: hyper::upgrade::Upgraded, st: AppState) {
    use tungstenite::Message as M;
    let _g = Gauge::new("ws", st.hub.clone());
    let (conn, ws) = st.fanout.accept(upgraded, st.max_lag, st.max_message_bytes).await;
    let _done = CloseOnDrop(conn.clone(), st.fanout.clone());
    let (mut tx, mut rx) = ws.split();
    let descs = st.hub.descs.lock().map(|d| d.clone()).unwrap_or_default();
    let hello = serde_json::to_string(&Hello::new(&descs, st.max_message_bytes)).unwrap_or_default();
    if !send(&mut tx, M::Text(hello.into()), &st).await {
        return;
    }
    st.fanout.serve(&conn);
    let mut shutdown = st.shutdown.clone();
    let mut stop = std::pin::pin!(shutdown.changed());
    loop {
        let pending = conn.has_pending();
        tokio::select! {
            biased;
            m = rx.next() => {
                let reply = match m {
                    Some(Ok(M::Text(t))) => client_text(t.as_str(), &conn, &st),
                    Some(Ok(M::Binary(_))) => {
                        Hub::inc(&st.hub.counters.bad_client_messages, 1);
                        Some(ws_json::error_msg("binary messages are not understood; send JSON text"))
                    }
                    Some(Ok(M::Pong(p))) => {
                        conn.pong(&p);
                        None
                    }
                    Some(Ok(M::Close(_))) | None => break,
                    Some(Ok(_)) => None,
                    Some(Err(e)) => {
                        read_failed(&e, &mut tx, &mut rx, &st).await;
                        break;
                    }
                };
                if let Some(r) = reply {
                    if !send(&mut tx, M::Text(r.into()), &st).await {
                        return;
                    }
                }
            }
            _ = conn.woken() => {
                if conn.gone() {
                    break;
                }
            }
            r = conn.drain(), if pending => {
                if r.is_err() {
                    break;
                }
            }
            _ = &mut stop => {
                let _ = tokio::time::timeout(st.stall_timeout, tx.send(M::Close(None))).await;
                break;
            }
        }
    }
}

/// The writers let a client go once its task ends, however it ends.
struct CloseOnDrop(Arc<super::fanout::Conn>, Arc<Fanout>);
impl Drop for CloseOnDrop {
    fn drop(&mut self) {
        self.1.remove(&self.0);
    }
}

/// A `/ws` client's text message: a subscription (no reply), a ping (its pong), or an error.
fn client_text(t: &str, conn: &super::fanout::Conn, st: &AppState) -> Option<String> {
    match serde_json::from_str::<ClientMsg>(t) {
        Ok(ClientMsg::Subscribe { channels, users, sources }) => {
            conn.subscribe(Subscription { channels, users, sources });
            None
        }
        Ok(ClientMsg::Ping { id }) => Some(ws_json::pong_msg(id)),
        Err(e) => {
            Hub::inc(&st.hub.counters.bad_client_messages, 1);
            Some(ws_json::error_msg(&format!("bad message: {e}")))
        }
    }
}

/// A client's read failed: a protocol violation is counted, and an over-long message is
/// answered with close code 1009 (message too big). A client that just went away (a tab
/// closed, the network dropped) sent nothing bad.
pub(super) async fn read_failed<M: WsMessage, E>(
    e: &(dyn std::error::Error + Send + Sync + 'static),
    tx: &mut (impl futures_util::Sink<M> + Unpin),
    rx: &mut (impl futures_util::Stream<Item = Result<M, E>> + Unpin),
    st: &AppState,
) {
    if is_protocol_violation(e) {
        Hub::inc(&st.hub.counters.bad_client_messages, 1);
    }
    if is_too_long(e) {
        let _ = tokio::time::timeout(st.stall_timeout, tx.send(M::close_too_long())).await;
        // Linger until the client answers the close (or half a second): a socket closed at
        // once, with the rest of the long message unread, is reset, and the client, busy
        // writing its Pong, may see the reset before the close frame.
        let _ = tokio::time::timeout(CLOSE_LINGER, async {
            while let Some(m) = rx.next().await {
                match m {
                    Ok(m) if m.is_close() => break,
                    Ok(_) => {}
                    Err(_) => tokio::time::sleep(CLOSE_LINGER).await,
                }
            }
        })
        .await;
    }
    tracing::debug!("client read error: {e}");
}

/// How long a socket closed for an over-long message waits for the client's close.
const CLOSE_LINGER: Duration = Duration::from_millis(500);

/// Whether a WebSocket read error is a message or frame over the size limit.
fn is_too_long(e: &(dyn std::error::Error + 'static)) -> bool {
    use tungstenite::error::{CapacityError, Error as WsError};
    let mut src = Some(e);
    while let Some(s) = src {
        if let Some(WsError::Capacity(c)) = s.downcast_ref::<WsError>() {
            return matches!(c, CapacityError::MessageTooLong { .. });
        }
        src = s.source();
    }
    false
}

/// Whether a WebSocket read error is the client's doing (an over-long message, a malformed
/// frame, invalid UTF-8), not its connection going away (reset, closed without a handshake).
fn is_protocol_violation(e: &(dyn std::error::Error + 'static)) -> bool {
    use tungstenite::error::{Error as WsError, ProtocolError};
    let mut src = Some(e);
    while let Some(s) = src {
        if let Some(t) = s.downcast_ref::<WsError>() {
            return !matches!(
                t,
                WsError::ConnectionClosed
                    | WsError::AlreadyClosed
                    | WsError::Io(_)
                    | WsError::Protocol(ProtocolError::ResetWithoutClosingHandshake)
            );
        }
        src = s.source();
    }
    // An error of another kind (not from the WebSocket layer): count it, it is rare.
    true
}

async fn tuio_client(socket: WebSocket, st: AppState) {
    let _g = Gauge::new("tuio", st.hub.clone());
    let mut frames = st.hub.tuio.subscribe();
    let mut shutdown = st.shutdown.clone();
    let (mut tx, mut rx) = socket.split();
    let mut pacer = Pacer::new(st.max_lag);
    loop {
        tokio::select! {
            r = frames.recv() => match r {
                Ok(m) => {
                    let ping = match pace(&mut pacer, &st) {
                        Pace::Send(ping) => ping_msg(ping),
                        Pace::Drop => continue,
                        Pace::Cut => return,
                    };
                    let b = |i: usize| m.tuio1.get(i).map(|b| Message::Binary(b.clone()));
                    if !send_all(&mut tx, [b(0), b(1), b(2), ping], &st).await {
                        return;
                    }
                }
                Err(broadcast::error::RecvError::Lagged(n)) => Hub::inc(&st.hub.counters.dropped_messages, n),
                Err(broadcast::error::RecvError::Closed) => break,
            },
            m = rx.next() => match m {
                Some(Ok(Message::Pong(p))) => pacer.pong(&p, Instant::now()),
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                _ => {}
            },
            _ = shutdown.changed() => break,
        }
    }
}

/// TUIO over UDP: every frame's TUIO 1.1 bundles to `tuio1`, its TUIO 2.0 bundle to `tuio2`.
pub async fn udp_sender(hub: Arc<Hub>, tuio1: Vec<SocketAddr>, tuio2: Vec<SocketAddr>, mut shutdown: watch::Receiver<bool>) {
    if tuio1.is_empty() && tuio2.is_empty() {
        return;
    }
    let sock = match tokio::net::UdpSocket::bind("0.0.0.0:0").await {
        Ok(s) => s,
        Err(e) => {
            tracing::error!("cannot open a UDP socket for TUIO: {e}");
            return;
        }
    };
    let mut frames = hub.tuio.subscribe();
    let mut warned = false;
    loop {
        tokio::select! {
            r = frames.recv() => match r {
                Ok(m) => {
                    let mut sends: Vec<(SocketAddr, Bytes)> = Vec::with_capacity(tuio1.len() * 3 + tuio2.len());
                    for a in &tuio1 {
                        for b in &m.tuio1 {
                            sends.push((*a, b.clone()));
                        }
                    }
                    for a in &tuio2 {
                        sends.push((*a, m.tuio2.clone()));
                    }
                    for (addr, b) in sends {
                        match sock.send_to(&b, addr).await {
                            Ok(_) => Hub::inc(&hub.counters.udp_packets, 1),
                            Err(e) => {
                                Hub::inc(&hub.counters.udp_errors, 1);
                                if !warned {
                                    tracing::warn!("TUIO to {addr}: {e}");
                                    warned = true;
                                }
                            }
                        }
                    }
                }
                Err(broadcast::error::RecvError::Lagged(n)) => Hub::inc(&hub.counters.dropped_messages, n),
                Err(broadcast::error::RecvError::Closed) => break,
            },
            _ = shutdown.changed() => break,
        }
    }
}
