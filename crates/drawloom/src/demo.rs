//! The demo scene: a draped cloth with folds, both faces in view, under light that shows the
//! weave, with any draft on it.

use std::sync::Arc;

use anyhow::Result;
use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_render::{Camera, Light, Material, Mesh, Object, Scene};
use drawloom_weave::{Weave, WeaveOptions};
use drawloom_wif::Draft;
use glam::{Affine3A, Vec2, Vec3};

/// The demo scene for `draft`, and its camera at image aspect `aspect`.
pub fn scene(draft: &Draft, params: ClothParams, aspect: f32) -> Result<(Scene, Camera)> {
    let weave = Weave::from_draft(draft, &WeaveOptions::default());
    let cloth = ClothMaterial::new(&weave, params)?;
    let width_m = 0.6f32;
    // A third of real scale: the drape is 0.6 m wide, and its threads three times as thick
    // as the draft's sett, so the pattern reads across the image.
    let mm_per_uv = width_m * 1000.0 / 3.0;
    let drape = Mesh::drape_curled(width_m, 0.55, 2.5, 0.06, 0.22, 160)
        .validated()?
        .transformed(Affine3A::from_translation(Vec3::new(0.0, 0.3, 0.0)));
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
            mm_per_uv: Vec2::splat(mm_per_uv),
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
