//! Weave maps: build (maps plus the whole pyramid) for a 1000 × 1000 draft, the point query,
//! and filtered lookups.
//!
//! `cargo bench -p drawloom-weave --bench maps`. Baselines measured in the same run: for the
//! build, writing the same number of bytes (level 0, both sides) into a fresh buffer; for the
//! lookups, one random read from a flat 1000 × 1000 array.

#[path = "../../../tests/support/common.rs"]
mod common;

use std::hint::black_box;

use drawloom_weave::{Side, Weave, WeaveMaps, WeaveOptions};
use drawloom_wif::{Draft, Units};

/// A deterministic 32-bit generator for the bench's inputs.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
    fn unit(&mut self) -> f32 {
        self.next() as f32 / (1u64 << 31) as f32
    }
}

fn draft(ends: usize, picks: usize) -> Draft {
    let mut rng = Lcg(7);
    let shafts = 16u32;
    let mut d = Draft::new(ends, picks, shafts);
    d.threading = (0..ends).map(|_| vec![rng.next() % shafts + 1]).collect();
    d.liftplan = Some(
        (0..picks)
            .map(|_| {
                (1..=shafts)
                    .filter(|_| rng.next() % 2 == 0)
                    .collect::<Vec<_>>()
            })
            .collect(),
    );
    d.warp.units = Some(Units::Centimeters);
    d.weft.units = Some(Units::Centimeters);
    d.warp.spacing = Some(0.05);
    d.weft.spacing = Some(0.05);
    d.warp.thickness = Some(0.04);
    d.weft.thickness = Some(0.045);
    d
}

fn main() {
    let d = draft(1000, 1000);
    let weave = Weave::from_draft(&d, &WeaveOptions::default());
    let build = common::best_of(7, || {
        black_box(WeaveMaps::new(&weave));
    });
    let bytes = 2 * 1000 * 1000 * std::mem::size_of::<drawloom_weave::Texel>();
    let fill = common::best_of(7, || {
        let v = vec![1u8; bytes];
        black_box(&v);
    });
    let maps = WeaveMaps::new(&weave);
    let (w, h) = (maps.width_mm(), maps.height_mm());
    let mut rng = Lcg(11);
    let n = 2_000_000;
    let points: Vec<(f32, f32, f32)> = (0..n)
        .map(|_| (rng.unit() * w, rng.unit() * h, rng.unit() * 2.0))
        .collect();
    let per = |t: f64| t / n as f64 * 1e9;

    let query = common::best_of(5, || {
        for &(x, y, _) in &points {
            black_box(maps.query(Side::Front, x, y));
        }
    });
    let lookup = common::best_of(5, || {
        for &(x, y, r) in &points {
            black_box(maps.lookup(Side::Front, x, y, r));
        }
    });
    let aniso = common::best_of(5, || {
        for &(x, y, r) in &points {
            black_box(maps.lookup_aniso(Side::Front, x, y, [r, 0.3 * r], [-0.1 * r, 0.25 * r]));
        }
    });
    // As a renderer reads them: a raster of points over a 64 mm square of cloth, seen at an
    // angle (footprints a few cells wide), row after row.
    let side = (n as f64).sqrt() as usize;
    let raster: Vec<(f32, f32, f32)> = (0..side * side)
        .map(|k| {
            let (px, py) = (
                (k % side) as f32 / side as f32,
                (k / side) as f32 / side as f32,
            );
            (
                13.0 + 64.0 * px + 10.0 * py,
                7.0 + 64.0 * py,
                0.05 + 0.6 * py,
            )
        })
        .collect();
    let query_raster = common::best_of(5, || {
        for &(x, y, _) in &raster {
            black_box(maps.query(Side::Front, x, y));
        }
    });
    let lookup_raster = common::best_of(5, || {
        for &(x, y, r) in &raster {
            black_box(maps.lookup(Side::Front, x, y, r));
        }
    });
    let aniso_raster = common::best_of(5, || {
        for &(x, y, r) in &raster {
            black_box(maps.lookup_aniso(Side::Front, x, y, [r, 0.0], [0.0, 0.3 * r]));
        }
    });
    let flat: Vec<f32> = (0..1000 * 1000).map(|k| k as f32).collect();
    let baseline = common::best_of(5, || {
        for &(x, y, _) in &points {
            let i = ((x / w * 1000.0) as usize).min(999);
            let j = ((y / h * 1000.0) as usize).min(999);
            black_box(flat[j * 1000 + i]);
        }
    });
    println!(
        "maps + pyramid, 1000 × 1000:  {:8.2} ms   (writing the same bytes: {:.2} ms, {:.1}×)",
        build * 1e3,
        fill * 1e3,
        build / fill
    );
    println!(
        "point query:                  {:8.1} ns   ({:.1}× one random array read)",
        per(query),
        query / baseline
    );
    println!(
        "filtered lookup (trilinear):  {:8.1} ns   ({:.1}×)",
        per(lookup),
        lookup / baseline
    );
    println!(
        "anisotropic lookup:           {:8.1} ns   ({:.1}×)",
        per(aniso),
        aniso / baseline
    );
    println!("baseline random array read:   {:8.1} ns", per(baseline));
    let per_r = |t: f64| t / raster.len() as f64 * 1e9;
    println!("raster order (as a renderer reads):");
    println!(
        "  point query:                {:8.1} ns",
        per_r(query_raster)
    );
    println!(
        "  filtered lookup:            {:8.1} ns",
        per_r(lookup_raster)
    );
    println!(
        "  anisotropic lookup:         {:8.1} ns",
        per_r(aniso_raster)
    );
}
