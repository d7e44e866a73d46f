//! Sets of DER indices as fixed-size bitsets: `u64` up to 64 DERs (the paper's sizes, as fast
//! as a machine word allows), [`Wide`] up to [`super::MAX_DERS`]. The searches are generic
//! over [`Bits`]; [`super::select`] picks the narrowest width that holds the problem.

use core::fmt::Debug;
use core::ops::{BitAnd, BitOr, BitXor, Not};

/// A set of indices `0 .. WIDTH`, bit `i` standing for DER index `i`. Copy, no heap.
pub(super) trait Bits:
    Copy
    + Eq
    + Ord
    + Debug
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + BitXor<Output = Self>
    + Not<Output = Self>
{
    /// How many indices a set holds.
    const WIDTH: usize;
    /// One `T` per index (the adjacency rows, the roots): an array, so that no search
    /// allocates.
    type Table<T: Copy>: AsRef<[T]> + AsMut<[T]>;

    /// The table with every entry `fill`.
    fn table<T: Copy>(fill: T) -> Self::Table<T>;
    const EMPTY: Self;
    /// `{i}`.
    fn bit(i: usize) -> Self;
    /// `{0, .., n - 1}`.
    fn below(n: usize) -> Self;
    /// `|self|`.
    fn count(self) -> u32;
    /// The lowest member; `WIDTH` for the empty set.
    fn first(self) -> usize;
    /// `self` without its lowest member.
    fn without_first(self) -> Self;

    fn is_empty(self) -> bool {
        self == Self::EMPTY
    }

    fn has(self, i: usize) -> bool {
        !(self & Self::bit(i)).is_empty()
    }

    /// `{first(self)}`, or empty.
    fn lowest(self) -> Self {
        self ^ self.without_first()
    }
}

impl Bits for u64 {
    const WIDTH: usize = 64;
    type Table<T: Copy> = [T; 64];

    fn table<T: Copy>(fill: T) -> [T; 64] {
        [fill; 64]
    }
    const EMPTY: u64 = 0;
    fn bit(i: usize) -> u64 {
        1 << i
    }
    fn below(n: usize) -> u64 {
        if n >= 64 { !0 } else { (1 << n) - 1 }
    }
    fn count(self) -> u32 {
        self.count_ones()
    }
    fn first(self) -> usize {
        self.trailing_zeros() as usize
    }
    fn without_first(self) -> u64 {
        self & self.wrapping_sub(1)
    }
}

/// Words of a [`Wide`] set.
const WORDS: usize = 4;

/// A set of up to 256 indices: word `w` holds indices `64 w .. 64 w + 63`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct Wide([u64; WORDS]);

impl Wide {
    fn zip(self, other: Wide, f: impl Fn(u64, u64) -> u64) -> Wide {
        Wide(core::array::from_fn(|w| f(self.0[w], other.0[w])))
    }
}

impl BitAnd for Wide {
    type Output = Wide;
    fn bitand(self, other: Wide) -> Wide {
        self.zip(other, |a, b| a & b)
    }
}

impl BitOr for Wide {
    type Output = Wide;
    fn bitor(self, other: Wide) -> Wide {
        self.zip(other, |a, b| a | b)
    }
}

impl BitXor for Wide {
    type Output = Wide;
    fn bitxor(self, other: Wide) -> Wide {
        self.zip(other, |a, b| a ^ b)
    }
}

impl Not for Wide {
    type Output = Wide;
    fn not(self) -> Wide {
        Wide(self.0.map(|a| !a))
    }
}

impl Bits for Wide {
    const WIDTH: usize = 64 * WORDS;
    type Table<T: Copy> = [T; 64 * WORDS];

    fn table<T: Copy>(fill: T) -> [T; 64 * WORDS] {
        [fill; 64 * WORDS]
    }
    const EMPTY: Wide = Wide([0; WORDS]);
    fn bit(i: usize) -> Wide {
        let mut s = Wide::EMPTY;
        s.0[i / 64] = 1 << (i % 64);
        s
    }
    fn below(n: usize) -> Wide {
        Wide(core::array::from_fn(|w| {
            <u64 as Bits>::below(n.saturating_sub(64 * w))
        }))
    }
    fn count(self) -> u32 {
        self.0.iter().map(|w| w.count_ones()).sum()
    }
    fn first(self) -> usize {
        self.0
            .iter()
            .position(|&w| w != 0)
            .map_or(Self::WIDTH, |w| {
                64 * w + self.0[w].trailing_zeros() as usize
            })
    }
    fn without_first(self) -> Wide {
        let mut s = self;
        if let Some(w) = s.0.iter_mut().find(|w| **w != 0) {
            *w &= *w - 1;
        }
        s
    }
}

/// Indices of the members of `set`, ascending.
pub(super) fn members<S: Bits>(mut set: S) -> impl Iterator<Item = usize> {
    core::iter::from_fn(move || {
        (!set.is_empty()).then(|| {
            let i = set.first();
            set = set.without_first();
            i
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same operations on both widths, on sets that fit in one word.
    #[test]
    fn wide_agrees_with_u64_below_64() {
        let sets: [u64; 5] = [0, 1, 0b1011_0100, 1 << 63, !0];
        let wide = |s: u64| Wide([s, 0, 0, 0]);
        for &a in &sets {
            assert_eq!(wide(a).count(), a.count());
            assert_eq!(wide(a).first(), if a == 0 { 256 } else { a.first() });
            assert_eq!(wide(a).without_first(), wide(a.without_first()));
            assert_eq!(wide(a).lowest(), wide(a.lowest()));
            assert!(members(wide(a)).eq(members(a)));
            for &b in &sets {
                assert_eq!(wide(a) & wide(b), wide(a & b));
                assert_eq!(wide(a) | wide(b), wide(a | b));
                assert_eq!(wide(a) ^ wide(b), wide(a ^ b));
            }
        }
        for n in [0, 1, 37, 64] {
            assert_eq!(Wide::below(n), wide(u64::below(n)));
        }
    }

    #[test]
    fn wide_reaches_index_255() {
        let s = Wide::bit(255) | Wide::bit(64) | Wide::bit(3);
        assert!(members(s).eq([3, 64, 255]));
        assert_eq!(s.count(), 3);
        assert!(s.has(64) && !s.has(65));
        assert_eq!((!Wide::EMPTY).count(), 256);
        assert_eq!(Wide::below(200).count(), 200);
        assert_eq!(Wide::below(256), !Wide::EMPTY);
        assert_eq!((Wide::below(130) & !Wide::below(129)), Wide::bit(129));
        assert_eq!(Wide::bit(200).lowest(), Wide::bit(200));
    }
}
