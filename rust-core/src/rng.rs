//! Deterministic randomness for simulation and synthesis: SplitMix64 (Steele, Lea & Flood 2014) as a stream
//! ([`Rng`], with Box–Muller normals) and as a stateless hash of integer words, so a value
//! depends only on its seed and coordinates, never on thread scheduling.

use std::f64::consts::TAU;

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function: a bijective 64-bit mix.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hashes a sequence of words, order-sensitively.
pub(crate) fn hash(words: &[u64]) -> u64 {
    words
        .iter()
        .fold(GOLDEN, |h, &w| mix(h ^ mix(w.wrapping_add(GOLDEN))))
}

/// A hash mapped to `[-1, 1)`.
pub(crate) fn hash_signed(words: &[u64]) -> f64 {
    unit(hash(words)) * 2.0 - 1.0
}

pub(crate) fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A small deterministic generator (SplitMix64) with Box–Muller normal deviates.
#[derive(Debug, Clone)]
pub struct Rng {
    state: u64,
    spare_normal: Option<f64>,
}

impl Rng {
    /// A stream seeded with `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng {
            state: seed,
            spare_normal: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        unit(self.next_u64())
    }

    /// Uniform in `[low, high)`.
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next_f64()
    }

    /// Standard normal deviate (Box–Muller; the second deviate of each pair is kept).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let radius = (-2.0 * (1.0 - self.next_f64()).ln()).sqrt(); // 1 − u ∈ (0, 1]
        let angle = TAU * self.next_f64();
        self.spare_normal = Some(radius * angle.sin());
        radius * angle.cos()
    }
}
