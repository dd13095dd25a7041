//! The bake in a real viewer: three.js, in headless Chromium, beside drawloom's own render of
//! the same plane, camera and light, at three distances (`tests/gltf/side_by_side.py`). Runs
//! where Chromium, Node.js and `tests/gltf/node_modules` are there, and always in CI, which
//! installs them.

mod common;

use std::process::Command;

use serde_json::Value;

#[test]
fn the_baked_gltf_in_three_js_matches_drawloom() {
    let tools = common::repo().join("tests/gltf");
    if !common::node_tools(
        "the side-by-side check",
        &["three", "playwright-core"],
        true,
        &[],
    ) {
        return;
    }
    let out_dir = std::env::temp_dir().join(format!("drawloom-viewer-{}", std::process::id()));
    let out = Command::new("python3")
        .arg(tools.join("side_by_side.py"))
        .arg(&out_dir)
        .args(["--drawloom", env!("CARGO_BIN_EXE_drawloom")])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    eprintln!("{table}");
    let results: Vec<Value> =
        serde_json::from_slice(&std::fs::read(out_dir.join("results.json")).unwrap()).unwrap();
    let get = |name: &str| results.iter().find(|r| r["name"] == name).unwrap().clone();
    for r in &results {
        let de = r["delta_e"].as_f64().unwrap();
        assert!(de < 5.0, "{}: mean colours ΔE {de:.2}\n{table}", r["name"]);
    }
    // The pattern, cell by cell, close up: the colourful twill's cells and the damask's.
    let r = get("snowflake close")["cell_correlation"].as_f64().unwrap();
    assert!(
        r >= 0.8,
        "snowflake close: cell correlation {r:.3}\n{table}"
    );
    let r = get("damask close")["cell_correlation"].as_f64().unwrap();
    assert!(r >= 0.75, "damask close: cell correlation {r:.3}\n{table}");
    // The damask's blocks keep the sign of their contrast in the PBR version.
    for name in ["damask close", "damask mid"] {
        let v = get(name);
        let (a, b) = (
            v["contrast_three"].as_f64().unwrap(),
            v["contrast_drawloom"].as_f64().unwrap(),
        );
        assert!(
            a * b > 0.0 && a.abs() > 0.03,
            "{name}: contrast {a:.3} against {b:.3}"
        );
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}
