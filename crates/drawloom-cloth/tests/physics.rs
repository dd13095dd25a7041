//! The physics of the cloth BSDF, tested statistically (`rendering-anchors.md` §5): finite and
//! non-negative values, reciprocity, the white furnace, χ² of sampling, the back as the front
//! with warp and weft swapped, the close-up averaging to the distant model, and self-design.

use drawloom_cloth::testing::{albedo, chi2, dir};
use drawloom_cloth::{Bsdf, ClothMaterial, ClothParams, Footprint, Rgb, Side, luminance};
use drawloom_weave::Weave;
use drawloom_wif::Rgb8;
use glam::Vec3;

fn rows(pattern: &[&str]) -> Vec<Vec<bool>> {
    pattern
        .iter()
        .map(|r| r.chars().map(|c| c == '#').collect())
        .collect()
}

const SATIN5: [&str; 5] = ["#....", "..#..", "....#", ".#...", "...#."];
const TWILL: [&str; 4] = ["##..", ".##.", "..##", "#..#"];
/// Half warp-faced, half weft-faced: for self-design.
const BLOCKS: [&str; 4] = ["####....", "####....", "####....", "####...."];

fn weave(pattern: &[&str], warp: [u8; 3], weft: [u8; 3], cover: f64) -> Weave {
    Weave::from_drawdown(&rows(pattern), Rgb8(warp), Rgb8(weft), 0.5, cover)
}

fn materials() -> Vec<(&'static str, ClothMaterial)> {
    let white = [255, 255, 255];
    vec![
        (
            "white satin",
            ClothMaterial::new(&weave(&SATIN5, white, white, 1.0), ClothParams::default()).unwrap(),
        ),
        (
            "red/blue twill with gaps",
            ClothMaterial::new(
                &weave(&TWILL, [200, 30, 40], [30, 60, 200], 0.7),
                ClothParams::default(),
            )
            .unwrap(),
        ),
        (
            "dark open plain",
            ClothMaterial::new(
                &weave(&["#.", ".#"], [40, 40, 40], [230, 200, 90], 0.5),
                ClothParams {
                    crimp_deg: 45.0,
                    warp: drawloom_cloth::Yarn {
                        twist: drawloom_cloth::Twist::S,
                        ..Default::default()
                    },
                    weft: drawloom_cloth::Yarn {
                        twist: drawloom_cloth::Twist::S,
                        ..Default::default()
                    },
                    ..Default::default()
                },
            )
            .unwrap(),
        ),
    ]
}

/// Every kind of BSDF a material gives: distant (fine and coarse), close-up on several
/// points (warp, weft, crossing, gap), and the blend.
fn bsdfs(m: &ClothMaterial) -> Vec<(String, Bsdf<'_>)> {
    let mut out = Vec::new();
    for side in [Side::Front, Side::Back] {
        for (x, y) in [(0.25, 0.25), (0.61, 0.13), (0.5, 0.5), (0.95, 0.71)] {
            for r in [0.01, 0.3, 2.0, 20.0] {
                out.push((
                    format!("{side:?} ({x}, {y}) r={r}"),
                    m.bsdf(side, x, y, Footprint::round(r)),
                ));
            }
        }
    }
    out
}

fn directions() -> Vec<Vec3> {
    let mut out = Vec::new();
    for theta in [0.0f32, 5.0, 30.0, 60.0, 80.0, 89.0, 89.9] {
        for phi in [0.0f32, 30.0, 90.0, 135.0, 200.0, 315.0] {
            out.push(dir(theta.to_radians(), phi.to_radians()));
        }
    }
    out
}

#[test]
fn values_are_finite_and_non_negative() {
    let dirs = directions();
    for (name, m) in materials() {
        for (which, b) in bsdfs(&m) {
            for &wo in &dirs {
                let pass = b.pass_through(wo);
                assert!(pass.is_finite() && pass.min_element() >= 0.0 && pass.max_element() <= 1.0);
                for &wi in &dirs {
                    for wi in [wi, Vec3::new(wi.x, wi.y, -wi.z)] {
                        let f = b.eval(wo, wi);
                        let p = b.pdf(wo, wi);
                        assert!(
                            f.is_finite() && f.min_element() >= 0.0,
                            "{name} {which}: f({wo}, {wi}) = {f}"
                        );
                        assert!(p.is_finite() && p >= 0.0, "{name} {which}: pdf = {p}");
                    }
                }
            }
        }
    }
}

#[test]
fn reflection_is_reciprocal() {
    let dirs = directions();
    for (name, m) in materials() {
        for (which, b) in bsdfs(&m) {
            for &wo in &dirs {
                for &wi in &dirs {
                    let (a, c) = (b.eval(wo, wi), b.eval(wi, wo));
                    let tol = 1e-3 * (1.0 + a.max_element().max(c.max_element()));
                    assert!(
                        (a - c).abs().max_element() <= tol,
                        "{name} {which}: f({wo}, {wi}) = {a} but f({wi}, {wo}) = {c}"
                    );
                }
            }
        }
    }
}

#[test]
fn white_furnace() {
    for (name, m) in materials() {
        for (which, b) in bsdfs(&m) {
            for theta in [0.0f32, 20.0, 45.0, 70.0, 85.0, 89.0] {
                for phi in [0.0f32, 45.0, 90.0] {
                    let wo = dir(theta.to_radians(), phi.to_radians());
                    let (r, t) = albedo(&b, wo, 96);
                    let total = r + t + b.pass_through(wo);
                    assert!(
                        total.max_element() <= 1.01,
                        "{name} {which}: θo={theta} φo={phi}: R {r} + T {t} + pass = {total}"
                    );
                }
            }
        }
    }
}

#[test]
fn white_non_absorbing_cloth_without_gaps_keeps_nearly_all_light() {
    // The shadow mask is light lost between threads, by design (the paper's shadow mask), and
    // so is the light that enters between raised picks where they hide the warp (shot
    // colour): a cloth that absorbs nothing has both off.
    let white = [255, 255, 255];
    let params = ClothParams {
        shadow: 0.0,
        warp_depth: 0.0,
        ..Default::default()
    };
    let m = ClothMaterial::new(&weave(&TWILL, white, white, 1.0), params).unwrap();
    for side in [Side::Front, Side::Back] {
        for r in [0.5, 3.0, 50.0] {
            let b = Bsdf::Distant(m.distant(side, 0.3, 0.7, Footprint::round(r)));
            for theta in [0.0f32, 30.0, 60.0, 80.0] {
                let wo = dir(theta.to_radians(), 0.4);
                let (re, tr) = albedo(&b, wo, 96);
                let total = luminance(re + tr);
                assert!(total >= 0.9, "{side:?} r={r} θo={theta}: {total}");
                assert!(total <= 1.01, "{side:?} r={r} θo={theta}: {total}");
            }
        }
    }
}

#[test]
fn sampling_matches_pdf_chi_square() {
    let mut cases = Vec::new();
    let mats = materials();
    for (name, m) in &mats {
        for (which, b) in [
            (
                "distant",
                m.bsdf(Side::Front, 0.3, 0.2, Footprint::round(5.0)),
            ),
            (
                "close-up warp",
                m.bsdf(Side::Front, 0.25, 0.25, Footprint::round(0.01)),
            ),
            (
                "close-up weft",
                m.bsdf(Side::Back, 0.62, 0.24, Footprint::round(0.01)),
            ),
            (
                "blend",
                m.bsdf(Side::Front, 0.7, 0.4, Footprint::round(0.3)),
            ),
        ] {
            for theta in [8.0f32, 45.0, 78.0] {
                cases.push((format!("{name} {which} θo={theta}"), b.clone(), theta));
            }
        }
    }
    // Šidák correction: the family of tests together at significance 0.01.
    let alpha = 1.0 - (1.0 - 0.01f64).powf(1.0 / cases.len() as f64);
    for (k, (label, b, theta)) in cases.iter().enumerate() {
        let wo = dir(theta.to_radians(), 0.7);
        let r = chi2(b, wo, 200_000, 20, k as u64 + 1);
        assert_eq!(r.outside, 0, "{label}: samples where the pdf is zero");
        assert!(r.pdf_integral <= 1.02, "{label}: ∫pdf = {}", r.pdf_integral);
        assert!(
            r.p_value > alpha,
            "{label}: χ² = {:.1} with {} dof, p = {:.2e} < {alpha:.2e}",
            r.statistic,
            r.dof,
            r.p_value
        );
    }
}

#[test]
fn sample_values_agree_with_eval_and_pdf_and_eval_pdf() {
    for (name, m) in materials() {
        for (which, b) in bsdfs(&m) {
            let wo = dir(0.6, 1.1);
            let mut rng = drawloom_cloth::testing::Pcg::new(9);
            for _ in 0..200 {
                let (a, u0, u1) = (rng.unit(), rng.unit(), rng.unit());
                if let Some(s) = b.sample(wo, a, [u0, u1]) {
                    let f = b.eval(wo, s.wi);
                    let p = b.pdf(wo, s.wi);
                    // eval_pdf shares the work of wo and must give exactly the same numbers,
                    // here and at an arbitrary second direction.
                    assert_eq!(b.eval_pdf(wo, s.wi), (f, p), "{name} {which}");
                    let other = dir(1.3 * u0, 6.2 * u1) * if a < 0.3 { -1.0 } else { 1.0 };
                    assert_eq!(
                        b.eval_pdf(wo, other),
                        (b.eval(wo, other), b.pdf(wo, other)),
                        "{name} {which}"
                    );
                    assert!((s.f - f).abs().max_element() <= 1e-4 * (1.0 + f.max_element()));
                    assert!((s.pdf - p).abs() <= 1e-4 * (1.0 + p), "{name} {which}");
                    assert!(s.pdf > 0.0);
                }
            }
        }
    }
}

#[test]
fn back_is_front_with_warp_and_weft_swapped() {
    // The back of a weave is the front of its transpose (ends and picks exchanged, and their
    // colours with them), with x and y exchanged. The shot-colour shift belongs to the weft on
    // both faces (it lies higher on both), so it is off here. So are the twist (a mirror turns
    // Z into S) and the stray fibres (hashed per face): the distant model's lobe calibration
    // averages the close-up model, which carries both.
    let untwisted = drawloom_cloth::Yarn {
        twist_angle_deg: 0.0,
        ..Default::default()
    };
    let params = ClothParams {
        warp_depth: 0.0,
        warp: untwisted,
        weft: untwisted,
        fibre_density: 0.0,
        ..Default::default()
    };
    let pattern = rows(&SATIN5);
    let transposed: Vec<Vec<bool>> = (0..5)
        .map(|i| (0..5).map(|j| pattern[j][i]).collect())
        .collect();
    let (red, blue) = (Rgb8([200, 40, 40]), Rgb8([40, 40, 200]));
    let w = Weave::from_drawdown(&pattern, red, blue, 0.5, 1.0);
    let wt = Weave::from_drawdown(&transposed, blue, red, 0.5, 1.0);
    let m = ClothMaterial::new(&w, params.clone()).unwrap();
    let mt = ClothMaterial::new(&wt, params).unwrap();
    let swap = |v: Vec3| Vec3::new(v.y, v.x, v.z);
    for (x, y) in [(0.25f32, 0.25f32), (0.75, 1.3), (2.1, 0.4)] {
        for r in [2.0, 6.0] {
            let back = m.distant(Side::Back, x, y, Footprint::round(r));
            let front = mt.distant(Side::Front, y, x, Footprint::round(r));
            for &wo in &directions() {
                for &wi in &directions() {
                    for wi in [wi, Vec3::new(wi.x, wi.y, -wi.z)] {
                        let a = back.eval(wo, wi);
                        let b = front.eval(swap(wo), swap(wi));
                        // The mean shadow mask is averaged over a lattice of points, so the two
                        // agree to that average's precision.
                        assert!(
                            (a - b).abs().max_element() <= 2e-3 * (1.0 + a.max_element()),
                            "({x}, {y}) r={r}: back {a} vs swapped front {b}"
                        );
                    }
                }
                let (pa, pb) = (back.pass_through(wo), front.pass_through(swap(wo)));
                assert!((pa - pb).abs().max_element() < 1e-6);
            }
        }
    }
}

/// The distant model at level 0 against the close-up model averaged over each cell (32 × 32
/// points), for a plain weave, a 2/2 twill and an 8-end satin on both faces: the hemispherical
/// albedo at three views (both integrated alike, 32 × 64 cells a hemisphere), within 3 %, and
/// the BSDF over a grid of 324 direction pairs from 5° to 75°, within 10 % RMS of the
/// difference over the RMS of the close-up mean. The stray fibres are off: they are a hashed
/// layer whose cover in one cell is not its mean, so only a whole repeat can agree on them.
/// The worst albedo difference and BSDF RMS, over four cells of `pattern` on both faces,
/// between the close-up model averaged over 32 × 32 points of the cell and distant level 0;
/// each must be within `[albedo, rms]`.
fn compare_cells(name: &str, m: &ClothMaterial, pattern: &[&str], bound: [f32; 2]) -> (f32, f32) {
    let cell = 0.5f32;
    let (mut worst_albedo, mut worst_rms) = (0f32, 0f32);
    for side in [Side::Front, Side::Back] {
        for (i, j) in [(0usize, 0usize), (1, 0), (1, 1), (2, 3)] {
            let (i, j) = (i % pattern[0].len(), j % pattern.len());
            let (cx, cy) = ((i as f32 + 0.5) * cell, (j as f32 + 0.5) * cell);
            let far = Bsdf::Distant(m.distant(side, cx, cy, Footprint::round(1e-4)));
            // 32 × 32 strata, one point jittered in each: a regular grid would not be an
            // unbiased estimate of the cell's areas (at cover 0.85 its points miss a fifth of
            // the margin beside the gaps, which made the close-up 2 % darker than the
            // distant model in the weft-faced cells of the open twill).
            let n = 32;
            let jitter = |k: usize, axis: u32| {
                let h = (k as u32 ^ axis.wrapping_mul(0x85eb_ca6b))
                    .wrapping_mul(0x9e37_79b9)
                    .rotate_left(15)
                    .wrapping_mul(0xc2b2_ae35);
                (h >> 8) as f32 / (1u32 << 24) as f32
            };
            let near: Vec<Bsdf<'_>> = (0..n * n)
                .map(|k| {
                    let (a, b) = ((k % n) as f32 + jitter(k, 1), (k / n) as f32 + jitter(k, 2));
                    let x = i as f32 * cell + a / n as f32 * cell;
                    let y = j as f32 * cell + b / n as f32 * cell;
                    Bsdf::CloseUp(m.close_up(side, x, y))
                })
                .collect();
            for theta in [0.0f32, 45.0, 75.0] {
                let wo = dir(theta.to_radians(), 0.3);
                let (fr, ft) = albedo(&far, wo, 32);
                let far_albedo = luminance(fr + ft);
                let near_albedo = near
                    .iter()
                    .map(|b| {
                        let (r, t) = albedo(b, wo, 32);
                        luminance(r + t)
                    })
                    .sum::<f32>()
                    / near.len() as f32;
                let rel = (far_albedo - near_albedo).abs() / near_albedo;
                worst_albedo = worst_albedo.max(rel);
                assert!(
                    rel <= bound[0],
                    "{name} {side:?} cell ({i}, {j}) θo={theta}: close-up {near_albedo:.3} vs distant {far_albedo:.3}"
                );
            }
            let (mut err, mut norm) = (0f64, 0f64);
            for theta_o in [10f32, 35.0, 60.0] {
                for phi_o in [0f32, 1.0, 2.5] {
                    let wo = dir(theta_o.to_radians(), phi_o);
                    for theta_i in [5f32, 20.0, 35.0, 50.0, 65.0, 75.0] {
                        for k in 0..8 {
                            let wi = dir(theta_i.to_radians(), k as f32 * 0.785 + 0.2);
                            let f = luminance(far.eval(wo, wi));
                            let c = near.iter().map(|b| luminance(b.eval(wo, wi))).sum::<f32>()
                                / near.len() as f32;
                            err += f64::from((f - c) * (f - c));
                            norm += f64::from(c * c);
                        }
                    }
                }
            }
            let rms = (err / norm).sqrt() as f32;
            worst_rms = worst_rms.max(rms);
            assert!(
                rms <= bound[1],
                "{name} {side:?} cell ({i}, {j}): RMS {rms:.3}"
            );
        }
    }
    (worst_albedo, worst_rms)
}

const SATIN8: [&str; 8] = [
    "#.......", "...#....", "......#.", "..#.....", ".......#", "....#...", ".#......", ".....#..",
];

#[test]
fn close_up_averages_to_the_distant_model() {
    let params = ClothParams {
        fibre_density: 0.0,
        ..Default::default()
    };
    let cases: [(&str, &[&str], f64); 3] = [
        ("plain", &["#.", ".#"], 1.0),
        ("twill", &TWILL, 0.85),
        ("satin", &SATIN8, 1.0),
    ];
    let (mut worst_albedo, mut worst_rms) = (0f32, 0f32);
    for (name, pattern, cover) in cases {
        let m = ClothMaterial::new(
            &weave(pattern, [220, 200, 180], [60, 90, 200], cover),
            params.clone(),
        )
        .unwrap();
        let (a, r) = compare_cells(name, &m, pattern, [0.03, 0.10]);
        worst_albedo = worst_albedo.max(a);
        worst_rms = worst_rms.max(r);
    }
    println!("per cell: worst albedo difference {worst_albedo:.3}, worst BSDF RMS {worst_rms:.3}");
}

/// Warp and weft of different fibres: each yarn's parameters reach both models, which still
/// agree cell by cell, and the yarns look as their fibres do.
#[test]
fn each_yarn_keeps_its_own_fibre_in_both_models() {
    let preset = |n| drawloom_cloth::Yarn::preset(n).unwrap();
    let mixed = ClothParams {
        warp: preset("silk"),
        weft: preset("wool"),
        fibre_density: 0.0,
        ..Default::default()
    };
    let m =
        ClothMaterial::new(&weave(&TWILL, [220, 200, 180], [60, 90, 200], 0.85), mixed).unwrap();
    // Untwisted filament (silk's ψ = 0) is the distant model's weakest case: its class
    // tables hold a yarn whose fibres all run one way, and the coupling's class mean drifts
    // from the points' own at grazing views (about 4 % of albedo at 75°). Twisted yarns keep
    // 3 %.
    let (a, r) = compare_cells("silk warp, wool weft twill", &m, &TWILL, [0.05, 0.10]);
    println!("silk/wool twill per cell: worst albedo difference {a:.3}, worst BSDF RMS {r:.3}");
    // A warp-faced satin of silk has a sharper highlight than the same satin of wool: how
    // much the mirror direction stands above the same angles turned a quarter round, seen
    // from afar, on a grey satin.
    let grey = [150, 150, 150];
    let sharpness = |yarn: &str| {
        let mut p = ClothParams {
            fibre_density: 0.0,
            ..Default::default()
        };
        p.set("yarn", yarn).unwrap();
        let m = ClothMaterial::new(&weave(&SATIN8, grey, grey, 1.0), p).unwrap();
        let far = Bsdf::Distant(m.distant(Side::Front, 0.25, 0.25, Footprint::round(2.0)));
        // Light and view mirrored about the normal, across the warp floats, and turned.
        let wo = dir(40f32.to_radians(), 0.0);
        let mirror = dir(40f32.to_radians(), std::f32::consts::PI);
        let turned = dir(40f32.to_radians(), std::f32::consts::FRAC_PI_2);
        luminance(far.eval(wo, mirror)) / luminance(far.eval(wo, turned)).max(1e-6) - 1.0
    };
    let (silk, wool) = (sharpness("silk"), sharpness("wool"));
    println!("mirror over turned, less one: silk {silk:.2}, wool {wool:.2}");
    assert!(silk > 1.5 * wool, "silk {silk:.2} vs wool {wool:.2}");
}

#[test]
fn self_design_in_white() {
    let white = [245, 245, 245];
    let m = ClothMaterial::new(&weave(&BLOCKS, white, white, 1.0), ClothParams::default()).unwrap();
    // Ends 0–3 are up on every pick (warp-faced), ends 4–7 down (weft-faced).
    let warp_faced = Bsdf::Distant(m.distant(Side::Front, 1.0, 1.0, Footprint::round(0.2)));
    let weft_faced = Bsdf::Distant(m.distant(Side::Front, 3.0, 1.0, Footprint::round(0.2)));
    let brightness = |b: &Bsdf<'_>, phi: f32| {
        // A raking light at 75° and the view at 20° on the other side, both in the plane at
        // azimuth φ: the half vector leans 27° from the normal within that plane. (A raking
        // light is how damask is shown; the gallery's self-design scene is lit so.)
        let wo = dir(20f32.to_radians(), phi);
        let wi = dir(75f32.to_radians(), phi + std::f32::consts::PI);
        luminance(b.eval(wo, wi))
    };
    // The warp plane contains the warp (x): the weft's facets, spread around y within that
    // plane, catch a half vector leaning in it; the warp's, spread around x, do not.
    let (w0, f0) = (brightness(&warp_faced, 0.0), brightness(&weft_faced, 0.0));
    let (w90, f90) = (
        brightness(&warp_faced, std::f32::consts::FRAC_PI_2),
        brightness(&weft_faced, std::f32::consts::FRAC_PI_2),
    );
    // The distant model's lobes are calibrated down to the close-up model's mean (see the
    // cloth crate's `calibrate_lobes`), so its contrast is the smaller of the two.
    assert!(
        f0 > 1.03 * w0,
        "warp plane: weft-faced {f0} vs warp-faced {w0}"
    );
    assert!(
        w90 > 1.03 * f90,
        "weft plane: warp-faced {w90} vs weft-faced {f90}"
    );
    // Close up, averaged over each block (x from 0 to 2 mm warp-faced, 2 to 4 mm weft-faced).
    let block = |x0: f32, phi: f32| {
        let n = 24;
        let mut sum = 0.0;
        for a in 0..n {
            for b in 0..n {
                let x = x0 + 0.1 + 1.8 * (a as f32 + 0.5) / n as f32;
                let y = 2.0 * (b as f32 + 0.5) / n as f32;
                sum += brightness(&Bsdf::CloseUp(m.close_up(Side::Front, x, y)), phi);
            }
        }
        sum / (n * n) as f32
    };
    let (cw0, cf0) = (block(0.0, 0.0), block(2.0, 0.0));
    let (cw90, cf90) = (
        block(0.0, std::f32::consts::FRAC_PI_2),
        block(2.0, std::f32::consts::FRAC_PI_2),
    );
    assert!(
        cf0 > 1.1 * cw0,
        "close-up, warp plane: weft-faced {cf0} vs warp-faced {cw0}"
    );
    assert!(
        cw90 > 1.1 * cf90,
        "close-up, weft plane: warp-faced {cw90} vs weft-faced {cf90}"
    );
    // A colour texture of the same draft shows nothing: both regions have one colour. Here
    // the difference is in where the light goes, not in what colour the threads are.
    let body = |b: &Bsdf<'_>| {
        let c: Rgb = albedo(b, dir(0.3, 0.8), 32).0;
        c / c.max_element()
    };
    assert!((body(&warp_faced) - body(&weft_faced)).abs().max_element() < 1e-3);
}

#[test]
fn stray_fibres_cover_what_their_density_says_and_differ_by_side() {
    let white = [255, 255, 255];
    let m = ClothMaterial::new(&weave(&TWILL, white, white, 1.0), ClothParams::default()).unwrap();
    let p = m.params();
    // Density × mean length × width: the area a layer of non-overlapping fibres would cover.
    let expected = p.fibre_density * p.fibre_length_mm * p.fibre_width_mm;
    let n = 600;
    let (mut front, mut back, mut both) = (0, 0, 0);
    for a in 0..n {
        for b in 0..n {
            let (x, y) = (a as f32 * 0.01 + 0.003, b as f32 * 0.01 + 0.007);
            let (f, k) = (m.fibre_at(Side::Front, x, y), m.fibre_at(Side::Back, x, y));
            front += usize::from(f);
            back += usize::from(k);
            both += usize::from(f && k);
        }
    }
    let cover = front as f32 / (n * n) as f32;
    assert!(
        cover > 0.5 * expected && cover < 1.5 * expected,
        "{cover} vs {expected}"
    );
    assert!(
        back > 0 && both < front / 4,
        "front {front}, back {back}, both {both}"
    );
    // No fibres when there are none.
    let none = ClothMaterial::new(
        &weave(&TWILL, white, white, 1.0),
        ClothParams {
            fibre_density: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!none.fibre_at(Side::Front, 0.3, 0.3));
}

/// The luminance-free share of blue in red-and-blue light: what "towards the weft" means for a
/// red warp and a blue weft.
fn weft_share(c: Rgb) -> f32 {
    c.z / (c.x + c.z).max(1e-9)
}

/// Shot cloth from geometry: at a slant along the warp the raised picks hide the warp, in
/// both models alike. A red-warp, blue-weft plain weave under a uniform sky: the share of blue
/// in what it reflects, close up (averaged over a repeat) and from afar, at the normal and at
/// 75°.
#[test]
fn shot_colour_moves_towards_the_weft_in_both_models_alike() {
    let m = ClothMaterial::new(
        &weave(&["#.", ".#"], [220, 20, 20], [20, 20, 220], 1.0),
        ClothParams::default(),
    )
    .unwrap();
    let n = 32;
    let near: Vec<Bsdf<'_>> = (0..n * n)
        .map(|k| {
            let (a, b) = ((k % n) as f32 + 0.5, (k / n) as f32 + 0.5);
            Bsdf::CloseUp(m.close_up(Side::Front, a / n as f32, b / n as f32))
        })
        .collect();
    let far = Bsdf::Distant(m.distant(Side::Front, 0.5, 0.5, Footprint::round(5.0)));
    let share = |theta: f32| {
        let wo = dir(theta.to_radians(), 0.3);
        let near: Rgb = near.iter().map(|b| albedo(b, wo, 24).0).sum::<Rgb>() / near.len() as f32;
        (weft_share(near), weft_share(albedo(&far, wo, 48).0))
    };
    let (near_0, far_0) = share(0.0);
    let (near_75, far_75) = share(75.0);
    println!("weft share: close-up {near_0:.3} → {near_75:.3}, distant {far_0:.3} → {far_75:.3}");
    assert!((near_75 - far_75).abs() <= 0.03, "{near_75} vs {far_75}");
    assert!(near_75 > near_0 + 0.02, "close-up {near_0} → {near_75}");
    assert!(far_75 > far_0 + 0.02, "distant {far_0} → {far_75}");
}

/// Self-design from afar: a white 8-end damask (blocks of warp-faced satin and weft-faced
/// sateen, 16 ends each), seen near the normal with a light 30° and then 10° above the cloth.
/// The distant model over a footprint of 6 cells inside each block against the close-up model
/// averaged over the same blocks: the contrast `(L_warp − L_weft)/(L_warp + L_weft)` is at
/// least 0.05, inverts when the light turns 90° about the normal, and keeps at least 0.7 of the
/// close-up's.
#[test]
fn self_design_survives_distance() {
    // 32 ends × 8 picks: ends 0–15 warp-faced 8-end satin, 16–31 its weft-faced complement.
    let step = [0usize, 3, 6, 1, 4, 7, 2, 5];
    let pattern: Vec<Vec<bool>> = (0..8)
        .map(|j| {
            (0..32)
                .map(|i| {
                    let tie = i % 8 == step[j];
                    if i < 16 { !tie } else { tie }
                })
                .collect()
        })
        .collect();
    let white = Rgb8([245, 245, 245]);
    let w = Weave::from_drawdown(&pattern, white, white, 0.25, 1.0);
    let m = ClothMaterial::new(&w, ClothParams::default()).unwrap();
    let cell = 0.25f32;
    // Block centres, in mm: ends 4–11 and 20–27, every pick.
    let (warp_x, weft_x, y) = (8.0 * cell, 24.0 * cell, 4.0 * cell);
    let block = |x0: f32, wo: Vec3, wi: Vec3| {
        let n = 48;
        let mut sum = 0.0;
        for a in 0..n {
            for b in 0..n {
                let x = x0 - 4.0 * cell + 8.0 * cell * (a as f32 + 0.5) / n as f32;
                let y = 8.0 * cell * (b as f32 + 0.5) / n as f32;
                sum += luminance(m.close_up(Side::Front, x, y).eval(wo, wi));
            }
        }
        sum / (n * n) as f32
    };
    let far = |x: f32, wo: Vec3, wi: Vec3| {
        luminance(
            m.distant(Side::Front, x, y, Footprint::round(3.0 * cell))
                .eval(wo, wi),
        )
    };
    let contrast = |a: f32, b: f32| (a - b) / (a + b);
    let wo = dir(10f32.to_radians(), 0.4);
    for elevation in [30.0f32, 10.0] {
        let theta_i = (90.0 - elevation).to_radians();
        let mut signs = Vec::new();
        for phi in [0.0f32, std::f32::consts::FRAC_PI_2] {
            let wi = dir(theta_i, phi);
            let c_far = contrast(far(warp_x, wo, wi), far(weft_x, wo, wi));
            let c_near = contrast(block(warp_x, wo, wi), block(weft_x, wo, wi));
            println!(
                "light {elevation}° above, azimuth {:.0}°: contrast far {c_far:.3}, close-up {c_near:.3}",
                phi.to_degrees()
            );
            assert!(c_far.abs() >= 0.05, "far contrast {c_far}");
            assert!(
                c_far.abs() >= 0.7 * c_near.abs() && c_far * c_near > 0.0,
                "far {c_far} against close-up {c_near}"
            );
            signs.push(c_far.signum());
        }
        assert!(
            signs[0] != signs[1],
            "the contrast must invert when the light turns"
        );
    }
}
