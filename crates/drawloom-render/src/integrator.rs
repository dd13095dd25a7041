//! The integrator and the film.
//!
//! [`PathTracer`]: a unidirectional path tracer with next-event estimation and multiple
//! importance sampling (the power heuristic) for area lights and the environment; delta
//! lights (point, spot, directional) are sampled by next-event estimation alone. It holds the
//! scene by reference and the camera and settings by value, so that moving a camera is
//! building another tracer, not another scene.
//!
//! - **Lights** sample themselves, and one is chosen per vertex in proportion to its power
//!   ([`crate::lights`]), the choice's probability in the MIS weights.
//! - **Samples**: every dimension of a path is an Owen-scrambled Sobol point
//!   ([`crate::sampling::PixelSampler`]), padded per vertex.
//!
//! - **Cloth is two-sided**: the side comes from the geometric normal; each side has its own
//!   frame and its own BSDF (the back of the weave).
//! - **Gaps**: at a cloth hit the path passes straight through with probability `q`, the
//!   luminance of the BSDF's pass-through weight, carrying `pass/q`; otherwise it scatters,
//!   carrying `1/(1 − q)`. Shadow rays cross cloth through its gaps the same way: their
//!   transmittance is the product of the pass-through weights of every layer they cross, so
//!   shadows are dappled by the weave.
//! - **Light from behind** reaches the viewer through the BSDF's diffuse transmission lobe,
//!   sampled and evaluated like any other.
//! - **Footprints**: the camera ray's differentials give each primary hit its footprint in UV
//!   units, which picks the cloth's level of detail; after the first bounce the footprint is
//!   taken wide (the distant model), as a diffuse bounce blurs the weave anyway.
//! - **Bundles**: a pixel's paths go eight at a time. Their camera rays meet the scene
//!   together ([`Scene::intersect_bundle`]), and so do the shadow rays of their first
//!   vertices, which leave nearby points for one lamp nearly one way
//!   ([`Scene::for_each_hit_bundle`]): each path leaves its first light sample with its
//!   shadow ray untraced (`Shadowed`), and its light is added once the eight are traced. Each
//!   ray meets what it meets alone; only the order in which a sample's terms are added
//!   changes (by 2·10⁻⁹ of the drape's mean at 16 spp). On the bench's drape the two bundles
//!   took a sample from 6,341 instructions to 5,655 (callgrind, 180 × 144 at 8 spp) and its
//!   time to 0.85 (fastest) and 0.91 (median) of what it was (alternating runs at 16 spp,
//!   720 × 576); on the close-up, whose rays meet one node each, from 6,205 to 6,098, the
//!   same time. Their first vertices also ask their BSDFs together
//!   ([`drawloom_cloth::VertexBatch`]), so that eight close-up points are shaded in AVX2
//!   lanes: the same steps as a path's later vertices (`PathTracer::trace`), the answers
//!   to within rounding. That took the close-up's time to 0.87 of what it was, the drape's
//!   to 0.92.
//! - **Determinism**: each pixel's random numbers come from a hash of its position, the seed
//!   and the sample's index, so the image does not depend on the thread count or the
//!   schedule, and passes of samples ([`Accumulator`]) add up to one render of them all.

use drawloom_cloth::{Rgb, luminance};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::bvh::{BUNDLE, TriHit, offset_origin};
use crate::lights::{LightSample, LightSet};
pub use crate::sampling::Filter;
use crate::sampling::{PixelSampler, VertexSamples, power_heuristic};
use crate::scene::{Camera, Hit, Scene, Shading, frame_to_world};

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Samples per pixel (Sobol points: any count covers the pixel evenly).
    pub spp: usize,
    /// Longest path, in segments from the camera, as Mitsuba counts it: 1 sees the lights
    /// alone, 2 adds direct light, 3 one bounce of indirect light, and so on.
    pub max_depth: usize,
    /// Seed of every pixel's random numbers.
    pub seed: u64,
    /// The pixel filter.
    pub filter: Filter,
    /// Level of detail from the ray footprints (on by default). Off, every hit is shaded as
    /// a point of one thread (the close-up model): point sampling, which aliases from afar;
    /// what the level of detail is measured against.
    pub lod: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            width: 720,
            height: 576,
            spp: 16,
            max_depth: 3,
            seed: 0,
            filter: Filter::Box,
            lod: true,
        }
    }
}

/// A linear RGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Pixels, row by row from the top.
    pub pixels: Vec<Rgb>,
}

/// What a pixel's centre sees first: the shading colour of the weave (or the diffuse
/// reflectance), the shading normal of the side seen, and the cloth's level of detail there
/// (the distant model's weight, 0 close-up to 1 distant).
#[derive(Clone, Debug, PartialEq)]
pub struct Aovs {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Albedo, linear RGB.
    pub albedo: Vec<Rgb>,
    /// Normals, world space, in `[−1, 1]`.
    pub normal: Vec<Vec3>,
    /// Level of detail, `[0, 1]`.
    pub level: Vec<f32>,
}

/// The point of cloth a pixel's centre sees first: the material, the side facing the camera
/// and the fabric coordinates in mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FabricPoint {
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// The side seen.
    pub side: drawloom_cloth::Side,
    /// Fabric coordinates, mm (`x` across the ends, `y` along the warp).
    pub xy_mm: Vec2,
}

/// Layers of cloth a ray may pass before it is taken as blocked.
const MAX_LAYERS: usize = 32;

/// The footprint, in UV units, of every hit after the first bounce and of shadow rays: wide,
/// so the distant model shades them, as a diffuse bounce blurs the weave anyway.
const SECONDARY_FOOTPRINT_UV: f32 = 0.05;

/// The footprint given a primary hit whose ray differentials meet its plane edge-on.
const EDGE_ON_FOOTPRINT_UV: f32 = 1.0;

/// Russian roulette starts after this many bounces, and keeps a path with at most this
/// probability.
const ROULETTE_DEPTH: usize = 3;
const ROULETTE_MAX: f32 = 0.95;

/// The highest probability of passing straight through a gap (a path always keeps some
/// chance to scatter).
const MAX_PASS: f32 = 0.99;

/// A path tracer: a scene, how it is seen, and how to render it.
#[derive(Clone, Debug)]
pub struct PathTracer<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The camera.
    pub camera: Camera,
    /// How to render.
    pub settings: Settings,
    lights: LightSet,
}

/// The state of one path as it is traced.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PathState {
    o: Vec3,
    d: Vec3,
    throughput: Rgb,
    radiance: Rgb,
    /// The solid-angle density of the BSDF sample that led here, for MIS on emitters it
    /// meets; `None` for the camera ray.
    last_pdf: Option<f32>,
    /// The shading normal, on the side seen, of the vertex that sample left (what a constant
    /// environment's density depends on); unused for the camera ray.
    last_n: Vec3,
    /// Bounces so far (scattering events; passing through a gap is none).
    depth: usize,
    /// Surfaces met so far, passing or scattering: what the sampler's dimensions follow.
    vertex: u32,
    /// Gaps passed straight through.
    layers: usize,
}

impl PathState {
    /// A camera ray's path from `o` along `d`, before it meets anything.
    #[inline(always)]
    fn camera(o: Vec3, d: Vec3) -> PathState {
        PathState {
            o,
            d,
            throughput: Rgb::ONE,
            radiance: Rgb::ZERO,
            last_pdf: None,
            last_n: Vec3::Z,
            depth: 0,
            vertex: 0,
            layers: 0,
        }
    }

    /// A camera path that scatters at its first vertex, having gathered `radiance` there
    /// (through the gaps): all a first vertex changes of [`PathState::camera`] before it
    /// scatters (a gap there splits the path, and the branch that scatters keeps its
    /// throughput).
    #[inline(always)]
    fn scattering_first(o: Vec3, d: Vec3, radiance: Rgb) -> PathState {
        PathState {
            radiance,
            vertex: 1,
            ..PathState::camera(o, d)
        }
    }
}

/// What a vertex does about the gaps: scatters, passed straight through (the path's next
/// segment goes on with no scattering), or ends.
enum Gaps {
    Scatter,
    Passed,
    End,
}

/// What a camera ray meets first: the weave's colour (or the reflectance), the normal of the
/// side seen, and the level of detail; zero where it meets nothing.
#[derive(Clone, Copy, Debug, Default)]
struct Guide {
    albedo: Rgb,
    normal: Vec3,
    level: f32,
}

impl Guide {
    /// What a ray along `d` sees at `hit`, shaded as `s`: read off the BSDF already built
    /// there, so a guide costs no lookup of its own.
    fn at(s: &Shading<'_>, hit: &Hit, d: Vec3) -> Guide {
        let normal = if hit.side_facing(d) == drawloom_cloth::Side::Front {
            hit.ns
        } else {
            -hit.ns
        };
        Guide {
            albedo: s.bsdf.texture_color(),
            normal,
            level: s.bsdf.far_weight(),
        }
    }
}

impl std::ops::AddAssign for Guide {
    fn add_assign(&mut self, g: Guide) {
        self.albedo += g.albedo;
        self.normal += g.normal;
        self.level += g.level;
    }
}

/// What one pass adds to one pixel: the sums of its samples, and the first half of them
/// where it is the pixel's first pass (`(samples, luminance sum)`).
struct PixelPass {
    sum: Rgb,
    sum_sq: f64,
    guides: Guide,
    half: (u32, f64),
}

/// Per-pixel sums of samples, for renders made in passes: the image and its noise at any
/// point are those of the samples so far.
#[derive(Clone, Debug)]
pub struct Accumulator {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    sum: Vec<Rgb>,
    /// The sum of each sample's luminance squared.
    sum_sq: Vec<f64>,
    /// The sums of what each sample's ray met first; `None` where the accumulator gathers
    /// no guides ([`Accumulator::unguided`]).
    guides: Option<Vec<Guide>>,
    /// Each pixel's samples so far.
    counts: Vec<u32>,
    /// Each pixel's samples split in two blocks, `(samples, luminance sum)` of the first: all
    /// it had before its last pass, or the first half of a first pass. Each block of a
    /// pixel's Sobol points is spread as such, so the two means differ by what the points
    /// leave unresolved ([`Accumulator::error_variance`]).
    first_block: Vec<(u32, f64)>,
    /// The samples every pixel has so far (the fewest of any).
    pub samples: u32,
}

impl Accumulator {
    /// An empty image of `width × height`.
    pub fn new(width: usize, height: usize) -> Accumulator {
        Accumulator::with_guides(width, height, true)
    }

    /// [`Accumulator::new`] that gathers no guides: for an image that is not denoised, whose
    /// [`Accumulator::aovs`] nobody asks for. Its camera rays take nothing from the BSDFs they
    /// meet beyond what their paths need.
    pub fn unguided(width: usize, height: usize) -> Accumulator {
        Accumulator::with_guides(width, height, false)
    }

    /// [`Accumulator::new`] where `guided`, [`Accumulator::unguided`] where not.
    pub fn with_guides(width: usize, height: usize, guided: bool) -> Accumulator {
        Accumulator {
            width,
            height,
            sum: vec![Rgb::ZERO; width * height],
            sum_sq: vec![0.0; width * height],
            guides: guided.then(|| vec![Guide::default(); width * height]),
            counts: vec![0; width * height],
            first_block: vec![(0, 0.0); width * height],
            samples: 0,
        }
    }

    /// Whether the accumulator gathers the guides ([`Accumulator::aovs`]).
    pub fn is_guided(&self) -> bool {
        self.guides.is_some()
    }

    /// Each pixel's samples so far, row by row.
    pub fn pixel_samples(&self) -> &[u32] {
        &self.counts
    }

    /// The samples a pixel has on average.
    pub fn mean_samples(&self) -> f64 {
        self.counts.iter().map(|&c| f64::from(c)).sum::<f64>() / self.counts.len().max(1) as f64
    }

    /// Where `budget` more samples do the most: each pixel's count doubled (a power of two
    /// stays one, where Sobol points are best spread), the pixels taken by the variance of
    /// their mean per sample they hold, largest first (doubling takes about half the variance
    /// off the image's squared error, for as many samples as the pixel has), until the
    /// budget is spent; none beyond `cap` a pixel. The counts to add, row by row.
    /// Deterministic: ties go to the earlier pixel.
    pub fn top_up(&self, budget: u64, cap: u32) -> Vec<u32> {
        let gain: Vec<f32> = self
            .variance()
            .iter()
            .zip(&self.counts)
            .map(|(v, &c)| v / c.max(1) as f32)
            .collect();
        let mut order: Vec<usize> = (0..self.counts.len()).collect();
        order.sort_by(|&a, &b| gain[b].total_cmp(&gain[a]).then(a.cmp(&b)));
        let mut extra = vec![0u32; self.counts.len()];
        let mut left = budget;
        for k in order {
            let add = u64::from(
                self.counts[k]
                    .max(1)
                    .min(cap.saturating_sub(self.counts[k])),
            );
            if add == 0 || add > left {
                continue;
            }
            extra[k] = add as u32;
            left -= add;
        }
        extra
    }

    /// The AOVs of the samples so far: each pixel's albedo, normal and level of detail
    /// averaged over what its samples met first, so that they match the image pixel for
    /// pixel (the denoiser's guides). A normal is the mean of unit normals, not normalised.
    ///
    /// # Panics
    /// Where the accumulator was made [`Accumulator::unguided`].
    pub fn aovs(&self) -> Aovs {
        let guides = (self.guides.as_ref()).expect("the AOVs of an accumulator made unguided");
        Aovs {
            width: self.width,
            height: self.height,
            albedo: self.per_sample(guides, |g| g.albedo),
            normal: self.per_sample(guides, |g| g.normal),
            level: self.per_sample(guides, |g| g.level),
        }
    }

    /// Each pixel's sum `f(sums[k])` over its samples, as their mean.
    fn per_sample<S, T: std::ops::Div<f32, Output = T>>(
        &self,
        sums: &[S],
        f: impl Fn(&S) -> T,
    ) -> Vec<T> {
        sums.iter()
            .zip(&self.counts)
            .map(|(s, &c)| f(s) / c.max(1) as f32)
            .collect()
    }

    /// The mean of the samples so far.
    pub fn film(&self) -> Film {
        Film {
            width: self.width,
            height: self.height,
            pixels: self.per_sample(&self.sum, |s| *s),
        }
    }

    /// Each pixel's variance of its mean luminance, estimated from its samples (0 with fewer
    /// than two).
    pub fn variance(&self) -> Vec<f32> {
        self.sum
            .iter()
            .zip(&self.sum_sq)
            .zip(&self.counts)
            .map(|((s, &q), &c)| {
                if c < 2 {
                    return 0.0;
                }
                let n = f64::from(c);
                let mean = f64::from(luminance(*s)) / n;
                ((q / n - mean * mean).max(0.0) * n / (n - 1.0) / n) as f32
            })
            .collect()
    }

    /// Each pixel's error variance of its mean luminance, from its two blocks of samples
    /// (means `m₁`, `m₂` of `n₁`, `n₂` samples): `(m₁ − m₂)² n₁ n₂ / n²`, averaged over the
    /// 3 × 3 pixels around it, since one difference is a rough estimate. The spread of the
    /// samples ([`Accumulator::variance`]) counts them as independent, and Sobol points are
    /// not: at 16 spp (160 × 120) it put the bench close-up's RMS error at 2.8 times what it
    /// is against 4096 spp, the blocks at 1.3 times (gaps lit from behind 2.4 and 1.5, the
    /// lamp under a sky 2.3 and 1.8), and the denoiser, which stops at differences the size
    /// of the noise, blurred the pattern by as much: denoised, the close-up was 6.35 % off
    /// where undenoised it was 6.01 %; with the blocks it is 5.57 % (gaps 7.40 % → 6.87 %,
    /// undenoised 7.29 %). Where the blocks measure nothing (one of no samples), the spread
    /// stands in.
    pub fn error_variance(&self) -> Vec<f32> {
        let (w, h) = (self.width, self.height);
        let spread = self.variance();
        let raw: Vec<f32> = (0..w * h)
            .map(|k| {
                let (n1, s1) = self.first_block[k];
                let n = self.counts[k];
                let n2 = n.saturating_sub(n1);
                if n1 == 0 || n2 == 0 {
                    return spread[k];
                }
                let total = f64::from(luminance(self.sum[k]));
                let (m1, m2) = (s1 / f64::from(n1), (total - s1) / f64::from(n2));
                let share = f64::from(n1) * f64::from(n2) / (f64::from(n) * f64::from(n));
                ((m1 - m2).powi(2) * share) as f32
            })
            .collect();
        (0..w * h)
            .map(|k| {
                let (x, y) = (k % w, k / w);
                let (mut sum, mut count) = (0.0f32, 0.0f32);
                for qy in y.saturating_sub(1)..(y + 2).min(h) {
                    for qx in x.saturating_sub(1)..(x + 2).min(w) {
                        sum += raw[qy * w + qx];
                        count += 1.0;
                    }
                }
                sum / count
            })
            .collect()
    }

    /// The noise of the image so far: the root-mean-square standard error of the pixels'
    /// means, over the mean luminance.
    pub fn relative_noise(&self) -> f32 {
        let var = self.variance();
        let n = var.len().max(1) as f64;
        let mse = var.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let mean = self
            .sum
            .iter()
            .zip(&self.counts)
            .map(|(s, &c)| f64::from(luminance(*s)) / f64::from(c.max(1)))
            .sum::<f64>()
            / n;
        if mean > 0.0 {
            (mse.sqrt() / mean) as f32
        } else {
            0.0
        }
    }
}

impl<'a> PathTracer<'a> {
    /// A tracer of `scene` seen by `camera`.
    pub fn new(scene: &'a Scene, camera: Camera, settings: Settings) -> PathTracer<'a> {
        PathTracer {
            scene,
            camera,
            settings,
            lights: LightSet::new(scene),
        }
    }

    /// The image size, at least one pixel each way.
    fn size(&self) -> (usize, usize) {
        (self.settings.width.max(1), self.settings.height.max(1))
    }

    /// The ray through film point `(fx, fy)` (pixels from the top left), and its differentials
    /// to the next pixel right and down. A differential `dd` is such that `d + dd` points
    /// along the next pixel's ray: what the footprint needs (where those rays meet a plane),
    /// from one normalisation where the two neighbours' own directions took three.
    fn film_ray(&self, fx: f32, fy: f32) -> (Vec3, Vec3, Vec3) {
        self.film_ray_stepped(fx, fy, &self.film_steps())
    }

    /// How far the film vector moves for a pixel right and a pixel down, and where it starts
    /// (the film's top left corner): the same for every ray, worked out once a pass.
    fn film_steps(&self) -> FilmSteps {
        let (w, h) = self.size();
        let (w, h) = (w as f32, h as f32);
        FilmSteps {
            corner: self.camera.film_vector(-1.0, 1.0),
            right: self.camera.film_step(2.0 / w, 0.0),
            down: self.camera.film_step(0.0, -2.0 / h),
        }
    }

    /// [`PathTracer::film_ray`] with its [`PathTracer::film_steps`] given: the film vector
    /// from the corner by whole steps, where mapping the film point into `[-1, 1]²` first
    /// took two divisions at the head of every sample's chain of work.
    #[inline]
    fn film_ray_stepped(&self, fx: f32, fy: f32, steps: &FilmSteps) -> (Vec3, Vec3, Vec3) {
        let c = steps.corner + steps.right * fx + steps.down * fy;
        let inv = c.length_recip();
        (c * inv, steps.right * inv, steps.down * inv)
    }

    /// The ray through the centre of pixel `(x, y)`, with its differentials.
    fn centre_ray(&self, x: usize, y: usize) -> (Vec3, Vec3, Vec3) {
        self.film_ray(x as f32 + 0.5, y as f32 + 0.5)
    }

    /// For each pixel (row by row from the top), the cloth its centre sees first, if it sees
    /// cloth: what image measurements compare a render with.
    pub fn fabric_points(&self) -> Vec<Option<FabricPoint>> {
        let (w, h) = self.size();
        let scene = self.scene;
        (0..w * h)
            .into_par_iter()
            .map(|k| {
                let (d, _, _) = self.centre_ray(k % w, k / w);
                let hit = scene.intersect(self.camera.position, d, f32::INFINITY)?;
                let material = scene.objects[hit.object].material;
                let crate::scene::Material::Cloth { mm_per_uv, .. } = &scene.materials[material]
                else {
                    return None;
                };
                Some(FabricPoint {
                    material,
                    side: hit.side_facing(d),
                    xy_mm: hit.uv * *mm_per_uv,
                })
            })
            .collect()
    }

    /// The AOVs, one ray through each pixel's centre.
    pub fn aovs(&self) -> Aovs {
        let (w, h) = self.size();
        let scene = self.scene;
        let cam = self.camera;
        let flat: Vec<Guide> = (0..w * h)
            .into_par_iter()
            .map(|k| {
                let (d, ddx, ddy) = self.centre_ray(k % w, k / w);
                let Some(hit) = scene.intersect(cam.position, d, f32::INFINITY) else {
                    return Guide::default();
                };
                let s = scene.shade(&hit, d, footprint_uv(cam.position, d, ddx, ddy, &hit));
                Guide::at(&s, &hit, d)
            })
            .collect();
        Aovs {
            width: w,
            height: h,
            albedo: flat.iter().map(|g| g.albedo).collect(),
            normal: flat.iter().map(|g| g.normal).collect(),
            level: flat.iter().map(|g| g.level).collect(),
        }
    }

    /// How much light gets along the shadow segment `(o, d, t_max)` (see [`shadow_segment`]):
    /// 1 through empty space, the pass-through weights through cloth, 0 through anything else.
    fn transmittance(&self, (o, d, t_max): (Vec3, Vec3, f32)) -> Rgb {
        // The product of the layers' pass-through does not depend on their order, so any hit
        // will do, and the first opaque one ends the search.
        let mut through = Through::default();
        self.scene
            .for_each_hit(o, d, t_max, &mut |hit| self.cross(&mut through, hit, d));
        through.value()
    }

    /// [`PathTracer::transmittance`] along each of up to [`BUNDLE`] shadow segments, traced
    /// together.
    fn transmittances(&self, segments: &[(Vec3, Vec3, f32)]) -> [Rgb; BUNDLE] {
        let mut through = [Through::default(); BUNDLE];
        self.scene.for_each_hit_bundle(segments, &mut |k, hit| {
            self.cross(&mut through[k], hit, segments[k].1)
        });
        through.map(|t| t.value())
    }

    /// A shadow ray along `d` crosses the surface at `hit`: whether it goes on.
    fn cross(&self, through: &mut Through, hit: &Hit, d: Vec3) -> bool {
        through.layers += 1;
        let pass = self
            .scene
            .pass_through(hit, d, Vec2::splat(SECONDARY_FOOTPRINT_UV));
        through.t *= pass;
        pass.max_element() > 0.0 && through.layers < MAX_LAYERS
    }

    /// Radiance along a bundle's camera rays from `o`, `rays[k] = (d, ddx, ddy)` each ray's
    /// direction and differentials (per pixel), with `samplers[k]` its numbers and `hits[k]`
    /// what it meets first (found with the pixel's other rays, [`Scene::intersect_bundle`]),
    /// and, where `guided`, what each meets first for the denoiser's guides, into `found`;
    /// `pending[k]` takes path `k`'s first light sample (see [`PathTracer::trace`]).
    ///
    /// The first vertices ask their BSDFs together ([`drawloom_cloth::VertexBatch`], which
    /// takes eight close-up points' reflections in AVX2 lanes); each path then goes on alone,
    /// in [`PathTracer::trace`]. What a vertex does is the same steps as there
    /// ([`PathTracer::surface_met`] to [`PathTracer::bounce`]), and the answers are the one at
    /// a time ones to within rounding: the same draws, so the same paths.
    #[allow(clippy::too_many_arguments)]
    fn first_vertices(
        &self,
        o: Vec3,
        rays: &[(Vec3, Vec3, Vec3)],
        samplers: &[PixelSampler],
        hits: &[Option<TriHit>],
        guided: bool,
        batch: &mut drawloom_cloth::VertexBatch<'a>,
        found: &mut [(Rgb, Guide); BUNDLE],
        pending: &mut [Option<Shadowed>; BUNDLE],
    ) {
        /// A path at its first vertex, its BSDF asked: what the rest of the vertex needs, and
        /// only that: the radiance gathered, not the path, which the rest makes again
        /// ([`PathState::scattering_first`]); the hit's point, not the hit; the roulette's
        /// number, not all the vertex's numbers (a smaller record to write and read).
        #[derive(Clone, Copy)]
        struct First {
            k: usize,
            radiance: Rgb,
            p: Vec3,
            frame: [Vec3; 3],
            ng: Vec3,
            roulette: f32,
            light: Option<LightSample>,
            towards: Option<(Vec3, bool)>,
            guide: Guide,
        }
        let scene = self.scene;
        batch.clear();
        let mut firsts = [None::<First>; BUNDLE];
        let mut m = 0;
        for (k, &(d, ddx, ddy)) in rays.iter().enumerate() {
            let mut path = PathState::camera(o, d);
            let hit = hits[k].map(|h| scene.hit_geometry(&h));
            let Some(hit) = self.surface_met(&mut path, hit.as_ref()) else {
                found[k] = (path.radiance, Guide::default());
                continue;
            };
            let v = samplers[k].vertex(path.vertex);
            path.vertex += 1;
            let s = scene.shade_for_batch(hit, d, self.footprint(&path, ddx, ddy, hit));
            let guide = if guided {
                Guide::at(&s, hit, d)
            } else {
                Guide::default()
            };
            let wo = s.to_local(-d);
            match self.through_gaps(&mut path, hit, &s, wo, &v, ddx, ddy, &samplers[k]) {
                Gaps::Scatter => {}
                Gaps::End => {
                    found[k] = (path.radiance, guide);
                    continue;
                }
                Gaps::Passed => {
                    let radiance = self.trace(path, ddx, ddy, &samplers[k], Some(&mut pending[k]));
                    found[k] = (radiance, guide);
                    continue;
                }
            }
            let light = self.light_sample(hit, &s, &v);
            let towards = light.as_ref().map(|ls| (s.to_local(ls.wi), !ls.delta));
            batch.push(&s.bsdf, wo, towards, v.bsdf_lobe, v.bsdf);
            debug_assert_eq!(
                PathState {
                    radiance: Rgb::ZERO,
                    ..path
                },
                PathState::scattering_first(o, d, Rgb::ZERO),
                "a first vertex that scatters changes only the radiance"
            );
            firsts[m] = Some(First {
                k,
                radiance: path.radiance,
                p: hit.p,
                frame: s.frame,
                ng: s.ng,
                roulette: v.roulette,
                light,
                towards,
                guide,
            });
            m += 1;
        }
        let scatters = batch.finish();
        // By reference: the answers moved into an iterator were a copy of all eight.
        for (f, &scatter) in firsts[..m].iter_mut().zip(&scatters) {
            let f = f.as_ref().expect("the first m hold a vertex");
            let k = f.k;
            let (d, ddx, ddy) = rays[k];
            let mut path = PathState::scattering_first(o, d, f.radiance);
            self.lit(
                &mut path,
                f.p,
                f.ng,
                &f.light,
                f.towards,
                scatter.light,
                Some(&mut pending[k]),
            );
            found[k] = if self.bounce(&mut path, f.p, (&f.frame, f.ng), scatter.sample, f.roulette)
            {
                (self.trace(path, ddx, ddy, &samplers[k], None), f.guide)
            } else {
                (path.radiance, f.guide)
            };
        }
    }

    /// Follow `path` from the segment it is on to its end: the radiance it gathers. (A camera
    /// path's first vertex is [`PathTracer::first_vertices`]'s, which also takes the guides;
    /// this follows on from it.) Where `pending` is given, the light sample at the path's next
    /// vertex is left in it with its shadow ray untraced (its light is not in the radiance
    /// returned), for the caller to trace with other paths'. The radiance may not be finite:
    /// the caller checks.
    fn trace(
        &self,
        mut path: PathState,
        ddx: Vec3,
        ddy: Vec3,
        sampler: &PixelSampler,
        pending: Option<&mut Option<Shadowed>>,
    ) -> Rgb {
        // A segment that leaves the scene, what most bounces off a flat cloth do, is answered
        // here, before the vertex loop: its setup (the scene's and the settings' fields held
        // for every vertex) was 50 instructions a close-up sample, for a loop that then never
        // ran.
        let hit = self.scene.intersect(path.o, path.d, f32::INFINITY);
        match self.surface_met(&mut path, hit.as_ref()) {
            None => path.radiance,
            Some(hit) => self.trace_from(path, hit, ddx, ddy, sampler, pending),
        }
    }

    /// [`PathTracer::trace`] from the surface `hit` that `path`'s segment meets.
    #[inline(never)]
    fn trace_from(
        &self,
        mut path: PathState,
        first: &Hit,
        ddx: Vec3,
        ddy: Vec3,
        sampler: &PixelSampler,
        mut pending: Option<&mut Option<Shadowed>>,
    ) -> Rgb {
        let scene = self.scene;
        let mut next = Some(*first);
        while let Some(hit) = &next {
            let v = sampler.vertex(path.vertex);
            path.vertex += 1;
            let s = scene.shade(hit, path.d, self.footprint(&path, ddx, ddy, hit));
            let wo = s.to_local(-path.d);
            let go_on = match self.through_gaps(&mut path, hit, &s, wo, &v, ddx, ddy, sampler) {
                Gaps::Passed => true,
                Gaps::End => false,
                Gaps::Scatter => {
                    // One light sample and one BSDF sample, with one call to the BSDF: the
                    // work of `wo` is shared between them.
                    let light = self.light_sample(hit, &s, &v);
                    let towards = light.as_ref().map(|ls| (s.to_local(ls.wi), !ls.delta));
                    let scatter = s.bsdf.vertex(wo, towards, v.bsdf_lobe, v.bsdf);
                    self.lit(
                        &mut path,
                        hit.p,
                        s.ng,
                        &light,
                        towards,
                        scatter.light,
                        pending.take(),
                    );
                    self.bounce(
                        &mut path,
                        hit.p,
                        (&s.frame, s.ng),
                        scatter.sample,
                        v.roulette,
                    )
                }
            };
            if !go_on {
                break;
            }
            next = scene.intersect(path.o, path.d, f32::INFINITY);
            if self.surface_met(&mut path, next.as_ref()).is_none() {
                break;
            }
        }
        path.radiance
    }

    /// What a path's segment brings where it meets an area light or leaves the scene (then it
    /// ends: `None`), or the surface it meets. By reference: a hit taken and given back by
    /// value was two copies of it a segment, an escaping ray's included.
    #[inline(always)]
    fn surface_met<'h>(&self, path: &mut PathState, hit: Option<&'h Hit>) -> Option<&'h Hit> {
        // Area lights seen along the ray.
        let t_surface = hit.map_or(f32::INFINITY, |h| h.t);
        // A camera ray takes no MIS weight, so it asks for no density.
        let with_pdf = path.last_pdf.is_some();
        if let Some((le, pdf_light)) =
            self.lights
                .hit(path.o, path.last_n, path.d, t_surface, with_pdf)
        {
            let w = path.last_pdf.map_or(1.0, |p| power_heuristic(p, pdf_light));
            path.radiance += path.throughput * le * w;
            return None;
        }
        let Some(hit) = hit else {
            if let Some((le, pdf_env)) = self.lights.environment(path.o, path.last_n, path.d) {
                let w = path.last_pdf.map_or(1.0, |p| power_heuristic(p, pdf_env));
                path.radiance += path.throughput * le * w;
            }
            return None;
        };
        Some(hit)
    }

    /// The footprint a path's vertex at `hit` is shaded with: the pixel's at a camera ray's
    /// hit, [`SECONDARY_FOOTPRINT_UV`] after a bounce, none without level of detail.
    #[inline(always)]
    fn footprint(&self, path: &PathState, ddx: Vec3, ddy: Vec3, hit: &Hit) -> Vec2 {
        if !self.settings.lod {
            Vec2::ZERO
        } else if path.depth == 0 && path.last_pdf.is_none() {
            footprint_uv(path.o, path.d, ddx, ddy, hit)
        } else {
            Vec2::splat(SECONDARY_FOOTPRINT_UV)
        }
    }

    /// The light straight through the gaps at a vertex, and whether the path scatters there,
    /// passed straight through, or ends (longer than `max_depth`). At the first surface a
    /// camera ray meets, a gap both passes the path on and scatters it (splitting, each branch
    /// weighted by what it carries), so that a pixel seeing light through the gaps is not a
    /// coin toss between the light behind and the threads; deeper gaps are passed or not at
    /// random.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn through_gaps(
        &self,
        path: &mut PathState,
        hit: &Hit,
        s: &Shading<'_>,
        wo: Vec3,
        v: &VertexSamples,
        ddx: Vec3,
        ddy: Vec3,
        sampler: &PixelSampler,
    ) -> Gaps {
        let pass = s.bsdf.pass_through(wo);
        let q = luminance(pass).clamp(0.0, MAX_PASS);
        if q > 0.0 && path.vertex == 1 && path.layers < MAX_LAYERS {
            let through = PathState {
                o: offset_origin(hit.p, hit.ng, path.d),
                throughput: path.throughput * pass,
                radiance: Rgb::ZERO,
                layers: path.layers + 1,
                ..*path
            };
            let behind = self.trace(through, ddx, ddy, sampler, None);
            if behind.is_finite() {
                path.radiance += behind;
            }
        } else if q > 0.0 && path.layers < MAX_LAYERS {
            if v.pass_through < q {
                path.throughput *= pass / q;
                path.o = offset_origin(hit.p, hit.ng, path.d);
                path.layers += 1;
                return Gaps::Passed;
            }
            path.throughput /= 1.0 - q;
        }
        // Paths longer than max_depth segments end here.
        if path.depth + 2 > self.settings.max_depth {
            return Gaps::End;
        }
        Gaps::Scatter
    }

    /// The light sample at a vertex.
    #[inline(always)]
    fn light_sample(&self, hit: &Hit, s: &Shading<'_>, v: &VertexSamples) -> Option<LightSample> {
        self.lights
            .sample(hit.p, s.frame[2], v.light_choice, v.light)
    }

    /// The light sample's light at a vertex, given the BSDF's value and density towards it:
    /// added to the path, or left in `pending` with its shadow ray untraced.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn lit(
        &self,
        path: &mut PathState,
        p: Vec3,
        ng: Vec3,
        light: &Option<LightSample>,
        towards: Option<(Vec3, bool)>,
        answer: Option<(Rgb, f32)>,
        pending: Option<&mut Option<Shadowed>>,
    ) {
        if let (Some(ls), Some((wl, _)), Some((f, bsdf_pdf))) = (light, towards, answer)
            && let Some(lit) = self.direct(p, ng, ls, wl, f, bsdf_pdf)
        {
            let lit = Shadowed {
                throughput: path.throughput,
                ..lit
            };
            match pending {
                Some(slot) => *slot = Some(lit),
                None => {
                    let vis = self.transmittance(lit.segment);
                    if vis.max_element() > 0.0 {
                        path.radiance += lit.light(vis);
                    }
                }
            }
        }
    }

    /// The path's next segment from the BSDF sample at a vertex at `p`, with `roulette` its
    /// number for Russian roulette; whether it goes on.
    #[inline(always)]
    fn bounce(
        &self,
        path: &mut PathState,
        p: Vec3,
        (frame, ng): (&[Vec3; 3], Vec3),
        sample: Option<drawloom_cloth::BsdfSample>,
        roulette: f32,
    ) -> bool {
        let Some(bs) = sample else {
            return false;
        };
        let wi = frame_to_world(frame, bs.wi);
        // One division for the three channels (an `Rgb` over a scalar takes two).
        path.throughput *= bs.f * (bs.wi.z.abs() / bs.pdf);
        if !path.throughput.is_finite() || path.throughput.max_element() <= 0.0 {
            return false;
        }
        path.last_pdf = Some(bs.pdf);
        path.last_n = frame[2];
        path.o = offset_origin(p, ng, wi);
        path.d = wi;
        path.depth += 1;
        if path.depth >= ROULETTE_DEPTH {
            let survive = path.throughput.max_element().min(ROULETTE_MAX);
            if roulette >= survive {
                return false;
            }
            path.throughput /= survive;
        }
        true
    }

    /// Light arriving directly at `p` from the light sample `ls` (local direction `wl`) and
    /// scattered to `wo`, given the BSDF's value `f` towards it and its density `bsdf_pdf` (for
    /// MIS against the BSDF, which area lights and the environment take; 0 for a delta light),
    /// before its shadow ray: `None` where it brings nothing.
    fn direct(
        &self,
        p: Vec3,
        ng: Vec3,
        ls: &LightSample,
        wl: Vec3,
        f: Rgb,
        bsdf_pdf: f32,
    ) -> Option<Shadowed> {
        if f.max_element() <= 0.0 {
            return None;
        }
        let ng = if ls.wi.dot(ng) >= 0.0 { ng } else { -ng };
        let w = if ls.delta {
            1.0
        } else {
            power_heuristic(ls.pdf, bsdf_pdf)
        };
        Some(Shadowed {
            segment: shadow_segment(p, ng, ls.wi, ls.dist),
            throughput: Rgb::ONE,
            lit: f * wl.z.abs() * ls.li,
            scale: w / ls.pdf,
        })
    }

    /// Trace the shadow rays `pending` left (one slot a path) together, and add each one's
    /// light to its path's radiance in `found`.
    fn add_shadowed(&self, pending: &[Option<Shadowed>], found: &mut [(Rgb, Guide); BUNDLE]) {
        let mut lanes = [0usize; BUNDLE];
        let mut segments = [(Vec3::ZERO, Vec3::ZERO, 0.0); BUNDLE];
        let mut n = 0;
        for (k, shadowed) in pending.iter().enumerate() {
            if let Some(lit) = shadowed {
                lanes[n] = k;
                segments[n] = lit.segment;
                n += 1;
            }
        }
        if n == 0 {
            return;
        }
        let vis = self.transmittances(&segments[..n]);
        for (&k, vis) in lanes[..n].iter().zip(vis) {
            if let Some(lit) = &pending[k]
                && vis.max_element() > 0.0
            {
                found[k].0 += lit.light(vis);
            }
        }
    }

    /// Render every sample.
    pub fn render(&self) -> Film {
        self.render_with_progress(&|| {})
    }

    /// Render every sample, calling `row_done` as each row of pixels is finished (from any
    /// thread).
    pub fn render_with_progress(&self, row_done: &(dyn Fn() + Sync)) -> Film {
        let (w, h) = self.size();
        let mut acc = Accumulator::unguided(w, h);
        self.add_samples(&mut acc, self.settings.spp.max(1) as u32, row_done);
        acc.film()
    }

    /// Add `count` samples per pixel to `acc`, the ones after those it holds: passes of any
    /// sizes add up to one render of all their samples.
    pub fn add_samples(&self, acc: &mut Accumulator, count: u32, row_done: &(dyn Fn() + Sync)) {
        let extra = vec![count; acc.counts.len()];
        self.add_samples_to(acc, &extra, row_done);
    }

    /// Add `extra[k]` samples to pixel `k` of `acc` (row by row), each pixel's after those it
    /// holds: a pixel's samples are the same whichever passes brought them.
    pub fn add_samples_to(
        &self,
        acc: &mut Accumulator,
        extra: &[u32],
        row_done: &(dyn Fn() + Sync),
    ) {
        let (w, h) = self.size();
        assert_eq!(
            (acc.width, acc.height, extra.len()),
            (w, h, w * h),
            "an accumulator and counts of the image's size"
        );
        let counts = &acc.counts;
        let guided = acc.is_guided();
        let filter = self.settings.filter;
        let seed = self.settings.seed;
        let cam = self.camera;
        let steps = self.film_steps();
        let rows: Vec<Vec<PixelPass>> = (0..h)
            .into_par_iter()
            .map(|y| {
                // One batch for the row's bundles, cleared for each.
                let mut batch = drawloom_cloth::VertexBatch::new();
                (0..w)
                    .map(|x| {
                        let (mut sum, mut sum_sq) = (Rgb::ZERO, 0.0f64);
                        let mut guides = Guide::default();
                        let (first, count) = (counts[y * w + x], extra[y * w + x]);
                        // A fresh pixel's first block is the first half of this pass.
                        let mut half = (0, 0.0f64);
                        if count == 0 {
                            return PixelPass {
                                sum,
                                sum_sq,
                                guides,
                                half,
                            };
                        }
                        let pixel = PixelSampler::new(seed, x, y, first);
                        // The pixel's camera rays leave one point in nearly one direction:
                        // they meet the scene as bundles, then each path goes on alone.
                        let end = first + count;
                        for start in (first..end).step_by(BUNDLE) {
                            let n = (end - start).min(BUNDLE as u32) as usize;
                            let mut rays = [(Vec3::ZERO, Vec3::ZERO, Vec3::ZERO); BUNDLE];
                            let mut dirs = [Vec3::ZERO; BUNDLE];
                            let film = pixel.pixels(start);
                            for k in 0..n {
                                let [jx, jy] = film[k];
                                let (ox, oy) = filter.offset(jx, jy);
                                rays[k] = self.film_ray_stepped(
                                    x as f32 + 0.5 + ox,
                                    y as f32 + 0.5 + oy,
                                    &steps,
                                );
                                dirs[k] = rays[k].0;
                            }
                            let hits = self.scene.intersect_bundle(
                                cam.position,
                                &dirs[..n],
                                f32::INFINITY,
                            );
                            let mut found = [(Rgb::ZERO, Guide::default()); BUNDLE];
                            let mut pending = [None; BUNDLE];
                            let samplers: [PixelSampler; BUNDLE] =
                                std::array::from_fn(|k| pixel.with_index(start + k as u32));
                            self.first_vertices(
                                cam.position,
                                &rays[..n],
                                &samplers[..n],
                                &hits[..n],
                                guided,
                                &mut batch,
                                &mut found,
                                &mut pending,
                            );
                            // The first vertices' shadow rays, from nearby points (to one
                            // lamp, nearly one way), traced together.
                            self.add_shadowed(&pending[..n], &mut found);
                            for (k, (l, g)) in found[..n].iter().enumerate() {
                                let index = start + k as u32;
                                if first == 0 && index == count / 2 {
                                    half = (index, f64::from(luminance(sum)));
                                }
                                let l = if l.is_finite() { *l } else { Rgb::ZERO };
                                sum += l;
                                sum_sq += f64::from(luminance(l)).powi(2);
                                guides += *g;
                            }
                        }
                        PixelPass {
                            sum,
                            sum_sq,
                            guides,
                            half,
                        }
                    })
                    .collect::<Vec<_>>()
            })
            .inspect(|_| row_done())
            .collect();
        for (
            k,
            PixelPass {
                sum: s,
                sum_sq: q,
                guides: g,
                half,
            },
        ) in rows.into_iter().flatten().enumerate()
        {
            if extra[k] > 0 {
                acc.first_block[k] = if acc.counts[k] == 0 {
                    half
                } else {
                    (acc.counts[k], f64::from(luminance(acc.sum[k])))
                };
            }
            acc.sum[k] += s;
            acc.sum_sq[k] += q;
            if let Some(guides) = &mut acc.guides {
                guides[k] += g;
            }
            acc.counts[k] += extra[k];
        }
        acc.samples = acc.counts.iter().copied().min().unwrap_or(0);
    }
}

/// A light sample's contribution before its shadow ray: what reaches the camera is
/// `throughput · (lit · vis · scale)`, `vis` the transmittance along `segment`, in that order
/// of products (so that tracing the shadow ray later, with other paths', changes no bits of
/// it).
#[derive(Clone, Copy, Debug)]
struct Shadowed {
    /// The shadow ray, `(o, d, t_max)` ([`shadow_segment`]).
    segment: (Vec3, Vec3, f32),
    /// The path's throughput at the point.
    throughput: Rgb,
    /// `f · |cos θ| · L`.
    lit: Rgb,
    /// The MIS weight over the sample's density.
    scale: f32,
}

impl Shadowed {
    /// The light that reaches the camera, given the transmittance `vis` of the shadow ray.
    fn light(&self, vis: Rgb) -> Rgb {
        self.throughput * (self.lit * vis * self.scale)
    }
}

/// What a shadow ray has crossed: the product of the layers' pass-through, and their count.
#[derive(Clone, Copy, Debug)]
struct Through {
    t: Rgb,
    layers: usize,
}

impl Default for Through {
    fn default() -> Self {
        Through {
            t: Rgb::ONE,
            layers: 0,
        }
    }
}

impl Through {
    /// The transmittance: none past [`MAX_LAYERS`] layers.
    fn value(self) -> Rgb {
        if self.layers >= MAX_LAYERS {
            Rgb::ZERO
        } else {
            self.t
        }
    }
}

/// Where the film vector starts and how far it moves a pixel right and a pixel down
/// ([`PathTracer::film_steps`]).
#[derive(Clone, Copy, Debug)]
struct FilmSteps {
    corner: Vec3,
    right: Vec3,
    down: Vec3,
}

/// The shadow segment `(o, d, t_max)` from `p` (on a surface of geometric normal `ng` on the
/// light's side) towards a light at `dist` along `d`: started off the surface, and stopped
/// short of the light.
fn shadow_segment(p: Vec3, ng: Vec3, d: Vec3, dist: f32) -> (Vec3, Vec3, f32) {
    (offset_origin(p, ng, d), d, dist * (1.0 - 1e-4))
}

/// The UV step of a step `dp` on the surface at `hit`: `dp = du ∂p/∂u + dv ∂p/∂v` solved in
/// the least-squares sense, by the hit's UV gradients.
#[inline(always)]
fn uv_delta(dp: Vec3, hit: &Hit) -> Vec2 {
    let [gu, gv] = hit.uv_gradient;
    Vec2::new(gu.dot(dp), gv.dot(dp))
}

/// The footprint at a primary hit, in UV units: half a pixel's extent each way, from where
/// the ray's differentials meet the hit's plane.
#[inline(always)]
fn footprint_uv(o: Vec3, d: Vec3, ddx: Vec3, ddy: Vec3, hit: &Hit) -> Vec2 {
    let n = hit.ng;
    let plane = n.dot(hit.p - o);
    let at = |dd: Vec3| {
        let dir = d + dd;
        let denom = n.dot(dir);
        if denom.abs() < 1e-8 {
            return None;
        }
        Some(o + dir * (plane / denom) - hit.p)
    };
    let (Some(px), Some(py)) = (at(ddx), at(ddy)) else {
        return Vec2::splat(EDGE_ON_FOOTPRINT_UV);
    };
    let (ux, uy) = (uv_delta(px, hit), uv_delta(py, hit));
    Vec2::new(ux.x.abs().max(uy.x.abs()), ux.y.abs().max(uy.y.abs())) * 0.5
}
