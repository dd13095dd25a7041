//! The cloth BSDF's speed: building it at a hit, `eval` and `sample`, distant and close-up.
//!
//! `cargo bench -p drawloom-cloth --bench bsdf`. The baseline, measured in the same run, is a
//! Lambertian `eval` through the same enum. As in a renderer, where a BSDF is built at a hit and
//! used there at once, `eval` and `sample` cycle over 16 BSDFs (hot in cache) and 1024
//! direction pairs; building cycles over 1024 points. Building a material is timed cold (a
//! yarn the process has not built, both yarns alike and warp unlike weft) and shared (a new
//! draft of a yarn already built).

use std::hint::black_box;
use std::time::Instant;

use drawloom_cloth::testing::{Pcg, TWILL, drawdown};
use drawloom_cloth::{Bsdf, ClothMaterial, ClothParams, Diffuse, Footprint, Rgb, Side};
use drawloom_weave::Weave;
use drawloom_wif::Rgb8;
use glam::Vec3;

fn per_call(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for k in 0..n {
            f(k);
        }
        best = best.min(t.elapsed().as_secs_f64() / n as f64 * 1e9);
    }
    best
}

fn main() {
    let twill = drawdown(&TWILL);
    let weave = Weave::from_drawdown(&twill, Rgb8([200, 40, 50]), Rgb8([40, 60, 200]), 0.5, 0.85);
    let t = Instant::now();
    let m = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
    let first_ms = t.elapsed().as_secs_f64() * 1e3;
    // A cold build, with nothing shared: a yarn the process has not seen (its specular and
    // fibre spread moved a little each time, the stray fibres reseeded and the phase function
    // nudged, so that no table can be reused), the best of several.
    let mut yarn = 0u32;
    let mut cold_build = |weave: &Weave| {
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            yarn += 1;
            let mut params = ClothParams::default();
            for y in [&mut params.warp, &mut params.weft] {
                y.specular += 1e-4 * yarn as f32;
                y.fibre_sigma += 1e-4 * yarn as f32;
            }
            params.seed = yarn;
            params.hg_g1 += 1e-5 * yarn as f32;
            let t = Instant::now();
            black_box(ClothMaterial::new(weave, params).unwrap());
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
        }
        best
    };
    let cold_ms = cold_build(&weave);
    // Warp and weft of different yarns: each builds its own classes.
    let mut uneven = weave.clone();
    for t in &mut uneven.weft {
        t.spacing_mm *= 1.25;
        t.thickness_mm *= 0.8;
    }
    let uneven_ms = cold_build(&uneven);
    // Another draft of a yarn already built: only the maps are new.
    let other = Weave::from_drawdown(
        &[vec![true, false], vec![false, true]],
        Rgb8([90, 90, 90]),
        Rgb8([200, 200, 200]),
        0.5,
        0.85,
    );
    let shared_us = per_call(200, |_| {
        black_box(ClothMaterial::new(&other, ClothParams::default()).unwrap());
    }) / 1e3;

    let n = 200_000;
    let mut rng = Pcg::new(3);
    let mut dir = || {
        let (a, b) = (rng.unit(), rng.unit());
        let z = a.max(0.02);
        let r = (1.0 - z * z).sqrt();
        let phi = b * std::f32::consts::TAU;
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let pairs: Vec<(Vec3, Vec3)> = (0..1024).map(|_| (dir(), dir())).collect();
    let points: Vec<(f32, f32)> = (0..1024)
        .map(|k| {
            (
                (k as f32 * 0.618).fract() * 2.0,
                (k as f32 * 0.377).fract() * 2.0,
            )
        })
        .collect();
    let us: Vec<[f32; 3]> = (0..1024)
        .map(|_| [rng.unit(), rng.unit(), rng.unit()])
        .collect();

    let diffuse = Bsdf::Diffuse(Diffuse::opaque(Rgb::splat(0.5)));
    let base = per_call(n, |k| {
        let (wo, wi) = pairs[k & 1023];
        black_box(diffuse.eval(wo, wi));
    });
    let distant: Vec<Bsdf<'_>> = points
        .iter()
        .map(|&(x, y)| m.bsdf(Side::Front, x, y, Footprint::round(5.0)))
        .collect();
    let close: Vec<Bsdf<'_>> = points
        .iter()
        .map(|&(x, y)| m.bsdf(Side::Front, x, y, Footprint::round(0.01)))
        .collect();
    let build_far = per_call(n, |k| {
        let (x, y) = points[k & 1023];
        black_box(m.bsdf(Side::Front, x, y, Footprint::round(5.0)));
    });
    let build_near = per_call(n, |k| {
        let (x, y) = points[k & 1023];
        black_box(m.bsdf(Side::Front, x, y, Footprint::round(0.01)));
    });
    let eval_far = per_call(n, |k| {
        let (wo, wi) = pairs[k & 1023];
        black_box(distant[k & 15].eval(wo, wi));
    });
    let eval_near = per_call(n, |k| {
        let (wo, wi) = pairs[k & 1023];
        black_box(close[(k * 7) & 15].eval(wo, wi));
    });
    let sample_far = per_call(n, |k| {
        let (wo, _) = pairs[k & 1023];
        let u = us[(k * 3) & 1023];
        black_box(distant[k & 15].sample(wo, u[0], [u[1], u[2]]));
    });
    let sample_near = per_call(n, |k| {
        let (wo, _) = pairs[k & 1023];
        let u = us[(k * 3) & 1023];
        black_box(close[(k * 7) & 15].sample(wo, u[0], [u[1], u[2]]));
    });
    println!("material build, first in the process: {first_ms:8.1} ms");
    println!("material build, cold (new yarn):       {cold_ms:8.1} ms");
    println!("material build, cold, warp ≠ weft:     {uneven_ms:8.1} ms");
    println!("material build, new draft, same yarn:  {shared_us:8.1} µs");
    println!("baseline Lambert eval:     {base:8.1} ns");
    println!(
        "distant: build {build_far:6.1} ns   eval {eval_far:6.1} ns ({:.1}×)   sample {sample_far:6.1} ns",
        eval_far / base
    );
    println!(
        "close-up: build {build_near:5.1} ns   eval {eval_near:6.1} ns ({:.1}×)   sample {sample_near:6.1} ns",
        eval_near / base
    );
}
