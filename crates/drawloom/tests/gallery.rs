//! The gallery's claims, held in CI: each capability runs at reduced size through the
//! `drawloom gallery --quick` command, and its measured figures are checked here against the
//! thresholds the issue sets (independently of the command's own pass/fail).

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

#[allow(dead_code)]
#[path = "../src/thresholds.rs"]
mod thresholds;
use thresholds::*;

fn scenes() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// Run one capability; its figures by key, and whether the command's checks all held.
fn run(name: &str) -> (HashMap<String, f64>, bool) {
    let out = tempdir(name);
    let result = Command::new(env!("CARGO_BIN_EXE_drawloom"))
        .args(["gallery", "--quick", "--json", "--only", name, "--scenes"])
        .arg(scenes())
        .arg("-o")
        .arg(&out)
        .output()
        .expect("run drawloom gallery");
    let stdout = String::from_utf8_lossy(&result.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| {
            panic!(
                "no report from `gallery --only {name}`: {}",
                String::from_utf8_lossy(&result.stderr)
            )
        });
    let report: serde_json::Value = serde_json::from_str(line).expect("a JSON report");
    let figures = report["figures"]
        .as_array()
        .expect("figures")
        .iter()
        .map(|f| {
            (
                f["key"].as_str().expect("key").to_string(),
                f["value"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect();
    let _ = std::fs::remove_dir_all(&out);
    (figures, result.status.success())
}

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drawloom-gallery-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn get(f: &HashMap<String, f64>, key: &str) -> f64 {
    *f.get(key).unwrap_or_else(|| panic!("no figure `{key}`"))
}

#[test]
fn level_of_detail_beats_point_sampling_and_the_dolly_has_no_jump() {
    let (f, ok) = run("lod");
    assert!(get(&f, "cells_per_pixel") > 2.0, "the view must be distant");
    let ratio = get(&f, "rmse_lod") / get(&f, "rmse_point");
    assert!(ratio <= LOD_RMSE_RATIO, "RMSE ratio {ratio}");
    let frames: Vec<f64> = (0..8).map(|k| get(&f, &format!("dolly_{k}"))).collect();
    for w in frames.windows(2) {
        assert!((w[1] - w[0]).abs() <= DOLLY_STEP * w[0], "dolly {frames:?}");
    }
    // The LOD keeps the mean at 30° and 65°, from 0.25 to 16 cells a pixel.
    for theta in [30, 65] {
        let biases: Vec<f64> = ["0.25", "0.5", "1", "2", "4", "8", "16"]
            .iter()
            .map(|d| get(&f, &format!("lod_bias_{theta}_{d}")))
            .collect();
        for b in &biases {
            assert!(b.abs() <= LOD_BIAS, "view {theta}°: {biases:?}");
        }
        for w in biases.windows(2) {
            assert!(
                (w[1] - w[0]).abs() <= LOD_BIAS_STEP,
                "view {theta}°: {biases:?}"
            );
        }
    }
    assert!(get(&f, "lod_bias_worst_channel") <= LOD_BIAS_CHANNEL);
    assert!((get(&f, "furnace_far_over_near") - 1.0).abs() <= FURNACE_NEAR_FAR);
    assert!(ok);
}

#[test]
fn front_and_back_show_their_own_patterns() {
    let (f, ok) = run("front-back");
    assert!(get(&f, "front_vs_front") >= PATTERN_CORRELATION, "{f:?}");
    assert!(get(&f, "back_vs_back") >= PATTERN_CORRELATION, "{f:?}");
    // The two faces are complements.
    assert!(get(&f, "back_vs_front") < 0.0, "{f:?}");
    // Denoising keeps the weave.
    let moved = get(&f, "front_denoised_vs_front") - get(&f, "front_vs_front");
    assert!(moved.abs() <= DENOISE_PATTERN_MOVE, "{f:?}");
    assert!(ok);
}

#[test]
fn eight_colours_stay_recognisable() {
    let (f, ok) = run("colours");
    for k in 1..=8 {
        let off = get(&f, &format!("colour_{k}_hue_off"));
        assert!(off < HUE_OFF_DEG, "colour {k} is {off}° off its own hue");
    }
    assert!(ok);
}

#[test]
fn self_design_contrast_inverts_with_the_light_and_a_texture_has_none() {
    let (f, ok) = run("self-design");
    let along = get(&f, "contrast_light_along_warp");
    let across = get(&f, "contrast_light_across_warp");
    assert!(along.abs() >= SELF_DESIGN_CONTRAST, "{along}");
    assert!(along * across < 0.0, "{along} {across}");
    assert!(get(&f, "contrast_plain_texture").abs() < PLAIN_TEXTURE_CONTRAST);
    // From afar (8 cells a pixel), a damask of 96-cell blocks, against the close-up model.
    assert!(get(&f, "afar_cells_per_pixel") >= 6.0);
    let (far_along, far_across) = (
        get(&f, "afar_contrast_along"),
        get(&f, "afar_contrast_across"),
    );
    assert!(far_along.abs() >= AFAR_CONTRAST, "{far_along}");
    assert!(far_along * far_across < 0.0, "{far_along} {far_across}");
    for (lod, close) in [
        (far_along, get(&f, "afar_contrast_along_close_up")),
        (far_across, get(&f, "afar_contrast_across_close_up")),
    ] {
        assert!(lod / close >= AFAR_SHARE, "{lod} against {close} close up");
    }
    assert!(get(&f, "garment_contrast").abs() >= AFAR_CONTRAST);
    assert!(ok);
}

#[test]
fn shot_cloth_moves_towards_the_weft_at_grazing() {
    let (f, ok) = run("shot");
    let weft = get(&f, "weft_hue");
    let dist = |h: f64| {
        let d = (h - weft).rem_euclid(360.0);
        d.min(360.0 - d)
    };
    let normal = dist(get(&f, "hue_0"));
    let grazing = dist(get(&f, "hue_82"));
    assert!(
        grazing < normal - SHOT_HUE_SHIFT_DEG,
        "{normal} → {grazing}"
    );
    assert!(ok);
}

#[test]
fn gaps_let_light_through_less_as_the_view_slants_and_white_takes_a_tint() {
    let (f, ok) = run("gaps");
    assert!(get(&f, "gap_fraction") > 0.2);
    assert!(get(&f, "gap_correlation") >= GAP_CORRELATION, "{f:?}");
    assert!(get(&f, "gap_correlation_uniform").abs() < 0.5 * get(&f, "gap_correlation"));
    let t0 = get(&f, "transmittance_0");
    let sweep: Vec<f64> = [0, 30, 50, 65, 75, 85]
        .iter()
        .map(|a| get(&f, &format!("transmittance_{a}")))
        .collect();
    for w in sweep.windows(2) {
        assert!(w[1] <= w[0] * 1.1 + 2e-3, "not falling: {sweep:?}");
    }
    assert!(get(&f, "transmittance_85") <= 0.1 * t0, "{f:?}");
    // The uniform surface lets the same through at every angle.
    let u0 = get(&f, "transmittance_uniform_0");
    assert!((get(&f, "transmittance_uniform_85") - u0).abs() < 0.05 * u0);
    assert!(get(&f, "weft_red_share_over_madder") > get(&f, "weft_red_share_over_white") + 0.003);
    assert!(ok);
}

#[test]
fn a_garment_of_fifty_thousand_triangles_renders_clean() {
    let (f, ok) = run("garment");
    let tris = get(&f, "triangles");
    assert!((45_000.0..=55_000.0).contains(&tris));
    assert!(get(&f, "seconds_1spp") > 0.0);
    assert!(ok);
}
