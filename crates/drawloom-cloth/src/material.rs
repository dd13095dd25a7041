//! [`ClothMaterial`]: a weave and its parameters, with every table built once; and the blend
//! between the close-up and the distant model (paper §5, step 2).
//!
//! A footprint of radius `φ` cells (the pixel's footprint on the cloth, from ray differentials)
//! picks the model: below `near_cells` (0.5) only the close-up model, above `far_cells` (2)
//! only the distant one, and in between both, weighted by `smoothstep` in `log2 φ`.

use std::f32::consts::PI;

use std::sync::{Arc, OnceLock};

use drawloom_weave::fastmath::floor as fast_floor;
use drawloom_weave::{Region, Side, Texel, ThreadKind, Weave, WeaveMaps};
use glam::Vec3;

use crate::closeup::{CloseUp, GapProbe, Hiding, Surface};
use crate::distant::{ClassMix, Distant, FlatWeft};
use crate::microfacet::{Population, TwoLobeHg};
use crate::params::{ClothParams, ParamError};
use crate::sampling::hash32 as hash;
use crate::yarn::{Cache, ClassTables, YarnShape, shared};
use crate::{Bsdf, BsdfSample, Rgb, VertexScatter};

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
        // Not `hypot`, a library call: a footprint's axes are far from overflowing.
        let la = (self.a[0] * self.a[0] + self.a[1] * self.a[1]).sqrt();
        let lb = (self.b[0] * self.b[0] + self.b[1] * self.b[1]).sqrt();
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
        self.vertex(wo, None, u_lobe, u).sample
    }

    /// [`crate::Bsdf::vertex`]: the light's value and a sample. The model drawn from gives
    /// its value and density at its own sample and at the light in one call (sharing its
    /// work of `wo`); the other model is asked about both directions. One by one, each
    /// model worked out `wo` twice or three times: in the band between near and far (most
    /// of the lamp under a dim sky at 160 × 120) that was a third of a sample.
    pub fn vertex(
        &self,
        wo: Vec3,
        light: Option<(Vec3, bool)>,
        u_lobe: f32,
        u: [f32; 2],
    ) -> VertexScatter {
        let w = self.w;
        // The blend of the two models' `(value, density)`, near first.
        let mix = |(fn_, pn): (Rgb, f32), (ff, pf): (Rgb, f32)| {
            ((1.0 - w) * fn_ + w * ff, (1.0 - w) * pn + w * pf)
        };
        let far_drawn = u_lobe < w;
        let drawn = if far_drawn {
            self.far.vertex(wo, light, u_lobe / w, u)
        } else {
            self.near.vertex(wo, light, (u_lobe - w) / (1.0 - w), u)
        };
        let sampled = drawn.sample.as_ref().map(|s| s.wi);
        let (at_light, at_sample) = if far_drawn {
            self.near.answers(wo, light, sampled)
        } else {
            self.far.answers(wo, light, sampled)
        };
        let pair = |drawn: (Rgb, f32), theirs: (Rgb, f32)| {
            if far_drawn {
                mix(theirs, drawn)
            } else {
                mix(drawn, theirs)
            }
        };
        VertexScatter {
            light: drawn.light.zip(at_light).map(|(d, t)| pair(d, t)),
            sample: drawn.sample.zip(at_sample).and_then(|(s, t)| {
                let (f, pdf) = pair((s.f, s.pdf), t);
                (pdf > 0.0).then_some(BsdfSample { f, pdf, ..s })
            }),
        }
    }

    /// Light straight through along `−wo`.
    pub fn pass_through(&self, wo: Vec3) -> Rgb {
        (1.0 - self.w) * self.near.pass_through(wo) + self.w * self.far.pass_through(wo)
    }
}

/// A woven cloth material: the weave's maps, the parameters, and the tables built from them.
#[derive(Clone, Debug)]
pub struct ClothMaterial {
    pub(crate) params: ClothParams,
    /// The weave the maps were made from (for callers that check a render against it).
    pub(crate) weave: Weave,
    pub(crate) maps: WeaveMaps,
    pub(crate) shape: YarnShape,
    /// The class tables of the distant model (shared between materials of the same yarn).
    pub(crate) tables: Arc<ClassTables>,
    /// Each yarn's fibre facets, `[warp, weft]`.
    pub(crate) fibre_pops: [Arc<Population>; 2],
    pub(crate) hg: TwoLobeHg,
    pub(crate) hg_norm: f32,
    /// Thread transmittance averaged over the cross-section and the twist.
    pub(crate) t_mean: f32,
    /// Slanted paths through the yarn layer, for both models: the layer's mean transmittance
    /// decides how much a slant stops (the same in both, so they agree where they blend).
    pub(crate) slant: crate::Slant,
    pub(crate) depth_mm: f32,
    /// How far the warp lies below the weft, in pick spacings (`δ` of the shot colour).
    pub(crate) warp_depth: f32,
    /// The step at which a line of sight through a gap is checked: half the thinnest
    /// thread, so no thread can lie between two steps unseen.
    pub(crate) probe_step_mm: f32,
    /// The stray fibres, when there are any.
    pub(crate) fibres: Arc<Option<FibreMask>>,
    /// The fraction of each side they cover.
    pub(crate) fibre_cover: [f32; 2],
}

#[inline]
fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

#[inline]
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// The stray fibres (eq. 4), drawn once into a periodic bit mask per side, so that asking
/// whether a point is under a fibre is one lookup. The fibres come from a hash per 1 mm tile
/// (start, angle, length, bend: short sine-bent strands); the layer repeats every 16 mm or so
/// (a whole number of tiles), far beyond what reads as a pattern.
#[derive(Clone, Debug)]
pub(crate) struct FibreMask {
    period_mm: f32,
    pub(crate) res: usize,
    /// `res / period_mm` and `1 / res`, worked out once, not at every point.
    pub(crate) cells_per_mm: f32,
    pub(crate) inv_res: f32,
    /// `res` as a float (a conversion of an unsigned integer is ten instructions).
    pub(crate) res_f32: f32,
    /// Per side, the cells row by row, `res + 1` to a row and `res + 1` rows: the last row
    /// and column repeat the first, so that a cell's neighbours right and below are the next
    /// bit and the next row without wrapping, and a cell and its right neighbour are read in
    /// one load (two bytes, and two bytes of padding at the end).
    pub(crate) cells: [Vec<u8>; 2],
    /// The fraction of each side the fibres cover.
    coverage: [f32; 2],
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
        let mut bits = [vec![0u64; words], vec![0u64; words]];
        // The two sides are drawn side by side, one thread each.
        let draw_side = |k_side: usize, mask: &mut [u64]| {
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
                        let amp = 0.3 * len * (unit(hash(bits)) - 0.5);
                        let (d, n) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
                        // The bent strand as a polyline of chords four cells long (the bend,
                        // at most 0.15 of a length of at least 0.4 mm, makes a chord stray from
                        // the curve by under a tenth of a cell), and every cell whose centre
                        // lies within half a width of a chord set.
                        let chords = ((len / (4.0 * px)).ceil() as usize).max(2);
                        let at = |st: usize| {
                            let sv = len * st as f32 / chords as f32;
                            let bend = amp * (PI * sv / len).sin();
                            [
                                p0[0] + sv * d[0] + bend * n[0],
                                p0[1] + sv * d[1] + bend * n[1],
                            ]
                        };
                        let mut a = at(0);
                        for st in 1..=chords {
                            let b = at(st);
                            stamp_chord(mask, res, px, half_w, a, b);
                            a = b;
                        }
                    }
                }
            }
        };
        let [front, back] = &mut bits;
        crate::yarn::both(|| draw_side(0, front), || draw_side(1, back));
        let total = (res * res) as f32;
        Some(FibreMask {
            period_mm,
            res,
            cells_per_mm: res as f32 / period_mm,
            inv_res: 1.0 / res as f32,
            res_f32: res as f32,
            cells: bits.each_ref().map(|b| padded(b, res)),
            coverage: bits
                .each_ref()
                .map(|b| b.iter().map(|w| w.count_ones()).sum::<u32>() as f32 / total),
        })
    }

    /// The fraction of each side the fibres cover.
    fn coverage(&self) -> [f32; 2] {
        self.coverage
    }

    /// Whether cell `(cx, cy)` (each below `res`) of `side`'s mask is set.
    fn cell(&self, side: usize, cx: usize, cy: usize) -> bool {
        let k = cy * (self.res + 1) + cx;
        self.cells[side][k / 8] >> (k % 8) & 1 != 0
    }

    #[inline]
    fn covers(&self, side: Side, x: f32, y: f32) -> bool {
        self.cover(side, x, y) >= 0.5
    }

    /// The cell `c mod res` of an integral cell coordinate `c`, as `(c as i64).rem_euclid(res)`
    /// gives it, without its 64-bit integer division (the dearest instruction of a close-up
    /// sample, two a point): below 2²³, with `res` below 2²³ too, every step is exact in `f32`
    /// (the quotient from a product may be one off, which the comparisons put right, and its
    /// product with `res` stays below 2²⁴); beyond, the division.
    #[inline(always)]
    pub(crate) fn wrap(&self, c: f32) -> usize {
        let n = self.res_f32;
        // NaN fails the comparison too.
        if !(c.abs() < 8_388_608.0 && n < 8_388_608.0) {
            return (c as i64).rem_euclid(self.res as i64) as usize;
        }
        let r = c - fast_floor(c * self.inv_res) * n;
        let r = if r < 0.0 {
            r + n
        } else if r >= n {
            r - n
        } else {
            r
        };
        // `r` is a whole number in `[0, res)`.
        drawloom_weave::fastmath::index(r)
    }

    /// The share of `(x, y)` a fibre covers: the mask's cells interpolated bilinearly, so a
    /// fibre's edge is soft over one cell (a few µm), and the mean over the layer is the mask's.
    #[inline]
    pub(crate) fn cover(&self, side: Side, x: f32, y: f32) -> f32 {
        let scale = self.cells_per_mm;
        let (fx, fy) = (x * scale - 0.5, y * scale - 0.5);
        let (x0, y0) = (fast_floor(fx), fast_floor(fy));
        let (tx, ty) = (fx - x0, fy - y0);
        // Each axis wraps once; the padding holds the next cell right and below.
        let [b00, b10, b01, b11] = self.corners(side, self.wrap(x0), self.wrap(y0));
        let lo = b00 * (1.0 - tx) + b10 * tx;
        let hi = b01 * (1.0 - tx) + b11 * tx;
        lo * (1.0 - ty) + hi * ty
    }

    /// Cell `(cx, cy)` of `side` (each below `res`) and its neighbours right, below, and
    /// right and below, as 0 or 1: two loads of two bytes, each a cell and its right
    /// neighbour, from the padded cells.
    #[inline(always)]
    pub(crate) fn corners(&self, side: Side, cx: usize, cy: usize) -> [f32; 4] {
        let cells = &self.cells[usize::from(side == Side::Back)];
        let pair = |k: usize| {
            let b: [u8; 2] = cells[k / 8..k / 8 + 2].try_into().expect("two bytes");
            u16::from_le_bytes(b) >> (k % 8)
        };
        let k = cy * (self.res + 1) + cx;
        let (row, below) = (pair(k), pair(k + self.res + 1));
        let bit = |pair: u16, right: u16| f32::from(u8::from(pair >> right & 1 != 0));
        [bit(row, 0), bit(row, 1), bit(below, 0), bit(below, 1)]
    }
}

/// A point on the stray-fibre mask: the mask, the side and the point (mm).
pub(crate) type FibreAt<'a> = (&'a FibreMask, Side, f32, f32);

/// The `res × res` cells of `bits` (row by row, 64 to a word) as [`FibreMask::cells`] holds
/// them: `res + 1` to a row and `res + 1` rows, the last of each repeating the first.
fn padded(bits: &[u64], res: usize) -> Vec<u8> {
    let stride = res + 1;
    // Two bytes of padding: the last cell's pair is read as two bytes.
    let mut out = vec![0u8; (stride * stride).div_ceil(8) + 2];
    let mut set = |cx: usize, cy: usize| {
        let j = cy * stride + cx;
        out[j / 8] |= 1 << (j % 8);
    };
    // Set cells only (the fibres cover a small share), each where it lies and, on the first
    // row or column, again in the repeated last.
    for (w, &word) in bits.iter().enumerate() {
        let mut rest = word;
        while rest != 0 {
            let k = 64 * w + rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if k >= res * res {
                break;
            }
            let (cx, cy) = (k % res, k / res);
            set(cx, cy);
            if cx == 0 {
                set(res, cy);
            }
            if cy == 0 {
                set(cx, res);
            }
            if cx == 0 && cy == 0 {
                set(res, res);
            }
        }
    }
    out
}

/// Set, in the periodic `res × res` bit mask of cells `px` wide, every cell whose centre lies
/// within `half_w` of the chord from `a` to `b` (mm). Row by row: the capsule round the chord
/// is convex, so each row of centres meets it in one run, the union of what the row meets of
/// the two end discs and of the band between them.
fn stamp_chord(mask: &mut [u64], res: usize, px: f32, half_w: f32, a: [f32; 2], b: [f32; 2]) {
    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
    let len = (ex * ex + ey * ey).sqrt();
    let r2 = half_w * half_w;
    let n = res as i64;
    // A strand starts within one period and is shorter than one, so one step of wrapping
    // brings a cell back; `rem_euclid` (a division) is only for what lies further.
    let wrap = |q: i64| {
        if q < 0 {
            if q >= -n { q + n } else { q.rem_euclid(n) }
        } else if q >= n {
            if q < 2 * n { q - n } else { q.rem_euclid(n) }
        } else {
            q
        }
    };
    // `lo ≤ k x + m ≤ hi` as an interval of `x`.
    let solve = |k: f32, m: f32, lo: f32, hi: f32| -> Option<(f32, f32)> {
        if k.abs() < 1e-12 {
            return (lo <= m && m <= hi).then_some((f32::NEG_INFINITY, f32::INFINITY));
        }
        let (x0, x1) = ((lo - m) / k, (hi - m) / k);
        Some((x0.min(x1), x0.max(x1)))
    };
    // Floor and ceiling by conversion: without SSE 4.1 `f32::floor` is a call.
    let floor = |x: f32| {
        let i = x as i64;
        if (i as f32) > x { i - 1 } else { i }
    };
    let ceil = |x: f32| -floor(-x);
    let y_lo = ceil((a[1].min(b[1]) - half_w) / px - 0.5);
    let y_hi = floor((a[1].max(b[1]) + half_w) / px - 0.5);
    for qy in y_lo..=y_hi {
        let cy = (qy as f32 + 0.5) * px;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        let mut take = |run: Option<(f32, f32)>| {
            if let Some((l, h)) = run.filter(|(l, h)| l <= h) {
                lo = lo.min(l);
                hi = hi.max(h);
            }
        };
        for end in [a, b] {
            let dy = cy - end[1];
            if dy * dy <= r2 {
                let s = (r2 - dy * dy).sqrt();
                take(Some((end[0] - s, end[0] + s)));
            }
        }
        if len > 1e-9 {
            // Along the chord, t ∈ [0, len²]; across it, within `half_w · len`.
            let dy = cy - a[1];
            let along = solve(ex, dy * ey - a[0] * ex, 0.0, len * len);
            let across = solve(ey, -dy * ex - a[0] * ey, -half_w * len, half_w * len);
            if let (Some(p), Some(q)) = (along, across) {
                take(Some((p.0.max(q.0), p.1.min(q.1))));
            }
        }
        if lo > hi {
            continue;
        }
        let wy = wrap(qy) as usize * res;
        let x_lo = ceil(lo / px - 0.5);
        let x_hi = floor(hi / px - 0.5);
        for qx in x_lo..=x_hi {
            let bit = wy + wrap(qx) as usize;
            mask[bit / 64] |= 1 << (bit % 64);
        }
    }
}

fn mean(values: impl Iterator<Item = f32>) -> f32 {
    let (mut sum, mut n) = (0f64, 0usize);
    for v in values {
        sum += f64::from(v);
        n += 1;
    }
    if n == 0 { 0.0 } else { (sum / n as f64) as f32 }
}

impl ClothMaterial {
    /// Build the material for `weave`: its maps, and the yarn's class tables (shared with
    /// every other material of the same yarn and covers).
    pub fn new(weave: &Weave, params: ClothParams) -> Result<ClothMaterial, ParamError> {
        params.validate()?;
        let maps = WeaveMaps::new(weave);
        let spacing = |t: &[drawloom_weave::Thread]| mean(t.iter().map(|t| t.spacing_mm));
        let thick = |t: &[drawloom_weave::Thread]| mean(t.iter().map(|t| t.thickness_mm));
        let cover = |t: &[drawloom_weave::Thread]| mean(t.iter().map(|t| t.cover()));
        // A warp runs along the picks, so its half cell is half a pick spacing.
        let half_cell = [0.5 * spacing(&weave.weft), 0.5 * spacing(&weave.warp)];
        let thickness_pop = [thick(&weave.warp), thick(&weave.weft)];
        let shape = YarnShape::new(&params, half_cell, thickness_pop);
        static FIBRE_FACETS: Cache<u32, Population> = OnceLock::new();
        let fibre_pops = [0, 1].map(|p| {
            let sigma = params.yarn(p).fibre_sigma;
            shared(&FIBRE_FACETS, sigma.to_bits(), |_| Population::new(sigma))
        });
        // What lies under the warp is the weft, and the other way round.
        let covers = [cover(&weave.weft), cover(&weave.warp)];
        let tables = ClassTables::shared(
            shape,
            [&*fibre_pops[0], &*fibre_pops[1]],
            [params.warp.specular, params.weft.specular],
            covers,
        );
        let hg = TwoLobeHg {
            g1: params.hg_g1,
            g2: params.hg_g2,
            w: params.hg_w,
        };
        static HG_NORMS: Cache<[u32; 3], f32> = OnceLock::new();
        let hg_key = [hg.g1, hg.g2, hg.w].map(f32::to_bits);
        let hg_norm = *shared(&HG_NORMS, hg_key, |_| hg.hemisphere_normalisation());
        // The slant stops light alike in both models: by the two yarns' mean transmittance.
        let t_mean = 0.5 * (shape.mean_transmittance(0) + shape.mean_transmittance(1));
        let thickness: f32 = weave
            .warp
            .iter()
            .chain(&weave.weft)
            .map(|t| t.thickness_mm)
            .sum::<f32>()
            / (weave.warp.len() + weave.weft.len()).max(1) as f32;
        static FIBRES: Cache<[u32; 4], Option<FibreMask>> = OnceLock::new();
        let layer = [
            params.fibre_density.to_bits(),
            params.fibre_length_mm.to_bits(),
            params.fibre_width_mm.to_bits(),
            params.seed,
        ];
        let fibres = shared(&FIBRES, layer, |_| FibreMask::new(&params));
        let fibre_cover = fibres
            .as_ref()
            .as_ref()
            .map_or([0.0; 2], FibreMask::coverage);
        Ok(ClothMaterial {
            slant: crate::Slant::new(t_mean),
            shape,
            tables,
            fibres,
            fibre_cover,
            depth_mm: params.thickness_scale * thickness,
            warp_depth: params.warp_depth * thickness / (2.0 * half_cell[0]).max(1e-3),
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
            fibre_pops,
            hg,
            hg_norm,
            t_mean,
        })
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

    /// The thread transmittance `T̄`, averaged over the yarn's cross-section and twist.
    pub fn mean_transmittance(&self) -> f32 {
        self.t_mean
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
        self.bsdf_weighted(side, x, y, footprint, self.far_weight(footprint.radius()))
    }

    /// [`ClothMaterial::bsdf`] with the distant model's weight `w` for the footprint given.
    #[inline(always)]
    fn bsdf_weighted(&self, side: Side, x: f32, y: f32, footprint: Footprint, w: f32) -> Bsdf<'_> {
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
            let gap = self.maps.gap_aniso(side, x, y, footprint.a, footprint.b);
            let depth = self.depth_mm / self.maps.cell_mm();
            crate::distant::gap_open(gap.max(0.0).sqrt(), depth, wo)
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

    /// The base reflectance of a thread of colour `c` spun from yarn `pop`.
    #[inline]
    fn f0(&self, c: Rgb, pop: usize) -> Rgb {
        let y = self.params.yarn(pop);
        y.specular * Rgb::ONE.lerp(c, y.specular_tint)
    }

    /// The distant model for a texel of the maps.
    pub fn distant_from_texel(&self, side: Side, t: &Texel) -> Distant<'_> {
        let mean = |c: [f32; 3], f: f32| {
            if f > 1e-6 {
                (Rgb::from(c) / f).min(Rgb::ONE)
            } else {
                Rgb::ZERO
            }
        };
        let colors = [mean(t.warp_color, t.warp), mean(t.weft_color, t.weft)];
        let cross = mean(t.cross_color, t.warp_cross + t.weft_cross);
        let hider = mean(t.hider_color, t.warp);
        let s = usize::from(side == Side::Back);
        let kr = self.params.fibre_kr;
        let fibre_albedo = kr
            * 0.5
            * (t.warp.max(0.0) * colors[0] * (Rgb::ONE + colors[0])
                + t.weft.max(0.0) * colors[1] * (Rgb::ONE + colors[1]));
        let mut w = t.classes;
        for row in &mut w {
            for v in row.iter_mut() {
                *v = v.max(0.0);
            }
        }
        Distant {
            mix: ClassMix {
                tables: &self.tables,
                side,
                w,
                colors,
                cross,
                f0: [self.f0(colors[0], 0), self.f0(colors[1], 1)],
                hider,
                hider_f0: self.f0(hider, 1),
                warp_depth: self.warp_depth,
            },
            fibre_cover: self.fibre_cover[s],
            fibre_albedo,
            slant: self.slant,
            hg: self.hg,
            hg_norm: self.hg_norm,
            gap_side: t.gap.max(0.0).sqrt(),
            depth_cells: self.depth_mm / self.maps.cell_mm(),
        }
    }

    /// The stray-fibre layer as bytes (0 or 255 per mask cell, row by row, `[front, back]`),
    /// its cells across one period and the period in mm; `None` without fibres.
    pub(crate) fn fibre_layer(&self) -> Option<(usize, f32, [Vec<u8>; 2])> {
        let m = (*self.fibres).as_ref()?;
        let n = m.res * m.res;
        let bytes = |side: usize| -> Vec<u8> {
            (0..n)
                .map(|k| {
                    if m.cell(side, k % m.res, k / m.res) {
                        255
                    } else {
                        0
                    }
                })
                .collect()
        };
        Some((m.res, m.period_mm, [bytes(0), bytes(1)]))
    }

    /// Whether a stray fibre covers `(x, y)` on `side` (at least half of it).
    #[inline]
    pub fn fibre_at(&self, side: Side, x: f32, y: f32) -> bool {
        (*self.fibres)
            .as_ref()
            .is_some_and(|m| m.covers(side, x, y))
    }

    /// The share of `(x, y)` on `side` a stray fibre covers, its edges soft.
    #[inline]
    pub fn fibre_cover_at(&self, side: Side, x: f32, y: f32) -> f32 {
        (*self.fibres).as_ref().map_or(0.0, |m| m.cover(side, x, y))
    }

    /// The yarn's tilted normal at fabric point `(x, y)` mm on `side`, in the local frame (`z`
    /// out of the face, `x` along the warp), or the cloth's own in a gap: the close-up
    /// geometry a normal map holds. The stray fibres are left out: they lie on the yarn, are
    /// not its shape, and do not repeat with the weave.
    pub fn thread_normal(&self, side: Side, x: f32, y: f32) -> Vec3 {
        let q = self.maps.query(side, x, y);
        let Some(v) = q.visible else {
            return Vec3::Z;
        };
        self.yarn_point(side, &q, &v).1.frame[2]
    }

    /// The yarn's shape where the point query `q` sees thread `v`: its population and point.
    #[inline(always)]
    fn yarn_point(
        &self,
        side: Side,
        q: &drawloom_weave::PointQuery,
        v: &drawloom_weave::Visible,
    ) -> (usize, crate::yarn::YarnPoint) {
        let at = yarn_at(side, q, v);
        (usize::from(at.pop), self.shape.point_at(&at))
    }

    /// The close-up model at fabric point `(x, y)` mm on `side`.
    pub fn close_up(&self, side: Side, x: f32, y: f32) -> CloseUp<'_> {
        self.close_up_shaped(side, x, y, true)
    }

    /// [`ClothMaterial::bsdf`] for a [`crate::VertexBatch`] to answer: the same, but that with
    /// AVX2 and FMA a close-up thread point is left to take its yarn shape in the batch,
    /// eight points at once (`lanes::points8`: its sine and cosine within 2·10⁻⁷ of the
    /// library's, its exponential within 2 ulp). Anything else asked of such a point takes
    /// its shape first.
    pub fn bsdf_for_batch(&self, side: Side, x: f32, y: f32, footprint: Footprint) -> Bsdf<'_> {
        let w = self.far_weight(footprint.radius());
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() && w <= 0.0 {
            return Bsdf::CloseUp(self.close_up_shaped(side, x, y, false));
        }
        self.bsdf_weighted(side, x, y, footprint, w)
    }

    /// [`ClothMaterial::close_up`], a thread point's yarn shape taken now or, unless
    /// `shape_now`, left to take ([`Surface::Unshaped`]).
    #[inline(always)]
    fn close_up_shaped(&self, side: Side, x: f32, y: f32, shape_now: bool) -> CloseUp<'_> {
        let p = &self.params;
        let q = self.maps.query(side, x, y);
        let base = CloseUp {
            surface: Surface::Gap,
            color: Rgb::ZERO,
            fibre_pop: &self.fibre_pops[0],
            hg: self.hg,
            hg_norm: self.hg_norm,
            slant: self.slant,
            gap: None,
            hiding: None,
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
        let fibre_albedo = p.fibre_kr * color * (Rgb::ONE + color) * 0.5;
        // The stray fibres' cover, now or (`Unshaped::fibres`) with the yarn's shape.
        let mut fibre = 0.0;
        if shape_now {
            fibre = self.fibre_cover_at(side, x, y);
            if fibre >= 1.0 {
                return CloseUp {
                    surface: Surface::Fibre {
                        albedo: fibre_albedo,
                    },
                    color,
                    ..base
                };
            }
        }
        let at = yarn_at(side, &q, &v);
        let pop = usize::from(at.pop);
        let below = q.beneath.map(|b| color * Rgb::from(b).min(Rgb::ONE));
        let class = &self.tables.classes[pop][v.segment as usize];
        let hiding = (pop == 0 && self.warp_depth > 0.0).then(|| {
            let [cw, cf] = q.cell_colors.map(|c| Rgb::from(c).min(Rgb::ONE));
            Hiding {
                depth: self.warp_depth,
                weft: FlatWeft {
                    tables: &self.tables,
                    side,
                    color: cf,
                    f0: self.f0(cf, 1),
                    cross: cw * cf,
                },
            }
        });
        let mut c = CloseUp {
            surface: Surface::Unshaped {
                shape: &self.shape,
                at,
                f0: self.f0(color, pop),
                f0_bound: p.yarn(pop).specular,
                inv_rest: class.inv_rest,
                fibres: (*self.fibres).as_ref().map(|m| (m, side, x, y)),
                fibre_albedo,
                below,
            },
            color,
            fibre_pop: &self.fibre_pops[pop],
            hiding,
            ..base
        };
        if shape_now {
            c.shape_with(&self.shape.point_at(&at), fibre);
        }
        c
    }
}

/// Where on its yarn the thread `v` that the point query `q` sees on `side` is met.
#[inline(always)]
fn yarn_at(
    side: Side,
    q: &drawloom_weave::PointQuery,
    v: &drawloom_weave::Visible,
) -> crate::yarn::YarnAt {
    let (pop, axis, across) = thread_axes(side, v.kind);
    crate::yarn::YarnAt {
        segment: v.segment,
        pop: pop as u8,
        single: matches!(q.region, Region::WarpOnly | Region::WeftOnly),
        u: v.across,
        c: v.along_cell,
        axes: [axis, across],
    }
}

/// A thread's population, and the local directions of increasing `along` and `across` (see the
/// contract: `x` is the warp, `y = t_warp × n`, fabric `+x` on the front and `−x` on the back).
fn thread_axes(side: Side, kind: ThreadKind) -> (usize, Vec3, Vec3) {
    let sx = if side == Side::Front { 1.0 } else { -1.0 };
    match kind {
        ThreadKind::Warp => (0, Vec3::X, Vec3::Y * sx),
        ThreadKind::Weft => (1, Vec3::Y * sx, Vec3::X),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Pcg;

    /// The padded cells are the mask's, row by row, with the first row and column repeated
    /// after the last.
    #[test]
    fn padded_cells_repeat_the_first_row_and_column() {
        let res = 37usize;
        let mut rng = Pcg::new(3);
        let bits: Vec<u64> = (0..(res * res).div_ceil(64))
            .map(|_| u64::from(rng.unit().to_bits()) << 32 | u64::from(rng.unit().to_bits()))
            .collect();
        let cells = padded(&bits, res);
        for cy in 0..=res {
            for cx in 0..=res {
                let k = (cy % res) * res + cx % res;
                let j = cy * (res + 1) + cx;
                assert_eq!(
                    cells[j / 8] >> (j % 8) & 1 != 0,
                    bits[k / 64] >> (k % 64) & 1 != 0,
                    "cell ({cx}, {cy})"
                );
            }
        }
    }

    /// A fibre-mask cell wraps round the period to the cell the integer remainder gives, for
    /// every size of mask, over both signs, near the limit of exact floats and past it, and
    /// for NaN.
    #[test]
    fn a_mask_cell_wraps_as_the_remainder_does() {
        for res in [1usize, 2, 3, 37, 64, 1000, 4099] {
            let mask = FibreMask {
                period_mm: 1.0,
                res,
                cells_per_mm: res as f32,
                inv_res: 1.0 / res as f32,
                res_f32: res as f32,
                cells: [Vec::new(), Vec::new()],
                coverage: [0.0; 2],
            };
            let mut cs: Vec<f32> = (-20_000..20_000).map(|c| c as f32).collect();
            for big in [8_388_607.0f32, 8_388_608.0, 16_777_215.0, 3e9, 1e20] {
                cs.extend([big, -big, big - 1.0, -(big - 1.0)]);
            }
            for k in 1..2000 {
                cs.push((k * res) as f32);
                cs.push(-((k * res) as f32));
            }
            for c in cs {
                let want = (c as i64).rem_euclid(res as i64) as usize;
                assert_eq!(mask.wrap(c), want, "{c} mod {res}");
            }
            assert_eq!(mask.wrap(f32::NAN), 0);
        }
    }

    /// In the band between near and far, a vertex's calls at once give what they give one
    /// by one (the models' values and densities blended at the light and at a sample drawn
    /// from one of them), bit for bit.
    #[test]
    fn a_blended_vertex_is_its_calls_one_by_one() {
        let twill = crate::testing::drawdown(&crate::testing::TWILL);
        let weave = Weave::from_drawdown(
            &twill,
            drawloom_wif::Rgb8([200, 40, 50]),
            drawloom_wif::Rgb8([40, 60, 200]),
            0.5,
            0.85,
        );
        let m = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
        let mut rng = Pcg::new(9);
        let dir = |rng: &mut Pcg| {
            let z = rng.unit() * 2.0 - 1.0;
            let phi = rng.unit() * 2.0 * PI;
            let r = (1.0 - z * z).max(0.0).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        };
        let bits = |c: Rgb| c.to_array().map(f32::to_bits);
        let mut blends = 0;
        for k in 0..400 {
            let (x, y) = (rng.unit() * 2.0, rng.unit() * 2.0);
            let side = if k % 2 == 0 { Side::Front } else { Side::Back };
            // Radii across the band, in cells.
            let cells =
                m.params.near_cells * (m.params.far_cells / m.params.near_cells).powf(rng.unit());
            let Bsdf::Blend(b) = m.bsdf(side, x, y, Footprint::round(cells * m.maps.cell_mm()))
            else {
                continue;
            };
            blends += 1;
            let (mut wo, wl) = (dir(&mut rng), dir(&mut rng));
            wo.z = wo.z.abs();
            let (u_lobe, u) = (rng.unit(), [rng.unit(), rng.unit()]);
            for with_pdf in [false, true] {
                let v = b.vertex(wo, Some((wl, with_pdf)), u_lobe, u);
                let (f, p) = v.light.unwrap();
                let (g, q) = if with_pdf {
                    b.eval_pdf(wo, wl)
                } else {
                    (b.eval(wo, wl), 0.0)
                };
                assert_eq!((bits(f), p.to_bits()), (bits(g), q.to_bits()));
                // The sample as drawing and then asking both models gives it.
                let drawn = if u_lobe < b.w {
                    b.far.sample(wo, u_lobe / b.w, u)
                } else {
                    b.near.sample(wo, (u_lobe - b.w) / (1.0 - b.w), u)
                };
                let want = drawn.and_then(|s| {
                    let (f, pdf) = b.eval_pdf(wo, s.wi);
                    (pdf > 0.0).then_some((s.wi, f, pdf))
                });
                let got = v.sample.map(|s| (s.wi, s.f, s.pdf));
                assert_eq!(
                    got.map(|(wi, f, p)| (wi.to_array().map(f32::to_bits), bits(f), p.to_bits())),
                    want.map(|(wi, f, p)| (wi.to_array().map(f32::to_bits), bits(f), p.to_bits()))
                );
            }
        }
        assert!(blends > 100, "{blends} points in the band");
    }

    /// Row by row, a chord sets the cells whose centres lie within half a width of it, and
    /// only those, wrapped round the period, as checking every cell's distance does.
    #[test]
    fn a_chord_sets_the_cells_within_its_reach() {
        let (res, px) = (64usize, 0.01f32);
        let period = res as f32 * px;
        let mut rng = Pcg::new(11);
        for _ in 0..300 {
            let a = [rng.unit() * period, rng.unit() * period];
            let angle = rng.unit() * 2.0 * PI;
            let l = rng.unit() * 0.05;
            let b = [a[0] + l * angle.cos(), a[1] + l * angle.sin()];
            let half_w = 0.002 + rng.unit() * 0.02;
            let mut mask = vec![0u64; (res * res).div_ceil(64)];
            stamp_chord(&mut mask, res, px, half_w, a, b);
            let distance = |c: [f32; 2]| {
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let t = (((c[0] - a[0]) * ex + (c[1] - a[1]) * ey)
                    / (ex * ex + ey * ey).max(1e-12))
                .clamp(0.0, 1.0);
                ((c[0] - a[0] - t * ex).powi(2) + (c[1] - a[1] - t * ey).powi(2)).sqrt()
            };
            for qy in -(res as i64)..2 * res as i64 {
                for qx in -(res as i64)..2 * res as i64 {
                    let c = [(qx as f32 + 0.5) * px, (qy as f32 + 0.5) * px];
                    let d = distance(c);
                    if (d - half_w).abs() < 1e-5 {
                        continue;
                    }
                    let k = qy.rem_euclid(res as i64) as usize * res
                        + qx.rem_euclid(res as i64) as usize;
                    let set = mask[k / 64] >> (k % 64) & 1 == 1;
                    if d < half_w {
                        assert!(set, "cell ({qx}, {qy}) at {d} within {half_w} left clear");
                    } else if set {
                        // Set by an image of the cell one period over, perhaps.
                        let near = (-1..=1).any(|oy| {
                            (-1..=1).any(|ox| {
                                let base = [c[0].rem_euclid(period), c[1].rem_euclid(period)];
                                let q =
                                    [base[0] + ox as f32 * period, base[1] + oy as f32 * period];
                                distance(q) <= half_w + 1e-5
                            })
                        });
                        assert!(near, "cell ({qx}, {qy}) at {d} beyond {half_w} set");
                    }
                }
            }
        }
    }
}
