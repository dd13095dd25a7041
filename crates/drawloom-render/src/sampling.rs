//! Sampling: the random numbers of a path and the functions that turn them into choices.
//!
//! - [`PixelSampler`]: Owen-scrambled Sobol points over every dimension of a path. Four
//!   dimensions of the Sobol sequence (the first four of Joe and Kuo's direction numbers) are
//!   scrambled anew for each group of four dimensions a path uses, and the sample index is
//!   shuffled per group, so that the groups are independent of each other while each stays
//!   stratified (Burley 2020, "Practical hash-based Owen scrambling"). The pixel's own two
//!   dimensions take the index unshuffled: the first `n` points of a Sobol sequence cover the
//!   pixel evenly for every `n`, square or not. Everything comes from a hash of the pixel,
//!   the seed and the sample index: the same image on any thread count, and a progressive
//!   render's passes add up to the render with all their samples at once.
//! - Each path vertex takes [`DIMS_PER_VERTEX`] dimensions from a fixed offset (padded), each
//!   with a fixed use ([`VertexSamples`]), so a path that passes through a gap, or skips a
//!   light, does not shift the dimensions of the vertices after it. A 2-D draw takes the
//!   first two dimensions of a group of four, the pair that is a (0, 2)-sequence. Past [`SOBOL_VERTICES`] vertices the numbers come from a hash, as deep
//!   vertices carry little of the image.
//! - [`Pcg`] stays for what needs no stratification (the tests, scene generation).
//! - [`AliasTable`]: a discrete distribution sampled in constant time (Walker, Vose), for
//!   choosing lights in proportion to their power.

pub use drawloom_cloth::sampling::{Pcg, hash32, sample_cosine};
use glam::Vec3;

/// Dimensions each path vertex takes: light choice, pass-through, the light's two, the BSDF's
/// lobe, Russian roulette, the BSDF's two (two groups of four).
pub const DIMS_PER_VERTEX: u32 = 8;

/// Path vertices that draw from the Sobol sequence; deeper ones draw from a hash.
pub const SOBOL_VERTICES: u32 = 16;

/// The pixel's own dimensions (the film position) come first, in a group of their own.
const PIXEL_DIMS: u32 = 4;

/// Direction numbers of the first four Sobol dimensions, 32 bits each.
const SOBOL: [[u32; 32]; 4] = sobol_directions();

/// Direction numbers from the primitive polynomials and initial numbers of Joe and Kuo
/// (`new-joe-kuo-6.21201`, dimensions 2–4; dimension 1 is van der Corput's).
const fn sobol_directions() -> [[u32; 32]; 4] {
    // (degree s, coefficients a, initial m_1..m_s)
    const PARAMS: [(usize, u32, [u32; 3]); 3] =
        [(1, 0, [1, 0, 0]), (2, 1, [1, 3, 0]), (3, 1, [1, 3, 1])];
    let mut v = [[0u32; 32]; 4];
    let mut k = 0;
    while k < 32 {
        v[0][k] = 1 << (31 - k);
        k += 1;
    }
    let mut d = 0;
    while d < 3 {
        let (s, a, m) = PARAMS[d];
        let mut k = 0;
        while k < 32 {
            v[d + 1][k] = if k < s {
                m[k] << (31 - k)
            } else {
                let mut x = v[d + 1][k - s] ^ (v[d + 1][k - s] >> s);
                let mut i = 1;
                while i < s {
                    if (a >> (s - 1 - i)) & 1 == 1 {
                        x ^= v[d + 1][k - i];
                    }
                    i += 1;
                }
                x
            };
            k += 1;
        }
        d += 1;
    }
    v
}

/// For each dimension and each byte of an index, the XOR of the direction numbers its set
/// bits select: a point is then four lookups, not a loop over 32 bits.
const SOBOL_BYTES: [[[u32; 256]; 4]; 4] = sobol_bytes();

const fn sobol_bytes() -> [[[u32; 256]; 4]; 4] {
    let mut t = [[[0u32; 256]; 4]; 4];
    let mut d = 0;
    while d < 4 {
        let mut byte = 0;
        while byte < 4 {
            let mut v = 0;
            while v < 256 {
                let mut x = 0;
                let mut b = 0;
                while b < 8 {
                    if (v >> b) & 1 == 1 {
                        x ^= SOBOL[d][8 * byte + b];
                    }
                    b += 1;
                }
                t[d][byte][v] = x;
                v += 1;
            }
            byte += 1;
        }
        d += 1;
    }
    t
}

/// Point `index` of Sobol dimension `dim` (`< 4`), as 32 bits.
#[cfg(test)]
fn sobol(index: u32, dim: usize) -> u32 {
    let t = &SOBOL_BYTES[dim];
    let [b0, b1, b2, b3] = index.to_le_bytes();
    t[0][b0 as usize] ^ t[1][b1 as usize] ^ t[2][b2 as usize] ^ t[3][b3 as usize]
}

/// [`SOBOL_BYTES`] for the bit-reversed domain: entry `[dim][k][v]` is the reversed XOR that
/// byte `k` of a reversed index selects, so that `sobol_reversed(i.reverse_bits(), d) ==
/// sobol(i, d).reverse_bits()`. Owen scrambling works on reversed bits, so with this table a
/// point and its scrambled index never need reversing on the way in (x86-64 has no
/// instruction for it: each reversal is a dozen).
const SOBOL_BYTES_REVERSED: [[[u32; 256]; 4]; 4] = sobol_bytes_reversed();

const fn sobol_bytes_reversed() -> [[[u32; 256]; 4]; 4] {
    let mut t = [[[0u32; 256]; 4]; 4];
    let mut d = 0;
    while d < 4 {
        let mut k = 0;
        while k < 4 {
            let mut v = 0;
            while v < 256 {
                // Byte k of the reversed index is byte 3 − k of the index, its bits reversed.
                let byte = (v as u8).reverse_bits() as usize;
                t[d][k][v] = SOBOL_BYTES[d][3 - k][byte].reverse_bits();
                v += 1;
            }
            k += 1;
        }
        d += 1;
    }
    t
}

/// Point `reversed.reverse_bits()` of Sobol dimension `dim` (`< 4`), bit-reversed.
#[inline]
fn sobol_reversed(reversed: u32, dim: usize) -> u32 {
    let t = &SOBOL_BYTES_REVERSED[dim];
    let [b0, b1, b2, b3] = reversed.to_le_bytes();
    t[0][b0 as usize] ^ t[1][b1 as usize] ^ t[2][b2 as usize] ^ t[3][b3 as usize]
}

/// Two words hashed to one.
#[inline]
fn hash2(a: u32, b: u32) -> u32 {
    hash32(a ^ hash32(b).wrapping_add(0x9e37_79b9))
}

/// Owen scrambling by hashing (Laine and Karras's permutation, as Burley improves it), on
/// bit-reversed input, giving bit-reversed output: bits are flipped each by a hash of the bits
/// above it in the unreversed number (the carries of the multiplications run that way), which
/// is a random nested uniform scramble of the binary digits.
#[inline]
fn owen_scramble_reversed(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// 32 bits to `[0, 1)`.
#[inline]
fn to_unit(x: u32) -> f32 {
    // 24 bits: every value exactly representable, and below 1.
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// The random numbers of one sample of one pixel.
#[derive(Clone, Debug)]
pub struct PixelSampler {
    pixel: u32,
    index: u32,
    /// `index`, bit-reversed: what the scrambles take.
    index_reversed: u32,
    /// What depends on the pixel alone, hashed once for all its samples: the film position's
    /// two scramble seeds, and the seeds of the first vertex's two groups, which nearly every
    /// sample draws (eight hashes a sample, before).
    film_lanes: [u32; 2],
    first_vertex: [GroupSeeds; 2],
}

/// The seeds of one group of four dimensions: the shuffle of the sample index, and each
/// dimension's own scramble.
#[derive(Clone, Copy, Debug)]
struct GroupSeeds {
    shuffle: u32,
    lanes: [u32; 4],
}

impl GroupSeeds {
    /// Group `group`'s seeds in the pixel hashed to `pixel`.
    #[inline]
    fn new(pixel: u32, group: u32) -> GroupSeeds {
        let seed = hash2(pixel, group.wrapping_mul(0x68e3_1da4));
        GroupSeeds {
            shuffle: hash2(seed, 0xa511_e9b3),
            lanes: lane_seeds(seed),
        }
    }
}

/// The scramble seeds of a group's four dimensions, from the group's seed.
#[inline]
fn lane_seeds(seed: u32) -> [u32; 4] {
    std::array::from_fn(|d| hash2(seed, d as u32))
}

/// What one path vertex draws: the light to sample and a point on it, whether to pass
/// through a gap, the BSDF's lobe and direction, and Russian roulette.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexSamples {
    /// Which light.
    pub light_choice: f32,
    /// Where on it.
    pub light: [f32; 2],
    /// Straight through a gap or not.
    pub pass_through: f32,
    /// Which lobe of the BSDF.
    pub bsdf_lobe: f32,
    /// The direction within it.
    pub bsdf: [f32; 2],
    /// Whether the path goes on.
    pub roulette: f32,
}

impl PixelSampler {
    /// Sample `index` of the pixel at `(x, y)`, for `seed`.
    pub fn new(seed: u64, x: usize, y: usize, index: u32) -> PixelSampler {
        let s = hash2(seed as u32, (seed >> 32) as u32);
        let pixel = hash2(hash2(s, x as u32), y as u32);
        let [film_0, film_1, _, _] = lane_seeds(pixel);
        PixelSampler {
            pixel,
            index,
            index_reversed: index.reverse_bits(),
            film_lanes: [film_0, film_1],
            first_vertex: [
                GroupSeeds::new(pixel, FIRST_VERTEX_GROUP),
                GroupSeeds::new(pixel, FIRST_VERTEX_GROUP + 1),
            ],
        }
    }

    /// Sample `index` of the same pixel: what [`PixelSampler::new`] gives, without hashing
    /// the pixel again.
    #[inline]
    pub fn with_index(&self, index: u32) -> PixelSampler {
        PixelSampler {
            index,
            index_reversed: index.reverse_bits(),
            ..*self
        }
    }

    /// The film position within the pixel, in `[0, 1)²`: the first two Sobol dimensions
    /// with the index unshuffled, so that any number of samples covers the pixel evenly.
    pub fn pixel(&self) -> [f32; 2] {
        // A group of its own, seeded by the pixel; the last two lanes go unused.
        let point = |d| sobol_reversed(self.index_reversed, d);
        let [f0, f1] = self.film_lanes;
        let [a, b, _, _] = scramble([point(0), point(1), 0, 0], [f0, f1, 0, 0]);
        [a, b]
    }

    /// The numbers of path vertex `vertex` (0 at the camera ray's first hit), from a fixed
    /// offset whatever the vertices before it drew.
    pub fn vertex(&self, vertex: u32) -> VertexSamples {
        let group = (PIXEL_DIMS + vertex * DIMS_PER_VERTEX) / 4;
        // Each 2-D draw takes the first two dimensions of a group, the pair Sobol stratifies
        // jointly; the 1-D draws take the other two.
        let [
            light_u0,
            light_u1,
            light_choice,
            pass_through,
            bsdf_u0,
            bsdf_u1,
            bsdf_lobe,
            roulette,
        ] = self.two_groups(group);
        VertexSamples {
            light_choice,
            light: [light_u0, light_u1],
            pass_through,
            bsdf_lobe,
            bsdf: [bsdf_u0, bsdf_u1],
            roulette,
        }
    }

    /// Groups `group` and `group + 1` side by side: what two calls of [`PixelSampler::group`]
    /// give, with the last steps of all eight dimensions in one pass (one 8-lane vector each
    /// with AVX2).
    fn two_groups(&self, group: u32) -> [f32; 8] {
        if group + 1 >= SOBOL_GROUPS {
            let [a, b] = [self.group(group), self.group(group + 1)];
            return std::array::from_fn(|k| if k < 4 { a[k] } else { b[k - 4] });
        }
        let [a, b] = [self.group_seeds(group), self.group_seeds(group + 1)];
        let (first, second) = (self.group_points(&a), self.group_points(&b));
        let points = std::array::from_fn(|k| if k < 4 { first[k] } else { second[k - 4] });
        let lanes = std::array::from_fn(|k| if k < 4 { a.lanes[k] } else { b.lanes[k - 4] });
        scramble(points, lanes)
    }

    /// The four dimensions of group `group` (dimensions `4 group` to `4 group + 3`).
    fn group(&self, group: u32) -> [f32; 4] {
        let mut out = [0.0; 4];
        if group >= SOBOL_GROUPS {
            let h = hash2(hash2(self.pixel, self.index), group);
            for (d, v) in out.iter_mut().enumerate() {
                *v = to_unit(hash2(h, d as u32));
            }
            return out;
        }
        let seeds = self.group_seeds(group);
        scramble(self.group_points(&seeds), seeds.lanes)
    }

    /// Group `group`'s seeds: the sampler's own for the first vertex's two groups, hashed
    /// for the others.
    #[inline]
    fn group_seeds(&self, group: u32) -> GroupSeeds {
        match group.wrapping_sub(FIRST_VERTEX_GROUP) {
            k @ (0 | 1) => self.first_vertex[k as usize],
            _ => GroupSeeds::new(self.pixel, group),
        }
    }

    /// [`PixelSampler::pixel`] of samples `start` to `start + 7` of the pixel, the same
    /// bits: each film dimension's eight points scrambled in one pass (one 8-lane vector each
    /// with AVX2), where one sample at a time took a pass of four lanes for its two.
    pub fn pixels(&self, start: u32) -> [[f32; 2]; 8] {
        let reversed: [u32; 8] =
            std::array::from_fn(|k| start.wrapping_add(k as u32).reverse_bits());
        let [f0, f1] = self.film_lanes;
        let x = scramble(reversed.map(|r| sobol_reversed(r, 0)), [f0; 8]);
        let y = scramble(reversed.map(|r| sobol_reversed(r, 1)), [f1; 8]);
        std::array::from_fn(|k| [x[k], y[k]])
    }

    /// A Sobol group's four points, still bit-reversed and unscrambled.
    #[inline]
    fn group_points(&self, seeds: &GroupSeeds) -> [u32; 4] {
        // Each group sees the samples in its own order, so that its points pair with the
        // other groups' at random while keeping their own stratification.
        // The shuffled index, and each point, stay bit-reversed until the last step.
        let index = owen_scramble_reversed(self.index_reversed, seeds.shuffle);
        std::array::from_fn(|d| sobol_reversed(index, d))
    }
}

/// The first group of the first vertex's two, after the film position's.
const FIRST_VERTEX_GROUP: u32 = PIXEL_DIMS / 4;

/// The groups that draw from the Sobol sequence; the ones after draw from a hash.
const SOBOL_GROUPS: u32 = (PIXEL_DIMS + SOBOL_VERTICES * DIMS_PER_VERTEX) / 4;

/// The last steps of `N` dimensions, lane by lane with no branch, so that the compiler makes
/// vectors of them: each point's own scramble, seeded by `lane_seeds` (its group's
/// [`lane_seeds`]), then out of the reversed domain into `[0, 1)`.
#[inline(always)]
fn scramble_portable<const N: usize>(points: [u32; N], lane_seeds: [u32; N]) -> [f32; N] {
    let mut x = points;
    for l in 0..N {
        x[l] = owen_scramble_reversed(x[l], lane_seeds[l]);
    }
    let mut out = [0.0; N];
    for l in 0..N {
        out[l] = to_unit(x[l].reverse_bits());
    }
    out
}

/// [`scramble_portable`] with AVX2 where the processor has it (its 32-bit lane multiply and
/// byte shuffle make the hashes and the bit reversals one vector each, of eight lanes;
/// baseline x86-64 has neither). The same bits.
#[inline]
fn scramble<const N: usize>(points: [u32; N], lane_seeds: [u32; N]) -> [f32; N] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { scramble_avx2(points, lane_seeds) };
    }
    scramble_portable(points, lane_seeds)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn scramble_avx2<const N: usize>(points: [u32; N], lane_seeds: [u32; N]) -> [f32; N] {
    scramble_portable(points, lane_seeds)
}

/// A uniformly distributed direction on the unit sphere.
#[inline]
pub fn sample_sphere(u: [f32; 2]) -> Vec3 {
    let z = 1.0 - 2.0 * u[0];
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin, cos) = (2.0 * std::f32::consts::PI * u[1]).sin_cos();
    Vec3::new(r * cos, r * sin, z)
}

/// The power heuristic (β = 2) of multiple importance sampling, for the strategy of density
/// `a` against one of density `b`.
#[inline]
pub fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 { a2 / (a2 + b2) } else { 0.0 }
}

/// A discrete distribution over `n` items sampled in constant time: each of `n` equal bins
/// holds its own item with probability `keep` and otherwise an alias.
#[derive(Clone, Debug)]
pub struct AliasTable {
    bins: Vec<(f32, u32)>,
    pmf: Vec<f32>,
}

impl AliasTable {
    /// The distribution in proportion to `weights` (negative and non-finite ones taken as
    /// zero); `None` when nothing has weight.
    pub fn new(weights: &[f32]) -> Option<AliasTable> {
        let clean: Vec<f64> = weights
            .iter()
            .map(|&w| {
                if w.is_finite() && w > 0.0 {
                    f64::from(w)
                } else {
                    0.0
                }
            })
            .collect();
        let total: f64 = clean.iter().sum();
        if total <= 0.0 || clean.is_empty() {
            return None;
        }
        let n = clean.len();
        let pmf: Vec<f32> = clean.iter().map(|&w| (w / total) as f32).collect();
        // Vose's method: scaled weights, small ones filled from large ones.
        let mut scaled: Vec<f64> = clean.iter().map(|&w| w / total * n as f64).collect();
        let mut bins = vec![(1.0f32, 0u32); n];
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            bins[s] = (scaled[s] as f32, l as u32);
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left holds itself (rounding leaves some near 1).
        for i in small.into_iter().chain(large) {
            bins[i] = (1.0, i as u32);
        }
        Some(AliasTable { bins, pmf })
    }

    /// The item for `u ∈ [0, 1)`, and its probability.
    #[inline]
    pub fn sample(&self, u: f32) -> (usize, f32) {
        let n = self.bins.len();
        let x = u.clamp(0.0, 1.0 - f32::EPSILON) * n as f32;
        let bin = drawloom_weave::fastmath::index(x).min(n - 1);
        let (keep, alias) = self.bins[bin];
        let item = if x - (bin as f32) < keep {
            bin
        } else {
            alias as usize
        };
        (item, self.pmf[item])
    }

    /// The probability of item `i`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf.get(i).copied().unwrap_or(0.0)
    }

    /// How many items.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// Whether there are none (never: a table is made only of some weight).
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }
}

/// The pixel filter. Samples are drawn where the filter weighs (filter importance sampling),
/// so each pixel is the plain mean of its own samples and stays independent of its
/// neighbours: determinism and parallelism come for free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Uniform over the pixel.
    Box,
    /// A Gaussian of standard deviation `sigma` pixels, truncated at 3σ.
    Gaussian {
        /// Standard deviation in pixels.
        sigma: f32,
    },
}

impl Filter {
    /// The offset from the pixel's centre of a sample drawn with `(jx, jy)` in `[0, 1)²`.
    #[inline]
    pub fn offset(self, jx: f32, jy: f32) -> (f32, f32) {
        match self {
            Filter::Box => (jx - 0.5, jy - 0.5),
            Filter::Gaussian { sigma } => {
                // Box–Muller on the stratified pair, the radius clamped to 3σ (the tail
                // beyond holds 1 % of the weight).
                let r = sigma * (-2.0 * (1.0 - jx).max(1e-12).ln()).sqrt();
                let r = r.min(3.0 * sigma);
                let phi = 2.0 * std::f32::consts::PI * jy;
                (r * phi.cos(), r * phi.sin())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reversed-domain table is the sequence reversed, bit for bit.
    #[test]
    fn the_reversed_tables_are_the_sequence_reversed() {
        let mut rng = Pcg::new(3);
        for _ in 0..10_000 {
            let i = rng.next_u32();
            for d in 0..4 {
                assert_eq!(
                    sobol_reversed(i.reverse_bits(), d),
                    sobol(i, d).reverse_bits()
                );
            }
        }
        // The first points, by the definition: bit k of the index XORs direction number k.
        for i in 0..1024u32 {
            for (d, numbers) in SOBOL.iter().enumerate() {
                let direct = (0..32)
                    .filter(|k| i >> k & 1 == 1)
                    .fold(0, |x, k| x ^ numbers[k]);
                assert_eq!(sobol(i, d), direct);
            }
        }
    }

    /// The four scrambles at once, with AVX2 where this processor has it, give the bits of one
    /// at a time.
    #[test]
    fn the_fast_scramble_gives_the_portable_bits() {
        let mut rng = Pcg::new(8);
        for _ in 0..10_000 {
            let points = [0; 4].map(|_: u32| rng.next_u32());
            let seed = rng.next_u32();
            let one_by_one: [f32; 4] = std::array::from_fn(|d| {
                to_unit(owen_scramble_reversed(points[d], hash2(seed, d as u32)).reverse_bits())
            });
            let fast = scramble(points, lane_seeds(seed));
            assert_eq!(fast.map(f32::to_bits), one_by_one.map(f32::to_bits));
            assert_eq!(scramble_portable(points, lane_seeds(seed)), one_by_one);
            let other = [0; 4].map(|_: u32| rng.next_u32());
            let second = rng.next_u32();
            let eight: [u32; 8] =
                std::array::from_fn(|k| if k < 4 { points[k] } else { other[k - 4] });
            let (a, b) = (lane_seeds(seed), lane_seeds(second));
            let lanes: [u32; 8] = std::array::from_fn(|k| if k < 4 { a[k] } else { b[k - 4] });
            let both = scramble(eight, lanes);
            let portable = scramble_portable(eight, lanes);
            let apart = [scramble(points, a), scramble(other, b)].concat();
            assert_eq!(
                both.map(f32::to_bits).to_vec(),
                apart.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(portable.to_vec(), apart);
        }
    }

    /// A vertex's numbers are its two groups', whether drawn together or one by one, from the
    /// Sobol groups to the hashed ones past them.
    #[test]
    fn a_vertex_draws_its_two_groups() {
        let pixel = PixelSampler::new(7, 3, 5, 0);
        for index in [0, 1, 5, 1000] {
            let sampler = pixel.with_index(index);
            for vertex in [0, 1, SOBOL_VERTICES - 1, SOBOL_VERTICES, SOBOL_VERTICES + 3] {
                let v = sampler.vertex(vertex);
                let group = (PIXEL_DIMS + vertex * DIMS_PER_VERTEX) / 4;
                let [a, b] = [sampler.group(group), sampler.group(group + 1)];
                assert_eq!(
                    [v.light[0], v.light[1], v.light_choice, v.pass_through],
                    a,
                    "vertex {vertex}"
                );
                assert_eq!(
                    [v.bsdf[0], v.bsdf[1], v.bsdf_lobe, v.roulette],
                    b,
                    "vertex {vertex}"
                );
            }
        }
    }

    /// The first two dimensions are a (0, 2)-sequence: every power-of-two prefix puts one
    /// point in each elementary interval.
    #[test]
    fn sobol_pairs_are_stratified() {
        for m in 1..=10u32 {
            let n = 1u32 << m;
            for split in 0..=m {
                let (cx, cy) = (1u32 << split, 1u32 << (m - split));
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let x = ((u64::from(sobol(i, 0)) * u64::from(cx)) >> 32) as u32;
                    let y = ((u64::from(sobol(i, 1)) * u64::from(cy)) >> 32) as u32;
                    let cell = (y * cx + x) as usize;
                    assert!(!seen[cell], "{n} points, {cx}×{cy} boxes");
                    seen[cell] = true;
                }
            }
        }
    }

    /// Scrambling keeps the stratification of the pixel's pair and of each vertex's 2-D
    /// draws, and every dimension of a sample is uniform.
    #[test]
    fn scrambled_samples_are_stratified_and_uniform() {
        let n = 256;
        let mut cells = vec![[0u32; 16]; 1 + 2 * 5];
        let mut sums = vec![0.0f64; 8 * 5];
        let cell = |[x, y]: [f32; 2]| (y * 4.0) as usize * 4 + (x * 4.0) as usize;
        for i in 0..n {
            let s = PixelSampler::new(7, 3, 5, i);
            cells[0][cell(s.pixel())] += 1;
            for k in 0..5 {
                let v = s.vertex(k);
                cells[1 + 2 * k as usize][cell(v.light)] += 1;
                cells[2 + 2 * k as usize][cell(v.bsdf)] += 1;
                let values = [
                    v.light_choice,
                    v.light[0],
                    v.light[1],
                    v.pass_through,
                    v.bsdf_lobe,
                    v.bsdf[0],
                    v.bsdf[1],
                    v.roulette,
                ];
                for (j, x) in values.into_iter().enumerate() {
                    assert!((0.0..1.0).contains(&x));
                    sums[8 * k as usize + j] += f64::from(x);
                }
            }
        }
        for c in &cells {
            assert!(c.iter().all(|&c| c == n / 16), "{c:?}");
        }
        for (d, sum) in sums.iter().enumerate() {
            let mean = sum / f64::from(n);
            assert!((mean - 0.5).abs() < 0.02, "dimension {d}: mean {mean}");
        }
    }

    /// Every count of samples, not only squares and powers of two, spreads them over the
    /// pixel: each eighth of it, across and down, holds its share to within the sequence's
    /// logarithmic discrepancy.
    #[test]
    fn every_count_spreads_over_the_pixel() {
        for seed in [0u64, 7] {
            let points: Vec<[f32; 2]> = (0..300)
                .map(|i| PixelSampler::new(seed, 4, 9, i).pixel())
                .collect();
            for n in 1..=points.len() {
                let slack = 2.0 + (n as f32).log2();
                for axis in 0..2 {
                    for strip in 0..8 {
                        let (lo, hi) = (strip as f32 / 8.0, (strip + 1) as f32 / 8.0);
                        let count = points[..n]
                            .iter()
                            .filter(|p| (lo..hi).contains(&p[axis]))
                            .count() as f32;
                        assert!(
                            (count - n as f32 / 8.0).abs() <= slack,
                            "{n} samples: {count} in eighth {strip} of axis {axis}"
                        );
                    }
                }
            }
        }
    }

    /// Eight film positions at once are the ones drawn one by one, bit for bit.
    #[test]
    fn eight_film_positions_at_once_are_each_alone() {
        let pixel = PixelSampler::new(7, 13, 21, 0);
        for start in [0u32, 1, 8, 64, 1000, 4095, u32::MAX - 3] {
            let together = pixel.pixels(start);
            for (k, got) in together.iter().enumerate() {
                let alone = pixel.with_index(start.wrapping_add(k as u32)).pixel();
                assert_eq!(
                    got.map(f32::to_bits),
                    alone.map(f32::to_bits),
                    "sample {start} + {k}"
                );
            }
        }
    }

    /// Different pixels and seeds see different points.
    #[test]
    fn pixels_and_seeds_differ() {
        let at = |seed, x, y| PixelSampler::new(seed, x, y, 0).pixel();
        assert_ne!(at(0, 0, 0), at(0, 1, 0));
        assert_ne!(at(0, 0, 0), at(0, 0, 1));
        assert_ne!(at(0, 0, 0), at(1, 0, 0));
        // Another sample of the same pixel, from its first: the numbers a new one gives.
        let first = PixelSampler::new(3, 5, 7, 0);
        for i in [1, 2, 17, 1000] {
            let (a, b) = (first.with_index(i), PixelSampler::new(3, 5, 7, i));
            assert_eq!(a.pixel(), b.pixel());
            assert_eq!(a.vertex(2), b.vertex(2));
        }
    }

    #[test]
    fn alias_table_draws_in_proportion() {
        let weights = [1.0, 0.0, 3.0, 0.5, 5.5];
        let table = AliasTable::new(&weights).unwrap();
        let n = 100_000;
        let mut counts = [0usize; 5];
        for k in 0..n {
            let (i, p) = table.sample((k as f32 + 0.5) / n as f32);
            assert!((p - weights[i] / 10.0).abs() < 1e-6);
            counts[i] += 1;
        }
        for (c, w) in counts.iter().zip(weights) {
            assert!((*c as f32 / n as f32 - w / 10.0).abs() < 1e-3, "{counts:?}");
        }
        assert!(AliasTable::new(&[0.0, f32::NAN]).is_none());
    }
}
