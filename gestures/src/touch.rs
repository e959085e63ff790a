//! Plain touches: every fingertip inside the interaction box is a touch point with down,
//! move and up, in normalised screen coordinates, so multi-touch applications work unchanged.

use crate::config::TouchConfig;
use crate::event::{Touch, TouchPhase};
use crate::input::FrameInput;
use crate::MAX_TOUCHES;

#[derive(Debug, Clone, Default)]
pub(crate) struct Touches {
    live: Vec<(Touch, bool)>,
}

impl Touches {
    pub fn clear(&mut self) {
        self.live.clear();
    }

    pub fn run(&mut self, cfg: &TouchConfig, frame: &FrameInput, out: &mut Vec<Touch>) {
        if self.live.capacity() < MAX_TOUCHES {
            self.live.reserve_exact(MAX_TOUCHES);
        }
        for (_, seen) in &mut self.live {
            *seen = false;
        }
        if cfg.enabled {
            for h in frame.hands.iter().filter(|h| h.is_finite()) {
                for tip in &h.tips {
                    let Some(s) = cfg.to_screen(tip.pos_mm) else { continue };
                    let mut t = Touch {
                        id: tip.id,
                        hand: h.id,
                        user: h.user,
                        phase: TouchPhase::Move,
                        x: s[0],
                        y: s[1],
                        z: s[2],
                        pos_mm: tip.pos_mm,
                    };
                    let full = self.live.len() >= MAX_TOUCHES;
                    match self.live.iter_mut().find(|(l, _)| l.id == tip.id) {
                        Some((l, seen)) if !*seen => {
                            *l = t;
                            *seen = true;
                            out.push(t);
                        }
                        Some(_) => {} // the same id twice in one frame: the first counts
                        None if !full => {
                            t.phase = TouchPhase::Down;
                            self.live.push((t, true));
                            out.push(t);
                        }
                        None => {}
                    }
                }
            }
        }
        let mut i = 0;
        while i < self.live.len() {
            if self.live[i].1 {
                i += 1;
            } else {
                let mut t = self.live.swap_remove(i).0;
                t.phase = TouchPhase::Up;
                out.push(t);
            }
        }
    }
}
