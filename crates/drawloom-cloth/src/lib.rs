//! # drawloom-cloth
//!
//! The woven-cloth BSDF of Adabala, Magnenat-Thalmann and Fei, "Visualization of woven cloth"
//! (EGSR 2003): a distant-view microfacet model (§4.2, eqs. 1–3), a close-up model with yarn
//! shape, fibre twist and stray fibres (eqs. 4–5), transmission through threads and through the
//! gaps between them (§4.3, eqs. 6–7), and the blend between near and far. It knows nothing of
//! scenes, meshes or files: it reads a [`drawloom_weave::WeaveMaps`] and answers for light.
//!
//! ## The BSDF contract
//!
//! Every model in [`Bsdf`] keeps it, and the tests in [`testing`] check it.
//!
//! - **Frame.** Directions are unit vectors in the local shading frame of the side being
//!   shaded: `z` is that side's normal `n`, `x` the warp direction `t_warp` (the surface
//!   direction of increasing `v`, made orthogonal to `n`), `y` the weft direction
//!   `t_weft = t_warp × n`. Seen from the back, the renderer flips `n` (and so `t_weft`) and asks
//!   for [`drawloom_weave::Side::Back`].
//! - **Directions.** `wo` points to the viewer, `wi` to the light; both point away from the
//!   surface. `wi.z < 0` is the far side (transmission).
//! - **`eval(wo, wi)`** is the BSDF value, RGB, **without** the cosine factor. It is finite
//!   and non-negative everywhere, grazing directions included.
//! - **`sample(wo, u_lobe, u)`** draws `wi` with two or three uniform numbers and returns the
//!   direction, the value (as `eval` would give), the solid-angle pdf and the lobe it came
//!   from; `None` when the drawn direction carries nothing.
//! - **`pdf(wo, wi)`** is the solid-angle density with which `sample` draws `wi`, exactly.
//! - **`eval_pdf(wo, wi)`** is both at once, bit for bit, for callers that need both (light
//!   samples weighed by MIS).
//! - **`vertex(wo, light, u_lobe, u)`** is what a path vertex asks for: `eval` (and `pdf`,
//!   where asked) towards a light's direction and `sample`, bit for bit, with the work that
//!   depends on `wo` alone done once.
//! - **`pass_through(wo)`** is the RGB weight of light that goes straight through the gaps
//!   along `−wo`, unscattered: a delta transmission the renderer treats as partial
//!   transparency (the ray goes on, weighted). It is not part of `eval`, `sample` or `pdf`.
//! - **Energy.** For every `wo`, `∫ eval · |cos θi| dωi + pass_through(wo) ≤ 1` per channel.
//! - **Reciprocity.** Reflection is reciprocal: `eval(wo, wi) = eval(wi, wo)` when both are
//!   on the near side. Transmission and pass-through are not required to be.
//!
//! Models are built by value at each hit ([`ClothMaterial::bsdf`]) and borrow the material's
//! tables; nothing is allocated per hit.
//!
//! ## Quick start: from WIF text to a sampled direction
//!
//! ```
//! use drawloom_cloth::{ClothMaterial, ClothParams, Footprint, Side};
//! use glam::Vec3;
//!
//! let wif = "[WIF]\nVersion=1.1\nDate=April 20, 1997\nDevelopers=wif@mhsoft.com\n\
//!            Source Program=docs\n[WEAVING]\nShafts=2\nTreadles=2\nRising Shed=true\n\
//!            [WARP]\nThreads=2\n[WEFT]\nThreads=2\n[THREADING]\n1=1\n2=2\n\
//!            [TIEUP]\n1=1\n2=2\n[TREADLING]\n1=1\n2=2\n";
//! let draft = drawloom_wif::read_str(wif, &drawloom_wif::Limits::default())?.draft;
//! let weave = drawloom_weave::Weave::from_draft(&draft, &Default::default());
//! // Once per material, shared by every thread:
//! let cloth = ClothMaterial::new(&weave, ClothParams::default())?;
//! // At a hit, by value: the front, at fabric point (0.3, 0.7) mm, a pixel 0.05 mm across.
//! let bsdf = cloth.bsdf(Side::Front, 0.3, 0.7, Footprint::round(0.05));
//! let wo = Vec3::new(0.0, 0.6, 0.8); // towards the viewer, in the local frame
//! if let Some(s) = bsdf.sample(wo, 0.5, [0.25, 0.75]) {
//!     assert!(s.pdf > 0.0 && s.f.min_element() >= 0.0);
//!     let weight = s.f * s.wi.z.abs() / s.pdf; // the path's throughput factor
//!     assert!(weight.is_finite());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Coordinates and footprints
//!
//! - A point of the cloth is in **fabric millimetres**: `x` across the ends (end 1 at 0), `y`
//!   across the picks. A renderer maps its UVs to them: `x = u · mm_per_uv`, `y = v ·
//!   mm_per_uv`. The maps tile, so any `x`, `y` is valid.
//! - Directions are in the local frame of the contract above: `x` along the warp (the
//!   surface's `v` direction), `y` across it, `z` out of the side shaded.
//! - The **footprint** is what a pixel covers on the cloth, in millimetres: two axes from ray
//!   differentials ([`Footprint::a`], [`Footprint::b`]), or a radius
//!   ([`Footprint::round`]). It chooses the mip level of the maps and the blend between the
//!   close-up model (footprint below a thread) and the distant one (many threads). A
//!   renderer without differentials can pass a fixed radius: 0 for close-ups, the size of a
//!   pixel on the garment otherwise. Secondary bounces usually take a wide footprint.
//!
//! ## Cost: build once, share
//!
//! - [`ClothMaterial::new`] builds the class tables from the yarn's geometry: tens of
//!   milliseconds for a new yarn. Tables are cached per yarn in the process, so a second draft
//!   of the same yarn costs well under a millisecond.
//! - Build one material per draft and parameter set, wrap it in an `Arc`, and share it.
//! - [`ClothMaterial::bsdf`] at a hit is a few hundred nanoseconds and allocates nothing; the
//!   [`Bsdf`] it returns borrows the material.
//!
//! ## Threads
//!
//! [`ClothMaterial`] is `Send + Sync` and immutable once built: any number of threads may call
//! [`ClothMaterial::bsdf`] on one material at once. The [`Bsdf`] values are cheap, per-thread
//! and short-lived.
//!
//! ## Light through the gaps, in renderer terms
//!
//! [`Bsdf::pass_through`] is a **delta transmission straight along `−wo`**: the share of light
//! that passes the cloth through its gaps, unscattered. It is outside `eval`, `sample` and
//! `pdf`.
//! - Treat it as **stochastic alpha**. Continue the ray unchanged with probability `q =
//!   luminance(pass_through(wo))` and weight `pass_through(wo) / q`. Otherwise scatter with the
//!   BSDF and divide the throughput by `1 − q`.
//! - Mitsuba calls this a **null lobe** (`BSDFFlags::Null`), and a `mask` BSDF does the same.
//! - Shadow rays should let the same share through (the cloth is partly transparent to them).
//!
//! ## Testing your own BSDF
//!
//! The statistical tests in [`testing`] take any [`Scatter`]: `eval`, `pdf` and `sample` as the
//! contract above has them.

#![warn(missing_docs)]

pub mod bake;
mod closeup;
mod distant;
pub mod gpu;
#[cfg(target_arch = "x86_64")]
mod lanes;
mod material;
mod microfacet;
mod params;
pub mod sampling;
mod simd;
pub mod testing;
mod yarn;

use glam::Vec3;

pub use closeup::CloseUp;
pub use distant::Distant;
pub use drawloom_weave::Side;
pub use material::{Blend, ClothMaterial, Footprint};
pub use params::{ClothParams, PARAMETER_TABLE, ParamError, ParamRow, Twist, Yarn, parameter_rows};
pub use sampling::sample_cosine;

/// Linear RGB.
pub type Rgb = Vec3;

/// The lobe a sample came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    /// Glossy reflection (the microfacet lobes).
    GlossyReflection,
    /// Diffuse reflection (light scattered in the yarn body, and stray fibres).
    DiffuseReflection,
    /// Diffuse transmission (light scattered through the threads to the far side).
    DiffuseTransmission,
}

/// A sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The direction to the light.
    pub wi: Vec3,
    /// `eval(wo, wi)`.
    pub f: Rgb,
    /// `pdf(wo, wi)`.
    pub pdf: f32,
    /// The lobe drawn.
    pub lobe: Lobe,
}

/// A model's `(value, density)` at a light's direction and at a second direction, each where
/// asked for: what a [`Blend`] asks of the model it did not draw from.
pub type Answers = (Option<(Rgb, f32)>, Option<(Rgb, f32)>);

/// The [`Answers`] of a model seen from below (`wo` under the surface): zero value and density
/// for each direction asked about.
pub(crate) fn no_answers<T, U>(light: Option<T>, wi: Option<U>) -> Answers {
    (
        light.map(|_| (Rgb::ZERO, 0.0)),
        wi.map(|_| (Rgb::ZERO, 0.0)),
    )
}

/// What a path vertex asks of a BSDF at once (see [`Bsdf::vertex`]): the value towards a
/// light, and a sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexScatter {
    /// `(eval(wo, wl), pdf(wo, wl))` for the light's direction `wl`; the density is 0 where
    /// it was not asked for.
    pub light: Option<(Rgb, f32)>,
    /// `sample(wo, u_lobe, u)`.
    pub sample: Option<BsdfSample>,
}

impl VertexScatter {
    /// Nothing scatters (`wo` below the surface): zero towards the light, if one was asked
    /// about, and no sample.
    pub(crate) fn none<T>(light: Option<T>) -> VertexScatter {
        VertexScatter {
            light: light.map(|_| (Rgb::ZERO, 0.0)),
            sample: None,
        }
    }
}

/// Up to eight path vertices asked of their BSDFs together (a bundle's first vertices):
/// [`VertexBatch::push`] each vertex's [`Bsdf::vertex`] question, then [`VertexBatch::finish`]
/// for the answers. They are `vertex`'s to within rounding: with AVX2, close-up thread
/// points' values towards directions above the cloth are taken eight at a time, a few ulp
/// from one at a time (the exponential and the divisions done in lanes); everything else is
/// answered one by one.
pub struct VertexBatch<'a> {
    #[cfg(target_arch = "x86_64")]
    lanes: lanes::Lanes<'a>,
    #[cfg(target_arch = "x86_64")]
    parts: [lanes::Part; 8],
    /// Whether the lanes are used (AVX2 and FMA).
    #[cfg(target_arch = "x86_64")]
    simd: bool,
    done: [VertexScatter; 8],
    n: usize,
    _material: std::marker::PhantomData<&'a ()>,
}

impl Default for VertexBatch<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'a> VertexBatch<'a> {
    /// An empty batch.
    // Inlined, so that the batch (a few kilobytes of lanes) is made where it is kept, not
    // made and copied there.
    #[inline(always)]
    pub fn new() -> Self {
        let none = VertexScatter {
            light: None,
            sample: None,
        };
        VertexBatch {
            #[cfg(target_arch = "x86_64")]
            lanes: lanes::Lanes::new(),
            #[cfg(target_arch = "x86_64")]
            parts: [lanes::Part::Done(none); 8],
            #[cfg(target_arch = "x86_64")]
            simd: simd::avx2(),
            done: [none; 8],
            n: 0,
            _material: std::marker::PhantomData,
        }
    }

    /// Empty again, for the next vertices: what a new batch is, but cheaper, since its lanes
    /// (two kilobytes) are kept as they are rather than made anew; every lane a batch reads
    /// is written first, by a point pushed or copied from one (a new batch for every bundle
    /// of eight samples was 34 instructions a close-up sample).
    #[inline(always)]
    pub fn clear(&mut self) {
        self.n = 0;
        #[cfg(target_arch = "x86_64")]
        self.lanes.clear();
    }

    /// The next vertex's question (at most eight): [`Bsdf::vertex`]'s arguments.
    pub fn push(
        &mut self,
        bsdf: &Bsdf<'a>,
        wo: Vec3,
        light: Option<(Vec3, bool)>,
        u_lobe: f32,
        u: [f32; 2],
    ) {
        assert!(self.n < 8, "at most eight vertices a batch");
        let k = self.n;
        self.n += 1;
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: the processor has AVX2 and FMA (`simd` is set only then).
            self.parts[k] = unsafe { self.lanes.push(k, bsdf, wo, light, u_lobe, u) };
            return;
        }
        self.done[k] = bsdf.vertex(wo, light, u_lobe, u);
    }

    /// The answers, in the order pushed (`[..n]` of the array).
    pub fn finish(&mut self) -> [VertexScatter; 8] {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: as in `push`.
            return unsafe { self.lanes.finish(&mut self.parts[..self.n]) };
        }
        self.done
    }
}

/// A Lambertian reflector (with an optional Lambertian transmitter), for everything that is
/// not cloth; with an opacity below 1 it is also a uniformly transparent surface (alpha, as
/// the paper's figure 4b renders cloth for comparison): that share of the light passes
/// straight through everywhere, and the rest scatters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diffuse {
    /// Reflectance.
    pub reflectance: Rgb,
    /// Diffuse transmittance (0 for an opaque surface).
    pub transmittance: Rgb,
    /// The share of light that does not pass straight through, in `[0, 1]` (1: opaque).
    pub opacity: f32,
}

impl Diffuse {
    /// An opaque Lambertian reflector.
    pub fn opaque(reflectance: Rgb) -> Diffuse {
        Diffuse {
            reflectance,
            transmittance: Rgb::ZERO,
            opacity: 1.0,
        }
    }

    fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let scattered = self.opacity.clamp(0.0, 1.0) / std::f32::consts::PI;
        if wo.z * wi.z > 0.0 {
            self.reflectance * scattered
        } else {
            self.transmittance * scattered
        }
    }

    fn pass_through(&self) -> Rgb {
        Rgb::splat(1.0 - self.opacity.clamp(0.0, 1.0))
    }

    fn split(&self) -> f32 {
        let r = luminance(self.reflectance);
        let t = luminance(self.transmittance);
        if r + t > 0.0 { r / (r + t) } else { 1.0 }
    }

    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let p = self.split();
        let same = wo.z * wi.z > 0.0;
        (if same { p } else { 1.0 - p }) * wi.z.abs() / std::f32::consts::PI
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        let p = self.split();
        let mut wi = sample_cosine(u);
        let lobe = if u_lobe < p {
            Lobe::DiffuseReflection
        } else {
            wi.z = -wi.z;
            Lobe::DiffuseTransmission
        };
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        let pdf = self.pdf(wo, wi);
        (pdf > 0.0).then(|| BsdfSample {
            wi,
            f: self.eval(wo, wi),
            pdf,
            lobe,
        })
    }
}

/// Light through a thread layer on a slanted path (eq. 6 along the path). The path through
/// the yarn grows as `1/cos θ`, so of what crosses it straight (`t`) a slant lets through
/// `s(θ) = t^(1/|cos θ| − 1)` more: 1 at the normal, 0 at grazing. Light is not lost by it: what
/// a slant stops is scattered back to the near side instead. So, with `S̄ = 2∫ s(μ) μ dμ` the
/// cosine-weighted mean of `s`, a body that transmits `τ` (straight through) becomes
///
/// ```text
/// transmission  τ/π · s(θo) s(θi) / S̄
/// reflection    τ/π · (1 − s(θo)) (1 − s(θi)) / (1 − S̄)      (added to the body's)
/// ```
///
/// Both are symmetric in the two directions, and for each direction they carry `τ s(θo)` and
/// `τ (1 − s(θo))`: the same energy as before, split by the slant. Light through the threads
/// then fades as the view slants through the cloth, as it does on real cloth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Slant {
    /// `ln t`.
    pub(crate) ln_t: f32,
    /// `1 / S̄`.
    inv_mean: f32,
    /// `1 / (1 − S̄)` (0 when nothing is stopped, `t` = 1).
    pub(crate) inv_rest: f32,
}

impl Slant {
    pub(crate) fn new(t: f32) -> Slant {
        let t = t.clamp(0.0, 1.0);
        let mean = slant_mean(t);
        Slant {
            ln_t: t.max(1e-12).ln(),
            inv_mean: 1.0 / mean.max(1e-6),
            inv_rest: if mean < 1.0 - 1e-5 {
                1.0 / (1.0 - mean)
            } else {
                0.0
            },
        }
    }

    /// `s(θ)` for a direction of cosine `cos`.
    #[inline]
    pub(crate) fn through(&self, cos: f32) -> f32 {
        (self.ln_t * (1.0 / cos.abs().max(1e-3) - 1.0)).exp()
    }

    /// The transmission factor `s(θo) s(θi) / S̄`.
    #[inline]
    pub(crate) fn transmitted(&self, s_o: f32, s_i: f32) -> f32 {
        s_o * s_i * self.inv_mean
    }

    /// The reflection factor `(1 − s(θo)) (1 − s(θi)) / (1 − S̄)`.
    #[inline]
    pub(crate) fn turned_back(&self, s_o: f32, s_i: f32) -> f32 {
        (1.0 - s_o) * (1.0 - s_i) * self.inv_rest
    }
}

/// `S̄(t) = 2∫₀¹ t^(1/μ − 1) μ dμ`, tabulated once over `t` and interpolated.
fn slant_mean(t: f32) -> f32 {
    const N: usize = 65;
    static TABLE: std::sync::OnceLock<[f32; N]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        std::array::from_fn(|k| {
            let t = k as f64 / (N - 1) as f64;
            let steps = 512;
            let mut sum = 0.0;
            for i in 0..steps {
                let mu = (i as f64 + 0.5) / steps as f64;
                let s = if t <= 0.0 {
                    0.0
                } else {
                    t.powf(1.0 / mu - 1.0)
                };
                sum += 2.0 * s * mu / steps as f64;
            }
            sum as f32
        })
    });
    let x = t.clamp(0.0, 1.0) * (N - 1) as f32;
    let i = crate::simd::table_index(x, N - 2);
    let f = x - i as f32;
    table[i] * (1.0 - f) + table[i + 1] * f
}

/// Every model, as one closed set.
#[derive(Clone, Debug)]
pub enum Bsdf<'a> {
    /// Lambertian.
    Diffuse(Diffuse),
    /// The distant-view cloth model.
    Distant(Distant<'a>),
    /// The close-up cloth model.
    CloseUp(CloseUp<'a>),
    /// Both, blended by the footprint.
    Blend(Blend<'a>),
}

impl Bsdf<'_> {
    /// The BSDF value (no cosine).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        match self {
            Bsdf::Diffuse(b) => b.eval(wo, wi),
            Bsdf::Distant(b) => b.eval(wo, wi),
            Bsdf::CloseUp(b) => b.eval(wo, wi),
            Bsdf::Blend(b) => b.eval(wo, wi),
        }
    }

    /// The density with which [`Bsdf::sample`] draws `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Diffuse(b) => b.pdf(wo, wi),
            Bsdf::Distant(b) => b.pdf(wo, wi),
            Bsdf::CloseUp(b) => b.pdf(wo, wi),
            Bsdf::Blend(b) => b.pdf(wo, wi),
        }
    }

    /// `(eval(wo, wi), pdf(wo, wi))`, sharing the work that depends on `wo` alone: what a
    /// light sample with MIS needs.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        match self {
            Bsdf::Diffuse(b) => (b.eval(wo, wi), b.pdf(wo, wi)),
            Bsdf::Distant(b) => b.eval_pdf(wo, wi),
            Bsdf::CloseUp(b) => b.eval_pdf(wo, wi),
            Bsdf::Blend(b) => b.eval_pdf(wo, wi),
        }
    }

    /// Draw a direction.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        match self {
            Bsdf::Diffuse(b) => b.sample(wo, u_lobe, u),
            Bsdf::Distant(b) => b.sample(wo, u_lobe, u),
            Bsdf::CloseUp(b) => b.sample(wo, u_lobe, u),
            Bsdf::Blend(b) => b.sample(wo, u_lobe, u),
        }
    }

    /// What a path vertex asks for, at once: `eval(wo, wl)` towards a light's direction (with
    /// `pdf(wo, wl)` where the flag asks for it: a delta light needs none), and `sample(wo,
    /// u_lobe, u)`. The same bits as the three calls, but what depends on `wo` alone (the
    /// outgoing lookups, the lobe weights) is done once.
    pub fn vertex(
        &self,
        wo: Vec3,
        light: Option<(Vec3, bool)>,
        u_lobe: f32,
        u: [f32; 2],
    ) -> VertexScatter {
        match self {
            Bsdf::Distant(b) => b.vertex(wo, light, u_lobe, u),
            Bsdf::CloseUp(b) => b.vertex(wo, light, u_lobe, u),
            Bsdf::Blend(b) => b.vertex(wo, light, u_lobe, u),
            // Lambertian, cheap: the calls one by one.
            Bsdf::Diffuse(_) => VertexScatter {
                light: light.map(|(wl, with_pdf)| {
                    if with_pdf {
                        self.eval_pdf(wo, wl)
                    } else {
                        (self.eval(wo, wl), 0.0)
                    }
                }),
                sample: self.sample(wo, u_lobe, u),
            },
        }
    }

    /// The weight of light passing straight through along `−wo`.
    #[inline]
    pub fn pass_through(&self, wo: Vec3) -> Rgb {
        match self {
            Bsdf::Diffuse(b) => b.pass_through(),
            Bsdf::Distant(b) => b.pass_through(wo),
            Bsdf::CloseUp(b) => b.pass_through(wo),
            Bsdf::Blend(b) => b.pass_through(wo),
        }
    }

    /// The colour a plain texture would show here: the reflectance, or the colour of the
    /// threads seen, weighted by the area each covers (gaps add none). A denoiser's albedo
    /// guide; it costs nothing once the BSDF is built.
    #[inline]
    pub fn texture_color(&self) -> Rgb {
        match self {
            Bsdf::Diffuse(b) => b.reflectance,
            Bsdf::Distant(b) => b.texture_color(),
            Bsdf::CloseUp(b) => b.color,
            Bsdf::Blend(b) => (1.0 - b.w) * b.near.color + b.w * b.far.texture_color(),
        }
    }

    /// The distant model's share of the cloth's BSDF: 0 close up, 1 from afar (0 for other
    /// materials).
    #[inline]
    pub fn far_weight(&self) -> f32 {
        match self {
            Bsdf::Diffuse(_) | Bsdf::CloseUp(_) => 0.0,
            Bsdf::Distant(_) => 1.0,
            Bsdf::Blend(b) => b.w,
        }
    }
}

/// The three calls of the BSDF contract (see the crate's documentation), for any BSDF: what the
/// statistical tests in [`testing`] take, so that a renderer author can run them on a model of
/// their own, or on a wrapper of ours.
pub trait Scatter {
    /// The BSDF value, without the cosine.
    fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb;
    /// The solid-angle density with which [`Scatter::sample`] draws `wi`.
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32;
    /// Draw `wi` with three uniform numbers; `None` where the draw carries nothing.
    fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample>;
}

impl Scatter for Bsdf<'_> {
    fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        Bsdf::eval(self, wo, wi)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        Bsdf::pdf(self, wo, wi)
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        Bsdf::sample(self, wo, u_lobe, u)
    }
}

/// Rec. 709 luminance.
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// `wo` reflected about `h`.
#[inline]
pub(crate) fn reflect(wo: Vec3, h: Vec3) -> Vec3 {
    2.0 * wo.dot(h) * h - wo
}

/// Pick one of several lobes by `u` with the given (unnormalised) weights; returns the index and
/// `u` rescaled to `[0, 1)` within the chosen lobe's share.
#[inline(always)]
pub(crate) fn pick(weights: &[f32], u: f32) -> Option<(usize, f32)> {
    let total: f32 = weights.iter().sum();
    if total <= 0.0 || !total.is_finite() {
        return None;
    }
    let mut x = u * total;
    let last = weights.iter().rposition(|&w| w > 0.0)?;
    for (k, &w) in weights.iter().enumerate() {
        if w > 0.0 && (x < w || k == last) {
            return Some((k, (x / w).clamp(0.0, 0.999_999)));
        }
        x -= w;
    }
    None
}
