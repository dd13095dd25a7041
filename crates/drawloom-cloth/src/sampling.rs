//! Random numbers and the sampling of directions that the BSDFs and the renderer share: one
//! home for the generator the renderer draws with and the cloth's tests use.

use glam::Vec3;

/// A small deterministic generator (PCG-XSH-RR 32).
#[derive(Clone, Debug)]
pub struct Pcg(u64);

impl Pcg {
    /// Seeded generator.
    pub fn new(seed: u64) -> Pcg {
        let mut p = Pcg(seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1));
        p.next_u32();
        p
    }

    /// Next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 / (1u32 << 24) as f32
    }
}

/// Cosine-weighted direction on the upper hemisphere (concentric disk mapping).
#[inline]
pub fn sample_cosine(u: [f32; 2]) -> Vec3 {
    let (a, b) = (2.0 * u[0] - 1.0, 2.0 * u[1] - 1.0);
    let (r, phi) = if a == 0.0 && b == 0.0 {
        (0.0, 0.0)
    } else if a.abs() > b.abs() {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (
            b,
            std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b),
        )
    };
    let (x, y) = (r * phi.cos(), r * phi.sin());
    Vec3::new(x, y, (1.0 - x * x - y * y).max(0.0).sqrt())
}

/// A 32-bit integer hash with a good avalanche (every input bit moves every output bit):
/// deterministic numbers without a generator's state, for the stray fibres and the
/// renderer's samples.
#[inline]
pub fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}
