//! Seeded random numbers for the disturbances: independent streams derived from one seed.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// SplitMix64 finaliser: decorrelates `seed` and a stream number into a sub-seed.
pub fn sub_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A deterministic random stream with a standard-normal sampler.
#[derive(Debug, Clone)]
pub struct NoiseStream {
    rng: SmallRng,
    spare: Option<f64>,
}

impl NoiseStream {
    /// Stream number `stream` of `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        Self { rng: SmallRng::seed_from_u64(sub_seed(seed, stream)), spare: None }
    }

    /// A standard-normal sample (Box–Muller; the second of each pair is kept for the next call).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1: f64 = self.rng.r#gen::<f64>().max(1e-300);
        let u2: f64 = self.rng.r#gen::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// A uniform sample in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        self.rng.r#gen::<f64>()
    }
}

/// A first-order Gauss–Markov process with exact discretisation for a fixed step.
#[derive(Debug, Clone, Copy)]
pub struct GaussMarkov {
    decay: f64,
    drive: f64,
    /// Current value (same unit as the standard deviation).
    pub value: f64,
}

impl GaussMarkov {
    /// Stationary standard deviation `std`, correlation time `tau_s`, step `dt_s`.
    pub fn new(std: f64, tau_s: f64, dt_s: f64) -> Self {
        let decay = (-dt_s / tau_s.max(1e-6)).exp();
        Self { decay, drive: std * (1.0 - decay * decay).sqrt(), value: 0.0 }
    }

    /// Changes the stationary standard deviation to `std` (the current value is kept and
    /// relaxes to the new spread within the correlation time).
    pub fn set_std(&mut self, std: f64) {
        self.drive = std * (1.0 - self.decay * self.decay).sqrt();
    }

    /// Advances one step using `stream`.
    #[inline]
    pub fn advance(&mut self, stream: &mut NoiseStream) -> f64 {
        self.value = self.value * self.decay + self.drive * stream.normal();
        self.value
    }
}
