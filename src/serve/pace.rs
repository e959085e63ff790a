//! Keeping a slow client's stream fresh.
//!
//! The kernel buffers a socket's data on both ends (megabytes on loopback), so a client that
//! reads slowly can fall seconds behind while every write still succeeds. A WebSocket Ping
//! follows each frame instead, numbered; the client's Pong comes back only once it has read
//! everything sent before it (RFC 6455 requires the answer, and every WebSocket library and
//! browser gives it). From the Pongs the server knows how far behind each client reads, and
//! holds back new frames while it is behind: frames it cannot take are dropped, the newest
//! one goes next, and what sits unread stays short.
//!
//! The rule, with `max_lag` the lateness allowed:
//! - while the last frame read came back within `max_lag / 2`, frames go out as long as the
//!   oldest unread one left less than `max_lag / 2` ago;
//! - once one comes back later than that, one frame at a time (the next only after the last
//!   is read), until one comes back within `max_lag / 4`.
//!
//! A client whose oldest unread frame is older than the stall timeout is cut off.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Frames sent and not yet read that one client may hold (fewer than the 256 Ping tags).
const MAX_UNREAD: usize = 64;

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

/// One client's frames in flight.
#[derive(Debug)]
pub struct Pacer {
    max_lag: Duration,
    /// Sequence numbers and send times of the frames not yet read, oldest first.
    unread: VecDeque<(u8, Instant)>,
    next: u8,
    /// One frame at a time: the client was found behind.
    behind: bool,
}

impl Pacer {
    pub fn new(max_lag: Duration) -> Self {
        Pacer { max_lag, unread: VecDeque::with_capacity(MAX_UNREAD), next: 0, behind: false }
    }

    /// Whether a frame may go now; `false` drops it.
    pub fn may_send(&self, now: Instant) -> bool {
        let Some(&(_, oldest)) = self.unread.front() else {
            return true;
        };
        !self.behind && self.unread.len() < MAX_UNREAD && now.saturating_duration_since(oldest) < self.max_lag / 2
    }

    /// A frame went at `now`: the payload of the Ping to send after it.
    pub fn sent(&mut self, now: Instant) -> &'static [u8] {
        let seq = self.next;
        self.next = self.next.wrapping_add(1);
        if self.unread.len() == MAX_UNREAD {
            self.unread.pop_front();
        }
        self.unread.push_back((seq, now));
        let i = usize::from(seq);
        &TAGS[i..=i]
    }

    /// A Pong arrived: every frame up to the one it answers has been read. A Pong that
    /// answers no Ping of ours (clients may send them unasked) is ignored.
    pub fn pong(&mut self, payload: &[u8], now: Instant) {
        let &[seq] = payload else {
            return;
        };
        let Some(i) = self.unread.iter().position(|&(s, _)| s == seq) else {
            return;
        };
        let lag = now.saturating_duration_since(self.unread[i].1);
        self.unread.drain(..=i);
        self.behind = if self.behind { lag >= self.max_lag / 4 } else { lag >= self.max_lag / 2 };
    }

    /// The oldest frame the client has not read was sent longer than `limit` ago.
    pub fn stalled(&self, now: Instant, limit: Duration) -> bool {
        self.unread.front().is_some_and(|&(_, t)| now.saturating_duration_since(t) > limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn a_client_that_reads_at_once_gets_every_frame() {
        let mut p = Pacer::new(250 * MS);
        let t0 = Instant::now();
        for i in 0..100u32 {
            let t = t0 + i * 33 * MS;
            assert!(p.may_send(t));
            let ping = p.sent(t);
            p.pong(ping, t + MS);
        }
        assert!(!p.stalled(t0 + 10_000 * MS, 3000 * MS));
    }

    #[test]
    fn a_client_that_reads_late_gets_one_frame_at_a_time_then_all_again() {
        let mut p = Pacer::new(250 * MS);
        let t0 = Instant::now();
        // Frames go while the oldest unread one is young.
        let first = p.sent(t0);
        assert!(p.may_send(t0 + 100 * MS));
        p.sent(t0 + 100 * MS);
        assert!(!p.may_send(t0 + 130 * MS), "the oldest unread frame left 130 ms ago");
        // The first is read 200 ms after it left: behind, so one at a time.
        p.pong(first, t0 + 200 * MS);
        assert!(!p.may_send(t0 + 210 * MS), "one frame is still unread");
        p.pong(&[1], t0 + 240 * MS);
        assert!(p.may_send(t0 + 250 * MS));
        let third = p.sent(t0 + 250 * MS);
        assert!(!p.may_send(t0 + 260 * MS), "still behind: nothing more until it is read");
        // Read within a quarter of the allowed lag: all frames again.
        p.pong(third, t0 + 300 * MS);
        p.sent(t0 + 310 * MS);
        assert!(p.may_send(t0 + 320 * MS));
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
