//! The yarn's shape, and the tables that make the distant model the close-up model seen from
//! afar.
//!
//! ## Shape (paper §4.2, close-up)
//!
//! A point of a visible thread is described by its [`Segment`] (by half cells along the thread:
//! the rise of a float from under the last crossing thread, its flat middle, its dive under the
//! next, or the dip of a thread that lies under the crossing thread in this cell), its offset `u`
//! across the yarn in half-widths, and its position `c` along the cell in half cells from the
//! cell's centre (`e = |c|`, 1 at the cell's edge). In the frame where the thread's axis is `x`
//! (the direction its float runs) and `y` lies across it:
//!
//! - the normal turns about the axis across the yarn, `α = flatness · asin(u)`, and about the
//!   across direction along it, `β = crimp · c` in a rise or a dive (steepest at the cell's edge,
//!   where the float passes under the crossing thread), `β = −crimp · c` in a dip, 0 when flat;
//! - the fibres lie at the twist angle `ψ` to the axis on the tilted yarn, leaning right (Z) or
//!   left (S);
//! - the shadow mask darkens the rise and the dive towards the crossing thread,
//!   `1 − shadow (1 − smoothstep(1 − e))`, a dip by `1 − 0.8 shadow`, the single-thread regions
//!   beside gaps by `1 − 0.3 shadow`, and the yarn's edges a little, `1 − 0.5 shadow u⁴`;
//! - the yarn lets `T = exp(−τ ρ(u, φ))` through, with `ρ` thickest on the axis and modulated
//!   ±25 % along the helix, of phase `φ = k e + u/2` (`k` turns of the helix per half cell).
//!
//! Where the crossing thread lies beneath (`e ≤` its cover), light that gets through the top
//! thread meets it and comes back tinted by both, `x = c_top ⊙ c_below`, once: the adding rule
//! of two layers with the white denominator, `R = c(1 − T) + x T²(1 − T)/(1 − (1 − T)²)`,
//! `T₂ = x T²/(1 − (1 − T)²)`. That is linear in the colours (so maps can average them), exact
//! for white threads (`R + T₂ = 1`), and never more than the light given.
//!
//! ## Classes, and why the distant model is built from them
//!
//! The distant model must be what the close-up model looks like when many cells fall in a
//! footprint (a blend without jumps, a level of detail that keeps the mean, self-design that
//! survives distance). Fitting separate lobes to it and calibrating them with a scalar, as we
//! did before, matched one mean and lost the shapes: 10–25 % of the close-up's self-design
//! contrast, and means off by −4 % to +9 % with the view.
//!
//! So every point of a visible thread belongs to one of eight classes (warp or weft, times the
//! four segments), and the weave maps store, per texel, the area fraction of each
//! ([`drawloom_weave::Texel::classes`]); fractions average linearly, so every mip level stays
//! exact. Per yarn, each class's points (32 across × 8 along) are integrated once into:
//!
//! - `D̄(h)`: the mean over the class of the shadow-masked fibre facet distribution, in the
//!   cloth's frame, and `n̄(h)`, the facet-weighted mean of the tilted normals that carry it;
//! - `Ē(w)`: the body-weighted mean of the points' bound `Ê` on their lobe's albedo, which
//!   couples each point's body to its lobe;
//! - `r(w)`: the points' own mean lobe albedo (drawn from each point's facets, see
//!   [`lobe_albedo`]) over the albedo of the class lobe below;
//! - the class means of the four body factors `X_j` (what each point's yarn reflects and lets
//!   through, per unit colour).
//!
//! The class lobe is the close-up point's own lobe, `D G F / (4 max(n·wo, wo.z) max(n·wi,
//! wi.z))`, with `D̄` for `D` and `n̄(h)` for the point's normal, scaled by `min(r(wo),
//! r(wi))` (reciprocal). Taking the normal of the points that face `h`, not the class's mean
//! visibility, keeps what a product of means loses: the tilted parts of a yarn that face a half
//! vector are the ones that see both directions. The body takes `(1 − Ē(wo))(1 − Ē(wi))` of
//! the class means (the points' coupling is a product whose mean we take as the product of
//! means: splitting the class into groups across the yarn measured no better, so there is one
//! group). Measured per cell (`tests/physics.rs`, plain, twill and satin, both faces): albedo
//! within 3 % and the BSDF within 10 % RMS of the close-up model averaged over the cell.
//!
//! Everything that depends on the draft (colours, class weights) enters linearly, so a
//! texel's BSDF is the average of the BSDFs of the cells below it. The tables depend on the
//! yarn and the covers, not on the pattern: [`ClassTables::shared`] builds them once per
//! parameter set and hands the same ones to every material that asks. They are kept over
//! Lambert's equal-area map of the hemisphere, and for `eval` rearranged per side into the
//! side's local frame with the eight classes side by side (`SideTables`), so that one lookup a
//! direction serves every class and the classes are worked on as one vector.

// Body factors and table channels are parallel arrays indexed together.
#![allow(clippy::needless_range_loop)]

use std::f32::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

use drawloom_weave::{SEGMENTS, Segment, fastmath};
use glam::Vec3;

use crate::microfacet::{Population, cell_of};
use crate::params::{ClothParams, Twist};

/// Fibre density across a yarn (`u ∈ [−1, 1]`) at twist phase `phase` (turns): thickest on
/// the axis, where the light's path through the yarn is longest, and ±25 % along the helix.
#[inline]
fn fibre_density(density: f32, u: f32, phase: f32) -> f32 {
    let path = (1.0 - u * u).max(0.0).sqrt();
    density * (0.35 + 0.65 * path) * (1.0 + 0.25 * (2.0 * PI * phase).cos())
}

#[inline]
fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The shadow mask as it darkens the yarn's body: half as deep as it darkens the lobe, since
/// light scattered inside the yarn comes out around the shadowed facets too.
#[inline]
pub(crate) fn body_mask(mask: f32) -> f32 {
    1.0 - 0.5 * (1.0 - mask)
}

/// A crossing's `(K_r, K_t)`: what the thread beneath adds to the reflection, and what gets
/// through both, per unit of `x = c_top ⊙ c_below`.
#[inline]
pub(crate) fn crossing(t: f32) -> (f32, f32) {
    let r = 1.0 - t;
    let d = (1.0 - r * r).max(1e-6);
    (t * t * r / d, t * t / d)
}

/// The four body factors of a point, per unit colour: `[(1 − T), T if single, K_r if
/// crossing, K_t if crossing]`, times the body's shadow mask. The body reflects
/// `c X₀ + x X₂` and lets through `c X₁ + x X₃`.
#[inline]
pub(crate) fn body_factors(mask: f32, t: f32, over_crossing: bool) -> [f32; 4] {
    let bm = body_mask(mask);
    if over_crossing {
        let (kr, kt) = crossing(t);
        [bm * (1.0 - t), 0.0, bm * kr, bm * kt]
    } else {
        [bm * (1.0 - t), bm * t, 0.0, 0.0]
    }
}

/// The shape of a point of yarn.
#[derive(Clone, Copy, Debug)]
pub(crate) struct YarnPoint {
    /// Rows: the fibre direction, the direction across the fibre, the tilted normal.
    pub frame: [Vec3; 3],
    /// The shadow mask.
    pub mask: f32,
    /// The yarn's transmittance here.
    pub t: f32,
}

/// Where on a yarn a point lies: [`YarnShape::point`]'s arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct YarnAt {
    pub segment: Segment,
    /// The population, 0 (warp) or 1 (weft).
    pub pop: u8,
    /// Beside a gap (no crossing thread beneath).
    pub single: bool,
    /// Across the thread, `[−1, 1]`.
    pub u: f32,
    /// Along the cell, `[−1, 1]`.
    pub c: f32,
    /// The thread's direction and the direction across it.
    pub axes: [Vec3; 2],
}

/// The yarn parameters that shape its points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct YarnShape {
    /// Each yarn's own, `[warp, weft]`.
    pub(crate) flatness: [f32; 2],
    pub(crate) crimp: f32,
    pub(crate) shadow: f32,
    pub(crate) cos_psi: [f32; 2],
    pub(crate) lean_sin_psi: [f32; 2],
    /// Turns of the helix per half cell, `[warp, weft]`.
    pub(crate) turns: [f32; 2],
    pub(crate) tau: [f32; 2],
    pub(crate) density: [f32; 2],
}

impl YarnShape {
    /// The shape for `params`, with `half_cell_mm` the half cell along each population and
    /// `thickness_mm` its mean thickness.
    pub(crate) fn new(
        params: &ClothParams,
        half_cell_mm: [f32; 2],
        thickness_mm: [f32; 2],
    ) -> Self {
        let psi = [0, 1].map(|p| params.yarn(p).twist_angle_deg.to_radians());
        let lean = [0, 1].map(|p| {
            if params.yarn(p).twist == Twist::Z {
                1.0
            } else {
                -1.0
            }
        });
        // One turn of a fibre at angle ψ round a yarn of diameter d advances π d / tan ψ.
        let turns = [0, 1].map(|p| {
            let pitch = PI * thickness_mm[p].max(1e-3) / psi[p].tan().max(1e-4);
            (half_cell_mm[p] / pitch).min(64.0)
        });
        YarnShape {
            flatness: [0, 1].map(|p| params.yarn(p).flatness),
            crimp: params.crimp_deg.to_radians(),
            shadow: params.shadow,
            cos_psi: psi.map(f32::cos),
            lean_sin_psi: [0, 1].map(|p| lean[p] * psi[p].sin()),
            turns,
            tau: [0, 1].map(|p| params.yarn(p).tau),
            density: [0, 1].map(|p| params.yarn(p).density),
        }
    }

    /// This shape with yarn `pop`'s own values in both slots: what that yarn's class tables
    /// depend on, whichever population it is.
    pub(crate) fn of_yarn(&self, pop: usize) -> YarnShape {
        let both = |v: [f32; 2]| [v[pop]; 2];
        YarnShape {
            flatness: both(self.flatness),
            crimp: self.crimp,
            shadow: self.shadow,
            cos_psi: both(self.cos_psi),
            lean_sin_psi: both(self.lean_sin_psi),
            turns: both(self.turns),
            tau: both(self.tau),
            density: both(self.density),
        }
    }

    /// The shape's numbers for a shader (`crate::gpu`): `[flatness × 2, crimp, shadow, cos ψ ×
    /// 2, ±sin ψ × 2, turns × 2, τ × 2, density × 2, 0, 0]`, each pair `[warp, weft]`.
    pub(crate) fn gpu_constants(&self) -> [f32; 16] {
        let [f, c, l, t, tau, d] = [
            self.flatness,
            self.cos_psi,
            self.lean_sin_psi,
            self.turns,
            self.tau,
            self.density,
        ];
        [
            f[0],
            f[1],
            self.crimp,
            self.shadow,
            c[0],
            c[1],
            l[0],
            l[1],
            t[0],
            t[1],
            tau[0],
            tau[1],
            d[0],
            d[1],
            0.0,
            0.0,
        ]
    }

    /// The transmittance of yarn `pop` averaged over its cross-section and the helix.
    pub(crate) fn mean_transmittance(&self, pop: usize) -> f32 {
        let n = 64;
        let mut sum = 0.0;
        for a in 0..n {
            let u = -1.0 + 2.0 * (a as f32 + 0.5) / n as f32;
            for b in 0..16 {
                sum +=
                    (-self.tau[pop] * fibre_density(self.density[pop], u, b as f32 / 16.0)).exp();
            }
        }
        sum / (n * 16) as f32
    }

    /// [`YarnShape::point`] at `at`.
    #[inline(always)]
    pub(crate) fn point_at(&self, at: &YarnAt) -> YarnPoint {
        self.point(
            at.segment,
            usize::from(at.pop),
            at.u,
            at.c,
            at.single,
            at.axes,
        )
    }

    /// The point of population `pop` in `segment` at `u` across and `c` along the cell, in the
    /// frame where the thread runs along `axes[0]` and `axes[1]` lies across it; `single`
    /// beside a gap (no crossing thread beneath).
    #[inline]
    pub(crate) fn point(
        &self,
        segment: Segment,
        pop: usize,
        u: f32,
        c: f32,
        single: bool,
        axes: [Vec3; 2],
    ) -> YarnPoint {
        let [axis, across] = axes;
        let u = u.clamp(-1.0, 1.0);
        let c = c.clamp(-1.0, 1.0);
        let e = c.abs();
        let alpha = self.flatness[pop] * fastmath::asin(u);
        let (sa, ca) = alpha.sin_cos();
        // A flat float does not tilt along itself: `sin_cos(0)` is exactly `(0, 1)`, without
        // the library call.
        let (sb, cb) = match segment {
            Segment::Rise | Segment::Dive => (self.crimp * c).sin_cos(),
            Segment::Flat => (0.0, 1.0),
            Segment::Dip => (-self.crimp * c).sin_cos(),
        };
        // Unit lengths by construction, so only `a_t` is normalised: `axis`, `across` and `z`
        // are orthonormal, so `|n_t|² = c_α² c_β² + s_α² + c_α² s_β² = 1`; `a_t ⊥ right`,
        // both unit, and the lean is ±1, so `|fibre|² = cos² ψ + sin² ψ = 1`. (Each
        // normalisation was a square root and a division on the point's chain.)
        let n_t = Vec3::Z * (ca * cb) + across * sa + axis * (ca * sb);
        let a_t = (axis - axis.dot(n_t) * n_t).normalize();
        let right = a_t.cross(n_t);
        let fibre = a_t * self.cos_psi[pop] + right * self.lean_sin_psi[pop];
        let frame = [fibre, n_t.cross(fibre), n_t];
        let ends = match segment {
            Segment::Rise | Segment::Dive => 1.0 - self.shadow * (1.0 - smoothstep(1.0 - e)),
            Segment::Flat => 1.0,
            Segment::Dip => 1.0 - 0.8 * self.shadow,
        };
        let beside_gap = if single { 1.0 - 0.3 * self.shadow } else { 1.0 };
        let u2 = u * u;
        let edges = 1.0 - 0.5 * self.shadow * u2 * u2;
        let phase = self.turns[pop] * e + 0.5 * u;
        YarnPoint {
            frame,
            mask: (ends * beside_gap * edges).clamp(0.0, 1.0),
            t: (-self.tau[pop] * fibre_density(self.density[pop], u, phase)).exp(),
        }
    }
}

/// The point's bound on its lobe's albedo towards `w` (cloth frame), for the white base
/// reflectance `f0` of the coupling: the tilted lobe's albedo, times what the tilt lets the
/// cloth's plane see of it, `min(1, n_t·w / n·w)`.
#[inline(always)]
pub(crate) fn lobe_bound(fibre: &Population, frame: &[Vec3; 3], w: Vec3, f0: f32) -> f32 {
    lobe_albedos(fibre, frame, w, f0, f0)[0]
}

/// [`lobe_bound`] for two base reflectances at once, from one lookup: `[bound for f0_a,
/// albedo for f0_b]`.
#[inline(always)]
pub(crate) fn lobe_albedos(
    fibre: &Population,
    frame: &[Vec3; 3],
    w: Vec3,
    f0_a: f32,
    f0_b: f32,
) -> [f32; 2] {
    let l = to_frame(frame, w);
    if l.z <= 0.0 || w.z <= 0.0 {
        return [0.0; 2];
    }
    let m = (l.z / w.z).min(1.0);
    let e = fibre.ct_albedo(l, Vec3::new(f0_a, f0_b, f0_b));
    [m * e.x, m * e.y]
}

#[inline(always)]
pub(crate) fn to_frame(frame: &[Vec3; 3], w: Vec3) -> Vec3 {
    Vec3::new(frame[0].dot(w), frame[1].dot(w), frame[2].dot(w))
}

/// Every how many points [`lobe_albedo`] takes (3, prime to the 8 points along, so that every
/// place along the class is taken), and the side of its grid of draws.
const POINT_STEP: usize = 3;
const SIDE: usize = 5;

/// The mean over a class's points (every third, `sampled`) of the albedo of their own lobes towards `wo`
/// for the white base reflectance `f0`, `mask m(wo) ∫ f_ct F min(wi.z, li.z) dωi`, by 25 half
/// vectors per point drawn from the fibre facets on a stratified 5 × 5 grid (fixed, so the
/// tables are the same on every build). With 4 draws it was biased by 5–10 %; per cell, this
/// brings the distant model within 2 % of the close-up's albedo.
///
/// The draws lie in the fibre's own frame, the same for every point, so what depends on the
/// draw alone (`D(h) / (⟨h·n⟩ pdf(h))`) is taken once in [`LobeDraws`]; what is left is a few
/// products per draw, over arrays the compiler runs side by side.
fn lobe_albedo(
    draws: &LobeDraws,
    yarn: &[(YarnPoint, [f32; 4])],
    sampled: &[bool],
    wo: Vec3,
    f0: f32,
) -> f32 {
    let (mut sum, mut count) = (0.0f32, 0usize);
    let n = draws.weight.len();
    for ((pt, _), _) in yarn.iter().zip(sampled).filter(|(_, s)| **s) {
        count += 1;
        let lo = to_frame(&pt.frame, wo);
        if lo.z <= 0.0 || wo.z <= 0.0 {
            continue;
        }
        let m_o = (lo.z / wo.z).min(1.0);
        let up = Vec3::new(pt.frame[0].z, pt.frame[1].z, pt.frame[2].z);
        let mut e = 0.0;
        for k in 0..n {
            let h = Vec3::new(draws.x[k], draws.y[k], draws.z[k]);
            let oh = lo.dot(h);
            let li = 2.0 * oh * h - lo;
            let wi_z = up.dot(li);
            // Cook–Torrance with D' / pdf folded into the weight (`i·h = o·h`).
            let g = (2.0 * h.z * lo.z.min(li.z) / oh.max(1e-6)).min(1.0);
            let fresnel = f0 + (1.0 - f0) * crate::microfacet::schlick_weight(oh);
            let v = draws.weight[k] * g * fresnel * wi_z.min(li.z) * oh / (li.z * lo.z);
            if oh > 0.0 && li.z > 0.0 && wi_z > 0.0 {
                e += v;
            }
        }
        sum += pt.mask * m_o * e / n.max(1) as f32;
    }
    sum / count.max(1) as f32
}

/// The half vectors [`lobe_albedo`] draws, the same for every point and direction, so drawn
/// once: each one's direction, and its weight `D(h) / (⟨h·n⟩ pdf(h))`, side by side.
struct LobeDraws {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    weight: Vec<f32>,
}

impl LobeDraws {
    fn new(fibre: &Population) -> LobeDraws {
        let mut draws = LobeDraws {
            x: Vec::new(),
            y: Vec::new(),
            z: Vec::new(),
            weight: Vec::new(),
        };
        for k in 0..SIDE * SIDE {
            let u = [
                ((k % SIDE) as f32 + 0.5) / SIDE as f32,
                ((k / SIDE) as f32 + 0.5) / SIDE as f32,
            ];
            let h = fibre.sample_h(u);
            let pdf = fibre.pdf_h(h);
            if pdf > 0.0 {
                draws.x.push(h.x);
                draws.y.push(h.y);
                draws.z.push(h.z);
                draws.weight.push(fibre.d(h) / fibre.mean_cos / pdf);
            }
        }
        draws
    }
}

/// The class lobe per unit `D̄`, from the half-vector table's entry `v` (`[D̄, Σ D n]`): the
/// close-up point's own lobe, `G / (4 max(n·wo, wo.z) max(n·wi, wi.z))`, for the facet-weighted
/// mean normal `n̄` of the points that have facets along `h`. Taking the normal of those points,
/// and not of the whole class, keeps what the visibility of a direction and the facets facing
/// `h` have to do with each other: the tilted parts of a yarn that face a half vector are the
/// ones that see both directions.
#[inline(always)]
pub(crate) fn mean_facet_lobe(v: &[f32; 4], wo: Vec3, wi: Vec3, h: Vec3) -> f32 {
    let n = Vec3::new(v[1], v[2], v[3]).normalize_or_zero();
    let inv_oh = 1.0 / wo.dot(h).max(1e-6);
    facet_lobe(n.dot(wo), n.dot(wi), n.dot(h), inv_oh, wo.z, wi.z)
}

/// [`mean_facet_lobe`] from the cosines of the normal `n` with `wo`, `wi` and `h`, and
/// `1 / (wo·h)` (the same as `1 / (wi·h)`, `h` being their half vector). The distant model's
/// `eval` runs the same four lines on four classes at once.
#[inline(always)]
pub(crate) fn facet_lobe(no: f32, ni: f32, nh: f32, inv_oh: f32, wo_z: f32, wi_z: f32) -> f32 {
    let g = (2.0 * nh * inv_oh * no.min(ni)).min(1.0);
    let lobe = g / (4.0 * no.max(wo_z) * ni.max(wi_z));
    if no > 0.0 && ni > 0.0 && nh > 0.0 {
        lobe
    } else {
        0.0
    }
}

/// A table over the upper hemisphere, `G × G` nodes over `[−1, 1]²` in Lambert's equal-area
/// map `(x, y) / √(1 + z)` (radius `√(1 − z)`: the whole hemisphere in the unit disk, areas
/// kept, `dA = dω / 2`), bilinear. The map needs one square root, no trigonometry, and keeps
/// the resolution in angle nearly even down to the horizon, where a projection onto the plane
/// (radius `sin θ`) would squeeze the last 30° into an eighth of the radius.
#[derive(Clone, Debug)]
pub(crate) struct DiskTable<const N: usize> {
    pub(crate) g: usize,
    pub(crate) v: Vec<[f32; N]>,
    /// `(g − 1)/2` and the last cell's far edge, kept as floats: a lookup's conversions cost
    /// as much as its arithmetic.
    pub(crate) half_span: f32,
    pub(crate) top: f32,
}

/// The equal-area map of a direction of the upper hemisphere.
#[inline(always)]
pub(crate) fn disk_of(w: Vec3) -> (f32, f32) {
    let k = 1.0 / (1.0 + w.z.clamp(0.0, 1.0)).sqrt();
    (w.x * k, w.y * k)
}

/// The direction at a point of the map (points outside the disk go to its rim; the rim itself
/// to 0.6° above the horizon, so that no table holds the values of a grazing limit).
#[inline]
pub(crate) fn dir_of_disk(u: f32, v: f32) -> Vec3 {
    let r2 = u * u + v * v;
    let (u, v, r2) = if r2 > 1.0 {
        let r = r2.sqrt();
        (u / r, v / r, 1.0)
    } else {
        (u, v, r2)
    };
    let z = (1.0 - r2).max(0.01);
    let s = (1.0 - z * z).max(0.0).sqrt();
    let r = r2.sqrt();
    if r > 0.0 {
        Vec3::new(u / r * s, v / r * s, z)
    } else {
        Vec3::Z
    }
}

impl<const N: usize> DiskTable<N> {
    /// The map coordinates of node `(i, j)`.
    #[inline]
    fn node_uv(g: usize, i: usize, j: usize) -> (f32, f32) {
        (
            -1.0 + 2.0 * i as f32 / (g - 1) as f32,
            -1.0 + 2.0 * j as f32 / (g - 1) as f32,
        )
    }

    /// The direction of node `(i, j)`.
    fn node(g: usize, i: usize, j: usize) -> Vec3 {
        let (u, v) = Self::node_uv(g, i, j);
        dir_of_disk(u, v)
    }

    /// Whether a lookup can ever read node `(i, j)`: whether a cell beside it reaches into
    /// the disk. The corners of the square (a sixth of the nodes) are never read, and are not
    /// worth building.
    fn node_read(g: usize, i: usize, j: usize) -> bool {
        let (u, v) = Self::node_uv(g, i, j);
        let cell = 2.0 / (g - 1) as f32;
        let (du, dv) = ((u.abs() - cell).max(0.0), (v.abs() - cell).max(0.0));
        du * du + dv * dv < 1.0
    }

    fn build(g: usize, mut f: impl FnMut(Vec3) -> [f32; N]) -> Self {
        let mut v = Vec::with_capacity(g * g);
        for j in 0..g {
            for i in 0..g {
                v.push(if Self::node_read(g, i, j) {
                    f(Self::node(g, i, j))
                } else {
                    [0.0; N]
                });
            }
        }
        DiskTable::from_nodes(g, v)
    }

    /// This table turned half round about the normal, `w → (−w.x, −w.y, w.z)`: node `(i, j)`
    /// takes node `(g − 1 − i, g − 1 − j)`, each value changed by `turn`.
    fn turned(&self, turn: impl Fn([f32; N]) -> [f32; N]) -> Self {
        let g = self.g;
        let mut v = Vec::with_capacity(g * g);
        for j in 0..g {
            for i in 0..g {
                v.push(turn(self.v[(g - 1 - j) * g + (g - 1 - i)]));
            }
        }
        DiskTable::from_nodes(g, v)
    }

    /// A table of `g × g` nodes, row by row (`g ≥ 2`).
    fn from_nodes(g: usize, v: Vec<[f32; N]>) -> Self {
        debug_assert!(g >= 2 && v.len() == g * g);
        DiskTable {
            g,
            v,
            half_span: (g - 1) as f32 * 0.5,
            top: (g - 1) as f32 - 1e-4,
        }
    }

    /// The grid's side and its nodes, row by row (`v` rows of `u`, each from −1 to 1).
    pub(crate) fn nodes(&self) -> (usize, &[[f32; N]]) {
        (self.g, &self.v)
    }

    /// The value for direction `w` (upper hemisphere).
    #[inline(always)]
    pub(crate) fn at_dir(&self, w: Vec3) -> [f32; N] {
        let (x, y) = disk_of(w);
        self.at(x, y)
    }

    /// The value at point `(x, y)` of the map ([`disk_of`]).
    #[inline(always)]
    pub(crate) fn at(&self, x: f32, y: f32) -> [f32; N] {
        let s = self.half_span;
        // `max` first: it turns a NaN into 0.
        let (i, tx) = cell_of(((x + 1.0) * s).max(0.0).min(self.top));
        let (j, ty) = cell_of(((y + 1.0) * s).max(0.0).min(self.top));
        let k = j * self.g + i;
        // One bounds check for the four corners.
        let block = &self.v[k..k + self.g + 2];
        let (a, b, c, d) = (&block[0], &block[1], &block[self.g], &block[self.g + 1]);
        let mut out = [0.0; N];
        let (w00, w10) = ((1.0 - tx) * (1.0 - ty), tx * (1.0 - ty));
        let (w01, w11) = ((1.0 - tx) * ty, tx * ty);
        for n in 0..N {
            out[n] = a[n] * w00 + b[n] * w10 + c[n] * w01 + d[n] * w11;
        }
        out
    }
}

/// One class's tables (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct ClassTable {
    /// `[D̄(h), Σ D n]` over the projected half vector: the mean masked facet density, and the
    /// facet-weighted sum of the tilted normals that carry it (see [`mean_facet_lobe`]).
    pub d: DiskTable<4>,
    /// `[Ē_g(w) for each group g, r(w)]`. `Ē_g` is the body-weighted mean of the points' lobe
    /// bound `Ê`, which couples the body to the lobe, over the points of group `g` (see
    /// [`GROUPS`]). `r` is the lobe's energy match: the points' own mean lobe albedo over the
    /// albedo of the class lobe (at most 4). The lobe is scaled by `min(r(wo), r(wi))`, which
    /// is reciprocal and never more than the points give.
    pub dir: DiskTable<{ GROUPS + 1 }>,
    /// `mean(X_j)` over the points of each group (the sum over groups is the class mean).
    pub x_mean: [[f32; 4]; GROUPS],
    /// `1 / (1 − m)`, `m` the coupling's normaliser: at most every point's cosine-weighted
    /// mean of `Ê` (stored inverted: a point's BSDF takes only the inverse).
    pub inv_rest: f32,
    /// Whether the class has any points (a dip has none without gaps).
    pub empty: bool,
    /// Cumulative mass of the cells of `d` (row-major), for sampling half vectors from it: a
    /// piecewise-constant density over the cells of the equal-area map, of mass `D̄ h.z` (the
    /// microfacet sampling density), with an exact pdf (`dω = 2 dA`).
    cdf: Vec<f32>,
    /// That density per cell, in solid angle: what [`ClassTable::pdf_h`] reads, worked out
    /// once from `cdf` so that a pdf costs one lookup (the renderer asks for eight per light
    /// sample).
    cell_pdf: Vec<f32>,
}

impl ClassTable {
    fn cells(&self) -> usize {
        self.d.g - 1
    }

    /// Draw a half vector (class frame) from two uniform numbers; `None` outside the disk.
    pub(crate) fn sample_h(&self, u: [f32; 2]) -> Option<Vec3> {
        let total = *self.cdf.last()?;
        if total <= 0.0 {
            return None;
        }
        let x = u[0].clamp(0.0, 1.0 - f32::EPSILON) * total;
        let k = self
            .cdf
            .partition_point(|&c| c <= x)
            .min(self.cdf.len() - 1);
        let lo = if k == 0 { 0.0 } else { self.cdf[k - 1] };
        let mass = self.cdf[k] - lo;
        let fx = if mass > 0.0 {
            ((x - lo) / mass).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let n = self.cells();
        let (i, j) = (k % n, k / n);
        let step = 2.0 / n as f32;
        let px = -1.0 + (i as f32 + fx) * step;
        let py = -1.0 + (j as f32 + u[1].clamp(0.0, 1.0)) * step;
        let r2 = px * px + py * py;
        (r2 < 1.0).then(|| {
            let z = 1.0 - r2;
            let k = (1.0 + z).sqrt();
            Vec3::new(px * k, py * k, z)
        })
    }

    /// The solid-angle density with which [`ClassTable::sample_h`] draws `h`.
    pub(crate) fn pdf_h(&self, h: Vec3) -> f32 {
        if self.cell_pdf.is_empty() || h.z <= 0.0 {
            return 0.0;
        }
        let n = self.cells();
        let step = 2.0 / n as f32;
        let (x, y) = disk_of(h);
        // Through `i32` (the cheap conversion): `x` and `y` lie in [−1, 1].
        let i = (((x + 1.0) / step).max(0.0) as i32 as usize).min(n - 1);
        let j = (((y + 1.0) / step).max(0.0) as i32 as usize).min(n - 1);
        self.cell_pdf[j * n + i]
    }
}

/// The solid-angle density of each cell of an `n × n` map sampled by `cdf` (none when it has
/// no mass): the cell's share of the mass over its area, and `dA = dω / 2`.
fn cell_pdf(cdf: &[f32], n: usize) -> Vec<f32> {
    let total = cdf.last().copied().unwrap_or(0.0);
    if total <= 0.0 {
        return Vec::new();
    }
    let step = 2.0 / n as f32;
    (0..cdf.len())
        .map(|k| {
            let lo = if k == 0 { 0.0 } else { cdf[k - 1] };
            0.5 * (cdf[k] - lo) / total / (step * step)
        })
        .collect()
}

/// The cumulative cell masses of a half-vector table: `D̄ h.z` at each cell's centre, for
/// cells whose centre lies in the disk.
fn half_vector_cdf(d: &DiskTable<4>) -> Vec<f32> {
    let n = d.g - 1;
    let mut cdf = Vec::with_capacity(n * n);
    let mut acc = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            let cx = -1.0 + (i as f32 + 0.5) * 2.0 / n as f32;
            let cy = -1.0 + (j as f32 + 0.5) * 2.0 / n as f32;
            if cx * cx + cy * cy < 1.0 {
                let h = dir_of_disk(cx, cy);
                acc += f64::from((d.at(cx, cy)[0] * h.z).max(0.0));
            }
            cdf.push(acc as f32);
        }
    }
    cdf
}

/// Groups of points across the yarn, for the body's coupling (each group's mean coupling is
/// a product of its own means). Two or four groups measured no closer to the close-up model
/// than one, and cost a lookup channel each.
pub(crate) const GROUPS: usize = 1;

/// Points across and along a class.
const ACROSS: usize = 32;
const ALONG: usize = 8;
/// Nodes of the half-vector and the direction tables.
const D_NODES: usize = 49;
const DIR_NODES: usize = 17;
const TARGET_NODES: usize = 9;

/// The class tables of a yarn: `[warp, weft][segment]`, in the frame where the thread runs
/// along `x`.
#[derive(Debug)]
pub(crate) struct ClassTables {
    pub classes: [Arc<YarnTables>; 2],
    /// The same tables in each side's local frame, all eight classes side by side, so that
    /// one lookup per direction serves every class (what the distant model's `eval` reads).
    pub sides: [SideTables; 2],
    /// The white base reflectance each population's lobe terms were built with.
    pub specular: [f32; 2],
}

/// How many classes: `[warp, weft] × segment`, class `k = SEGMENTS p + s`.
pub(crate) const CLASSES: usize = 2 * SEGMENTS;
/// Channels of [`SideTables::dir`] per class: `[Ē_g …, r]`.
pub(crate) const DIR_CHANNELS: usize = GROUPS + 1;

/// Every class's tables on one side, in that side's local frame, channel-major (`[channel]
/// [class]`), so that the classes can be worked on as one vector.
#[derive(Debug)]
pub(crate) struct SideTables {
    /// `[D̄ × 8, n̄x × 8, n̄y × 8, n̄z × 8]`, `n̄` normalised, in the local frame.
    pub d: DiskTable<{ 4 * CLASSES }>,
    /// `[Ē_g × 8 for each g, r × 8]`.
    pub dir: DiskTable<{ DIR_CHANNELS * CLASSES }>,
    /// `mean(X_j)` of group `g`, `[j][g][class]`.
    pub x_mean: [[[f32; CLASSES]; GROUPS]; 4],
    /// `1 / (1 − Ē)` of each class's coupling.
    pub inv_rest: [f32; CLASSES],
}

/// The index, in population `p`'s class table on a `g × g` grid, of node `(i, j)` of `side`'s
/// local grid: the quarter turn of [`crate::distant::to_table`], which maps the square grid's
/// nodes onto nodes (the equal-area map turns with the directions).
pub(crate) fn rotated_node(
    side: drawloom_weave::Side,
    p: usize,
    g: usize,
    i: usize,
    j: usize,
) -> usize {
    use drawloom_weave::Side;
    let (i2, j2) = match (p, side) {
        (0, _) => (i, j),
        (_, Side::Front) => (j, g - 1 - i),
        (_, Side::Back) => (g - 1 - j, i),
    };
    j2 * g + i2
}

impl SideTables {
    fn new(classes: &[Arc<YarnTables>; 2], side: drawloom_weave::Side) -> SideTables {
        let g = classes[0][0].d.g;
        // Node (i, j) of the local map, in population p's table: a quarter turn of the
        // square grid, which maps nodes onto nodes.
        let source = |p: usize, i: usize, j: usize| rotated_node(side, p, g, i, j);
        let unrotate = |p: usize, v: Vec3| crate::distant::from_table(side, p, v);
        let mut d = DiskTable::from_nodes(g, vec![[0.0; 4 * CLASSES]; g * g]);
        let gd = classes[0][0].dir.g;
        let mut dir = DiskTable::from_nodes(gd, vec![[0.0; DIR_CHANNELS * CLASSES]; gd * gd]);
        for p in 0..2 {
            for (s, c) in classes[p].iter().enumerate() {
                let k = SEGMENTS * p + s;
                for j in 0..g {
                    for i in 0..g {
                        let v = c.d.v[source(p, i, j)];
                        let n = unrotate(p, Vec3::new(v[1], v[2], v[3]).normalize_or_zero());
                        let out = &mut d.v[j * g + i];
                        out[k] = v[0];
                        out[CLASSES + k] = n.x;
                        out[2 * CLASSES + k] = n.y;
                        out[3 * CLASSES + k] = n.z;
                    }
                }
                for j in 0..gd {
                    for i in 0..gd {
                        let v = c.dir.v[rotated_node(side, p, gd, i, j)];
                        for ch in 0..DIR_CHANNELS {
                            dir.v[j * gd + i][ch * CLASSES + k] = v[ch];
                        }
                    }
                }
            }
        }
        let mut x_mean = [[[0.0; CLASSES]; GROUPS]; 4];
        let mut inv_rest = [0.0; CLASSES];
        for p in 0..2 {
            for (s, c) in classes[p].iter().enumerate() {
                let k = SEGMENTS * p + s;
                inv_rest[k] = c.inv_rest;
                for g in 0..GROUPS {
                    for jx in 0..4 {
                        x_mean[jx][g][k] = c.x_mean[g][jx];
                    }
                }
            }
        }
        SideTables {
            d,
            dir,
            x_mean,
            inv_rest,
        }
    }
}

/// What one yarn's class tables depend on, for sharing them.
#[derive(Clone, Debug, PartialEq)]
struct TableKey {
    /// The yarn's shape, in both slots ([`YarnShape::of_yarn`]); its tables are built as
    /// population 0's.
    shape: YarnShape,
    fibre_sigma: f32,
    specular: f32,
    /// The cover of the thread that crosses under it.
    cover: f32,
}

/// A process-wide cache of things built from parameters alone, so that materials of the same
/// yarn share them: the class tables, the fibre facets' tables, the stray-fibre layer. It keeps
/// the last 32 of each kind.
pub(crate) type Cache<K, V> = OnceLock<Mutex<Vec<(K, Arc<V>)>>>;

/// The value for `key` from `cache`, built by `build` when it is not there yet.
pub(crate) fn shared<K: PartialEq, V>(
    cache: &'static Cache<K, V>,
    key: K,
    build: impl FnOnce(&K) -> V,
) -> Arc<V> {
    let cache = cache.get_or_init(|| Mutex::new(Vec::new()));
    if let Some((_, v)) = cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(k, _)| *k == key)
    {
        return Arc::clone(v);
    }
    // Built outside the lock: two threads may build the same thing once each, never wait.
    let value = Arc::new(build(&key));
    let mut guard = cache.lock().unwrap_or_else(|e| e.into_inner());
    if guard.len() >= 32 {
        guard.remove(0);
    }
    guard.push((key, Arc::clone(&value)));
    value
}

/// Run `a` here and `b` on a second thread where threads can be had (not on a target
/// without them, such as the browser's WASM): the table builders' two-way split.
pub(crate) fn both<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    if threads < 2 {
        return (a(), b());
    }
    // A thread that cannot be started leaves its work to this one: the work waits in a slot
    // that whichever gets to it first empties.
    let work = Mutex::new(Some(b));
    let take = || work.lock().unwrap_or_else(|e| e.into_inner()).take();
    std::thread::scope(|scope| {
        let handle = std::thread::Builder::new()
            .spawn_scoped(scope, || take().map(|b| b()))
            .ok();
        let out_a = a();
        // A panic in a worker is a bug in this module; surface it here.
        let done = handle.and_then(|h| h.join().expect("table worker"));
        let out_b = match done {
            Some(v) => v,
            None => (take().expect("the second half, not run yet"))(),
        };
        (out_a, out_b)
    })
}

/// One yarn's four class tables, in the order of [`Segment`].
pub(crate) type YarnTables = [ClassTable; SEGMENTS];

impl ClassTables {
    /// The tables for the two yarns' shape, fibre facets and specular reflectances (`[warp,
    /// weft]`) and the covers of the crossing threads `[under the warp, under the weft]`,
    /// built once per distinct set and shared. Each yarn's four classes are shared on their
    /// own too: a warp and a weft of the same yarn and cover (most cloth) build them once, and
    /// so do drafts that share a yarn.
    pub(crate) fn shared(
        shape: YarnShape,
        fibres: [&Population; 2],
        specular: [f32; 2],
        covers: [f32; 2],
    ) -> Arc<ClassTables> {
        static CACHE: Cache<[TableKey; 2], ClassTables> = OnceLock::new();
        static YARNS: Cache<TableKey, YarnTables> = OnceLock::new();
        let keys = [0, 1].map(|p| TableKey {
            shape: shape.of_yarn(p),
            fibre_sigma: fibres[p].sigma,
            specular: specular[p],
            cover: (covers[p] * 512.0).round() / 512.0,
        });
        shared(&CACHE, keys.clone(), |keys| {
            let yarns =
                [0, 1].map(|p| shared(&YARNS, keys[p].clone(), |key| yarn_tables(key, fibres[p])));
            let sides = [
                SideTables::new(&yarns, drawloom_weave::Side::Front),
                SideTables::new(&yarns, drawloom_weave::Side::Back),
            ];
            ClassTables {
                classes: yarns,
                sides,
                specular: [keys[0].specular, keys[1].specular],
            }
        })
    }
}

/// One yarn's four classes, split over two threads: the dip, which has twice the points
/// of any other where there are gaps, on one; the rise, the flat and the dive, which is the
/// rise turned and costs little, on the other.
fn yarn_tables(key: &TableKey, fibre: &Population) -> YarnTables {
    let class = |s: Segment, rise: Option<&ClassTable>| class_table(key, fibre, s, rise);
    let ((rise, flat, dive), dip) = both(
        || {
            let rise = class(Segment::Rise, None);
            let flat = class(Segment::Flat, None);
            let dive = class(Segment::Dive, Some(&rise));
            (rise, flat, dive)
        },
        || class(Segment::Dip, None),
    );
    let mut out = [Some(rise), Some(flat), Some(dive), Some(dip)];
    [Segment::Rise, Segment::Flat, Segment::Dive, Segment::Dip]
        .map(|s| out[s as usize].take().expect("each class once"))
}

/// One distinct frame of a class's points, with what the points that share it weigh: their
/// masks summed (for the half-vector table) and their body weights per group (for the lobe
/// bound). A flat float has one frame per place across, whatever the place along.
struct DistinctFrame {
    frame: [Vec3; 3],
    mask: f32,
    body: [f32; GROUPS],
}

/// The distinct frames of `yarn`, whose points fall in `groups`.
fn distinct_frames(yarn: &[(YarnPoint, [f32; 4])], groups: &[usize]) -> Vec<DistinctFrame> {
    let mut frames: Vec<DistinctFrame> = Vec::new();
    for ((pt, x), &g) in yarn.iter().zip(groups) {
        // Points come in runs along the class: the last few frames are the likely match.
        let found = frames
            .iter_mut()
            .rev()
            .take(64)
            .find(|f| f.frame == pt.frame);
        let f = match found {
            Some(f) => f,
            None => {
                frames.push(DistinctFrame {
                    frame: pt.frame,
                    mask: 0.0,
                    body: [0.0; GROUPS],
                });
                frames.last_mut().expect("just pushed")
            }
        };
        f.mask += pt.mask;
        f.body[g] += x[0] + x[2];
    }
    frames
}

/// A class's points as the half-vector table sees them: the fibre direction and the tilted
/// normal of each distinct frame, with its summed mask, side by side.
struct Facets {
    fibre: [Vec<f32>; 3],
    normal: [Vec<f32>; 3],
    mask: Vec<f32>,
}

impl Facets {
    fn new(frames: &[DistinctFrame]) -> Facets {
        let axis = |row: usize, a: usize| frames.iter().map(|f| f.frame[row][a]).collect();
        Facets {
            fibre: [0, 1, 2].map(|a| axis(0, a)),
            normal: [0, 1, 2].map(|a| axis(2, a)),
            mask: frames.iter().map(|f| f.mask).collect(),
        }
    }

    /// The table over half vectors `h` of `[Σ m D(h), Σ m D(h) n]`, over the points whose
    /// normal faces `h`, with `D` from the fibre's table over `|h·fibre|`. Facet by facet over
    /// every node at once: the nodes' sums are independent, so the loop over them runs side
    /// by side where a loop over facets would wait on one running sum.
    fn density_table(&self, fibre: &Population) -> DiskTable<4> {
        let g = D_NODES;
        let read: Vec<usize> = (0..g * g)
            .filter(|&k| DiskTable::<4>::node_read(g, k % g, k / g))
            .collect();
        let nodes: Vec<Vec3> = read
            .iter()
            .map(|&k| DiskTable::<4>::node(g, k % g, k / g))
            .collect();
        let (hx, hy, hz): (Vec<f32>, Vec<f32>, Vec<f32>) = (
            nodes.iter().map(|h| h.x).collect(),
            nodes.iter().map(|h| h.y).collect(),
            nodes.iter().map(|h| h.z).collect(),
        );
        let mut sum = [(); 4].map(|_| vec![0.0f32; nodes.len()]);
        let mut along = vec![0.0f32; nodes.len()];
        for k in 0..self.mask.len() {
            let (fx, fy, fz) = (self.fibre[0][k], self.fibre[1][k], self.fibre[2][k]);
            let (nx, ny, nz) = (self.normal[0][k], self.normal[1][k], self.normal[2][k]);
            let mask = self.mask[k];
            let h = hx.iter().zip(&hy).zip(&hz);
            for (a, ((x, y), z)) in along.iter_mut().zip(h.clone()) {
                *a = fx * x + fy * y + fz * z;
            }
            for (a, ((x, y), z)) in along.iter_mut().zip(h) {
                let facing = nx * x + ny * y + nz * z;
                // Without a branch: a half vector below a facet's plane is about half the time.
                let m = if facing > 0.0 { mask } else { 0.0 };
                *a = m * fibre.d_along(*a);
            }
            let [s0, s1, s2, s3] = &mut sum;
            let sums = s0
                .iter_mut()
                .zip(s1.iter_mut())
                .zip(s2.iter_mut())
                .zip(s3.iter_mut());
            for ((((a, b), c), e), &d) in sums.zip(&along) {
                *a += d;
                *b += d * nx;
                *c += d * ny;
                *e += d * nz;
            }
        }
        let mut v = vec![[0.0f32; 4]; g * g];
        for (i, &k) in read.iter().enumerate() {
            v[k] = [sum[0][i], sum[1][i], sum[2][i], sum[3][i]];
        }
        DiskTable::from_nodes(g, v)
    }
}

/// Integrate one class's points into its tables.
///
/// A dive is a rise turned half round about the normal: its point at `(u, c)` is the rise's
/// at `(−u, −c)` with the frame turned, and its fibre along the same line, whatever the twist.
/// Its half-vector table and lobe match, which depend on the points' frames and masks alone,
/// are the rise's turned (`rise`); the tables that weigh points by their body do not turn, as
/// the helix's phase runs across the yarn one way.
fn class_table(
    key: &TableKey,
    fibre: &Population,
    segment: Segment,
    rise: Option<&ClassTable>,
) -> ClassTable {
    // The key's shape holds this yarn in both slots.
    let pop = 0;
    let cover = key.cover.clamp(0.0, 1.0);
    // (u, c, single) of every point, area-uniform.
    let mut points: Vec<(f32, f32, bool)> = Vec::with_capacity(ACROSS * ALONG * 2);
    // Which points the lobe match takes: every third, counted from the yarn's middle out on
    // either side, so that a rise and a dive, one the other turned, take the same points.
    let mut sampled: Vec<bool> = Vec::with_capacity(ACROSS * ALONG * 2);
    let take = |a: usize, b: usize, half: usize| {
        let folded = (a.min(ACROSS - 1 - a) * ALONG + b) * 2 + half;
        folded % POINT_STEP == 0
    };
    for a in 0..ACROSS {
        let u = -1.0 + 2.0 * (a as f32 + 0.5) / ACROSS as f32;
        for b in 0..ALONG {
            let f = (b as f32 + 0.5) / ALONG as f32;
            match segment {
                Segment::Dip => {
                    if cover < 1.0 {
                        let e = cover + (1.0 - cover) * f;
                        points.push((u, -e, true));
                        points.push((u, e, true));
                        sampled.extend([take(a, b, 0), take(a, b, 1)]);
                    }
                }
                Segment::Rise => points.push((u, -f, f > cover)),
                Segment::Flat | Segment::Dive => points.push((u, f, f > cover)),
            }
            if segment != Segment::Dip {
                sampled.push(take(a, b, 0));
            }
        }
    }
    let shape = &key.shape;
    let yarn: Vec<(YarnPoint, [f32; 4])> = points
        .iter()
        .map(|&(u, c, single)| {
            let pt = shape.point(segment, pop, u, c, single, [Vec3::X, Vec3::Y]);
            (pt, body_factors(pt.mask, pt.t, !single))
        })
        .collect();
    let n = yarn.len().max(1) as f32;
    let inv_mc = 1.0 / fibre.mean_cos;
    let group = |u: f32| {
        let g = ((u + 1.0) * 0.5 * GROUPS as f32) as usize;
        if g >= GROUPS { GROUPS - 1 } else { g }
    };
    let groups: Vec<usize> = points.iter().map(|&(u, _, _)| group(u)).collect();
    let frames = distinct_frames(&yarn, &groups);
    let turned = rise.filter(|_| segment == Segment::Dive);
    let d = match turned {
        Some(rise) => rise.d.turned(|[d, x, y, z]| [d, -x, -y, z]),
        None => {
            let mut d = Facets::new(&frames).density_table(fibre);
            for v in &mut d.v {
                v[0] *= inv_mc / n;
            }
            d
        }
    };
    let f0 = key.specular;
    let mut body_sum = [0.0f32; GROUPS];
    for ((_, x), &g) in yarn.iter().zip(&groups) {
        body_sum[g] += x[0] + x[2];
    }
    let mut dir = DiskTable::<{ GROUPS + 1 }>::build(DIR_NODES, |w| {
        let mut out = [0.0; GROUPS + 1];
        for f in &frames {
            let bound = lobe_bound(fibre, &f.frame, w, f0);
            for g in 0..GROUPS {
                out[g] += f.body[g] * bound;
            }
        }
        for g in 0..GROUPS {
            out[g] /= body_sum[g].max(1e-6);
        }
        out
    });
    // The albedo of the class lobe, over half vectors on every other node of the half-vector
    // table inside the disk (dωi = 4 (wo·h) dωh, dωh = 2 dA), against the points' own.
    let step = 2;
    let cell_area = (2.0 * step as f32 / (D_NODES - 1) as f32).powi(2);
    // Each half vector with its `D̄ dωh` and the mean normal of its facets, normalised.
    let halves: Vec<(Vec3, f32, Vec3)> = (0..D_NODES)
        .step_by(step)
        .flat_map(|j| (0..D_NODES).step_by(step).map(move |i| (i, j)))
        .filter_map(|(i, j)| {
            let (u, v) = DiskTable::<4>::node_uv(D_NODES, i, j);
            let h = DiskTable::<4>::node(D_NODES, i, j);
            let val = d.v[j * D_NODES + i];
            let normal = Vec3::new(val[1], val[2], val[3]).normalize_or_zero();
            (u * u + v * v <= 1.0 && val[0] > 0.0).then_some((h, val[0] * 2.0 * cell_area, normal))
        })
        .collect();
    let ratios: Vec<f32> = match turned {
        Some(rise) => rise.dir.turned(|v| v).v.iter().map(|v| v[GROUPS]).collect(),
        None => {
            // The points' own lobe albedo varies slowly with the direction: taken on a
            // coarser map and read between, it costs a quarter (per cell, the distant model
            // moved by 0.2 % of albedo).
            let draws = LobeDraws::new(fibre);
            let targets = DiskTable::<1>::build(TARGET_NODES, |wo| {
                [lobe_albedo(&draws, &yarn, &sampled, wo, f0)]
            });
            (0..dir.v.len())
                .map(|k| {
                    let (i, j) = (k % DIR_NODES, k / DIR_NODES);
                    if !DiskTable::<{ GROUPS + 1 }>::node_read(DIR_NODES, i, j) {
                        return 1.0;
                    }
                    let wo = DiskTable::<{ GROUPS + 1 }>::node(DIR_NODES, i, j);
                    let mut e = 0.0;
                    for &(h, d_dh, n) in &halves {
                        let oh = wo.dot(h);
                        if oh <= 0.0 {
                            continue;
                        }
                        let wi = crate::reflect(wo, h);
                        if wi.z <= 0.0 {
                            continue;
                        }
                        let fresnel = f0 + (1.0 - f0) * crate::microfacet::schlick_weight(oh);
                        let lobe = facet_lobe(
                            n.dot(wo),
                            n.dot(wi),
                            n.dot(h),
                            1.0 / oh.max(1e-6),
                            wo.z,
                            wi.z,
                        );
                        e += d_dh * lobe * 4.0 * oh * wi.z * fresnel;
                    }
                    let target = targets.at_dir(wo)[0];
                    if e > 1e-6 { (target / e).min(4.0) } else { 1.0 }
                })
                .collect()
        }
    };
    for (v, r) in dir.v.iter_mut().zip(ratios) {
        v[GROUPS] = r;
    }
    let mut x_mean = [[0.0; 4]; GROUPS];
    for ((_, x), &g) in yarn.iter().zip(&groups) {
        for j in 0..4 {
            x_mean[g][j] += x[j] / n;
        }
    }
    // Each point's cosine-weighted mean of Ê, over a stratified set of directions.
    let dirs: Vec<Vec3> = (0..64)
        .map(|k| {
            let (a, b) = ((k % 8) as f32, (k / 8) as f32);
            crate::sample_cosine([(a + 0.5) / 8.0, (b + 0.5) / 8.0])
        })
        .collect();
    let coupling_mean = frames
        .iter()
        .map(|f| {
            dirs.iter()
                .map(|&w| lobe_bound(fibre, &f.frame, w, f0))
                .sum::<f32>()
                / dirs.len() as f32
        })
        .fold(f32::INFINITY, f32::min);
    let cdf = half_vector_cdf(&d);
    let cell_pdf = cell_pdf(&cdf, d.g - 1);
    // The means above are estimates over 64 directions: keep a margin below them.
    let coupling_mean = if coupling_mean.is_finite() {
        (0.95 * coupling_mean).clamp(0.0, 0.9)
    } else {
        0.0
    };
    ClassTable {
        cdf,
        cell_pdf,
        d,
        dir,
        x_mean,
        inv_rest: 1.0 / (1.0 - coupling_mean),
        empty: points.is_empty(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::ClothParams;

    fn key(params: &ClothParams, cover: f32) -> TableKey {
        TableKey {
            shape: YarnShape::new(params, [0.25, 0.3], [0.4, 0.35]).of_yarn(0),
            fibre_sigma: params.warp.fibre_sigma,
            specular: params.warp.specular,
            cover,
        }
    }

    /// The dive's tables taken from the rise turned half round are the ones its own points
    /// give, for twisted yarns of either hand.
    #[test]
    fn a_dive_is_a_rise_turned() {
        for (preset, twist) in [("cotton", Twist::Z), ("silk", Twist::S), ("wool", Twist::Z)] {
            let mut params = ClothParams::default();
            params.set("yarn", preset).unwrap();
            params.warp.twist = twist;
            params.warp.twist_angle_deg = 35.0;
            let key = key(&params, 0.8);
            let fibre = Population::new(params.warp.fibre_sigma);
            let rise = class_table(&key, &fibre, Segment::Rise, None);
            let direct = class_table(&key, &fibre, Segment::Dive, None);
            let turned = class_table(&key, &fibre, Segment::Dive, Some(&rise));
            // Each channel against its own largest value: `D̄` is a mean, `Σ D n` a sum.
            let peak: [f32; 4] = std::array::from_fn(|c| {
                direct.d.v.iter().map(|v| v[c].abs()).fold(0.0f32, f32::max)
            });
            for (a, b) in direct.d.v.iter().zip(&turned.d.v) {
                for c in 0..4 {
                    assert!(
                        (a[c] - b[c]).abs() <= 1e-4 * peak[c],
                        "{preset}: {a:?} vs {b:?}"
                    );
                }
            }
            let worst = direct
                .dir
                .v
                .iter()
                .zip(&turned.dir.v)
                .map(|(a, b)| (a[GROUPS] - b[GROUPS]).abs() / a[GROUPS].max(1e-3))
                .fold(0.0f32, f32::max);
            assert!(worst <= 1e-4, "{preset}: lobe match differs by {worst}");
        }
    }
}
