//! Scenes in TOML (see `docs/scene-format.md` for every key, with examples).
//!
//! One builder per entity (`[render]`, `[camera]`, `[background]`, `[[light]]`,
//! `[[material]]`, `[[object]]`), each reading its table through [`reader::Table`], which gives
//! every error the file, the line of the value, the key, what was expected and what was found.
//! Every number is checked against the ranges of [`crate::limits`], whether or not the rest of
//! the scene uses it; unknown keys are errors; relative paths resolve against the scene file;
//! files are read only when they are regular files under a size cap; the triangles of all
//! objects together are counted against [`crate::limits::TRIANGLES`] before each is built.

mod reader;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_weave::Weave;
use glam::{Affine3A, Quat, Vec2, Vec3};
use toml::de::DeTable;

use crate::integrator::{Filter, Settings};
use crate::limits::{self, Range};
use crate::mesh::Mesh;
use crate::scene::{Camera, Light, Material, Object, Scene};
use reader::{Source, Table};

pub(crate) use reader::clip;

/// Why a scene cannot be loaded.
#[derive(Clone, Debug)]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// 1-based line (0 when the problem has none).
    pub line: usize,
    /// The problem: the key, what was expected and what was found.
    pub message: String,
    /// What failed beneath: a draft, a mesh or a map that could not be read.
    source: Option<Arc<dyn std::error::Error + Send + Sync>>,
}

impl SceneError {
    pub(crate) fn new(path: &Path, line: usize, message: String) -> SceneError {
        SceneError {
            path: path.to_path_buf(),
            line,
            message,
            source: None,
        }
    }

    fn caused_by(mut self, e: impl std::error::Error + Send + Sync + 'static) -> SceneError {
        self.source = Some(Arc::new(e));
        self
    }
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}: {}", self.path.display(), self.line, self.message)
        } else {
            write!(f, "{}: {}", self.path.display(), self.message)
        }
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source
            .as_deref()
            .map(|e| e as &(dyn std::error::Error + 'static))
    }
}

/// A scene file read: the scene, its render settings, and the warnings of what it read.
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// The file's `[camera]`.
    pub camera: Camera,
    /// Settings from the file's `[render]` table, over the defaults.
    pub settings: Settings,
    /// Repairs the WIF reader made to the scene's drafts, each naming the draft and its line.
    pub warnings: Vec<String>,
}

/// Read a scene file: a regular file of at most [`limits::SCENE_FILE_BYTES`].
pub fn load_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let bytes =
        drawloom_wif::file::read_regular(path, limits::SCENE_FILE_BYTES.value()).map_err(|e| {
            let error = SceneError::new(path, 0, e.problem());
            match e.kind {
                drawloom_wif::file::FileErrorKind::Io(io) => error.caused_by(io),
                _ => error,
            }
        })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let text = String::from_utf8_lossy(e.as_bytes());
        let line = 1 + text[..e.utf8_error().valid_up_to().min(text.len())]
            .matches('\n')
            .count();
        SceneError::new(path, line, "the scene is not UTF-8 text".into())
    })?;
    parse_scene(&text, path)
}

/// Read a scene from text; `path` names it in errors and anchors its relative paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<LoadedScene, SceneError> {
    let src = Source { path, text };
    let doc = DeTable::parse(text).map_err(|e| {
        let Some(span) = e.span() else {
            return SceneError::new(path, 0, reader::clip_to(e.message(), 160));
        };
        // The reader's words with the text they concern: "duplicate key" alone does not say
        // which.
        let line_start = text[..span.start.min(text.len())]
            .rfind('\n')
            .map_or(0, |k| k + 1);
        let line_end = text[line_start..]
            .find('\n')
            .map_or(text.len(), |k| line_start + k);
        SceneError::new(
            path,
            src.line_of(span.start),
            format!(
                "{} (in `{}`)",
                reader::clip_to(e.message(), 160),
                clip(&text[line_start..line_end])
            ),
        )
    })?;
    let root = Table::new(&src, "", doc.get_ref(), doc.span());
    let base = path.parent().unwrap_or(Path::new("."));

    let settings = match root.table("render")? {
        Some(t) => build_render(t)?,
        None => Settings::default(),
    };
    let camera = match root.table("camera")? {
        Some(t) => build_camera(t, settings.width as f32 / settings.height as f32)?,
        None => return Err(root.missing("camera", "a [camera] table")),
    };
    let (environment, environment_map) = match root.table("background")? {
        Some(t) => build_background(t, base)?,
        None => (Rgb::ZERO, None),
    };
    let lights = root
        .tables("light")?
        .into_iter()
        .map(build_light)
        .collect::<Result<Vec<_>, _>>()?;
    let mut warnings = Vec::new();
    let mut materials = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    for t in root.tables("material")? {
        let span = t.span.clone();
        let (name, material) = build_material(t, base, &mut warnings)?;
        if names.insert(name.clone(), materials.len()).is_some() {
            return Err(src.err(
                &span,
                format!("material `{}` is defined twice", clip(&name)),
            ));
        }
        materials.push(material);
    }
    let mut objects = Vec::new();
    let mut triangles = 0u64;
    for t in root.tables("object")? {
        let object = build_object(t, base, &names, &materials, &mut triangles)?;
        objects.push(object);
    }
    root.finish()?;
    if objects.is_empty() {
        return Err(SceneError::new(
            path,
            0,
            "the scene has no [[object]]".into(),
        ));
    }
    let mut scene = Scene::new(objects, materials, lights, environment);
    scene.environment_map = environment_map;
    Ok(LoadedScene {
        scene,
        camera,
        settings,
        warnings,
    })
}

/// `[render]`: image size, samples, depth, seed, filter, level of detail.
fn build_render(t: Table<'_, '_>) -> Result<Settings, SceneError> {
    let d = Settings::default();
    let width = t.integer("width", limits::IMAGE_SIDE)?;
    let height = t.integer("height", limits::IMAGE_SIDE)?;
    let spp = t.integer("spp", limits::SPP)?;
    let max_depth = t.integer("max_depth", limits::MAX_DEPTH)?;
    let seed = t.integer(
        "seed",
        Range {
            min: 0.0,
            max: 9.007e15,
        },
    )?;
    let filter = t.choice("filter", &["box", "gaussian"])?;
    // Checked whether or not the filter is Gaussian: a wrong value is a mistake either way.
    let sigma = t.number("filter_sigma", limits::FILTER_SIGMA)?;
    let lod = t.boolean("lod")?;
    let settings = Settings {
        width: width.map_or(d.width, |v| v as usize),
        height: height.map_or(d.height, |v| v as usize),
        spp: spp.map_or(d.spp, |v| v as usize),
        max_depth: max_depth.map_or(d.max_depth, |v| v as usize),
        seed: seed.unwrap_or(d.seed),
        lod: lod.unwrap_or(d.lod),
        filter: match filter {
            Some("gaussian") => Filter::Gaussian {
                sigma: sigma.map_or(0.5, |s| s as f32),
            },
            _ => Filter::Box,
        },
    };
    let pixels = (settings.width * settings.height) as u64;
    if let Err(e) = limits::IMAGE_PIXELS.check(pixels) {
        return Err(t
            .err(format!(
                "width × height = {} × {}: too large",
                settings.width, settings.height
            ))
            .caused_by(e));
    }
    t.finish()?;
    Ok(settings)
}

/// `[camera]`: where it is, what it looks at, which way is up, its field of view.
fn build_camera(t: Table<'_, '_>, aspect: f32) -> Result<Camera, SceneError> {
    let position = t
        .vec3("position", limits::COORDINATE)?
        .ok_or_else(|| t.missing("position", "3 numbers"))?;
    let look_at = t
        .vec3("look_at", limits::COORDINATE)?
        .ok_or_else(|| t.missing("look_at", "3 numbers"))?;
    let up = t.vec3("up", limits::COORDINATE)?.unwrap_or(Vec3::Y);
    let fov = t.f32_or(
        "fov",
        Range {
            min: 0.01,
            max: 179.0,
        },
        40.0,
    )?;
    let axis = t.choice("fov_axis", &["x", "y"])?.unwrap_or("y");
    let forward = look_at - position;
    if forward.length() == 0.0 {
        return Err(t.err("position and look_at are the same point"));
    }
    if forward.normalize().cross(up).length() < 1e-6 {
        return Err(t.err("up is zero or parallel to the view direction"));
    }
    t.finish()?;
    let fov_y = if axis == "x" {
        2.0 * ((0.5 * fov.to_radians()).tan() / aspect)
            .atan()
            .to_degrees()
    } else {
        fov
    };
    Ok(Camera::look_at(position, look_at, up, fov_y, aspect))
}

/// `[background]`: a constant radiance, or an equirectangular EXR scaled by it.
fn build_background(
    t: Table<'_, '_>,
    base: &Path,
) -> Result<(Rgb, Option<Arc<crate::EnvMap>>), SceneError> {
    let radiance = t.color("radiance", limits::RADIANCE)?;
    let map = t.string("map")?;
    let span = t.table.get("map").map(|v| v.span());
    let src = t.src;
    t.finish()?;
    let environment = radiance.unwrap_or(if map.is_some() { Rgb::ONE } else { Rgb::ZERO });
    let map = match (map, span) {
        (Some(file), Some(span)) => Some(Arc::new(
            crate::envmap::EnvMap::load(&base.join(&file)).map_err(|e| {
                src.err(&span, format!("background.map = \"{}\"", clip(&file)))
                    .caused_by(e)
            })?,
        )),
        _ => None,
    };
    Ok((environment, map))
}

/// One `[[light]]`: point, spot, directional or rect.
fn build_light(t: Table<'_, '_>) -> Result<Light, SceneError> {
    let kind = t
        .choice("type", &["point", "spot", "directional", "rect"])?
        .ok_or_else(|| t.missing("type", "\"point\", \"spot\", \"directional\" or \"rect\""))?;
    let need_vec = |key: &'static str| {
        t.vec3(key, limits::COORDINATE)?
            .ok_or_else(|| t.missing(key, "3 numbers"))
    };
    let need_color = |key: &'static str| {
        t.color(key, limits::RADIANCE)?
            .ok_or_else(|| t.missing(key, "a number or 3 (non-negative)"))
    };
    let light = match kind {
        "point" => Light::Point {
            position: need_vec("position")?,
            intensity: need_color("intensity")?,
        },
        "spot" => {
            let position = need_vec("position")?;
            let look_at = need_vec("look_at")?;
            let intensity = need_color("intensity")?;
            let angle = Range {
                min: 0.01,
                max: 89.99,
            };
            let inner = t.f32_or("inner_deg", angle, 20.0)?;
            let outer = t.f32_or("outer_deg", angle, 30.0)?;
            if inner > outer {
                return Err(t.err(format!(
                    "inner_deg = {inner} is wider than outer_deg = {outer}"
                )));
            }
            if position == look_at {
                return Err(t.err("position and look_at are the same point"));
            }
            Light::Spot {
                position,
                direction: (look_at - position).normalize(),
                intensity,
                cos_inner: inner.to_radians().cos(),
                cos_outer: outer.to_radians().cos(),
            }
        }
        "directional" => {
            let direction = need_vec("direction")?;
            if direction.length() == 0.0 {
                return Err(t.err("direction = [0, 0, 0]: expected a non-zero vector"));
            }
            Light::Directional {
                direction: direction.normalize(),
                irradiance: need_color("irradiance")?,
            }
        }
        _ => {
            let corner = need_vec("corner")?;
            let edge_u = need_vec("edge_u")?;
            let edge_v = need_vec("edge_v")?;
            let area = edge_u.cross(edge_v).length();
            if !(area.is_finite() && area > 0.0) {
                return Err(t.err("edge_u and edge_v are zero or parallel: the light has no area"));
            }
            Light::Rect {
                corner,
                edge_u,
                edge_v,
                radiance: need_color("radiance")?,
            }
        }
    };
    t.finish()?;
    Ok(light)
}

/// One `[[material]]`: diffuse, or cloth from a draft.
fn build_material(
    t: Table<'_, '_>,
    base: &Path,
    warnings: &mut Vec<String>,
) -> Result<(String, Material), SceneError> {
    let kind = t
        .choice("type", &["diffuse", "cloth"])?
        .ok_or_else(|| t.missing("type", "\"diffuse\" or \"cloth\""))?;
    let name = t
        .string("name")?
        .ok_or_else(|| t.missing("name", "a name for objects to refer to"))?;
    let unit = Range { min: 0.0, max: 1.0 };
    let material = if kind == "diffuse" {
        let reflectance = t
            .color("reflectance", unit)?
            .ok_or_else(|| t.missing("reflectance", "a number or 3 in [0, 1]"))?;
        let transmittance = t.color("transmittance", unit)?.unwrap_or(Rgb::ZERO);
        let opacity = t.f32_or("opacity", unit, 1.0)?;
        if (reflectance + transmittance).max_element() > 1.0 {
            return Err(t.err(format!(
                "material `{}`: reflectance + transmittance exceeds 1, which would make light",
                clip(&name)
            )));
        }
        Material::Diffuse(Diffuse {
            reflectance,
            transmittance,
            opacity,
        })
    } else {
        build_cloth(&t, &name, base, warnings)?
    };
    t.finish()?;
    Ok((name, material))
}

/// The cloth keys of a `[[material]]`.
fn build_cloth(
    t: &Table<'_, '_>,
    name: &str,
    base: &Path,
    warnings: &mut Vec<String>,
) -> Result<Material, SceneError> {
    let wif = t.string("wif")?;
    let draft = t.string("draft")?;
    let positive = Range {
        min: 1e-6,
        max: 1e9,
    };
    let mm_per_uv = t.pair("mm_per_uv", positive)?;
    let repeats_per_uv = t.pair("repeats_per_uv", positive)?;
    let spacing_mm = t.number(
        "spacing_mm",
        Range {
            min: 1e-3,
            max: 100.0,
        },
    )?;
    let params = t.table("params")?;
    let sett = match t.table("sett")? {
        Some(st) => {
            let per_inch = |k| st.number(k, limits::SETT_PER_INCH);
            let per_cm = |k| st.number(k, limits::SETT_PER_CM);
            let (epi, ppi) = (per_inch("epi")?, per_inch("ppi")?);
            let (epc, ppc) = (per_cm("ends_per_cm")?, per_cm("picks_per_cm")?);
            let thickness = st.number("thickness", limits::THICKNESS_RATIO)?;
            if epi.is_some() && epc.is_some() || ppi.is_some() && ppc.is_some() {
                return Err(st.err("give the sett per inch or per cm, not both"));
            }
            st.finish()?;
            drawloom_weave::SettOverrides {
                epi: epi.or(epc.map(|c| c * 2.54)),
                ppi: ppi.or(ppc.map(|c| c * 2.54)),
                thickness,
            }
        }
        None => drawloom_weave::SettOverrides::default(),
    };
    let limits = drawloom_wif::Limits::default();
    let (read, draft_name) = match (wif, draft) {
        (Some(file), None) => {
            let p = base.join(&file);
            let read = drawloom_wif::read_file(&p, &limits)
                .map_err(|e| t.err(format!("wif = \"{}\"", clip(&file))).caused_by(e))?;
            (read, p.display().to_string())
        }
        (None, Some(text)) => {
            let read = drawloom_wif::read_str(&text, &limits)
                .map_err(|e| t.err("draft").caused_by(e.with_path("the WIF text")))?;
            (
                read,
                format!(
                    "{}: material `{}`'s draft",
                    t.src.path.display(),
                    clip(name)
                ),
            )
        }
        _ => {
            return Err(t.err("give exactly one of `wif` (a file) and `draft` (WIF text)"));
        }
    };
    for w in &read.warnings {
        warnings.push(format!("{draft_name}: warning: {w}"));
    }
    let resolved = drawloom_weave::sett(&read.draft, &sett);
    for w in &resolved.warnings {
        warnings.push(format!("{draft_name}: warning: {w}"));
    }
    let mut options = resolved.options;
    if let Some(s) = spacing_mm {
        options.default_spacing_mm = s;
    }
    let weave = Weave::from_draft(&read.draft, &options);
    let mut p = ClothParams::default();
    if let Some(params) = &params {
        set_params(&mut p, params)?;
    }
    p.validate().map_err(|e| t.err(format!("params: {e}")))?;
    let scale = match (mm_per_uv, repeats_per_uv) {
        (Some(v), None) => Vec2::from(v),
        (None, Some(v)) => Vec2::new(v[0] * weave.width_mm(), v[1] * weave.height_mm()),
        (None, None) => Vec2::new(weave.width_mm(), weave.height_mm()),
        (Some(_), Some(_)) => {
            return Err(t.err("give at most one of mm_per_uv and repeats_per_uv"));
        }
    };
    let cloth = ClothMaterial::new(&weave, p)
        .map_err(|e| t.err("the cloth cannot be built").caused_by(e))?;
    Ok(Material::Cloth {
        cloth: Arc::new(cloth),
        mm_per_uv: scale,
    })
}

/// A cloth material's `params` table into `p`. A yarn's keys may be a table of its own
/// (`warp = { preset = "silk", tau = 2 }`, or TOML's dotted `warp.tau = 2`), and `yarn`,
/// `warp` and `weft` may name a preset. Presets go first, whatever the order in the file
/// (TOML tables have none), so that the keys beside them refine them.
fn set_params(p: &mut ClothParams, params: &Table<'_, '_>) -> Result<(), SceneError> {
    let yarn_keys = ["yarn", "warp", "weft"];
    let set = |p: &mut ClothParams,
               key: &str,
               shown: &str,
               value: &toml::Spanned<toml::de::DeValue<'_>>|
     -> Result<(), SceneError> {
        let Some(text) = reader::scalar_text(value.get_ref()) else {
            return Err(params.bad(
                shown,
                value,
                &format!(
                    "expected a number or a string, found {}",
                    reader::kind_of(value.get_ref())
                ),
            ));
        };
        p.set(key, &text)
            .map_err(|e| params.bad(shown, value, &e.to_string()))
    };
    // Presets first: the whole-cloth one, then each yarn's.
    for wanted in yarn_keys {
        for (key, value) in params.entries() {
            if key != wanted {
                continue;
            }
            match value.get_ref() {
                toml::de::DeValue::Table(t) => {
                    if let Some(preset) = t.get("preset") {
                        set(p, key, &format!("{key}.preset"), preset)?;
                    }
                }
                _ => set(p, key, key, value)?,
            }
        }
    }
    // Then the keys for both yarns, then `yarn`'s table, then each yarn's own: the more
    // particular key wins.
    for (key, value) in params.entries() {
        if !yarn_keys.contains(&key) {
            set(p, key, key, value)?;
        }
    }
    for wanted in yarn_keys {
        for (key, value) in params.entries() {
            let toml::de::DeValue::Table(t) = value.get_ref() else {
                continue;
            };
            if key != wanted {
                continue;
            }
            for (k, v) in t.iter() {
                let k: &str = k.get_ref();
                if k == "preset" {
                    continue;
                }
                if !drawloom_cloth::Yarn::NAMES.contains(&k) {
                    return Err(params.bad(
                        &format!("{key}.{k}"),
                        v,
                        &format!(
                            "not a yarn parameter (those are {})",
                            drawloom_cloth::Yarn::NAMES.join(", ")
                        ),
                    ));
                }
                let name = if key == "yarn" {
                    k.to_string()
                } else {
                    format!("{key}.{k}")
                };
                set(p, &name, &format!("{key}.{k}"), v)?;
            }
        }
    }
    Ok(())
}

/// One `[[object]]`: a shape, its material and its placement. `triangles` counts the scene's
/// triangles so far, against [`limits::TRIANGLES`].
fn build_object(
    t: Table<'_, '_>,
    base: &Path,
    names: &HashMap<String, usize>,
    materials: &[Material],
    triangles: &mut u64,
) -> Result<Object, SceneError> {
    let material_name = t
        .string("material")?
        .ok_or_else(|| t.missing("material", "the name of a [[material]]"))?;
    let Some(&material) = names.get(&material_name) else {
        return Err(t.err(format!(
            "material = \"{}\": no [[material]] has that name",
            clip(&material_name)
        )));
    };
    let shape = t
        .choice("shape", &["plane", "sphere", "mesh", "drape"])?
        .ok_or_else(|| t.missing("shape", "\"plane\", \"sphere\", \"mesh\" or \"drape\""))?;
    let translate = t
        .vec3("translate", limits::COORDINATE)?
        .unwrap_or(Vec3::ZERO);
    let angle = Range {
        min: -3600.0,
        max: 3600.0,
    };
    let rotate = t.vec3("rotate", angle)?.unwrap_or(Vec3::ZERO);
    let scale = t.f32_or("scale", limits::SIZE, 1.0)?;
    let budget = limits::TRIANGLES.value().saturating_sub(*triangles);
    let over = |asked: u64| -> SceneError {
        let e = limits::LimitError {
            cap: limits::TRIANGLES,
            asked: *triangles + asked,
            limit: limits::TRIANGLES.value(),
        };
        t.err(format!("the {shape} would make the scene too large"))
            .caused_by(e)
    };
    // The mesh file, for messages about it.
    let mut mesh_file: Option<String> = None;
    let mesh = match shape {
        "plane" => {
            let w = t.f32_or("width", limits::SIZE, 1.0)?;
            let h = t.f32_or("height", limits::SIZE, 1.0)?;
            Mesh::plane(w, h)
        }
        "sphere" => {
            let radius = t.f32_or("radius", limits::SIZE, 1.0)?;
            let segments = t
                .integer("segments", limits::SPHERE_SEGMENTS)?
                .unwrap_or(48);
            let count = 4 * segments * segments;
            if count > budget {
                return Err(over(count));
            }
            Mesh::sphere(radius, segments as u32)
        }
        "drape" => {
            let w = t.f32_or("width", limits::SIZE, 1.0)?;
            let h = t.f32_or("height", limits::SIZE, 1.0)?;
            let folds = t.f32_or(
                "folds",
                Range {
                    min: 0.0,
                    max: 1000.0,
                },
                3.0,
            )?;
            let depth = t.f32_or(
                "depth",
                Range {
                    min: 0.0,
                    max: limits::SIZE.max,
                },
                0.1,
            )?;
            let curl = t.f32_or("curl", Range { min: 0.0, max: 0.5 }, 0.0)?;
            let res = t
                .integer("resolution", limits::DRAPE_RESOLUTION)?
                .unwrap_or(120);
            let count = 2 * res * res;
            if count > budget {
                return Err(over(count));
            }
            Mesh::drape_curled(w, h, folds, depth, curl, res as u32)
        }
        _ => {
            let file = t
                .string("file")?
                .ok_or_else(|| t.missing("file", "an .obj, .gltf or .glb file"))?;
            let span = t.table.get("file").map_or(t.span.clone(), |v| v.span());
            let quoted = format!("file = \"{}\"", clip(&file));
            let p = base.join(&file);
            let ext = p
                .extension()
                .map(|x| x.to_string_lossy().to_ascii_lowercase());
            let loaded = match ext.as_deref() {
                Some("obj") => Mesh::load_obj(&p, budget),
                Some("gltf") | Some("glb") => Mesh::load_gltf(&p, budget),
                _ => {
                    return Err(t.src.err(
                        &span,
                        format!("{}.{quoted}: expected an .obj, .gltf or .glb file", t.name),
                    ));
                }
            };
            mesh_file = Some(quoted.clone());
            loaded.map_err(|e| {
                t.src
                    .err(&span, format!("{}.{quoted}", t.name))
                    .caused_by(e)
            })?
        }
    };
    let name = t.name.clone();
    let src = t.src;
    let span = t.span.clone();
    t.finish()?;
    let err = |m: String| src.err(&span, format!("{name}: {m}"));
    *triangles += mesh.triangles.len() as u64;
    let [rx, ry, rz] = rotate.to_array().map(f32::to_radians);
    let transform = Affine3A::from_scale_rotation_translation(
        Vec3::splat(scale),
        Quat::from_rotation_z(rz) * Quat::from_rotation_y(ry) * Quat::from_rotation_x(rx),
        translate,
    );
    let mesh = mesh
        .validated()
        .map_err(|e| err("the mesh cannot be used".into()).caused_by(e))?
        .transformed(transform);
    // Only cloth lays anything out on the UVs: a diffuse material takes a mesh without them.
    if mesh.uvs.is_empty() && matches!(materials[material], Material::Cloth { .. }) {
        return Err(err(format!(
            "material `{}` is cloth, which needs UVs to lay out the weave, and {} has none",
            clip(&material_name),
            mesh_file.as_deref().unwrap_or("the mesh")
        ))
        .caused_by(crate::mesh::MeshError::NoUvs));
    }
    let reach = limits::COORDINATE.max as f32;
    if let Some(p) = mesh
        .positions
        .iter()
        .find(|p| !(p.is_finite() && p.abs().max_element() <= reach))
    {
        return Err(err(format!(
            "a vertex lands at [{:e}, {:e}, {:e}] m, past the ±{reach:e} m every coordinate must lie in",
            p.x, p.y, p.z
        )));
    }
    Ok(Object { mesh, material })
}
