//! The whole per-frame path: [`Engine`] (depth → tracked hands) → the gesture layer
//! (tracked hands → gesture events and touches). The tracker's output is translated into the
//! gesture crate's own input type here, reusing every buffer, so the path stays
//! allocation-free after warm-up.

use std::time::Instant;

use touchless_gestures::{FrameInput, GestureEvent, Gestures, HandInput, LetterInput, TipInput, Touch};

use crate::depth::{DepthFrame, Intrinsics};
use crate::engine::{Engine, EngineConfig};
use crate::track::TrackedFrame;

pub struct Pipeline {
    pub engine: Engine,
    pub gestures: Gestures,
    pub tracked: TrackedFrame,
    pub events: Vec<GestureEvent>,
    pub touches: Vec<Touch>,
    /// Time the gesture layer took on the last frame.
    pub gestures_ns: u64,
    input: FrameInput,
    /// Tip buffers of hands no longer in `input`, for reuse.
    spare: Vec<HandInput>,
}

impl Pipeline {
    pub fn new(config: EngineConfig) -> Self {
        Pipeline {
            engine: Engine::new(config),
            gestures: Gestures::new(config.gestures),
            tracked: TrackedFrame::default(),
            events: Vec::with_capacity(64),
            touches: Vec::with_capacity(64),
            gestures_ns: 0,
            input: FrameInput::default(),
            spare: Vec::new(),
        }
    }

    pub fn reset(&mut self) {
        self.engine.reset();
        self.gestures.reset();
    }

    pub fn process(&mut self, frame: &DepthFrame, k: &Intrinsics, t_ms: f64) {
        self.engine.process(frame, k, t_ms, &mut self.tracked);
        let t0 = Instant::now();
        to_gesture_input(&self.tracked, t_ms, &mut self.input, &mut self.spare);
        self.gestures.process(&self.input, &mut self.events, &mut self.touches);
        self.gestures_ns = t0.elapsed().as_nanos() as u64;
    }
}

/// Fill the gesture layer's input from the tracker's output, reusing `input`'s buffers.
/// Hands of earlier frames (`spare`) are reused with their buffers.
pub fn to_gesture_input(tracked: &TrackedFrame, t_ms: f64, input: &mut FrameInput, spare: &mut Vec<HandInput>) {
    spare.append(&mut input.hands);
    input.t_ms = t_ms;
    // A hand whose palm is outside the image gives fingertips, not gestures: the gesture
    // layer reads a hand by its palm.
    for h in tracked.hands().iter().filter(|h| !h.facts.partial) {
        let (mut tips, mut unseen_mm) = spare.pop().map(|s| (s.tips, s.unseen_mm)).unwrap_or_default();
        tips.clear();
        tips.extend(h.tips.iter().map(|t| TipInput { id: t.id, pos_mm: t.pos_mm, finger: None }));
        unseen_mm.clear();
        unseen_mm.extend_from_slice(&h.facts.border_mm[..(h.facts.border_tips as usize).min(5)]);
        input.hands.push(HandInput {
            id: h.id,
            user: h.user,
            side: h.side,
            palm_mm: h.palm_mm,
            palm_vel_mm_s: h.palm_vel_mm_s,
            // Fingers running off the image are extended too (their tips are not reported).
            extended: (h.tips.len() + h.facts.border_tips as usize).min(5) as u8,
            unseen_mm,
            closed: Some(h.facts.closed),
            extent_mm: (h.facts.extent_mm > 0.0).then_some(h.facts.extent_mm),
            depth_mm: (h.facts.depth_mm > 0.0).then_some(h.facts.depth_mm),
            tips,
            joints: None,
            letter: h.letter.map(|l| LetterInput { letter: l.letter, confidence: l.confidence }),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::HandFacts;
    use crate::track::{TrackedHand, TrackedTip};

    #[test]
    fn fingers_running_off_the_image_count_as_extended() {
        let tip = TrackedTip { id: 7, pos_mm: [0.0, -80.0, 400.0], px: [160.0, 60.0], blind: 0 };
        let mut f = TrackedFrame::default();
        f.set_for_test(vec![
            TrackedHand {
                id: 1,
                tips: vec![tip],
                facts: HandFacts {
                    border_tips: 2,
                    border_mm: [[1.0, -90.0, 400.0], [20.0, -95.0, 400.0], [0.0; 3], [0.0; 3], [0.0; 3]],
                    ..Default::default()
                },
                ..Default::default()
            },
            TrackedHand { id: 2, tips: vec![tip; 4], facts: HandFacts { border_tips: 3, ..Default::default() }, ..Default::default() },
        ]);
        let (mut input, mut spare) = (FrameInput::default(), Vec::new());
        to_gesture_input(&f, 0.0, &mut input, &mut spare);
        assert_eq!(input.hands[0].extended, 3, "one tip seen, two fingers off the image");
        assert_eq!(input.hands[0].tips.len(), 1, "no tip is made up for them");
        assert_eq!(input.hands[0].unseen_mm, vec![[1.0, -90.0, 400.0], [20.0, -95.0, 400.0]], "where they leave the image");
        // Reusing the buffers next frame keeps nothing of the last.
        to_gesture_input(&f, 33.0, &mut input, &mut spare);
        assert_eq!(input.hands[0].unseen_mm.len(), 2);
        assert_eq!(input.hands[1].tips.len(), 4);
        assert_eq!(input.hands[1].extended, 5, "a hand has five fingers at most");
    }

    #[test]
    fn a_hand_whose_palm_is_outside_the_image_makes_no_gestures() {
        let tip = TrackedTip { id: 7, pos_mm: [-200.0, -80.0, 350.0], px: [20.0, 60.0], blind: 0 };
        let mut f = TrackedFrame::default();
        f.set_for_test(vec![
            TrackedHand { id: 1, tips: vec![tip], facts: HandFacts { partial: true, ..Default::default() }, ..Default::default() },
            TrackedHand { id: 2, tips: vec![tip; 2], ..Default::default() },
        ]);
        let (mut input, mut spare) = (FrameInput::default(), Vec::new());
        to_gesture_input(&f, 0.0, &mut input, &mut spare);
        assert_eq!(input.hands.len(), 1);
        assert_eq!(input.hands[0].id, 2);
    }
}
