//! Serde for `[T; N]` with a const-generic `N` as a tuple: `N` elements, no length
//! prefix (serde's own impls cover only concrete sizes).

use core::fmt;
use core::marker::PhantomData;

use serde::de::{Deserialize, Error as _, SeqAccess, Visitor};
use serde::ser::{Serialize, SerializeTuple};
use serde::{Deserializer, Serializer};

/// `#[serde(with = "crate::array")]` for `[T; N]` (`f32`, `u64`, …).
pub fn serialize<S: Serializer, T: Serialize, const N: usize>(
    v: &[T; N],
    s: S,
) -> Result<S::Ok, S::Error> {
    let mut t = s.serialize_tuple(N)?;
    for x in v {
        t.serialize_element(x)?;
    }
    t.end()
}

struct ArrayVisitor<T, const N: usize>(PhantomData<[T; N]>);

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Visitor<'de>
    for ArrayVisitor<T, N>
{
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let mut out = [T::default(); N];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(i, &self))?;
        }
        Ok(out)
    }
}

/// See [`serialize`].
pub fn deserialize<
    'de,
    D: Deserializer<'de>,
    T: Deserialize<'de> + Copy + Default,
    const N: usize,
>(
    d: D,
) -> Result<[T; N], D::Error> {
    d.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
}
