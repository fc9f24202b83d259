//! The node's encoder: the frames a node sends (HelloAck, HelloReject, Command,
//! Telemetry, Fault, Heartbeat), written field by field in postcard's format instead of
//! through serde.
//!
//! The bytes are postcard's, tested equal to [`crate::encode_with`] for every kind and
//! for random contents (`tests` below): `u8` as itself, `f32` as its four little-endian
//! bytes, `u32` and an enum's variant index as a LEB128 varint, arrays and structs as
//! their fields in order. Written by hand because postcard's serializer is most of the
//! cost of a reply on the target, and its varint loop keeps a bounds check (a panic
//! path) in a firmware built for size; here every write is checked and fails as
//! [`EncodeError`].

use crate::frame::{seal, EncodeError, MAX_FRAME};
use crate::message::{Message, VERSION};

/// A cursor over the unstuffed frame.
struct Writer<'a> {
    buf: &'a mut [u8; MAX_FRAME],
    n: usize,
}

impl Writer<'_> {
    #[inline]
    fn byte(&mut self, b: u8) -> Result<(), EncodeError> {
        *self.buf.get_mut(self.n).ok_or(EncodeError)? = b;
        self.n += 1;
        Ok(())
    }

    /// LEB128, seven bits a byte, low first (postcard's `u32`): 1 to 5 bytes.
    #[inline]
    fn varint(&mut self, mut v: u32) -> Result<(), EncodeError> {
        while v >= 0x80 {
            self.byte((v as u8) | 0x80)?;
            v >>= 7;
        }
        self.byte(v as u8)
    }

    #[inline]
    fn f32s(&mut self, xs: &[f32]) -> Result<(), EncodeError> {
        let end = self.n + 4 * xs.len();
        let dst = self.buf.get_mut(self.n..end).ok_or(EncodeError)?;
        for (d, x) in dst.chunks_exact_mut(4).zip(xs) {
            d.copy_from_slice(&x.to_le_bytes());
        }
        self.n = end;
        Ok(())
    }
}

/// As [`crate::encode_with`], for the kinds a node sends; the host's kinds (Hello,
/// Measurement, Trajectory, Geometry, SpatialGeometry) are refused. A node built on this carries no
/// serialiser at all (the Hello's alone was 5 KB of the firmware).
pub fn encode_reply_with<const N: usize, const Q: usize>(
    seq: u32,
    msg: &Message<N, Q>,
    scratch: &mut [u8; MAX_FRAME],
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    let mut w = Writer { buf: scratch, n: 0 };
    w.byte((VERSION << 4) | msg.kind() as u8)?;
    w.varint(seq)?;
    match msg {
        Message::HelloAck | Message::Heartbeat => {}
        // a unit enum is its variant index; the discriminants are the indices (tested)
        Message::HelloReject(r) => w.varint(r.reason as u32)?,
        Message::Fault(f) => w.varint(f.code as u32)?,
        Message::Command(c) => {
            w.f32s(&c.torque)?;
            w.byte(c.status)?;
        }
        Message::Telemetry(t) => {
            w.f32s(&t.s)?;
            w.f32s(&[t.e_f])?;
            w.f32s(&t.a_hat)?;
            w.varint(t.step_ticks)?;
            w.varint(t.stack_bytes)?;
            for &p in &t.period {
                w.varint(p)?;
            }
            w.varint(t.overruns)?;
        }
        Message::Hello(_)
        | Message::Measurement(_)
        | Message::Trajectory(_)
        | Message::Geometry(_)
        | Message::SpatialGeometry(_) => return Err(EncodeError),
    }
    let n = w.n;
    seal(scratch, n, buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::message::{Command, Fault, FaultCode, HelloReject, RejectReason, Telemetry};

    fn both<const N: usize, const Q: usize>(seq: u32, m: &Message<N, Q>) {
        let (mut s1, mut s2) = ([0u8; MAX_FRAME], [0u8; MAX_FRAME]);
        let (mut b1, mut b2) = ([0u8; MAX_FRAME], [0u8; MAX_FRAME]);
        let by_hand = encode_reply_with(seq, m, &mut s1, &mut b1).map(|n| b1[..n].to_vec());
        let postcard = crate::encode_with(seq, m, &mut s2, &mut b2).map(|n| b2[..n].to_vec());
        assert_eq!(by_hand, postcard, "{m:?} at seq {seq}");
    }

    /// A small deterministic generator (xorshift), so that the test needs no crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        /// Any bit pattern (NaN, infinities, subnormals included).
        fn f32(&mut self) -> f32 {
            f32::from_bits(self.next() as u32)
        }
        /// A u32 of a random length in bits, so that every varint length occurs.
        fn u32(&mut self) -> u32 {
            (self.next() as u32) >> (self.next() % 33).min(31)
        }
    }

    fn telemetry<const N: usize, const Q: usize>(r: &mut Rng) -> Telemetry<N, Q> {
        Telemetry {
            s: core::array::from_fn(|_| r.f32()),
            e_f: r.f32(),
            a_hat: core::array::from_fn(|_| r.f32()),
            step_ticks: r.u32(),
            stack_bytes: r.u32(),
            period: core::array::from_fn(|_| r.u32()),
            overruns: r.u32(),
        }
    }

    #[test]
    fn every_reply_is_postcards_bytes() {
        let mut r = Rng(0x9E37_79B9_7F4A_7C15);
        for seq in [
            0,
            1,
            127,
            128,
            16_383,
            16_384,
            2_097_151,
            2_097_152,
            u32::MAX,
        ] {
            both::<2, 7>(seq, &Message::HelloAck);
            both::<2, 7>(seq, &Message::Heartbeat);
        }
        for reason in [
            RejectReason::Version,
            RejectReason::Joints,
            RejectReason::Params,
            RejectReason::Scalar,
            RejectReason::Config,
            RejectReason::Period,
            RejectReason::Options,
            RejectReason::Watchdog,
            RejectReason::Trajectory,
            RejectReason::Geometry,
        ] {
            both::<2, 7>(r.u32(), &Message::HelloReject(HelloReject { reason }));
        }
        for code in [
            FaultCode::Watchdog,
            FaultCode::TimeJump,
            FaultCode::TimeReversed,
            FaultCode::Refused,
        ] {
            both::<2, 7>(r.u32(), &Message::Fault(Fault { code }));
        }
        for _ in 0..2_000 {
            let seq = r.u32();
            let c = Command {
                torque: [r.f32(), r.f32()],
                status: r.next() as u8,
            };
            both::<2, 7>(seq, &Message::Command(c));
            both::<2, 7>(seq, &Message::Telemetry(telemetry::<2, 7>(&mut r)));
            both::<6, 18>(seq, &Message::Telemetry(telemetry::<6, 18>(&mut r)));
            let c6 = Command {
                torque: core::array::from_fn(|_| r.f32()),
                status: r.next() as u8,
            };
            both::<6, 18>(seq, &Message::<6, 18>::Command(c6));
        }
    }

    #[test]
    fn the_hosts_kinds_are_refused() {
        let (mut s, mut b) = ([0u8; MAX_FRAME], [0u8; MAX_FRAME]);
        let g = Message::<2, 7>::Geometry(crate::Geometry {
            g: 9.81,
            lengths: [0.0; 2],
        });
        assert_eq!(encode_reply_with(1, &g, &mut s, &mut b), Err(EncodeError));
    }

    #[test]
    fn a_buffer_too_small_is_an_error() {
        let (mut s, mut b) = ([0u8; MAX_FRAME], [0u8; 8]);
        let c = Message::<2, 7>::Command(Command {
            torque: [1.0, 2.0],
            status: 0,
        });
        assert_eq!(encode_reply_with(1, &c, &mut s, &mut b), Err(EncodeError));
    }
}
