//! The integrator and the film.
//!
//! A unidirectional path tracer with next-event estimation and multiple importance sampling
//! (the power heuristic) for area lights and the environment; delta lights (point, spot,
//! directional) are sampled by next-event estimation alone.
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
//! - **Determinism**: each pixel's random numbers come from a hash of its position and the
//!   seed, so the image does not depend on the thread count or the schedule.

use drawloom_cloth::testing::Pcg;
use drawloom_cloth::{Rgb, luminance};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::bvh::offset_origin;
use crate::scene::{Hit, Light, Scene};

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Samples per pixel (stratified over the nearest square grid).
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

/// The pixel filter. Samples are drawn where the filter weighs (filter importance sampling),
/// so each pixel is the plain mean of its own samples and stays independent of its
/// neighbours: determinism and parallelism come for free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Uniform over the pixel.
    Box,
    /// A Gaussian of standard deviation `sigma` pixels, truncated at 3σ.
    Gaussian {
        /// Standard deviation in pixels.
        sigma: f32,
    },
}

impl Filter {
    /// The offset from the pixel's centre of a sample drawn with stratified `(jx, jy)` in
    /// `[0, 1)²`.
    #[inline]
    fn offset(self, jx: f32, jy: f32) -> (f32, f32) {
        match self {
            Filter::Box => (jx - 0.5, jy - 0.5),
            Filter::Gaussian { sigma } => {
                // Box–Muller on the stratified pair, truncated by rejection-free clamping of
                // the radius to 3σ (the tail beyond holds 1 % of the weight).
                let r = sigma * (-2.0 * (1.0 - jx).max(1e-12).ln()).sqrt();
                let r = r.min(3.0 * sigma);
                let phi = 2.0 * std::f32::consts::PI * jy;
                (r * phi.cos(), r * phi.sin())
            }
        }
    }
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

/// Layers of cloth a ray may pass before it is taken as blocked.
const MAX_LAYERS: usize = 32;

#[inline]
fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 { a2 / (a2 + b2) } else { 0.0 }
}

fn pixel_seed(seed: u64, x: usize, y: usize) -> u64 {
    let mut h = seed ^ 0x9e37_79b9_7f4a_7c15;
    for v in [x as u64, y as u64] {
        h ^= v
            .wrapping_add(0x9e37_79b9_7f4a_7c15)
            .wrapping_add(h << 6)
            .wrapping_add(h >> 2);
        h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    }
    h
}

/// Solve `dp = du ∂p/∂u + dv ∂p/∂v` in the least-squares sense.
fn uv_delta(dp: Vec3, dpdu: Vec3, dpdv: Vec3) -> Vec2 {
    let (aa, ab, bb) = (dpdu.dot(dpdu), dpdu.dot(dpdv), dpdv.dot(dpdv));
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-20 {
        return Vec2::ZERO;
    }
    let (r0, r1) = (dpdu.dot(dp), dpdv.dot(dp));
    Vec2::new((bb * r0 - ab * r1) / det, (aa * r1 - ab * r0) / det)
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

impl Scene {
    /// The ray through the centre of pixel `(x, y)` of a `width × height` image, and its
    /// differentials to the next pixel right and down.
    fn centre_ray(&self, width: usize, height: usize, x: usize, y: usize) -> (Vec3, Vec3, Vec3) {
        let cam = self.camera;
        let film = |px: f32, py: f32| {
            cam.direction(
                2.0 * px / width as f32 - 1.0,
                1.0 - 2.0 * py / height as f32,
            )
        };
        let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
        let d = film(fx, fy);
        (d, film(fx + 1.0, fy) - d, film(fx, fy + 1.0) - d)
    }

    /// For each pixel of a `width × height` image (row by row from the top), the cloth its
    /// centre sees first, if it sees cloth: what image measurements compare a render with.
    pub fn fabric_points(&self, width: usize, height: usize) -> Vec<Option<FabricPoint>> {
        (0..width * height)
            .into_par_iter()
            .map(|k| {
                let (d, _, _) = self.centre_ray(width, height, k % width, k / width);
                let hit = self.intersect(self.camera.position, d, f32::INFINITY)?;
                let material = self.objects[hit.object].material;
                let crate::scene::Material::Cloth { mm_per_uv, .. } = &self.materials[material]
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

    /// The AOVs of a `width × height` image, one ray through each pixel's centre.
    pub fn aovs(&self, width: usize, height: usize) -> Aovs {
        let cam = self.camera;
        let rows: Vec<Vec<(Rgb, Vec3, f32)>> = (0..height)
            .into_par_iter()
            .map(|y| {
                (0..width)
                    .map(|x| {
                        let (d, ddx, ddy) = self.centre_ray(width, height, x, y);
                        let Some(hit) = self.intersect(cam.position, d, f32::INFINITY) else {
                            return (Rgb::ZERO, Vec3::ZERO, 0.0);
                        };
                        let fp = self.footprint_uv(cam.position, d, ddx, ddy, &hit);
                        let (albedo, level) = self.weave_colour(&hit, d, fp);
                        let n = if hit.side_facing(d) == drawloom_cloth::Side::Front {
                            hit.ns
                        } else {
                            -hit.ns
                        };
                        (albedo, n, level)
                    })
                    .collect()
            })
            .collect();
        let flat: Vec<(Rgb, Vec3, f32)> = rows.into_iter().flatten().collect();
        Aovs {
            width,
            height,
            albedo: flat.iter().map(|v| v.0).collect(),
            normal: flat.iter().map(|v| v.1).collect(),
            level: flat.iter().map(|v| v.2).collect(),
        }
    }

    /// How much light gets from `p` to `q` (or to infinity along `d` when `q` is `None`):
    /// 1 through empty space, the pass-through weights through cloth, 0 through anything else.
    fn transmittance(&self, p: Vec3, ng: Vec3, d: Vec3, dist: f32) -> Rgb {
        // The product of the layers' pass-through does not depend on their order, so any hit
        // will do, and the first opaque one ends the search.
        let o = offset_origin(p, ng, d);
        let mut t = Rgb::ONE;
        let mut layers = 0;
        self.for_each_hit(o, d, dist * (1.0 - 1e-4), &mut |hit| {
            layers += 1;
            let pass = self.pass_through(hit, d, Vec2::splat(0.05));
            t *= pass;
            pass.max_element() > 0.0 && layers < MAX_LAYERS
        });
        if layers >= MAX_LAYERS { Rgb::ZERO } else { t }
    }

    /// Radiance along a camera ray with direction differentials `ddx`, `ddy` (per pixel).
    fn radiance(
        &self,
        o: Vec3,
        d: Vec3,
        ddx: Vec3,
        ddy: Vec3,
        rng: &mut Pcg,
        settings: &Settings,
    ) -> Rgb {
        let (max_depth, lod) = (settings.max_depth, settings.lod);
        let mut radiance = Rgb::ZERO;
        let mut throughput = Rgb::ONE;
        let (mut o, mut d) = (o, d);
        // Density of the direction that led here, for MIS on emitters hit (None: a delta).
        let mut last_pdf: Option<f32> = None;
        let mut depth = 0;
        let mut layers = 0;
        let mut primary = true;
        loop {
            let hit = self.intersect(o, d, f32::INFINITY);
            // Area lights seen along the ray.
            let t_surface = hit.map_or(f32::INFINITY, |h| h.t);
            if let Some((t_light, le, pdf_light)) = self.hit_light(o, d) {
                if t_light < t_surface {
                    let w = last_pdf.map_or(1.0, |p| power_heuristic(p, pdf_light));
                    radiance += throughput * le * w;
                    break;
                }
            }
            let Some(hit) = hit else {
                let w = last_pdf.map_or(1.0, |p| power_heuristic(p, self.environment_pdf(d)));
                radiance += throughput * self.environment_radiance(d) * w;
                break;
            };
            let footprint = if !lod {
                Vec2::ZERO
            } else if primary {
                self.footprint_uv(o, d, ddx, ddy, &hit)
            } else {
                Vec2::splat(0.05)
            };
            let s = self.shade(&hit, d, footprint);
            let wo = s.to_local(-d);
            // Straight through the gaps.
            let pass = s.bsdf.pass_through(wo);
            let q = luminance(pass).clamp(0.0, 0.99);
            if q > 0.0 && layers < MAX_LAYERS {
                if rng.unit() < q {
                    throughput *= pass / q;
                    o = offset_origin(hit.p, hit.ng, d);
                    layers += 1;
                    continue;
                }
                throughput /= 1.0 - q;
            }
            // Paths longer than max_depth segments end here.
            if depth + 2 > max_depth {
                break;
            }
            // Next-event estimation: one light, or the environment.
            radiance += throughput * self.direct(&hit, &s, wo, rng);
            let Some(bs) = s.bsdf.sample(wo, rng.unit(), [rng.unit(), rng.unit()]) else {
                break;
            };
            let wi = s.to_world(bs.wi);
            throughput *= bs.f * bs.wi.z.abs() / bs.pdf;
            if !throughput.is_finite() || throughput.max_element() <= 0.0 {
                break;
            }
            last_pdf = Some(bs.pdf);
            o = offset_origin(hit.p, s.ng, wi);
            d = wi;
            depth += 1;
            primary = false;
            // Russian roulette after a few bounces.
            if depth >= 3 {
                let p = throughput.max_element().min(0.95);
                if rng.unit() >= p {
                    break;
                }
                throughput /= p;
            }
        }
        if radiance.is_finite() {
            radiance
        } else {
            Rgb::ZERO
        }
    }

    fn footprint_uv(&self, o: Vec3, d: Vec3, ddx: Vec3, ddy: Vec3, hit: &Hit) -> Vec2 {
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
            return Vec2::splat(1.0);
        };
        let (ux, uy) = (
            uv_delta(px, hit.dpdu, hit.dpdv),
            uv_delta(py, hit.dpdu, hit.dpdv),
        );
        // Radius: half a pixel's extent each way.
        Vec2::new(ux.x.abs().max(uy.x.abs()), ux.y.abs().max(uy.y.abs())) * 0.5
    }

    /// The solid-angle density with which [`Scene::direct`] samples the environment towards
    /// `d`, counting the choice of the environment among the lights.
    fn environment_pdf(&self, d: Vec3) -> f32 {
        if self.environment.max_element() <= 0.0 {
            return 0.0;
        }
        let choose = 1.0 / self.light_count() as f32;
        choose
            * match &self.environment_map {
                Some(map) => map.pdf(d),
                None => 1.0 / (4.0 * std::f32::consts::PI),
            }
    }

    /// The nearest area light along a ray: distance, radiance and solid-angle density of
    /// sampling that point by [`Scene::direct`].
    fn hit_light(&self, o: Vec3, d: Vec3) -> Option<(f32, Rgb, f32)> {
        let mut best: Option<(f32, Rgb, f32)> = None;
        let choose = 1.0 / self.light_count() as f32;
        for light in &self.lights {
            if let Light::Rect {
                corner,
                edge_u,
                edge_v,
                radiance,
            } = *light
            {
                let n = edge_u.cross(edge_v);
                let area = n.length();
                let n = n / area;
                let denom = n.dot(d);
                if denom >= 0.0 {
                    continue; // seen from behind: it emits nothing that way
                }
                let t = n.dot(corner - o) / denom;
                if t <= 1e-5 || best.is_some_and(|b| b.0 <= t) {
                    continue;
                }
                let rel = o + d * t - corner;
                let (s, r) = (
                    rel.dot(edge_u) / edge_u.length_squared(),
                    rel.dot(edge_v) / edge_v.length_squared(),
                );
                if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&r) {
                    continue;
                }
                let pdf = choose * t * t / (area * (-denom));
                best = Some((t, radiance, pdf));
            }
        }
        best
    }

    fn light_count(&self) -> usize {
        self.lights.len() + usize::from(self.environment.max_element() > 0.0)
    }

    /// Light arriving directly at `hit` and scattered to `wo`: one light chosen uniformly (the
    /// environment counts as one), with MIS against the BSDF for area lights and the sky.
    fn direct(&self, hit: &Hit, s: &crate::scene::Shading<'_>, wo: Vec3, rng: &mut Pcg) -> Rgb {
        let count = self.light_count();
        if count == 0 {
            return Rgb::ZERO;
        }
        let k = ((rng.unit() * count as f32) as usize).min(count - 1);
        let choose = count as f32;
        let (u0, u1) = (rng.unit(), rng.unit());
        // (direction, distance, radiance arriving (without visibility), pdf, is delta)
        let (wi, dist, li, pdf, delta) = if k == self.lights.len() {
            match &self.environment_map {
                Some(map) => {
                    let (wi, l, pdf) = map.sample(u0, u1);
                    (wi, f32::INFINITY, l * self.environment, pdf, false)
                }
                None => {
                    let z = 1.0 - 2.0 * u0;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    let phi = 2.0 * std::f32::consts::PI * u1;
                    let wi = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                    let pdf = 1.0 / (4.0 * std::f32::consts::PI);
                    (wi, f32::INFINITY, self.environment, pdf, false)
                }
            }
        } else {
            match self.lights[k] {
                Light::Point {
                    position,
                    intensity,
                } => {
                    let v = position - hit.p;
                    let d2 = v.length_squared();
                    (v / d2.sqrt(), d2.sqrt(), intensity / d2, 1.0, true)
                }
                Light::Spot {
                    position,
                    direction,
                    intensity,
                    cos_inner,
                    cos_outer,
                } => {
                    let v = position - hit.p;
                    let d2 = v.length_squared();
                    let wi = v / d2.sqrt();
                    let c = (-wi).dot(direction.normalize_or(Vec3::NEG_Z));
                    let t = ((c - cos_outer) / (cos_inner - cos_outer).max(1e-6)).clamp(0.0, 1.0);
                    let falloff = t * t * (3.0 - 2.0 * t);
                    (wi, d2.sqrt(), intensity * falloff / d2, 1.0, true)
                }
                Light::Directional {
                    direction,
                    irradiance,
                } => (
                    direction.normalize_or(Vec3::Z),
                    f32::INFINITY,
                    irradiance,
                    1.0,
                    true,
                ),
                Light::Rect {
                    corner,
                    edge_u,
                    edge_v,
                    radiance,
                } => {
                    let q = corner + edge_u * u0 + edge_v * u1;
                    let v = q - hit.p;
                    let d2 = v.length_squared();
                    let wi = v / d2.sqrt();
                    let n = edge_u.cross(edge_v);
                    let area = n.length();
                    let cos_l = (-wi).dot(n / area);
                    if cos_l <= 0.0 {
                        return Rgb::ZERO;
                    }
                    (wi, d2.sqrt(), radiance, d2 / (area * cos_l), false)
                }
            }
        };
        if li.max_element() <= 0.0 || pdf <= 0.0 {
            return Rgb::ZERO;
        }
        let wl = s.to_local(wi);
        // Delta lights need no density; the others weigh it by MIS.
        let (f, bsdf_pdf) = if delta {
            (s.bsdf.eval(wo, wl), 0.0)
        } else {
            s.bsdf.eval_pdf(wo, wl)
        };
        if f.max_element() <= 0.0 {
            return Rgb::ZERO;
        }
        let ng = if wi.dot(s.ng) >= 0.0 { s.ng } else { -s.ng };
        let vis = self.transmittance(hit.p, ng, wi, dist);
        if vis.max_element() <= 0.0 {
            return Rgb::ZERO;
        }
        let light_pdf = pdf / choose;
        let w = if delta {
            1.0
        } else {
            power_heuristic(light_pdf, bsdf_pdf)
        };
        f * wl.z.abs() * li * vis * (w / light_pdf)
    }

    /// Render the scene.
    pub fn render(&self, settings: &Settings) -> Film {
        self.render_with_progress(settings, &|| {})
    }

    /// Render the scene, calling `row_done` as each row of pixels is finished (from any
    /// thread).
    pub fn render_with_progress(&self, settings: &Settings, row_done: &(dyn Fn() + Sync)) -> Film {
        let (w, h) = (settings.width.max(1), settings.height.max(1));
        let strata = (settings.spp.max(1) as f32).sqrt().ceil() as usize;
        let spp = settings.spp.max(1);
        let cam = self.camera;
        let rows: Vec<Vec<Rgb>> = (0..h)
            .into_par_iter()
            .map(|y| {
                (0..w)
                    .map(|x| {
                        let mut rng = Pcg::new(pixel_seed(settings.seed, x, y));
                        let mut sum = Rgb::ZERO;
                        for k in 0..spp {
                            let (sx, sy) = (k % strata, (k / strata) % strata);
                            let jx = (sx as f32 + rng.unit()) / strata as f32;
                            let jy = (sy as f32 + rng.unit()) / strata as f32;
                            let film = |px: f32, py: f32| {
                                cam.direction(2.0 * px / w as f32 - 1.0, 1.0 - 2.0 * py / h as f32)
                            };
                            let (ox, oy) = settings.filter.offset(jx, jy);
                            let (fx, fy) = (x as f32 + 0.5 + ox, y as f32 + 0.5 + oy);
                            let d = film(fx, fy);
                            let ddx = film(fx + 1.0, fy) - d;
                            let ddy = film(fx, fy + 1.0) - d;
                            sum += self.radiance(cam.position, d, ddx, ddy, &mut rng, settings);
                        }
                        sum / spp as f32
                    })
                    .collect::<Vec<Rgb>>()
            })
            .inspect(|_| row_done())
            .collect();
        Film {
            width: w,
            height: h,
            pixels: rows.into_iter().flatten().collect(),
        }
    }
}
