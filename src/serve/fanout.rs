//! The `/ws` JSON stream's fan-out: each frame's messages are encoded once, by the engine,
//! and the engine's own thread then puts them on every client's socket, as the loopback
//! floor's one writer does: per frame, one non-blocking vectored write of the shared buffers
//! to each socket in turn. No task is woken per client, nor any per frame. Other nodes'
//! frames (from the MQTT task) and the room channel's (from the room task) are written the
//! same way by the task that makes them. What a full socket does not take waits in that
//! client's own buffer, ahead of anything later, and the client's task finishes it once the
//! socket drains: no writer ever waits on a socket.
//!
//! Each client's task only reads: subscriptions, pings, and the Pongs that pace it (`pace`).
//! Its replies go through the same buffer, so every message leaves whole and in order.

use std::io::{self, IoSlice};
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::task::{Context, Poll, Waker};
use std::time::{Duration, Instant};

use axum::extract::ws::Utf8Bytes;
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use hyper::upgrade::{OnUpgrade, Upgraded};
use hyper_util::rt::TokioIo;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf, ReadHalf, WriteHalf};
use tokio::sync::Notify;

use super::hub::{FrameMsg, GestureMsg, Hub, PreviewMsg};
use super::hub::{REMOTE_SOURCE_BASE, ROOM_SOURCE};
use super::pace::{pace_within, Pace, Pacer};
use super::room::SourcePose;
use crate::protocol::ws_json::{self, Channel, Subscription};

/// Read buffer of each WebSocket (bytes); longer messages take several reads.
pub(super) const READ_BUFFER: usize = 4096;

/// The most a client's buffer holds (bytes) before the client is cut off as too far behind.
/// Frames are paced well before this; gesture events are not, so this bounds a stalled one.
const MAX_PENDING: usize = 1 << 20;

/// The error of a client whose buffer passed [`MAX_PENDING`].
#[derive(Debug)]
struct TooFarBehind;

impl std::fmt::Display for TooFarBehind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the client is more than {MAX_PENDING} bytes behind")
    }
}

impl std::error::Error for TooFarBehind {}

type Io = TokioIo<Upgraded>;

/// A WebSocket handshake's checks (RFC 6455 section 4.2.1), as axum's own: the 101 response
/// to send and the connection to take over, or the refusal.
pub fn handshake(method: &Method, headers: &HeaderMap, on_upgrade: Option<OnUpgrade>) -> Result<(Response, OnUpgrade), Response> {
    let has = |name: header::HeaderName, want: &str| {
        headers.get_all(name).iter().any(|v| v.to_str().is_ok_and(|v| v.split(',').any(|t| t.trim().eq_ignore_ascii_case(want))))
    };
    let refuse = |why: &'static str| Err((StatusCode::BAD_REQUEST, why).into_response());
    if method != Method::GET {
        return Err((StatusCode::METHOD_NOT_ALLOWED, "a WebSocket handshake is a GET").into_response());
    }
    if !has(header::CONNECTION, "upgrade") || !has(header::UPGRADE, "websocket") {
        return Err((StatusCode::UPGRADE_REQUIRED, "this is a WebSocket endpoint: connect with a WebSocket client").into_response());
    }
    if !has(header::SEC_WEBSOCKET_VERSION, "13") {
        return refuse("Sec-WebSocket-Version must be 13");
    }
    let Some(key) = headers.get(header::SEC_WEBSOCKET_KEY) else {
        return refuse("Sec-WebSocket-Key is missing");
    };
    let Some(on_upgrade) = on_upgrade else {
        return refuse("this connection cannot be upgraded");
    };
    let accept = tungstenite::handshake::derive_accept_key(key.as_bytes());
    let mut r = StatusCode::SWITCHING_PROTOCOLS.into_response();
    let h = r.headers_mut();
    h.insert(header::CONNECTION, HeaderValue::from_static("upgrade"));
    h.insert(header::UPGRADE, HeaderValue::from_static("websocket"));
    if let Ok(v) = HeaderValue::from_str(&accept) {
        h.insert(header::SEC_WEBSOCKET_ACCEPT, v);
    }
    Ok((r, on_upgrade))
}

/// One client's outgoing side, shared by the writers and the client's own task.
struct Out<W = WriteHalf<Io>> {
    io: W,
    /// Bytes accepted and not yet written: `pending[done..]`, whole messages, in order.
    pending: Vec<u8>,
    done: usize,
    pacer: Pacer,
    sub: Subscription,
    /// The client must go (its socket failed, or it fell too far behind).
    gone: bool,
}

impl<W: AsyncWrite + Unpin> Out<W> {
    fn new(io: W, pacer: Pacer) -> Self {
        Out { io, pending: Vec::new(), done: 0, pacer, sub: Subscription::default(), gone: false }
    }

    /// Write what waits; `Ready` once all of it is written.
    fn poll_drain(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        while self.done < self.pending.len() {
            match Pin::new(&mut self.io).poll_write(cx, &self.pending[self.done..]) {
                Poll::Ready(Ok(0)) => return Poll::Ready(Err(io::ErrorKind::WriteZero.into())),
                Poll::Ready(Ok(n)) => self.done += n,
                Poll::Ready(Err(e)) => return Poll::Ready(Err(e)),
                Poll::Pending => {
                    // Keep the buffer from creeping: move the rest to its front now and then.
                    if self.done > self.pending.len() / 2 {
                        self.pending.drain(..self.done);
                        self.done = 0;
                    }
                    return Poll::Pending;
                }
            }
        }
        self.pending.clear();
        self.done = 0;
        Poll::Ready(Ok(()))
    }

    fn has_pending(&self) -> bool {
        self.done < self.pending.len()
    }

    /// Write `parts` (whole messages) after what waits, without waiting: what the socket does
    /// not take now waits in `pending`. `Ok(true)` when all of it is written.
    fn write_now(&mut self, parts: &[&[u8]]) -> io::Result<bool> {
        let mut cx = Context::from_waker(Waker::noop());
        let total: usize = parts.iter().map(|p| p.len()).sum();
        let mut off = 0;
        if !self.has_pending() {
            while off < total {
                let mut slices = [IoSlice::new(&[]); MAX_PARTS];
                let k = slices_from(parts, off, &mut slices);
                match Pin::new(&mut self.io).poll_write_vectored(&mut cx, &slices[..k]) {
                    Poll::Ready(Ok(0)) => return Err(io::ErrorKind::WriteZero.into()),
                    Poll::Ready(Ok(n)) => off += n,
                    Poll::Ready(Err(e)) => return Err(e),
                    Poll::Pending => break,
                }
            }
            if off == total {
                return Ok(true);
            }
        }
        self.keep(parts, off)?;
        match self.poll_drain(&mut cx) {
            Poll::Ready(r) => r.map(|_| true),
            Poll::Pending => Ok(false),
        }
    }

    /// Keep `parts` from byte `off` on for later.
    fn keep(&mut self, parts: &[&[u8]], off: usize) -> io::Result<()> {
        let mut slices = [IoSlice::new(&[]); MAX_PARTS];
        let k = slices_from(parts, off, &mut slices);
        for s in &slices[..k] {
            self.pending.extend_from_slice(s);
        }
        if self.pending.len() - self.done > MAX_PENDING {
            return Err(io::Error::other(TooFarBehind));
        }
        Ok(())
    }
}

/// The most parts one write takes: a frame's hands and touches messages, each a header and a
/// body, and a Ping.
const MAX_PARTS: usize = 5;

/// The `IoSlice`s of `parts` from byte `off` on (at most `out.len()`); how many.
fn slices_from<'a>(parts: &[&'a [u8]], mut off: usize, out: &mut [IoSlice<'a>]) -> usize {
    debug_assert!(parts.len() <= out.len(), "{} parts for {} slices", parts.len(), out.len());
    let mut k = 0;
    for p in parts {
        if off >= p.len() {
            off -= p.len();
            continue;
        }
        if k == out.len() {
            break;
        }
        out[k] = IoSlice::new(&p[off..]);
        off = 0;
        k += 1;
    }
    k
}

/// The header of an unmasked, final text frame of `len` bytes, and its length.
fn text_head(len: usize) -> ([u8; 10], usize) {
    let mut h = [0u8; 10];
    h[0] = 0x81;
    if len < 126 {
        h[1] = len as u8;
        (h, 2)
    } else if len <= usize::from(u16::MAX) {
        h[1] = 126;
        h[2..4].copy_from_slice(&(len as u16).to_be_bytes());
        (h, 4)
    } else {
        h[1] = 127;
        h[2..10].copy_from_slice(&(len as u64).to_be_bytes());
        (h, 10)
    }
}

/// Every Ping frame the pacer may ask for: `0x89`, length 1, the tag.
static PINGS: [[u8; 3]; 256] = {
    let mut t = [[0x89, 1, 0]; 256];
    let mut i = 0;
    while i < 256 {
        t[i][2] = i as u8;
        i += 1;
    }
    t
};

/// One `/ws` client.
pub struct Conn {
    out: Mutex<Out>,
    /// Something for the client's task: writes left over, or the client must go.
    wake: Notify,
    closed: AtomicBool,
}

impl Conn {
    fn lock(&self) -> MutexGuard<'_, Out> {
        self.out.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Write whole messages at once or leave them for the client's task; on failure the
    /// client is marked to go.
    fn put(&self, o: &mut Out, parts: &[&[u8]], hub: &Hub) -> bool {
        match o.write_now(parts) {
            Ok(true) => true,
            Ok(false) => {
                self.wake.notify_one();
                true
            }
            Err(e) => {
                if e.get_ref().is_some_and(|e| e.is::<TooFarBehind>()) {
                    Hub::inc(&hub.counters.slow_disconnects, 1);
                }
                tracing::debug!("a client's write failed: {e}");
                o.gone = true;
                self.wake.notify_one();
                false
            }
        }
    }

    /// One frame for this client, paced by its reading.
    /// `wire` is the frame's hands and touches messages as they go on the wire, for the
    /// clients that take both as they are.
    fn frame(&self, m: &FrameMsg, wire: &Wire, f: &Fanout, hub: &Hub) {
        let mut o = self.lock();
        if o.gone || !wants_frame(m, &o.sub) {
            return;
        }
        let Some(ping) = self.pace(&mut o, f, hub) else {
            return;
        };
        let plain = m.source != ROOM_SOURCE && !o.sub.filters_users() && o.sub.wants(Channel::Hands) && o.sub.wants(Channel::Touches);
        if plain {
            if self.put(&mut o, &[&wire.bytes, ping], hub) {
                Hub::inc(&hub.counters.messages_sent, wire.messages);
                hub.counters.send_latency.record(m.done.elapsed().as_micros() as u64);
            }
            return;
        }
        let msgs = frame_out(m, &o.sub, &f.room_poses);
        let heads = msgs.each_ref().map(|t| t.as_ref().map(|t| text_head(t.len())));
        let mut parts: [&[u8]; MAX_PARTS] = [&[]; MAX_PARTS];
        let mut n = 0;
        for (t, h) in msgs.iter().zip(&heads) {
            if let (Some(t), Some((h, hl))) = (t, h) {
                parts[2 * n] = &h[..*hl];
                parts[2 * n + 1] = t.as_str().as_bytes();
                n += 1;
            }
        }
        parts[2 * n] = ping;
        if self.put(&mut o, &parts[..2 * n + 1], hub) {
            Hub::inc(&hub.counters.messages_sent, n as u64);
            if m.source != ROOM_SOURCE {
                hub.counters.send_latency.record(m.done.elapsed().as_micros() as u64);
            }
        }
    }

    /// A depth preview, paced as frames are.
    fn preview(&self, m: &PreviewMsg, f: &Fanout, hub: &Hub) {
        let mut o = self.lock();
        if o.gone || !o.sub.wants(Channel::Preview) || !o.sub.source_ok(m.source) {
            return;
        }
        let Some(ping) = self.pace(&mut o, f, hub) else {
            return;
        };
        let (h, hl) = text_head(m.json.len());
        if self.put(&mut o, &[&h[..hl], m.json.as_str().as_bytes(), ping], hub) {
            Hub::inc(&hub.counters.messages_sent, 1);
        }
    }

    /// Whether a paced message goes, with the Ping frame to write after it (empty when none
    /// is due); a stalled client is marked to go.
    fn pace(&self, o: &mut Out, f: &Fanout, hub: &Hub) -> Option<&'static [u8]> {
        match pace_within(&mut o.pacer, f.stall_timeout, hub) {
            Pace::Send(ping) => Some(ping.map_or(&[], |p| &PINGS[usize::from(p[0])])),
            Pace::Drop => None,
            Pace::Cut => {
                o.gone = true;
                self.wake.notify_one();
                None
            }
        }
    }

    /// One message of gesture events, not paced: a slow client keeps its events.
    fn gesture(&self, m: &GestureMsg, hub: &Hub) {
        let mut o = self.lock();
        if o.gone || !o.sub.wants(Channel::Gestures) || !o.sub.source_ok(m.source) {
            return;
        }
        let Some(text) = gestures_for(m, &o.sub) else {
            return;
        };
        let (h, hl) = text_head(text.len());
        if self.put(&mut o, &[&h[..hl], text.as_str().as_bytes()], hub) {
            Hub::inc(&hub.counters.messages_sent, 1);
        }
    }
}

/// What the WebSocket layer of a client's task reads and writes: the socket's read half,
/// and the client's shared buffer for its replies.
pub struct ConnIo {
    rd: ReadHalf<Io>,
    conn: Arc<Conn>,
}

impl AsyncRead for ConnIo {
    fn poll_read(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &mut ReadBuf<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.rd).poll_read(cx, buf)
    }
}

impl AsyncWrite for ConnIo {
    fn poll_write(self: Pin<&mut Self>, _cx: &mut Context<'_>, buf: &[u8]) -> Poll<io::Result<usize>> {
        let mut o = self.conn.lock();
        if o.gone {
            return Poll::Ready(Err(io::ErrorKind::BrokenPipe.into()));
        }
        // Taken whole, behind what the writers left: a message never interleaves another.
        let r = o.keep(&[buf], 0).map(|_| buf.len());
        Poll::Ready(r)
    }
    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        self.conn.lock().poll_drain(cx)
    }
    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let mut o = self.conn.lock();
        match o.poll_drain(cx) {
            Poll::Ready(Ok(())) => Pin::new(&mut o.io).poll_shutdown(cx),
            other => other,
        }
    }
}

/// The `/ws` clients, and what writing to them needs.
pub struct Fanout {
    conns: Mutex<Vec<Arc<Conn>>>,
    /// Bumped whenever a client comes or goes, so that writers refresh their lists.
    generation: AtomicU64,
    /// Clients accepted so far.
    accepted: AtomicU64,
    stall_timeout: Duration,
    /// The sources' poses in the room frame (for hands encoded again for a client's filter).
    room_poses: Arc<[SourcePose]>,
}

/// One writer's own list of the clients, brought up to date when clients came or went (an
/// allocation only then), and its buffer for a frame's messages.
#[derive(Default)]
pub struct Clients {
    generation: u64,
    conns: Vec<Arc<Conn>>,
    wire: Wire,
}

/// A frame's hands and touches messages, framed for the wire once for every client that
/// takes them unfiltered: each such client's write is this buffer (and its Ping, when due).
#[derive(Default)]
struct Wire {
    bytes: Vec<u8>,
    messages: u64,
}

impl Wire {
    fn set(&mut self, m: &FrameMsg) {
        self.bytes.clear();
        self.messages = 0;
        for t in [&m.hands_json, &m.touches_json].into_iter().filter(|t| !t.is_empty()) {
            let (h, hl) = text_head(t.len());
            self.bytes.extend_from_slice(&h[..hl]);
            self.bytes.extend_from_slice(t.as_str().as_bytes());
            self.messages += 1;
        }
    }
}

impl Fanout {
    pub fn new(stall_timeout: Duration, room_poses: Arc<[SourcePose]>) -> Arc<Fanout> {
        Arc::new(Fanout {
            conns: Mutex::new(Vec::new()),
            generation: AtomicU64::new(1),
            accepted: AtomicU64::new(0),
            stall_timeout,
            room_poses,
        })
    }

    /// Take over an upgraded connection: the client's socket becomes a [`Conn`], and a
    /// WebSocket over [`ConnIo`] for its task to read.
    pub async fn accept(
        &self,
        upgraded: Upgraded,
        max_lag: Duration,
        max_message_bytes: usize,
    ) -> (Arc<Conn>, tokio_tungstenite::WebSocketStream<ConnIo>) {
        let (rd, wr) = tokio::io::split(TokioIo::new(upgraded));
        // Successive clients' Pings 37 ms apart (modulo `PING_EVERY`): their Pongs spread
        // over the frames.
        let k = self.accepted.fetch_add(1, Ordering::Relaxed);
        let pacer = Pacer::with_phase(max_lag, Duration::from_millis(37 * k), Instant::now());
        let out = Out::new(wr, pacer);
        let conn = Arc::new(Conn { out: Mutex::new(out), wake: Notify::new(), closed: AtomicBool::new(false) });
        let cfg = tungstenite::protocol::WebSocketConfig::default()
            .max_message_size(Some(max_message_bytes))
            .max_frame_size(Some(max_message_bytes))
            .read_buffer_size(READ_BUFFER);
        let io = ConnIo { rd, conn: conn.clone() };
        let ws = tokio_tungstenite::WebSocketStream::from_raw_socket(io, tungstenite::protocol::Role::Server, Some(cfg)).await;
        (conn, ws)
    }

    /// Start writing frames to `conn` (after its hello).
    pub fn serve(&self, conn: &Arc<Conn>) {
        if let Ok(mut c) = self.conns.lock() {
            c.push(conn.clone());
        }
        self.generation.fetch_add(1, Ordering::Release);
    }

    /// The client of `conn` is gone: the writers let it go.
    pub fn remove(&self, conn: &Conn) {
        conn.closed.store(true, Ordering::Release);
        self.generation.fetch_add(1, Ordering::Release);
    }

    /// Bring a writer's list up to date.
    fn refresh(&self, mine: &mut Clients) {
        let g = self.generation.load(Ordering::Acquire);
        if g == mine.generation {
            return;
        }
        if let Ok(mut all) = self.conns.lock() {
            all.retain(|c| !c.closed.load(Ordering::Acquire));
            mine.conns.clone_from(&all);
            mine.generation = g;
        }
    }

    /// Write one frame to every client that wants it, paced by each one's reading.
    pub fn frame(&self, mine: &mut Clients, m: &FrameMsg, hub: &Hub) {
        self.refresh(mine);
        if mine.conns.is_empty() {
            return;
        }
        mine.wire.set(m);
        let wire = &mine.wire;
        mine.conns.iter().for_each(|c| c.frame(m, wire, self, hub));
    }

    /// Write one gesture message to every client that wants it.
    pub fn gesture(&self, mine: &mut Clients, m: &GestureMsg, hub: &Hub) {
        self.refresh(mine);
        mine.conns.iter().for_each(|c| c.gesture(m, hub));
    }

    /// Write one depth preview to every client that wants it, paced.
    pub fn preview(&self, mine: &mut Clients, m: &PreviewMsg, hub: &Hub) {
        self.refresh(mine);
        mine.conns.iter().for_each(|c| c.preview(m, self, hub));
    }
}

impl Conn {
    /// The client's subscription changed.
    pub fn subscribe(&self, sub: Subscription) {
        self.lock().sub = sub;
    }
    pub fn pong(&self, payload: &[u8]) {
        self.lock().pacer.pong(payload, Instant::now());
    }
    /// Whether the writers marked the client to go.
    pub fn gone(&self) -> bool {
        self.lock().gone
    }
    pub fn has_pending(&self) -> bool {
        self.lock().has_pending()
    }
    /// Wait until the writers have something for the client's task.
    pub async fn woken(&self) {
        self.wake.notified().await
    }
    /// Write what the writers left over, with the task's own waker.
    pub async fn drain(&self) -> io::Result<()> {
        std::future::poll_fn(|cx| self.lock().poll_drain(cx)).await
    }
}

/// The gesture message a client with subscription `sub` gets: the shared one, or its own
/// users' events (none when none of them is its).
fn gestures_for(m: &GestureMsg, sub: &Subscription) -> Option<Utf8Bytes> {
    if !sub.filters_users() {
        return Some(m.json.clone());
    }
    if is_remote(m.source) {
        filter_users_json(&m.json, "events", sub).filter(|(_, n)| *n > 0).map(|(t, _)| t)
    } else {
        ws_json::gestures_msg(m.source, m.frame, m.t_ms, &m.events, |u| sub.user_ok(u)).map(Into::into)
    }
}

/// Whether a client with subscription `sub` wants anything of a frame.
fn wants_frame(m: &FrameMsg, sub: &Subscription) -> bool {
    if m.source == ROOM_SOURCE {
        return sub.wants(Channel::Room);
    }
    sub.source_ok(m.source) && (sub.wants(Channel::Hands) || sub.wants(Channel::Touches))
}

/// What a frame `wants_frame` passed gives a client with subscription `sub`: its hands and
/// touches messages, or the room channel's message.
fn frame_out(m: &FrameMsg, sub: &Subscription, room_poses: &[SourcePose]) -> [Option<Utf8Bytes>; 2] {
    if m.source == ROOM_SOURCE {
        return [Some(m.hands_json.clone()), None];
    }
    let f = sub.filters_users();
    let mut out: [Option<Utf8Bytes>; 2] = [None, None];
    if f && is_remote(m.source) {
        // Another node's frame: its hands and touches are only JSON; filter that.
        if sub.wants(Channel::Hands) {
            out[0] = filter_users_json(&m.hands_json, "hands", sub).map(|(t, _)| t);
        }
        if sub.wants(Channel::Touches) && !m.touches_json.is_empty() {
            out[1] = filter_users_json(&m.touches_json, "touches", sub).map(|(t, _)| t);
        }
        return out;
    }
    if sub.wants(Channel::Hands) {
        out[0] = Some(if f {
            let pose = room_poses.iter().find(|p| p.source == m.source).copied();
            let to_room = pose.map(|p| move |q| p.apply(q));
            let to_room = to_room.as_ref().map(|f| f as &dyn Fn([f32; 3]) -> [f32; 3]);
            ws_json::hands_msg(m.source, m.frame, m.t_ms, &m.hands, |u| sub.user_ok(u), to_room).into()
        } else {
            m.hands_json.clone()
        });
    }
    // Another node's frame whose touches never came has none to send.
    if sub.wants(Channel::Touches) && !m.touches_json.is_empty() {
        out[1] = Some(if f {
            ws_json::touches_msg(m.source, m.frame, m.t_ms, &m.touches, |u| sub.user_ok(u)).into()
        } else {
            m.touches_json.clone()
        });
    }
    out
}

/// Whether a hub source id is another node's (over MQTT).
fn is_remote(source: u32) -> bool {
    (REMOTE_SOURCE_BASE..ROOM_SOURCE).contains(&source)
}

/// Another node's message with only the items of `list` (hands, touches, events) whose
/// `user` the subscription keeps, and how many were kept; none if it is not such a message.
fn filter_users_json(json: &Utf8Bytes, list: &str, sub: &Subscription) -> Option<(Utf8Bytes, usize)> {
    let mut v: serde_json::Value = serde_json::from_str(json.as_str()).ok()?;
    let items = v.get_mut(list)?.as_array_mut()?;
    items.retain(|it| it.get("user").and_then(|u| u.as_u64()).is_some_and(|u| sub.user_ok(u as u32)));
    let n = items.len();
    Some((v.to_string().into(), n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::AsyncReadExt;

    #[tokio::test]
    async fn what_a_full_socket_leaves_goes_out_later_whole_and_in_order() {
        // A pipe that holds 64 bytes stands for a socket whose buffer is full.
        let (wr, mut rd) = tokio::io::duplex(64);
        let mut o = Out::new(wr, Pacer::new(Duration::from_millis(250)));
        let a = [b'a'; 50];
        let b = [b'b'; 50];
        let c = [b'c'; 30];
        assert!(!o.write_now(&[&a, &b]).expect("write"), "64 of 100 bytes fit");
        assert_eq!(o.pending.len() - o.done, 36);
        // A later message queues behind the rest, even though the pipe has no room anyway.
        assert!(!o.write_now(&[&c]).expect("write"));
        assert_eq!(o.pending.len() - o.done, 66);
        let mut got = Vec::new();
        let mut buf = [0u8; 256];
        while got.len() < 130 {
            let k = rd.read(&mut buf).await.expect("read");
            got.extend_from_slice(&buf[..k]);
            std::future::poll_fn(|cx| match o.poll_drain(cx) {
                Poll::Pending => Poll::Ready(Ok(())),
                r => r,
            })
            .await
            .expect("drain");
        }
        let want: Vec<u8> = a.iter().chain(&b).chain(&c).copied().collect();
        assert_eq!(got, want);
        assert!(!o.has_pending());
        // With the pipe empty, a message goes at once.
        assert!(o.write_now(&[&c]).expect("write"));
    }

    #[test]
    fn a_client_too_far_behind_is_refused() {
        let (wr, _rd) = tokio::io::duplex(16);
        let mut o = Out::new(wr, Pacer::new(Duration::from_millis(250)));
        let big = vec![0u8; MAX_PENDING / 2];
        assert!(o.keep(&[&big], 0).is_ok());
        assert!(o.keep(&[&big, &big], 0).is_err());
    }

    #[test]
    fn text_heads_follow_rfc_6455() {
        assert_eq!(&text_head(5).0[..2], &[0x81, 5]);
        assert_eq!(&text_head(2000).0[..4], &[0x81, 126, 0x07, 0xd0]);
        let (h, n) = text_head(70_000);
        assert_eq!(n, 10);
        assert_eq!(&h[..10], &[0x81, 127, 0, 0, 0, 0, 0, 1, 0x11, 0x70]);
        assert_eq!(PINGS[200], [0x89, 1, 200]);
    }

    #[test]
    fn slices_start_at_the_offset() {
        let parts: [&[u8]; 3] = [b"ab", b"cde", b"f"];
        let mut out = [IoSlice::new(&[]); MAX_PARTS];
        let k = slices_from(&parts, 3, &mut out);
        assert_eq!(k, 2);
        assert_eq!(&*out[0], b"de");
        assert_eq!(&*out[1], b"f");
        assert_eq!(slices_from(&parts, 6, &mut out), 0);
    }
}
