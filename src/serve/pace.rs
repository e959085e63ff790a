//! Keeping a slow client's stream fresh.
//!
//! The kernel buffers a socket's data on both ends (megabytes on loopback), so a client that
//! reads slowly can fall seconds behind while every write still succeeds. A WebSocket Ping
//! follows a frame now and then instead, numbered; the client's Pong comes back only once it
//! has read everything sent before it (RFC 6455 requires the answer, and every WebSocket
//! library and browser gives it). From the Pongs the server knows how far behind each client
//! reads, and holds back new frames while it is behind: frames it cannot take are dropped,
//! the newest one goes next, and what sits unread stays short.
//!
//! A Ping follows a frame when the last one went [`PING_EVERY`] ago or more, so a client
//! that keeps up answers every few frames, not every frame (each Pong wakes the task that
//! reads it). Once a client is behind, every frame has one.
//!
//! The rule, with `max_lag` the lateness allowed:
//! - while the last frame read came back within `max_lag / 2`, frames go out as long as the
//!   oldest unread one a Ping covers left less than `max_lag / 2` ago;
//! - once one comes back later than that, one frame at a time (the next only after the last
//!   is read), until one comes back within `max_lag / 4`.
//!
//! A client whose oldest unread frame, covered by a Ping, is older than the stall timeout is
//! cut off.

use std::collections::VecDeque;

use super::hub::Hub;
use std::time::{Duration, Instant};

/// Frames sent and not yet read that one client may hold (fewer than the 256 Ping tags).
const MAX_UNREAD: usize = 64;

/// The longest a client that keeps up goes without a Ping (every ninth frame at 90 Hz): each
/// Pong costs the server a read. A client may fall this much further behind than
/// `max_lag / 2` before its frames thin out, so it stays below the default `max_lag`'s half
/// (250 ms) plus this, 225 ms.
pub const PING_EVERY: Duration = Duration::from_millis(100);

/// The Pings' payloads: one byte, the frame's number modulo 256, from a static table so that
/// a Ping allocates nothing.
static TAGS: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = i as u8;
        i += 1;
    }
    t
};

/// One frame sent and not yet known to be read.
#[derive(Debug, Clone, Copy)]
struct Unread {
    seq: u8,
    at: Instant,
    /// A Ping followed it.
    pinged: bool,
}

/// One client's frames in flight.
#[derive(Debug)]
pub struct Pacer {
    max_lag: Duration,
    /// The frames not yet read, oldest first.
    unread: VecDeque<Unread>,
    /// How many of them a Ping followed.
    pings_out: usize,
    last_ping: Option<Instant>,
    next: u8,
    /// One frame at a time: the client was found behind.
    behind: bool,
}

impl Pacer {
    pub fn new(max_lag: Duration) -> Self {
        Pacer { max_lag, unread: VecDeque::with_capacity(MAX_UNREAD), pings_out: 0, last_ping: None, next: 0, behind: false }
    }

    /// A pacer whose first Ping waits `phase` (modulo [`PING_EVERY`]): clients that connect
    /// together then answer on different frames, not all on one.
    pub fn with_phase(max_lag: Duration, phase: Duration, now: Instant) -> Self {
        let wait = Duration::from_nanos((phase.as_nanos() % PING_EVERY.as_nanos()) as u64);
        Pacer { last_ping: now.checked_sub(PING_EVERY - wait), ..Pacer::new(max_lag) }
    }

    /// Whether a frame may go now; `false` drops it. Frames no Ping covers yet do not hold
    /// the next one back: the next one's Ping will tell.
    pub fn may_send(&self, now: Instant) -> bool {
        let Some(oldest) = self.unread.front().filter(|_| self.pings_out > 0) else {
            return true;
        };
        !self.behind && self.unread.len() < MAX_UNREAD && now.saturating_duration_since(oldest.at) < self.max_lag / 2
    }

    /// A frame went at `now`: the payload of the Ping to send after it, when one is due.
    pub fn sent(&mut self, now: Instant) -> Option<&'static [u8]> {
        let seq = self.next;
        self.next = self.next.wrapping_add(1);
        if self.unread.len() == MAX_UNREAD {
            if let Some(u) = self.unread.pop_front() {
                self.pings_out -= usize::from(u.pinged);
            }
        }
        let pinged = self.behind
            || self.unread.len() >= MAX_UNREAD / 2
            || self.last_ping.is_none_or(|t| now.saturating_duration_since(t) >= PING_EVERY);
        self.unread.push_back(Unread { seq, at: now, pinged });
        if !pinged {
            return None;
        }
        self.pings_out += 1;
        self.last_ping = Some(now);
        let i = usize::from(seq);
        Some(&TAGS[i..=i])
    }

    /// A Pong arrived: every frame up to the one it answers has been read. A Pong that
    /// answers no Ping of ours (clients may send them unasked) is ignored.
    pub fn pong(&mut self, payload: &[u8], now: Instant) {
        let &[seq] = payload else {
            return;
        };
        let Some(i) = self.unread.iter().position(|u| u.pinged && u.seq == seq) else {
            return;
        };
        let lag = now.saturating_duration_since(self.unread[i].at);
        for u in self.unread.drain(..=i) {
            self.pings_out -= usize::from(u.pinged);
        }
        self.behind = if self.behind { lag >= self.max_lag / 4 } else { lag >= self.max_lag / 2 };
    }

    /// The oldest frame the client has not read, a Ping covering it, was sent longer than
    /// `limit` ago.
    pub fn stalled(&self, now: Instant, limit: Duration) -> bool {
        self.pings_out > 0 && self.unread.front().is_some_and(|u| now.saturating_duration_since(u.at) > limit)
    }
}

/// What pacing makes of a frame for one client.
pub enum Pace {
    /// Send it, with a Ping of this payload after it when one is due.
    Send(Option<&'static [u8]>),
    /// Drop it (counted).
    Drop,
    /// The client has read nothing for the stall timeout: cut it off (counted).
    Cut,
}

/// A frame for a client paced by its reading, cut off once stalled for `stall`.
pub fn pace_within(p: &mut Pacer, stall: Duration, hub: &Hub) -> Pace {
    let now = Instant::now();
    if p.may_send(now) {
        return Pace::Send(p.sent(now));
    }
    if p.stalled(now, stall) {
        Hub::inc(&hub.counters.slow_disconnects, 1);
        tracing::info!("disconnected a client that read nothing for {stall:?}");
        return Pace::Cut;
    }
    Hub::inc(&hub.counters.dropped_messages, 1);
    Pace::Drop
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn a_client_that_reads_at_once_gets_every_frame_and_a_ping_every_few() {
        let mut p = Pacer::new(250 * MS);
        let t0 = Instant::now();
        let mut pings = 0;
        for i in 0..90u32 {
            // 90 frames a second, each read 1 ms after it left.
            let t = t0 + i * 11 * MS;
            assert!(p.may_send(t), "frame {i}");
            if let Some(ping) = p.sent(t) {
                pings += 1;
                p.pong(ping, t + MS);
            }
        }
        assert!((8..=12).contains(&pings), "{pings} Pings for 90 frames");
        assert!(!p.stalled(t0 + 10_000 * MS, 3000 * MS), "frames no Ping covers never stall");
    }

    #[test]
    fn a_client_that_reads_late_gets_one_frame_at_a_time_then_all_again() {
        let mut p = Pacer::new(250 * MS);
        let t0 = Instant::now();
        // Frames go while the oldest unread one is young.
        let first = p.sent(t0).expect("the first frame has a Ping");
        assert!(p.may_send(t0 + 100 * MS));
        assert!(p.sent(t0 + 100 * MS).is_some(), "100 ms since the last Ping");
        assert!(!p.may_send(t0 + 130 * MS), "the oldest unread frame left 130 ms ago");
        // The first is read 200 ms after it left: behind, so one at a time.
        p.pong(first, t0 + 200 * MS);
        assert!(!p.may_send(t0 + 210 * MS), "one frame is still unread");
        p.pong(&[1], t0 + 240 * MS);
        assert!(p.may_send(t0 + 250 * MS));
        let third = p.sent(t0 + 250 * MS).expect("behind: every frame has a Ping");
        assert!(!p.may_send(t0 + 260 * MS), "still behind: nothing more until it is read");
        // Read within a quarter of the allowed lag: all frames again.
        p.pong(third, t0 + 300 * MS);
        p.sent(t0 + 310 * MS);
        assert!(p.may_send(t0 + 320 * MS));
    }

    #[test]
    fn frames_between_pings_count_once_a_ping_covers_them() {
        let mut p = Pacer::new(250 * MS);
        let t0 = Instant::now();
        assert!(p.sent(t0).is_some());
        // Frames 1 and 2 go within PING_EVERY of the first Ping: none of their own.
        assert!(p.sent(t0 + 10 * MS).is_none());
        assert!(p.sent(t0 + 20 * MS).is_none());
        // The first Ping is answered; frames 1 and 2 are not known to be read, and no Ping
        // covers them, so they hold nothing back even once old.
        p.pong(&[0], t0 + 21 * MS);
        assert!(p.may_send(t0 + 400 * MS));
        // The next frame's Ping covers them: unanswered, the oldest (10 ms) ages.
        assert!(p.sent(t0 + 400 * MS).is_some());
        assert!(!p.may_send(t0 + 401 * MS), "frame 1 left 391 ms ago");
        assert!(p.stalled(t0 + 3011 * MS, 3000 * MS));
    }

    #[test]
    fn a_phase_delays_the_first_ping() {
        let t0 = Instant::now() + Duration::from_secs(1);
        let mut p = Pacer::with_phase(250 * MS, 30 * MS, t0);
        assert!(p.sent(t0).is_none());
        assert!(p.sent(t0 + 20 * MS).is_none());
        assert!(p.sent(t0 + 31 * MS).is_some(), "the first Ping comes 30 ms in");
        let mut q = Pacer::with_phase(250 * MS, PING_EVERY + 30 * MS, t0);
        assert!(q.sent(t0 + 20 * MS).is_none(), "the phase is taken modulo PING_EVERY");
        assert!(q.sent(t0 + 31 * MS).is_some());
    }

    #[test]
    fn unknown_pongs_are_ignored_and_an_unread_frame_stalls() {
        let mut p = Pacer::new(250 * MS);
        let t0 = Instant::now();
        p.sent(t0);
        p.pong(b"hello", t0 + MS);
        p.pong(&[99], t0 + MS);
        assert!(!p.stalled(t0 + 2000 * MS, 3000 * MS));
        assert!(p.stalled(t0 + 3001 * MS, 3000 * MS));
    }
}
