//! The distant model (paper §4.2, eqs. 1–3, with §4.3 for transmission): what a footprint of
//! many threads does with light — built as the close-up model averaged over the footprint.
//!
//! ## The choice, and why
//!
//! The paper's eq. 3 mixes two facet distributions by the fractions of warp and weft. We keep
//! its idea, a mixture weighted by what the maps say is there, and take its parts from the
//! close-up geometry instead of fitting them: every visible point of thread belongs to one of
//! eight classes (warp or weft × rise, flat, dive, dip; see `yarn`), the texel holds the
//! area fraction `w_k` of each, and
//!
//! ```text
//! f(wo, wi) = (1 − φ) Σ_k w'_k f_k(wo, wi) + φ Σ_p W_p k_r c_p (1 + c_p)/2 / π
//! f_k = D̄_k(h) V̄_k(wo) V̄_k(wi) F_p(wi·h) / 4                                  (eqs. 1, 3, 5)
//!     + [c_p B_k0 + x B_k2 + (c_p B_k1 + x B_k3) b(wo, wi)] / (π (1 − Ē_k))           (body)
//! f_t = Σ_k w'_k [c_p (X̄_k1 − A_k1(wo)) + x (X̄_k3 − A_k3(wo))] HG s(wo, wi) / π         (eqs. 6, 7)
//! B_kj = X̄_kj − A_kj(wo) − A_kj(wi) + A_kj(wo) A_kj(wi) / X̄_kj
//! ```
//!
//! with `D̄_k`, `V̄_k`, `X̄_kj`, `A_kj` the class tables (means over the class's points of the
//! close-up model's own terms), `c_p` the population's mean colour, `x` the crossing colour,
//! `φ` the stray fibres' cover, `b` and `s` the slant's turned-back and transmitted factors.
//! Everything of the draft enters linearly, so a mip texel's BSDF is the average of the cells'
//! below it, and level 0 is the close-up model averaged over the cell up to the one product of
//! means the lobe takes (measured per cell in `tests/physics.rs`). The calibration scalar of
//! the fitted model is gone: nothing is left to calibrate.
//!
//! - **Shot colour** (after eq. 2). The warp lies `warp_depth` thread thicknesses below the
//!   weft, so seen at a slant across the picks (`w` leaning along the warp, local `x`), the
//!   raised picks hide `o(w) = min(1, δ |w.x| / w.z)` of it, `δ` that depth in pick spacings.
//!   The warp classes keep `ν(wo) ν(wi)` of their weight (`ν = 1 − o`, reciprocal), and
//!   `o(wo) o(wi)` of it is seen as flat weft in the colour of the picks beside it
//!   (`Texel::hider_color`); the rest, light that enters between raised picks and is seen
//!   nowhere, is lost, which keeps the mixture within the light given for any pair of
//!   directions. The close-up model does the same at each warp point, so the two agree.
//! - **Sampling.** The lobe of each class is sampled from its `D̄` as a piecewise-constant
//!   density over the projected half vector (exact pdf), the classes in proportion to their
//!   weight; the body by cosine, the transmission by the phase function.
//! - **Gaps** (§4.3) are taken square (`√f_gap` of the cell each way) and closed, as seen at
//!   `θ`, by the cloth's thickness `δ` in cells: opaque at grazing angles.
//! - **Cost.** An `eval` is three table lookups (the direction tables at `wo` and `wi`, 16
//!   channels; the facet table at `h`, 32) and the eight classes' lobes and bodies side by side
//!   in vectors. The lookups weight the four nodes at once (one multiply per node, not a lerp
//!   of lerps) and find their cell with no float-to-integer conversion, the class loops have
//!   no branch in them, and where the processor has AVX2 the whole kernel runs compiled for it
//!   ([`crate::simd`]): callgrind counts 1176 instructions per `eval` before this and 745
//!   after, and 2430 → 1835 per `sample` (a pdf is now one read of a per-cell density, not a
//!   difference of the cumulative table).
//!
//! The back is this same model on the back's maps, where `f_warp` and `f_weft` trade places
//! (the paper: "obtained by exchanging the values of f_warp and f_weft"); its classes are
//! looked up in the back's frame.

// The two populations and four segments index several parallel arrays.
#![allow(clippy::needless_range_loop)]

use std::f32::consts::{FRAC_1_PI, PI};

use drawloom_weave::{SEGMENTS, Segment, Side};
use glam::{Vec3, Vec4};

use crate::microfacet::{TwoLobeHg, schlick};
use crate::simd::twin;
use crate::yarn::{CLASSES, ClassTables, DIR_CHANNELS, GROUPS, SideTables, mean_facet_lobe};
use crate::{BsdfSample, Lobe, Rgb, VertexScatter, luminance, pick, reflect, sample_cosine};

/// A local direction in the frame of population `p`'s class tables (the thread along `x`).
#[inline(always)]
pub(crate) fn to_table(side: Side, p: usize, w: Vec3) -> Vec3 {
    match (p, side) {
        (0, _) => w,
        (_, Side::Front) => Vec3::new(w.y, -w.x, w.z),
        (_, Side::Back) => Vec3::new(-w.y, w.x, w.z),
    }
}

/// The inverse of [`to_table`].
#[inline(always)]
pub(crate) fn from_table(side: Side, p: usize, w: Vec3) -> Vec3 {
    match (p, side) {
        (0, _) => w,
        (_, Side::Front) => Vec3::new(-w.y, w.x, w.z),
        (_, Side::Back) => Vec3::new(w.y, -w.x, w.z),
    }
}

/// What the warp keeps seen along `w` past the raised picks: `1 − min(1, δ |w.x| / w.z)`.
#[inline(always)]
pub(crate) fn warp_seen(depth: f32, w: Vec3) -> f32 {
    if depth <= 0.0 {
        return 1.0;
    }
    1.0 - (depth * w.x.abs() / w.z.max(1e-6)).min(1.0)
}

/// The response of a mixture of classes, for two directions: what both models share (the
/// distant model's whole texel, and the close-up model's stand-in for the warp it sees hidden).
#[derive(Clone, Debug)]
pub(crate) struct ClassMix<'a> {
    pub tables: &'a ClassTables,
    pub side: Side,
    /// `[warp, weft][segment]` area fractions.
    pub w: [[f32; SEGMENTS]; 2],
    pub colors: [Rgb; 2],
    pub cross: Rgb,
    pub f0: [Rgb; 2],
    /// The colour of what hides the warp, and its base reflectance.
    pub hider: Rgb,
    pub hider_f0: Rgb,
    /// `δ` of [`warp_seen`].
    pub warp_depth: f32,
}

/// Looked-up direction-table values of every class, for one direction.
type Dir = [f32; DIR_CHANNELS * CLASSES];

impl ClassMix<'_> {
    #[inline(always)]
    fn side_tables(&self) -> &SideTables {
        &self.tables.sides[usize::from(self.side == Side::Back)]
    }

    /// The direction tables of every class, for `w`.
    #[inline(always)]
    fn dirs(&self, w: Vec3) -> Dir {
        self.side_tables().dir.at_dir(w)
    }

    /// What a reflection needs of `wi` beside `wo` (both above the cloth): the half vector,
    /// its point on the facet table's map and the direction tables at `wi`.
    ///
    /// The map point of `h = s / |s|` (`s = wo + wi`) is `h_xy / √(1 + h_z)`, which is
    /// `s_xy / √(|s| (|s| + s_z))`: one square root and one division fewer on the way to the
    /// facet table, the lookup the rest of `eval` waits for, and the remaining roots and
    /// divisions (`wi`'s map point with the half vector's) taken side by side in one vector.
    #[inline(always)]
    fn pair(&self, wo: Vec3, wi: Vec3) -> Pair {
        let s = wo + wi;
        let len = s.length();
        let roots = Vec4::new(1.0, 1.0 + wi.z.min(1.0), len * (len + s.z), 1.0).sqrt();
        let inv = Vec4::ONE / Vec4::new(len, roots.y, roots.z, 1.0);
        let (wi_disk, h_disk) = ([wi.x * inv.y, wi.y * inv.y], [s.x * inv.z, s.y * inv.z]);
        Pair {
            wi,
            h: s * inv.x,
            h_disk,
            ai: self.side_tables().dir.at(wi_disk[0], wi_disk[1]),
        }
    }

    /// Every class's (lobe, body per unit colour, body per unit crossing colour), unweighted,
    /// for a pair of directions, and `wo·h`: the classes side by side (`[warp, weft]` halves),
    /// as the tables lay them out. The loops run over all eight classes with no branch in
    /// them, so that the compiler makes one 8-wide vector of each (two 4-wide ones without
    /// AVX).
    #[inline(always)]
    fn responses(&self, wo: Vec3, pair: &Pair, back: f32, ao: &Dir) -> Responses {
        let t = self.side_tables();
        let (wi, h, ai) = (pair.wi, pair.h, &pair.ai);
        let oh = wo.dot(h);
        let inv_oh = 1.0 / oh.max(1e-6);
        let dv = t.d.at(pair.h_disk[0], pair.h_disk[1]);
        let mut spec = [0.0; CLASSES];
        if oh > 0.0 {
            let [d, nx, ny, nz] = [0, 1, 2, 3].map(|c| classes(&dv, c));
            let (ro, ri) = (classes(ao, GROUPS), classes(ai, GROUPS));
            for k in 0..CLASSES {
                let no = nx[k] * wo.x + ny[k] * wo.y + nz[k] * wo.z;
                let ni = nx[k] * wi.x + ny[k] * wi.y + nz[k] * wi.z;
                let nh = nx[k] * h.x + ny[k] * h.y + nz[k] * h.z;
                let r = ro[k].min(ri[k]);
                // `facet_lobe`, every class at once.
                let g = (2.0 * nh * inv_oh * no.min(ni)).min(1.0);
                let lobe = g / (4.0 * no.max(wo.z) * ni.max(wi.z));
                let faces = (no > 0.0) & (ni > 0.0) & (nh > 0.0);
                spec[k] = if faces { d[k] * r * lobe } else { 0.0 };
            }
        }
        let (mut body_c, mut body_x) = ([Vec4::ZERO; 2], [Vec4::ZERO; 2]);
        for half in 0..2 {
            let k = 4 * half;
            for g in 0..GROUPS {
                let j = g * CLASSES + k;
                let coupling =
                    (Vec4::ONE - quad(ao, j)) * (Vec4::ONE - quad(ai, j)) * quad(&t.inv_rest, k);
                let m = |jx: usize| quad(&t.x_mean[jx][g], k);
                body_c[half] += coupling * (m(0) + m(1) * back);
                body_x[half] += coupling * (m(2) + m(3) * back);
            }
        }
        let spec = [quad(&spec, 0), quad(&spec, 4)];
        Responses {
            spec,
            body_c,
            body_x,
            oh,
        }
    }

    /// Reflection, from the direction tables of both directions.
    #[inline(always)]
    fn reflect_with(&self, wo: Vec3, pair: &Pair, back: f32, ao: &Dir) -> Rgb {
        let wi = pair.wi;
        let Responses {
            spec,
            body_c,
            body_x,
            oh,
        } = self.responses(wo, pair, back, ao);
        let (seen_o, seen_i) = (
            warp_seen(self.warp_depth, wo),
            warp_seen(self.warp_depth, wi),
        );
        let (seen, hide) = (seen_o * seen_i, (1.0 - seen_o) * (1.0 - seen_i));
        let weight = [Vec4::from_array(self.w[0]), Vec4::from_array(self.w[1])];
        // The warp is seen where the raised picks leave it; what they hide is lost, or seen as
        // flat weft below.
        let hidden = weight[0].element_sum() * hide;
        let weight = [weight[0] * seen, weight[1]];
        let (mut out, mut cross) = (Rgb::ZERO, 0.0);
        for p in 0..2 {
            let sp = weight[p].dot(spec[p]);
            let bc = weight[p].dot(body_c[p]);
            cross += weight[p].dot(body_x[p]);
            out += sp * schlick(self.f0[p], oh) + (bc * FRAC_1_PI) * self.colors[p];
        }
        if hidden > 0.0 {
            // The hidden warp is seen as flat weft in the colour of the picks that hide it.
            let s = Segment::Flat as usize;
            out += hidden
                * (spec[1][s] * schlick(self.hider_f0, oh)
                    + (body_c[1][s] * FRAC_1_PI) * self.hider);
            cross += hidden * body_x[1][s];
        }
        out + (cross * FRAC_1_PI) * self.cross
    }

    /// Light through the threads, per unit of the phase function and the slant's factor: what
    /// the yarn lets through, less what the lobes took on the way out.
    #[inline(always)]
    pub(crate) fn transmit_with(&self, ao: &Dir) -> Rgb {
        let t = self.side_tables();
        let mut out = Rgb::ZERO;
        for p in 0..2 {
            let (mut c, mut x) = (0.0f32, 0.0f32);
            for s in 0..SEGMENTS {
                let (w, k) = (self.w[p][s], SEGMENTS * p + s);
                for g in 0..GROUPS {
                    let through = w * (1.0 - ao[g * CLASSES + k]);
                    c += through * t.x_mean[1][g][k];
                    x += through * t.x_mean[3][g][k];
                }
            }
            out += c * self.colors[p] + x * self.cross;
        }
        out
    }

    /// `(reflection body, transmission)` albedo estimates for lobe selection.
    fn body_estimates(&self) -> (f32, f32) {
        let (lc, lx) = (self.colors.map(luminance), luminance(self.cross));
        let (mut r, mut t) = (0.0, 0.0);
        for p in 0..2 {
            for s in 0..SEGMENTS {
                let w = self.w[p][s];
                if w > 0.0 {
                    for x in &self.tables.classes[p][s].x_mean {
                        r += w * (x[0] * lc[p] + x[2] * lx);
                        t += w * (x[1] * lc[p] + x[3] * lx);
                    }
                }
            }
        }
        (r, t)
    }
}

/// A flat weft of one colour lying over the warp: what the close-up model sees at a warp
/// point where the raised picks hide it. Its reflection comes from that class's own tables:
/// the same value [`ClassMix`] gives a texel of that class alone, for a third of the lookups.
#[derive(Clone, Debug)]
pub(crate) struct FlatWeft<'a> {
    pub tables: &'a ClassTables,
    pub side: Side,
    /// The pick's colour, its base reflectance, and the crossing colour `c_warp ⊙ c_weft`.
    pub color: Rgb,
    pub f0: Rgb,
    pub cross: Rgb,
}

/// What [`FlatWeft::reflect`] reads off its tables for `wo` alone: `wo` in the class's
/// frame and the class's direction table there, worked out once for every `wi` asked about.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WeftFrom {
    pub(crate) ot: Vec3,
    pub(crate) o: [f32; GROUPS + 1],
}

impl FlatWeft<'_> {
    /// The part of [`FlatWeft::reflect`] that depends on `wo` alone.
    #[inline(always)]
    pub(crate) fn from(&self, wo: Vec3) -> WeftFrom {
        let t = &self.tables.classes[1][Segment::Flat as usize];
        let ot = to_table(self.side, 1, wo);
        WeftFrom {
            ot,
            o: t.dir.at_dir(ot),
        }
    }

    /// Reflection from `wo` (as [`FlatWeft::from`] gave it) to `wi`, with `back` the slant's
    /// turned-back factor.
    #[inline(always)]
    pub(crate) fn reflect(&self, from: &WeftFrom, wi: Vec3, back: f32) -> Rgb {
        let t = &self.tables.classes[1][Segment::Flat as usize];
        let (ot, o) = (from.ot, from.o);
        let it = to_table(self.side, 1, wi);
        let h = (ot + it).normalize_or_zero();
        let oh = ot.dot(h);
        let i = t.dir.at_dir(it);
        let mut spec = 0.0;
        if oh > 0.0 {
            let v = t.d.at_dir(h);
            if v[0] > 0.0 {
                spec = v[0] * mean_facet_lobe(&v, ot, it, h) * o[GROUPS].min(i[GROUPS]);
            }
        }
        let (mut c, mut x) = (0.0, 0.0);
        for (g, m) in t.x_mean.iter().enumerate() {
            let coupling = (1.0 - o[g]) * (1.0 - i[g]) * t.inv_rest;
            c += coupling * (m[0] + m[1] * back);
            x += coupling * (m[2] + m[3] * back);
        }
        spec * schlick(self.f0, oh) + (c / PI) * self.color + (x / PI) * self.cross
    }
}

/// A reflected direction `wi` with what [`ClassMix::pair`] works out of it beside `wo`.
struct Pair {
    wi: Vec3,
    h: Vec3,
    h_disk: [f32; 2],
    ai: Dir,
}

/// Every class's response to a pair of directions (see [`ClassMix::responses`]), `[warp,
/// weft]` halves of the segments.
struct Responses {
    spec: [Vec4; 2],
    body_c: [Vec4; 2],
    body_x: [Vec4; 2],
    oh: f32,
}

// The classes go four to a vector: a population's segments.
const _: () = assert!(SEGMENTS == 4);

/// Four classes' values from `v`, from index `k`.
#[inline(always)]
fn quad(v: &[f32], k: usize) -> Vec4 {
    Vec4::from_slice(&v[k..k + 4])
}

/// Channel `c` of every class, from a table laid out `[channel][class]`.
#[inline(always)]
fn classes(v: &[f32], c: usize) -> &[f32; CLASSES] {
    v[c * CLASSES..(c + 1) * CLASSES].try_into().unwrap()
}

/// Everything the distant model needs at one footprint, by value.
#[derive(Clone, Debug)]
pub struct Distant<'a> {
    pub(crate) mix: ClassMix<'a>,
    /// The share of the cloth the stray fibres cover, and what they reflect there.
    pub(crate) fibre_cover: f32,
    pub(crate) fibre_albedo: Rgb,
    /// Slanted paths through the yarn layer.
    pub(crate) slant: crate::Slant,
    pub(crate) hg: TwoLobeHg,
    pub(crate) hg_norm: f32,
    /// `√f_gap`.
    pub(crate) gap_side: f32,
    /// Cloth thickness in cells.
    pub(crate) depth_cells: f32,
}

/// Lobe weights: one per class lobe (`[warp, weft] × segment`), then the body, then the
/// light through.
type Weights = [f32; 2 * SEGMENTS + 2];

impl Distant<'_> {
    /// The colour of the threads seen, weighted by the area each covers (the maps' colour).
    pub fn texture_color(&self) -> Rgb {
        let [warp, weft] = self.mix.w.map(|row| row.iter().sum::<f32>());
        warp * self.mix.colors[0] + weft * self.mix.colors[1]
    }

    twin! {
        /// The value, without the cosine.
        pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb = eval_avx2 / eval_portable;
    }

    /// [`Distant::eval`] as the baseline processor runs it.
    #[inline(always)]
    pub(crate) fn eval_portable(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.eval_with(wo, wi, &self.mix.dirs(wo), self.slant.through(wo.z))
    }

    twin! {
        /// `eval` and `pdf` together, sharing the lookups of `wo`.
        pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) = eval_pdf_avx2 / eval_pdf_portable;
    }

    #[inline(always)]
    pub(crate) fn eval_pdf_portable(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let (ao, s_o) = (self.mix.dirs(wo), self.slant.through(wo.z));
        (
            self.eval_with(wo, wi, &ao, s_o),
            self.pdf_with(wo, wi, &self.weights(&ao, s_o)),
        )
    }

    #[inline(always)]
    fn eval_with(&self, wo: Vec3, wi: Vec3, ao: &Dir, s_o: f32) -> Rgb {
        let open = 1.0 - self.fibre_cover;
        if wi.z > 0.0 {
            let back = self.slant.turned_back(s_o, self.slant.through(wi.z));
            let pair = self.mix.pair(wo, wi);
            open * self.mix.reflect_with(wo, &pair, back, ao)
                + (self.fibre_cover * FRAC_1_PI) * self.fibre_albedo
        } else if wi.z < 0.0 {
            let c = (-wi).dot(wo);
            let slant = self.slant.transmitted(s_o, self.slant.through(wi.z));
            open * self.mix.transmit_with(ao) * (self.hg.eval(c) * self.hg_norm * slant * FRAC_1_PI)
        } else {
            Rgb::ZERO
        }
    }

    #[inline(always)]
    fn weights(&self, ao: &Dir, s_o: f32) -> Weights {
        let mut w = [0.0; 2 * SEGMENTS + 2];
        let open = 1.0 - self.fibre_cover;
        // Each class's lobe in proportion to its albedo towards `wo`: the white thread's `Ē`
        // the tables hold, times the share of it the thread's own base reflectance takes
        // (`luminance(f0) / specular`). The fixed `(f0 + 0.05) r` it replaces drew the lobes
        // as often at grazing views as head on, and too often for their light: the relative
        // spread of `f cos / pdf` on the bench's twill at 35° fell from 0.93 to 0.66 (0.43
        // with the light through folded onto the far side; `cargo bench -p drawloom-cloth
        // --bench sampling`).
        for p in 0..2 {
            let share = luminance(self.mix.f0[p]) / self.mix.tables.specular[p].max(1e-6);
            for s in 0..SEGMENTS {
                let x = self.mix.w[p][s];
                if x > 0.0 && !self.mix.tables.classes[p][s].empty {
                    let k = SEGMENTS * p + s;
                    let e: f32 = (0..GROUPS).map(|g| ao[g * CLASSES + k]).sum();
                    w[p * SEGMENTS + s] = open * x * e * share + 1e-4;
                }
            }
        }
        let (r, t) = self.mix.body_estimates();
        w[2 * SEGMENTS] =
            open * (r + t * (1.0 - s_o)) + self.fibre_cover * luminance(self.fibre_albedo) + 1e-3;
        w[2 * SEGMENTS + 1] = open * t * s_o + 1e-3;
        w
    }

    /// The density of [`Distant::sample`].
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 {
            return 0.0;
        }
        let ao = self.mix.dirs(wo);
        self.pdf_with(wo, wi, &self.weights(&ao, self.slant.through(wo.z)))
    }

    #[inline(always)]
    fn pdf_with(&self, wo: Vec3, wi: Vec3, w: &Weights) -> f32 {
        let total: f32 = w.iter().sum();
        if total <= 0.0 {
            return 0.0;
        }
        let mut pdf = 0.0;
        if wi.z > 0.0 {
            let h = (wo + wi).normalize_or_zero();
            let oh = wo.dot(h);
            if oh > 0.0 && h.z > 0.0 {
                for p in 0..2 {
                    let ht = to_table(self.mix.side, p, h);
                    for s in 0..SEGMENTS {
                        let x = w[p * SEGMENTS + s];
                        if x > 0.0 {
                            pdf += x * self.mix.tables.classes[p][s].pdf_h(ht) / (4.0 * oh);
                        }
                    }
                }
            }
            pdf += w[2 * SEGMENTS] * wi.z / PI;
        } else if wi.z < 0.0 {
            pdf += w[2 * SEGMENTS + 1] * self.hg.pdf_transmission(wo, wi);
        }
        pdf / total
    }

    twin! {
        /// [`crate::CloseUp::answers`] for the distant model, sharing the lookups of `wo`.
        pub fn answers(&self, wo: Vec3, light: Option<(Vec3, bool)>, wi: Option<Vec3>)
            -> crate::Answers = answers_avx2 / answers_portable;
    }

    #[inline(always)]
    pub(crate) fn answers_portable(
        &self,
        wo: Vec3,
        light: Option<(Vec3, bool)>,
        wi: Option<Vec3>,
    ) -> crate::Answers {
        if wo.z <= 0.0 {
            return crate::no_answers(light, wi);
        }
        let (ao, s_o) = (self.mix.dirs(wo), self.slant.through(wo.z));
        let w = self.weights(&ao, s_o);
        (
            light.map(|light| self.at_light(wo, light, &ao, s_o, &w)),
            wi.map(|wi| (self.eval_with(wo, wi, &ao, s_o), self.pdf_with(wo, wi, &w))),
        )
    }

    twin! {
        /// Draw a direction.
        pub fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample>
            = sample_avx2 / sample_portable;
    }

    #[inline(always)]
    pub(crate) fn sample_portable(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let ao = self.mix.dirs(wo);
        let s_o = self.slant.through(wo.z);
        let w = self.weights(&ao, s_o);
        self.sample_with(wo, &ao, s_o, &w, u_lobe, u)
    }

    twin! {
        /// [`crate::Bsdf::vertex`]: a light's value and a sample, sharing the lookups of `wo`
        /// and the lobe weights.
        pub fn vertex(&self, wo: Vec3, light: Option<(Vec3, bool)>, u_lobe: f32, u: [f32; 2])
            -> VertexScatter = vertex_avx2 / vertex_portable;
    }

    #[inline(always)]
    pub(crate) fn vertex_portable(
        &self,
        wo: Vec3,
        light: Option<(Vec3, bool)>,
        u_lobe: f32,
        u: [f32; 2],
    ) -> VertexScatter {
        if wo.z <= 0.0 {
            return VertexScatter::none(light);
        }
        let ao = self.mix.dirs(wo);
        let s_o = self.slant.through(wo.z);
        let w = self.weights(&ao, s_o);
        VertexScatter {
            light: light.map(|light| self.at_light(wo, light, &ao, s_o, &w)),
            sample: self.sample_with(wo, &ao, s_o, &w, u_lobe, u),
        }
    }

    /// The value towards a light at `wl`, and the density there where `with_pdf` asks for
    /// it (0 otherwise): what [`Distant::vertex`] and [`Distant::answers`] give for it.
    #[inline(always)]
    fn at_light(
        &self,
        wo: Vec3,
        (wl, with_pdf): (Vec3, bool),
        ao: &Dir,
        s_o: f32,
        w: &Weights,
    ) -> (Rgb, f32) {
        let f = self.eval_with(wo, wl, ao, s_o);
        (
            f,
            if with_pdf {
                self.pdf_with(wo, wl, w)
            } else {
                0.0
            },
        )
    }

    #[inline(always)]
    fn sample_with(
        &self,
        wo: Vec3,
        ao: &Dir,
        s_o: f32,
        w: &Weights,
        u_lobe: f32,
        u: [f32; 2],
    ) -> Option<BsdfSample> {
        let (lobe, u_within) = pick(w, u_lobe)?;
        let (wi, kind) = if lobe < 2 * SEGMENTS {
            let (p, s) = (lobe / SEGMENTS, lobe % SEGMENTS);
            let ht = self.mix.tables.classes[p][s].sample_h(u)?;
            let h = from_table(self.mix.side, p, ht);
            let wi = reflect(wo, h);
            if wi.z <= 0.0 || wo.dot(h) <= 0.0 {
                return None;
            }
            (wi, Lobe::GlossyReflection)
        } else if lobe == 2 * SEGMENTS {
            (sample_cosine(u), Lobe::DiffuseReflection)
        } else {
            (
                self.hg.sample_transmission(wo, u_within, u)?,
                Lobe::DiffuseTransmission,
            )
        };
        let pdf = self.pdf_with(wo, wi, w);
        (pdf > 0.0).then(|| BsdfSample {
            wi,
            f: self.eval_with(wo, wi, ao, s_o),
            pdf,
            lobe: kind,
        })
    }

    /// Light straight through the gaps along `−wo`.
    pub fn pass_through(&self, wo: Vec3) -> Rgb {
        Rgb::splat(gap_open(self.gap_side, self.depth_cells, wo))
    }
}

/// The open fraction of a cell whose square gap is `gap_side` of it each way, in cloth
/// `depth_cells` thick, seen along `−wo`: `max(0, g − δ tan θ |cos φ|) · max(0, g − δ tan θ |sin φ|)`.
pub(crate) fn gap_open(gap_side: f32, depth_cells: f32, wo: Vec3) -> f32 {
    if gap_side <= 0.0 || wo.z <= 0.0 {
        return 0.0;
    }
    let tan = (1.0 - wo.z * wo.z).max(0.0).sqrt() / wo.z.max(1e-6);
    let horiz = (wo.x * wo.x + wo.y * wo.y).sqrt().max(1e-12);
    let (cx, cy) = ((wo.x / horiz).abs(), (wo.y / horiz).abs());
    let shift = depth_cells * tan;
    (gap_side - shift * cx).max(0.0) * (gap_side - shift * cy).max(0.0)
}
