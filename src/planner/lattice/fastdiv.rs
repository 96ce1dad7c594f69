//! Division of `u32`s by a divisor fixed at run time with two multiplications instead of a
//! `div` instruction (Lemire, Kaser & Kurz, "Faster remainder by direct computation", 2019):
//! with `M = ⌈2^64 / d⌉`, `⌊x / d⌋ = ⌊M·x / 2^64⌋` for every 32-bit `x`. The search decodes a
//! state id into cell and level, and a cell into row and column, once per expansion; those two
//! divisions sit on the path to every successor's memory address.

/// A fixed divisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Divisor {
    d: u32,
    /// `⌈2^64 / d⌉`; unused for `d = 1` (it would be 2^64).
    m: u64,
}

impl Divisor {
    /// The divisor `d` (at least 1; 0 is taken as 1).
    pub fn new(d: u32) -> Self {
        let d = d.max(1);
        Divisor { d, m: if d == 1 { 0 } else { u64::MAX / u64::from(d) + 1 } }
    }

    /// `(x / d, x % d)`.
    #[inline]
    pub fn div_rem(self, x: u32) -> (u32, u32) {
        if self.d == 1 {
            return (x, 0);
        }
        let q = ((u128::from(self.m) * u128::from(x)) >> 64) as u32;
        (q, x - q * self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_hardware_division() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u32
        };
        let divisors = [1, 2, 3, 5, 7, 8, 9, 10, 12, 255, 256, 457, 641, 65_535, 1 << 31, u32::MAX];
        for &d in &divisors {
            let div = Divisor::new(d);
            let edge =
                [0, 1, d - 1, d, d.wrapping_add(1), u32::MAX, u32::MAX - 1, u32::MAX / d * d];
            for v in edge.into_iter().chain((0..20_000).map(|_| next())) {
                assert_eq!(div.div_rem(v), (v / d, v % d), "{v} / {d}");
            }
        }
        for _ in 0..20_000 {
            let d = next().max(1);
            let v = next();
            assert_eq!(Divisor::new(d).div_rem(v), (v / d, v % d), "{v} / {d}");
        }
    }
}
