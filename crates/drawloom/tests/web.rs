//! The web viewer in a real browser (`tests/gltf/web_viewer.mjs`): `drawloom serve`, headless
//! Chromium, the draft and fabric views, a fixture opened through the file picker, the sett
//! control and a broken WIF's error. Runs where `web/pkg` is built (`bash web/build.sh`) and
//! Chromium, Node.js and `tests/gltf/node_modules` are there; always in CI, which builds and
//! installs them.

mod common;

use std::process::Command;

use serde_json::Value;

#[test]
fn the_web_viewer_opens_drafts_and_shows_their_errors() {
    let tools = common::repo().join("tests/gltf");
    let pkg = "web/pkg/drawloom_web_bg.wasm";
    if !common::node_tools("the web viewer check", &["playwright-core"], true, &[pkg]) {
        return;
    }
    let out_dir = std::env::temp_dir().join(format!("drawloom-web-{}", std::process::id()));
    let out = Command::new("node")
        .arg(tools.join("web_viewer.mjs"))
        .arg(env!("CARGO_BIN_EXE_drawloom"))
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(r["title"], "Snowflake twill in four colours", "{r}");
    assert!(
        r["draft_numbers"].as_u64().unwrap() > 10,
        "the draft is numbered: {r}"
    );
    assert!(
        r["fabric"]["sd"].as_f64().unwrap() > 10.0,
        "the fabric canvas is not blank: {r}"
    );
    assert_eq!(
        r["opened_title"], "Thick and thin: rep in two colours",
        "{r}"
    );
    let corr = r["correlation"].as_f64().unwrap();
    assert!(
        corr >= 0.9,
        "fabric cells against the drawdown's colours: r = {corr}"
    );
    assert_eq!(r["sett_changes_fabric"], true, "{r}");
    assert_eq!(r["export_png"], true, "the fabric saves as a PNG: {r}");
    let error = r["error"].as_str().unwrap();
    assert!(error.contains("not_a_number.wif:4:"), "{error}");
    assert_eq!(r["page_errors"], Value::Array(vec![]), "{r}");
    let _ = std::fs::remove_dir_all(&out_dir);
}
