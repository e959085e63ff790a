//! Plain touches: every fingertip inside the interaction box is a touch point with down,
//! move and up, in normalised screen coordinates, so multi-touch applications work unchanged.
//! A touch whose fingertip goes missing is held for `TouchConfig::grace_ms`, moving on at its
//! last velocity, before it is lifted: the same tip back within that time moves on, with no
//! up and down between, and so does a new tip where the held touch was (within
//! `takeover_mm`: the tracker lost the finger and found it again under a new id). A touch
//! that has begun lives on while its tip stays within the box grown by `edge_margin`, so a
//! tip at the box's edge does not go up and down. Each touch carries its own velocity and
//! acceleration.

use crate::config::TouchConfig;
use crate::event::{Touch, TouchPhase};
use crate::input::FrameInput;
use crate::MAX_TOUCHES;

/// A touch down now: the tip track it follows, and when that was last seen.
#[derive(Debug, Clone, Copy)]
struct Live {
    touch: Touch,
    tip: u32,
    seen: bool,
    last_ms: f64,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct Touches {
    live: Vec<Live>,
}

impl Touches {
    pub fn clear(&mut self) {
        self.live.clear();
    }

    pub fn run(&mut self, cfg: &TouchConfig, frame: &FrameInput, out: &mut Vec<Touch>) {
        if self.live.capacity() < MAX_TOUCHES {
            self.live.reserve_exact(MAX_TOUCHES);
        }
        for l in &mut self.live {
            l.seen = false;
        }
        if cfg.enabled {
            self.follow_tips(cfg, frame, out);
        }
        self.hold_or_lift(cfg, frame.t_ms, out);
    }

    /// A touch for each fingertip in the box: a move of its live touch, or a new one.
    fn follow_tips(&mut self, cfg: &TouchConfig, frame: &FrameInput, out: &mut Vec<Touch>) {
        let t_ms = frame.t_ms;
        for h in frame.hands.iter().filter(|h| h.is_finite()) {
            for tip in &h.tips {
                let i = self.live.iter().position(|l| l.tip == tip.id).or_else(|| self.taken_over(cfg, frame, tip.pos_mm));
                let screen = if i.is_some() { cfg.to_screen_within(tip.pos_mm, cfg.edge_margin) } else { cfg.to_screen(tip.pos_mm) };
                let Some(s) = screen else { continue };
                let t = Touch {
                    id: tip.id,
                    hand: h.id,
                    user: h.user,
                    phase: TouchPhase::Move,
                    x: s[0],
                    y: s[1],
                    z: s[2],
                    pos_mm: tip.pos_mm,
                    vx: 0.0,
                    vy: 0.0,
                    vz: 0.0,
                    accel: 0.0,
                };
                let full = self.live.len() >= MAX_TOUCHES;
                match i.map(|i| &mut self.live[i]) {
                    Some(l) if !l.seen => {
                        l.touch = moved(&l.touch, Touch { id: l.touch.id, ..t }, ((t_ms - l.last_ms) / 1000.0) as f32);
                        l.tip = tip.id;
                        l.seen = true;
                        l.last_ms = t_ms;
                        out.push(l.touch);
                    }
                    Some(_) => {} // the same id twice in one frame: the first counts
                    None if !full => {
                        let t = Touch { phase: TouchPhase::Down, ..t };
                        self.live.push(Live { touch: t, tip: tip.id, seen: true, last_ms: t_ms });
                        out.push(t);
                    }
                    None => {}
                }
            }
        }
    }

    /// A held touch (its tip not in this frame) nearest to a new tip at `pos_mm`, within
    /// `takeover_mm` of where the touch was last.
    fn taken_over(&self, cfg: &TouchConfig, frame: &FrameInput, pos_mm: [f32; 3]) -> Option<usize> {
        let d2 = |a: [f32; 3], b: [f32; 3]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2);
        let r2 = cfg.takeover_mm * cfg.takeover_mm;
        let in_frame = |id: u32| frame.hands.iter().any(|h| h.tips.iter().any(|t| t.id == id));
        let held = self.live.iter().enumerate().filter(|(_, l)| !l.seen && !in_frame(l.tip));
        held.map(|(i, l)| (i, d2(l.touch.pos_mm, pos_mm))).filter(|&(_, d)| d <= r2).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(i, _)| i)
    }

    /// Touches whose tip this frame did not show: held, moving on at their velocity, within
    /// the grace time; lifted after it.
    fn hold_or_lift(&mut self, cfg: &TouchConfig, t_ms: f64, out: &mut Vec<Touch>) {
        let mut i = 0;
        while i < self.live.len() {
            let l = self.live[i];
            let away = t_ms - l.last_ms;
            if l.seen {
                i += 1;
            } else if cfg.enabled && cfg.grace_ms > 0.0 && away <= cfg.grace_ms {
                let dt = (away / 1000.0) as f32;
                let c = &l.touch;
                let p = [(c.x + c.vx * dt).clamp(0.0, 1.0), (c.y + c.vy * dt).clamp(0.0, 1.0), (c.z + c.vz * dt).clamp(0.0, 1.0)];
                out.push(Touch { phase: TouchPhase::Move, x: p[0], y: p[1], z: p[2], ..*c });
                i += 1;
            } else {
                let mut t = self.live.swap_remove(i).touch;
                t.phase = TouchPhase::Up;
                out.push(t);
            }
        }
    }
}

/// Touch `now` as a move of `was`, `dt` seconds later: its velocity from the step between
/// them, its acceleration from the change of velocity.
fn moved(was: &Touch, now: Touch, dt: f32) -> Touch {
    if dt.is_nan() || dt <= 1e-4 {
        return Touch { vx: was.vx, vy: was.vy, vz: was.vz, accel: was.accel, ..now };
    }
    let v = [(now.x - was.x) / dt, (now.y - was.y) / dt, (now.z - was.z) / dt];
    let dv = [v[0] - was.vx, v[1] - was.vy, v[2] - was.vz];
    let accel = (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]).sqrt() / dt;
    Touch { vx: v[0], vy: v[1], vz: v[2], accel, ..now }
}
