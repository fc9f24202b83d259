//! Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999), over fixed buffers with
//! checked indexing only, so that no panic path reaches the firmware.
//!
//! The encoding is the standard one (and the `cobs` crate's, which the tests compare it
//! with): each block is a code byte `k` followed by `k − 1` non-zero bytes; a block with
//! `k < 0xFF` stands for its bytes and a zero, except the last block; a full block
//! (`k = 0xFF`) has no implied zero. As in the `cobs` crate, a message that ends with a
//! full block gets no empty block after it (and an empty message encodes to nothing);
//! the decoder accepts either. The delimiter `0x00` is not written here.
//!
//! ```
//! use tsmc_proto::cobs;
//! let mut out = [0u8; 8];
//! let n = cobs::encode(&[0x11, 0x00, 0x22], &mut out).unwrap();
//! assert_eq!(&out[..n], &[0x02, 0x11, 0x02, 0x22]);
//! let m = cobs::decode_in_place(&mut out[..n]).unwrap();
//! assert_eq!(&out[..m], &[0x11, 0x00, 0x22]);
//! ```

/// Room enough to encode `n` bytes: one code byte per 254 data bytes, plus one.
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Encodes `src` into `dst`; returns the encoded length, or `None` if `dst` is too
/// short (see [`max_encoded_len`]).
pub fn encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut code_at = 0;
    let mut w = 1;
    let mut code: u8 = 1;
    // the open block was begun by a full block (or is the first) and has no byte yet
    let mut after_full = true;
    for &b in src {
        after_full = false;
        if b == 0 {
            *dst.get_mut(code_at)? = code;
            code_at = w;
            w += 1;
            code = 1;
        } else {
            *dst.get_mut(w)? = b;
            w += 1;
            code += 1;
            if code == 0xFF {
                *dst.get_mut(code_at)? = code;
                code_at = w;
                w += 1;
                code = 1;
                after_full = true;
            }
        }
    }
    if after_full {
        return Some(w - 1); // no empty block after a full one
    }
    *dst.get_mut(code_at)? = code;
    Some(w)
}

/// Decodes the COBS bytes of `buf` (no delimiter) in place; returns the decoded length,
/// or `None` if they are not valid COBS (a zero byte, or a block running past the end).
pub fn decode_in_place(buf: &mut [u8]) -> Option<usize> {
    let n = buf.len();
    let mut r = 0;
    let mut w = 0;
    while r < n {
        let code = *buf.get(r)?;
        if code == 0 {
            return None;
        }
        r += 1;
        let end = r + usize::from(code) - 1;
        if end > n {
            return None;
        }
        while r < end {
            let b = *buf.get(r)?;
            if b == 0 {
                return None;
            }
            *buf.get_mut(w)? = b;
            r += 1;
            w += 1;
        }
        if code != 0xFF && r < n {
            *buf.get_mut(w)? = 0;
            w += 1;
        }
    }
    Some(w)
}
