//! The BVH: build time for the benchmark drape (49,928 triangles, as `../shared/bench`'s
//! `make_scenes.py` makes it), and closest-hit and every-hit queries per second.
//!
//! `cargo bench -p drawloom-render --bench bvh`. Baseline in the same run: one pass over the
//! triangles computing their boxes (what any build must at least do). Rays in bundles of a
//! pixel's eight (`Bvh::intersect_bundle`, `Bvh::for_each_hit_bundle`) are timed against the
//! same rays one by one.

#[path = "../../../tests/support/common.rs"]
mod common;

use std::hint::black_box;

use drawloom_render::Mesh;
use drawloom_render::bvh::{BUNDLE, Bvh, Tri};
use glam::{Vec3, Vec3A};

fn main() {
    let mesh = Mesh::drape_curled(2.0, 2.0, 5.5, 0.25, 0.0, 158);
    let tris: Vec<Tri> = mesh
        .triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let [a, b, c] = t.map(|v| Vec3A::from(mesh.positions[v as usize]));
            Tri {
                a,
                e1: b - a,
                e2: c - a,
                object: 0,
                index: i as u32,
            }
        })
        .collect();
    println!("{} triangles", tris.len());
    let rounds = 21;
    let mut times: Vec<f64> = (0..rounds)
        .map(|_| {
            let t = std::time::Instant::now();
            black_box(Bvh::new(black_box(tris.clone())));
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let baseline = common::best_of(rounds, || {
        let mut lo = Vec3A::splat(f32::INFINITY);
        for t in black_box(&tris) {
            lo = lo.min(t.a).min(t.a + t.e1).min(t.a + t.e2);
        }
        black_box(lo);
    });
    println!(
        "build: best {:.1} ms, median {:.1} ms ({:.0}× one pass over the triangles, {:.3} ms)",
        times[0] * 1e3,
        times[rounds / 2] * 1e3,
        times[rounds / 2] / baseline,
        baseline * 1e3
    );

    let bvh = Bvh::new(tris.clone());
    println!(
        "memory: {:.1} MB, {:.0} bytes a triangle",
        bvh.bytes() as f64 / 1e6,
        bvh.bytes() as f64 / tris.len() as f64
    );
    let mut rng = drawloom_cloth::testing::Pcg::new(9);
    let mut r = move || rng.unit();
    // Rays from a camera in front, towards random points of the cloth's extent.
    let rays: Vec<(Vec3, Vec3)> = (0..200_000)
        .map(|_| {
            let o = Vec3::new(0.0, -1.0, 3.0);
            let target = Vec3::new(r() * 2.0 - 1.0, r() * 2.0 - 2.0, r() * 0.5 - 0.25);
            (o, (target - o).normalize())
        })
        .collect();
    let closest = common::best_of(5, || {
        let mut hits = 0usize;
        for &(o, d) in &rays {
            hits += usize::from(bvh.intersect(o, d, f32::INFINITY).is_some());
        }
        black_box(hits);
    });
    let every = common::best_of(5, || {
        let mut hits = 0usize;
        for &(o, d) in &rays {
            bvh.for_each_hit(o, d, f32::INFINITY, &mut |_| {
                hits += 1;
                true
            });
        }
        black_box(hits);
    });
    println!(
        "closest hit: {:.2} M rays/s ({:.0} ns a ray); every hit: {:.2} M rays/s ({:.0} ns)",
        rays.len() as f64 / closest / 1e6,
        closest / rays.len() as f64 * 1e9,
        rays.len() as f64 / every / 1e6,
        every / rays.len() as f64 * 1e9
    );

    // A pixel's rays: eight within one pixel of the bench's images (720 pixels across 42°),
    // from the camera; and shadow rays from eight points 3 mm apart to one lamp.
    let pixel = (42.0f32 / 720.0).to_radians();
    let bundles: Vec<[Vec3; BUNDLE]> = rays
        .chunks(BUNDLE)
        .map(|c| {
            let d = c[0].1;
            std::array::from_fn(|_| {
                (d + Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5) * pixel).normalize()
            })
        })
        .collect();
    let o = rays[0].0;
    let alone = common::best_of(5, || {
        let mut hits = 0usize;
        for b in &bundles {
            for &d in b {
                hits += usize::from(bvh.intersect(o, d, f32::INFINITY).is_some());
            }
        }
        black_box(hits);
    });
    let together = common::best_of(5, || {
        let mut hits = 0usize;
        for b in &bundles {
            let found = bvh.intersect_bundle(o, b, f32::INFINITY);
            hits += found.iter().filter(|h| h.is_some()).count();
        }
        black_box(hits);
    });
    let lamp = Vec3::new(1.5, 1.0, 3.0);
    let segments: Vec<[(Vec3, Vec3, f32); BUNDLE]> = bundles
        .iter()
        .map(|b| {
            let p = o + b[0] * 2.5;
            std::array::from_fn(|_| {
                let from = p + Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5) * 0.003;
                let to = lamp - from;
                (from, to.normalize(), to.length())
            })
        })
        .collect();
    let shadow_alone = common::best_of(5, || {
        let mut hits = 0usize;
        for b in &segments {
            for &(o, d, t) in b {
                bvh.for_each_hit(o, d, t, &mut |_| {
                    hits += 1;
                    true
                });
            }
        }
        black_box(hits);
    });
    let shadow_together = common::best_of(5, || {
        let mut hits = 0usize;
        for b in &segments {
            bvh.for_each_hit_bundle(b, &mut |_, _| {
                hits += 1;
                true
            });
        }
        black_box(hits);
    });
    let n = (bundles.len() * BUNDLE) as f64;
    println!(
        "a pixel's camera rays: {:.0} ns a ray alone, {:.0} ns in bundles ({:.2}×); shadow rays \
         to a lamp: {:.0} ns alone, {:.0} ns in bundles ({:.2}×)",
        alone / n * 1e9,
        together / n * 1e9,
        alone / together,
        shadow_alone / n * 1e9,
        shadow_together / n * 1e9,
        shadow_alone / shadow_together
    );
}
