//! Exact unsigned 32-bit division by a run-time constant as one multiplication and a shift
//! (Granlund–Montgomery, round-up variant): the search decodes a state id and a cell index per
//! expansion, and a hardware `div` there sits on the loop's critical path (the successors'
//! block address, hence their cache miss, waits for it).

/// Divides `u32` values by a fixed non-zero divisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DivU32 {
    d: u32,
    m: u64,
    k: u32,
}

impl DivU32 {
    /// A divider by `d` (a `d` of 0 is treated as 1).
    pub fn new(d: u32) -> Self {
        let d = d.max(1);
        // k = 32 + ⌈log2 d⌉ and m = ⌈2^k / d⌉ < 2^33: then m·d − 2^k < d ≤ 2^(k−32), so the
        // error n·(m·d − 2^k)/(d·2^k) stays below 1/d for every n < 2^32 and the floor is exact.
        let k = 32 + (32 - (d - 1).leading_zeros());
        let m = (1u128 << k).div_ceil(u128::from(d)) as u64;
        DivU32 { d, m, k }
    }

    /// `(n / d, n % d)`.
    #[inline]
    pub fn div_rem(self, n: u32) -> (u32, u32) {
        let q = ((u128::from(n) * u128::from(self.m)) >> self.k) as u32;
        (q, n - q * self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_hardware_division() {
        let divisors = [1u32, 2, 3, 7, 8, 9, 12, 13, 257, 412, 457, 1000, 65_537, u32::MAX];
        let mut n = 0x9E37_79B9u32;
        for d in divisors {
            let div = DivU32::new(d);
            for x in [0, 1, d - 1, d, d.wrapping_add(1), u32::MAX - 1, u32::MAX] {
                assert_eq!(div.div_rem(x), (x / d, x % d), "{x} / {d}");
            }
            for _ in 0..20_000 {
                n ^= n << 13;
                n ^= n >> 17;
                n ^= n << 5;
                assert_eq!(div.div_rem(n), (n / d, n % d), "{n} / {d}");
            }
        }
    }
}
