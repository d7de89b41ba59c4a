//! The replay window: which sequence numbers of a session have been seen.

/// How many sequence numbers behind the newest a receiver still remembers: a frame older
/// than that is refused as a possible replay, whether or not it was seen.
pub const REPLAY_WINDOW: u32 = u64::BITS;

/// A sequence number refused: seen before, or older than the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Replayed;

/// A fresh sequence number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seq {
    /// Newer than any seen: the window moved up to it.
    Newest,
    /// Older than the newest, within the window, not seen before (a frame that arrived
    /// out of order).
    Late,
}

/// A sliding window over a session's sequence numbers, as in IPsec (RFC 4303, 3.4.3): the
/// newest number seen and a bit for each of the [`REPLAY_WINDOW`] below it. A number seen
/// before, or below the window, is refused. Numbers wrap: "newer" means up to 2^31 ahead
/// modulo 2^32, so a session may run past `u32::MAX`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReplayWindow {
    newest: Option<u32>,
    /// Bit `i`: `newest - i` was seen (bit 0 is the newest itself).
    seen: u64,
}

impl ReplayWindow {
    /// A window that has seen nothing: the first number is taken.
    pub const fn new() -> ReplayWindow {
        ReplayWindow {
            newest: None,
            seen: 0,
        }
    }

    /// Takes `seq` if it is fresh and marks it seen.
    ///
    /// # Errors
    /// [`Replayed`]: seen before, or older than the window (a replay, or a duplicate on the
    /// way: the two cannot be told apart).
    pub fn accept(&mut self, seq: u32) -> Result<Seq, Replayed> {
        let Some(newest) = self.newest else {
            self.newest = Some(seq);
            self.seen = 1;
            return Ok(Seq::Newest);
        };
        let ahead = seq.wrapping_sub(newest);
        if ahead != 0 && ahead <= u32::MAX / 2 {
            self.seen = if ahead >= REPLAY_WINDOW {
                0
            } else {
                self.seen << ahead
            };
            self.seen |= 1;
            self.newest = Some(seq);
            return Ok(Seq::Newest);
        }
        let behind = newest.wrapping_sub(seq);
        if behind >= REPLAY_WINDOW {
            return Err(Replayed);
        }
        let bit = 1u64 << behind;
        if self.seen & bit != 0 {
            return Err(Replayed);
        }
        self.seen |= bit;
        Ok(Seq::Late)
    }
}
