//! A scene: a camera, lights, objects with materials, and a background; and the geometry of a
//! hit (position, normals, UV, tangents, and the footprint from ray differentials).

use std::sync::Arc;

use drawloom_cloth::{Bsdf, ClothMaterial, Diffuse, Footprint, Rgb, Side};
use glam::{Vec2, Vec3, Vec3A};

use crate::bvh::{Bvh, Tri, TriHit};
use crate::mesh::Mesh;

/// A pinhole camera.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Eye position.
    pub position: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half: f32,
    aspect: f32,
}

impl Camera {
    /// A camera at `position` looking at `target`, with vertical field of view `fov_deg` and
    /// image aspect `width / height`.
    pub fn look_at(position: Vec3, target: Vec3, up: Vec3, fov_deg: f32, aspect: f32) -> Camera {
        let forward = (target - position).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(up).normalize_or(Vec3::X);
        let up = right.cross(forward);
        Camera {
            position,
            forward,
            right,
            up,
            tan_half: (0.5 * fov_deg.to_radians()).tan(),
            aspect,
        }
    }

    /// The same lens at `position`, looking at `target`.
    pub fn moved(&self, position: Vec3, target: Vec3, up: Vec3) -> Camera {
        let fov_deg = 2.0 * self.tan_half.atan().to_degrees();
        Camera::look_at(position, target, up, fov_deg, self.aspect)
    }

    /// The camera mirrored through the plane through the origin with normal `n`: what sees
    /// the other side of a surface in that plane, with the image kept unmirrored.
    pub fn mirrored(&self, n: Vec3) -> Camera {
        let n = n.normalize_or(Vec3::Z);
        let reflect = |v: Vec3| v - 2.0 * n.dot(v) * n;
        let forward = reflect(self.forward);
        let up = reflect(self.up);
        Camera {
            position: reflect(self.position),
            forward,
            right: forward.cross(up).normalize_or(Vec3::X),
            up,
            ..*self
        }
    }

    /// The same camera with vertical field of view `fov_deg`.
    pub fn with_fov(self, fov_deg: f32) -> Camera {
        Camera {
            tan_half: (0.5 * fov_deg.to_radians()).tan(),
            ..self
        }
    }

    /// The same camera for an image of aspect `width / height`.
    pub fn with_aspect(self, aspect: f32) -> Camera {
        Camera { aspect, ..self }
    }

    /// The direction through film point `(sx, sy)`, each in `[−1, 1]` (`sy` up).
    pub fn direction(&self, sx: f32, sy: f32) -> Vec3 {
        self.film_vector(sx, sy).normalize()
    }

    /// The unnormalised direction through film point `(sx, sy)`: the point on the film one
    /// unit in front of the eye, from the eye.
    #[inline]
    pub(crate) fn film_vector(&self, sx: f32, sy: f32) -> Vec3 {
        self.forward
            + self.right * (sx * self.tan_half * self.aspect)
            + self.up * (sy * self.tan_half)
    }

    /// How far [`Camera::film_vector`] moves for a step of `(dsx, dsy)` on the film.
    #[inline]
    pub(crate) fn film_step(&self, dsx: f32, dsy: f32) -> Vec3 {
        self.right * (dsx * self.tan_half * self.aspect) + self.up * (dsy * self.tan_half)
    }
}

/// What a surface is made of.
#[derive(Clone, Debug)]
pub enum Material {
    /// Lambertian, optionally translucent.
    Diffuse(Diffuse),
    /// Woven cloth: the weave lies on the UVs at `mm_per_uv` millimetres per UV unit (`u`
    /// across the ends, `v` along the warp).
    Cloth {
        /// The cloth model.
        cloth: Arc<ClothMaterial>,
        /// Millimetres of fabric per UV unit, `(u, v)`.
        mm_per_uv: Vec2,
    },
}

/// A light.
#[derive(Clone, Copy, Debug)]
pub enum Light {
    /// A point light of radiant intensity `intensity` (W/sr).
    Point {
        /// Position.
        position: Vec3,
        /// Intensity.
        intensity: Rgb,
    },
    /// A spot light: a point light within a cone, falling off smoothly between the inner and
    /// outer angles.
    Spot {
        /// Position.
        position: Vec3,
        /// Direction the spot points to.
        direction: Vec3,
        /// Intensity on the axis.
        intensity: Rgb,
        /// Cosine of the inner angle (full intensity).
        cos_inner: f32,
        /// Cosine of the outer angle (none).
        cos_outer: f32,
    },
    /// A distant light: `irradiance` on a surface facing it, arriving from `direction`.
    Directional {
        /// Direction towards the light.
        direction: Vec3,
        /// Irradiance, W/m².
        irradiance: Rgb,
    },
    /// A one-sided rectangular area light: `corner + s·edge_u + t·edge_v`, emitting `radiance`
    /// towards `edge_u × edge_v`.
    Rect {
        /// A corner.
        corner: Vec3,
        /// First edge.
        edge_u: Vec3,
        /// Second edge.
        edge_v: Vec3,
        /// Emitted radiance.
        radiance: Rgb,
    },
}

impl Light {
    /// The light mirrored through the plane through the origin with normal `n` (as
    /// [`Camera::mirrored`] mirrors a camera); a rectangle keeps facing what it faced.
    pub fn mirrored(self, n: Vec3) -> Light {
        let n = n.normalize_or(Vec3::Z);
        let reflect = |v: Vec3| v - 2.0 * n.dot(v) * n;
        match self {
            Light::Point {
                position,
                intensity,
            } => Light::Point {
                position: reflect(position),
                intensity,
            },
            Light::Spot {
                position,
                direction,
                intensity,
                cos_inner,
                cos_outer,
            } => Light::Spot {
                position: reflect(position),
                direction: reflect(direction),
                intensity,
                cos_inner,
                cos_outer,
            },
            Light::Directional {
                direction,
                irradiance,
            } => Light::Directional {
                direction: reflect(direction),
                irradiance,
            },
            // A mirror turns the winding; swapping the edges turns it back.
            Light::Rect {
                corner,
                edge_u,
                edge_v,
                radiance,
            } => Light::Rect {
                corner: reflect(corner),
                edge_u: reflect(edge_v),
                edge_v: reflect(edge_u),
                radiance,
            },
        }
    }
}

/// An object: a mesh and the index of its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// The mesh.
    pub mesh: Mesh,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A scene ready to render: what is there, not how it is seen (the camera and the settings
/// are the [`crate::PathTracer`]'s, so that moving a camera never copies meshes or the BVH).
#[derive(Clone, Debug)]
pub struct Scene {
    /// Objects.
    pub objects: Vec<Object>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Constant radiance arriving from everywhere no object is (with a map, its scale).
    pub environment: Rgb,
    /// An environment map, scaled by `environment`.
    pub environment_map: Option<Arc<crate::envmap::EnvMap>>,
    bvh: Bvh,
    /// Per object, per triangle: what a hit on it shares with every other hit on it.
    faces: Vec<Vec<Face>>,
    /// The radius of a sphere about the origin that holds every object.
    bounding_radius: f32,
    /// Seconds spent building the BVH.
    pub bvh_seconds: f64,
}

/// What every hit on one triangle shares, worked out once when the scene is built: the
/// normal and the UV derivatives cost a square root and two divisions per hit otherwise, a
/// tenth of a close-up sample's geometry, and the UV gradients, which turn a camera ray's
/// footprint into UV with four dot products where solving for it took two divisions and a
/// dozen products more (48 bytes a triangle, beside the BVH's 120).
#[derive(Clone, Copy, Debug)]
struct Face {
    ng: Vec3,
    dpdv: Vec3,
    uv_gradient: [Vec3; 2],
}

impl Face {
    fn new(mesh: &Mesh, tri: [u32; 3]) -> Face {
        let [i0, i1, i2] = tri.map(|v| v as usize);
        let (p0, p1, p2) = (mesh.positions[i0], mesh.positions[i1], mesh.positions[i2]);
        let ng = (p1 - p0).cross(p2 - p0).normalize_or(Vec3::Z);
        // A mesh without UVs (under a material that needs none) has them all zero.
        let uv = |i: usize| mesh.uvs.get(i).copied().unwrap_or(Vec2::ZERO);
        let (t0, t1, t2) = (uv(i0), uv(i1), uv(i2));
        // ∂p/∂u, ∂p/∂v from the UV edges.
        let (dpdu, dpdv) = crate::mesh::uv_derivatives(p1 - p0, p2 - p0, t1 - t0, t2 - t0)
            .unwrap_or_else(|| {
                let t = ng.any_orthonormal_vector();
                (t, ng.cross(t))
            });
        Face {
            ng,
            dpdv,
            uv_gradient: uv_gradient(dpdu, dpdv),
        }
    }
}

/// `∇u` and `∇v` on the plane that `dpdu` and `dpdv` span: the dual basis, whose dot products
/// with a step `dp` are the least-squares `(du, dv)` of `dp = du ∂p/∂u + dv ∂p/∂v`. Zero
/// where the two are parallel (a degenerate parametrisation: no UV step can be told).
fn uv_gradient(dpdu: Vec3, dpdv: Vec3) -> [Vec3; 2] {
    let (aa, ab, bb) = (dpdu.dot(dpdu), dpdu.dot(dpdv), dpdv.dot(dpdv));
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-20 || !det.is_finite() {
        return [Vec3::ZERO; 2];
    }
    [(dpdu * bb - dpdv * ab) / det, (dpdv * aa - dpdu * ab) / det]
}

/// The geometry of a hit.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Distance.
    pub t: f32,
    /// Position.
    pub p: Vec3,
    /// Geometric normal (of the triangle, as wound).
    pub ng: Vec3,
    /// Interpolated shading normal.
    pub ns: Vec3,
    /// UV.
    pub uv: Vec2,
    /// `∂p/∂v`.
    pub dpdv: Vec3,
    /// `∇u` and `∇v` on the surface: a step `dp` on it moves UV by their dot products with
    /// it.
    pub uv_gradient: [Vec3; 2],
    /// The object.
    pub object: usize,
}

impl Hit {
    /// The side a viewer looking along `d` sees: the front where the geometric normal faces
    /// the viewer (cloth is two-sided).
    #[inline]
    pub fn side_facing(&self, d: Vec3) -> Side {
        if self.ng.dot(d) < 0.0 {
            Side::Front
        } else {
            Side::Back
        }
    }
}

impl Scene {
    /// Assemble a scene and build its BVH.
    pub fn new(
        objects: Vec<Object>,
        materials: Vec<Material>,
        lights: Vec<Light>,
        environment: Rgb,
    ) -> Scene {
        // The browser's wasm32 has no clock in std (its `Instant::now` panics).
        #[cfg(not(target_family = "wasm"))]
        let start = std::time::Instant::now();
        let mut tris = Vec::new();
        for (k, o) in objects.iter().enumerate() {
            for (i, t) in o.mesh.triangles.iter().enumerate() {
                let [a, b, c] = t.map(|v| Vec3A::from(o.mesh.positions[v as usize]));
                tris.push(Tri {
                    a,
                    e1: b - a,
                    e2: c - a,
                    object: k as u32,
                    index: i as u32,
                });
            }
        }
        let bvh = Bvh::new(tris);
        let faces = objects
            .iter()
            .map(|o| {
                o.mesh
                    .triangles
                    .iter()
                    .map(|&t| Face::new(&o.mesh, t))
                    .collect()
            })
            .collect();
        let bounding_radius = objects
            .iter()
            .flat_map(|o| o.mesh.positions.iter())
            .map(|p| p.length())
            .fold(0.0f32, f32::max);
        Scene {
            bounding_radius,
            objects,
            materials,
            lights,
            environment,
            environment_map: None,
            bvh,
            faces,
            #[cfg(not(target_family = "wasm"))]
            bvh_seconds: start.elapsed().as_secs_f64(),
            #[cfg(target_family = "wasm")]
            bvh_seconds: 0.0,
        }
    }

    /// Light from the environment along `d`.
    #[inline]
    pub fn environment_radiance(&self, d: Vec3) -> Rgb {
        match &self.environment_map {
            Some(map) => map.eval(d) * self.environment,
            None => self.environment,
        }
    }

    /// The radius of a sphere about the origin that holds every object.
    pub fn bounding_radius(&self) -> f32 {
        self.bounding_radius
    }

    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.bvh.len()
    }

    /// The closest surface along the ray.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        let h = self.bvh.intersect(o, d, t_max)?;
        Some(self.hit_geometry(&h))
    }

    /// The closest triangle along each of up to [`crate::bvh::BUNDLE`] rays from `o`, traced
    /// together ([`crate::bvh::Bvh::intersect_bundle`]); [`Scene::hit_geometry`] makes each
    /// what [`Scene::intersect`] finds.
    pub fn intersect_bundle(
        &self,
        o: Vec3,
        dirs: &[Vec3],
        t_max: f32,
    ) -> [Option<TriHit>; crate::bvh::BUNDLE] {
        self.bvh.intersect_bundle(o, dirs, t_max)
    }

    /// Every surface along the ray before `t_max`, in no particular order, until `visit`
    /// returns false.
    pub fn for_each_hit(&self, o: Vec3, d: Vec3, t_max: f32, visit: &mut dyn FnMut(&Hit) -> bool) {
        self.bvh
            .for_each_hit(o, d, t_max, &mut |h| visit(&self.hit_geometry(h)));
    }

    /// [`Scene::for_each_hit`] for up to [`crate::bvh::BUNDLE`] segments `(o, d, t_max)`
    /// traced together ([`crate::bvh::Bvh::for_each_hit_bundle`]): `visit(k, hit)` is given
    /// segment `k`'s surfaces, in no particular order, until it returns false for `k`.
    pub fn for_each_hit_bundle(
        &self,
        segments: &[(Vec3, Vec3, f32)],
        visit: &mut dyn FnMut(usize, &Hit) -> bool,
    ) {
        self.bvh
            .for_each_hit_bundle(segments, &mut |k, h| visit(k, &self.hit_geometry(h)));
    }

    /// The geometry of a triangle hit.
    pub fn hit_geometry(&self, h: &TriHit) -> Hit {
        let (object, index) = (h.object as usize, h.index as usize);
        let mesh = &self.objects[object].mesh;
        let [i0, i1, i2] = mesh.triangles[index].map(|v| v as usize);
        let Face {
            ng,
            dpdv,
            uv_gradient,
        } = self.faces[object][index];
        let (b0, b1, b2) = (1.0 - h.b1 - h.b2, h.b1, h.b2);
        let p = b0 * mesh.positions[i0] + b1 * mesh.positions[i1] + b2 * mesh.positions[i2];
        let ns = (b0 * mesh.normals[i0] + b1 * mesh.normals[i1] + b2 * mesh.normals[i2])
            .normalize_or(ng);
        // A mesh without UVs (under a material that needs none) has them all zero.
        let uv = |i: usize| mesh.uvs.get(i).copied().unwrap_or(Vec2::ZERO);
        let uv = b0 * uv(i0) + b1 * uv(i1) + b2 * uv(i2);
        Hit {
            t: h.t,
            p,
            ng,
            ns,
            uv,
            dpdv,
            uv_gradient,
            object,
        }
    }
}

/// The shading frame and the BSDF at a hit seen along `d`, for a footprint of radius
/// `footprint_uv` in UV units (from ray differentials).
pub struct Shading<'a> {
    /// The BSDF.
    pub bsdf: Bsdf<'a>,
    /// Frame rows: `t_warp`, `t_weft`, `n` (world space), for the side facing the viewer.
    pub frame: [Vec3; 3],
    /// The side's geometric normal (facing the viewer).
    pub ng: Vec3,
}

impl Shading<'_> {
    /// World → local.
    #[inline]
    pub fn to_local(&self, w: Vec3) -> Vec3 {
        Vec3::new(
            self.frame[0].dot(w),
            self.frame[1].dot(w),
            self.frame[2].dot(w),
        )
    }

    /// Local → world.
    #[inline]
    pub fn to_world(&self, w: Vec3) -> Vec3 {
        frame_to_world(&self.frame, w)
    }
}

/// Local → world in the shading frame `frame` (rows `t_warp`, `t_weft`, `n`), for a vertex
/// that keeps its frame but not its [`Shading`].
#[inline]
pub(crate) fn frame_to_world(frame: &[Vec3; 3], w: Vec3) -> Vec3 {
    frame[0] * w.x + frame[1] * w.y + frame[2] * w.z
}

impl Scene {
    /// How much light passes straight through the surface at `hit` along `d`: the cloth's
    /// gaps, nothing for an opaque material. Cheaper than [`Scene::shade`]: no BSDF is built.
    pub fn pass_through(&self, hit: &Hit, d: Vec3, footprint_uv: Vec2) -> Rgb {
        let Material::Cloth { cloth, mm_per_uv } =
            &self.materials[self.objects[hit.object].material]
        else {
            return Rgb::ZERO;
        };
        let (side, frame) = self.frame(hit, d);
        let wo = Vec3::new(frame[0].dot(-d), frame[1].dot(-d), frame[2].dot(-d));
        let (x, y) = (hit.uv.x * mm_per_uv.x, hit.uv.y * mm_per_uv.y);
        let fp = Footprint {
            a: [footprint_uv.x * mm_per_uv.x, 0.0],
            b: [0.0, footprint_uv.y * mm_per_uv.y],
        };
        cloth.pass_through(side, x, y, fp, wo)
    }

    /// The side facing a viewer along `d`, and its frame (`t_warp`, `t_weft`, `n`).
    #[inline(always)]
    fn frame(&self, hit: &Hit, d: Vec3) -> (Side, [Vec3; 3]) {
        let side = hit.side_facing(d);
        let ng = if side == Side::Front { hit.ng } else { -hit.ng };
        let mut n = if hit.ns.dot(ng) < 0.0 {
            -hit.ns
        } else {
            hit.ns
        };
        if n.dot(-d) <= 0.0 {
            // A shading normal turned from the viewer: fall back to the geometric one.
            n = ng;
        }
        // The fallback only where it is needed: `normalize_or` takes it worked out.
        let t_warp = (hit.dpdv - n * n.dot(hit.dpdv))
            .try_normalize()
            .unwrap_or_else(|| n.any_orthonormal_vector());
        (side, [t_warp, t_warp.cross(n), n])
    }

    /// The shading at `hit` for a viewer along `d` (the ray's direction).
    pub fn shade(&self, hit: &Hit, d: Vec3, footprint_uv: Vec2) -> Shading<'_> {
        self.shade_as(hit, d, footprint_uv, false)
    }

    /// [`Scene::shade`] for a [`drawloom_cloth::VertexBatch`] to answer: a cloth's BSDF from
    /// [`ClothMaterial::bsdf_for_batch`], whose close-up points the batch shapes together.
    pub fn shade_for_batch(&self, hit: &Hit, d: Vec3, footprint_uv: Vec2) -> Shading<'_> {
        self.shade_as(hit, d, footprint_uv, true)
    }

    #[inline(always)]
    fn shade_as(&self, hit: &Hit, d: Vec3, footprint_uv: Vec2, batch: bool) -> Shading<'_> {
        // The side facing the viewer: the front where the geometric normal faces it.
        let (side, frame) = self.frame(hit, d);
        let ng = if side == Side::Front { hit.ng } else { -hit.ng };
        // Each arm builds the `Shading` round its BSDF in place: a BSDF built first and moved
        // in was a 76-instruction copy a hit.
        match &self.materials[self.objects[hit.object].material] {
            Material::Diffuse(d) => Shading {
                bsdf: Bsdf::Diffuse(*d),
                frame,
                ng,
            },
            Material::Cloth { cloth, mm_per_uv } => {
                let (x, y) = (hit.uv.x * mm_per_uv.x, hit.uv.y * mm_per_uv.y);
                let fp = Footprint {
                    a: [footprint_uv.x * mm_per_uv.x, 0.0],
                    b: [0.0, footprint_uv.y * mm_per_uv.y],
                };
                Shading {
                    bsdf: if batch {
                        cloth.bsdf_for_batch(side, x, y, fp)
                    } else {
                        cloth.bsdf(side, x, y, fp)
                    },
                    frame,
                    ng,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mirrored_rectangle_light_faces_the_mirrored_way() {
        let rect = Light::Rect {
            corner: Vec3::new(-1.0, -1.0, -0.5),
            edge_u: Vec3::X * 2.0,
            edge_v: Vec3::Y * 2.0,
            radiance: Rgb::ONE,
        };
        let Light::Rect {
            corner,
            edge_u,
            edge_v,
            ..
        } = rect.mirrored(Vec3::Z)
        else {
            unreachable!()
        };
        assert_eq!(corner, Vec3::new(-1.0, -1.0, 0.5));
        // It faced +z from below; mirrored above, it faces −z.
        assert!(edge_u.cross(edge_v).z < 0.0);
        let Light::Directional { direction, .. } = (Light::Directional {
            direction: Vec3::new(0.3, 0.4, 0.8),
            irradiance: Rgb::ONE,
        })
        .mirrored(Vec3::Z) else {
            unreachable!()
        };
        assert_eq!(direction, Vec3::new(0.3, 0.4, -0.8));
    }
}
