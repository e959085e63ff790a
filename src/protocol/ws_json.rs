//! The WebSocket JSON protocol, `touchless-ws/1` (docs/websocket-protocol.md, schema in
//! docs/websocket-protocol.schema.json). Server messages carry a `type`: `hello` on connect,
//! then per frame `hands`, `touches`, `gestures` (only when a gesture event happened) and, at
//! a low rate, `preview`; `pong` and `error` answer the client. Client messages:
//! `subscribe` (channels, and optional user and source filters) and `ping`.

use serde::{Deserialize, Serialize};
use touchless_gestures::{GestureEvent, Touch};

use crate::track::TrackedHand;

pub const PROTOCOL: &str = "touchless-ws/1";

/// Channels a client may subscribe to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    Touches,
    Hands,
    Gestures,
    Preview,
    /// Every hand in the room frame, merged across sensors (when sources have poses).
    Room,
}

pub const ALL_CHANNELS: [Channel; 5] = [Channel::Touches, Channel::Hands, Channel::Gestures, Channel::Preview, Channel::Room];
/// What a client that asks for nothing receives.
pub const DEFAULT_CHANNELS: [Channel; 3] = [Channel::Touches, Channel::Hands, Channel::Gestures];

#[derive(Debug, Clone, Serialize)]
pub struct SourceDesc {
    pub id: u32,
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    /// Pinhole intrinsics (px), to project millimetres (joints) into the image.
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

#[derive(Debug, Serialize)]
pub struct Hello<'a> {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub protocol: &'static str,
    pub server: &'static str,
    pub sources: &'a [SourceDesc],
    pub channels: [Channel; 5],
    pub default_channels: [Channel; 3],
    pub max_message_bytes: usize,
}

impl<'a> Hello<'a> {
    pub fn new(sources: &'a [SourceDesc], max_message_bytes: usize) -> Self {
        Hello {
            kind: "hello",
            protocol: PROTOCOL,
            server: concat!("touchless ", env!("CARGO_PKG_VERSION")),
            sources,
            channels: ALL_CHANNELS,
            default_channels: DEFAULT_CHANNELS,
            max_message_bytes,
        }
    }
}

/// A client message.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ClientMsg {
    Subscribe {
        channels: Vec<Channel>,
        /// Only these users' hands, touches and gestures.
        #[serde(default)]
        users: Option<Vec<u32>>,
        /// Only these sources.
        #[serde(default)]
        sources: Option<Vec<u32>>,
    },
    Ping {
        #[serde(default)]
        id: Option<u64>,
    },
}

/// A client's subscription.
#[derive(Debug, Clone, PartialEq)]
pub struct Subscription {
    pub channels: Vec<Channel>,
    pub users: Option<Vec<u32>>,
    pub sources: Option<Vec<u32>>,
}

impl Default for Subscription {
    fn default() -> Self {
        Subscription { channels: DEFAULT_CHANNELS.to_vec(), users: None, sources: None }
    }
}

impl Subscription {
    pub fn wants(&self, c: Channel) -> bool {
        self.channels.contains(&c)
    }
    pub fn filters_users(&self) -> bool {
        self.users.is_some()
    }
    pub fn user_ok(&self, u: u32) -> bool {
        self.users.as_ref().is_none_or(|us| us.contains(&u))
    }
    pub fn source_ok(&self, s: u32) -> bool {
        self.sources.as_ref().is_none_or(|ss| ss.contains(&s))
    }
}

fn r2(v: f32) -> f64 {
    (v as f64 * 100.0).round() / 100.0
}

#[derive(Serialize)]
struct TipOut {
    id: u32,
    finger: Option<&'static str>,
    pos: [f64; 3],
    px: [f64; 2],
}

#[derive(Serialize)]
struct HandOut {
    id: u32,
    source: u32,
    user: u32,
    side: Option<touchless_gestures::Side>,
    palm: [f64; 3],
    palm_px: [f64; 2],
    velocity: [f64; 3],
    tips: Vec<TipOut>,
    joints: Option<Vec<[f64; 3]>>,
    letter: Option<char>,
    /// The palm and tips in the room frame, for a source with a pose.
    #[serde(skip_serializing_if = "Option::is_none")]
    room: Option<RoomOut>,
}

#[derive(Serialize)]
struct RoomOut {
    palm: [f64; 3],
    tips: Vec<[f64; 3]>,
}

/// A camera-frame point (mm) in the room frame (mm), for a source with a pose.
pub type ToRoom<'a> = Option<&'a dyn Fn([f32; 3]) -> [f32; 3]>;

#[derive(Serialize)]
struct Frame<'a, T: Serialize> {
    #[serde(rename = "type")]
    kind: &'static str,
    source: u32,
    frame: u64,
    t_ms: f64,
    #[serde(flatten)]
    body: &'a T,
}

#[derive(Serialize)]
struct Hands {
    /// Wall-clock time the frame left the engine (ms since the Unix epoch), so that a client
    /// on a synchronised clock can show its latency.
    wall_ms: f64,
    hands: Vec<HandOut>,
}
#[derive(Serialize)]
struct Touches<'a> {
    touches: Vec<&'a Touch>,
}
#[derive(Serialize)]
struct Events<'a> {
    events: Vec<&'a GestureEvent>,
}

/// `hands`: every hand (of the users `keep` accepts) with its tips, and their room
/// coordinates when `room` is given.
pub fn hands_msg(source: u32, frame: u64, t_ms: f64, hands: &[TrackedHand], keep: impl Fn(u32) -> bool, room: ToRoom) -> String {
    let hands = hands
        .iter()
        .filter(|h| keep(h.user))
        .map(|h| HandOut {
            id: h.id,
            source,
            user: h.user,
            side: h.side,
            palm: h.palm_mm.map(r2),
            palm_px: h.palm_px.map(r2),
            velocity: h.palm_vel_mm_s.map(r2),
            tips: h.tips.iter().map(|t| TipOut { id: t.id, finger: None, pos: t.pos_mm.map(r2), px: t.px.map(r2) }).collect(),
            joints: None,
            letter: None,
            room: room.map(|f| RoomOut { palm: f(h.palm_mm).map(r2), tips: h.tips.iter().map(|t| f(t.pos_mm).map(r2)).collect() }),
        })
        .collect();
    let wall_ms =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| (d.as_secs_f64() * 1e5).round() / 100.0);
    serde_json::to_string(&Frame { kind: "hands", source, frame, t_ms, body: &Hands { wall_ms, hands } }).unwrap_or_default()
}

pub fn touches_msg(source: u32, frame: u64, t_ms: f64, touches: &[Touch], keep: impl Fn(u32) -> bool) -> String {
    let touches = touches.iter().filter(|t| keep(t.user)).collect();
    serde_json::to_string(&Frame { kind: "touches", source, frame, t_ms, body: &Touches { touches } }).unwrap_or_default()
}

/// `gestures`, or `None` when no event passes the filter.
pub fn gestures_msg(source: u32, frame: u64, t_ms: f64, events: &[GestureEvent], keep: impl Fn(u32) -> bool) -> Option<String> {
    let events: Vec<&GestureEvent> = events.iter().filter(|e| keep(e.user)).collect();
    if events.is_empty() {
        return None;
    }
    serde_json::to_string(&Frame { kind: "gestures", source, frame, t_ms, body: &Events { events } }).ok()
}

/// A small depth image for visualisation.
#[derive(Serialize)]
pub struct Preview<'a> {
    pub width: u32,
    pub height: u32,
    /// The depth range its bytes span (mm).
    pub near_mm: f32,
    pub far_mm: f32,
    /// Row-major, one byte per pixel: 0 no depth, 1 (far) to 255 (near).
    pub depth: &'a [u8],
}

/// `preview`: a small depth image for visualisation.
pub fn preview_msg(source: u32, frame: u64, t_ms: f64, image: &Preview<'_>) -> String {
    serde_json::to_string(&Frame { kind: "preview", source, frame, t_ms, body: image }).unwrap_or_default()
}

pub fn error_msg(message: &str) -> String {
    serde_json::json!({"type": "error", "message": message}).to_string()
}

pub fn pong_msg(id: Option<u64>) -> String {
    serde_json::json!({"type": "pong", "id": id}).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn client_messages_parse_and_refuse_the_unknown() {
        let m: ClientMsg = serde_json::from_str(r#"{"type":"subscribe","channels":["hands","preview"],"users":[1]}"#).expect("ok");
        assert_eq!(m, ClientMsg::Subscribe { channels: vec![Channel::Hands, Channel::Preview], users: Some(vec![1]), sources: None });
        assert!(serde_json::from_str::<ClientMsg>(r#"{"type":"subscribe","channels":["nope"]}"#).is_err());
        assert!(serde_json::from_str::<ClientMsg>(r#"{"type":"launch"}"#).is_err());
        assert!(serde_json::from_str::<ClientMsg>(r#"{"type":"ping","extra":1}"#).is_err());
    }
}
