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
//! exact. Per material, each class's points are integrated once (32 across × 8 along) into:
//!
//! - `D̄(h)`: the mean over the class of the shadow-masked fibre facet distribution, rotated
//!   into the cloth's frame, as a table over the projected half vector;
//! - `V̄(w)`: the class's mean visibility factor `1/max(n_t·w, n·w)` of the tilted frames;
//! - the class means of the four body factors `X_j` (what each point's yarn reflects and lets
//!   through, per unit colour), and of `X_j Ê(w)`, with `Ê` the point's bound on its lobe's
//!   albedo that couples its body to its lobe.
//!
//! The class's response is then `D̄ V̄ V̄` for the lobe (the one approximation: the mean of a
//! product taken as the product of means, measured by `tests/physics.rs` per cell) and, for the
//! body, the exact means of the linear terms of each point's coupling
//! `(1 − Ê(wo))(1 − Ê(wi))`, with the cross term from the means. Everything that depends on the
//! draft (colours, class weights) enters linearly, so a texel's BSDF is the average of the
//! BSDFs of the cells below it. The tables depend on the yarn and the covers, not on the
//! pattern: [`ClassTables::shared`] builds them once per parameter set and hands the same ones
//! to every material that asks.

// Body factors and table channels are parallel arrays indexed together.
#![allow(clippy::needless_range_loop)]

use std::f32::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

use drawloom_weave::{SEGMENTS, Segment};
use glam::Vec3;

use crate::microfacet::Population;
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

/// The yarn parameters that shape its points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct YarnShape {
    flatness: f32,
    crimp: f32,
    shadow: f32,
    cos_psi: f32,
    lean_sin_psi: f32,
    /// Turns of the helix per half cell, `[warp, weft]`.
    turns: [f32; 2],
    tau: f32,
    density: f32,
}

impl YarnShape {
    /// The shape for `params`, with `half_cell_mm` the half cell along each population and
    /// `thickness_mm` its mean thickness.
    pub(crate) fn new(
        params: &ClothParams,
        half_cell_mm: [f32; 2],
        thickness_mm: [f32; 2],
    ) -> Self {
        let psi = params.twist_angle_deg.to_radians();
        let lean = if params.twist == Twist::Z { 1.0 } else { -1.0 };
        // One turn of a fibre at angle ψ round a yarn of diameter d advances π d / tan ψ.
        let turns = [0, 1].map(|p| {
            let pitch = PI * thickness_mm[p].max(1e-3) / psi.tan().max(1e-4);
            (half_cell_mm[p] / pitch).min(64.0)
        });
        YarnShape {
            flatness: params.flatness,
            crimp: params.crimp_deg.to_radians(),
            shadow: params.shadow,
            cos_psi: psi.cos(),
            lean_sin_psi: lean * psi.sin(),
            turns,
            tau: params.tau,
            density: params.density,
        }
    }

    /// The yarn's transmittance averaged over its cross-section and the helix.
    pub(crate) fn mean_transmittance(&self) -> f32 {
        let n = 64;
        let mut sum = 0.0;
        for a in 0..n {
            let u = -1.0 + 2.0 * (a as f32 + 0.5) / n as f32;
            for b in 0..16 {
                sum += (-self.tau * fibre_density(self.density, u, b as f32 / 16.0)).exp();
            }
        }
        sum / (n * 16) as f32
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
        let alpha = self.flatness * u.asin();
        let beta = match segment {
            Segment::Rise | Segment::Dive => self.crimp * c,
            Segment::Flat => 0.0,
            Segment::Dip => -self.crimp * c,
        };
        let (sa, ca) = alpha.sin_cos();
        let (sb, cb) = beta.sin_cos();
        let n_t = (Vec3::Z * (ca * cb) + across * sa + axis * (ca * sb)).normalize();
        let a_t = (axis - axis.dot(n_t) * n_t).normalize();
        let right = a_t.cross(n_t);
        let fibre = (a_t * self.cos_psi + right * self.lean_sin_psi).normalize();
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
            t: (-self.tau * fibre_density(self.density, u, phase)).exp(),
        }
    }
}

/// The point's bound on its lobe's albedo towards `w` (cloth frame), for the white base
/// reflectance `f0` of the coupling: the tilted lobe's albedo, times what the tilt lets the
/// cloth's plane see of it, `min(1, n_t·w / n·w)`.
#[inline]
pub(crate) fn lobe_bound(fibre: &Population, frame: &[Vec3; 3], w: Vec3, f0: f32) -> f32 {
    let l = to_frame(frame, w);
    if l.z <= 0.0 || w.z <= 0.0 {
        return 0.0;
    }
    (l.z / w.z).min(1.0) * fibre.ct_albedo(l, Vec3::splat(f0)).x
}

#[inline(always)]
pub(crate) fn to_frame(frame: &[Vec3; 3], w: Vec3) -> Vec3 {
    Vec3::new(frame[0].dot(w), frame[1].dot(w), frame[2].dot(w))
}

/// A table over the unit disk of projected directions `(w.x, w.y)`, `G × G` nodes over
/// `[−1, 1]²`, bilinear: no trigonometry at lookup.
#[derive(Clone, Debug)]
pub(crate) struct DiskTable<const N: usize> {
    g: usize,
    v: Vec<[f32; N]>,
}

impl<const N: usize> DiskTable<N> {
    /// The direction of node `(i, j)` (nodes outside the disk take the horizon's).
    fn node(g: usize, i: usize, j: usize) -> Vec3 {
        let x = -1.0 + 2.0 * i as f32 / (g - 1) as f32;
        let y = -1.0 + 2.0 * j as f32 / (g - 1) as f32;
        let r2 = x * x + y * y;
        if r2 >= 1.0 {
            let r = r2.sqrt();
            Vec3::new(x / r, y / r, 1e-3).normalize()
        } else {
            Vec3::new(x, y, (1.0 - r2).sqrt())
        }
    }

    fn build(g: usize, mut f: impl FnMut(Vec3) -> [f32; N]) -> Self {
        let mut v = Vec::with_capacity(g * g);
        for j in 0..g {
            for i in 0..g {
                v.push(f(Self::node(g, i, j)));
            }
        }
        DiskTable { g, v }
    }

    #[inline(always)]
    pub(crate) fn at(&self, x: f32, y: f32) -> [f32; N] {
        let s = (self.g - 1) as f32 * 0.5;
        let fx = ((x + 1.0) * s).clamp(0.0, (self.g - 1) as f32 - 1e-4);
        let fy = ((y + 1.0) * s).clamp(0.0, (self.g - 1) as f32 - 1e-4);
        let (i, j) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - i as f32, fy - j as f32);
        let k = j * self.g + i;
        let (a, b, c, d) = (
            &self.v[k],
            &self.v[k + 1],
            &self.v[k + self.g],
            &self.v[k + self.g + 1],
        );
        let mut out = [0.0; N];
        for n in 0..N {
            let lo = a[n] + (b[n] - a[n]) * tx;
            let hi = c[n] + (d[n] - c[n]) * tx;
            out[n] = lo + (hi - lo) * ty;
        }
        out
    }
}

/// One class's tables (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct ClassTable {
    /// `D̄(h)` over the projected half vector.
    pub d: DiskTable<1>,
    /// `[w.z V̄(w), A₀(w) … A₃(w), r(w)]` with `A_j = mean(X_j Ê(w))` and `r` the lobe's
    /// energy match: `mean(mask Ê(w)) / E(w)` (at most 4), `E` the albedo of `D̄ V̄ V̄` itself.
    /// The lobe is scaled by `min(r(wo), r(wi))`: reciprocal, never more than the points' own
    /// bound (the product of means overshoots at grazing, where the points' masking is lost),
    /// and as much as the body's coupling took away for it, so no light is lost either.
    pub dir: DiskTable<6>,
    /// `mean(X_j)`.
    pub x_mean: [f32; 4],
    /// The coupling's normaliser: at most every point's cosine-weighted mean of `Ê`.
    pub coupling_mean: f32,
    /// Whether the class has any points (a dip has none without gaps).
    pub empty: bool,
    /// Cumulative mass of the cells of `d` (row-major), for sampling half vectors from it:
    /// `D̄` per solid angle is `D̄ h.z` per unit of projected area, so a piecewise-constant
    /// density over the projected cells samples `h ∝ D̄ h.z` with an exact pdf.
    cdf: Vec<f32>,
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
        (r2 < 1.0).then(|| Vec3::new(px, py, (1.0 - r2).sqrt()))
    }

    /// The solid-angle density with which [`ClassTable::sample_h`] draws `h`.
    pub(crate) fn pdf_h(&self, h: Vec3) -> f32 {
        let Some(&total) = self.cdf.last() else {
            return 0.0;
        };
        if total <= 0.0 || h.z <= 0.0 {
            return 0.0;
        }
        let n = self.cells();
        let step = 2.0 / n as f32;
        let i = (((h.x + 1.0) / step) as usize).min(n - 1);
        let j = (((h.y + 1.0) / step) as usize).min(n - 1);
        let k = j * n + i;
        let lo = if k == 0 { 0.0 } else { self.cdf[k - 1] };
        (self.cdf[k] - lo) / total / (step * step) * h.z
    }
}

/// The cumulative cell masses of a half-vector table: the mean of each cell's corners, for
/// cells whose centre lies in the disk.
fn half_vector_cdf(d: &DiskTable<1>) -> Vec<f32> {
    let n = d.g - 1;
    let mut cdf = Vec::with_capacity(n * n);
    let mut acc = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            let cx = -1.0 + (i as f32 + 0.5) * 2.0 / n as f32;
            let cy = -1.0 + (j as f32 + 0.5) * 2.0 / n as f32;
            if cx * cx + cy * cy < 1.0 {
                let k = j * d.g + i;
                let m = 0.25 * (d.v[k][0] + d.v[k + 1][0] + d.v[k + d.g][0] + d.v[k + d.g + 1][0]);
                acc += f64::from(m.max(0.0));
            }
            cdf.push(acc as f32);
        }
    }
    cdf
}

/// Points across and along a class.
const ACROSS: usize = 32;
const ALONG: usize = 8;
/// Nodes of the half-vector and the direction tables.
const D_NODES: usize = 65;
const DIR_NODES: usize = 25;

/// The class tables of a yarn: `[warp, weft][segment]`, in the frame where the thread runs
/// along `x`.
#[derive(Debug)]
pub(crate) struct ClassTables {
    pub classes: [[ClassTable; SEGMENTS]; 2],
}

/// What the class tables depend on, for sharing them.
#[derive(Clone, Debug, PartialEq)]
struct TableKey {
    shape: YarnShape,
    fibre_sigma: f32,
    specular: f32,
    covers: [f32; 2],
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

impl ClassTables {
    /// The tables for a yarn, its specular reflectance and the covers of the crossing threads
    /// `[under the warp, under the weft]`, built once per distinct set and shared.
    pub(crate) fn shared(
        shape: YarnShape,
        fibre: &Population,
        specular: f32,
        covers: [f32; 2],
    ) -> Arc<ClassTables> {
        static CACHE: Cache<TableKey, ClassTables> = OnceLock::new();
        let key = TableKey {
            shape,
            fibre_sigma: fibre.sigma,
            specular,
            covers: covers.map(|c| (c * 512.0).round() / 512.0),
        };
        shared(&CACHE, key, |key| Self::build(key, fibre))
    }

    fn build(key: &TableKey, fibre: &Population) -> ClassTables {
        let jobs: Vec<(usize, Segment)> = (0..2)
            .flat_map(|p| {
                [Segment::Rise, Segment::Flat, Segment::Dive, Segment::Dip].map(|s| (p, s))
            })
            .collect();
        let mut built: Vec<Option<ClassTable>> = vec![None; jobs.len()];
        std::thread::scope(|scope| {
            let halves = built
                .chunks_mut(jobs.len() / 2)
                .zip(jobs.chunks(jobs.len() / 2));
            let handles: Vec<_> = halves
                .map(|(out, jobs)| {
                    scope.spawn(move || {
                        for (slot, &(p, s)) in out.iter_mut().zip(jobs) {
                            *slot = Some(class_table(key, fibre, p, s));
                        }
                    })
                })
                .collect();
            for h in handles {
                // A panic in a worker is a bug in this module; surface it here.
                h.join().expect("class table worker");
            }
        });
        let mut it = built.into_iter().map(|t| t.expect("every class built"));
        let mut row = || std::array::from_fn(|_| it.next().expect("eight classes"));
        let classes = [row(), row()];
        ClassTables { classes }
    }
}

/// Integrate one class's points into its tables.
fn class_table(key: &TableKey, fibre: &Population, pop: usize, segment: Segment) -> ClassTable {
    let cover = key.covers[pop].clamp(0.0, 1.0);
    // (u, c, single) of every point, area-uniform.
    let mut points: Vec<(f32, f32, bool)> = Vec::with_capacity(ACROSS * ALONG * 2);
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
                    }
                }
                Segment::Rise => points.push((u, -f, f > cover)),
                Segment::Flat | Segment::Dive => points.push((u, f, f > cover)),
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
    let mask_sum: f32 = yarn.iter().map(|(p, _)| p.mask).sum::<f32>().max(1e-6);
    let inv_mc = 1.0 / fibre.mean_cos;
    let d = DiskTable::<1>::build(D_NODES, |h| {
        let mut sum = 0.0;
        for (pt, _) in &yarn {
            let hl = to_frame(&pt.frame, h);
            if hl.z > 0.0 {
                sum += pt.mask * fibre.d(hl);
            }
        }
        [sum * inv_mc / n]
    });
    let f0 = key.specular;
    let mut dir = DiskTable::<6>::build(DIR_NODES, |w| {
        let mut out = [0.0; 6];
        for (pt, x) in &yarn {
            let l = to_frame(&pt.frame, w);
            if l.z > 0.0 {
                out[0] += pt.mask * w.z / l.z.max(w.z);
            }
            let e = lobe_bound(fibre, &pt.frame, w, f0);
            for j in 0..4 {
                out[1 + j] += x[j] * e;
            }
            out[5] += pt.mask * e;
        }
        out[0] /= mask_sum;
        for v in &mut out[1..] {
            *v /= n;
        }
        out
    });
    // The albedo of the product-of-means lobe, over half vectors on every other node of the
    // half-vector table (dωi = 4 (wo·h) dωh, dωh = dA / h.z), against the points' bound.
    let step = 2;
    let cell_area = (2.0 * step as f32 / (D_NODES - 1) as f32).powi(2);
    let halves: Vec<(Vec3, f32)> = (0..D_NODES)
        .step_by(step)
        .flat_map(|j| (0..D_NODES).step_by(step).map(move |i| (i, j)))
        .filter_map(|(i, j)| {
            let h = DiskTable::<1>::node(D_NODES, i, j);
            (h.z > 0.01).then(|| (h, d.v[j * D_NODES + i][0] * cell_area / h.z))
        })
        .collect();
    let vz = |w: Vec3, table: &DiskTable<6>| table.at(w.x, w.y)[0];
    let ratios: Vec<f32> = (0..dir.v.len())
        .map(|k| {
            let (i, j) = (k % DIR_NODES, k / DIR_NODES);
            let wo = DiskTable::<6>::node(DIR_NODES, i, j);
            let mut e = 0.0;
            for &(h, dh) in &halves {
                let oh = wo.dot(h);
                if oh <= 0.0 {
                    continue;
                }
                let wi = 2.0 * oh * h - wo;
                if wi.z <= 0.0 {
                    continue;
                }
                let fresnel = f0 + (1.0 - f0) * crate::microfacet::schlick_weight(oh);
                e += dh * vz(wi, &dir) * oh * fresnel;
            }
            let e = e * dir.v[k][0] / wo.z.max(1e-3);
            let target = dir.v[k][5];
            if e > 1e-6 { (target / e).min(4.0) } else { 1.0 }
        })
        .collect();
    for (v, r) in dir.v.iter_mut().zip(ratios) {
        v[5] = r;
    }
    let mut x_mean = [0.0; 4];
    for (_, x) in &yarn {
        for j in 0..4 {
            x_mean[j] += x[j] / n;
        }
    }
    // Each point's cosine-weighted mean of Ê, over a stratified set of directions.
    let dirs: Vec<Vec3> = (0..64)
        .map(|k| {
            let (a, b) = ((k % 8) as f32, (k / 8) as f32);
            crate::sample_cosine([(a + 0.5) / 8.0, (b + 0.5) / 8.0])
        })
        .collect();
    let coupling_mean = yarn
        .iter()
        .map(|(pt, _)| {
            dirs.iter()
                .map(|&w| lobe_bound(fibre, &pt.frame, w, f0))
                .sum::<f32>()
                / dirs.len() as f32
        })
        .fold(f32::INFINITY, f32::min);
    let cdf = half_vector_cdf(&d);
    ClassTable {
        cdf,
        d,
        dir,
        x_mean,
        // The means above are estimates over 64 directions: keep a margin below them.
        coupling_mean: if coupling_mean.is_finite() {
            (0.95 * coupling_mean).clamp(0.0, 0.9)
        } else {
            0.0
        },
        empty: points.is_empty(),
    }
}
