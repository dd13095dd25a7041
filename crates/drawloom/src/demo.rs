//! The demo scene: a draped cloth with folds, both faces in view, under light that shows the
//! weave, with any draft on it.

use std::sync::Arc;

use anyhow::Result;
use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_render::{Camera, Light, Material, Mesh, Object, Scene};
use drawloom_weave::{Weave, WeaveOptions};
use drawloom_wif::Draft;
use glam::{Affine3A, Vec2, Vec3};

/// The demo scene for `draft` woven at `sett`, and its camera at image aspect `aspect`.
pub fn scene(
    draft: &Draft,
    sett: &WeaveOptions,
    params: ClothParams,
    aspect: f32,
) -> Result<(Scene, Camera)> {
    let weave = Weave::from_draft(draft, sett);
    let cloth = ClothMaterial::new(&weave, params)?;
    let width_m = 0.6f32;
    let drape = Mesh::drape_curled(width_m, 0.55, 2.5, 0.06, 0.22, 160)
        .validated()?
        .transformed(Affine3A::from_translation(Vec3::new(0.0, 0.3, 0.0)));
    // At true scale: the millimetres of cloth a unit of UV spans, round the folds.
    let mm_per_uv = surface_per_uv(&drape) * 1000.0;
    let floor = Mesh::plane(4.0, 4.0).validated()?.transformed(
        Affine3A::from_translation(Vec3::new(0.0, -0.3, 0.0))
            * Affine3A::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    );
    // From the side: the folds turn their faces to and from the camera and the light.
    let camera = Camera::look_at(
        Vec3::new(0.5, -0.02, 0.48),
        Vec3::new(-0.03, 0.03, 0.0),
        Vec3::Y,
        44.0,
        aspect,
    );
    let materials = vec![
        Material::Cloth {
            cloth: Arc::new(cloth),
            mm_per_uv,
        },
        Material::Diffuse(Diffuse::opaque(Rgb::new(0.35, 0.33, 0.3))),
    ];
    let lights = vec![
        // A key light raking across the folds, and a window behind the cloth to light it
        // through.
        Light::Directional {
            direction: Vec3::new(0.75, 0.45, 0.5),
            irradiance: Rgb::new(3.4, 3.2, 3.0),
        },
        Light::Rect {
            corner: Vec3::new(-0.5, -0.2, -0.8),
            edge_u: Vec3::new(1.0, 0.0, 0.0),
            edge_v: Vec3::new(0.0, 0.9, 0.0),
            radiance: Rgb::new(1.4, 1.5, 1.7),
        },
    ];
    let scene = Scene::new(
        vec![
            Object {
                mesh: drape,
                material: 0,
            },
            Object {
                mesh: floor,
                material: 1,
            },
        ],
        materials,
        lights,
        Rgb::new(0.07, 0.08, 0.1),
    );
    Ok((scene, camera))
}

/// The length of surface (mesh units) a unit of `u` and of `v` spans, averaged over the mesh's
/// triangles by their UV area: what makes a cloth on it true to scale.
fn surface_per_uv(mesh: &Mesh) -> Vec2 {
    let (mut sum, mut area) = (Vec2::ZERO, 0.0f32);
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| v as usize);
        let (e1, e2) = (
            mesh.positions[b] - mesh.positions[a],
            mesh.positions[c] - mesh.positions[a],
        );
        let (d1, d2) = (mesh.uvs[b] - mesh.uvs[a], mesh.uvs[c] - mesh.uvs[a]);
        let Some((dpdu, dpdv)) = drawloom_render::mesh::uv_derivatives(e1, e2, d1, d2) else {
            continue;
        };
        let det = d1.perp_dot(d2);
        let w = 0.5 * det.abs();
        sum += Vec2::new(dpdu.length(), dpdv.length()) * w;
        area += w;
    }
    if area > 0.0 { sum / area } else { Vec2::ONE }
}
