//! `drawloom bake` as a user runs it: the texture set, the glTF (checked by Khronos's validator
//! where Node.js and `tests/gltf/node_modules` are there, and always in CI, which installs
//! them), and the U3M (its schema's required fields, its files, its sizes against the sett).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

mod common;
use common::repo;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drawloom-bake-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn bake(dir: &Path, extra: &[&str]) {
    let twill = repo().join("tests/fixtures/twill22.wif");
    let mut args = vec![
        "bake",
        twill.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
        "--size",
        "64",
        "--ends-per-cm",
        "10",
        "--picks-per-cm",
        "8",
    ];
    args.extend(extra);
    let out = Command::new(env!("CARGO_BIN_EXE_drawloom"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The glTF files pass Khronos's validator with no error and no warning.
fn validate(files: &[PathBuf]) {
    let tools = repo().join("tests/gltf");
    if !common::node_tools("the glTF validator", &["gltf-validator"], false, &[]) {
        return;
    }
    let out = Command::new("node")
        .arg(tools.join("validate.mjs"))
        .args(files)
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in report.lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["errors"], 0, "{line}");
        assert_eq!(v["warnings"], 0, "{line}");
    }
}

fn png_size(path: &Path) -> (u32, u32, png::BitDepth) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height, info.bit_depth)
}

#[test]
fn a_bake_writes_valid_gltf_glb_and_u3m_at_true_size() {
    let dir = scratch("set");
    bake(&dir, &["--repeats", "2x1", "--transmission"]);
    for face in ["front", "back"] {
        for map in [
            "basecolor",
            "normal",
            "roughness",
            "metallic-roughness",
            "anisotropy",
            "anisotropy-strength",
            "anisotropy-rotation",
            "sheen",
            "alpha",
            "transmission",
        ] {
            let f = dir.join(format!("twill22-{face}-{map}.png"));
            assert!(f.is_file(), "{}", f.display());
        }
    }
    // twill22 is 4 ends × 4 picks: at 10 ends and 8 picks a cm, two repeats across are 8 mm
    // and one down is 5 mm; the longer side gets the 64 texels.
    let (w, h, depth) = png_size(&dir.join("twill22-front-basecolor.png"));
    assert_eq!((w, h, depth), (64, 40, png::BitDepth::Eight));

    let u3m: Value =
        serde_json::from_slice(&std::fs::read(dir.join("twill22.u3m")).unwrap()).unwrap();
    check_u3m(&u3m, &dir, [8.0, 5.0]);

    let dir16 = scratch("glb");
    bake(&dir16, &["--glb", "--depth", "16", "--exr"]);
    let (_, _, depth) = png_size(&dir16.join("twill22-back-normal.png"));
    assert_eq!(depth, png::BitDepth::Sixteen);
    assert!(dir16.join("twill22-front-basecolor.exr").is_file());
    let glb = std::fs::read(dir16.join("twill22.glb")).unwrap();
    assert_eq!(&glb[..4], b"glTF");

    let mesh = repo().join("tests/fixtures/meshes/quad.gltf");
    let dir_mesh = scratch("mesh");
    bake(
        &dir_mesh,
        &["--mesh", mesh.to_str().unwrap(), "--mm-per-uv", "250"],
    );

    validate(&[
        dir.join("twill22.gltf"),
        dir16.join("twill22.glb"),
        dir_mesh.join("twill22.gltf"),
    ]);
    let gltf: Value =
        serde_json::from_slice(&std::fs::read(dir.join("twill22.gltf")).unwrap()).unwrap();
    let used: Vec<&str> = gltf["extensionsUsed"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for ext in [
        "KHR_materials_sheen",
        "KHR_materials_anisotropy",
        "KHR_texture_transform",
        "KHR_materials_transmission",
    ] {
        assert!(used.contains(&ext), "{ext}");
    }
    // True scale: UVs in metres, the texture 8 × 5 mm, so 125 × 200 repeats a metre.
    let scale = &gltf["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"]["KHR_texture_transform"]
        ["scale"];
    assert!((scale[0].as_f64().unwrap() - 125.0).abs() < 0.5, "{scale}");
    assert!((scale[1].as_f64().unwrap() - 200.0).abs() < 0.5, "{scale}");
    for d in [dir, dir16, dir_mesh] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Every field U3M 1.1's schema requires is there, every path names a file that exists, and
/// every image's physical size is the baked area's.
fn check_u3m(u3m: &Value, dir: &Path, size_mm: [f64; 2]) {
    for key in ["schema", "material", "custom"] {
        assert!(u3m.get(key).is_some(), "{key}");
    }
    assert_eq!(u3m["schema"], "1.1");
    let m = &u3m["material"];
    for key in [
        "name",
        "id",
        "created",
        "modified",
        "front",
        "back",
        "side",
        "physics",
        "metadata",
        "description",
    ] {
        assert!(m.get(key).is_some(), "material.{key}");
    }
    let id = m["id"].as_str().unwrap();
    assert_eq!(id.len(), 36);
    assert_eq!(&id[14..15], "4", "a version-4 UUID: {id}");
    let visual = [
        "alpha",
        "anisotropy_value",
        "anisotropy_rotation",
        "clearcoat_value",
        "clearcoat_normal",
        "clearcoat_roughness",
        "ior",
        "metalness",
        "normal",
        "displacement",
        "roughness",
        "sheen_value",
        "sheen_tint",
        "specular_value",
        "specular_tint",
        "subsurface_radius",
        "subsurface_value",
        "transmission",
        "basecolor",
        "subsurface_color",
        "shader",
        "preview",
    ];
    let mut images = 0;
    for face in ["front", "back", "side"] {
        let v = &m[face];
        for key in visual {
            assert!(v.get(key).is_some(), "{face}.{key}");
        }
        for key in visual
            .iter()
            .filter(|k| **k != "shader" && **k != "preview")
        {
            let entry = &v[*key];
            assert!(entry.get("constant").is_some(), "{face}.{key}.constant");
            let tex = &entry["texture"];
            if tex.is_null() {
                continue;
            }
            let image = &tex["image"];
            for field in ["width", "height", "dpi", "path", "repeat"] {
                assert!(image.get(field).is_some(), "{face}.{key}.image.{field}");
            }
            let path = dir.join(image["path"].as_str().unwrap());
            assert!(path.is_file(), "{}", path.display());
            let (w, h) = (
                image["width"].as_f64().unwrap(),
                image["height"].as_f64().unwrap(),
            );
            assert!(
                (w - size_mm[0]).abs() < 1e-3 && (h - size_mm[1]).abs() < 1e-3,
                "{w} × {h}"
            );
            // The DPI is the texels over the inches.
            let (pw, _, _) = png_size(&path);
            let dpi = image["dpi"]["x"].as_f64().unwrap();
            assert!((dpi - f64::from(pw) / (w / 25.4)).abs() < 0.01, "{dpi}");
            images += 1;
        }
    }
    assert!(images >= 3 * 7, "{images} images named");
}
