//! Scenes in TOML (see `docs/scene-format.md` for every key, with examples).
//!
//! Unknown keys and wrong types are errors from the TOML reader, which names the key, the
//! line and the column. Values that parse but cannot be used (a NaN, a negative size, a file
//! that is not there, a material no object names) are errors that name the file, the line of
//! the table they are in, and the key. Relative paths resolve against the scene file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_weave::{Weave, WeaveOptions};
use glam::{Affine3A, Quat, Vec2, Vec3};
use serde::Deserialize;
use toml::Spanned;

use crate::integrator::Settings;
use crate::mesh::Mesh;
use crate::scene::{Camera, Light, Material, Object, Scene};

/// Why a scene cannot be loaded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// 1-based line (0 when the problem has none).
    pub line: usize,
    /// The problem, naming the key.
    pub message: String,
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

impl std::error::Error for SceneError {}

/// A colour: three numbers, or one for grey.
#[derive(Deserialize, Clone, Copy, Debug)]
#[serde(untagged)]
enum Color {
    Grey(f32),
    Rgb([f32; 3]),
}

impl Color {
    fn rgb(self) -> Rgb {
        match self {
            Color::Grey(g) => Rgb::splat(g),
            Color::Rgb(c) => Rgb::from(c),
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RenderDef {
    width: Option<usize>,
    height: Option<usize>,
    spp: Option<usize>,
    max_depth: Option<usize>,
    seed: Option<u64>,
    /// `"box"` (default) or `"gaussian"`.
    filter: Option<FilterDef>,
    /// The Gaussian's standard deviation in pixels (default 0.5).
    filter_sigma: Option<f32>,
    /// Level of detail from ray footprints (default true).
    lod: Option<bool>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum FilterDef {
    Box,
    Gaussian,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    position: [f32; 3],
    look_at: [f32; 3],
    #[serde(default = "default_up")]
    up: [f32; 3],
    #[serde(default = "default_fov")]
    fov: f32,
    /// Which extent of the image `fov` spans: `"y"` (vertical, the default) or `"x"`.
    #[serde(default)]
    fov_axis: FovAxis,
}

#[derive(Deserialize, Debug, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum FovAxis {
    X,
    #[default]
    Y,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

fn default_fov() -> f32 {
    40.0
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct BackgroundDef {
    radiance: Option<Color>,
    /// An equirectangular EXR (+y up), scaled by `radiance` (default 1).
    map: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum LightDef {
    Point {
        position: [f32; 3],
        intensity: Color,
    },
    Spot {
        position: [f32; 3],
        look_at: [f32; 3],
        intensity: Color,
        #[serde(default = "default_inner")]
        inner_deg: f32,
        #[serde(default = "default_outer")]
        outer_deg: f32,
    },
    Directional {
        /// Direction towards the light.
        direction: [f32; 3],
        irradiance: Color,
    },
    Rect {
        corner: [f32; 3],
        edge_u: [f32; 3],
        edge_v: [f32; 3],
        radiance: Color,
    },
}

fn default_inner() -> f32 {
    20.0
}

fn default_outer() -> f32 {
    30.0
}

#[derive(Deserialize, Debug)]
#[serde(untagged)]
enum Scale2 {
    Same(f32),
    Each([f32; 2]),
}

#[derive(Deserialize, Debug)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum MaterialDef {
    Diffuse {
        name: String,
        reflectance: Color,
        #[serde(default)]
        transmittance: Option<Color>,
        /// The share of light that does not pass straight through (default 1, opaque).
        opacity: Option<f32>,
    },
    Cloth {
        name: String,
        /// A WIF file, relative to the scene.
        wif: Option<String>,
        /// Or the WIF text itself.
        draft: Option<String>,
        /// Millimetres of fabric per UV unit.
        mm_per_uv: Option<Scale2>,
        /// Or repeats of the draft per UV unit.
        repeats_per_uv: Option<Scale2>,
        /// Thread spacing for drafts that give none, mm.
        spacing_mm: Option<f32>,
        /// Cloth parameters by name (see the cloth crate's table).
        #[serde(default)]
        params: toml::Table,
    },
}

#[derive(Deserialize, Debug)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
enum ShapeDef {
    Plane {
        #[serde(default = "one")]
        width: f32,
        #[serde(default = "one")]
        height: f32,
    },
    Sphere {
        #[serde(default = "one")]
        radius: f32,
        #[serde(default = "segments")]
        segments: u32,
    },
    Mesh {
        /// A Wavefront OBJ file, relative to the scene.
        file: String,
    },
    Drape {
        #[serde(default = "one")]
        width: f32,
        #[serde(default = "one")]
        height: f32,
        #[serde(default = "folds")]
        folds: f32,
        #[serde(default = "depth")]
        depth: f32,
        #[serde(default)]
        curl: f32,
        #[serde(default = "resolution")]
        resolution: u32,
    },
}

fn one() -> f32 {
    1.0
}
fn segments() -> u32 {
    48
}
fn folds() -> f32 {
    3.0
}
fn depth() -> f32 {
    0.1
}
fn resolution() -> u32 {
    120
}

/// No `deny_unknown_fields` here: serde cannot combine it with `flatten`. The shape's own
/// `deny_unknown_fields` receives every key the object does not take, so unknown keys are
/// still errors.
#[derive(Deserialize, Debug)]
struct ObjectDef {
    material: String,
    #[serde(flatten)]
    shape: ShapeDef,
    #[serde(default)]
    translate: [f32; 3],
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    rotate: [f32; 3],
    #[serde(default = "one")]
    scale: f32,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SceneDef {
    #[serde(default)]
    render: RenderDef,
    camera: Spanned<CameraDef>,
    #[serde(default)]
    background: BackgroundDef,
    #[serde(default, rename = "light")]
    lights: Vec<Spanned<LightDef>>,
    #[serde(default, rename = "material")]
    materials: Vec<Spanned<MaterialDef>>,
    #[serde(default, rename = "object")]
    objects: Vec<Spanned<ObjectDef>>,
}

/// A scene file read: the scene and its render settings.
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// Settings from the file's `[render]` table, over the defaults.
    pub settings: Settings,
}

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn line_of(&self, span: std::ops::Range<usize>) -> usize {
        1 + self.text[..span.start.min(self.text.len())]
            .bytes()
            .filter(|&b| b == b'\n')
            .count()
    }

    fn err(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError {
            path: self.path.to_path_buf(),
            line: self.line_of(span),
            message: message.into(),
        }
    }
}

fn finite3(v: [f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn color_ok(c: Color) -> bool {
    let v = c.rgb();
    v.is_finite() && v.min_element() >= 0.0
}

/// Read a scene file. `aspect_override` replaces the aspect of the file's image size.
pub fn load_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        path: path.to_path_buf(),
        line: 0,
        message: format!("cannot read: {e}"),
    })?;
    parse_scene(&text, path)
}

/// Read a scene from text; `path` names it in errors and anchors its relative paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<LoadedScene, SceneError> {
    let ctx = Ctx { path, text };
    let def: SceneDef = toml::from_str(text).map_err(|e| SceneError {
        path: path.to_path_buf(),
        line: e.span().map_or(0, |s| ctx.line_of(s)),
        message: e.message().trim().to_string(),
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let defaults = Settings::default();
    let r = &def.render;
    let settings = Settings {
        width: r.width.unwrap_or(defaults.width),
        height: r.height.unwrap_or(defaults.height),
        spp: r.spp.unwrap_or(defaults.spp),
        max_depth: r.max_depth.unwrap_or(defaults.max_depth),
        seed: r.seed.unwrap_or(defaults.seed),
        lod: r.lod.unwrap_or(defaults.lod),
        filter: match r.filter {
            Some(FilterDef::Gaussian) => {
                let sigma = r.filter_sigma.unwrap_or(0.5);
                if !(sigma.is_finite() && sigma > 0.0 && sigma <= 4.0) {
                    return Err(SceneError {
                        path: path.to_path_buf(),
                        line: 0,
                        message: format!("render.filter_sigma = {sigma}: must be in (0, 4] pixels"),
                    });
                }
                crate::integrator::Filter::Gaussian { sigma }
            }
            _ => crate::integrator::Filter::Box,
        },
    };
    for (key, v, lo, hi) in [
        ("render.width", settings.width, 1, 16384),
        ("render.height", settings.height, 1, 16384),
        ("render.spp", settings.spp, 1, 1 << 16),
        ("render.max_depth", settings.max_depth, 1, 64),
    ] {
        if v < lo || v > hi {
            return Err(SceneError {
                path: path.to_path_buf(),
                line: 0,
                message: format!("{key} = {v}: must be {lo} to {hi}"),
            });
        }
    }

    let cam_span = def.camera.span();
    let cam = def.camera.into_inner();
    if !finite3(cam.position) || !finite3(cam.look_at) || !finite3(cam.up) {
        return Err(ctx.err(
            cam_span,
            "camera: position, look_at and up must be finite numbers",
        ));
    }
    if !(cam.fov > 0.0 && cam.fov < 179.0) {
        return Err(ctx.err(
            cam_span,
            format!(
                "camera.fov = {}: must be between 0 and 179 degrees",
                cam.fov
            ),
        ));
    }
    if Vec3::from(cam.position) == Vec3::from(cam.look_at) {
        return Err(ctx.err(cam_span, "camera: position and look_at are the same point"));
    }
    let aspect = settings.width as f32 / settings.height as f32;
    let fov_y = match cam.fov_axis {
        FovAxis::Y => cam.fov,
        FovAxis::X => {
            2.0 * ((0.5 * cam.fov.to_radians()).tan() / aspect)
                .atan()
                .to_degrees()
        }
    };
    let camera = Camera::look_at(
        cam.position.into(),
        cam.look_at.into(),
        cam.up.into(),
        fov_y,
        aspect,
    );

    let environment = match def.background.radiance {
        Some(c) if !color_ok(c) => {
            return Err(SceneError {
                path: path.to_path_buf(),
                line: 0,
                message: "background.radiance: must be finite and non-negative".into(),
            });
        }
        Some(c) => c.rgb(),
        None if def.background.map.is_some() => Rgb::ONE,
        None => Rgb::ZERO,
    };
    let environment_map = match &def.background.map {
        Some(file) => Some(Arc::new(
            crate::envmap::EnvMap::load(&base.join(file)).map_err(|e| SceneError {
                path: path.to_path_buf(),
                line: 0,
                message: format!("background.map = {file:?}: {e}"),
            })?,
        )),
        None => None,
    };

    let mut lights = Vec::new();
    for l in def.lights {
        let span = l.span();
        let bad = |what: &str| ctx.err(span.clone(), format!("light: {what}"));
        lights.push(match l.into_inner() {
            LightDef::Point { position, intensity } => {
                if !finite3(position) || !color_ok(intensity) {
                    return Err(bad("position and intensity must be finite, intensity non-negative"));
                }
                Light::Point { position: position.into(), intensity: intensity.rgb() }
            }
            LightDef::Spot { position, look_at, intensity, inner_deg, outer_deg } => {
                if !finite3(position) || !finite3(look_at) || !color_ok(intensity) {
                    return Err(bad("position, look_at and intensity must be finite"));
                }
                if !(0.0 < inner_deg && inner_deg <= outer_deg && outer_deg < 90.0) {
                    return Err(bad("inner_deg and outer_deg must satisfy 0 < inner ≤ outer < 90"));
                }
                Light::Spot {
                    position: position.into(),
                    direction: (Vec3::from(look_at) - Vec3::from(position)).normalize_or(Vec3::NEG_Z),
                    intensity: intensity.rgb(),
                    cos_inner: inner_deg.to_radians().cos(),
                    cos_outer: outer_deg.to_radians().cos(),
                }
            }
            LightDef::Directional { direction, irradiance } => {
                if !finite3(direction) || Vec3::from(direction).length() == 0.0 || !color_ok(irradiance) {
                    return Err(bad("direction must be a non-zero finite vector, irradiance non-negative"));
                }
                Light::Directional { direction: Vec3::from(direction).normalize(), irradiance: irradiance.rgb() }
            }
            LightDef::Rect { corner, edge_u, edge_v, radiance } => {
                let area = Vec3::from(edge_u).cross(Vec3::from(edge_v)).length();
                if !finite3(corner) || !finite3(edge_u) || !finite3(edge_v) || !area.is_finite() || area <= 0.0 || !color_ok(radiance) {
                    return Err(bad("corner and edges must be finite with edges not parallel, radiance non-negative"));
                }
                Light::Rect { corner: corner.into(), edge_u: edge_u.into(), edge_v: edge_v.into(), radiance: radiance.rgb() }
            }
        });
    }

    let mut materials = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    for m in def.materials {
        let span = m.span();
        let def = m.into_inner();
        let (name, material) = match def {
            MaterialDef::Diffuse {
                name,
                reflectance,
                transmittance,
                opacity,
            } => {
                let t = transmittance.map_or(Rgb::ZERO, Color::rgb);
                let r = reflectance.rgb();
                if !color_ok(reflectance)
                    || !t.is_finite()
                    || t.min_element() < 0.0
                    || (r + t).max_element() > 1.0
                {
                    return Err(ctx.err(span, format!("material `{name}`: reflectance and transmittance must be non-negative and sum to at most 1")));
                }
                let opacity = opacity.unwrap_or(1.0);
                if !(0.0..=1.0).contains(&opacity) {
                    return Err(ctx.err(
                        span,
                        format!("material `{name}`: opacity = {opacity}: must be in [0, 1]"),
                    ));
                }
                (
                    name,
                    Material::Diffuse(Diffuse {
                        reflectance: r,
                        transmittance: t,
                        opacity,
                    }),
                )
            }
            MaterialDef::Cloth {
                name,
                wif,
                draft,
                mm_per_uv,
                repeats_per_uv,
                spacing_mm,
                params,
            } => {
                let e = |m: String| ctx.err(span.clone(), format!("material `{name}`: {m}"));
                let limits = drawloom_wif::Limits::default();
                let read = match (wif, draft) {
                    (Some(file), None) => {
                        let p = base.join(&file);
                        drawloom_wif::read_file(&p, &limits)
                            .map_err(|err| e(format!("wif = {file:?}: {err}")))?
                    }
                    (None, Some(text)) => drawloom_wif::read_str(&text, &limits)
                        .map_err(|err| e(format!("draft: {err}")))?,
                    _ => {
                        return Err(e(
                            "give exactly one of `wif` (a file) and `draft` (WIF text)".into(),
                        ));
                    }
                };
                let mut options = WeaveOptions::default();
                if let Some(s) = spacing_mm {
                    if !(s.is_finite() && s > 0.0) {
                        return Err(e(format!("spacing_mm = {s}: must be positive")));
                    }
                    options.default_spacing_mm = f64::from(s);
                }
                let weave = Weave::from_draft(&read.draft, &options);
                let mut p = ClothParams::default();
                for (k, v) in &params {
                    let text = match v {
                        toml::Value::String(s) => s.clone(),
                        toml::Value::Integer(i) => i.to_string(),
                        toml::Value::Float(f) => f.to_string(),
                        other => {
                            return Err(e(format!(
                                "params.{k} = {other}: expected a number or a string"
                            )));
                        }
                    };
                    p.set(k, &text)
                        .map_err(|err| e(format!("params.{k}: {err}")))?;
                }
                p.validate().map_err(|err| e(format!("params: {err}")))?;
                let positive = |v: [f32; 2]| v.iter().all(|x| x.is_finite() && *x > 0.0);
                let scale = match (mm_per_uv, repeats_per_uv) {
                    (Some(s), None) => {
                        let v = match s {
                            Scale2::Same(x) => [x, x],
                            Scale2::Each(v) => v,
                        };
                        if !positive(v) {
                            return Err(e("mm_per_uv must be positive".into()));
                        }
                        Vec2::from(v)
                    }
                    (None, Some(s)) => {
                        let v = match s {
                            Scale2::Same(x) => [x, x],
                            Scale2::Each(v) => v,
                        };
                        if !positive(v) {
                            return Err(e("repeats_per_uv must be positive".into()));
                        }
                        Vec2::new(v[0] * weave.width_mm(), v[1] * weave.height_mm())
                    }
                    (None, None) => Vec2::new(weave.width_mm(), weave.height_mm()),
                    (Some(_), Some(_)) => {
                        return Err(e("give at most one of mm_per_uv and repeats_per_uv".into()));
                    }
                };
                let cloth = ClothMaterial::new(&weave, p).map_err(|err| e(err.to_string()))?;
                (
                    name,
                    Material::Cloth {
                        cloth: Arc::new(cloth),
                        mm_per_uv: scale,
                    },
                )
            }
        };
        if names.insert(name.clone(), materials.len()).is_some() {
            return Err(ctx.err(span, format!("material `{name}` is defined twice")));
        }
        materials.push(material);
    }

    let mut objects = Vec::new();
    for o in def.objects {
        let span = o.span();
        let def = o.into_inner();
        let e = |m: String| ctx.err(span.clone(), format!("object: {m}"));
        let Some(&material) = names.get(&def.material) else {
            return Err(e(format!(
                "material = {:?}: no [[material]] has that name",
                def.material
            )));
        };
        let size_ok = |x: f32| x.is_finite() && x > 0.0;
        let mesh = match def.shape {
            ShapeDef::Plane { width, height } => {
                if !size_ok(width) || !size_ok(height) {
                    return Err(e(format!(
                        "plane width = {width}, height = {height}: must be positive"
                    )));
                }
                Mesh::plane(width, height)
            }
            ShapeDef::Sphere { radius, segments } => {
                if !size_ok(radius) || !(4..=4096).contains(&segments) {
                    return Err(e(format!(
                        "sphere radius = {radius}, segments = {segments}: radius must be positive, segments 4 to 4096"
                    )));
                }
                Mesh::sphere(radius, segments)
            }
            ShapeDef::Mesh { file } => {
                let p = base.join(&file);
                let ext = p
                    .extension()
                    .map(|x| x.to_string_lossy().to_ascii_lowercase());
                let loaded = match ext.as_deref() {
                    Some("obj") => Mesh::load_obj(&p),
                    Some("gltf") | Some("glb") => Mesh::load_gltf(&p),
                    _ => return Err(e(format!("file = {file:?}: expected .obj, .gltf or .glb"))),
                };
                loaded.map_err(|err| e(format!("file = {file:?}: {err}")))?
            }
            ShapeDef::Drape {
                width,
                height,
                folds,
                depth,
                curl,
                resolution,
            } => {
                let ok = size_ok(width)
                    && size_ok(height)
                    && folds.is_finite()
                    && depth.is_finite()
                    && depth >= 0.0
                    && (0.0..=0.5).contains(&curl)
                    && (2..=4096).contains(&resolution);
                if !ok {
                    return Err(e("drape: width and height positive, depth ≥ 0, curl 0 to 0.5, resolution 2 to 4096".into()));
                }
                Mesh::drape_curled(width, height, folds, depth, curl, resolution)
            }
        };
        if !finite3(def.translate) || !finite3(def.rotate) || !size_ok(def.scale) {
            return Err(e(
                "translate and rotate must be finite, scale positive".into()
            ));
        }
        let [rx, ry, rz] = def.rotate.map(f32::to_radians);
        let transform = Affine3A::from_scale_rotation_translation(
            Vec3::splat(def.scale),
            Quat::from_rotation_z(rz) * Quat::from_rotation_y(ry) * Quat::from_rotation_x(rx),
            def.translate.into(),
        );
        let mesh = mesh
            .validated()
            .map_err(|err| e(err.to_string()))?
            .transformed(transform);
        objects.push(Object { mesh, material });
    }
    if objects.is_empty() {
        return Err(SceneError {
            path: path.to_path_buf(),
            line: 0,
            message: "the scene has no [[object]]".into(),
        });
    }
    let mut scene = Scene::new(camera, objects, materials, lights, environment);
    scene.environment_map = environment_map;
    Ok(LoadedScene { scene, settings })
}
