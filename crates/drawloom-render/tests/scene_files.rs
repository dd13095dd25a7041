//! Scene files: a valid one loads and renders; each class of mistake is an error that names
//! the key and the line.

use std::path::Path;

use drawloom_render::parse_scene;

const DRAFT: &str = "[WEAVING]\nShafts=2\nTreadles=0\nRising Shed=true\n[WARP]\nThreads=2\n[WEFT]\nThreads=2\n[THREADING]\n1=1\n2=2\n[LIFTPLAN]\n1=1\n2=2\n";

fn scene(objects: &str) -> String {
    format!(
        r#"[render]
width = 32
height = 24
spp = 2

[camera]
position = [0.0, 0.0, 2.0]
look_at = [0.0, 0.0, 0.0]
fov = 40

[background]
radiance = 0.5

[[light]]
type = "directional"
direction = [0.3, 0.4, 1.0]
irradiance = [2.0, 2.0, 2.0]

[[material]]
type = "cloth"
name = "cloth"
draft = """{DRAFT}"""
mm_per_uv = 50
params = {{ tau = 0.5, twist = "S" }}

[[material]]
type = "diffuse"
name = "floor"
reflectance = 0.4
{objects}"#
    )
}

const DRAPE: &str = "\n[[object]]\nshape = \"drape\"\nmaterial = \"cloth\"\nwidth = 1.0\nheight = 1.0\ncurl = 0.2\n";

#[test]
fn a_valid_scene_loads_and_renders() {
    let text = scene(&format!(
        "{DRAPE}\n[[object]]\nshape = \"plane\"\nmaterial = \"floor\"\nwidth = 4\nheight = 4\nrotate = [-90, 0, 0]\ntranslate = [0, -0.6, 0]\n"
    ));
    let loaded = parse_scene(&text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (
            loaded.settings.width,
            loaded.settings.height,
            loaded.settings.spp
        ),
        (32, 24, 2)
    );
    assert_eq!(loaded.scene.objects.len(), 2);
    let film =
        drawloom_render::PathTracer::new(&loaded.scene, loaded.camera, loaded.settings).render();
    assert!(film.pixels.iter().all(|p| p.is_finite()));
}

fn error(text: &str) -> drawloom_render::SceneError {
    match parse_scene(text, Path::new("bad.toml")) {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn each_mistake_names_its_key_and_line() {
    let base = scene(DRAPE);
    let line_of =
        |text: &str, needle: &str| 1 + text[..text.find(needle).unwrap()].matches('\n').count();
    // An unknown key.
    let t = base.replace("fov = 40", "fov = 40\nzoom = 2");
    let e = error(&t);
    assert!(e.message.contains("zoom"), "{e}");
    assert_eq!(e.line, line_of(&t, "zoom"));
    // A wrong type.
    let t = base.replace("fov = 40", "fov = \"wide\"");
    assert!(error(&t).message.contains("fov") || error(&t).line == line_of(&t, "fov"));
    // A NaN.
    let t = base.replace(
        "irradiance = [2.0, 2.0, 2.0]",
        "irradiance = [2.0, nan, 2.0]",
    );
    let e = error(&t);
    assert!(e.message.contains("irradiance"), "{e}");
    assert_eq!(e.line, line_of(&t, "irradiance = [2.0, nan"));
    // A negative size.
    let t = base.replace("width = 1.0", "width = -1.0");
    let e = error(&t);
    assert!(e.message.contains("width"), "{e}");
    assert_eq!(e.line, line_of(&t, "width = -1.0"));
    // A missing file.
    let t = base.replace(
        &format!("draft = \"\"\"{DRAFT}\"\"\""),
        "wif = \"nowhere.wif\"",
    );
    let e = error(&t);
    assert!(e.message.contains("nowhere.wif"), "{e}");
    // A material nobody defined.
    let t = base.replace("material = \"cloth\"\nwidth", "material = \"silk\"\nwidth");
    assert!(error(&t).message.contains("silk"));
    // A cloth parameter that does not exist, or is out of range.
    let t = base.replace("tau = 0.5", "glow = 0.5");
    assert!(error(&t).message.contains("glow"));
    let t = base.replace("tau = 0.5", "tau = -3");
    assert!(error(&t).message.contains("tau"));
    // A bad camera.
    let t = base.replace("fov = 40", "fov = 0");
    assert!(error(&t).message.contains("fov"));
    // An unknown key in an object.
    let t = base.replace("curl = 0.2", "curl = 0.2\nshine = 2");
    assert!(error(&t).message.contains("shine"), "{}", error(&t));
    // An unknown shape.
    let t = base.replace("shape = \"drape\"", "shape = \"teapot\"");
    assert!(error(&t).message.contains("teapot"), "{}", error(&t));
    // An opacity outside [0, 1], and a level of detail that is not a boolean.
    let t = base.replace("reflectance = 0.4", "reflectance = 0.4\nopacity = 1.5");
    assert!(error(&t).message.contains("opacity"), "{}", error(&t));
    let t = base.replace("spp = 2", "spp = 2\nlod = \"maybe\"");
    let e = error(&t);
    assert!(e.line == line_of(&t, "lod"), "{e}");
}

#[test]
fn the_scenes_shipped_in_scenes_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        let p = entry.path();
        if p.extension().is_some_and(|e| e == "toml") {
            drawloom_render::load_scene(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    // The drape and the seven gallery scenes.
    assert!(n >= 8, "{n} scenes");
}

#[test]
fn an_exr_environment_map_loads_from_the_scene_folder() {
    let dir = std::env::temp_dir().join(format!("drawloom-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    exr::prelude::write_rgb_file(dir.join("sky.exr"), 8, 4, |x, y| {
        if y == 0 {
            (4.0f32, 4.0f32, 4.0f32)
        } else {
            (0.1 * x as f32, 0.2, 0.3)
        }
    })
    .unwrap();
    let text = scene(DRAPE).replace("radiance = 0.5", "map = \"sky.exr\"\nradiance = 2.0");
    let path = dir.join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    let loaded = drawloom_render::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(loaded.scene.environment_map.is_some());
    // Straight up is the top row: 4, scaled by 2.
    assert_eq!(loaded.scene.environment_radiance(glam::Vec3::Y).x, 8.0);
    let missing = text.replace("sky.exr", "none.exr");
    std::fs::write(&path, &missing).unwrap();
    let e = drawloom_render::load_scene(&path).err().unwrap();
    assert!(e.message.contains("none.exr"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A cloth's `sett` weaves it at those ends and picks per inch and that thickness; a key it
/// does not know, or a sett given both per inch and per cm, is an error that names it.
#[test]
fn a_sett_table_sets_the_weave() {
    let text = scene(DRAPE).replace(
        "mm_per_uv = 50\n",
        "mm_per_uv = 50\nsett = { epi = 10, ppi = 12.7, thickness = 0.7 }\n",
    );
    let loaded = parse_scene(&text, Path::new("sett.toml")).unwrap_or_else(|e| panic!("{e}"));
    let drawloom_render::Material::Cloth { cloth, .. } = &loaded.scene.materials[0] else {
        panic!("the first material is the cloth");
    };
    let (warp, weft) = (&cloth.weave().warp[0], &cloth.weave().weft[0]);
    assert!((warp.spacing_mm - 2.54).abs() < 1e-4, "{}", warp.spacing_mm);
    assert!((weft.spacing_mm - 2.0).abs() < 1e-4, "{}", weft.spacing_mm);
    assert!((warp.thickness_mm - 0.7 * 2.54).abs() < 1e-4);
    for (sett, named) in [
        ("{ epi = 10, bogus = 1 }", "bogus"),
        ("{ epi = 10, ends_per_cm = 4 }", "per inch or per cm"),
        ("{ ppi = 900 }", "ppi"),
    ] {
        let text = scene(DRAPE).replace(
            "mm_per_uv = 50\n",
            &format!("mm_per_uv = 50\nsett = {sett}\n"),
        );
        let e = error(&text).to_string();
        assert!(e.contains(named), "{sett}: {e}");
    }
}
