//! Lights that sample themselves, and the choice of one in proportion to its power.
//!
//! Every emitter, the environment included, answers three questions (as pbrt-v4's lights do):
//! [`Emitter::sample_li`] draws a direction towards it from a point, with the radiance
//! arriving and its solid-angle density; [`Emitter::pdf_li`] gives that density for a direction
//! found otherwise (a BSDF sample that hit it), for multiple importance sampling; and `le`
//! gives what a ray sees of it.
//!
//! [`LightSet`] chooses one emitter per sample from an alias table built on their powers, in
//! constant time however many lights there are; the choice's probability enters the MIS
//! weights on both sides. Powers, with `R` the radius of the sphere round the scene's
//! geometry (what a distant emitter can light):
//!
//! | emitter | power |
//! |---|---|
//! | point | `4π I` |
//! | spot | `2π (1 − (cos θ_inner + cos θ_outer) / 2) I` |
//! | rectangle | `π A L` |
//! | directional | `π R² E` |
//! | environment | `4π · π R² · L̄`, its mean radiance over the sphere times its solid angle, over the disc it lights |
//!
//! in luminance. An emitter of no power is never chosen.
//!
//! **A constant environment beside other emitters is left to the BSDF samples** (its power
//! counts as 0). Every BSDF sample that leaves the scene finds it, and now that the cloth's
//! BSDF is drawn close to its value times its cosine, those samples alone estimate a
//! uniform sky about as well as light samples would; a point, spot or directional light, on
//! the other hand, only a light sample can find. By power, the sky of the bench close-up
//! took 18 % of the choices and the demo's dim sky 23 % (its power grows with the scene's
//! disc), samples its lamps then lacked. Measured at 160 × 120, 16 spp, relative RMSE
//! against 4096 spp (`benches/equal-time.sh`'s scenes): the demo 6.6 % → 4.2 %, the close-up
//! 6.3 % → 6.0 %, the lamp under a dim sky 3.0 % → 2.6 %, the gaps lit from behind
//! unchanged. pbrt-v4 does the same for its uniform infinite light where MIS with the BSDF
//! is available (`allowIncompletePDF`). A sky alone is still chosen for every light sample:
//! nothing else needs them, and there it is worth it (6.9 % against 9.1 % by the BSDF alone).
//! An environment map keeps its power: its bright parts (a sun) are what light samples find
//! and BSDF samples miss.
//!
//! The point asking is a surface: [`Emitter::sample_li`] and [`Emitter::pdf_li`] take its
//! shading normal on the side it is seen from, as pbrt-v4's light sample context does. Only
//! a constant environment uses it: its directions are drawn by the cosine about that normal,
//! three in four on the near side and the rest on the far one, for the light through the
//! cloth (`sample_two_cosines`); an environment map is drawn by its own radiance.

use std::f32::consts::PI;
use std::sync::Arc;

use drawloom_cloth::{Rgb, luminance};
use drawloom_weave::fastmath::acos;
use glam::Vec3;

use crate::envmap::EnvMap;
use crate::sampling::{AliasTable, sample_sphere};
use crate::scene::{Light, Scene};

/// A direction towards an emitter from a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// The direction, unit.
    pub wi: Vec3,
    /// The distance to the emitter along `wi` (infinite for the environment and directional
    /// lights).
    pub dist: f32,
    /// What arrives, without visibility: radiance, or for a delta light the irradiance on a
    /// surface facing it.
    pub li: Rgb,
    /// The solid-angle density of the direction (1 for a delta light), with the choice of the
    /// emitter counted where a [`LightSet`] drew it.
    pub pdf: f32,
    /// Whether the emitter is a point or a direction, which no BSDF sample can hit.
    pub delta: bool,
}

/// The environment as an emitter: a constant radiance, or a map scaled by it.
#[derive(Clone, Debug)]
pub struct Environment {
    /// The radiance, or the map's scale.
    pub radiance: Rgb,
    /// The map.
    pub map: Option<Arc<EnvMap>>,
}

impl Environment {
    /// Radiance arriving along `-d`, from direction `d`.
    #[inline]
    pub fn le(&self, d: Vec3) -> Rgb {
        match &self.map {
            Some(map) => map.eval(d) * self.radiance,
            None => self.radiance,
        }
    }

    fn mean_luminance(&self) -> f32 {
        match &self.map {
            Some(map) => map.mean_luminance() * luminance(self.radiance),
            None => luminance(self.radiance),
        }
    }
}

/// One emitter: a light of the scene, or the environment.
#[derive(Clone, Debug)]
pub enum Emitter {
    /// A light.
    Light(Light),
    /// The environment.
    Environment(Environment),
}

impl Emitter {
    /// Draw a direction towards the emitter from `p`, on a surface of shading normal `n`
    /// (on the side it is seen from), by `u`; `None` where it cannot light `p` (behind a
    /// rectangle, outside a spot's cone).
    pub fn sample_li(&self, p: Vec3, n: Vec3, u: [f32; 2]) -> Option<LightSample> {
        let s = match *self {
            Emitter::Environment(ref env) => match &env.map {
                Some(map) => {
                    let (wi, l, pdf) = map.sample(u[0], u[1]);
                    LightSample {
                        wi,
                        dist: f32::INFINITY,
                        li: l * env.radiance,
                        pdf,
                        delta: false,
                    }
                }
                None => {
                    let wi = sample_two_cosines(n, u);
                    LightSample {
                        wi,
                        dist: f32::INFINITY,
                        li: env.radiance,
                        pdf: two_cosines_pdf(n, wi),
                        delta: false,
                    }
                }
            },
            Emitter::Light(Light::Point {
                position,
                intensity,
            }) => {
                let v = position - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                // One division where `v / dist` and `intensity / d2` took three.
                let inv = 1.0 / dist;
                LightSample {
                    wi: v * inv,
                    dist,
                    li: intensity * (inv * inv),
                    pdf: 1.0,
                    delta: true,
                }
            }
            Emitter::Light(Light::Spot {
                position,
                direction,
                intensity,
                cos_inner,
                cos_outer,
            }) => {
                let v = position - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                let wi = v / dist;
                let c = (-wi).dot(direction.normalize_or(Vec3::NEG_Z));
                let t = ((c - cos_outer) / (cos_inner - cos_outer).max(1e-6)).clamp(0.0, 1.0);
                let falloff = t * t * (3.0 - 2.0 * t);
                LightSample {
                    wi,
                    dist,
                    li: intensity * falloff / d2,
                    pdf: 1.0,
                    delta: true,
                }
            }
            Emitter::Light(Light::Directional {
                direction,
                irradiance,
            }) => LightSample {
                wi: direction.normalize_or(Vec3::Z),
                dist: f32::INFINITY,
                li: irradiance,
                pdf: 1.0,
                delta: true,
            },
            Emitter::Light(Light::Rect {
                corner,
                edge_u,
                edge_v,
                radiance,
            }) => {
                let n = edge_u.cross(edge_v);
                let area = n.length();
                if (p - corner).dot(n) <= 0.0 {
                    return None; // behind it: it lights nothing here
                }
                let (q, pdf) = match SphericalRect::new(corner, edge_u, edge_v, p) {
                    Some(sr) => (sr.sample(u), 1.0 / sr.solid_angle),
                    None => (corner + edge_u * u[0] + edge_v * u[1], 0.0),
                };
                let v = q - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                let wi = v / dist;
                let cos_l = (-wi).dot(n / area);
                if cos_l <= 0.0 {
                    return None;
                }
                LightSample {
                    wi,
                    dist,
                    li: radiance,
                    pdf: if pdf > 0.0 { pdf } else { d2 / (area * cos_l) },
                    delta: false,
                }
            }
        };
        (s.li.max_element() > 0.0 && s.pdf > 0.0 && s.pdf.is_finite()).then_some(s)
    }

    /// The solid-angle density with which [`Emitter::sample_li`] draws `wi` from `p`, where a
    /// ray from `p` along `wi` reaches the emitter; 0 for delta lights.
    pub fn pdf_li(&self, p: Vec3, n: Vec3, wi: Vec3) -> f32 {
        match self {
            Emitter::Environment(env) => match &env.map {
                Some(map) => map.pdf(wi),
                None => two_cosines_pdf(n, wi),
            },
            Emitter::Light(Light::Rect { .. }) => self.le(p, n, wi).map_or(0.0, |(_, _, pdf)| pdf),
            Emitter::Light(_) => 0.0,
        }
    }

    /// What a ray from `o` along `d` sees of the emitter, where it meets it: the distance, the
    /// radiance and [`Emitter::pdf_li`] there. Delta lights are never seen.
    pub fn le(&self, o: Vec3, n: Vec3, d: Vec3) -> Option<(f32, Rgb, f32)> {
        self.le_before(o, n, d, f32::INFINITY, true)
    }

    /// [`Emitter::le`] where the emitter is met before `t_max`, with the density only where
    /// `with_pdf` asks for it (0 otherwise): a ray that meets a surface first, or a camera
    /// ray, which takes no MIS weight, needs no spherical rectangle built. On the gaps lit
    /// from behind, every camera ray's line meets the rectangle beyond the cloth.
    pub fn le_before(
        &self,
        o: Vec3,
        n: Vec3,
        d: Vec3,
        t_max: f32,
        with_pdf: bool,
    ) -> Option<(f32, Rgb, f32)> {
        match *self {
            Emitter::Environment(ref env) => (t_max == f32::INFINITY).then(|| {
                let pdf = if with_pdf { self.pdf_li(o, n, d) } else { 0.0 };
                (f32::INFINITY, env.le(d), pdf)
            }),
            Emitter::Light(Light::Rect {
                corner,
                edge_u,
                edge_v,
                radiance,
            }) => {
                let n = edge_u.cross(edge_v);
                let area = n.length();
                let n = n / area;
                let denom = n.dot(d);
                if denom >= 0.0 {
                    return None; // seen from behind: it emits nothing that way
                }
                let t = n.dot(corner - o) / denom;
                if t <= 1e-5 || !t.is_finite() || t >= t_max {
                    return None;
                }
                let rel = o + d * t - corner;
                let (s, r) = (
                    rel.dot(edge_u) / edge_u.length_squared(),
                    rel.dot(edge_v) / edge_v.length_squared(),
                );
                if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&r) {
                    return None;
                }
                let pdf = if !with_pdf {
                    0.0
                } else {
                    match SphericalRect::new(corner, edge_u, edge_v, o) {
                        Some(sr) => 1.0 / sr.solid_angle,
                        None => t * t / (area * (-denom)),
                    }
                };
                Some((t, radiance, pdf))
            }
            Emitter::Light(_) => None,
        }
    }

    /// The power by which [`LightSet`] chooses the emitter (see the module documentation),
    /// `radius` the radius of the sphere round the scene.
    pub fn power(&self, radius: f32) -> f32 {
        let disc = PI * radius * radius;
        let p = match *self {
            Emitter::Environment(ref env) => 4.0 * PI * disc * env.mean_luminance(),
            Emitter::Light(Light::Point { intensity, .. }) => 4.0 * PI * luminance(intensity),
            Emitter::Light(Light::Spot {
                intensity,
                cos_inner,
                cos_outer,
                ..
            }) => 2.0 * PI * (1.0 - 0.5 * (cos_inner + cos_outer)) * luminance(intensity),
            Emitter::Light(Light::Directional { irradiance, .. }) => disc * luminance(irradiance),
            Emitter::Light(Light::Rect {
                edge_u,
                edge_v,
                radiance,
                ..
            }) => PI * edge_u.cross(edge_v).length() * luminance(radiance),
        };
        if p.is_finite() { p.max(0.0) } else { 0.0 }
    }
}

/// The share of a constant environment's directions drawn on the side of the surface it
/// is seen from; the rest go to the far side, for the light through the cloth.
const FRONT_SHARE: f32 = 0.75;

/// A direction towards a constant environment from a surface of normal `n` (on the side it
/// is seen from): cosine-distributed about `n` with probability [`FRONT_SHARE`], else about
/// `−n`. A BSDF times its cosine is near this shape for the diffuse body and the light through
/// a cloth alike, where the uniform sphere sent half its directions behind an opaque surface
/// and weighted grazing ones like the rest: lit by the sky alone, the bench close-up at
/// 160 × 120 and 16 spp went from 9.0 % to 7.3 % relative RMSE against 4096 spp; with its
/// lamp as well, a share of 0.75 gave 6.38 %, 0.5 gave 6.45 % and 0.9 gave 6.50 %. A point
/// `n + s`, `s` uniform on the sphere, is cosine-distributed about `n`.
fn sample_two_cosines(n: Vec3, u: [f32; 2]) -> Vec3 {
    let (axis, u0) = if u[0] < FRONT_SHARE {
        (n, u[0] / FRONT_SHARE)
    } else {
        (-n, (u[0] - FRONT_SHARE) / (1.0 - FRONT_SHARE))
    };
    (axis + sample_sphere([u0.min(1.0), u[1]])).normalize_or(axis)
}

/// The solid-angle density of [`sample_two_cosines`].
fn two_cosines_pdf(n: Vec3, wi: Vec3) -> f32 {
    let c = n.dot(wi);
    if c >= 0.0 {
        FRONT_SHARE * c / PI
    } else {
        (1.0 - FRONT_SHARE) * -c / PI
    }
}

/// A rectangle as seen from a point: what sampling it uniformly by solid angle needs (Ureña,
/// Fajardo and King 2013, "An area-preserving parametrization for spherical rectangles").
/// Drawing points uniformly over the area sends most of them, for a large panel close by,
/// to its far edges at grazing angles, each with a huge weight; by solid angle every
/// direction towards it is as likely as it is bright.
#[derive(Clone, Copy, Debug)]
struct SphericalRect {
    o: Vec3,
    x: Vec3,
    y: Vec3,
    z: Vec3,
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    z0: f32,
    b0: f32,
    b1: f32,
    k: f32,
    solid_angle: f32,
}

/// Below this solid angle (steradians) a rectangle is sampled by area: the spherical
/// construction loses its precision in `f32`, and area sampling is as good there.
const MIN_SPHERICAL_SOLID_ANGLE: f32 = 3e-4;

impl SphericalRect {
    /// The rectangle `corner + s edge_u + t edge_v` seen from `o`; `None` when its edges are
    /// not at right angles, or it looks too small (sample it by area then).
    fn new(corner: Vec3, edge_u: Vec3, edge_v: Vec3, o: Vec3) -> Option<SphericalRect> {
        let (lu, lv) = (edge_u.length(), edge_v.length());
        if lu <= 0.0 || lv <= 0.0 || edge_u.dot(edge_v).abs() > 1e-4 * lu * lv {
            return None;
        }
        let (x, y) = (edge_u / lu, edge_v / lv);
        let mut z = x.cross(y);
        let d = corner - o;
        let mut z0 = d.dot(z);
        if z0 > 0.0 {
            z = -z;
            z0 = -z0;
        }
        if z0.abs() < 1e-7 {
            return None;
        }
        let (x0, y0) = (d.dot(x), d.dot(y));
        let (x1, y1) = (x0 + lu, y0 + lv);
        // The normals of the planes through `o` and each edge, `v00 × v10` and on round
        // (`v00 = (x0, y0, z0)` the corner, in the rectangle's frame), have two components
        // each: `n0 = (0, z0, −y0) / r(y0)`, `n1 = (−z0, 0, x1) / r(x1)`, `n2 = (0, −z0, y1) /
        // r(y1)`, `n3 = (z0, 0, −x0) / r(x0)`, with `r(a) = √(a² + z0²)`. The angles between
        // them follow from their coordinates, without the cross products.
        let z2 = z0 * z0;
        let [rx0, rx1, ry0, ry1] = [x0, x1, y0, y1].map(|a| (a * a + z2).sqrt());
        // The sampling and the density both take the angles from here (the polynomial acos
        // of fastmath), so they agree.
        let angle = |c: f32| acos(c.clamp(-1.0, 1.0));
        let (g0, g1, g2, g3) = (
            angle(y0 * x1 / (ry0 * rx1)),
            angle(-x1 * y1 / (rx1 * ry1)),
            angle(x0 * y1 / (ry1 * rx0)),
            angle(-x0 * y0 / (rx0 * ry0)),
        );
        let (b0, b1) = (-y0 / ry0, y1 / ry1);
        let k = 2.0 * PI - g2 - g3;
        let solid_angle = g0 + g1 - k;
        if !(solid_angle.is_finite() && solid_angle > MIN_SPHERICAL_SOLID_ANGLE) {
            return None;
        }
        Some(SphericalRect {
            o,
            x,
            y,
            z,
            x0,
            x1,
            y0,
            y1,
            z0,
            b0,
            b1,
            k,
            solid_angle,
        })
    }

    /// The point of the rectangle in the direction `u` picks, uniformly by solid angle.
    fn sample(&self, u: [f32; 2]) -> Vec3 {
        let au = u[0] * self.solid_angle + self.k;
        let fu = (au.cos() * self.b0 - self.b1) / au.sin();
        let cu = (1.0 / (fu * fu + self.b0 * self.b0).sqrt())
            .copysign(fu)
            .clamp(-1.0, 1.0);
        let xu = (-(cu * self.z0) / (1.0 - cu * cu).max(1e-12).sqrt()).clamp(self.x0, self.x1);
        let d = (xu * xu + self.z0 * self.z0).sqrt();
        let h0 = self.y0 / (d * d + self.y0 * self.y0).sqrt();
        let h1 = self.y1 / (d * d + self.y1 * self.y1).sqrt();
        let hv = h0 + u[1] * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-6 {
            (hv * d / (1.0 - hv2).sqrt()).clamp(self.y0, self.y1)
        } else {
            self.y1
        };
        self.o + self.x * xu + self.y * yv + self.z * self.z0
    }
}

/// Every emitter of a scene, chosen in proportion to power.
#[derive(Clone, Debug)]
pub struct LightSet {
    emitters: Vec<Emitter>,
    /// The index of the environment in `emitters`, when it emits.
    environment: Option<usize>,
    /// Indices of the emitters a ray can hit (rectangles), for [`LightSet::hit`].
    areas: Vec<usize>,
    choice: Option<AliasTable>,
}

impl LightSet {
    /// The emitters of `scene`: its lights, and its environment where it gives light.
    pub fn new(scene: &Scene) -> LightSet {
        let mut emitters: Vec<Emitter> = scene.lights.iter().copied().map(Emitter::Light).collect();
        let env = Environment {
            radiance: scene.environment,
            map: scene.environment_map.clone(),
        };
        let environment = (env.radiance.max_element() > 0.0).then(|| {
            emitters.push(Emitter::Environment(env));
            emitters.len() - 1
        });
        let radius = scene.bounding_radius().max(1e-3);
        let mut powers: Vec<f32> = emitters.iter().map(|e| e.power(radius)).collect();
        // A constant environment shared with other emitters takes no share of the choice.
        if let Some(k) = environment {
            let constant = matches!(
                &emitters[k],
                Emitter::Environment(Environment { map: None, .. })
            );
            let others = powers.iter().enumerate().any(|(j, &p)| j != k && p > 0.0);
            if constant && others {
                powers[k] = 0.0;
            }
        }
        let areas = emitters
            .iter()
            .enumerate()
            .filter(|(_, e)| matches!(e, Emitter::Light(Light::Rect { .. })))
            .map(|(k, _)| k)
            .collect();
        LightSet {
            choice: AliasTable::new(&powers),
            emitters,
            environment,
            areas,
        }
    }

    /// Whether anything emits.
    pub fn is_empty(&self) -> bool {
        self.choice.is_none()
    }

    /// The probability of choosing emitter `k`.
    pub fn pmf(&self, k: usize) -> f32 {
        self.choice.as_ref().map_or(0.0, |c| c.pmf(k))
    }

    /// Choose an emitter by `u_choice` and draw a direction towards it from `p` by `u`; the
    /// density counts the choice.
    pub fn sample(&self, p: Vec3, n: Vec3, u_choice: f32, u: [f32; 2]) -> Option<LightSample> {
        let (k, pmf) = self.choice.as_ref()?.sample(u_choice);
        let s = self.emitters[k].sample_li(p, n, u)?;
        Some(LightSample {
            pdf: s.pdf * pmf,
            ..s
        })
    }

    /// The nearest rectangle a ray from `o` along `d` meets before `t_max`: its radiance, and
    /// the density with which [`LightSet::sample`] would have drawn that direction (where
    /// `with_pdf` asks for it; 0 otherwise).
    #[inline]
    pub fn hit(&self, o: Vec3, n: Vec3, d: Vec3, t_max: f32, with_pdf: bool) -> Option<(Rgb, f32)> {
        // Most scenes have no rectangle: every segment of every path asks (58 instructions
        // a close-up sample, the call's included, for nothing).
        if self.areas.is_empty() {
            return None;
        }
        self.hit_areas(o, n, d, t_max, with_pdf)
    }

    /// [`LightSet::hit`] where there are rectangles.
    fn hit_areas(
        &self,
        o: Vec3,
        n: Vec3,
        d: Vec3,
        t_max: f32,
        with_pdf: bool,
    ) -> Option<(Rgb, f32)> {
        let mut best: Option<(f32, Rgb, f32)> = None;
        for &k in &self.areas {
            let before = best.map_or(t_max, |b| b.0);
            if let Some((t, le, pdf)) = self.emitters[k].le_before(o, n, d, before, with_pdf) {
                best = Some((t, le, pdf * self.pmf(k)));
            }
        }
        best.map(|(_, le, pdf)| (le, pdf))
    }

    /// What a ray that leaves the scene along `d` from `o` sees of the environment, and the
    /// density with which [`LightSet::sample`] would have drawn `d`.
    pub fn environment(&self, o: Vec3, n: Vec3, d: Vec3) -> Option<(Rgb, f32)> {
        let k = self.environment?;
        let (_, le, pdf) = self.emitters[k].le(o, n, d)?;
        Some((le, pdf * self.pmf(k)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg;

    /// Directions drawn by solid angle land on the rectangle, and its solid angle is what
    /// integrating `cos / d²` over its area gives.
    #[test]
    fn a_rectangle_is_sampled_by_solid_angle() {
        let (corner, eu, ev) = (Vec3::new(-3.0, -2.0, -0.2), Vec3::X * 6.0, Vec3::Y * 4.0);
        let mut rng = Pcg::new(4);
        for o in [
            Vec3::new(0.1, 0.2, 0.0),
            Vec3::new(2.5, -1.0, 0.5),
            Vec3::new(-8.0, 3.0, 2.0),
        ] {
            let sr = SphericalRect::new(corner, eu, ev, o).unwrap();
            for _ in 0..200 {
                let q = sr.sample([rng.unit(), rng.unit()]);
                let rel = q - corner;
                let (s, t) = (rel.dot(eu) / 36.0, rel.dot(ev) / 16.0);
                assert!(
                    (-1e-4..=1.0001).contains(&s) && (-1e-4..=1.0001).contains(&t),
                    "{q}"
                );
                assert!((q.z + 0.2).abs() < 1e-4);
            }
            let n = 400;
            let mut sum = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    let q = corner
                        + eu * ((i as f32 + 0.5) / n as f32)
                        + ev * ((j as f32 + 0.5) / n as f32);
                    let v = q - o;
                    let d2 = v.length_squared();
                    sum += f64::from(v.z.abs() / d2.sqrt() / d2);
                }
            }
            let by_area = sum * 24.0 / f64::from(n * n);
            let s = f64::from(sr.solid_angle);
            assert!(
                (s - by_area).abs() < 2e-3 * by_area,
                "{s} against {by_area}"
            );
        }
    }

    /// A constant sky beside a lamp takes no light samples (the BSDF's find it), and the
    /// lamp takes them all; alone, it takes them all; the lamp's share is its power's either
    /// way.
    #[test]
    fn a_constant_sky_beside_a_lamp_is_left_to_the_bsdf() {
        let lamp = Light::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            intensity: Rgb::splat(5.0),
        };
        let sky = Rgb::splat(0.3);
        let both = LightSet::new(&Scene::new(vec![], vec![], vec![lamp], sky));
        assert_eq!((both.pmf(0), both.pmf(1)), (1.0, 0.0));
        let mut rng = Pcg::new(2);
        for _ in 0..100 {
            let s = both
                .sample(Vec3::ZERO, Vec3::Y, rng.unit(), [rng.unit(), rng.unit()])
                .expect("the lamp lights the origin");
            assert!(s.delta, "only the lamp is drawn");
        }
        // What a BSDF sample that leaves the scene finds: the sky, with no light-sample
        // density to weigh it against.
        let (le, pdf) = both.environment(Vec3::ZERO, Vec3::Y, Vec3::Y).unwrap();
        assert_eq!((le, pdf), (sky, 0.0));
        let alone = LightSet::new(&Scene::new(vec![], vec![], vec![], sky));
        assert_eq!(alone.pmf(0), 1.0);
        let (_, pdf) = alone.environment(Vec3::ZERO, Vec3::Y, Vec3::Y).unwrap();
        assert!((pdf - FRONT_SHARE / PI).abs() < 1e-6, "{pdf}");
    }

    /// The density a rectangle's or a constant sky's sample reports is the one `pdf_li`
    /// gives for its direction.
    #[test]
    fn sample_and_density_agree() {
        let rect = Emitter::Light(Light::Rect {
            corner: Vec3::new(-1.0, -1.0, 1.0),
            edge_u: Vec3::Y * 2.0,
            edge_v: Vec3::X * 2.0,
            radiance: Rgb::ONE,
        });
        let sky = Emitter::Environment(Environment {
            radiance: Rgb::splat(0.5),
            map: None,
        });
        let (p, n) = (
            Vec3::new(0.3, -0.2, 0.0),
            Vec3::new(0.2, 0.3, 0.9).normalize(),
        );
        let mut rng = Pcg::new(8);
        for emitter in [rect, sky] {
            for _ in 0..100 {
                let s = emitter.sample_li(p, n, [rng.unit(), rng.unit()]).unwrap();
                let pdf = emitter.pdf_li(p, n, s.wi);
                assert!((pdf - s.pdf).abs() < 1e-3 * s.pdf, "{pdf} vs {}", s.pdf);
            }
        }
    }

    /// A constant sky's directions: the density integrates to 1 over the sphere, and the
    /// samples follow it (a histogram of `n·wi` in 20 bands against the density's mass
    /// there), [`FRONT_SHARE`] of them on the side of `n`.
    #[test]
    fn a_constant_sky_is_drawn_by_the_cosine_on_both_sides() {
        let n = Vec3::new(-0.4, 0.1, 0.8).normalize();
        // The density depends on `c = n·wi` alone, and dω = 2π dc.
        let bands = 20;
        let mass = |a: f32, b: f32| {
            let steps = 200;
            (0..steps)
                .map(|i| {
                    let c = a + (b - a) * (i as f32 + 0.5) / steps as f32;
                    // Any direction at that cosine to `n`.
                    let t = n.any_orthonormal_vector();
                    two_cosines_pdf(n, c * n + (1.0 - c * c).max(0.0).sqrt() * t)
                })
                .sum::<f32>()
                * (b - a)
                / steps as f32
                * 2.0
                * PI
        };
        assert!((mass(-1.0, 1.0) - 1.0).abs() < 1e-3, "{}", mass(-1.0, 1.0));
        let mut rng = Pcg::new(31);
        let samples = 200_000;
        let mut got = vec![0f32; bands];
        for _ in 0..samples {
            let wi = sample_two_cosines(n, [rng.unit(), rng.unit()]);
            assert!((wi.length() - 1.0).abs() < 1e-4);
            let c = n.dot(wi);
            got[(((c + 1.0) * 0.5 * bands as f32) as usize).min(bands - 1)] += 1.0 / samples as f32;
        }
        for (k, got) in got.iter().enumerate() {
            let a = -1.0 + 2.0 * k as f32 / bands as f32;
            let expected = mass(a, a + 2.0 / bands as f32);
            assert!(
                (got - expected).abs() < 0.003,
                "band {k}: {got} vs {expected}"
            );
        }
        let front: f32 = got[bands / 2..].iter().sum();
        assert!((front - FRONT_SHARE).abs() < 0.005, "{front}");
    }
}
