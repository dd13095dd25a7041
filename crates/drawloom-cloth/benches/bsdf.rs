//! The cloth BSDF's speed: building it at a hit, `eval` and `sample`, distant and close-up.
//!
//! `cargo bench -p drawloom-cloth --bench bsdf`. The baseline, measured in the same run, is a
//! Lambertian `eval` through the same enum. As in a renderer, where a BSDF is built at a hit and
//! used there at once, `eval` and `sample` cycle over 16 BSDFs (hot in cache) and 1024
//! direction pairs; building cycles over 1024 points.

use std::hint::black_box;
use std::time::Instant;

use drawloom_cloth::testing::Pcg;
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
    let twill: Vec<Vec<bool>> = ["##..", ".##.", "..##", "#..#"]
        .iter()
        .map(|r| r.chars().map(|c| c == '#').collect())
        .collect();
    let weave = Weave::from_drawdown(&twill, Rgb8([200, 40, 50]), Rgb8([40, 60, 200]), 0.5, 0.85);
    let t = Instant::now();
    let m = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
    let build_ms = t.elapsed().as_secs_f64() * 1e3;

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
    println!("material build (tables):   {build_ms:8.1} ms");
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
