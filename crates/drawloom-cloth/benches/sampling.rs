//! How well the cloth BSDF's sampling follows its value: for the bench's twill, close up and
//! from afar, at a few view angles, the relative spread of `f |cos| / pdf` at a point
//! (averaged over 64 points; 0 would be perfect importance sampling), the same for
//! directions drawn uniformly over the sphere (what a sampler that knew nothing would give),
//! the share of samples that give no direction, and each lobe's share of the draws and of
//! the light.
//!
//! `cargo bench -p drawloom-cloth --bench sampling`

use std::collections::BTreeMap;

use drawloom_cloth::testing::{Pcg, TWILL, drawdown};
use drawloom_cloth::{ClothMaterial, ClothParams, Footprint, Side, luminance};
use drawloom_weave::Weave;
use drawloom_wif::Rgb8;
use glam::Vec3;

fn main() {
    let twill = drawdown(&TWILL);
    let weave = Weave::from_drawdown(&twill, Rgb8([200, 40, 50]), Rgb8([40, 60, 200]), 0.5, 0.85);
    let m = ClothMaterial::new(&weave, ClothParams::default()).expect("the bench's twill");
    let (points, draws) = (64, 4000);
    println!(
        "model     view  spread  uniform  no direction  lobes (share of draws / of the light)"
    );
    for (model, footprint_mm) in [("close-up", 0.01f32), ("distant", 3.0)] {
        for theta in [10.0f32, 35.0, 70.0] {
            let t = theta.to_radians();
            let wo = Vec3::new(t.sin(), 0.3 * t.sin(), t.cos()).normalize();
            let mut rng = Pcg::new(3);
            let (mut spread, mut uniform, mut none, mut total) = (0.0f64, 0.0f64, 0usize, 0.0);
            let mut lobes = BTreeMap::<String, (f64, f64)>::new();
            for _ in 0..points {
                let (x, y) = (rng.unit() * 2.0, rng.unit() * 2.0);
                let bsdf = m.bsdf(Side::Front, x, y, Footprint::round(footprint_mm));
                let (mut s1, mut s2, mut u1, mut u2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
                for _ in 0..draws {
                    let v = match bsdf.sample(wo, rng.unit(), [rng.unit(), rng.unit()]) {
                        Some(s) if s.pdf > 0.0 => {
                            let v = f64::from(luminance(s.f) * s.wi.z.abs() / s.pdf);
                            let e = lobes.entry(format!("{:?}", s.lobe)).or_default();
                            e.0 += 1.0;
                            e.1 += v;
                            v
                        }
                        _ => {
                            none += 1;
                            0.0
                        }
                    };
                    s1 += v;
                    s2 += v * v;
                    let z = rng.unit() * 2.0 - 1.0;
                    let phi = rng.unit() * std::f32::consts::TAU;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    let wi = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                    let u = f64::from(
                        luminance(bsdf.eval(wo, wi)) * z.abs() * 4.0 * std::f32::consts::PI,
                    );
                    u1 += u;
                    u2 += u * u;
                }
                let n = f64::from(draws);
                let rel = |a: f64, b: f64| {
                    let mean = a / n;
                    (b / n - mean * mean).max(0.0) / (mean * mean).max(1e-20)
                };
                spread += rel(s1, s2);
                uniform += rel(u1, u2);
                total += s1;
            }
            let all = f64::from(points * draws);
            let shares: Vec<String> = lobes
                .iter()
                .map(|(k, (c, v))| format!("{k} {:.2}/{:.2}", c / all, v / total))
                .collect();
            println!(
                "{model:9} {theta:3}°  {:6.3}  {:7.3}  {:11.1} %  {}",
                (spread / f64::from(points)).sqrt(),
                (uniform / f64::from(points)).sqrt(),
                100.0 * none as f64 / all,
                shares.join(", ")
            );
        }
    }
}
