//! Scenes with known answers, checked within their statistical error; determinism; no NaN.

use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_render::{Camera, Light, Material, Mesh, Object, PathTracer, Scene, Settings};
use drawloom_weave::Weave;
use drawloom_wif::Rgb8;
use glam::{Vec2, Vec3};

/// A scene and the camera that sees it.
struct View {
    scene: Scene,
    camera: Camera,
}

impl View {
    fn render(&self, settings: &Settings) -> drawloom_render::Film {
        PathTracer::new(&self.scene, self.camera, *settings).render()
    }
}

fn view(
    camera: Camera,
    objects: Vec<Object>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    env: Rgb,
) -> View {
    View {
        scene: Scene::new(objects, materials, lights, env),
        camera,
    }
}

fn diffuse(r: f32) -> Material {
    Material::Diffuse(Diffuse::opaque(Rgb::splat(r)))
}

/// A camera 1 m above a 100 m plane, looking straight down, 0.5° field of view.
fn plane_scene(material: Material, lights: Vec<Light>, env: Rgb) -> View {
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 0.5, 1.0);
    let plane = Mesh::plane(100.0, 100.0).validated().unwrap();
    view(
        camera,
        vec![Object {
            mesh: plane,
            material: 0,
        }],
        vec![material],
        lights,
        env,
    )
}

/// A dark plain weave whose threads cover half their slots each way: a quarter of it open.
fn open_plain_cloth() -> ClothMaterial {
    let plain: Vec<Vec<bool>> = ["#.", ".#"]
        .iter()
        .map(|r| r.chars().map(|c| c == '#').collect())
        .collect();
    let weave = Weave::from_drawdown(&plain, Rgb8([20, 20, 20]), Rgb8([20, 20, 20]), 0.5, 0.5);
    ClothMaterial::new(&weave, ClothParams::default()).unwrap()
}

fn mean(film: &drawloom_render::Film) -> Rgb {
    film.pixels.iter().copied().sum::<Rgb>() / film.pixels.len() as f32
}

#[test]
fn diffuse_plane_under_a_uniform_sky_reflects_albedo_times_sky() {
    // L = ρ · L_sky for an unoccluded Lambertian plane.
    for rho in [0.3f32, 1.0] {
        let scene = plane_scene(diffuse(rho), vec![], Rgb::splat(2.0));
        let film = scene.render(&Settings {
            width: 16,
            height: 16,
            spp: 64,
            max_depth: 2,
            seed: 1,
            filter: drawloom_render::Filter::Box,
            lod: true,
        });
        let m = mean(&film);
        assert!((m.x - 2.0 * rho).abs() < 0.02 * 2.0 * rho, "ρ={rho}: {m}");
    }
}

#[test]
fn diffuse_plane_under_a_point_light_has_the_known_irradiance() {
    // A light of intensity I at height h: E = I / h² below it, L = ρ E / π.
    let (i, h, rho) = (10.0f32, 2.0f32, 0.8f32);
    let light = Light::Point {
        position: Vec3::new(0.0, 0.0, h),
        intensity: Rgb::splat(i),
    };
    let scene = plane_scene(diffuse(rho), vec![light], Rgb::ZERO);
    // A very narrow view of the point below the light: E varies by under 0.01 % over it.
    let film = scene.render(&Settings {
        width: 4,
        height: 4,
        spp: 4,
        max_depth: 2,
        seed: 2,
        filter: drawloom_render::Filter::Box,
        lod: true,
    });
    let expected = rho * i / (h * h) / std::f32::consts::PI;
    let m = mean(&film);
    assert!(
        (m.x - expected).abs() < 1e-3 * expected,
        "{m} vs {expected}"
    );
}

#[test]
fn an_area_light_seen_through_mis_matches_its_radiance_integral() {
    // A 2 m × 2 m light 1 m above the plane's centre, facing down: the irradiance at the
    // centre has a closed form (a rectangle's view factor).
    let (a, b, c) = (1.0f32, 1.0f32, 1.0f32); // half-widths and height
    let light = Light::Rect {
        corner: Vec3::new(-a, -b, c),
        edge_u: Vec3::new(0.0, 2.0 * b, 0.0),
        edge_v: Vec3::new(2.0 * a, 0.0, 0.0),
        radiance: Rgb::splat(1.0),
    };
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 0.5), Vec3::ZERO, Vec3::Y, 0.5, 1.0);
    let plane = Mesh::plane(100.0, 100.0).validated().unwrap();
    let scene = view(
        camera,
        vec![Object {
            mesh: plane,
            material: 0,
        }],
        vec![diffuse(1.0)],
        vec![light],
        Rgb::ZERO,
    );
    let film = scene.render(&Settings {
        width: 8,
        height: 8,
        spp: 256,
        max_depth: 2,
        seed: 3,
        filter: drawloom_render::Filter::Box,
        lod: true,
    });
    // E = 4 L [ x/√(1+x²) atan(y/√(1+x²)) + y/√(1+y²) atan(x/√(1+y²)) ] / 2 with x = a/c, y = b/c,
    // for the four quadrants of a rectangle centred above the point.
    let (x, y) = (a / c, b / c);
    let quadrant = 0.5
        * (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
            + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan());
    let e = 4.0 * quadrant; // times L = 1
    let expected = e / std::f32::consts::PI;
    let m = mean(&film);
    assert!(
        (m.x - expected).abs() < 0.02 * expected,
        "{m} vs {expected}"
    );
}

fn cloth_scene() -> View {
    let twill: Vec<Vec<bool>> = ["##..", ".##.", "..##", "#..#"]
        .iter()
        .map(|r| r.chars().map(|c| c == '#').collect())
        .collect();
    let weave = Weave::from_drawdown(&twill, Rgb8([200, 40, 40]), Rgb8([240, 230, 200]), 0.5, 0.7);
    let cloth = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
    let camera = Camera::look_at(Vec3::new(0.3, -1.2, 1.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0);
    let drape = Mesh::drape(1.5, 1.2, 3.0, 0.15, 24).validated().unwrap();
    view(
        camera,
        vec![Object {
            mesh: drape,
            material: 0,
        }],
        vec![Material::Cloth {
            cloth: std::sync::Arc::new(cloth),
            mm_per_uv: Vec2::new(60.0, 60.0),
        }],
        vec![
            Light::Directional {
                direction: Vec3::new(0.3, -0.6, 0.7),
                irradiance: Rgb::splat(2.0),
            },
            Light::Point {
                position: Vec3::new(0.0, 1.0, 0.5),
                intensity: Rgb::splat(1.0),
            },
        ],
        Rgb::splat(0.3),
    )
}

#[test]
fn the_same_seed_gives_the_same_image_bit_for_bit_and_no_pixel_is_nan() {
    let scene = cloth_scene();
    let s = Settings {
        width: 24,
        height: 24,
        spp: 4,
        max_depth: 3,
        seed: 7,
        filter: drawloom_render::Filter::Box,
        lod: true,
    };
    let a = scene.render(&s);
    let b = scene.render(&s);
    assert_eq!(a, b);
    assert!(
        a.pixels
            .iter()
            .all(|p| p.is_finite() && p.min_element() >= 0.0)
    );
    let c = scene.render(&Settings {
        seed: 8,
        filter: drawloom_render::Filter::Box,
        lod: true,
        ..s
    });
    assert_ne!(a, c);
    // Some light reaches the camera, front and back of the drape both.
    assert!(mean(&a).max_element() > 0.01);
}

#[test]
fn light_passes_through_the_gaps_of_an_open_cloth() {
    // A sheet of open cloth between the camera and a bright sky: the sky shows through.
    let cloth = open_plain_cloth();
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 20.0, 1.0);
    let sheet = Mesh::plane(10.0, 10.0).validated().unwrap();
    let scene = view(
        camera,
        vec![Object {
            mesh: sheet,
            material: 0,
        }],
        vec![Material::Cloth {
            cloth: std::sync::Arc::new(cloth),
            mm_per_uv: Vec2::new(10_000.0, 10_000.0),
        }],
        vec![],
        Rgb::splat(1.0),
    );
    let film = scene.render(&Settings {
        width: 16,
        height: 16,
        spp: 64,
        max_depth: 3,
        seed: 4,
        filter: drawloom_render::Filter::Box,
        lod: true,
    });
    // Gaps are a quarter of the cloth (cover 0.5 each way), seen straight on; dark threads
    // add a little. The sky behind shows through at about that fraction.
    let m = mean(&film).x;
    assert!(m > 0.2 && m < 0.45, "{m}");
}

#[test]
fn a_uniform_environment_map_lights_like_a_constant_sky() {
    // The map's importance sampling and MIS must give the same answer as the constant sky.
    let mut scene = plane_scene(
        diffuse(0.5),
        vec![Light::Point {
            position: Vec3::new(3.0, 0.0, 3.0),
            intensity: Rgb::splat(0.0),
        }],
        Rgb::ONE,
    );
    let (w, h) = (16, 8);
    let map = drawloom_render::EnvMap::new(w, h, vec![Rgb::splat(2.0); w * h]).unwrap();
    scene.scene.environment_map = Some(std::sync::Arc::new(map));
    let film = scene.render(&Settings {
        width: 16,
        height: 16,
        spp: 1024,
        max_depth: 2,
        seed: 5,
        filter: drawloom_render::Filter::Box,
        lod: true,
    });
    let m = mean(&film);
    assert!((m.x - 1.0).abs() < 0.03, "{m}");
}

#[test]
fn the_gaussian_filter_keeps_a_uniform_image_uniform() {
    let scene = plane_scene(diffuse(0.5), vec![], Rgb::splat(2.0));
    let s = Settings {
        width: 8,
        height: 8,
        spp: 64,
        max_depth: 2,
        seed: 6,
        filter: drawloom_render::Filter::Gaussian { sigma: 0.6 },
        lod: true,
    };
    let a = scene.render(&s);
    assert_eq!(a, scene.render(&s));
    let m = mean(&a);
    assert!((m.x - 1.0).abs() < 0.02, "{m}");
}

#[test]
fn shadows_through_two_layers_of_open_cloth_are_the_product_of_their_gaps() {
    // A point light above two open sheets (a quarter open each, seen straight on) above a
    // white plane: the plane gets I/h² × ¼ × ¼ through the gaps.
    let cloth = std::sync::Arc::new(open_plain_cloth());
    // The camera looks up at the plane from below, through nothing.
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, -1.0), Vec3::ZERO, Vec3::Y, 0.5, 1.0);
    let sheet = |z: f32| {
        Mesh::plane(50.0, 50.0)
            .validated()
            .unwrap()
            .transformed(glam::Affine3A::from_translation(Vec3::new(0.0, 0.0, z)))
    };
    // The plane faces down, to the camera; light reaches its back through the sheets.
    let floor = Mesh::plane(100.0, 100.0)
        .validated()
        .unwrap()
        .transformed(glam::Affine3A::from_rotation_x(std::f32::consts::PI));
    let translucent = Material::Diffuse(Diffuse {
        reflectance: Rgb::ZERO,
        transmittance: Rgb::splat(1.0),
        opacity: 1.0,
    });
    let scene = view(
        camera,
        vec![
            Object {
                mesh: floor,
                material: 0,
            },
            Object {
                mesh: sheet(0.5),
                material: 1,
            },
            Object {
                mesh: sheet(1.0),
                material: 1,
            },
        ],
        vec![
            translucent,
            Material::Cloth {
                cloth,
                mm_per_uv: Vec2::new(10_000.0, 10_000.0),
            },
        ],
        vec![Light::Point {
            position: Vec3::new(0.0, 0.0, 2.0),
            intensity: Rgb::splat(4.0),
        }],
        Rgb::ZERO,
    );
    let film = scene.render(&Settings {
        width: 4,
        height: 4,
        spp: 16,
        max_depth: 2,
        seed: 9,
        filter: drawloom_render::Filter::Box,
        lod: true,
    });
    // Transmitted radiance: (1/π) × E × ¼ × ¼, E = I / h².
    let expected = 4.0 / 4.0 / std::f32::consts::PI / 16.0;
    let m = mean(&film).x;
    assert!((m - expected).abs() < 0.03 * expected, "{m} vs {expected}");
}

#[test]
fn a_uniformly_transparent_plane_lets_the_sky_through_at_one_minus_its_opacity() {
    // A black surface of opacity α before a uniform sky of radiance L: (1 − α) L comes
    // straight through; the rest scatters (and reflects nothing, being black).
    for opacity in [0.0f32, 0.3, 0.8] {
        let m = Material::Diffuse(Diffuse {
            reflectance: Rgb::ZERO,
            transmittance: Rgb::ZERO,
            opacity,
        });
        let scene = plane_scene(m, vec![], Rgb::splat(2.0));
        let film = scene.render(&Settings {
            width: 16,
            height: 16,
            spp: 64,
            max_depth: 3,
            seed: 4,
            ..Settings::default()
        });
        // Stochastic pass-through: 16384 Bernoulli trials, so a few per cent at most.
        let expected = (1.0 - opacity) * 2.0;
        let m = mean(&film).x;
        assert!(
            (m - expected).abs() < 0.03 * 2.0,
            "α={opacity}: {m} vs {expected}"
        );
    }
}
