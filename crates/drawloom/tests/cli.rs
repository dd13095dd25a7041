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
        (
            vec![
                "--threading",
                "bottom",
                "--tie-up",
                "left",
                "--end-1",
                "right",
            ],
            "scandinavian.png",
        ),
        (
            vec!["--cells", "square", "--number-every", "4"],
            "vector.svg",
        ),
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
        if name.ends_with(".svg") {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.starts_with("<?xml") && text.trim_end().ends_with("</svg>"));
            assert!(text.contains(">12</text>"), "numbered every 4");
        } else {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        }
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

fn drawloom_stdin(args: &[&str], input: &str) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_drawloom"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("drawloom runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn bsdf_eval_prints_value_pdf_and_pass_through() {
    let f = fixtures().join("twill22.wif");
    let input = "# u v theta_i phi_i theta_o phi_o\n\
                 0.3 0.4 0.7 3.14159 0.7 0\n\
                 0.3 0.4 2.5 0 0.5 0\n\
                 0.3 0.4 0.7 0 2.6 3.0\n";
    let out = drawloom_stdin(
        &[
            "bsdf",
            "eval",
            f.to_str().unwrap(),
            "--footprint",
            "3",
            "--param",
            "tau=0.5",
        ],
        input,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<f32>> = text
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r.len(), 5);
        assert!(r.iter().all(|x| x.is_finite() && *x >= 0.0));
    }
    // Reflection is brighter than transmission here, and both are there.
    assert!(rows[0][0] > rows[1][0] && rows[1][0] > 0.0);
}

#[test]
fn bsdf_eval_errors_name_the_line_and_the_parameter() {
    let out = drawloom_stdin(&["bsdf", "eval"], "0 0 0.1 0 0.2 0\n1 2 3\n");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("<stdin>:2:"));
    let out = drawloom_stdin(&["bsdf", "eval", "--param", "glossiness=2"], "");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("glossiness"));
    let out = drawloom_stdin(&["bsdf", "eval", "--param", "tau=-1"], "");
    assert!(String::from_utf8_lossy(&out.stderr).contains("tau"));
}

#[test]
fn bsdf_plot_writes_its_images() {
    let dir = scratch("plot");
    let out = drawloom(&["bsdf", "plot", "-o", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 8, "{names:?}");
    assert!(names.iter().all(|n| n.ends_with(".png")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn maps_writes_every_level_and_a_contact_sheet() {
    let dir = scratch("maps");
    let f = fixtures().join("satin5.wif");
    let out = drawloom(&["maps", f.to_str().unwrap(), "-o", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 5 × 5 cells: levels of 5, 3, 2 and 1 texels; four maps each, and the sheet.
    let count = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(count, 4 * 4 + 1);
    assert!(dir.join("contact.png").exists() && dir.join("grammar-L3.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_writes_the_demo_and_its_stats() {
    let dir = scratch("render");
    let out_path = dir.join("demo.png");
    let f = fixtures().join("twill22.wif");
    let out = drawloom(&[
        "render",
        f.to_str().unwrap(),
        "-o",
        out_path.to_str().unwrap(),
        "--width",
        "48",
        "--height",
        "32",
        "--spp",
        "2",
        "--stats",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("samples/s"));
    assert_eq!(
        &std::fs::read(&out_path).unwrap()[..8],
        b"\x89PNG\r\n\x1a\n"
    );
    let bad = drawloom(&["render", "scene.toml"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("scene.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--time`: passes until the time is spent, the image their mean (near a long render of
/// the same scene), and the samples it took said; the denoiser takes the result.
#[test]
fn a_time_limited_render_is_the_mean_of_its_passes() {
    let dir = scratch("time");
    let f = fixtures().join("twill22.wif");
    let size = ["--width", "40", "--height", "30"];
    let render = |extra: &[&str], name: &str| {
        let path = dir.join(name);
        let mut args = vec!["render", f.to_str().unwrap(), "-o", path.to_str().unwrap()];
        args.extend_from_slice(&size);
        args.extend_from_slice(extra);
        let out = drawloom(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (path, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (reference, _) = render(&["--spp", "256"], "reference.exr");
    for denoise in [false, true] {
        let mut extra = vec!["--time", "0.6", "--stats"];
        if denoise {
            extra.push("--denoise");
        }
        let (timed, said) = render(&extra, "timed.exr");
        assert!(said.contains("spp)"), "{said}");
        let render_s: f64 = said
            .lines()
            .find_map(|l| l.strip_prefix("render "))
            .and_then(|l| l.split(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("a render time in {said}"));
        assert!(render_s < 1.5, "{render_s} s for 0.6");
        let diff = drawloom(&[
            "diff",
            timed.to_str().unwrap(),
            reference.to_str().unwrap(),
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&diff.stdout).unwrap();
        let rel = v["relative_rmse"].as_f64().unwrap();
        // One sample a pixel is 46 % off; 0.6 s takes hundreds.
        assert!(rel < 0.05, "relative RMSE {rel} against 256 spp");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_writes_exr_aovs_and_direct_mode() {
    let dir = scratch("render-exr");
    let out_path = dir.join("r.exr");
    let out = drawloom(&[
        "render",
        "-o",
        out_path.to_str().unwrap(),
        "--width",
        "24",
        "--height",
        "16",
        "--spp",
        "1",
        "--mode",
        "direct",
        "--aov",
        "albedo,normal,level",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // EXR files start with the magic number 76 2f 31 01.
    for name in ["r.exr", "r-albedo.exr", "r-normal.exr", "r-level.exr"] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "{name}");
    }
    let bad = drawloom(&[
        "render", "--mode", "direct", "--depth", "3", "--width", "8", "--height", "8",
    ]);
    assert!(!bad.status.success());
    // The same AOVs as layers of one compressed EXR, and nothing beside it.
    let layered = dir.join("layered.exr");
    let out = drawloom(&[
        "render",
        "-o",
        layered.to_str().unwrap(),
        "--width",
        "24",
        "--height",
        "16",
        "--spp",
        "1",
        "--aov",
        "albedo,normal",
        "--aov-layers",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta = exr::meta::MetaData::read_from_file(&layered, false).unwrap();
    let header = &meta.headers[0];
    let names: Vec<String> = header
        .channels
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in ["R", "G", "B", "albedo.R", "albedo.B", "normal.G"] {
        assert!(names.iter().any(|n| n == want), "{want} in {names:?}");
    }
    assert_ne!(
        header.compression,
        exr::compression::Compression::Uncompressed
    );
    assert!(!dir.join("layered-albedo.exr").exists());
    let refused = drawloom(&["render", "-o", "x.png", "--aov", "albedo", "--aov-layers"]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--aov-layers"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A PNG handed over as a draft is "not a WIF file", by its content, naming the file.
#[test]
fn a_png_is_not_a_wif() {
    let dir = scratch("png-as-wif");
    let png = dir.join("picture.wif");
    let bytes = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01\0\0\0\x01\x08\x02\0\0\0";
    std::fs::write(&png, bytes).unwrap();
    let (wif, out_png, out_dir) = (png.to_str().unwrap(), dir.join("d.png"), dir.join("maps"));
    let runs: [Vec<&str>; 4] = [
        vec!["info", wif],
        vec!["draft", wif, "-o", out_png.to_str().unwrap()],
        vec!["maps", wif, "-o", out_dir.to_str().unwrap()],
        vec![
            "render",
            wif,
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            out_png.to_str().unwrap(),
        ],
    ];
    for args in runs {
        let out = drawloom(&args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("picture.wif") && err.contains("not a WIF file"),
            "{args:?}: {err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Outputs are named after their input: `render towel.wif` writes `towel.png`, `draft` writes
/// `towel-draft.png`, `maps` writes `towel-maps/`, in the current folder; the built-ins keep
/// their own names.
#[test]
fn outputs_are_named_after_their_input() {
    let dir = scratch("named-after");
    let wif = dir.join("towel.wif");
    std::fs::copy(fixtures().join("plain.wif"), &wif).unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_drawloom"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "render",
        "towel.wif",
        "--width",
        "8",
        "--height",
        "8",
        "--spp",
        "1",
    ]);
    run(&["draft", "towel.wif"]);
    run(&["maps", "towel.wif"]);
    run(&["draft"]);
    assert!(dir.join("towel.png").is_file());
    assert!(dir.join("towel-draft.png").is_file());
    assert!(dir.join("towel-maps").is_dir());
    assert!(dir.join("drawloom-draft.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The sett: the archive's placeholder is replaced with a warning that says why; the flags
/// win over it; `info` says what is in use, as weavers write it.
#[test]
fn the_sett_is_checked_and_can_be_set() {
    let f = fixtures().join("placeholder_sett.wif");
    let out = drawloom(&["info", f.to_str().unwrap()]);
    assert!(out.status.success());
    let (text, err) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        err.contains("implausible") && err.contains("placeholder"),
        "{err}"
    );
    assert!(
        text.contains("sett:      20 epi × 20 ppi (8 × 8 per cm)"),
        "{text}"
    );
    let out = drawloom(&[
        "info",
        "--json",
        f.to_str().unwrap(),
        "--epi",
        "30",
        "--picks-per-cm",
        "10",
    ]);
    assert!(out.status.success());
    let json = String::from_utf8_lossy(&out.stdout);
    assert!(
        json.contains("\"epi\": 30.0") && json.contains("\"picks_per_cm\": 10.0"),
        "{json}"
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("implausible"));
    assert!(
        json.contains("\"threading\"")
            && json.contains("\"tieup\"")
            && json.contains("\"treadling\"")
    );
    // Out of range and contradictory flags are refused before any work.
    for args in [
        &["--epi", "0"][..],
        &["--epi", "20", "--ends-per-cm", "8"],
        &["--thickness", "2"],
    ] {
        let mut all = vec!["info", f.to_str().unwrap()];
        all.extend_from_slice(args);
        assert!(!drawloom(&all).status.success(), "{args:?}");
    }
}

/// `drawloom params` lists every cloth parameter with its default and range, in text and in
/// JSON, from the same table the library documents.
#[test]
fn params_lists_every_parameter() {
    let out = drawloom(&["params"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for name in [
        "crimp_deg",
        "tau",
        "fibre_sigma",
        "hg_g1",
        "far_cells",
        "seed",
    ] {
        assert!(text.contains(name), "{name} missing:\n{text}");
    }
    assert!(text.contains("tau (yarn)  default 1.0, 0 to 100"), "{text}");
    let out = drawloom(&["params", "--json"]);
    let list: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = list.as_array().unwrap();
    assert!(rows.len() >= 21);
    assert!(
        rows.iter()
            .all(|r| r["range"].as_str().is_some_and(|s| !s.is_empty()))
    );
}

/// `--exposure` scales an EXR's linear values as it does a PNG's: one stop doubles them.
#[test]
fn exposure_applies_to_exr() {
    let dir = scratch("exposure-exr");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    let common = ["render", "--width", "8", "--height", "8", "--spp", "1"];
    for (path, stops) in [(&a, "0"), (&b, "1")] {
        let mut args = common.to_vec();
        args.extend(["--exposure", stops, "-o", path.to_str().unwrap()]);
        assert!(drawloom(&args).status.success());
    }
    let mean = |reference: &Path, other: &Path| -> f64 {
        let out = drawloom(&[
            "diff",
            other.to_str().unwrap(),
            reference.to_str().unwrap(),
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["reference_mean"].as_f64().unwrap()
    };
    let ratio = mean(&b, &a) / mean(&a, &b);
    assert!((ratio - 2.0).abs() < 1e-4, "one stop gave ×{ratio}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each command that reads a draft shows examples in its help.
#[test]
fn help_has_examples() {
    for command in ["render", "draft", "info", "maps", "diff"] {
        let out = drawloom(&[command, "--help"]);
        assert!(out.status.success(), "{command}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("Example") && text.contains(&format!("drawloom {command}")),
            "{command}:\n{text}"
        );
    }
}

/// `fabric` writes the flat view, framed by its rulers, front and back, of a thick-and-thin
/// draft; a size without a unit or out of range is refused naming the flag.
#[test]
fn fabric_writes_a_framed_view_and_refuses_a_bad_size() {
    let dir = scratch("fabric");
    let tt = fixtures().join("thick_thin.wif");
    for (extra, name) in [(vec![], "front.png"), (vec!["--back"], "back.png")] {
        let out_path = dir.join(name);
        let mut args = vec![
            "fabric",
            tt.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "64",
            "--spp",
            "1",
            "--size",
            "4x3cm",
        ];
        args.extend(extra);
        let out = drawloom(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&out_path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
    for bad in ["10", "0cm", "1x2x3cm"] {
        let out = drawloom(&["fabric", "--size", bad, "-o", "/tmp/never.png"]);
        assert!(!out.status.success(), "{bad}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--size"),
            "{bad}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
