//! One room frame for several sensors. Each source may carry its pose in a shared room frame
//! (`[[server.room.sources]]`, from the installation's calibration): its hands then also
//! carry their room coordinates (`room` in `hands`). The `room` channel gives every hand the
//! node sees, its own sources' and other nodes' (over MQTT), in room millimetres, with a hand
//! that two overlapping sensors see merged into one.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::extract::ws::Utf8Bytes;
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use tokio::sync::{broadcast, watch};

use super::hub::{FrameMsg, Hub};

/// Where a source's camera sits in the room: a room point is `R · p + t` for a camera point
/// `p`, with `R` the rotation about the camera's x, then y, then z axis by `rotation_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourcePose {
    /// The source's id (its place among `sources`, from 0).
    pub source: u32,
    #[serde(default)]
    pub translation_mm: [f32; 3],
    #[serde(default)]
    pub rotation_deg: [f32; 3],
}

impl SourcePose {
    /// A camera-frame point (mm) in the room frame (mm).
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        let [rx, ry, rz] = self.rotation_deg.map(f32::to_radians);
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), rz)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), ry)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), rx);
        let q = r * Vector3::from(p) + Vector3::from(self.translation_mm);
        [q.x, q.y, q.z]
    }
}

/// The `[server.room]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoomConfig {
    /// The poses of this node's sources; none: no room frame, no `room` channel.
    pub sources: Vec<SourcePose>,
    /// Hands of different sources whose room palms lie this close are one hand (mm).
    pub merge_mm: f32,
    /// Rate of the `room` channel.
    pub fps: f64,
}

impl Default for RoomConfig {
    fn default() -> Self {
        RoomConfig { sources: Vec::new(), merge_mm: 80.0, fps: 30.0 }
    }
}

impl RoomConfig {
    pub fn pose(&self, source: u32) -> Option<&SourcePose> {
        self.sources.iter().find(|p| p.source == source)
    }
}

pub use super::hub::ROOM_SOURCE;

/// A source's hands older than this are gone from the room.
const STALE: Duration = Duration::from_millis(250);

#[derive(Deserialize)]
struct InMsg {
    #[serde(default)]
    node: Option<String>,
    source: u32,
    hands: Vec<InHand>,
}

#[derive(Deserialize)]
struct InHand {
    id: u32,
    user: u32,
    #[serde(default)]
    room: Option<InRoom>,
}

#[derive(Deserialize, Clone)]
struct InRoom {
    palm: [f64; 3],
    tips: Vec<[f64; 3]>,
}

/// One hand seen by one source, in the room.
#[derive(Clone)]
struct Seen {
    node: Option<String>,
    source: u32,
    id: u32,
    user: u32,
    room: InRoom,
}

#[derive(Serialize, PartialEq, Debug)]
struct SeenBy {
    #[serde(skip_serializing_if = "Option::is_none")]
    node: Option<String>,
    source: u32,
    hand: u32,
    user: u32,
}

#[derive(Serialize)]
struct RoomHand {
    palm: [f64; 3],
    tips: Vec<[f64; 3]>,
    seen_by: Vec<SeenBy>,
}

/// Start the room task when some source has a pose.
/// The room channel's messages go to the `/ws` clients through `send`.
pub fn start(
    cfg: &RoomConfig,
    hub: Arc<Hub>,
    mut send: impl FnMut(&FrameMsg) + Send + 'static,
    mut shutdown: watch::Receiver<bool>,
) -> Option<tokio::task::JoinHandle<()>> {
    if cfg.sources.is_empty() {
        return None;
    }
    let (merge_mm, period) = (cfg.merge_mm as f64, Duration::from_secs_f64(1.0 / cfg.fps.clamp(1.0, 120.0)));
    Some(tokio::spawn(async move {
        let mut frames = hub.frames.subscribe();
        let mut latest: HashMap<u32, (Instant, Vec<Seen>)> = HashMap::new();
        let mut tick = tokio::time::interval(period);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tokio::select! {
                r = frames.recv() => match r {
                    Ok(m) => take(&m, &mut latest),
                    Err(broadcast::error::RecvError::Lagged(_)) => {}
                    Err(broadcast::error::RecvError::Closed) => break,
                },
                _ = tick.tick() => {
                    latest.retain(|_, (t, _)| t.elapsed() < STALE);
                    let all: Vec<Seen> = latest.values().flat_map(|(_, s)| s.iter().cloned()).collect();
                    let json = room_msg(hub.started.elapsed().as_secs_f64() * 1000.0, &merge(&all, merge_mm));
                    let m = FrameMsg {
                        source: ROOM_SOURCE,
                        frame: 0,
                        t_ms: 0.0,
                        done: Instant::now(),
                        hands_json: json,
                        touches_json: Utf8Bytes::from_static(""),
                        hands: Vec::new(),
                        touches: Vec::new(),
                    };
                    send(&m);
                }
                _ = shutdown.changed() => break,
            }
        }
    }))
}

/// Keep a frame's hands that have room coordinates, under the frame's hub source id.
fn take(m: &FrameMsg, latest: &mut HashMap<u32, (Instant, Vec<Seen>)>) {
    if m.source == ROOM_SOURCE {
        return;
    }
    let Ok(msg) = serde_json::from_str::<InMsg>(m.hands_json.as_str()) else { return };
    let seen = msg
        .hands
        .into_iter()
        .filter_map(|h| h.room.map(|room| Seen { node: msg.node.clone(), source: msg.source, id: h.id, user: h.user, room }))
        .collect();
    latest.insert(m.source, (Instant::now(), seen));
}

/// Group hands of different sources whose palms lie within `merge_mm`: each group is one
/// hand at the mean palm, with the tips of the member that sees the most.
fn merge(all: &[Seen], merge_mm: f64) -> Vec<RoomHand> {
    let mut groups: Vec<Vec<&Seen>> = Vec::new();
    for s in all {
        let near =
            |g: &Vec<&Seen>| g.iter().all(|o| (o.node != s.node || o.source != s.source) && dist(o.room.palm, s.room.palm) <= merge_mm);
        match groups.iter_mut().find(|g| near(g)) {
            Some(g) => g.push(s),
            None => groups.push(vec![s]),
        }
    }
    groups
        .into_iter()
        .map(|g| {
            let n = g.len() as f64;
            let palm = [0, 1, 2].map(|k| (g.iter().map(|s| s.room.palm[k]).sum::<f64>() / n * 100.0).round() / 100.0);
            let best = g.iter().max_by_key(|s| s.room.tips.len()).map_or_else(Vec::new, |s| s.room.tips.clone());
            let seen_by = g.iter().map(|s| SeenBy { node: s.node.clone(), source: s.source, hand: s.id, user: s.user }).collect();
            RoomHand { palm, tips: best, seen_by }
        })
        .collect()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn room_msg(t_ms: f64, hands: &[RoomHand]) -> Utf8Bytes {
    serde_json::json!({"type": "room", "t_ms": (t_ms * 100.0).round() / 100.0, "hands": hands}).to_string().into()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(source: u32, id: u32, palm: [f64; 3], tips: usize) -> Seen {
        Seen { node: None, source, id, user: 0, room: InRoom { palm, tips: vec![[0.0; 3]; tips] } }
    }

    #[test]
    fn a_pose_turns_and_moves_camera_points_into_the_room() {
        let p = SourcePose { source: 0, translation_mm: [100.0, 0.0, 0.0], rotation_deg: [0.0, 90.0, 0.0] };
        let q = p.apply([0.0, 0.0, 1000.0]);
        // A quarter turn about y takes the optical axis (z) to x.
        assert!((q[0] - 1100.0).abs() < 1e-3 && q[1].abs() < 1e-3 && q[2].abs() < 1e-3, "{q:?}");
        let id = SourcePose { source: 0, translation_mm: [0.0; 3], rotation_deg: [0.0; 3] };
        assert_eq!(id.apply([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn two_sensors_seeing_one_hand_give_one_hand_and_far_hands_stay_apart() {
        let all = [seen(0, 4, [0.0, 0.0, 500.0], 3), seen(1, 9, [30.0, 0.0, 500.0], 5), seen(0, 5, [400.0, 0.0, 500.0], 2)];
        let m = merge(&all, 80.0);
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].palm, [15.0, 0.0, 500.0]);
        assert_eq!(m[0].tips.len(), 5, "the tips of the sensor that sees the most");
        assert_eq!(m[0].seen_by.iter().map(|s| (s.source, s.hand)).collect::<Vec<_>>(), [(0, 4), (1, 9)]);
        // Two hands of one source are never one hand, however close.
        let close = [seen(0, 1, [0.0; 3], 1), seen(0, 2, [10.0, 0.0, 0.0], 1)];
        assert_eq!(merge(&close, 80.0).len(), 2);
    }
}
