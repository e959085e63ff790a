//! TUIO 1.1 and 2.0 bundles (OSC, via `rosc`) from a tracked frame.
//!
//! TUIO 1.1, one bundle per profile, messages in the order the specification gives
//! (`source`, `alive`, `set`..., `fseq`), immediate time tag:
//! - `/tuio/2Dcur` `set s x y X Y m`: each fingertip in normalised, mirrored screen
//!   coordinates of the interaction box (the touches of the gesture layer);
//! - `/tuio/3Dcur` `set s x y z X Y Z m`: the same with the box depth;
//! - `/tuio/2Dblb` `set s x y a w h f X Y A m r`: each hand, its palm as the blob centre.
//!
//! Velocities are those of the hand (the palm's filter), in box units per second.
//!
//! TUIO 2.0, one bundle: `/tuio2/frm` (frame id, time tag, dimension = width << 16 | height,
//! source `touchless:N@host`), a `/tuio2/ptr` per fingertip (`tu_id` = user id + 1 in the
//! high 16 bits, 0 meaning no user; type id 0, finger unknown, in the low 16; `c_id` = the
//! hand id), then `/tuio2/alv`. Skeletons (`/tuio2/s3d`) follow once joints exist.

use rosc::{encoder, OscBundle, OscMessage, OscPacket, OscTime, OscType};
use touchless_gestures::config::TouchConfig;
use touchless_gestures::{Touch, TouchPhase};

use crate::track::TrackedFrame;

/// Immediate time tag (OSC's 0.000...1).
const IMMEDIATE: OscTime = OscTime { seconds: 0, fractional: 1 };

fn msg(addr: &str, args: Vec<OscType>) -> OscPacket {
    OscPacket::Message(OscMessage { addr: addr.to_string(), args })
}

fn s(v: &str) -> OscType {
    OscType::String(v.to_string())
}

/// Box velocity from a camera velocity (mm/s), mirrored like the positions.
fn box_vel(cfg: &TouchConfig, v: [f32; 3]) -> [f32; 3] {
    let mut out = [0.0; 3];
    for i in 0..3 {
        out[i] = v[i] / (cfg.box_max_mm[i] - cfg.box_min_mm[i]);
    }
    if cfg.mirror {
        out[0] = -out[0];
    }
    out
}

/// The three TUIO 1.1 bundles (2Dcur, 3Dcur, 2Dblb) of one frame, encoded. The cursors are
/// the frame's touches that are down (a touch held through a missed frame stays alive), each
/// with its own velocity and acceleration; the blobs are its hands.
pub fn tuio1_bundles(frame: &TrackedFrame, touches: &[Touch], fseq: i32, source: &str, cfg: &TouchConfig) -> Vec<Vec<u8>> {
    let mut cur2 = Vec::new();
    let mut cur3 = Vec::new();
    let mut alive = Vec::new();
    for t in touches.iter().filter(|t| t.phase != TouchPhase::Up) {
        let id = OscType::Int(t.id as i32);
        alive.push(id.clone());
        let (x, y, z) = (OscType::Float(t.x), OscType::Float(t.y), OscType::Float(t.z));
        let (vx, vy, vz, m) = (OscType::Float(t.vx), OscType::Float(t.vy), OscType::Float(t.vz), OscType::Float(t.accel));
        cur2.push(msg("/tuio/2Dcur", vec![s("set"), id.clone(), x.clone(), y.clone(), vx.clone(), vy.clone(), m.clone()]));
        cur3.push(msg("/tuio/3Dcur", vec![s("set"), id, x, y, z, vx, vy, vz, m]));
    }
    let mut blb = Vec::new();
    let mut blb_alive = Vec::new();
    for h in frame.hands() {
        let Some(p) = cfg.to_screen(h.palm_mm) else { continue };
        let v = box_vel(cfg, h.palm_vel_mm_s);
        // The hand's extent: its palm and tips.
        let (mut x0, mut x1, mut y0, mut y1) = (p[0], p[0], p[1], p[1]);
        for t in &h.tips {
            let q = cfg.to_screen_clamped(t.pos_mm);
            x0 = x0.min(q[0]);
            x1 = x1.max(q[0]);
            y0 = y0.min(q[1]);
            y1 = y1.max(q[1]);
        }
        let r = h.facts.palm_radius_mm / (cfg.box_max_mm[0] - cfg.box_min_mm[0]);
        let (w, hh) = ((x1 - x0).max(2.0 * r), (y1 - y0).max(2.0 * r));
        let id = OscType::Int(h.id as i32);
        blb_alive.push(id.clone());
        blb.push(msg(
            "/tuio/2Dblb",
            vec![
                s("set"),
                id,
                OscType::Float(p[0]),
                OscType::Float(p[1]),
                OscType::Float(0.0),
                OscType::Float(w),
                OscType::Float(hh),
                OscType::Float(w * hh),
                OscType::Float(v[0]),
                OscType::Float(v[1]),
                OscType::Float(0.0),
                OscType::Float(0.0),
                OscType::Float(0.0),
            ],
        ));
    }
    let bundle = |addr: &str, alive: Vec<OscType>, sets: Vec<OscPacket>| {
        let mut content = vec![msg(addr, vec![s("source"), s(source)])];
        let mut a = vec![s("alive")];
        a.extend(alive);
        content.push(msg(addr, a));
        content.extend(sets);
        content.push(msg(addr, vec![s("fseq"), OscType::Int(fseq)]));
        encoder::encode(&OscPacket::Bundle(OscBundle { timetag: IMMEDIATE, content })).unwrap_or_default()
    };
    vec![bundle("/tuio/2Dcur", alive.clone(), cur2), bundle("/tuio/3Dcur", alive, cur3), bundle("/tuio/2Dblb", blb_alive, blb)]
}

/// The TUIO 2.0 bundle of one frame, encoded: a pointer per touch that is down, with its
/// own velocity and acceleration.
pub fn tuio2_bundle(touches: &[Touch], frame_id: i32, time: OscTime, dim: (u32, u32), source: &str, cfg: &TouchConfig) -> Vec<u8> {
    let dim = ((dim.0.min(0xffff) << 16) | dim.1.min(0xffff)) as i32;
    let mut content = vec![msg("/tuio2/frm", vec![OscType::Int(frame_id), OscType::Time(time), OscType::Int(dim), s(source)])];
    let mut alive = Vec::new();
    for t in touches.iter().filter(|t| t.phase != TouchPhase::Up) {
        // User ids on the wire start at 1: 0 means no user.
        let tu_id = (((t.user + 1) & 0xffff) << 16) as i32;
        alive.push(OscType::Int(t.id as i32));
        // s_id tu_id c_id x y angle shear radius press, then x_vel y_vel press_vel m_acc p_acc.
        content.push(msg(
            "/tuio2/ptr",
            vec![
                OscType::Int(t.id as i32),
                OscType::Int(tu_id),
                OscType::Int(t.hand as i32),
                OscType::Float(t.x),
                OscType::Float(t.y),
                OscType::Float(0.0),
                OscType::Float(0.0),
                OscType::Float(8.0 / (cfg.box_max_mm[0] - cfg.box_min_mm[0])),
                OscType::Float(1.0 - t.z),
                OscType::Float(t.vx),
                OscType::Float(t.vy),
                OscType::Float(-t.vz),
                OscType::Float(t.accel),
                OscType::Float(0.0),
            ],
        ));
    }
    content.push(msg("/tuio2/alv", alive));
    encoder::encode(&OscPacket::Bundle(OscBundle { timetag: IMMEDIATE, content })).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::{TrackedHand, TrackedTip};

    fn frame() -> TrackedFrame {
        let mut f = TrackedFrame::default();
        f.set_for_test(vec![TrackedHand {
            id: 4,
            palm_mm: [0.0, 0.0, 600.0],
            facts: crate::estimate::HandFacts { palm_radius_mm: 40.0, ..Default::default() },
            tips: vec![TrackedTip { id: 9, pos_mm: [50.0, -80.0, 590.0], px: [0.0; 2], blind: 0 }],
            user: 1,
            ..Default::default()
        }]);
        f
    }

    /// The frame's one tip as a touch that is down and moving.
    fn touches() -> Vec<Touch> {
        let cfg = TouchConfig::default();
        let pos_mm = [50.0, -80.0, 590.0];
        let [x, y, z] = cfg.to_screen(pos_mm).expect("in the box");
        vec![Touch { id: 9, hand: 4, user: 1, phase: TouchPhase::Move, x, y, z, pos_mm, vx: 0.25, vy: -0.5, vz: 0.1, accel: 2.0 }]
    }

    fn decode(b: &[u8]) -> Vec<OscMessage> {
        let (_, p) = rosc::decoder::decode_udp(b).expect("valid OSC");
        let OscPacket::Bundle(b) = p else { panic!("a bundle") };
        b.content.into_iter().map(|c| if let OscPacket::Message(m) = c { m } else { panic!("flat") }).collect()
    }

    #[test]
    fn tuio1_orders_source_alive_set_fseq() {
        let b = tuio1_bundles(&frame(), &touches(), 7, "touchless@localhost", &TouchConfig::default());
        assert_eq!(b.len(), 3);
        let m = decode(&b[0]);
        let heads: Vec<String> = m.iter().map(|m| m.args[0].clone().string().expect("s")).collect();
        assert_eq!(heads, ["source", "alive", "set", "fseq"]);
        assert!(m.iter().all(|m| m.addr == "/tuio/2Dcur"));
        assert_eq!(m[1].args[1], OscType::Int(9));
        assert_eq!(m[2].args.len(), 7, "set s x y X Y m");
        // +x is the user's left: mirrored into the screen's left half.
        assert!(m[2].args[2].clone().float().expect("x") < 0.5);
        assert_eq!(m[3].args[1], OscType::Int(7));
        // The cursor's own velocity and acceleration, not its hand's.
        let f = |m: &OscMessage, i: usize| m.args[i].clone().float().expect("float");
        assert_eq!((f(&m[2], 4), f(&m[2], 5), f(&m[2], 6)), (0.25, -0.5, 2.0));
        // A touch that is lifted is no cursor.
        let mut up = touches();
        up[0].phase = TouchPhase::Up;
        let lifted = decode(&tuio1_bundles(&frame(), &up, 8, "touchless@localhost", &TouchConfig::default())[0]);
        assert_eq!(lifted[1].args.len(), 1, "alive with no cursor");
        assert_eq!(decode(&b[1])[2].args.len(), 9, "set s x y z X Y Z m");
        assert_eq!(decode(&b[2])[2].args.len(), 13, "set s x y a w h f X Y A m r");
    }

    #[test]
    fn tuio2_frames_open_with_frm_and_close_with_alv() {
        let b = tuio2_bundle(
            &touches(),
            3,
            OscTime { seconds: 1, fractional: 0 },
            (320, 240),
            "touchless:0@localhost",
            &TouchConfig::default(),
        );
        let m = decode(&b);
        assert_eq!(m.first().map(|m| m.addr.as_str()), Some("/tuio2/frm"));
        assert_eq!(m.last().map(|m| m.addr.as_str()), Some("/tuio2/alv"));
        assert_eq!(m[0].args[2], OscType::Int((320 << 16) | 240));
        let ptr = &m[1];
        assert_eq!(ptr.addr, "/tuio2/ptr");
        assert_eq!(ptr.args[1], OscType::Int(2 << 16), "user 1 is sent as 2 in the high bits");
        assert_eq!(ptr.args[2], OscType::Int(4), "c_id is the hand");
        assert_eq!((ptr.args[9].clone().float(), ptr.args[12].clone().float()), (Some(0.25), Some(2.0)), "its own x_vel and m_acc");
    }
}
