//! The simulator's random draws: one seeded stream for everything that happens over time
//! (scatter, centering, probe noise), and position-keyed draws for properties of the set-up
//! that must not change between visits (marker heights).

use nalgebra::{Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The time-ordered random stream: the same seed and the same call order give the same draws.
pub struct Noise {
    rng: ChaCha8Rng,
}

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One draw of N(0, σ²).
    pub fn normal(&mut self, sigma: f64) -> f64 {
        let z: f64 = StandardNormal.sample(&mut self.rng);
        sigma * z
    }

    /// A vector of independent N(0, σ²) components, σ per axis.
    pub fn normal3(&mut self, sigma: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.normal(sigma.x),
            self.normal(sigma.y),
            self.normal(sigma.z),
        )
    }
}

/// A standard normal draw that depends only on the seed and a position (rounded to 0.1 mm):
/// used for marker height differences, which belong to the marker, not to the visit.
pub fn standard_normal_at(seed: u64, user_xy: &Vector2<f64>) -> f64 {
    // Rounded to whole tenths of a millimetre, so a position maps to one stable integer key.
    let qx = (user_xy.x * 10.0).round() as i64 as u64;
    let qy = (user_xy.y * 10.0).round() as i64 as u64;
    let key = seed
        ^ qx.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ qy.wrapping_mul(0xC2B2_AE3D_27D4_EB4F).rotate_left(31);
    let mut rng = ChaCha8Rng::seed_from_u64(key);
    StandardNormal.sample(&mut rng)
}
