//! The `drawloom` command, run as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

fn drawloom(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drawloom"))
        .args(args)
        .output()
        .expect("drawloom runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drawloom-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn info_json_has_the_drawdown_and_colours() {
    let f = fixtures().join("colors999.wif");
    let out = drawloom(&["info", "--json", f.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["ends"], 4);
    assert_eq!(v["picks"], 4);
    assert_eq!(v["shafts"], 2);
    assert_eq!(v["treadles"], 2);
    assert_eq!(v["rising_shed"], true);
    let rows: Vec<&str> = v["drawdown"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert_eq!(rows, ["#.#.", ".#.#", "#.#.", ".#.#"]);
    assert_eq!(v["warp_colors"][2], "#0000ff");
    assert_eq!(v["weft_colors"][0], "#00ff00");
    assert!(v["warnings"].as_array().unwrap().is_empty());
}

#[test]
fn info_json_reports_warnings_with_lines() {
    let f = fixtures().join("noheader_lowercase.wif");
    let out = drawloom(&["info", "--json", f.to_str().unwrap()]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let kinds: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"missing-wif-header"), "{kinds:?}");
    assert_eq!(v["title"], "Twill; the classic");
}

#[test]
fn info_text_names_floats_and_density() {
    let out = drawloom(&["info", fixtures().join("satin5.wif").to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("5 ends × 5 picks"), "{text}");
    assert!(text.contains("longest weft float 4"), "{text}");
    assert!(text.contains("density:"), "{text}");
}

#[test]
fn draft_writes_a_png_front_and_back() {
    let dir = scratch("draft");
    for (args, name) in [
        (vec![], "front.png"),
        (vec!["--back", "--cell", "6"], "back.png"),
    ] {
        let out_path = dir.join(name);
        let mut all = vec!["draft", "-o", out_path.to_str().unwrap()];
        all.extend(args);
        let out = drawloom(&all);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&out_path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_name_the_file_and_the_line() {
    let cases = [
        ("not_a_number.wif", ":4:", "shafts"),
        (
            "no_treadling.wif",
            "no_treadling.wif",
            "neither a treadling nor a lift plan",
        ),
        ("huge_threads.wif", ":6:", "over the limit"),
        ("huge_key.wif", ":9:", "over the limit"),
    ];
    for (name, place, what) in cases {
        let f = fixtures().join("bad").join(name);
        let out = drawloom(&["info", f.to_str().unwrap()]);
        assert!(!out.status.success(), "{name} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(name), "{err}");
        assert!(err.contains(place), "{name}: {err}");
        assert!(err.contains(what), "{name}: {err}");
    }
    let out = drawloom(&["info", "/nonexistent/draft.wif"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/draft.wif"));
}

#[test]
fn a_failed_output_leaves_nothing_behind() {
    let out = drawloom(&["draft", "-o", "/nonexistent-dir/draft.png"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent-dir"));
}
