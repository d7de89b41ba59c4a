//! Frame authentication: the pre-shared [`Key`] and the [`Sealer`] that seals and checks
//! frames with HMAC-SHA256 (RustCrypto's `hmac` and `sha2`; the tag is compared in constant
//! time by `hmac`'s `verify_truncated_left`).

use crate::frame::{CRC, FrameError, MAX_FRAME, Message, Nonce, VERSION};
use core::fmt;
use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

/// Bytes in a pre-shared key (HMAC-SHA256's block of security: 256 bits).
pub const KEY_BYTES: usize = 32;

/// Bytes of the HMAC-SHA256 tag a frame carries: its first 128 bits.
pub const TAG_BYTES: usize = 16;

const AUTH_OPEN: u8 = 0;
const AUTH_HANDSHAKE: u8 = 1;
const AUTH_SESSION: u8 = 2;
/// Version, `auth`, checksum.
const OVERHEAD: usize = 2 + 4;

/// A pre-shared key. Its `Debug` does not show it.
#[derive(Clone, PartialEq, Eq)]
pub struct Key([u8; KEY_BYTES]);

impl fmt::Debug for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Key(not shown)")
    }
}

/// Why a key was refused. Never carries the key's characters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyError {
    /// Not 64 hexadecimal digits (32 bytes): the count found, whitespace around excluded.
    Length(usize),
    /// A character that is not a hexadecimal digit, at this 1-based position.
    NotHex(usize),
    /// All 32 bytes are the same: a placeholder, not a random key.
    NotRandom,
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyError::Length(n) => write!(
                f,
                "a key is {} hexadecimal digits ({KEY_BYTES} bytes); found {n} characters",
                2 * KEY_BYTES
            ),
            KeyError::NotHex(at) => write!(f, "character {at} is not a hexadecimal digit"),
            KeyError::NotRandom => f.write_str("all its bytes are the same: not a random key"),
        }
    }
}

impl Key {
    /// A key from its bytes (a board's key from its flash).
    ///
    /// # Errors
    /// [`KeyError::NotRandom`]: all bytes the same.
    pub fn from_bytes(bytes: [u8; KEY_BYTES]) -> Result<Key, KeyError> {
        if bytes.iter().all(|b| *b == bytes[0]) {
            return Err(KeyError::NotRandom);
        }
        Ok(Key(bytes))
    }

    /// A key from 64 hexadecimal digits (either case), whitespace around them ignored (a
    /// key file's trailing newline).
    ///
    /// # Errors
    /// A [`KeyError`]; it names a count or a position, never a character.
    pub fn from_hex(text: &str) -> Result<Key, KeyError> {
        let text = text.trim_ascii();
        if let Some(at) = text.chars().position(|c| !c.is_ascii_hexdigit()) {
            return Err(KeyError::NotHex(at + 1));
        }
        // All ASCII from here: bytes are characters.
        if text.len() != 2 * KEY_BYTES {
            return Err(KeyError::Length(text.len()));
        }
        let mut bytes = [0u8; KEY_BYTES];
        let digits = text.as_bytes();
        for (i, b) in bytes.iter_mut().enumerate() {
            let hi = hex_digit(digits[2 * i]).ok_or(KeyError::NotHex(2 * i + 1))?;
            let lo = hex_digit(digits[2 * i + 1]).ok_or(KeyError::NotHex(2 * i + 2))?;
            *b = hi << 4 | lo;
        }
        Key::from_bytes(bytes)
    }
}

fn hex_digit(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

/// Seals frames and checks them: open (no key: no tag, anything is taken), or keyed.
/// Keyed, handshake frames carry the tag of the key alone and data frames that of the key
/// and the session's two nonces ([`Sealer::set_session`]); a data frame before a session
/// is refused ([`FrameError::NoSession`]).
#[derive(Clone)]
pub struct Sealer {
    mac: Option<Hmac<Sha256>>,
    session: Option<(Nonce, Nonce)>,
}

impl fmt::Debug for Sealer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Sealer")
            .field("keyed", &self.is_keyed())
            .field("session", &self.session.is_some())
            .finish()
    }
}

impl Sealer {
    /// An open link: frames carry no tag, and tagged frames are refused
    /// ([`FrameError::NoKey`]).
    pub fn open() -> Sealer {
        Sealer {
            mac: None,
            session: None,
        }
    }

    /// A link authenticated under `key`.
    pub fn keyed(key: &Key) -> Sealer {
        Sealer {
            // HMAC takes a key of any length: this cannot fail.
            mac: Hmac::<Sha256>::new_from_slice(&key.0).ok(),
            session: None,
        }
    }

    /// Whether frames are authenticated.
    pub fn is_keyed(&self) -> bool {
        self.mac.is_some()
    }

    /// Data frames from now on are sealed and checked under this session's nonces.
    pub fn set_session(&mut self, robot_nonce: &Nonce, board_nonce: &Nonce) {
        self.session = Some((*robot_nonce, *board_nonce));
    }

    /// The tag's HMAC state over the bytes before the tag, `None` for an open link.
    fn mac_over(&self, auth: u8, sealed: &[u8]) -> Result<Option<Hmac<Sha256>>, FrameError> {
        let Some(mac) = &self.mac else {
            return Ok(None);
        };
        let mut mac = mac.clone();
        if auth == AUTH_SESSION {
            let (robot, board) = self.session.as_ref().ok_or(FrameError::NoSession)?;
            mac.update(robot);
            mac.update(board);
        }
        mac.update(sealed);
        Ok(Some(mac))
    }

    /// Encodes `msg` as one frame into `out`; returns the frame's length (delimiter
    /// included).
    ///
    /// # Errors
    /// `out` is too small ([`FrameError::TooLong`]; never for a buffer of [`MAX_FRAME`]); a
    /// keyed data frame with no session ([`FrameError::NoSession`]); a handshake message on
    /// an open link ([`FrameError::NoKey`]).
    pub fn encode(&self, msg: &Message, out: &mut [u8]) -> Result<usize, FrameError> {
        let auth = match (self.is_keyed(), msg.is_handshake()) {
            (false, false) => AUTH_OPEN,
            (false, true) => return Err(FrameError::NoKey),
            (true, true) => AUTH_HANDSHAKE,
            (true, false) => AUTH_SESSION,
        };
        let tag_bytes = if auth == AUTH_OPEN { 0 } else { TAG_BYTES };
        let mut raw = [0u8; MAX_FRAME];
        raw[0] = VERSION;
        raw[1] = auth;
        let mut n = postcard::to_slice(msg, &mut raw[2..MAX_FRAME - 4 - tag_bytes])
            .map_err(|_| FrameError::TooLong)?
            .len()
            + 2;
        if let Some(mac) = self.mac_over(auth, &raw[..n])? {
            let tag = mac.finalize().into_bytes();
            raw[n..n + TAG_BYTES].copy_from_slice(&tag[..TAG_BYTES]);
            n += TAG_BYTES;
        }
        let crc = CRC.checksum(&raw[..n]);
        raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
        let len = n + 4;
        if out.len() < cobs::max_encoding_length(len) + 1 {
            return Err(FrameError::TooLong);
        }
        let m = cobs::encode(&raw[..len], out);
        out[m] = 0;
        Ok(m + 1)
    }

    /// Decodes one frame's bytes (without its `0x00` delimiter), checking its tag.
    ///
    /// # Errors
    /// Any [`FrameError`]: the frame is not used.
    pub fn decode(&self, frame: &[u8]) -> Result<Message, FrameError> {
        if frame.len() > MAX_FRAME {
            return Err(FrameError::TooLong);
        }
        let mut raw = [0u8; MAX_FRAME];
        let n = cobs::decode(frame, &mut raw).map_err(|_| FrameError::Cobs)?;
        if n <= OVERHEAD {
            return Err(FrameError::Short);
        }
        let (body, crc) = raw[..n].split_at(n - 4);
        let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
        if CRC.checksum(body) != crc {
            return Err(FrameError::Checksum);
        }
        if body[0] != VERSION {
            return Err(FrameError::Version(body[0]));
        }
        let auth = body[1];
        let payload = match (auth, self.is_keyed()) {
            (AUTH_OPEN, false) => &body[2..],
            (AUTH_OPEN, true) => return Err(FrameError::NoMac),
            (AUTH_HANDSHAKE | AUTH_SESSION, false) => return Err(FrameError::NoKey),
            (AUTH_HANDSHAKE | AUTH_SESSION, true) => {
                if body.len() < 2 + TAG_BYTES + 1 {
                    return Err(FrameError::Short);
                }
                let (sealed, tag) = body.split_at(body.len() - TAG_BYTES);
                let Some(mac) = self.mac_over(auth, sealed)? else {
                    return Err(FrameError::NoKey);
                };
                mac.verify_truncated_left(tag)
                    .map_err(|_| FrameError::BadMac)?;
                &sealed[2..]
            }
            (_, true) => return Err(FrameError::NoMac),
            (_, false) => return Err(FrameError::Payload),
        };
        let msg = match postcard::take_from_bytes::<Message>(payload) {
            Ok((m, [])) => m,
            _ => return Err(FrameError::Payload),
        };
        // The auth byte is covered by the tag: a key holder's frame of the wrong class is
        // a broken sender, not a use.
        let handshake = auth == AUTH_HANDSHAKE;
        if msg.is_handshake() != handshake {
            return Err(FrameError::Payload);
        }
        Ok(msg)
    }
}
