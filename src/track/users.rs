//! Which user each hand belongs to, and its side. Two-handed gestures need the two hands of
//! one user; the depth stream does not say whose a hand is, so hands are paired by place: a
//! new hand joins the user whose single hand is nearest, within a reach in x and in depth,
//! else it starts a new user. A hand keeps its user while its track lives, also through the
//! frames where the tracker holds the track without reporting it (a hand missed for a frame
//! or two comes back with its user, not as a new user). A user showing both hands faces the
//! sensor, so the hand at larger camera x is the user's left. A new user takes the lowest id
//! no user holds: a user's id is free again once none of its hands has been seen for
//! `MEMORY_FRAMES`, so ids stay small over a long day (a client following user 0 finds the
//! next user 0).
//! Cost: O(hands²) per frame, fixed tables, no allocation.

use touchless_gestures::Side;

use super::{TrackedFrame, TrackedHand, MAX_HAND_TRACKS};

/// Largest lateral distance between the two hands of one user.
pub const PAIR_MAX_DX_MM: f32 = 700.0;
/// Largest depth difference between them.
pub const PAIR_MAX_DZ_MM: f32 = 350.0;
/// A hand unseen for this many frames is forgotten (hand ids are never reused, so a
/// remembered id is the same hand).
pub const MEMORY_FRAMES: u32 = 90;
/// A new hand within this distance (mm) of where a hand was lost at most
/// `REACQUIRE_FRAMES` ago is that hand back under a new track id.
pub const REACQUIRE_MM: f32 = 120.0;
pub const REACQUIRE_FRAMES: u32 = 30;
/// Hands remembered at most (present and recently unseen).
const KNOWN: usize = 2 * MAX_HAND_TRACKS;

#[derive(Debug, Clone, Copy)]
struct Known {
    hand: u32,
    user: u32,
    side: Option<Side>,
    /// Palm where the hand was last reported (mm).
    palm: [f32; 3],
    /// Frames since the hand was last reported.
    unseen: u32,
}

const NO_ONE: Known = Known { hand: 0, user: 0, side: None, palm: [0.0; 3], unseen: 0 };

#[derive(Debug, Clone)]
pub struct Users {
    /// The hands of the last frames, present or unseen for at most `MEMORY_FRAMES`.
    known: [Known; KNOWN],
    len: usize,
}

impl Default for Users {
    fn default() -> Self {
        Users { known: [NO_ONE; KNOWN], len: 0 }
    }
}

impl Users {
    pub fn reset(&mut self) {
        *self = Users::default();
    }

    pub fn assign(&mut self, frame: &mut TrackedFrame) {
        let hands = frame.hands_mut();
        let n = hands.len().min(MAX_HAND_TRACKS);
        // Known hands keep their user.
        let mut assigned = [false; MAX_HAND_TRACKS];
        for i in 0..n {
            if let Some(k) = self.known[..self.len].iter().find(|k| k.hand == hands[i].id) {
                hands[i].user = k.user;
                hands[i].side = k.side;
                assigned[i] = true;
            }
        }
        // New hands: join the nearest user that shows one hand, else a new user.
        for i in 0..n {
            if !assigned[i] {
                hands[i].user = self.user_of_new(&hands[..n], &assigned[..n], i);
                hands[i].side = None;
                assigned[i] = true;
            }
        }
        // Sides: a user with two hands.
        for i in 0..n {
            let u = hands[i].user;
            if let Some(j) = (0..n).find(|&j| j != i && hands[j].user == u) {
                hands[i].side = Some(if hands[i].palm_mm[0] > hands[j].palm_mm[0] { Side::Left } else { Side::Right });
            }
        }
        self.remember(&hands[..n]);
    }

    /// The user of new hand `i`: the user whose hand it is back as, else the nearest user
    /// that shows one hand. Failing one in view, a user none of whose hands is in view, but
    /// one of them was lately, counts with that one hand where it was last seen: the other
    /// hand appearing meanwhile is the user's too (and the remembered hand, back, then finds
    /// its partner). Else a new user.
    fn user_of_new(&mut self, hands: &[TrackedHand], assigned: &[bool], i: usize) -> u32 {
        let n = hands.len();
        let p = hands[i].palm_mm;
        // A hand appearing where a user's hand was lost a moment ago is that hand back
        // under a new track id (the tracker dropped it for a few frames), whatever else
        // the user shows: the user keeps it, unless both its hands are in view already.
        let back = self.known[..self.len]
            .iter()
            .filter(|k| k.unseen < REACQUIRE_FRAMES && !hands[..n].iter().any(|h| h.id == k.hand))
            .filter(|k| (0..n).filter(|&j| assigned[j] && hands[j].user == k.user).count() < 2)
            .map(|k| (k.user, ((p[0] - k.palm[0]).powi(2) + (p[1] - k.palm[1]).powi(2) + (p[2] - k.palm[2]).powi(2)).sqrt()))
            .filter(|&(_, d)| d <= REACQUIRE_MM)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((u, _)) = back {
            return u;
        }
        let mut best: Option<(u32, f32)> = None;
        let consider = |best: &mut Option<(u32, f32)>, u: u32, count: usize, q: [f32; 3]| {
            let (dx, dz) = ((p[0] - q[0]).abs(), (p[2] - q[2]).abs());
            if count == 1 && dx <= PAIR_MAX_DX_MM && dz <= PAIR_MAX_DZ_MM && best.is_none_or(|(_, d)| dx < d) {
                *best = Some((u, dx));
            }
        };
        for j in 0..n {
            if j == i || !assigned[j] {
                continue;
            }
            let u = hands[j].user;
            let theirs = (0..n).filter(|&k| assigned[k] && hands[k].user == u).map(|k| hands[k].palm_mm);
            consider(&mut best, u, places(theirs), hands[j].palm_mm);
        }
        // (Only when no user in view can take it.)
        if best.is_none() {
            for k in &self.known[..self.len] {
                let present = (0..n).any(|j| assigned[j] && hands[j].user == k.user);
                if !present && k.unseen < MEMORY_FRAMES && !hands[..n].iter().any(|h| h.id == k.hand) {
                    let theirs = self.known[..self.len].iter().filter(|o| o.user == k.user).map(|o| o.palm);
                    consider(&mut best, k.user, places(theirs), k.palm);
                }
            }
        }
        match best {
            Some((u, _)) => u,
            None => self.free_user(hands, assigned),
        }
    }

    /// The lowest id neither a hand of this frame already has nor a remembered hand holds.
    fn free_user(&self, hands: &[TrackedHand], assigned: &[bool]) -> u32 {
        let taken =
            |u: u32| self.known[..self.len].iter().any(|k| k.user == u) || hands.iter().zip(assigned).any(|(h, &a)| a && h.user == u);
        (0..).find(|&u| !taken(u)).unwrap_or(0)
    }

    /// Remember this frame's hands, then the unseen ones not yet forgotten (most recently
    /// seen first, as many as fit).
    fn remember(&mut self, hands: &[TrackedHand]) {
        let n = hands.len();
        let mut kept = [NO_ONE; KNOWN];
        let mut len = 0;
        for h in &hands[..n] {
            kept[len] = Known { hand: h.id, user: h.user, side: h.side, palm: h.palm_mm, unseen: 0 };
            len += 1;
        }
        let old = &mut self.known[..self.len];
        old.sort_unstable_by_key(|k| k.unseen);
        for k in old.iter() {
            if len == KNOWN {
                break;
            }
            if k.unseen < MEMORY_FRAMES && !hands[..n].iter().any(|h| h.id == k.hand) {
                kept[len] = Known { unseen: k.unseen + 1, ..*k };
                len += 1;
            }
        }
        self.known = kept;
        self.len = len;
    }
}

/// How many hands a user shows, counting two within `REACQUIRE_MM` of each other as one:
/// a user's two hands are never in one place, so those are one hand the tracker held twice
/// (hands that touch, seen for a frame as two), and a hand appearing elsewhere is the
/// user's other one.
fn places(mut palms: impl Iterator<Item = [f32; 3]>) -> usize {
    let Some(a) = palms.next() else { return 0 };
    let mut n = 1;
    for b in palms {
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        n += (d > REACQUIRE_MM) as usize;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackedHand;

    fn frame(hands: &[(u32, [f32; 3])]) -> TrackedFrame {
        let mut f = TrackedFrame::default();
        for &(id, p) in hands {
            let h = f.push();
            *h = TrackedHand { id, palm_mm: p, ..Default::default() };
        }
        f
    }

    #[test]
    fn one_hand_held_twice_leaves_room_for_the_users_other_hand() {
        // Measured on a rendered two-handed window: for a frame the tracker held the right
        // hand twice (tracks 0 and 1, 3 mm apart), then lost both; the left hand appearing
        // 200 mm away became a second user, and the window, which needs one user's two
        // hands, never began.
        let mut u = Users::default();
        let mut f = frame(&[(0, [103.0, -26.0, 976.0]), (1, [106.0, -27.0, 973.0])]);
        u.assign(&mut f);
        let user = f.hands()[0].user;
        assert_eq!(f.hands()[1].user, user);
        let mut f = frame(&[]);
        u.assign(&mut f);
        let mut f = frame(&[(2, [-93.0, 20.0, 976.0])]);
        u.assign(&mut f);
        assert_eq!(f.hands()[0].user, user, "the other hand of the user whose one hand was seen twice");
        // Two hands apart are two hands: a third hand is someone else's.
        let mut u = Users::default();
        let mut f = frame(&[(0, [100.0, 0.0, 900.0]), (1, [-150.0, 0.0, 900.0])]);
        u.assign(&mut f);
        let user = f.hands()[0].user;
        let mut f = frame(&[(2, [300.0, 0.0, 900.0])]);
        u.assign(&mut f);
        assert_ne!(f.hands()[0].user, user);
    }

    #[test]
    fn a_users_id_is_given_again_once_the_user_is_long_gone() {
        let mut u = Users::default();
        let mut f = frame(&[(0, [-400.0, 0.0, 900.0]), (1, [400.0, 0.0, 900.0])]);
        u.assign(&mut f);
        let (a, b) = (f.hands()[0].user, f.hands()[1].user);
        assert_eq!((a, b), (0, 1), "two users far apart");
        // User 0 leaves; user 1 stays. While user 0 is remembered, a newcomer elsewhere is a
        // new user; once it is forgotten, the newcomer takes id 0 again.
        for i in 0..MEMORY_FRAMES + 2 {
            let mut f = frame(&[(1, [400.0, 0.0, 900.0])]);
            u.assign(&mut f);
            assert_eq!(f.hands()[0].user, 1, "frame {i}");
        }
        let mut f = frame(&[(1, [400.0, 0.0, 900.0]), (7, [-1400.0, 0.0, 900.0])]);
        u.assign(&mut f);
        assert_eq!(f.hands()[1].user, 0, "the lowest free id");
        // A newcomer while both ids are held gets the next.
        let mut f = frame(&[(1, [400.0, 0.0, 900.0]), (7, [-1400.0, 0.0, 900.0]), (9, [1600.0, 0.0, 900.0])]);
        u.assign(&mut f);
        assert_eq!(f.hands()[2].user, 2);
    }

    #[test]
    fn pairs_hands_per_user_and_keeps_them() {
        let mut u = Users::default();
        // Two users, 1 m apart, each with two hands 300 mm apart.
        let mut f = frame(&[(1, [-650.0, 0.0, 800.0]), (2, [-350.0, 0.0, 800.0]), (3, [350.0, 0.0, 800.0]), (4, [650.0, 0.0, 800.0])]);
        u.assign(&mut f);
        let h = f.hands();
        assert_eq!(h[0].user, h[1].user);
        assert_eq!(h[2].user, h[3].user);
        assert_ne!(h[0].user, h[2].user);
        // Camera +x is the user's left.
        assert_eq!(h[1].side, Some(Side::Left));
        assert_eq!(h[0].side, Some(Side::Right));
        // Hands crossing over keep their users.
        let mut f2 = frame(&[(1, [-300.0, 0.0, 800.0]), (2, [-700.0, 0.0, 800.0]), (3, [350.0, 0.0, 800.0]), (4, [650.0, 0.0, 800.0])]);
        u.assign(&mut f2);
        assert_eq!(f2.hands()[0].user, h[0].user);
        assert_eq!(f2.hands()[1].user, h[1].user);
    }

    #[test]
    fn a_hand_missed_for_a_few_frames_keeps_its_user() {
        let mut u = Users::default();
        let mut f = frame(&[(1, [-300.0, 0.0, 800.0]), (2, [0.0, 0.0, 800.0])]);
        u.assign(&mut f);
        let user = f.hands()[0].user;
        assert_eq!(f.hands()[1].user, user);
        // Hand 1 missed, then hand 2 missed while hand 1 is back, then both.
        for hands in
            [vec![(2, [0.0, 0.0, 800.0])], vec![(1, [-300.0, 0.0, 800.0])], vec![(1, [-300.0, 0.0, 800.0]), (2, [0.0, 0.0, 800.0])]]
        {
            let mut f = frame(&hands);
            u.assign(&mut f);
            assert!(f.hands().iter().all(|h| h.user == user), "{:?}", f.hands().iter().map(|h| (h.id, h.user)).collect::<Vec<_>>());
        }
        // Forgotten after `MEMORY_FRAMES` unseen: hand 2 then starts a user of its own.
        for _ in 0..MEMORY_FRAMES + 1 {
            let mut f = frame(&[(1, [-3000.0, 0.0, 800.0])]);
            u.assign(&mut f);
        }
        let mut f = frame(&[(2, [0.0, 0.0, 800.0])]);
        u.assign(&mut f);
        assert_ne!(f.hands()[0].user, user);
    }

    #[test]
    fn a_hand_appearing_while_its_partner_is_missed_joins_the_partners_user() {
        // Hand 1 is seen, then missed for a few frames; hand 2 appears meanwhile, beside it.
        // Hand 1 back keeps its user, and hand 2 has joined that user.
        let mut u = Users::default();
        let mut f = frame(&[(1, [-300.0, 0.0, 800.0])]);
        u.assign(&mut f);
        let user = f.hands()[0].user;
        let mut f = frame(&[]);
        u.assign(&mut f);
        let mut f = frame(&[(2, [0.0, 0.0, 800.0])]);
        u.assign(&mut f);
        assert_eq!(f.hands()[0].user, user, "the new hand joins the missed hand's user");
        let mut f = frame(&[(1, [-300.0, 0.0, 800.0]), (2, [0.0, 0.0, 800.0])]);
        u.assign(&mut f);
        assert!(f.hands().iter().all(|h| h.user == user));
        assert!(f.hands().iter().all(|h| h.side.is_some()), "two hands of one user have sides");
    }

    #[test]
    fn a_hand_back_under_a_new_id_where_one_was_lost_keeps_its_user() {
        // Both hands of a user; hand 2 is dropped for a few frames, and in the frame it
        // comes back (as hand 3) hand 1 is missed too. The user still counts two known
        // hands, so hand 3 would start a user of its own; it appears where hand 2 was lost.
        let mut u = Users::default();
        let mut f = frame(&[(1, [-40.0, 30.0, 340.0]), (2, [140.0, 25.0, 340.0])]);
        u.assign(&mut f);
        let user = f.hands()[0].user;
        for _ in 0..5 {
            let mut f = frame(&[(1, [-40.0, 30.0, 340.0])]);
            u.assign(&mut f);
        }
        let mut f = frame(&[(3, [143.0, 22.0, 339.0])]);
        u.assign(&mut f);
        assert_eq!(f.hands()[0].user, user);
        let mut f = frame(&[(1, [-40.0, 30.0, 340.0]), (3, [143.0, 22.0, 339.0])]);
        u.assign(&mut f);
        assert!(f.hands().iter().all(|h| h.user == user));
        // Far from where any hand was lost, a new hand is no one's returning hand.
        let mut f = frame(&[(1, [-40.0, 30.0, 340.0]), (3, [143.0, 22.0, 339.0]), (4, [900.0, 0.0, 340.0])]);
        u.assign(&mut f);
        assert_ne!(f.hands()[2].user, user);
    }

    #[test]
    fn a_far_hand_is_another_user() {
        let mut u = Users::default();
        let mut f = frame(&[(1, [0.0, 0.0, 800.0])]);
        u.assign(&mut f);
        let mut f = frame(&[(1, [0.0, 0.0, 800.0]), (2, [1200.0, 0.0, 800.0])]);
        u.assign(&mut f);
        assert_ne!(f.hands()[0].user, f.hands()[1].user);
        assert_eq!(f.hands()[0].side, None);
    }
}
