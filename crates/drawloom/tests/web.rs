//! The web viewer in a real browser: `drawloom serve` and headless Chromium. The draft and
//! fabric views, a fixture opened through the file picker, the sett control and a broken WIF's
//! error (`tests/gltf/web_viewer.mjs`); the 3-D view, its shaders against the crate, the still
//! and the baked set (`tests/gltf/web_3d.mjs`). Runs where `web/pkg` is built (`bash
//! web/build.sh`) and Chromium, Node.js and `tests/gltf/node_modules` are there; always in CI,
//! which builds and installs them.

mod common;

use std::process::Command;

use serde_json::Value;

/// Run the page check `tests/gltf/SCRIPT` on the built `drawloom`: the JSON line it prints, or
/// `None` where the tools it needs are missing (outside CI).
fn page_check(what: &str, script: &str) -> Option<Value> {
    let tools = common::repo().join("tests/gltf");
    let pkg = "web/pkg/drawloom_web_bg.wasm";
    if !common::node_tools(what, &["playwright-core"], true, &[pkg]) {
        return None;
    }
    let out_dir = std::env::temp_dir().join(format!("drawloom-{script}-{}", std::process::id()));
    let out = Command::new("node")
        .arg(tools.join(script))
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
    let _ = std::fs::remove_dir_all(&out_dir);
    Some(serde_json::from_str(stdout.lines().last().unwrap()).unwrap())
}

#[test]
fn the_web_viewer_opens_drafts_and_shows_their_errors() {
    let Some(r) = page_check("the web viewer check", "web_viewer.mjs") else {
        return;
    };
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
}

/// The 3-D view in headless Chromium (`tests/gltf/web_3d.mjs`): its shaders are the crate's
/// model, every view draws, and the light, the back and the backlight change what it shows.
#[test]
fn the_3d_view_runs_the_crates_model_in_its_shaders() {
    let Some(r) = page_check("the 3-D view check", "web_3d.mjs") else {
        return;
    };
    assert_eq!(r["view_error"], Value::Null, "{r}");
    // The shaders against WASM: every case within 2 % RMS, and 99 % of its values within 2 %.
    let mut cases = 0;
    for (draft, list) in r["agreement"].as_object().unwrap() {
        for c in list.as_array().unwrap() {
            cases += 1;
            let (rms, within) = (c["rms"].as_f64().unwrap(), c["within"].as_f64().unwrap());
            println!(
                "{draft} {} side {} at {}: RMS {rms:.2e}, {:.2} % within 2 %",
                c["model"],
                c["side"],
                c["xy"],
                100.0 * within
            );
            assert!(rms <= 0.02 && within >= 0.99, "{draft}: {c}");
        }
    }
    assert_eq!(cases, 44, "{r}");
    for (name, v) in r["views"].as_object().unwrap() {
        println!(
            "{name}: {:.0} ms a frame at 1280 × 720 (SwiftShader)",
            v["ms"]
        );
        assert!(
            v["sd"].as_f64().unwrap() > 2.0,
            "the {name} view is not blank: {v}"
        );
    }
    for (what, d) in r["changes"].as_object().unwrap() {
        assert!(d.as_f64().unwrap() > 1.0, "{what} changes the view: {r}");
    }
    // The still: its passes land one by one, and the noise falls as they do.
    let still = &r["still"];
    let (first, later) = (&still["first"], &still["later"]);
    assert!(
        later["spp"].as_u64() > first["spp"].as_u64()
            && later["noise"].as_f64() < first["noise"].as_f64(),
        "the still is progressive: {still}"
    );
    assert!(
        still["sd"].as_f64().unwrap() > 2.0,
        "the still is not blank: {still}"
    );
    // The baked set: every map of both faces, each a PNG.
    let maps = r["bake"]["maps"].as_array().unwrap();
    assert_eq!(maps.len(), 20, "{r}");
    assert!(maps.iter().all(|m| m["png"] == true), "{r}");
    assert_eq!(r["page_errors"], Value::Array(vec![]), "{r}");
}
