//! Facet distributions of thread populations, and the tables built from them.
//!
//! ## The cylindrical Gaussian (paper §4.2, after Ashikhmin et al. 2000)
//!
//! The facets of a thread are spread evenly *around* its axis (the paper's `σ_y = ∞`) and fall
//! off as a Gaussian of their angle `β` out of the plane normal to the axis, of width `σ` (the
//! paper's `σ_x`). With `h` written as `(sin β, cos β sin γ, cos β cos γ)` in the frame (axis,
//! across, normal), the solid angle is `cos β dβ dγ` and
//!
//! ```text
//! D(h) = K exp(−β² / 2σ²),   K = 1 / (π ∫ exp(−β²/2σ²) cos β dβ),   ∫_{H+} D dω = 1.
//! ```
//!
//! ## What is tabulated, once per `σ`
//!
//! - `⟨h·n⟩ = ∫ D (h·n) dω`, which normalises the Cook–Torrance lobe of eq. 5 (`D / ⟨h·n⟩`
//!   as its distribution, with its `min(1, …)` masking), used about the fibre direction;
//! - that lobe's directional albedo for `F = 1` and for the `(1 − cos)⁵` part of Schlick's
//!   Fresnel, so the albedo for any base reflectance is `F0 (E₁ − E₅) + E₅`;
//! - the inverse CDF of `β` for sampling half vectors. Sampling draws `γ` uniformly and `β`
//!   from a 256-bin piecewise-constant density; [`Population::pdf_h`] is that density exactly,
//!   so the sampler passes a χ² test against its own pdf while the BSDF keeps the true `D`.

use std::f32::consts::{FRAC_PI_2, PI};

use drawloom_weave::fastmath;
use glam::Vec3;

use crate::simd::table_index;

pub(crate) const BETA_BINS: usize = 256;
pub(crate) const TAB_COS: usize = 24;
pub(crate) const TAB_PHI: usize = 9;
const QUAD: usize = 48;
pub(crate) const D_TABLE: usize = 1024;

#[inline]
fn k_value(k: f32, beta: f32, sigma: f32) -> f32 {
    k * (-beta * beta / (2.0 * sigma * sigma)).exp()
}

/// Schlick's Fresnel weight `(1 − c)⁵`.
#[inline(always)]
pub fn schlick_weight(c: f32) -> f32 {
    let m = (1.0 - c).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// Schlick's Fresnel with base reflectance `f0` (per channel).
#[inline(always)]
pub fn schlick(f0: Vec3, c: f32) -> Vec3 {
    let w = schlick_weight(c);
    f0 + (Vec3::ONE - f0) * w
}

/// A table of `N` values over the upper hemisphere of directions, indexed by `cos θ` and by
/// the sine of the azimuth to an axis folded into `[0, 1]` (every quantity here is symmetric in
/// both signs; the sine needs no `atan2` at lookup).
#[derive(Clone, Debug)]
pub struct HemiTable<const N: usize> {
    v: Vec<[f32; N]>, // TAB_COS × TAB_PHI
}

impl<const N: usize> HemiTable<N> {
    fn build(f: impl Fn(Vec3) -> [f32; N]) -> HemiTable<N> {
        let mut v = Vec::with_capacity(TAB_COS * TAB_PHI);
        for ci in 0..TAB_COS {
            let c = (ci as f32 / (TAB_COS - 1) as f32).max(1e-3);
            let s = (1.0 - c * c).max(0.0).sqrt();
            for pi in 0..TAB_PHI {
                let sp = pi as f32 / (TAB_PHI - 1) as f32;
                let cp = (1.0 - sp * sp).max(0.0).sqrt();
                v.push(f(Vec3::new(s * cp, s * sp, c)));
            }
        }
        HemiTable { v }
    }

    /// Bilinear lookup for a direction `w` given in the (axis, across, normal) frame.
    #[inline(always)]
    pub fn at(&self, w: Vec3) -> [f32; N] {
        let p = HemiPoint::of(w);
        self.at_point(p.c0, p.fc, p.sin_y)
    }

    /// Bilinear lookup at a precomputed elevation cell (`c0`, `fc`) and azimuth sine.
    #[inline(always)]
    pub fn at_point(&self, c0: usize, fc: f32, sp: f32) -> [f32; N] {
        let (p0, fp) = split(sp * (TAB_PHI - 1) as f32, TAB_PHI);
        let at = |i: usize, j: usize| &self.v[i * TAB_PHI + j];
        let (a, b, cc, d) = (
            at(c0, p0),
            at(c0, p0 + 1),
            at(c0 + 1, p0),
            at(c0 + 1, p0 + 1),
        );
        let mut out = [0.0; N];
        for k in 0..N {
            let lo = a[k] * (1.0 - fp) + b[k] * fp;
            let hi = cc[k] * (1.0 - fp) + d[k] * fp;
            out[k] = lo * (1.0 - fc) + hi * fc;
        }
        out
    }

    /// The cosine-weighted hemispherical mean of channel `k`, `(1/π) ∫ T(w) cos θ dω`, of the
    /// table as looked up.
    fn cosine_mean(&self, k: usize) -> f32 {
        let n = 48;
        let mut sum = 0.0;
        for i in 0..n {
            let mu = (i as f32 + 0.5) / n as f32;
            let s = (1.0 - mu * mu).sqrt();
            for j in 0..n {
                let phi = (j as f32 + 0.5) / n as f32 * FRAC_PI_2;
                sum += self.at(Vec3::new(s * phi.cos(), s * phi.sin(), mu))[k] * mu;
            }
        }
        // (1/π) ∫∫ T μ dμ dφ over φ ∈ [0, 2π] = 2 · mean(T μ) over the unit square.
        2.0 * sum / (n * n) as f32
    }
}

/// A direction's table coordinates, computed once and used for both populations (whose
/// frames differ by exchanging `x` and `y`).
#[derive(Clone, Copy, Debug)]
pub struct HemiPoint {
    c0: usize,
    fc: f32,
    /// `|w.y| / |w_xy|`: the azimuth sine to the `x` axis.
    pub sin_y: f32,
}

impl HemiPoint {
    /// The coordinates of `w` (upper hemisphere).
    #[inline(always)]
    pub fn of(w: Vec3) -> HemiPoint {
        let (c0, fc) = split(w.z.clamp(0.0, 1.0) * (TAB_COS - 1) as f32, TAB_COS);
        let h2 = w.x * w.x + w.y * w.y;
        let sin_y = if h2 > 1e-24 {
            w.y.abs() / h2.sqrt()
        } else {
            0.0
        };
        HemiPoint { c0, fc, sin_y }
    }
}

/// Cell and fraction of `x ∈ [0, n − 1]` on a grid of `n ≥ 2` points (NaN and what lies
/// outside go to the nearest end).
#[inline(always)]
fn split(x: f32, n: usize) -> (usize, f32) {
    let (i, t) = cell_of(x.max(0.0).min((n - 1) as f32));
    if i > n - 2 { (n - 2, 1.0) } else { (i, t) }
}

/// The grid cell of a coordinate `0 ≤ v < 2²¹` and the fraction across it, with no conversion
/// between floats and integers (a lookup's dearest instructions): `v − ½ + 1.5 · 2²³` rounds to
/// a whole number, whose low mantissa bits count from the offset. A whole `v` may come out as
/// the cell below with fraction 1, which interpolates to the same value.
#[inline(always)]
pub(crate) fn cell_of(v: f32) -> (usize, f32) {
    const OFFSET: f32 = 12_582_912.0;
    let r = (v - 0.5) + OFFSET;
    let i = r.to_bits().wrapping_sub(OFFSET.to_bits()) as usize;
    (i, v - (r - OFFSET))
}

/// One thread population's facet distribution and everything tabulated from it.
#[derive(Clone, Debug)]
pub struct Population {
    /// Width of the Gaussian, radians.
    pub sigma: f32,
    k: f32,
    /// `⟨h·n⟩`.
    pub mean_cos: f32,
    /// `1 / ⟨h·n⟩`, what the lobe multiplies by.
    inv_mean_cos: f32,
    /// `D` over `|h·axis|`, for lookups without `asin` and `exp`.
    d_table: Box<[f32; D_TABLE + 1]>,
    /// The Cook–Torrance lobe's albedo for `F = 1` and `F = (1 − cos)⁵`.
    ct: HemiTable<2>,
    ct_mean: (f32, f32),
    /// Piecewise-constant sampling density of `β`: cumulative mass at bin edges.
    cdf: Vec<f32>,
}

impl Population {
    /// Build the tables for a Gaussian of width `sigma` radians (clamped to `[0.02, 1.5]`).
    pub fn new(sigma: f32) -> Population {
        let sigma = sigma.clamp(0.02, 1.5);
        let weight = |b: f32| (-b * b / (2.0 * sigma * sigma)).exp();
        // Quadrature in β fine enough for the narrowest σ.
        let nb = 512;
        let db = PI / nb as f32;
        let (mut z, mut c2) = (0.0f32, 0.0f32);
        for i in 0..nb {
            let b = -FRAC_PI_2 + (i as f32 + 0.5) * db;
            z += weight(b) * b.cos() * db;
            c2 += weight(b) * b.cos() * b.cos() * db;
        }
        let k = 1.0 / (PI * z);
        let mean_cos = k * c2 * 2.0;
        // Sampling CDF over β: bins of equal width, mass ∫ w cos β over each.
        let mut cdf = Vec::with_capacity(BETA_BINS + 1);
        cdf.push(0.0);
        let sub = 8;
        let bw = PI / BETA_BINS as f32;
        for i in 0..BETA_BINS {
            let mut m = 0.0;
            for s in 0..sub {
                let b = -FRAC_PI_2 + (i as f32 + (s as f32 + 0.5) / sub as f32) * bw;
                m += weight(b) * b.cos();
            }
            let last = *cdf.last().expect("a first entry");
            cdf.push(last + m);
        }
        let total = *cdf.last().expect("entries");
        cdf.iter_mut().for_each(|c| *c /= total);

        let mut pop = Population {
            sigma,
            k,
            mean_cos,
            inv_mean_cos: 1.0 / mean_cos,
            d_table: Box::new([0.0; D_TABLE + 1]),
            ct: HemiTable { v: Vec::new() },
            ct_mean: (0.0, 0.0),
            cdf,
        };
        for (k, d) in pop.d_table.iter_mut().enumerate() {
            let b = (k as f32 / D_TABLE as f32).asin();
            *d = k_value(pop.k, b, sigma);
        }
        // The quadrature's half vectors with `D' dω` folded into their weights (`D` is the
        // same for every direction), the zeros left out.
        let grid: Vec<(Vec3, f32)> = pop
            .quadrature()
            .into_iter()
            .map(|(h, dw)| (h, pop.d(h) / pop.mean_cos * dw))
            .filter(|&(_, w)| w > 0.0)
            .collect();
        // Both albedos at once, integrated over half vectors: dωi = 4 |wo·h| dωh, with the
        // Cook–Torrance lobe `D' G / (4 cos θi cos θo)` times `cos θi`.
        let albedos = |wo: Vec3| -> [f32; 2] {
            let (mut e1, mut e5) = (0.0f32, 0.0f32);
            for &(h, w) in &grid {
                let oh = wo.dot(h);
                let wi = 2.0 * oh * h - wo;
                if oh <= 0.0 || wi.z <= 0.0 || wo.z <= 0.0 {
                    continue;
                }
                let g = (2.0 * h.z * wo.z.min(wi.z) / oh.max(1e-6)).min(1.0);
                let v = w * g * oh / wo.z;
                e1 += v;
                e5 += v * schlick_weight(oh);
            }
            [e1, e5]
        };
        let ct = HemiTable::<2>::build(albedos);
        pop.ct = ct;
        pop.ct_mean = (pop.ct.cosine_mean(0), pop.ct.cosine_mean(1));
        pop
    }

    /// Quadrature points over the upper hemisphere of half vectors, dense where `D` is.
    fn quadrature(&self) -> Vec<(Vec3, f32)> {
        let nb = QUAD;
        let ng = QUAD;
        // β spans ±min(π/2, 5σ): beyond that D is below e^-12.
        let bmax = (5.0 * self.sigma).min(FRAC_PI_2);
        let db = 2.0 * bmax / nb as f32;
        let dg = PI / ng as f32;
        let mut out = Vec::with_capacity(nb * ng);
        for i in 0..nb {
            let b = -bmax + (i as f32 + 0.5) * db;
            for j in 0..ng {
                let g = -FRAC_PI_2 + (j as f32 + 0.5) * dg;
                let h = Vec3::new(b.sin(), b.cos() * g.sin(), b.cos() * g.cos());
                out.push((h, b.cos() * db * dg));
            }
        }
        out
    }

    /// `D(h)` for `h` in the population's frame (axis, across, normal), exactly: what the
    /// tables are checked against.
    #[cfg(test)]
    pub fn d_exact(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        k_value(self.k, h.x.clamp(-1.0, 1.0).asin(), self.sigma)
    }

    /// `D(h)` from its table over `|h·axis|` (linear between 1025 samples).
    #[inline(always)]
    pub fn d(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        self.d_along(h.x)
    }

    /// `D` for a half vector above the facets' plane, from `h·axis` alone.
    #[inline(always)]
    pub(crate) fn d_along(&self, h_axis: f32) -> f32 {
        // `x` in [0, D_TABLE), so `i + 1` is always within the fixed-size table.
        let x = h_axis.abs().min(1.0 - 1e-7) * D_TABLE as f32;
        let i = table_index(x, D_TABLE - 1);
        let f = x - i as f32;
        self.d_table[i] * (1.0 - f) + self.d_table[i + 1] * f
    }

    /// The Cook–Torrance lobe of eq. 5, `D' G / (4 cos θi cos θo)` with `D' = D / ⟨h·n⟩`,
    /// without Fresnel.
    #[inline(always)]
    pub fn cook_torrance(&self, wo: Vec3, wi: Vec3, h: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let nh = h.z;
        let oh = wo.dot(h).max(1e-6);
        let ih = wi.dot(h).max(1e-6);
        // `min(2 nh wo.z / oh, 2 nh wi.z / ih)` over one division (both cosines positive).
        let g = (2.0 * nh * (wo.z * ih).min(wi.z * oh) / (oh * ih)).min(1.0);
        self.d(h) * self.inv_mean_cos * g / (4.0 * wi.z * wo.z)
    }

    /// Directional albedo of the Cook–Torrance lobe for base reflectance `f0`.
    #[inline(always)]
    pub fn ct_albedo(&self, w: Vec3, f0: Vec3) -> Vec3 {
        let [e1, e5] = self.ct.at(w);
        (f0 * (e1 - e5) + Vec3::splat(e5)).min(Vec3::ONE)
    }

    /// `D` over `|h·axis|` at `D_TABLE + 1` even steps from 0 to 1, what [`Population::d`]
    /// interpolates; and the lobe-albedo table `[e1, e5]` over (`cos θ` × azimuth sine), with
    /// its grid: what a shader needs to evaluate the facets as the crate does.
    pub(crate) fn tables(&self) -> (&[f32], &[[f32; 2]], [usize; 2]) {
        (&self.d_table[..], &self.ct.v, [TAB_COS, TAB_PHI])
    }

    /// What the lanes of [`crate::VertexBatch`] read: the `D` table, the lobe-albedo table
    /// flattened (`[e1, e5]` per node, `TAB_PHI` nodes a row), `1 / ⟨h·n⟩`, and the cumulative
    /// masses of the `β` bins.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn lane_tables(&self) -> (&[f32], &[f32], f32, &[f32]) {
        let v = &self.ct.v;
        // SAFETY: `[f32; 2]` is two f32 side by side.
        let ct = unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f32, v.len() * 2) };
        (&self.d_table[..], ct, self.inv_mean_cos, &self.cdf)
    }

    /// Sample a half vector (population frame) from two uniform numbers.
    pub fn sample_h(&self, u: [f32; 2]) -> Vec3 {
        let b = self.sample_beta(u[0]);
        let g = (u[1] - 0.5) * PI;
        Vec3::new(b.sin(), b.cos() * g.sin(), b.cos() * g.cos())
    }

    /// A half vector (population frame) for the lobe seen from `wo` (`wo.z > 0`): `β` as
    /// [`Population::sample_h`] draws it, and the facet's turn `γ` about the fibre uniform
    /// over the quarter turn either side of half `wo`'s own turn `γo`, the window
    /// `|2γ − γo| < π/2` outside of which the mirror of `wo` (across the fibre) falls below
    /// the facets' plane. Drawn over all of `|γ| < π/2` as `sample_h` does, half the
    /// half vectors gave no direction (41 % of the close-up model's samples, on the bench's
    /// twill seen at 35°), each a sample wasted. The window is exact for `β = 0` and near it
    /// elsewhere; where it leaves out a direction the lobe reaches, the body's cosine lobe
    /// still covers it, so the mixture stays unbiased ([`Population::pdf_h_seen`] is the
    /// density of this draw).
    pub fn sample_h_seen(&self, wo: Vec3, u: [f32; 2]) -> Vec3 {
        let b = self.sample_beta(u[0]);
        // `γo / 2` by its half-angle sine and cosine, then turned by `δ` within the window.
        let p = (wo.y * wo.y + wo.z * wo.z).sqrt().max(1e-12);
        let c = (wo.z / p).clamp(-1.0, 1.0);
        let (cos_half, sin_half) = (
            ((1.0 + c) * 0.5).sqrt(),
            ((1.0 - c) * 0.5).sqrt().copysign(wo.y),
        );
        let d = (u[1] - 0.5) * FRAC_PI_2;
        let (sd, cd) = d.sin_cos();
        let (sin_g, cos_g) = (sin_half * cd + cos_half * sd, cos_half * cd - sin_half * sd);
        let (sb, cb) = b.sin_cos();
        Vec3::new(sb, cb * sin_g, cb * cos_g)
    }

    /// The solid-angle density with which [`Population::sample_h_seen`] draws `h` for `wo`.
    #[inline]
    pub fn pdf_h_seen(&self, wo: Vec3, h: Vec3) -> f32 {
        // Within the window: the mirror of `wo`'s projection across the fibre about `h`'s
        // stays above the plane, `2 (p·q) q_z / |q|² > p_z`.
        let qq = h.y * h.y + h.z * h.z;
        let pq = wo.y * h.y + wo.z * h.z;
        if h.z <= 0.0 || 2.0 * pq * h.z <= wo.z * qq {
            return 0.0;
        }
        // `γ` is uniform over π/2, not π.
        2.0 * self.pdf_h(h)
    }

    /// `β` of a half vector from one uniform number (the piecewise-constant density).
    pub(crate) fn sample_beta(&self, u: f32) -> f32 {
        let x = u.clamp(0.0, 1.0 - f32::EPSILON);
        let bin = self.cdf.partition_point(|&c| c <= x).clamp(1, BETA_BINS) - 1;
        let (c0, c1) = (self.cdf[bin], self.cdf[bin + 1]);
        let t = if c1 > c0 { (x - c0) / (c1 - c0) } else { 0.5 };
        let bw = PI / BETA_BINS as f32;
        -FRAC_PI_2 + (bin as f32 + t) * bw
    }

    /// The solid-angle density with which [`Population::sample_h`] draws `h`.
    #[inline(always)]
    pub fn pdf_h(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let sin_b = h.x.clamp(-1.0, 1.0);
        let b = fastmath::asin(sin_b);
        // Bins of width bw = π / BETA_BINS, by a product with a constant, not a division.
        let bin = table_index((b + FRAC_PI_2) * (BETA_BINS as f32 / PI), BETA_BINS - 1);
        let mass = self.cdf[bin + 1] - self.cdf[bin];
        // density in β is mass / bw; γ is uniform over π; dω = cos β dβ dγ, with
        // cos β = √(1 − sin² β) for β in [−π/2, π/2] (no second library call).
        mass * (BETA_BINS as f32 / (PI * PI)) / (1.0 - sin_b * sin_b).max(0.0).sqrt().max(1e-6)
    }
}

/// The paper's two-lobe Henyey–Greenstein phase function (eq. 7), normalised so that an
/// isotropic medium gives 1 (it is `4π` times the usual phase function).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLobeHg {
    /// Forward lobe asymmetry, `g1 ∈ [0, 1)`.
    pub g1: f32,
    /// Backward lobe asymmetry, `g2 ∈ (−1, 0]`.
    pub g2: f32,
    /// Weight of the forward lobe, `w ∈ [0, 1]`.
    pub w: f32,
}

impl TwoLobeHg {
    /// The value at scattering cosine `c` (1 is straight on).
    #[inline(always)]
    pub fn eval(&self, c: f32) -> f32 {
        // `x^1.5` as `x √x`: a square root where `powf` would take a log and an exp.
        let hg = |g: f32| {
            let x = (1.0 + g * g - 2.0 * g * c).max(1e-6);
            (1.0 - g * g) / (x * x.sqrt())
        };
        self.w * hg(self.g1) + (1.0 - self.w) * hg(self.g2)
    }

    /// Solid-angle density of [`TwoLobeHg::sample`] at scattering cosine `c`.
    #[inline]
    pub fn pdf(&self, c: f32) -> f32 {
        self.eval(c) / (4.0 * PI)
    }

    /// Draw a direction scattered from `axis` (the direction light travels before scattering):
    /// the lobe by `u_lobe`, the angle to `axis` by inverting each lobe's CDF.
    pub fn sample(&self, axis: Vec3, u_lobe: f32, u: [f32; 2]) -> Vec3 {
        let g = if u_lobe < self.w { self.g1 } else { self.g2 };
        let c = if g.abs() < 1e-3 {
            1.0 - 2.0 * u[0]
        } else {
            let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u[0]);
            ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
        };
        let sin = (1.0 - c * c).max(0.0).sqrt();
        let phi = 2.0 * PI * u[1];
        let (t, b) = axis.any_orthonormal_pair();
        let (sp, cp) = phi.sin_cos();
        (axis * c + t * (sin * cp) + b * (sin * sp)).normalize()
    }

    /// A direction `wi` on the far side for light leaving towards `wo` after passing through:
    /// the light came along `−wi`, drawn from the phase function about `wo`, and a draw that
    /// lands on the near side is mirrored across the cloth's plane, so that none is wasted
    /// (at the default phase function, seen at 35°, about half of them landed there). `None`
    /// only in the plane itself. Its density is [`TwoLobeHg::pdf_transmission`].
    pub fn sample_transmission(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<Vec3> {
        let wi = -self.sample(wo, u_lobe, u);
        let wi = Vec3::new(wi.x, wi.y, -wi.z.abs());
        (wi.z < 0.0).then_some(wi)
    }

    /// The solid-angle density of [`TwoLobeHg::sample_transmission`] at `wi` (far side): the
    /// phase function's at `wi` and at its mirror image, which lands there too.
    #[inline(always)]
    pub fn pdf_transmission(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wi.z >= 0.0 {
            return 0.0;
        }
        let mirror = Vec3::new(wi.x, wi.y, -wi.z);
        self.pdf((-wi).dot(wo)) + self.pdf((-mirror).dot(wo))
    }

    /// `1 / max over wo of ∫ eval(−wi·wo) |cos θi| dωi / π` over the far hemisphere: the factor
    /// that keeps a diffuse transmission lobe shaped by this phase function at or below the
    /// light it is given, whatever the exit direction.
    pub fn hemisphere_normalisation(&self) -> f32 {
        let n = 64;
        let azimuths: Vec<(f32, f32)> = (0..n)
            .map(|j| ((j as f32 + 0.5) / n as f32 * 2.0 * PI).sin_cos())
            .map(|(s, c)| (c, s))
            .collect();
        let mut worst = 0.0f32;
        for k in 0..16 {
            let theta_o = k as f32 / 15.0 * 1.55;
            let wo = Vec3::new(theta_o.sin(), 0.0, theta_o.cos());
            let mut sum = 0.0;
            for i in 0..n {
                let mu = (i as f32 + 0.5) / n as f32; // |cos θi|
                let s = (1.0 - mu * mu).sqrt();
                for &(cos_phi, sin_phi) in &azimuths {
                    let wi = Vec3::new(s * cos_phi, s * sin_phi, -mu);
                    sum += self.eval((-wi).dot(wo)) * mu;
                }
            }
            // dω = dμ dφ; divide by π.
            let integral = sum / (n * n) as f32 * 2.0 * PI / PI;
            worst = worst.max(integral);
        }
        1.0 / worst.max(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_4;

    /// `cell_of` is the floor and the fraction, over every coordinate a table of up to 64
    /// nodes meets, whole values and their neighbours included.
    #[test]
    fn a_cell_is_the_floor_and_the_fraction() {
        let mut values: Vec<f32> = (0..=64 * 4096).map(|k| k as f32 / 4096.0).collect();
        for n in 0..64 {
            let w = n as f32;
            values.extend(
                [w.next_down(), w.next_up()]
                    .into_iter()
                    .filter(|v| *v >= 0.0),
            );
        }
        for v in values {
            let (i, t) = cell_of(v);
            let at = i as f32 + t;
            assert!((0.0..=1.0).contains(&t), "{v}: fraction {t}");
            assert!(i as f32 == v.floor() || (v == v.floor() && i as f32 == v - 1.0 && t == 1.0));
            assert!((at - v).abs() <= 1e-6 * v.max(1.0), "{v}: {i} + {t}");
        }
    }

    #[test]
    fn distribution_is_normalised() {
        for sigma in [0.05, 0.2, 0.5, 1.0] {
            let p = Population::new(sigma);
            let total: f32 = p.quadrature().iter().map(|&(h, dw)| p.d(h) * dw).sum();
            let exact: f32 = p
                .quadrature()
                .iter()
                .map(|&(h, dw)| p.d_exact(h) * dw)
                .sum();
            assert!((exact - 1.0).abs() < 0.02, "σ={sigma}: ∫D = {exact}");
            assert!((total - 1.0).abs() < 0.02, "σ={sigma}: ∫D = {total}");
        }
    }

    #[test]
    fn albedos_stay_at_or_below_one() {
        for sigma in [0.05, 0.2, 0.5, 1.0] {
            let p = Population::new(sigma);
            for v in p.ct.v.iter().map(|e| e[0]) {
                assert!((0.0..=1.001).contains(&v), "σ={sigma}: {v}");
            }
        }
    }

    #[test]
    fn sampling_density_integrates_to_one() {
        let p = Population::new(0.3);
        let total: f32 = p.quadrature().iter().map(|&(h, dw)| p.pdf_h(h) * dw).sum();
        assert!((total - 1.0).abs() < 0.03, "{total}");
    }

    /// The close-up lobe's half vectors seen from `wo`: the density integrates to 1; the
    /// facet's turn γ about the fibre is uniform over the window `γo/2 ± π/4` (a histogram
    /// against the window's overlap with each bin); the density is twice `pdf_h` at every
    /// sample; and almost every sample gives a direction above the facets, where
    /// [`Population::sample_h`] wastes about half (measured: 6–15 % against 52–53 %).
    #[test]
    fn seen_half_vectors_follow_their_density() {
        let p = Population::new(0.3);
        let quad = p.quadrature();
        let mut rng = crate::testing::Pcg::new(77);
        const BINS: usize = 12;
        let width = PI / BINS as f32;
        for (theta, phi) in [(0.2f32, 0.3f32), (0.6, 1.2), (1.0, 2.0), (1.3, -0.7)] {
            let wo = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            let total: f32 = quad.iter().map(|&(h, dw)| p.pdf_h_seen(wo, h) * dw).sum();
            assert!((total - 1.0).abs() < 0.03, "θ {theta}: ∫ pdf = {total}");
            let centre = 0.5 * wo.y.atan2(wo.z);
            let (lo, hi) = (centre - FRAC_PI_4, centre + FRAC_PI_4);
            let n = 200_000;
            let (mut got, mut wasted, mut wasted_all) = ([0f32; BINS], 0, 0);
            let no_direction = |h: Vec3| {
                let oh = wo.dot(h);
                oh <= 0.0 || (2.0 * oh * h - wo).z <= 0.0
            };
            for _ in 0..n {
                let h = p.sample_h_seen(wo, [rng.unit(), rng.unit()]);
                let g = h.y.atan2(h.z);
                got[((g + FRAC_PI_2) / width).clamp(0.0, BINS as f32 - 1.0) as usize] +=
                    1.0 / n as f32;
                let (seen, all) = (p.pdf_h_seen(wo, h), p.pdf_h(h));
                assert!(
                    g <= lo + 1e-4 || g >= hi - 1e-4 || (seen - 2.0 * all).abs() <= 1e-4 * all,
                    "θ {theta}: pdf {seen} at a sample, pdf_h {all}"
                );
                wasted += usize::from(no_direction(h));
                wasted_all += usize::from(no_direction(p.sample_h([rng.unit(), rng.unit()])));
            }
            for (k, got) in got.iter().enumerate() {
                let (a, b) = (
                    -FRAC_PI_2 + k as f32 * width,
                    -FRAC_PI_2 + (k + 1) as f32 * width,
                );
                let expected = (b.min(hi) - a.max(lo)).max(0.0) / FRAC_PI_2;
                assert!(
                    (got - expected).abs() < 0.004,
                    "θ {theta}, bin {k}: {got} vs {expected}"
                );
            }
            let (share, share_all) = (wasted as f64 / n as f64, wasted_all as f64 / n as f64);
            assert!(
                share < 0.2 && share < 0.3 * share_all,
                "θ {theta}: {share} of the half vectors give no direction ({share_all} of sample_h's)"
            );
        }
    }

    /// The light through: every draw lands on the far side, the density integrates to 1
    /// there, and the draws follow it (a histogram of `cos θi` in 10 bands).
    #[test]
    fn transmission_sampling_follows_its_density() {
        let hg = TwoLobeHg {
            g1: 0.6,
            g2: -0.3,
            w: 0.4,
        };
        let wo = Vec3::new(0.5, 0.2, 0.8).normalize();
        // Quadrature over the far hemisphere: cos θ by bands, φ around.
        let (nc, nphi) = (400, 128);
        let mut expected = [0f64; 10];
        for i in 0..nc {
            let z = -(i as f32 + 0.5) / nc as f32;
            let r = (1.0 - z * z).sqrt();
            for j in 0..nphi {
                let phi = (j as f32 + 0.5) / nphi as f32 * 2.0 * PI;
                let wi = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                let dw = (1.0 / nc as f32) * (2.0 * PI / nphi as f32);
                expected[((-z * 10.0) as usize).min(9)] +=
                    f64::from(hg.pdf_transmission(wo, wi) * dw);
            }
        }
        let total: f64 = expected.iter().sum();
        assert!((total - 1.0).abs() < 2e-3, "∫ pdf = {total}");
        let mut rng = crate::testing::Pcg::new(4);
        let n = 200_000;
        let mut got = [0f64; 10];
        for _ in 0..n {
            let wi = hg
                .sample_transmission(wo, rng.unit(), [rng.unit(), rng.unit()])
                .expect("a direction off the plane");
            assert!(wi.z < 0.0);
            got[((-wi.z * 10.0) as usize).min(9)] += 1.0 / n as f64;
        }
        for k in 0..10 {
            assert!(
                (got[k] - expected[k]).abs() < 0.004,
                "band {k}: {} vs {}",
                got[k],
                expected[k]
            );
        }
    }

    #[test]
    fn phase_sampling_follows_its_density() {
        // Histogram of cos θ against the density, in 20 bins.
        let hg = TwoLobeHg {
            g1: 0.6,
            g2: -0.3,
            w: 0.4,
        };
        let n = 200_000;
        let mut bins = [0f64; 20];
        let mut rng = crate::testing::Pcg::new(12345);
        let mut rnd = || rng.unit();
        for _ in 0..n {
            let d = hg.sample(Vec3::Z, rnd(), [rnd(), rnd()]);
            bins[(((d.z + 1.0) * 10.0) as usize).min(19)] += 1.0;
        }
        for (k, count) in bins.iter().enumerate() {
            // ∫ over the band of cos θ: 2π ∫ pdf dc.
            let (a, b) = (-1.0 + k as f32 * 0.1, -1.0 + (k + 1) as f32 * 0.1);
            let m = 50;
            let expected: f32 = (0..m)
                .map(|i| hg.pdf(a + (b - a) * (i as f32 + 0.5) / m as f32))
                .sum::<f32>()
                * (b - a)
                / m as f32
                * 2.0
                * PI;
            let got = *count as f32 / n as f32;
            assert!(
                (got - expected).abs() < 0.004,
                "bin {k}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn phase_function_is_normalised_over_the_sphere() {
        let hg = TwoLobeHg {
            g1: 0.05,
            g2: -0.05,
            w: 0.2,
        };
        // (1/4π) ∫ eval dω = 1.
        let n = 2000;
        let sum: f32 = (0..n)
            .map(|i| hg.eval(-1.0 + 2.0 * (i as f32 + 0.5) / n as f32))
            .sum::<f32>()
            * 2.0
            / n as f32;
        assert!((sum / 2.0 - 1.0).abs() < 1e-3, "{sum}");
        assert!(hg.hemisphere_normalisation() <= 1.0);
    }
}
