//! The sampler and the light choice, through whole renders: any spp count covers the pixel,
//! passes add up to one render, the thread count changes nothing, and a lamp under a dim sky
//! gets its samples.

use drawloom_cloth::testing::{TWILL, drawdown};
use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_render::{
    Accumulator, Camera, Film, Light, Material, Mesh, Object, PathTracer, Scene, Settings,
};
use drawloom_weave::Weave;
use drawloom_wif::Rgb8;
use glam::{Vec2, Vec3};

/// A plain weave of black and white threads seen point-sampled (no level of detail), a few
/// cells to a pixel: every pixel's value depends on where in it the samples fall.
fn checker_scene() -> (Scene, Camera) {
    let plain: Vec<Vec<bool>> = ["#.", ".#"]
        .iter()
        .map(|r| r.chars().map(|c| c == '#').collect())
        .collect();
    let weave = Weave::from_drawdown(&plain, Rgb8([250, 250, 250]), Rgb8([5, 5, 5]), 0.5, 0.9);
    let cloth = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 1.0, 1.0);
    let scene = Scene::new(
        vec![Object {
            mesh: Mesh::plane(1.0, 1.0).validated().unwrap(),
            material: 0,
        }],
        vec![Material::Cloth {
            cloth: std::sync::Arc::new(cloth),
            mm_per_uv: Vec2::splat(1000.0),
        }],
        vec![Light::Directional {
            direction: Vec3::new(0.2, 0.1, 1.0),
            irradiance: Rgb::splat(3.0),
        }],
        Rgb::splat(0.2),
    );
    (scene, camera)
}

fn settings(spp: usize, seed: u64) -> Settings {
    Settings {
        width: 12,
        height: 12,
        spp,
        max_depth: 2,
        seed,
        filter: drawloom_render::Filter::Box,
        lod: false,
    }
}

/// A 2 × 2 plane of `material` under a point lamp at `lamp` of `intensity` and a sky of
/// radiance `sky`.
fn lamp_and_sky(material: Material, lamp: Vec3, intensity: f32, sky: f32) -> Scene {
    Scene::new(
        vec![Object {
            mesh: Mesh::plane(2.0, 2.0).validated().unwrap(),
            material: 0,
        }],
        vec![material],
        vec![Light::Point {
            position: lamp,
            intensity: Rgb::splat(intensity),
        }],
        Rgb::splat(sky),
    )
}

/// What [`lamp_and_sky`] scenes render at: 24 × 24, depth 3, level of detail on.
fn lamp_and_sky_settings(spp: usize, seed: u64) -> Settings {
    Settings {
        width: 24,
        height: 24,
        spp,
        max_depth: 3,
        seed,
        filter: drawloom_render::Filter::Box,
        lod: true,
    }
}

/// Per-pixel RMSE and mean signed error of `a` against `b`, over every channel.
fn errors(a: &Film, b: &Film) -> (f64, f64) {
    let (mut se, mut e, mut n) = (0f64, 0f64, 0f64);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for k in 0..3 {
            let d = f64::from(p[k] - q[k]);
            se += d * d;
            e += d;
            n += 1.0;
        }
    }
    ((se / n).sqrt(), e / n)
}

/// 128 samples (not a square) cover each pixel as evenly as 144 (a square): over sixteen
/// seeds neither is biased against an 8192-sample reference, and the error falls with the count as
/// it should. (With samples on the nearest square grid, 128 left the last rows of every pixel
/// unsampled.) One seed's scrambling moves every count's error alike, so the seeds are
/// averaged.
#[test]
fn any_sample_count_covers_the_whole_pixel() {
    let (scene, camera) = checker_scene();
    let render = |spp, seed| PathTracer::new(&scene, camera, settings(spp, seed)).render();
    // Two references of other seeds, averaged: their own error is part of what is measured.
    let (r1, r2) = (render(4096, 1), render(4096, 100));
    let reference = Film {
        pixels: r1
            .pixels
            .iter()
            .zip(&r2.pixels)
            .map(|(a, b)| (*a + *b) * 0.5)
            .collect(),
        ..r1
    };
    let scale = reference.pixels.iter().map(|p| f64::from(p.x)).sum::<f64>()
        / reference.pixels.len() as f64;
    let averaged = |spp| {
        let seeds: Vec<u64> = (2..18).collect();
        let e: Vec<(f64, f64)> = seeds
            .iter()
            .map(|&s| errors(&render(spp, s), &reference))
            .collect();
        let n = seeds.len() as f64;
        (
            e.iter().map(|v| v.0).sum::<f64>() / n,
            e.iter().map(|v| v.1).sum::<f64>() / n,
        )
    };
    let (rmse_128, bias_128) = averaged(128);
    let (rmse_144, bias_144) = averaged(144);
    assert!(
        bias_128.abs() < 0.006 * scale,
        "bias at 128: {bias_128} of {scale}"
    );
    assert!(
        bias_144.abs() < 0.006 * scale,
        "bias at 144: {bias_144} of {scale}"
    );
    // At 128 the error may be larger than at 144 by the counts' ratio, and little more.
    let expected = (144.0f64 / 128.0).sqrt();
    assert!(
        rmse_128 < 1.2 * expected * rmse_144,
        "RMSE {rmse_128} at 128 against {rmse_144} at 144"
    );
}

/// Passes of samples add up to one render of them all.
#[test]
fn passes_add_up_to_one_render() {
    let (scene, camera) = checker_scene();
    let tracer = PathTracer::new(&scene, camera, settings(12, 5));
    let whole = tracer.render();
    let mut acc = Accumulator::new(12, 12);
    for count in [1, 3, 8] {
        tracer.add_samples(&mut acc, count, &|| {});
    }
    assert_eq!(acc.samples, 12);
    for (p, q) in acc.film().pixels.iter().zip(&whole.pixels) {
        assert!(
            (*p - *q).abs().max_element() <= 1e-5 * q.max_element().max(1.0),
            "{p} vs {q}"
        );
    }
    assert!(acc.relative_noise() > 0.0);
}

/// An accumulator that gathers no guides holds the same image, bit for bit, and the same
/// noise; one that gathers them has its AOVs.
#[test]
fn an_unguided_render_is_the_guided_one() {
    let (scene, camera) = checker_scene();
    let tracer = PathTracer::new(&scene, camera, settings(12, 5));
    let (mut guided, mut unguided) = (Accumulator::new(12, 12), Accumulator::unguided(12, 12));
    for acc in [&mut guided, &mut unguided] {
        tracer.add_samples(acc, 8, &|| {});
    }
    assert!(guided.is_guided() && !unguided.is_guided());
    let bits = |acc: &Accumulator| -> Vec<u32> {
        acc.film()
            .pixels
            .iter()
            .flat_map(|p| p.to_array().map(f32::to_bits))
            .collect()
    };
    assert_eq!(bits(&guided), bits(&unguided));
    assert_eq!(guided.variance(), unguided.variance());
    let aovs = guided.aovs();
    assert!(aovs.albedo.iter().any(|a| a.max_element() > 0.0));
    let asked = std::panic::catch_unwind(|| unguided.aovs());
    assert!(
        asked.is_err(),
        "an unguided accumulator has no AOVs to give"
    );
}

/// Samples added to some pixels only are those pixels' next samples: after a top-up, each
/// pixel is what a render of its own count gives; the top-up doubles the noisiest pixels
/// (by the variance of the mean per sample held), within the budget and the cap.
#[test]
fn a_top_up_gives_each_pixel_its_next_samples() {
    let (scene, camera) = checker_scene();
    let tracer = PathTracer::new(&scene, camera, settings(8, 3));
    let mut acc = Accumulator::new(12, 12);
    tracer.add_samples(&mut acc, 8, &|| {});
    // Half of what doubling every pixel would take.
    let budget = 12 * 12 * 8 / 2;
    let extra = acc.top_up(budget, 1 << 20);
    assert!(extra.iter().all(|&e| e == 0 || e == 8), "{extra:?}");
    let chosen = extra.iter().filter(|&&e| e > 0).count();
    assert_eq!(
        chosen,
        12 * 12 / 2,
        "the budget spent, to the last pixel it holds"
    );
    let var = acc.variance();
    let least_chosen = (0..144)
        .filter(|&k| extra[k] > 0)
        .map(|k| var[k])
        .fold(f32::MAX, f32::min);
    let most_left = (0..144)
        .filter(|&k| extra[k] == 0)
        .map(|k| var[k])
        .fold(0.0, f32::max);
    assert!(least_chosen >= most_left, "{least_chosen} < {most_left}");
    // The cap holds a pixel at its count.
    assert!(acc.top_up(budget, 8).iter().all(|&e| e == 0));
    tracer.add_samples_to(&mut acc, &extra, &|| {});
    assert_eq!(acc.samples, 8);
    assert!((acc.mean_samples() - 12.0).abs() < 1e-9);
    let eight = tracer.render();
    let sixteen = PathTracer::new(&scene, camera, settings(16, 3)).render();
    for (k, p) in acc.film().pixels.iter().enumerate() {
        let want = if extra[k] > 0 {
            sixteen.pixels[k]
        } else {
            eight.pixels[k]
        };
        assert!(
            (*p - want).abs().max_element() <= 1e-5 * want.max_element().max(1.0),
            "pixel {k}: {p} vs {want}"
        );
        assert_eq!(acc.pixel_samples()[k], 8 + extra[k]);
    }
}

/// The error variance from the two blocks of each pixel's samples is near the squared error
/// the mean really has against a long render, nearer than the samples' spread, which
/// counts the Sobol points as independent: a 2/2 twill close up, tilted, under a lamp and a
/// sky (the bench close-up in small).
#[test]
fn the_error_variance_is_the_error_the_mean_has() {
    let twill = drawdown(&TWILL);
    let weave = Weave::from_drawdown(
        &twill,
        Rgb8([200, 190, 170]),
        Rgb8([30, 40, 110]),
        0.5,
        0.85,
    );
    let cloth = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
    let camera = Camera::look_at(Vec3::new(0.0, -0.6, 0.5), Vec3::ZERO, Vec3::Z, 30.0, 1.0);
    let scene = lamp_and_sky(
        Material::Cloth {
            cloth: std::sync::Arc::new(cloth),
            mm_per_uv: Vec2::splat(120.0),
        },
        Vec3::new(0.5, -0.8, 1.2),
        3.0,
        0.25,
    );
    let tracer = |spp, seed| PathTracer::new(&scene, camera, lamp_and_sky_settings(spp, seed));
    let reference = tracer(2048, 11).render();
    let (mut true_mse, mut blocks, mut spread) = (0.0f64, 0.0f64, 0.0f64);
    for seed in 1..=4 {
        let mut acc = Accumulator::new(24, 24);
        // As a time-limited render adds them: 8, then 8 more.
        let t = tracer(16, seed);
        t.add_samples(&mut acc, 8, &|| {});
        t.add_samples(&mut acc, 8, &|| {});
        true_mse += acc
            .film()
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(a, b)| f64::from(drawloom_cloth::luminance(*a - *b)).powi(2))
            .sum::<f64>();
        blocks += acc
            .error_variance()
            .iter()
            .map(|&v| f64::from(v))
            .sum::<f64>();
        spread += acc.variance().iter().map(|&v| f64::from(v)).sum::<f64>();
    }
    let (rb, rs) = (blocks / true_mse, spread / true_mse);
    // Measured: blocks 1.56×, spread 2.13×.
    assert!((0.4..3.0).contains(&rb), "blocks {rb}× the squared error");
    assert!(rb.ln().abs() < rs.ln().abs(), "blocks {rb}×, spread {rs}×");
}

/// One seed, the same image on one thread and on four.
#[test]
fn the_thread_count_changes_nothing() {
    let (scene, camera) = checker_scene();
    let tracer = PathTracer::new(&scene, camera, settings(6, 9));
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| tracer.render())
    };
    assert_eq!(on(1), on(4));
}

/// A lamp and a dim sky (radiance 0.02): the lamp, with nearly all the power, gets nearly all
/// the samples, so 16 spp leave little noise. Chosen uniformly, half the samples went to the
/// sky, and the noise was 23.5 % of the mean.
#[test]
fn a_lamp_under_a_dim_sky_gets_the_samples() {
    let camera = Camera::look_at(Vec3::new(0.0, -0.4, 0.8), Vec3::ZERO, Vec3::Z, 30.0, 1.0);
    let scene = lamp_and_sky(
        Material::Diffuse(Diffuse::opaque(Rgb::splat(0.6))),
        Vec3::new(0.3, -0.2, 1.0),
        2.0,
        0.02,
    );
    let render =
        |spp, seed| PathTracer::new(&scene, camera, lamp_and_sky_settings(spp, seed)).render();
    let reference = render(1024, 1);
    let (rmse, _) = errors(&render(16, 2), &reference);
    let mean = reference.pixels.iter().map(|p| f64::from(p.x)).sum::<f64>()
        / reference.pixels.len() as f64;
    assert!(
        rmse / mean <= 0.05,
        "noise {:.1} % of the mean",
        100.0 * rmse / mean
    );
}
