//! The close-up model (paper §4.2 "Close-up and magnified viewing", eqs. 4–5, with eqs. 6–7
//! for the light through the threads): one point of one thread, when a pixel sees less than a
//! thread.
//!
//! At the point, the weave maps' point query gives the region (two threads, one thread, gap),
//! the thread seen, its offset `u ∈ [−1, 1]` across itself, its segment (rise, flat, dive,
//! dip) and its place along the cell; the yarn's shape there (tilted normal, fibre direction,
//! shadow mask, transmittance) is `yarn::YarnShape::point`, the same function the distant
//! model's class tables integrate. Then:
//!
//! - **Twist** (eq. 5). The Cook–Torrance lobe's facets are those of fibres lying at the twist
//!   angle to the yarn axis: a cylindrical Gaussian of width `fibre_sigma` about the fibre
//!   direction in the tilted frame, with eq. 5's `min(1, 2(n·h)(n·wo)/(wo·h), 2(n·h)(n·wi)/(wi·h))`
//!   masking. The highlight then slants across the float as it does on real yarn.
//! - **Tilted frame.** The lobe is evaluated in the thread's tilted frame and weighted by
//!   `m(wo) m(wi)`, `m(w) = min(1, (n_t·w)/(n·w))`: symmetric (so reciprocal), and never more
//!   than the tilted facet receives.
//! - **Body and transmission** (eqs. 6–7): the yarn reflects `c X₀ + x X₂` and lets through
//!   `c X₁ + x X₃` (see `yarn::body_factors`; `x = c ⊙ c_below` over a crossing). The body is
//!   Lambertian in the cloth's plane and takes what the lobe leaves: `(1 − Ê(wo))(1 − Ê(wi)) /
//!   (1 − Ē)`, with `Ê(w) = m(w) E_ct(n_t, w)` the bound on the lobe's albedo for a white
//!   thread and `Ē` at most the point's mean of it (the class's smallest), so each point
//!   conserves energy by itself and the coupling is the same for every colour.
//! - **Shot colour.** The warp lies below the weft: seen at a slant along the warp, the raised
//!   picks hide `1 − ν(w)` of a warp point (see `distant::warp_seen`); that share is seen as
//!   the flat weft of the cell's pick, as in the distant model.
//! - **Stray fibres** (eq. 4): a hashed, deterministic layer of short curved fibres (a few per
//!   mm², in 1 mm tiles), with soft edges: where one covers a share `α` of the point (1 inside
//!   it, falling off across its edge), that share is fibre and the rest thread. A fibre is
//!   diffuse, with
//!   albedo `k_r c (1 + c)/2` — eq. 4's `k_r (I_L + I_thread)` for a fibre of its own thread's
//!   colour `c` (a stray fibre comes loose from that yarn), halved so that `k_r` is the albedo
//!   of a white fibre over a white thread and nothing reflects more than it receives. The
//!   paper's white fibres over coloured threads paled every colour under diffuse light.
//! - **Slanted paths.** Of the light through the thread, a slanted path lets `s(θ) =
//!   T̄^(1/|cos θ| − 1)` through and turns the rest back (eq. 6 along the path, with the yarn
//!   layer's mean `T̄`, exactly as in the distant model; see `Slant`).
//! - **Gaps** pass light straight through where the line of sight, slanted through the cloth's
//!   thickness, stays in the gap: the point-wise version of the distant model's occlusion.
//! - **Sampling.** The lobe, the body and the light through are drawn in proportion to their
//!   albedos towards `wo` (the lobe's with its own base reflectance and shadow mask), the
//!   lobe's half vectors from the fibres seen from `wo` (`Population::sample_h_seen`), the
//!   light through from the phase function folded onto the far side
//!   (`TwoLobeHg::sample_transmission`). On the bench's twill at 35° this took the share of
//!   samples that give no direction from 41 % to 5 % and the relative spread of
//!   `f cos / pdf` at a point from 1.38 to 0.43 (`cargo bench -p drawloom-cloth --bench
//!   sampling`, which prints each lobe's share of the draws beside its share of the light).
//! - **Shaped in a batch.** A point built for a [`crate::VertexBatch`]
//!   (`ClothMaterial::bsdf_for_batch`) waits for its yarn shape and fibre cover
//!   (`Surface::Unshaped`), which the batch takes for eight points at once; any other
//!   question put to such a point takes them first, one point at a time, and is answered as
//!   the shaped point would be, bit for bit.

use std::f32::consts::FRAC_1_PI;

use glam::Vec3;

use crate::distant::{FlatWeft, WeftFrom, warp_seen};
use crate::microfacet::{Population, TwoLobeHg, schlick};
use crate::simd::twin;
use crate::yarn::{lobe_albedos, lobe_bound, to_frame};
use crate::{BsdfSample, Lobe, Rgb, VertexScatter, luminance, pick, reflect, sample_cosine};

/// How the raised picks hide a warp point seen at a slant, and the flat weft seen instead.
#[derive(Clone, Debug)]
pub(crate) struct Hiding<'a> {
    /// `δ` of [`warp_seen`].
    pub depth: f32,
    /// The cell's pick as a flat weft.
    pub weft: FlatWeft<'a>,
}

/// What a close-up point is.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Surface<'a> {
    /// A thread, shaded in its own tilted frame.
    Thread {
        /// Rows: fibre direction, across, thread normal (macro local frame).
        frame: [Vec3; 3],
        f0: Rgb,
        /// The white base reflectance the coupling bounds the lobe with.
        f0_bound: f32,
        /// What the yarn reflects and lets through, its shadow mask included.
        body_r: Rgb,
        body_t: Rgb,
        mask: f32,
        /// `1 / (1 − Ē)` of the coupling.
        inv_rest: f32,
        /// The share of the point a stray fibre's soft edge covers (0 where none is), and
        /// that fibre's albedo: the point is that share fibre and the rest thread.
        fibre: f32,
        fibre_albedo: Rgb,
    },
    /// A thread whose yarn shape is still to be taken: a [`Surface::Thread`] but for its
    /// frame, shadow mask and body and the stray fibres' cover; where on the yarn it lies,
    /// with the colour of the crossing beneath (`c_top ⊙ c_below`, where there is one), and
    /// the fibre mask and the point on it (`None` without fibres). A
    /// [`crate::VertexBatch`] takes eight such points' shapes and covers at once
    /// (`lanes::points8`, `lanes::covers8`); every other use of the point takes them first
    /// (`CloseUp::shaped_now`). A point a fibre covers whole becomes a [`Surface::Fibre`].
    Unshaped {
        shape: &'a crate::yarn::YarnShape,
        at: crate::yarn::YarnAt,
        f0: Rgb,
        f0_bound: f32,
        inv_rest: f32,
        fibres: Option<crate::material::FibreAt<'a>>,
        fibre_albedo: Rgb,
        below: Option<Rgb>,
    },
    /// A stray fibre lying on the thread.
    Fibre { albedo: Rgb },
    /// Open gap (what light does there is [`CloseUp::pass_through`]).
    Gap,
}

/// The part of an evaluation that depends on `wo` alone: `wo` in the thread's frame, the
/// lobe's albedo seen from there, what a slanted path lets through that way, the lobe
/// weights of [`CloseUp::sample`] and the inverse of their sum (0 where it is not positive),
/// and where the raised picks hide part of a warp point from `wo`, what they leave seen.
pub(crate) struct Outgoing {
    pub(crate) lo: Vec3,
    pub(crate) e_o: f32,
    pub(crate) s_o: f32,
    pub(crate) w: [f32; 3],
    pub(crate) inv_total: f32,
    pub(crate) hidden: Option<Hidden>,
}

/// A warp point the raised picks hide in part from `wo`: the share still seen (below 1), and
/// the flat weft's own part of its reflection, seen in the rest.
pub(crate) struct Hidden {
    pub(crate) seen: f32,
    pub(crate) weft: WeftFrom,
}

/// Everything the close-up model needs at one point, by value.
#[derive(Clone, Debug)]
pub struct CloseUp<'a> {
    pub(crate) surface: Surface<'a>,
    /// The colour of the thread seen (zero in a gap): what a plain texture shows here.
    pub(crate) color: Rgb,
    pub(crate) fibre_pop: &'a Population,
    pub(crate) hg: TwoLobeHg,
    pub(crate) hg_norm: f32,
    /// Slanted paths through the yarn layer (eq. 6 along the path), the material's.
    pub(crate) slant: crate::Slant,
    /// In a gap: whether the line of sight along `−wo` stays open, given in fabric terms by the
    /// material (see [`crate::ClothMaterial`]); `None` elsewhere.
    pub(crate) gap: Option<GapProbe<'a>>,
    /// On a warp point: the picks that hide it at a slant.
    pub(crate) hiding: Option<Hiding<'a>>,
}

/// How to test, for a view direction, whether a gap point is seen through.
#[derive(Clone, Debug)]
pub(crate) struct GapProbe<'a> {
    pub maps: &'a drawloom_weave::WeaveMaps,
    pub side: drawloom_weave::Side,
    pub x: f32,
    pub y: f32,
    pub depth_mm: f32,
    /// Sampling step along the line of sight, mm (at most half the thinnest thread).
    pub step_mm: f32,
}

impl GapProbe<'_> {
    pub(crate) fn open(&self, wo: Vec3) -> bool {
        if wo.z <= 0.0 {
            return false;
        }
        // Local x is the warp axis (fabric +y); local y is t_weft, fabric +x on the front and
        // −x on the back.
        let sx = if self.side == drawloom_weave::Side::Front {
            1.0
        } else {
            -1.0
        };
        // Where the line of sight along −wo leaves the cloth's far side: it is open when it
        // stays in the gap all the way. A gap is a hole between threads that may straddle
        // cell boundaries, so the segment is walked, in steps no thread can hide between.
        let k = self.depth_mm / wo.z.max(1e-6);
        let (dx, dy) = (-k * wo.y * sx, -k * wo.x);
        let length = (dx * dx + dy * dy).sqrt();
        let steps = ((length / self.step_mm.max(1e-6)).ceil() as usize).clamp(1, 64);
        if length > 64.0 * self.step_mm {
            return false; // the slant crosses more than a few threads' worth: closed
        }
        (1..=steps).all(|i| {
            let f = i as f32 / steps as f32;
            self.maps
                .query(self.side, self.x + f * dx, self.y + f * dy)
                .visible
                .is_none()
        })
    }
}

/// `1 / Σ w`, or 0 where the sum is not positive (no lobe to draw from).
#[inline(always)]
fn inverse_sum(w: &[f32; 3]) -> f32 {
    let total: f32 = w.iter().sum();
    if total > 0.0 { 1.0 / total } else { 0.0 }
}

impl<'a> CloseUp<'a> {
    /// Where the point waits for its yarn shape ([`Surface::Unshaped`]): the shape and where
    /// on the yarn it lies.
    #[inline(always)]
    pub(crate) fn yarn_at(&self) -> Option<(&'a crate::yarn::YarnShape, crate::yarn::YarnAt)> {
        match self.surface {
            Surface::Unshaped { shape, at, .. } => Some((shape, at)),
            _ => None,
        }
    }

    /// An unshaped point's fibre mask and point on it ([`Surface::Unshaped`]).
    #[inline(always)]
    pub(crate) fn fibres_at(&self) -> Option<crate::material::FibreAt<'a>> {
        match self.surface {
            Surface::Unshaped { fibres, .. } => fibres,
            _ => None,
        }
    }

    /// An unshaped point ([`Surface::Unshaped`]) given its yarn shape `pt` there and the
    /// stray fibres' cover `fibre`: the point [`crate::ClothMaterial::close_up`] makes, a
    /// fibre where one covers it whole, and otherwise a thread with the frame and the shadow
    /// mask, and the body's reflection and transmission (eqs. 6–7) from the yarn's
    /// transmittance.
    #[inline(always)]
    pub(crate) fn shape_with(&mut self, pt: &crate::yarn::YarnPoint, fibre: f32) {
        let Surface::Unshaped {
            f0,
            f0_bound,
            inv_rest,
            fibre_albedo,
            below,
            ..
        } = self.surface
        else {
            return;
        };
        if fibre >= 1.0 {
            self.surface = Surface::Fibre {
                albedo: fibre_albedo,
            };
            return;
        }
        let x_body = crate::yarn::body_factors(pt.mask, pt.t, below.is_some());
        let cross = below.unwrap_or(Rgb::ZERO);
        self.surface = Surface::Thread {
            frame: pt.frame,
            f0,
            f0_bound,
            body_r: self.color * x_body[0] + cross * x_body[2],
            body_t: self.color * x_body[1] + cross * x_body[3],
            mask: pt.mask,
            inv_rest,
            fibre,
            fibre_albedo,
        };
    }

    /// This point with its yarn shape taken, where it waits for it; `None` where it does not.
    #[cold]
    fn shaped_now(&self) -> Option<CloseUp<'a>> {
        let (shape, at) = self.yarn_at()?;
        let mut c = self.clone();
        c.shape_with(&shape.point_at(&at), self.fibre_cover());
        Some(c)
    }

    /// An unshaped point's stray-fibre cover, one point at a time (0 without fibres).
    #[inline(always)]
    pub(crate) fn fibre_cover(&self) -> f32 {
        self.fibres_at()
            .map_or(0.0, |(mask, side, x, y)| mask.cover(side, x, y))
    }
}

impl CloseUp<'_> {
    /// What depends on `wo` alone, computed once for every `wi` asked about it.
    #[inline(always)]
    pub(crate) fn outgoing(&self, wo: Vec3) -> Outgoing {
        match &self.surface {
            Surface::Thread {
                frame,
                f0,
                f0_bound,
                body_r,
                body_t,
                mask,
                fibre,
                fibre_albedo,
                ..
            } => {
                let lo = to_frame(frame, wo);
                // The bound the coupling takes, and the lobe's own albedo (its base
                // reflectance and the shadow mask): what the lobe is drawn in proportion
                // to. The bound, a white thread's, drew it 52 % of the time on the bench's
                // twill for 36 % of the light.
                let [e_o, e_lobe] =
                    lobe_albedos(self.fibre_pop, frame, wo, *f0_bound, luminance(*f0));
                let s_o = self.slant.through(wo.z);
                let thread = 1.0 - fibre;
                let w = [
                    thread * mask * e_lobe + 1e-3,
                    thread * (1.0 - e_o) * luminance(*body_r + *body_t * (1.0 - s_o))
                        + fibre * luminance(*fibre_albedo)
                        + 1e-3,
                    thread * (1.0 - e_o) * luminance(*body_t) * s_o + 1e-3,
                ];
                let hidden = self.hiding.as_ref().and_then(|hide| {
                    let seen = warp_seen(hide.depth, wo);
                    (seen < 1.0).then(|| Hidden {
                        seen,
                        weft: hide.weft.from(wo),
                    })
                });
                Outgoing {
                    lo,
                    e_o,
                    s_o,
                    w,
                    inv_total: inverse_sum(&w),
                    hidden,
                }
            }
            Surface::Fibre { .. } => Outgoing {
                lo: wo,
                e_o: 0.0,
                s_o: 1.0,
                w: [0.0, 1.0, 0.0],
                inv_total: 1.0,
                hidden: None,
            },
            // An unshaped point is shaped before it is asked anything (`shaped_now`): were one
            // not, it would scatter nothing.
            Surface::Gap | Surface::Unshaped { .. } => Outgoing {
                lo: wo,
                e_o: 0.0,
                s_o: 1.0,
                w: [0.0; 3],
                inv_total: 0.0,
                hidden: None,
            },
        }
    }

    twin! {
        /// The value, without the cosine.
        pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb = eval_avx2 / eval_portable;
    }

    #[inline(always)]
    pub(crate) fn eval_portable(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if let Some(c) = self.shaped_now() {
            return c.eval_portable(wo, wi);
        }
        if wo.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.eval_from(&self.outgoing(wo), wo, wi)
    }

    twin! {
        /// `eval` and `pdf` together, sharing the work that depends on `wo`.
        pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) = eval_pdf_avx2 / eval_pdf_portable;
    }

    #[inline(always)]
    pub(crate) fn eval_pdf_portable(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if let Some(c) = self.shaped_now() {
            return c.eval_pdf_portable(wo, wi);
        }
        if wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let out = self.outgoing(wo);
        (self.eval_from(&out, wo, wi), self.pdf_from(&out, wo, wi))
    }

    #[inline(always)]
    pub(crate) fn eval_from(&self, out: &Outgoing, wo: Vec3, wi: Vec3) -> Rgb {
        match &self.surface {
            Surface::Gap | Surface::Unshaped { .. } => Rgb::ZERO,
            Surface::Fibre { albedo } => {
                if wi.z > 0.0 {
                    *albedo * FRAC_1_PI
                } else {
                    Rgb::ZERO
                }
            }
            Surface::Thread {
                frame,
                f0,
                f0_bound,
                body_r,
                body_t,
                mask,
                inv_rest,
                fibre,
                fibre_albedo,
            } => {
                let (lo, e_o, s_o) = (out.lo, out.e_o, out.s_o);
                let thread = 1.0 - fibre;
                let slant = &self.slant;
                if wi.z > 0.0 {
                    let li = to_frame(frame, wi);
                    let mut spec = Rgb::ZERO;
                    if lo.z > 0.0 && li.z > 0.0 {
                        let h = (lo + li).normalize_or_zero();
                        // The thread's own frame is tilted: a facet turned from a direction
                        // receives (and sends) less, never more, than the cloth's plane would.
                        let m = (lo.z / wo.z).min(1.0) * (li.z / wi.z).min(1.0);
                        spec =
                            m * self.fibre_pop.cook_torrance(lo, li, h) * schlick(*f0, li.dot(h));
                    }
                    let e_i = lobe_bound(self.fibre_pop, frame, wi, *f0_bound);
                    let coupling = (1.0 - e_o) * (1.0 - e_i) * inv_rest;
                    let back = slant.turned_back(s_o, slant.through(wi.z));
                    let own = *mask * spec + (*body_r + *body_t * back) * (coupling * FRAC_1_PI);
                    let seen = match &self.hiding {
                        Some(hide) => {
                            let si = warp_seen(hide.depth, wi);
                            match &out.hidden {
                                // Hidden from `wo`: the flat weft is seen in the share hidden.
                                Some(h) => {
                                    h.seen * si * own
                                        + (1.0 - h.seen)
                                            * (1.0 - si)
                                            * hide.weft.reflect(&h.weft, wi, back)
                                }
                                // Seen whole from `wo`: only `wi` can be hidden, and the weft
                                // is seen in none of the point (its share, `(1 − so)(1 − si)`,
                                // is 0).
                                None => si * own,
                            }
                        }
                        None => own,
                    };
                    thread * seen + (*fibre * FRAC_1_PI) * *fibre_albedo
                } else if wi.z < 0.0 {
                    let c = (-wi).dot(wo);
                    thread
                        * *body_t
                        * FRAC_1_PI
                        * self.hg.eval(c)
                        * self.hg_norm
                        * (1.0 - e_o)
                        * slant.transmitted(s_o, slant.through(wi.z))
                } else {
                    Rgb::ZERO
                }
            }
        }
    }

    twin! {
        /// The value and density at the light's direction (the density where asked for) and
        /// at a second direction, sharing the work of `wo`: what a blend asks of the model
        /// it did not draw from.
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
        if let Some(c) = self.shaped_now() {
            return c.answers_portable(wo, light, wi);
        }
        if wo.z <= 0.0 {
            return crate::no_answers(light, wi);
        }
        let out = self.outgoing(wo);
        (
            light.map(|light| self.at_light(&out, wo, light)),
            wi.map(|wi| (self.eval_from(&out, wo, wi), self.pdf_from(&out, wo, wi))),
        )
    }

    /// The density of [`CloseUp::sample`].
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if let Some(c) = self.shaped_now() {
            return c.pdf(wo, wi);
        }
        if wo.z <= 0.0 {
            return 0.0;
        }
        self.pdf_from(&self.outgoing(wo), wo, wi)
    }

    #[inline(always)]
    pub(crate) fn pdf_from(&self, out: &Outgoing, wo: Vec3, wi: Vec3) -> f32 {
        let w = &out.w;
        if out.inv_total <= 0.0 {
            return 0.0;
        }
        let mut pdf = 0.0;
        if wi.z > 0.0 {
            if let Surface::Thread { frame, .. } = &self.surface {
                let (lo, li) = (out.lo, to_frame(frame, wi));
                let h = (lo + li).normalize_or_zero();
                let oh = lo.dot(h);
                if oh > 0.0 && lo.z > 0.0 && li.z > 0.0 {
                    pdf += w[0] * self.fibre_pop.pdf_h_seen(lo, h) / (4.0 * oh);
                }
            }
            pdf += w[1] * wi.z * FRAC_1_PI;
        } else if wi.z < 0.0 {
            pdf += w[2] * self.hg.pdf_transmission(wo, wi);
        }
        pdf * out.inv_total
    }

    twin! {
        /// Draw a direction.
        pub fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample>
            = sample_avx2 / sample_portable;
    }

    #[inline(always)]
    pub(crate) fn sample_portable(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        if let Some(c) = self.shaped_now() {
            return c.sample_portable(wo, u_lobe, u);
        }
        if wo.z <= 0.0 {
            return None;
        }
        self.sample_from(&self.outgoing(wo), wo, u_lobe, u)
    }

    twin! {
        /// [`crate::Bsdf::vertex`]: a light's value and a sample, sharing the work of `wo`.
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
        if let Some(c) = self.shaped_now() {
            return c.vertex_portable(wo, light, u_lobe, u);
        }
        if wo.z <= 0.0 {
            return VertexScatter::none(light);
        }
        let out = self.outgoing(wo);
        VertexScatter {
            light: light.map(|light| self.at_light(&out, wo, light)),
            sample: self.sample_from(&out, wo, u_lobe, u),
        }
    }

    /// The value towards a light at `wl`, and the density there where `with_pdf` asks for
    /// it (0 otherwise): what [`CloseUp::vertex`] and [`CloseUp::answers`] give for it.
    #[inline(always)]
    fn at_light(&self, out: &Outgoing, wo: Vec3, (wl, with_pdf): (Vec3, bool)) -> (Rgb, f32) {
        let f = self.eval_from(out, wo, wl);
        (
            f,
            if with_pdf {
                self.pdf_from(out, wo, wl)
            } else {
                0.0
            },
        )
    }

    #[inline(always)]
    fn sample_from(
        &self,
        out: &Outgoing,
        wo: Vec3,
        u_lobe: f32,
        u: [f32; 2],
    ) -> Option<BsdfSample> {
        let (wi, kind) = self.draw(out, wo, u_lobe, u)?;
        let pdf = self.pdf_from(out, wo, wi);
        (pdf > 0.0).then(|| BsdfSample {
            wi,
            f: self.eval_from(out, wo, wi),
            pdf,
            lobe: kind,
        })
    }

    /// The direction [`CloseUp::sample`] draws and its lobe, before its value and density.
    #[inline(always)]
    pub(crate) fn draw(
        &self,
        out: &Outgoing,
        wo: Vec3,
        u_lobe: f32,
        u: [f32; 2],
    ) -> Option<(Vec3, Lobe)> {
        let (lobe, u_within) = pick(&out.w, u_lobe)?;
        let (wi, kind) = match lobe {
            0 => {
                let Surface::Thread { frame, .. } = &self.surface else {
                    return None;
                };
                let lo = out.lo;
                if lo.z <= 0.0 {
                    return None;
                }
                let h = self.fibre_pop.sample_h_seen(lo, u);
                if lo.dot(h) <= 0.0 {
                    return None;
                }
                let li = reflect(lo, h);
                let wi = frame[0] * li.x + frame[1] * li.y + frame[2] * li.z;
                if wi.z <= 0.0 || li.z <= 0.0 {
                    return None;
                }
                (wi, Lobe::GlossyReflection)
            }
            1 => (sample_cosine(u), Lobe::DiffuseReflection),
            _ => (
                self.hg.sample_transmission(wo, u_within, u)?,
                Lobe::DiffuseTransmission,
            ),
        };
        Some((wi, kind))
    }

    /// Light straight through along `−wo`: all of it where the point is an open gap seen
    /// through, none elsewhere.
    pub fn pass_through(&self, wo: Vec3) -> Rgb {
        match &self.gap {
            Some(probe) if probe.open(wo) => Rgb::ONE,
            _ => Rgb::ZERO,
        }
    }
}
