//! Framing: postcard payload, CRC-32, COBS, `0x00` delimiter.
//!
//! ```text
//! frame   = COBS( tag seq body crc32 ) 0x00
//! tag     = u8: version << 4 | kind           (one byte)
//! seq     = u32, postcard varint (LEB128)     (1–5 bytes)
//! body    = postcard encoding of the kind's struct (fixed-size arrays, no length prefix)
//! crc32   = CRC-32/ISO-HDLC of tag..body, little-endian (4 bytes)
//! ```
//!
//! CRC-32/ISO-HDLC is the zlib/Ethernet CRC: polynomial 0x04C11DB7 reflected, initial
//! value and final XOR 0xFFFFFFFF; `crc32("123456789") = 0xCBF43926`. Encoding
//! serialises with postcard into a plain slice, appends the CRC (the `crc` crate) and
//! COBS-encodes with [`crate::cobs`]; decoding collects bytes up to the delimiter, undoes
//! COBS in place, checks the CRC and parses with postcard. The COBS code is this crate's
//! own, over checked indexing, because postcard's `Cobs`/`CrcModifier` flavors and the
//! `cobs` crate's decoder keep panic paths in the firmware (bounds checks and asserts the
//! compiler cannot remove); the firmware's CI check proves that none is left.

use crc::{Crc, CRC_32_ISO_HDLC};
use serde::Serialize;

use crate::message::{
    Command, Fault, Geometry, Hello, HelloReject, Kind, Measurement, Message, SpatialGeometry,
    Telemetry, Trajectory, VERSION,
};

/// The CRC of every frame.
pub const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Largest encoded frame, delimiter included. The largest frame is the `Hello`, whose
/// arrays are always sent whole (`5N + 4Q` f32s): 185 bytes for the two-link arm
/// (N = 2, Q = 7) and 445 for a six-link planar chain (N = 6, Q = 18, the largest the
/// host's scenarios describe) at the longest sequence number; both are pinned by
/// `tests/frames.rs`. With the `large-frames` feature, 2,048: a URDF arm's Hello (seven
/// joints and 84 parameters: 1,484 bytes of floats).
#[cfg(not(feature = "large-frames"))]
pub const MAX_FRAME: usize = 512;
/// Largest encoded frame, delimiter included: 2,048 bytes with `large-frames`, so that a
/// seven-joint chain's Hello of 84 parameters (`5N + 4Q` f32s, 1,484 bytes) fits.
#[cfg(feature = "large-frames")]
pub const MAX_FRAME: usize = 2048;

/// The header of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Protocol version (high nibble of the tag).
    pub version: u8,
    /// Kind (low nibble).
    pub kind: Kind,
    /// Sequence number.
    pub seq: u32,
}

/// A frame that could not be encoded (the buffer is too small).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncodeError;

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("the frame does not fit the buffer")
    }
}

impl core::error::Error for EncodeError {}

/// Why a received frame was rejected. Every one is counted by the node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// More than [`MAX_FRAME`] bytes without a delimiter; discarded up to the next one.
    Overlong,
    /// The bytes are not valid COBS.
    Cobs,
    /// Shorter than a tag, a sequence number and a CRC.
    TooShort,
    /// The CRC does not match.
    Crc,
    /// The tag's version is not [`VERSION`].
    Version(u8),
    /// The tag's kind is unknown.
    UnknownKind(u8),
    /// The body does not parse as the kind's message, or has bytes left over — which is
    /// how a message built for another `N` or `Q` shows (arrays carry no length).
    Body,
    /// A `Hello` (CRC valid) for another arm size: its leading `joints` and `params`
    /// bytes are not this decoder's `N` and `Q`. The node answers it with a
    /// `HelloReject` naming the size.
    HelloSize {
        /// The frame's sequence number.
        seq: u32,
        /// `joints` as sent.
        joints: u8,
        /// `params` as sent.
        params: u8,
    },
    /// A [`SpatialGeometry`] (CRC valid) to a decoder that takes none
    /// ([`SpatialBody`] `None`: a node whose model is not a spatial chain), its body not
    /// read. The node answers it with `HelloReject` 9 (`Geometry`), as it answers any
    /// geometry its model cannot take.
    NotTaken {
        /// The frame's sequence number.
        seq: u32,
    },
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DecodeError::Overlong => write!(f, "frame longer than {MAX_FRAME} bytes"),
            DecodeError::Cobs => f.write_str("invalid COBS encoding"),
            DecodeError::TooShort => f.write_str("frame too short"),
            DecodeError::Crc => f.write_str("CRC mismatch"),
            DecodeError::Version(v) => write!(f, "protocol version {v}, expected {VERSION}"),
            DecodeError::UnknownKind(k) => write!(f, "unknown message kind {k}"),
            DecodeError::Body => f.write_str("body does not parse as its kind"),
            DecodeError::HelloSize { joints, params, .. } => {
                write!(f, "Hello for {joints} joints and {params} parameters")
            }
            DecodeError::NotTaken { .. } => {
                f.write_str("SpatialGeometry to a decoder that takes none")
            }
        }
    }
}

impl core::error::Error for DecodeError {}

/// Encodes `msg` with sequence number `seq` into `buf`; returns the frame's length
/// (delimiter included).
pub fn encode<const N: usize, const Q: usize>(
    seq: u32,
    msg: &Message<N, Q>,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    encode_with(seq, msg, &mut [0u8; MAX_FRAME], buf)
}

/// As [`encode`], with the unstuffed frame built in `scratch`: a caller that keeps one
/// (the node does) saves clearing a frame-sized buffer on every call.
pub fn encode_with<const N: usize, const Q: usize>(
    seq: u32,
    msg: &Message<N, Q>,
    scratch: &mut [u8; MAX_FRAME],
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    let tag = (VERSION << 4) | msg.kind() as u8;
    match msg {
        Message::Hello(h) => write(&(tag, seq, h), scratch, buf),
        Message::HelloAck | Message::Heartbeat => write(&(tag, seq), scratch, buf),
        Message::HelloReject(r) => write(&(tag, seq, r), scratch, buf),
        Message::Measurement(m) => write(&(tag, seq, m), scratch, buf),
        Message::Command(c) => write(&(tag, seq, c), scratch, buf),
        Message::Telemetry(t) => write(&(tag, seq, t), scratch, buf),
        Message::Fault(f) => write(&(tag, seq, f), scratch, buf),
        Message::Trajectory(t) => write(&(tag, seq, t), scratch, buf),
        Message::Geometry(g) => write(&(tag, seq, g), scratch, buf),
        Message::SpatialGeometry(g) => write(&(tag, seq, g), scratch, buf),
    }
}

fn write<T: Serialize>(
    value: &T,
    raw: &mut [u8; MAX_FRAME],
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    // the unstuffed frame: tag, seq and body, then the CRC; at most MAX_FRAME − 3 bytes
    // fit a MAX_FRAME frame (two COBS code bytes and the delimiter)
    let n = postcard::to_slice(value, raw)
        .map_err(|_| EncodeError)?
        .len();
    seal(raw, n, buf)
}

/// Appends the CRC to the `n` serialised bytes of `raw` and COBS-encodes them into
/// `buf` with the delimiter (one copy of this code, whatever the message type).
#[inline(never)]
pub(crate) fn seal(
    raw: &mut [u8; MAX_FRAME],
    n: usize,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    let crc = CRC32.checksum(raw.get(..n).ok_or(EncodeError)?);
    raw.get_mut(n..n + 4)
        .ok_or(EncodeError)?
        .copy_from_slice(&crc.to_le_bytes());
    let m = crate::cobs::encode(raw.get(..n + 4).ok_or(EncodeError)?, buf).ok_or(EncodeError)?;
    *buf.get_mut(m).ok_or(EncodeError)? = 0;
    Ok(m + 1)
}

fn body<'a, T: serde::Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, DecodeError> {
    match postcard::take_from_bytes::<T>(bytes) {
        Ok((v, [])) => Ok(v),
        _ => Err(DecodeError::Body),
    }
}

/// How a decoder takes a [`SpatialGeometry`]'s body: `Some` the function that decodes it
/// ([`spatial_body`]), or `None`: refused unread ([`DecodeError::NotTaken`]). A node
/// whose model is not a spatial chain passes `None`, so its build holds no decoder for
/// one (on the two-link firmware, 836 bytes of its 32 KiB flash budget).
pub type SpatialBody<const N: usize, const Q: usize> =
    Option<fn(&[u8]) -> Result<SpatialGeometry<N, Q>, DecodeError>>;

/// Decodes a [`SpatialGeometry`]'s body (the bytes after the tag and the seq).
pub fn spatial_body<const N: usize, const Q: usize>(
    bytes: &[u8],
) -> Result<SpatialGeometry<N, Q>, DecodeError> {
    body(bytes)
}

/// Parses a COBS-decoded frame (tag, seq, body, CRC).
pub fn parse<const N: usize, const Q: usize>(
    raw: &[u8],
) -> Result<(Header, Message<N, Q>), DecodeError> {
    parse_taking(raw, Some(spatial_body::<N, Q>))
}

/// As [`parse`], a [`SpatialGeometry`]'s body decoded by `spatial` or, with `None`,
/// refused unread.
pub fn parse_taking<const N: usize, const Q: usize>(
    raw: &[u8],
    spatial: SpatialBody<N, Q>,
) -> Result<(Header, Message<N, Q>), DecodeError> {
    if raw.len() < 1 + 1 + 4 {
        return Err(DecodeError::TooShort);
    }
    let (data, crc_bytes) = raw.split_at(raw.len() - 4);
    let mut crc = [0u8; 4];
    crc.copy_from_slice(crc_bytes);
    if CRC32.checksum(data) != u32::from_le_bytes(crc) {
        return Err(DecodeError::Crc);
    }
    let (tag, rest) = data.split_first().ok_or(DecodeError::TooShort)?;
    let version = tag >> 4;
    if version != VERSION {
        return Err(DecodeError::Version(version));
    }
    let kind = Kind::from_nibble(tag & 0x0F).ok_or(DecodeError::UnknownKind(tag & 0x0F))?;
    let (seq, rest) = postcard::take_from_bytes::<u32>(rest).map_err(|_| DecodeError::Body)?;
    let msg = match kind {
        Kind::Hello => match body::<Hello<N, Q>>(rest) {
            Ok(h) => Message::Hello(h),
            // version, joints, params lead the body, one byte each
            Err(e) => match rest {
                [_, joints, params, ..] if (*joints as usize, *params as usize) != (N, Q) => {
                    return Err(DecodeError::HelloSize {
                        seq,
                        joints: *joints,
                        params: *params,
                    })
                }
                _ => return Err(e),
            },
        },
        Kind::HelloAck => {
            body::<()>(rest)?;
            Message::HelloAck
        }
        Kind::HelloReject => Message::HelloReject(body::<HelloReject>(rest)?),
        Kind::Measurement => Message::Measurement(body::<Measurement<N>>(rest)?),
        Kind::Command => Message::Command(body::<Command<N>>(rest)?),
        Kind::Telemetry => Message::Telemetry(body::<Telemetry<N, Q>>(rest)?),
        Kind::Fault => Message::Fault(body::<Fault>(rest)?),
        Kind::Heartbeat => {
            body::<()>(rest)?;
            Message::Heartbeat
        }
        Kind::Trajectory => Message::Trajectory(body::<Trajectory<N>>(rest)?),
        Kind::Geometry => Message::Geometry(body::<Geometry<N>>(rest)?),
        Kind::SpatialGeometry => match spatial {
            Some(decode) => Message::SpatialGeometry(decode(rest)?),
            None => return Err(DecodeError::NotTaken { seq }),
        },
    };
    Ok((Header { version, kind, seq }, msg))
}

/// Collects bytes into frames at each `0x00` and decodes them.
///
/// ```
/// use tsmc_proto::{encode, Decoder, Message, Measurement};
/// let mut buf = [0u8; 64];
/// let m = Message::<2, 7>::Measurement(Measurement { time_us: 1000, q: [0.1, 0.2], qd: [0.0, -1.0] });
/// let n = encode(7, &m, &mut buf).unwrap();
/// let mut dec = Decoder::<2, 7>::new();
/// let got: Vec<_> = buf[..n].iter().filter_map(|&b| dec.feed(b)).collect();
/// assert_eq!(got.len(), 1);
/// let (header, msg) = got[0].unwrap();
/// assert_eq!((header.seq, msg), (7, m));
/// ```
#[derive(Debug, Clone)]
pub struct Decoder<const N: usize, const Q: usize> {
    buf: [u8; MAX_FRAME],
    len: usize,
    discarding: bool,
}

impl<const N: usize, const Q: usize> Default for Decoder<N, Q> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const Q: usize> Decoder<N, Q> {
    /// An empty decoder.
    pub const fn new() -> Self {
        Decoder {
            buf: [0; MAX_FRAME],
            len: 0,
            discarding: false,
        }
    }

    /// Feeds a run of bytes, calling `f` with each frame (or error) it completes: the
    /// same results as [`Decoder::feed`] byte by byte, with a block copy up to each
    /// delimiter instead of a call a byte.
    pub fn feed_slice(
        &mut self,
        mut bytes: &[u8],
        mut f: impl FnMut(Result<(Header, Message<N, Q>), DecodeError>),
    ) {
        while let Some(r) = self.next_frame(&mut bytes) {
            f(r);
        }
    }

    /// As [`Decoder::next_frame`], a [`SpatialGeometry`] taken as `spatial` says
    /// ([`parse_taking`]).
    pub fn next_frame_taking(
        &mut self,
        bytes: &mut &[u8],
        spatial: SpatialBody<N, Q>,
    ) -> Option<Result<(Header, Message<N, Q>), DecodeError>> {
        while !bytes.is_empty() {
            let (chunk, delimited, rest) = match bytes.iter().position(|&b| b == 0) {
                Some(i) => (
                    bytes.get(..i).unwrap_or(&[]),
                    true,
                    bytes.get(i + 1..).unwrap_or(&[]),
                ),
                None => (*bytes, false, &[][..]),
            };
            *bytes = rest;
            if !self.discarding {
                let end = self.len + chunk.len();
                match self.buf.get_mut(self.len..end) {
                    Some(dst) => {
                        dst.copy_from_slice(chunk);
                        self.len = end;
                    }
                    None => {
                        self.len = 0;
                        // the delimiter that ends this chunk ends the discarded frame
                        self.discarding = !delimited;
                        return Some(Err(DecodeError::Overlong));
                    }
                }
            }
            if delimited {
                if let Some(r) = self.feed_taking(0, spatial) {
                    return Some(r);
                }
            }
        }
        None
    }

    /// Takes bytes from the front of `bytes` up to the first frame (or error) they
    /// complete and returns it; `None` once they are all taken without completing one.
    /// The result is owned, so a caller can act on it while holding the decoder in a
    /// field of its own state (the node does: no copy of the decoder a call).
    pub fn next_frame(
        &mut self,
        bytes: &mut &[u8],
    ) -> Option<Result<(Header, Message<N, Q>), DecodeError>> {
        self.next_frame_taking(bytes, Some(spatial_body::<N, Q>))
    }

    /// Feeds one byte; returns a decoded frame or the error that rejected it when a
    /// delimiter completes one (or when a frame overruns [`MAX_FRAME`]).
    pub fn feed(&mut self, byte: u8) -> Option<Result<(Header, Message<N, Q>), DecodeError>> {
        self.feed_taking(byte, Some(spatial_body::<N, Q>))
    }

    /// As [`Decoder::feed`], a [`SpatialGeometry`] taken as `spatial` says
    /// ([`parse_taking`]).
    pub fn feed_taking(
        &mut self,
        byte: u8,
        spatial: SpatialBody<N, Q>,
    ) -> Option<Result<(Header, Message<N, Q>), DecodeError>> {
        if byte == 0 {
            let n = self.len;
            self.len = 0;
            if core::mem::take(&mut self.discarding) || n == 0 {
                return None; // end of a discarded frame, or an idle delimiter
            }
            let frame = self.buf.get_mut(..n)?;
            return Some(match crate::cobs::decode_in_place(frame) {
                Some(m) => frame
                    .get(..m)
                    .map_or(Err(DecodeError::Cobs), |f| parse_taking(f, spatial)),
                None => Err(DecodeError::Cobs),
            });
        }
        if self.discarding {
            return None;
        }
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = byte;
                self.len += 1;
                None
            }
            None => {
                self.len = 0;
                self.discarding = true;
                Some(Err(DecodeError::Overlong))
            }
        }
    }
}
