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

use std::f32::consts::PI;
use std::sync::Arc;

use drawloom_cloth::{Rgb, luminance};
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
    /// Draw a direction towards the emitter from `p`, by `u`; `None` where it cannot light
    /// `p` (behind a rectangle, outside a spot's cone).
    pub fn sample_li(&self, p: Vec3, u: [f32; 2]) -> Option<LightSample> {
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
                None => LightSample {
                    wi: sample_sphere(u),
                    dist: f32::INFINITY,
                    li: env.radiance,
                    pdf: 1.0 / (4.0 * PI),
                    delta: false,
                },
            },
            Emitter::Light(Light::Point {
                position,
                intensity,
            }) => {
                let v = position - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                LightSample {
                    wi: v / dist,
                    dist,
                    li: intensity / d2,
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
                let q = corner + edge_u * u[0] + edge_v * u[1];
                let v = q - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                let wi = v / dist;
                let n = edge_u.cross(edge_v);
                let area = n.length();
                let cos_l = (-wi).dot(n / area);
                if cos_l <= 0.0 {
                    return None;
                }
                LightSample {
                    wi,
                    dist,
                    li: radiance,
                    pdf: d2 / (area * cos_l),
                    delta: false,
                }
            }
        };
        (s.li.max_element() > 0.0 && s.pdf > 0.0 && s.pdf.is_finite()).then_some(s)
    }

    /// The solid-angle density with which [`Emitter::sample_li`] draws `wi` from `p`, where a
    /// ray from `p` along `wi` reaches the emitter; 0 for delta lights.
    pub fn pdf_li(&self, p: Vec3, wi: Vec3) -> f32 {
        match self {
            Emitter::Environment(env) => match &env.map {
                Some(map) => map.pdf(wi),
                None => 1.0 / (4.0 * PI),
            },
            Emitter::Light(Light::Rect { .. }) => self.le(p, wi).map_or(0.0, |(_, _, pdf)| pdf),
            Emitter::Light(_) => 0.0,
        }
    }

    /// What a ray from `o` along `d` sees of the emitter, where it meets it: the distance, the
    /// radiance and [`Emitter::pdf_li`] there. Delta lights are never seen.
    pub fn le(&self, o: Vec3, d: Vec3) -> Option<(f32, Rgb, f32)> {
        match *self {
            Emitter::Environment(ref env) => Some((f32::INFINITY, env.le(d), self.pdf_li(o, d))),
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
                if t <= 1e-5 || !t.is_finite() {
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
                Some((t, radiance, t * t / (area * (-denom))))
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
        let powers: Vec<f32> = emitters.iter().map(|e| e.power(radius)).collect();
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
    pub fn sample(&self, p: Vec3, u_choice: f32, u: [f32; 2]) -> Option<LightSample> {
        let (k, pmf) = self.choice.as_ref()?.sample(u_choice);
        let s = self.emitters[k].sample_li(p, u)?;
        Some(LightSample {
            pdf: s.pdf * pmf,
            ..s
        })
    }

    /// The nearest rectangle a ray from `o` along `d` meets: its distance, radiance, and the
    /// density with which [`LightSet::sample`] would have drawn that direction.
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<(f32, Rgb, f32)> {
        let mut best: Option<(f32, Rgb, f32)> = None;
        for &k in &self.areas {
            if let Some((t, le, pdf)) = self.emitters[k].le(o, d) {
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, le, pdf * self.pmf(k)));
                }
            }
        }
        best
    }

    /// What a ray that leaves the scene along `d` from `o` sees of the environment, and the
    /// density with which [`LightSet::sample`] would have drawn `d`.
    pub fn environment(&self, o: Vec3, d: Vec3) -> Option<(Rgb, f32)> {
        let k = self.environment?;
        let (_, le, pdf) = self.emitters[k].le(o, d)?;
        Some((le, pdf * self.pmf(k)))
    }
}
