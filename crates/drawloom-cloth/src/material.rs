//! [`ClothMaterial`]: a weave and its parameters, with every table built once; and the blend
//! between the close-up and the distant model (paper §5, step 2).
//!
//! A footprint of radius `φ` cells (the pixel's footprint on the cloth, from ray differentials)
//! picks the model: below `near_cells` (0.5) only the close-up model, above `far_cells` (2)
//! only the distant one, and in between both, weighted by `smoothstep` in `log2 φ`.

use std::f32::consts::PI;

use drawloom_weave::{PointQuery, Region, Side, ThreadKind, Visible, Weave, WeaveMaps};
use glam::Vec3;

use crate::closeup::{CloseUp, GapProbe, Surface};
use crate::distant::Distant;
use crate::microfacet::{Population, TwoLobeHg};
use crate::params::{ClothParams, ParamError, Twist};
use crate::{Bsdf, BsdfSample, Rgb};

/// The footprint of a pixel on the cloth: two axes in fabric millimetres (ray differentials).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// First axis, mm.
    pub a: [f32; 2],
    /// Second axis, mm.
    pub b: [f32; 2],
}

impl Footprint {
    /// A round footprint of radius `r` mm.
    pub fn round(r: f32) -> Footprint {
        Footprint {
            a: [r, 0.0],
            b: [0.0, r],
        }
    }

    /// The radius of the round footprint of the same area.
    pub fn radius(&self) -> f32 {
        let la = self.a[0].hypot(self.a[1]);
        let lb = self.b[0].hypot(self.b[1]);
        (la * lb).sqrt()
    }
}

/// The close-up and distant models of one point, blended.
#[derive(Clone, Debug)]
pub struct Blend<'a> {
    /// The close-up model.
    pub near: CloseUp<'a>,
    /// The distant model.
    pub far: Distant<'a>,
    /// Weight of the distant model, in `(0, 1)`.
    pub w: f32,
}

impl Blend<'_> {
    /// The value, without the cosine.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        (1.0 - self.w) * self.near.eval(wo, wi) + self.w * self.far.eval(wo, wi)
    }

    /// The density of [`Blend::sample`].
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        (1.0 - self.w) * self.near.pdf(wo, wi) + self.w * self.far.pdf(wo, wi)
    }

    /// `eval` and `pdf` together.
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        let (fn_, pn) = self.near.eval_pdf(wo, wi);
        let (ff, pf) = self.far.eval_pdf(wo, wi);
        (
            (1.0 - self.w) * fn_ + self.w * ff,
            (1.0 - self.w) * pn + self.w * pf,
        )
    }

    /// Draw from one model or the other, in proportion to the blend.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        let s = if u_lobe < self.w {
            self.far.sample(wo, u_lobe / self.w, u)?
        } else {
            self.near
                .sample(wo, (u_lobe - self.w) / (1.0 - self.w), u)?
        };
        let (f, pdf) = self.eval_pdf(wo, s.wi);
        (pdf > 0.0).then_some(BsdfSample { f, pdf, ..s })
    }

    /// Light straight through along `−wo`.
    pub fn pass_through(&self, wo: Vec3) -> Rgb {
        (1.0 - self.w) * self.near.pass_through(wo) + self.w * self.far.pass_through(wo)
    }
}

/// A woven cloth material: the weave's maps, the parameters, and the tables built from them.
#[derive(Clone, Debug)]
pub struct ClothMaterial {
    params: ClothParams,
    /// The weave the maps were made from (for callers that check a render against it).
    weave: Weave,
    maps: WeaveMaps,
    /// `[side][population]`: indices into `populations`.
    distant_pop: [[usize; 2]; 2],
    populations: Vec<Population>,
    fibre_pop: Population,
    hg: TwoLobeHg,
    hg_norm: f32,
    /// Thread transmittance averaged over the cross-section and the twist.
    t_mean: f32,
    /// Slanted paths through the yarn layer, for both models: the layer's mean transmittance
    /// decides how much a slant stops (the same in both, so they agree where they blend).
    slant: crate::Slant,
    depth_mm: f32,
    mean_thickness_mm: f32,
    /// The step at which a line of sight through a gap is checked: half the thinnest
    /// thread, so no thread can lie between two steps unseen.
    probe_step_mm: f32,
    /// `[lobe, body][side][population]`: the close-up model's mean shadow mask.
    masks: [[[f32; 2]; 2]; 2],
    /// The stray fibres, when there are any.
    fibres: Option<FibreMask>,
    /// The fraction of each side they cover.
    fibre_cover: [f32; 2],
    /// The twist angle's `cos ψ`, `± sin ψ` (the lean) and `tan ψ`, once, not at every hit.
    twist_trig: [f32; 3],
    /// `√3 σ(L)`, the close-up normal's largest bend, for floats of `L = 1..` cells.
    beta_max: [f32; BETA_MAX_FLOATS],
    /// Per side, the scale of the distant model's lobes that makes their mean over the cloth
    /// the close-up model's mean (see [`ClothMaterial::calibrate_lobes`]).
    lobe_scale: [f32; 2],
}

/// Float lengths whose bend [`ClothMaterial`] tabulates; longer ones compute it.
const BETA_MAX_FLOATS: usize = 32;

/// Fibre density across a yarn (`u ∈ [−1, 1]`) at twist phase `phase` (turns): thickest on
/// the axis, where the light's path through the yarn is longest, and ±25 % along the helix.
fn fibre_density(params: &ClothParams, u: f32, phase: f32) -> f32 {
    let path = (1.0 - u * u).max(0.0).sqrt();
    params.density * (0.35 + 0.65 * path) * (1.0 + 0.25 * (2.0 * PI * phase).cos())
}

/// The body of a thread (eq. 6 as a layer that lets `t` through and scatters the rest back,
/// both tinted by the thread's colour), alone and lying over a second thread, by the adding
/// rule of two diffuse layers: `R = R₁ + T₁² R₂ / (1 − R₁R₂)`, `T = T₁T₂ / (1 − R₁R₂)`.
///
/// Returns `((R, T) per unit colour of a single thread, (R/c_top, T) of a crossing)` where the
/// crossing's colours enter through `c_pair = c_top ⊙ c_below` (the adding rule needs only the
/// product when, as here, the top colour is factored out of `R`). With white threads the pair
/// conserves energy exactly: `R + T = 1`.
fn layers(t: f32, c_pair: Rgb) -> ((f32, f32), (Rgb, Rgb)) {
    let r = 1.0 - t;
    let denom = (Rgb::ONE - r * r * c_pair).max(Rgb::splat(1e-4));
    // R/c_top = r + t² r c_below / (1 − r² c_top c_below); with c_pair = c_top c_below and
    // c_below ≈ c_pair / c_top folded into the top colour the caller applies.
    let double_r = Rgb::splat(r) + t * t * r * c_pair / denom;
    let double_t = t * t * c_pair / denom;
    ((r, t), (double_r, double_t))
}

#[inline]
fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// A 32-bit integer hash (for the stray fibres: deterministic, no state).
#[inline]
fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// The shadow mask (after eq. 5) at a point: darker towards the ends of a float, over the half
/// cell where it dives, darker still in a dip and in single-thread regions beside gaps, and a
/// little towards the yarn's edges.
fn shadow_mask(p: &ClothParams, q: &PointQuery, v: &Visible) -> f32 {
    let ends = if v.float_cells == 0 {
        1.0 - p.shadow * 0.8
    } else if v.dives_at_ends {
        let d_end = v.along.min(1.0 - v.along) * v.float_cells as f32;
        1.0 - p.shadow * (1.0 - smoothstep(d_end / 0.5))
    } else {
        1.0
    };
    let single = matches!(q.region, Region::WarpOnly | Region::WeftOnly);
    let beside_gap = if single { 1.0 - 0.3 * p.shadow } else { 1.0 };
    let edges = 1.0 - 0.5 * p.shadow * v.across.powi(4);
    (ends * beside_gap * edges).clamp(0.0, 1.0)
}

/// The stray fibres (eq. 4), drawn once into a periodic bit mask per side, so that asking
/// whether a point is under a fibre is one lookup. The fibres come from a hash per 1 mm tile
/// (start, angle, length, bend: short sine-bent strands); the layer repeats every 16 mm or so
/// (a whole number of tiles), far beyond what reads as a pattern.
#[derive(Clone, Debug)]
struct FibreMask {
    period_mm: f32,
    res: usize,
    bits: [Vec<u64>; 2],
}

impl FibreMask {
    fn new(p: &ClothParams) -> Option<FibreMask> {
        if p.fibre_density <= 0.0 || p.fibre_length_mm <= 0.0 || p.fibre_width_mm <= 0.0 {
            return None;
        }
        let tile = p.fibre_length_mm.max(1.0);
        let tiles = ((16.0 / tile).round() as i32).max(1);
        let period_mm = tiles as f32 * tile;
        let res =
            ((period_mm / (p.fibre_width_mm / 1.5).min(0.008)).ceil() as usize).clamp(64, 4096);
        let px = period_mm / res as f32;
        let words = (res * res).div_ceil(64);
        let per_tile = p.fibre_density * tile * tile;
        let half_w = 0.5 * p.fibre_width_mm;
        let reach = (half_w / px).ceil() as i64 + 1;
        let mut bits = [vec![0u64; words], vec![0u64; words]];
        for (k_side, mask) in bits.iter_mut().enumerate() {
            let seed = p.seed ^ if k_side == 0 { 0 } else { 0x9e37_79b9 };
            for cy in 0..tiles {
                for cx in 0..tiles {
                    let base =
                        hash(seed ^ hash((cx as u32).wrapping_mul(73_856_093) ^ hash(cy as u32)));
                    let count = ((per_tile + unit(base)).floor() as u32).min(256);
                    for k in 0..count {
                        let bits = hash(base.wrapping_add(k.wrapping_mul(0x9e37_79b9)));
                        let byte = |n: u32| ((bits >> (8 * n)) & 0xff) as f32 / 256.0;
                        let len = p.fibre_length_mm * (0.5 + byte(3));
                        let p0 = [(cx as f32 + byte(0)) * tile, (cy as f32 + byte(1)) * tile];
                        let angle = byte(2) * PI;
                        let amp = 0.15 * len * (unit(hash(bits)) - 0.5);
                        let (d, n) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
                        let steps = ((len / (0.5 * px)).ceil() as usize).max(2);
                        for st in 0..=steps {
                            let sv = len * st as f32 / steps as f32;
                            let bend = amp * (PI * sv / len).sin();
                            let c = [
                                p0[0] + sv * d[0] + bend * n[0],
                                p0[1] + sv * d[1] + bend * n[1],
                            ];
                            let (ix, iy) = ((c[0] / px).floor() as i64, (c[1] / px).floor() as i64);
                            for oy in -reach..=reach {
                                for ox in -reach..=reach {
                                    let (qx, qy) = (ix + ox, iy + oy);
                                    let (dx, dy) = (
                                        (qx as f32 + 0.5) * px - c[0],
                                        (qy as f32 + 0.5) * px - c[1],
                                    );
                                    if dx * dx + dy * dy > half_w * half_w {
                                        continue;
                                    }
                                    let (wx, wy) = (
                                        qx.rem_euclid(res as i64) as usize,
                                        qy.rem_euclid(res as i64) as usize,
                                    );
                                    let bit = wy * res + wx;
                                    mask[bit / 64] |= 1 << (bit % 64);
                                }
                            }
                        }
                    }
                }
            }
        }
        Some(FibreMask {
            period_mm,
            res,
            bits,
        })
    }

    /// The fraction of each side the fibres cover.
    fn coverage(&self) -> [f32; 2] {
        let total = (self.res * self.res) as f32;
        self.bits
            .each_ref()
            .map(|b| b.iter().map(|w| w.count_ones()).sum::<u32>() as f32 / total)
    }

    #[inline]
    fn covers(&self, side: Side, x: f32, y: f32) -> bool {
        let scale = self.res as f32 / self.period_mm;
        let wrap = |v: f32| ((v * scale).floor() as i64).rem_euclid(self.res as i64) as usize;
        let bit = wrap(y) * self.res + wrap(x);
        let mask = &self.bits[usize::from(side == Side::Back)];
        mask[bit / 64] >> (bit % 64) & 1 != 0
    }
}

/// The mean shadow mask of each population on each side, `[lobe, body][side][warp, weft]`, over a grid of
/// points of the repeat: the distant model darkens by it, so that the close-up model averaged
/// over a cell and the distant model agree.
fn mean_masks(p: &ClothParams, maps: &WeaveMaps) -> [[[f32; 2]; 2]; 2] {
    let n = 64;
    let mut out = [[[1.0f32; 2]; 2]; 2];
    for (s, side) in [Side::Front, Side::Back].into_iter().enumerate() {
        let mut sum = [0f64; 2];
        let mut body = [0f64; 2];
        let mut count = [0usize; 2];
        for a in 0..n {
            for b in 0..n {
                // A rotated lattice, so that no row of points lines up with the threads.
                let fx = (a as f32 + 0.5 + 0.37 * b as f32) / n as f32;
                let fy = (b as f32 + 0.5) / n as f32;
                let q = maps.query(side, fx * maps.width_mm(), fy * maps.height_mm());
                if let Some(v) = q.visible {
                    let k = match v.kind {
                        ThreadKind::Warp => 0,
                        ThreadKind::Weft => 1,
                    };
                    let mask = shadow_mask(p, &q, &v);
                    sum[k] += f64::from(mask);
                    body[k] += f64::from(crate::closeup::body_mask(mask));
                    count[k] += 1;
                }
            }
        }
        for k in 0..2 {
            if count[k] > 0 {
                out[0][s][k] = (sum[k] / count[k] as f64) as f32;
                out[1][s][k] = (body[k] / count[k] as f64) as f32;
            }
        }
    }
    out
}

impl ClothMaterial {
    /// Build the material for `weave` (tables for each thread population, both sides).
    pub fn new(weave: &Weave, params: ClothParams) -> Result<ClothMaterial, ParamError> {
        params.validate()?;
        let maps = WeaveMaps::new(weave);
        let mut populations: Vec<Population> = Vec::new();
        let index_of = |sigma: f32, pops: &mut Vec<Population>| -> usize {
            // Widths that round alike share their tables.
            let key = (sigma * 200.0).round() / 200.0;
            if let Some(k) = pops.iter().position(|p| (p.sigma - key).abs() < 1e-6) {
                return k;
            }
            pops.push(Population::new(key));
            pops.len() - 1
        };
        let mut distant_pop = [[0usize; 2]; 2];
        for (s, side) in [Side::Front, Side::Back].into_iter().enumerate() {
            let (lw, lf) = weave.mean_floats(side);
            distant_pop[s][0] = index_of(params.sigma_for(lw), &mut populations);
            distant_pop[s][1] = index_of(params.sigma_for(lf), &mut populations);
        }
        let fibre_pop = Population::new(params.fibre_sigma);
        let hg = TwoLobeHg {
            g1: params.hg_g1,
            g2: params.hg_g2,
            w: params.hg_w,
        };
        let hg_norm = hg.hemisphere_normalisation();
        let n = 64;
        let mut t_sum = 0.0;
        for a in 0..n {
            let u = -1.0 + 2.0 * (a as f32 + 0.5) / n as f32;
            for b in 0..16 {
                let phase = b as f32 / 16.0;
                t_sum += (-params.tau * fibre_density(&params, u, phase)).exp();
            }
        }
        let t_mean = t_sum / (n * 16) as f32;
        let thickness: f32 = weave
            .warp
            .iter()
            .chain(&weave.weft)
            .map(|t| t.thickness_mm)
            .sum::<f32>()
            / (weave.warp.len() + weave.weft.len()).max(1) as f32;
        let masks = mean_masks(&params, &maps);
        let fibres = FibreMask::new(&params);
        let fibre_cover = fibres.as_ref().map_or([0.0; 2], FibreMask::coverage);
        let psi = params.twist_angle_deg.to_radians();
        let lean = if params.twist == Twist::Z { 1.0 } else { -1.0 };
        let twist_trig = [psi.cos(), lean * psi.sin(), psi.tan()];
        let beta_max = std::array::from_fn(|k| 3f32.sqrt() * params.sigma_for((k + 1) as f32));
        let mut material = ClothMaterial {
            slant: crate::Slant::new(t_mean),
            lobe_scale: [1.0; 2],
            twist_trig,
            beta_max,
            masks,
            fibres,
            fibre_cover,
            depth_mm: params.thickness_scale * thickness,
            mean_thickness_mm: thickness.max(1e-3),
            probe_step_mm: 0.5
                * weave
                    .warp
                    .iter()
                    .chain(&weave.weft)
                    .map(|t| t.thickness_mm)
                    .fold(f32::INFINITY, f32::min)
                    .clamp(1e-3, 1e3),
            params,
            weave: weave.clone(),
            maps,
            distant_pop,
            populations,
            fibre_pop,
            hg,
            hg_norm,
            t_mean,
        };
        material.lobe_scale = material.calibrate_lobes();
        Ok(material)
    }

    /// The distant model is the close-up one seen from afar, so where one blends into the
    /// other the image must not jump. Their diffuse parts agree by construction (the same
    /// colours, transmittance and mean shadow masks), but their lobes are different shapes:
    /// cylindrical Gaussians over whole floats against a twisted fibre lobe on a curved yarn,
    /// whose means over the cloth differ by up to a factor of two in some directions. So each
    /// side's distant lobes are scaled (never above their own energy bound) to make the
    /// distant model's mean over the cloth and over a fixed set of direction pairs that of the
    /// close-up model, as a mip level is the mean of the level below it. The body takes what
    /// the scaled lobes leave, so the two are solved together, by a few fixed-point steps.
    fn calibrate_lobes(&self) -> [f32; 2] {
        let dir = |cos_t: f32, phi: f32| {
            let s = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            Vec3::new(s * phi.cos(), s * phi.sin(), cos_t)
        };
        // Direction pairs from 10° to 75° off the normal, low-discrepancy in both, each with
        // its mirror image in the diagonal (x and y exchanged), so that the back of a weave
        // and the front of its transpose are calibrated alike.
        let swap = |w: Vec3| Vec3::new(w.y, w.x, w.z);
        let pairs: Vec<(Vec3, Vec3)> = (0..24)
            .flat_map(|k| {
                let f = |a: f32| (k as f32 * a + 0.5).fract();
                let c = |u: f32| 0.985 - u * (0.985 - 0.26);
                let (wo, wi) = (
                    dir(c(f(0.618_034)), 2.0 * PI * f(0.754_878)),
                    dir(c(f(0.569_840)), 2.0 * PI * f(0.841_271)),
                );
                [(wo, wi), (swap(wo), swap(wi))]
            })
            .collect();
        // A regular grid of midpoints over the repeat (the same set for a transposed weave).
        let n = 24;
        let points: Vec<(f32, f32)> = (0..n * n)
            .map(|k| {
                let (a, b) = (k % n, k / n);
                (
                    (a as f32 + 0.5) / n as f32 * self.maps.width_mm(),
                    (b as f32 + 0.5) / n as f32 * self.maps.height_mm(),
                )
            })
            .collect();
        let mut scale = [1.0f32; 2];
        for (s, side) in [Side::Front, Side::Back].into_iter().enumerate() {
            let mut near = 0f64;
            let mut texels = Vec::with_capacity(points.len());
            for &(x, y) in &points {
                let close = self.close_up(side, x, y);
                for &(wo, wi) in &pairs {
                    near += f64::from(crate::luminance(close.eval(wo, wi)));
                }
                texels.push(self.maps.texel_at(side, 0, x, y));
            }
            // The distant total with lobes scaled by k: its body, and its lobes at k = 1.
            let parts = |k: f32| {
                let (mut body, mut lobes) = (0f64, 0f64);
                for texel in &texels {
                    let mut far = self.distant_with_lobes(side, texel, k);
                    let mut total = 0f64;
                    for &(wo, wi) in &pairs {
                        total += f64::from(crate::luminance(far.eval(wo, wi)));
                    }
                    far.shade = [0.0; 2];
                    let mut b = 0f64;
                    for &(wo, wi) in &pairs {
                        b += f64::from(crate::luminance(far.eval(wo, wi)));
                    }
                    body += b;
                    lobes += total - b;
                }
                (body, lobes / f64::from(k.max(1e-6)))
            };
            // The lobes take what the close-up model reflects beyond the distant body; the
            // body itself takes what the scaled lobes leave, so solve for both together.
            let top = self.masks[0][s]
                .iter()
                .fold(0f32, |m, &v| m.max(v * (1.0 - self.fibre_cover[s])));
            let mut k = 1.0f32;
            for _ in 0..4 {
                let (body, unit_lobes) = parts(k);
                if unit_lobes <= 1e-9 {
                    break;
                }
                k = (((near - body) / unit_lobes) as f32).clamp(0.25, 1.0 / top.max(1e-3));
            }
            scale[s] = k;
        }
        scale
    }

    /// The parameters.
    pub fn params(&self) -> &ClothParams {
        &self.params
    }

    /// The weave: the drawdown and the threads.
    pub fn weave(&self) -> &Weave {
        &self.weave
    }

    /// The weave maps.
    pub fn maps(&self) -> &WeaveMaps {
        &self.maps
    }

    /// The thread transmittance `T̄` of the distant model.
    pub fn mean_transmittance(&self) -> f32 {
        self.t_mean
    }

    /// The distant model's Gaussian widths, `[side][warp, weft]`.
    pub fn sigmas(&self) -> [[f32; 2]; 2] {
        self.distant_pop
            .map(|side| side.map(|k| self.populations[k].sigma))
    }

    /// The weight of the distant model for a footprint of radius `radius_mm`.
    pub fn far_weight(&self, radius_mm: f32) -> f32 {
        let cells = radius_mm / self.maps.cell_mm();
        if cells <= self.params.near_cells {
            return 0.0;
        }
        if cells >= self.params.far_cells {
            return 1.0;
        }
        let lo = self.params.near_cells.max(1e-6).log2();
        let hi = self.params.far_cells.log2();
        smoothstep((cells.log2() - lo) / (hi - lo).max(1e-6))
    }

    /// The BSDF at fabric point `(x, y)` mm on `side`, for a footprint.
    pub fn bsdf(&self, side: Side, x: f32, y: f32, footprint: Footprint) -> Bsdf<'_> {
        let w = self.far_weight(footprint.radius());
        if w >= 1.0 {
            Bsdf::Distant(self.distant(side, x, y, footprint))
        } else if w <= 0.0 {
            Bsdf::CloseUp(self.close_up(side, x, y))
        } else {
            Bsdf::Blend(Blend {
                near: self.close_up(side, x, y),
                far: self.distant(side, x, y, footprint),
                w,
            })
        }
    }

    /// What [`Bsdf::pass_through`] of [`ClothMaterial::bsdf`] would give, without building the
    /// BSDF: for shadow rays, which only need to know how much gets through.
    pub fn pass_through(&self, side: Side, x: f32, y: f32, footprint: Footprint, wo: Vec3) -> Rgb {
        let w = self.far_weight(footprint.radius());
        let far = if w > 0.0 {
            let t = self.maps.lookup_aniso(side, x, y, footprint.a, footprint.b);
            let depth = self.depth_mm / self.maps.cell_mm();
            crate::distant::gap_open(t.gap.max(0.0).sqrt(), depth, wo)
        } else {
            0.0
        };
        let near = if w < 1.0 {
            let q = self.maps.query(side, x, y);
            let open = q.visible.is_none()
                && GapProbe {
                    maps: &self.maps,
                    side,
                    x,
                    y,
                    depth_mm: self.depth_mm,
                    step_mm: self.probe_step_mm,
                }
                .open(wo);
            if open { 1.0 } else { 0.0 }
        } else {
            0.0
        };
        Rgb::splat((1.0 - w) * near + w * far)
    }

    /// The distant model from the maps filtered over `footprint`.
    pub fn distant(&self, side: Side, x: f32, y: f32, footprint: Footprint) -> Distant<'_> {
        let t = self.maps.lookup_aniso(side, x, y, footprint.a, footprint.b);
        self.distant_from_texel(side, &t)
    }

    /// The distant model for a texel of the maps.
    pub fn distant_from_texel(&self, side: Side, t: &drawloom_weave::Texel) -> Distant<'_> {
        let k = self.lobe_scale[match side {
            Side::Front => 0,
            Side::Back => 1,
        }];
        self.distant_with_lobes(side, t, k)
    }

    /// The distant model with its lobes scaled by `k` (the calibration).
    fn distant_with_lobes(&self, side: Side, t: &drawloom_weave::Texel, k: f32) -> Distant<'_> {
        let s = match side {
            Side::Front => 0,
            Side::Back => 1,
        };
        let p = &self.params;
        let threads = (t.warp + t.weft).max(0.0);
        let frac = if threads > 0.0 {
            [t.warp / threads, t.weft / threads]
        } else {
            [0.0, 0.0]
        };
        let mean = |c: [f32; 3], f: f32| {
            if f > 1e-6 {
                (Rgb::from(c) / f).min(Rgb::ONE)
            } else {
                Rgb::ZERO
            }
        };
        let colors = [mean(t.warp_color, t.warp), mean(t.weft_color, t.weft)];
        let cross_total = t.warp_cross + t.weft_cross;
        let cross_color = mean(t.cross_color, cross_total);
        let chi = [
            if t.warp > 1e-6 {
                (t.warp_cross / t.warp).clamp(0.0, 1.0)
            } else {
                0.0
            },
            if t.weft > 1e-6 {
                (t.weft_cross / t.weft).clamp(0.0, 1.0)
            } else {
                0.0
            },
        ];
        let tm = self.t_mean;
        let (single, double) = layers(tm, cross_color);
        let body_t_p: [Rgb; 2] =
            [0, 1].map(|k| (1.0 - chi[k]) * single.1 * colors[k] + chi[k] * double.1);
        let t_max = body_t_p[0].max(body_t_p[1]);
        let body_r: [Rgb; 2] = [0, 1].map(|k| {
            let r = (1.0 - chi[k]) * single.0 * colors[k] + chi[k] * double.0 * colors[k];
            // With the shot-colour shift the weights of the two change with the angle: keep
            // each body's reflection within what the more transmissive one leaves.
            r.min(Rgb::ONE - t_max)
        });
        // Stray fibres cover `φ` of the cloth, in the close-up model's Lambertian albedo
        // k_r (1 + c)/2 over each thread: the distant model mixes them in, so the two agree.
        let phi = self.fibre_cover[s];
        let open = 1.0 - phi;
        let shade = self.masks[0][s].map(|m| (m * open * k).min(1.0));
        let body_shade = self.masks[1][s];
        let fibre = |c: Rgb| p.fibre_kr * (Rgb::ONE + c) * 0.5;
        let body_r = [0, 1].map(|k| {
            (open * body_r[k] * body_shade[k] + phi * fibre(colors[k])).min(Rgb::ONE - t_max)
        });
        let body_t =
            open * (frac[0] * body_shade[0] * body_t_p[0] + frac[1] * body_shade[1] * body_t_p[1]);
        let f0 = colors.map(|c| p.specular * Rgb::ONE.lerp(c, p.specular_tint));
        let pops = [
            &self.populations[self.distant_pop[s][0]],
            &self.populations[self.distant_pop[s][1]],
        ];
        let f0_bound = f0[0].max(f0[1]);
        let lobe_k = k;
        let mean_e = (lobe_k
            * (frac[0] * pops[0].ash_mean_albedo(f0_bound)
                + frac[1] * pops[1].ash_mean_albedo(f0_bound)))
        .min(Rgb::splat(0.999));
        Distant {
            pops,
            inv_mean_rest: Rgb::ONE / (Rgb::ONE - mean_e),
            lobe_k,
            frac,
            shade,
            threads: (1.0 - t.gap).clamp(0.0, 1.0),
            f0_bound,
            f0,
            body_r,
            body_t,
            slant: self.slant,
            shot: p.grazing_weft,
            hg: self.hg,
            hg_norm: self.hg_norm,
            gap_side: t.gap.max(0.0).sqrt(),
            depth_cells: self.depth_mm / self.maps.cell_mm(),
        }
    }

    /// Whether a stray fibre covers `(x, y)` on `side`.
    #[inline]
    pub fn fibre_at(&self, side: Side, x: f32, y: f32) -> bool {
        self.fibres.as_ref().is_some_and(|m| m.covers(side, x, y))
    }

    /// The close-up model at fabric point `(x, y)` mm on `side`.
    pub fn close_up(&self, side: Side, x: f32, y: f32) -> CloseUp<'_> {
        let p = &self.params;
        let q = self.maps.query(side, x, y);
        let base = CloseUp {
            surface: Surface::Gap,
            fibre_pop: &self.fibre_pop,
            hg: self.hg,
            hg_norm: self.hg_norm,
            slant: self.slant,
            gap: None,
        };
        let Some(v) = q.visible else {
            return CloseUp {
                gap: Some(GapProbe {
                    maps: &self.maps,
                    side,
                    x,
                    y,
                    depth_mm: self.depth_mm,
                    step_mm: self.probe_step_mm,
                }),
                ..base
            };
        };
        let color = Rgb::from(v.color).min(Rgb::ONE);
        if self.fibre_at(side, x, y) {
            return CloseUp {
                surface: Surface::Fibre {
                    albedo: p.fibre_kr * (Rgb::ONE + color) * 0.5,
                },
                ..base
            };
        }
        // Directions of increasing `along` and `across` in the local frame (see the contract:
        // x is the warp, y = t_warp × n, which is fabric +x on the front and −x on the back).
        let sx = if side == Side::Front { 1.0 } else { -1.0 };
        let (axis, across) = match v.kind {
            ThreadKind::Warp => (Vec3::X, Vec3::Y * sx),
            ThreadKind::Weft => (Vec3::Y * sx, Vec3::X),
        };
        let alpha = p.flatness * v.across.clamp(-1.0, 1.0).asin();
        let dip = v.float_cells == 0;
        let float_cells = v.float_cells.max(1);
        let beta_max = match self.beta_max.get(float_cells - 1) {
            Some(&b) => b,
            None => 3f32.sqrt() * p.sigma_for(float_cells as f32),
        };
        let beta = if dip {
            beta_max * (1.0 - 2.0 * v.along)
        } else if v.dives_at_ends {
            beta_max * (2.0 * v.along - 1.0)
        } else {
            0.0
        };
        let n_t = (Vec3::Z * alpha.cos() * beta.cos()
            + across * alpha.sin()
            + axis * alpha.cos() * beta.sin())
        .normalize();
        let a_t = (axis - axis.dot(n_t) * n_t).normalize();
        let right = a_t.cross(n_t);
        let [cos_psi, lean_sin_psi, tan_psi] = self.twist_trig;
        let fibre = (a_t * cos_psi + right * lean_sin_psi).normalize();
        let frame = [fibre, n_t.cross(fibre), n_t];

        let mask = shadow_mask(p, &q, &v);

        // Eq. 6 at this point of the yarn, with the twist's helix phase.
        let cell = self.maps.cell_mm();
        let along_mm = v.along * v.float_cells.max(1) as f32 * cell;
        let phase = along_mm * tan_psi / (PI * self.mean_thickness_mm) + 0.5 * v.across;
        let t = (-p.tau * fibre_density(p, v.across, phase)).exp();
        let (body_r, body_t) = match q.beneath {
            Some(below) => {
                let below = Rgb::from(below).min(Rgb::ONE);
                let ((_, _), (r2, t2)) = layers(t, color * below);
                (r2 * color, t2)
            }
            None => ((1.0 - t) * color, t * color),
        };
        CloseUp {
            surface: Surface::Thread {
                frame,
                f0: p.specular * Rgb::ONE.lerp(color, p.specular_tint),
                body_r,
                body_t,
                mask,
            },
            ..base
        }
    }
}
