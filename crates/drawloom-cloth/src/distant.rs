//! The distant model (paper §4.2, eqs. 1–3, with §4.3 for transmission): what a footprint of
//! many threads does with light, from the filtered weave maps.
//!
//! With `f̂_p = f_p / (f_warp + f_weft)` the normalised fractions of the two thread populations
//! (warp about `x`, weft about `y`) and `f_gap` the open fraction:
//!
//! ```text
//! f_r = (1 − f_gap) [ Σ_p f̂_p s_p D_p(h) ⟨h·n⟩_p F_p(h·wi) / (4 g_p(wi) g_p(wo))          (eq. 1, 3)
//!                     + ρ_body(wo, wi)/π · (1 − E(wo)) (1 − E(wi)) / (1 − Ē) ]
//! f_t = (1 − f_gap) τ_body/π · N·HG(−wi·wo) · (1 − E(wo)) · s(θo) s(θi) / S̄               (eqs. 6, 7)
//! pass_through = max(0, √f_gap − δ tan θ |cos φ|) · max(0, √f_gap − δ tan θ |sin φ|)
//! ```
//!
//! - **Mixing lobes, not distributions.** The paper mixes `p(h)` inside eq. 1, whose
//!   denominators `g` then mix too. We mix the per-population lobes instead (`g_p` of each
//!   population's own `D_p`). A mip texel averages the cells below it; with lobes mixed, its
//!   BSDF is exactly the average of theirs and its albedo the average albedo, which is what
//!   lets the diffuse coupling below be exact and keeps filtering honest.
//! - **Fresnel** is Schlick's, with base reflectance `specular · lerp(1, c_p, specular_tint)`;
//!   at grazing angles the warp's moves towards the weft's (below).
//! - **Diffuse** follows Kelemen and Szirmay-Kalos's coupling: the body only receives what the
//!   lobes did not reflect, `E(w) = Σ f̂_p E_p(w)` from tabulated albedos (with the larger
//!   base reflectance of the two populations, an upper bound), so that reflection never
//!   exceeds the light given, and the term stays reciprocal.
//! - **The body** of a thread lets `T̄` through (eq. 6, averaged over the cross-section and the
//!   twist) and scatters the rest back with the thread's colour. Where it lies over the other
//!   thread, what it lets through meets that thread and is coloured by it on the way back —
//!   the colour bleeding of the paper's figures 3 and 7b: `ρ_p = (1 − T̄) c_p + χ_p T̄² (1 − T̄)
//!   c_p ⊙ c_pc_o`, `τ_p = (1 − χ_p) T̄ c_p + χ_p T̄² c_p c_o`, with `χ_p` the share of the
//!   population lying over a crossing thread.
//! - **Shot colour.** At grazing angles the lower-lying warp hides behind the weft: the body's
//!   colour moves `Δ = κ t · 2 f̂_warp f̂_weft` of the warp's weight to the weft, and the warp
//!   lobe's base reflectance moves the share `κ t · 2 f̂_weft` towards the weft's, with
//!   `t = 1 − √(cos θi cos θo)` (symmetric, so reciprocal).
//! - **Slanted paths.** `τ_body` is for light crossing the yarn layer straight; slanted, the
//!   path through it is `1/cos θ` longer, so only `s(θ) = T̄^(1/|cos θ| − 1)` of it gets
//!   through (eq. 6 along the path) and the rest is scattered back, a reciprocal term added
//!   to the body's reflection (see `Slant`): light through the cloth fades to nothing at
//!   grazing angles, as on real cloth, and none is lost.
//! - **Gaps** (§4.3) are taken square (`√f_gap` of the cell each way) and closed, as seen at
//!   `θ`, by the cloth's thickness `δ` in cells: opaque at grazing angles.
//!
//! - **Stray fibres.** The fraction `φ` of the cloth the close-up model's fibres cover takes
//!   their albedo in place of the threads', in the body and the lobes alike.
//! - **Calibration.** The lobes are scaled per side by `k`, found when the material is built,
//!   so that this model's mean over the cloth and over a set of direction pairs is the
//!   close-up model's (see `ClothMaterial::calibrate_lobes`); the coupling then uses `k E(w)`,
//!   so the body takes what the scaled lobes leave. Without it the image jumps by 5–8 % where
//!   the two models blend (the gallery's dolly). What a scalar cannot fix is the lobes' shape:
//!   the hemispherical albedo of dark threads at grazing views still differs between the two
//!   models by up to a third (`tests/physics.rs`).
//! - **Shadowing.** The close-up model's shadow mask, averaged per population and side over
//!   the repeat when the material is built, darkens each population's lobe and body, so that
//!   the two models agree where they blend.
//!
//! The back is this same model on the back's maps, where `f_warp` and `f_weft` trade places
//! (the paper: "obtained by exchanging the values of f_warp and f_weft").

// The two populations are indexed by `p` across several parallel arrays.
#![allow(clippy::needless_range_loop)]

use std::f32::consts::PI;

use glam::Vec3;

use crate::microfacet::{HemiPoint, Population, TwoLobeHg, schlick};

use crate::{BsdfSample, Lobe, Rgb, luminance, pick, reflect, sample_cosine};

/// Everything the distant model needs at one footprint, by value.
#[derive(Clone, Debug)]
pub struct Distant<'a> {
    pub(crate) pops: [&'a Population; 2],
    /// Normalised fractions of warp and weft among the threads seen.
    pub(crate) frac: [f32; 2],
    /// The close-up model's mean shadow mask of each population (it darkens the lobes; the
    /// body colours already carry it).
    pub(crate) shade: [f32; 2],
    /// `1 − f_gap`.
    pub(crate) threads: f32,
    pub(crate) f0: [Rgb; 2],
    pub(crate) f0_bound: Rgb,
    /// `1 / (1 − Ē)` of the coupling.
    pub(crate) inv_mean_rest: Rgb,
    /// The calibration of the lobes against the close-up model (in `shade` already); the
    /// coupling gives the body what the scaled lobes leave.
    pub(crate) lobe_k: f32,
    pub(crate) body_r: [Rgb; 2],
    pub(crate) body_t: Rgb,
    /// Slanted paths through threads of mean transmittance `T̄`.
    pub(crate) slant: crate::Slant,
    pub(crate) shot: f32,
    pub(crate) hg: TwoLobeHg,
    pub(crate) hg_norm: f32,
    /// `√f_gap`.
    pub(crate) gap_side: f32,
    /// Cloth thickness in cells.
    pub(crate) depth_cells: f32,
}

/// `w` in the frame of population `p` (warp: axis `x`; weft: axis `y`).
#[inline]
fn in_frame(p: usize, w: Vec3) -> Vec3 {
    if p == 0 { w } else { Vec3::new(w.y, w.x, w.z) }
}

impl<'a> Distant<'a> {
    /// `[g, E₁, E₅]` of a direction for both populations.
    #[inline(always)]
    fn lookups(&self, w: Vec3) -> [[f32; 3]; 2] {
        let p = HemiPoint::of(w);
        [
            self.pops[0].ash_lookup_point(&p, true),
            self.pops[1].ash_lookup_point(&p, false),
        ]
    }

    /// Specular albedo bound `E(w)` from the lookups of `w`.
    #[inline(always)]
    fn spec_albedo(&self, t: &[[f32; 3]; 2]) -> Rgb {
        let mut e = Rgb::ZERO;
        for p in 0..2 {
            let [_, e1, e5] = t[p];
            e += self.frac[p] * (self.f0_bound * (e1 - e5) + Rgb::splat(e5));
        }
        (e * self.lobe_k).min(Rgb::splat(0.999))
    }

    /// How grazing the pair of directions is: 0 at the normal, 1 when either lies in the plane.
    #[inline]
    fn grazing(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 - (wo.z.abs() * wi.z.abs()).sqrt()
    }

    fn body_color(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let delta = self.shot * self.grazing(wo, wi) * 2.0 * self.frac[0] * self.frac[1];
        (self.frac[0] - delta) * self.body_r[0] + (self.frac[1] + delta) * self.body_r[1]
    }

    /// The value, without the cosine.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || self.threads <= 0.0 {
            return Rgb::ZERO;
        }
        let to = self.lookups(wo);
        self.eval_with(wo, wi, &to, self.slant.through(wo.z))
    }

    /// `eval` and `pdf` together, sharing the lookups of `wo`.
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || self.threads <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let (to, s_o) = (self.lookups(wo), self.slant.through(wo.z));
        (
            self.eval_with(wo, wi, &to, s_o),
            self.pdf_with(wo, wi, &self.weights(&to, s_o)),
        )
    }

    /// The value, from the lookups `to` and the slant `s_o` of `wo`.
    fn eval_with(&self, wo: Vec3, wi: Vec3, to: &[[f32; 3]; 2], s_o: f32) -> Rgb {
        let e_o = self.spec_albedo(to);
        if wi.z > 0.0 {
            let ti = self.lookups(wi);
            let h = (wo + wi).normalize_or_zero();
            let fresnel_c = wi.dot(h);
            // At grazing angles the warp's highlight takes the weft's colour (the weft stands
            // higher); the same share as the body's shift below, and bounded by `f0_bound`.
            let q = (self.shot * self.grazing(wo, wi) * 2.0 * self.frac[1]).min(1.0);
            let f0 = [self.f0[0].lerp(self.f0[1], q), self.f0[1]];
            let mut spec = Rgb::ZERO;
            for p in 0..2 {
                if self.frac[p] > 0.0 {
                    let lobe = self.pops[p].ashikhmin_with(in_frame(p, h), to[p][0], ti[p][0]);
                    spec += (self.frac[p] * self.shade[p] * lobe) * schlick(f0[p], fresnel_c);
                }
            }
            let e_i = self.spec_albedo(&ti);
            let coupling = (Rgb::ONE - e_o) * (Rgb::ONE - e_i) * self.inv_mean_rest;
            let back = self.slant.turned_back(s_o, self.slant.through(wi.z));
            let diffuse = (self.body_color(wo, wi) + self.body_t * back) / PI * coupling;
            self.threads * (spec + diffuse)
        } else if wi.z < 0.0 {
            let c = (-wi).dot(wo);
            let slant = self.slant.transmitted(s_o, self.slant.through(wi.z));
            self.threads * self.body_t / PI
                * self.hg.eval(c)
                * self.hg_norm
                * (Rgb::ONE - e_o)
                * slant
        } else {
            Rgb::ZERO
        }
    }

    /// Lobe weights for `wo`: specular per population, diffuse, transmission.
    fn weights(&self, to: &[[f32; 3]; 2], s_o: f32) -> [f32; 4] {
        let e = self.spec_albedo(to);
        let rest = Rgb::ONE - e;
        let mut w = [0.0; 4];
        for p in 0..2 {
            if self.frac[p] > 0.0 {
                let [_, e1, e5] = to[p];
                w[p] =
                    self.frac[p] * self.lobe_k * luminance(self.f0[p] * (e1 - e5) + Rgb::splat(e5));
            }
        }
        w[2] = luminance(
            rest * (self.frac[0] * self.body_r[0]
                + self.frac[1] * self.body_r[1]
                + self.body_t * (1.0 - s_o)),
        );
        w[3] = luminance(rest * self.body_t) * s_o;
        // Keep every lobe reachable: a lobe with value must have some probability.
        for x in &mut w {
            *x = x.max(0.0) + 1e-3;
        }
        if self.frac[0] <= 0.0 {
            w[0] = 0.0;
        }
        if self.frac[1] <= 0.0 {
            w[1] = 0.0;
        }
        w
    }

    /// The density of [`Distant::sample`].
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || self.threads <= 0.0 {
            return 0.0;
        }
        self.pdf_with(
            wo,
            wi,
            &self.weights(&self.lookups(wo), self.slant.through(wo.z)),
        )
    }

    fn pdf_with(&self, wo: Vec3, wi: Vec3, w: &[f32; 4]) -> f32 {
        let total: f32 = w.iter().sum();
        let mut pdf = 0.0;
        if wi.z > 0.0 {
            let h = (wo + wi).normalize_or_zero();
            let oh = wo.dot(h);
            if oh > 0.0 {
                for p in 0..2 {
                    if w[p] > 0.0 {
                        pdf += w[p] * self.pops[p].pdf_h(in_frame(p, h)) / (4.0 * oh);
                    }
                }
            }
            pdf += w[2] * wi.z / PI;
        } else if wi.z < 0.0 {
            pdf += w[3] * self.hg.pdf((-wi).dot(wo));
        }
        pdf / total
    }

    /// Draw a direction.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        if wo.z <= 0.0 || self.threads <= 0.0 {
            return None;
        }
        let to = self.lookups(wo);
        let s_o = self.slant.through(wo.z);
        let w = self.weights(&to, s_o);
        let (lobe, u_within) = pick(&w, u_lobe)?;
        let (wi, kind) = match lobe {
            0 | 1 => {
                let h = in_frame(lobe, self.pops[lobe].sample_h(u));
                let wi = reflect(wo, h);
                if wi.z <= 0.0 || wo.dot(h) <= 0.0 {
                    return None;
                }
                (wi, Lobe::GlossyReflection)
            }
            2 => (sample_cosine(u), Lobe::DiffuseReflection),
            _ => (
                self.hg.sample_transmission(wo, u_within, u)?,
                Lobe::DiffuseTransmission,
            ),
        };
        let pdf = self.pdf_with(wo, wi, &w);
        (pdf > 0.0).then(|| BsdfSample {
            wi,
            f: self.eval_with(wo, wi, &to, s_o),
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
