//! The hand-written COBS ([`tsmc_proto::cobs`]) against the `cobs` crate, the encoder
//! postcard used before: the same bytes for every input (so the wire format is
//! unchanged), a round trip, and refusal of what is not COBS.

use proptest::prelude::*;
use tsmc_proto::cobs;

fn ours(src: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; cobs::max_encoded_len(src.len())];
    let n = cobs::encode(src, &mut out).expect("room for the longest encoding");
    out.truncate(n);
    out
}

fn check(src: &[u8]) {
    let enc = ours(src);
    assert_eq!(
        enc,
        ::cobs::encode_vec(src),
        "encoding of {} bytes",
        src.len()
    );
    assert!(!enc.contains(&0));
    let mut buf = enc.clone();
    let n = cobs::decode_in_place(&mut buf).expect("valid COBS");
    assert_eq!(&buf[..n], src);
    // the other spelling of a message ending in a full block (an empty block after it)
    // decodes to the same bytes
    if src.len().is_multiple_of(254) && !src.is_empty() && !src.contains(&0) {
        let mut longer = enc.clone();
        longer.push(1);
        let n = cobs::decode_in_place(&mut longer).expect("valid COBS");
        assert_eq!(&longer[..n], src);
    }
}

/// Where COBS has its edges: empty, all zeros, runs of non-zero bytes of exactly 253,
/// 254 and 255 (a full block, with and without a byte after it), and the frame sizes of
/// the protocol (up to MAX_FRAME).
#[test]
fn edges_match_the_reference() {
    check(&[]);
    assert_eq!(ours(&[]), Vec::<u8>::new());
    check(&[0]);
    check(&[0, 0, 0]);
    for n in [1, 253, 254, 255, 507, 508, 509, 512] {
        check(&vec![0x5A; n]);
        let mut v = vec![0x5A; n];
        v.push(0);
        check(&v);
        let mut w = vec![0u8];
        w.extend(vec![1u8; n]);
        check(&w);
    }
}

proptest! {
    /// Random inputs, with zeros likely (a byte in four), up to the longest frame.
    #[test]
    fn random_inputs_match_the_reference(
        v in prop::collection::vec(prop_oneof![Just(0u8), any::<u8>(), any::<u8>(), any::<u8>()], 0..520)
    ) {
        check(&v);
    }

    /// Whatever the bytes, decoding returns a length within the buffer or refuses them;
    /// it never panics.
    #[test]
    fn any_bytes_decode_or_are_refused(mut v in prop::collection::vec(any::<u8>(), 0..600)) {
        let len = v.len();
        if let Some(n) = cobs::decode_in_place(&mut v) {
            prop_assert!(n <= len);
        }
    }
}

/// A zero inside the encoded bytes, and a block running past the end, are refused; a
/// buffer too short for the encoding is refused, not overrun.
#[test]
fn what_is_not_cobs_is_refused() {
    assert_eq!(cobs::decode_in_place(&mut [0x02, 0x00]), None);
    assert_eq!(cobs::decode_in_place(&mut [0x00]), None);
    assert_eq!(cobs::decode_in_place(&mut [0x05, 0x11, 0x22]), None);
    let mut small = [0u8; 3];
    assert_eq!(cobs::encode(&[1, 2, 3], &mut small), None);
    let mut exact = [0u8; 4];
    assert_eq!(cobs::encode(&[1, 2, 3], &mut exact), Some(4));
}
