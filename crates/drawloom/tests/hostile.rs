//! The hostile suite: drawloom run as a hostile or careless user runs it, on every input
//! surface outside the WIF reader (scene files, OBJ, glTF and GLB, EXR maps, drafts through
//! scenes, flags, output paths, output streams, signals).
//!
//! Every case must end in one of two ways:
//!
//! - a clean error: a non-zero exit that is not a panic (101) nor a signal, no panic text, a
//!   message that names the file (or flag) and the problem, cut to a readable length, and
//!   no temporary file left behind;
//! - a correct image: exit 0, and the output decodes at the size asked for.
//!
//! Each case runs under a 4 GiB address-space limit and a time limit, so an allocation sized
//! from the input or a hang fails the case instead of the machine. The test prints how many
//! cases were tried and how many held.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What a case must end in.
enum Expect {
    /// A clean error whose message contains each of these (case-insensitive).
    Error(Vec<String>),
    /// Exit 0 and this PNG (relative to the case's folder) at this size.
    Image(String, u32, u32),
    /// Exit 0 (for outputs that are not images: `info`, `bsdf eval`).
    Success,
}

/// Extra set-up in a case's folder (FIFOs, symlinks, permissions).
type Setup = Box<dyn Fn(&Path) + Send + Sync>;

/// One case: files to lay out in a fresh folder, the arguments, what must happen.
struct Case {
    name: String,
    files: Vec<(String, Vec<u8>)>,
    args: Vec<String>,
    expect: Expect,
    setup: Option<Setup>,
    /// Where standard output goes.
    stdout: StdoutTo,
    stdin: Option<Vec<u8>>,
}

#[derive(Clone, Copy)]
enum StdoutTo {
    Null,
    /// A pipe whose reader has gone away.
    ClosedPipe,
    /// `/dev/full`.
    Full,
}

fn err(words: &[&str]) -> Expect {
    Expect::Error(words.iter().map(|s| s.to_string()).collect())
}

fn image(name: &str, w: u32, h: u32) -> Expect {
    Expect::Image(name.to_string(), w, h)
}

impl Case {
    fn new(name: impl Into<String>, args: &[&str], expect: Expect) -> Case {
        Case {
            name: name.into(),
            files: Vec::new(),
            args: args.iter().map(|s| s.to_string()).collect(),
            expect,
            setup: None,
            stdout: StdoutTo::Null,
            stdin: None,
        }
    }

    fn file(mut self, name: &str, bytes: impl Into<Vec<u8>>) -> Case {
        self.files.push((name.to_string(), bytes.into()));
        self
    }

    fn setup(mut self, f: impl Fn(&Path) + Send + Sync + 'static) -> Case {
        self.setup = Some(Box::new(f));
        self
    }

    fn stdout(mut self, to: StdoutTo) -> Case {
        self.stdout = to;
        self
    }

    fn stdin(mut self, bytes: Vec<u8>) -> Case {
        self.stdin = Some(bytes);
        self
    }
}

/// The base scene: 8 × 6 pixels, one sample, a grey plane under a directional light.
const SCENE: &str = r#"[render]
width = 8
height = 6
spp = 1
max_depth = 2

[camera]
position = [0, 0, 2]
look_at = [0, 0, 0]
up = [0, 1, 0]
fov = 40

[background]
radiance = 0.1

[[light]]
type = "directional"
direction = [0, 0, 1]
irradiance = 2

[[material]]
type = "diffuse"
name = "grey"
reflectance = 0.5

[[object]]
shape = "plane"
material = "grey"
width = 1
height = 1
"#;

const DRAFT: &str = "[WEAVING]\nShafts=2\nTreadles=0\nRising Shed=true\n[WARP]\nThreads=2\n[WEFT]\nThreads=2\n[THREADING]\n1=1\n2=2\n[LIFTPLAN]\n1=1\n2=2\n";

/// A scene case: `scene.toml` with `text`, rendered to `out.png`.
fn scene_case(name: impl Into<String>, text: &str, expect: Expect) -> Case {
    Case::new(name, &["render", "scene.toml", "-o", "out.png"], expect).file("scene.toml", text)
}

/// The base scene with its object replaced by `object` (a `[[object]]` table's keys).
fn with_object(object: &str) -> String {
    let cut = SCENE.find("[[object]]").unwrap();
    format!(
        "{}[[object]]\nmaterial = \"grey\"\n{object}\n",
        &SCENE[..cut]
    )
}

/// The base scene with one more table appended.
fn with_extra(extra: &str) -> String {
    format!("{SCENE}\n{extra}\n")
}

/// Replace the first `from` in the base scene.
fn replaced(from: &str, to: &str) -> String {
    assert!(SCENE.contains(from), "{from}");
    SCENE.replacen(from, to, 1)
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The binary data of a one-triangle mesh: positions (36 bytes), UVs (24), u16 indices (6 + 2).
fn triangle_bytes() -> Vec<u8> {
    let mut b = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        b.extend(v.to_le_bytes());
    }
    for v in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0] {
        b.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        b.extend(i.to_le_bytes());
    }
    b
}

/// A valid one-triangle glTF with its buffer as a data URI.
fn gltf() -> serde_json::Value {
    let data = triangle_bytes();
    serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": data.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&data))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24},
            {"buffer": 0, "byteOffset": 60, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    })
}

/// A GLB holding `json` and `bin`.
fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(&b);
    out
}

/// A mesh case: the base scene with `file` as its object's mesh.
fn mesh_case(name: impl Into<String>, file: &str, bytes: Vec<u8>, expect: Expect) -> Case {
    scene_case(
        name,
        &with_object(&format!("shape = \"mesh\"\nfile = \"{file}\"")),
        expect,
    )
    .file(file, bytes)
}

/// A glTF case: `edit` changes the valid triangle; the result must be `expect`.
fn gltf_case(name: &str, edit: impl Fn(&mut serde_json::Value), expect: Expect) -> Case {
    let mut g = gltf();
    edit(&mut g);
    mesh_case(
        format!("gltf: {name}"),
        "m.gltf",
        serde_json::to_vec(&g).unwrap(),
        expect,
    )
}

/// A quad OBJ with UVs.
const QUAD_OBJ: &str = "v -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";

/// An EXR of `w × h` with the given channels, each filled with `value`.
fn exr_bytes(w: usize, h: usize, rgb: bool, value: f32) -> Vec<u8> {
    use exr::prelude::*;
    let mut out = std::io::Cursor::new(Vec::new());
    if rgb {
        let image = Image::from_channels(
            (w, h),
            SpecificChannels::rgb(|_p: Vec2<usize>| (value, value, value)),
        );
        image.write().to_buffered(&mut out).unwrap();
    } else {
        let channel = AnyChannel::new("Y", FlatSamples::F32(vec![value; w * h]));
        let image = Image::from_layer(Layer::new(
            (w, h),
            LayerAttributes::named("luma"),
            Encoding::UNCOMPRESSED,
            AnyChannels::sort(vec![channel].into()),
        ));
        image.write().to_buffered(&mut out).unwrap();
    }
    out.into_inner()
}

/// An EXR whose header declares `w × h` (patched into a small valid file's windows).
fn exr_declaring(w: i32, h: i32) -> Vec<u8> {
    let mut b = exr_bytes(4, 2, true, 0.5);
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = b.windows(name.len()).position(|x| x == name).unwrap() + name.len() + 4;
        b[at + 8..at + 12].copy_from_slice(&(w - 1).to_le_bytes());
        b[at + 12..at + 16].copy_from_slice(&(h - 1).to_le_bytes());
    }
    b.truncate(b.len().min(300));
    b
}

/// A map case: the base scene with `sky.exr` as its background map.
fn map_case(name: &str, bytes: Vec<u8>, expect: Expect) -> Case {
    scene_case(
        format!("exr: {name}"),
        &replaced("radiance = 0.1", "map = \"sky.exr\""),
        expect,
    )
    .file("sky.exr", bytes)
}

/// A draft of `ends × picks` in plain weave.
fn big_wif(ends: usize, picks: usize) -> String {
    let mut s = format!(
        "[WIF]\nVersion=1.1\n[WEAVING]\nShafts=2\nTreadles=2\nRising Shed=true\n[WARP]\nThreads={ends}\n[WEFT]\nThreads={picks}\n[TIEUP]\n1=1\n2=2\n[THREADING]\n"
    );
    for i in 1..=ends {
        s += &format!("{i}={}\n", 1 + i % 2);
    }
    s += "[TREADLING]\n";
    for j in 1..=picks {
        s += &format!("{j}={}\n", 1 + j % 2);
    }
    s
}

#[cfg(unix)]
fn fifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
}

#[cfg(unix)]
fn symlink(target: &str, at: &Path) {
    std::os::unix::fs::symlink(target, at).unwrap();
}

/// Every scene key with a number, and values it must refuse.
fn scene_value_cases(cases: &mut Vec<Case>) {
    // (what to replace in the base scene, the key's name, a template with {} for the value)
    let scalar_keys: &[(&str, &str, &str)] = &[
        ("width = 8", "width", "width = {}"),
        ("height = 6", "height", "height = {}"),
        ("spp = 1", "spp", "spp = {}"),
        ("max_depth = 2", "max_depth", "max_depth = {}"),
        ("fov = 40", "fov", "fov = {}"),
        ("radiance = 0.1", "radiance", "radiance = {}"),
        ("irradiance = 2", "irradiance", "irradiance = {}"),
        ("reflectance = 0.5", "reflectance", "reflectance = {}"),
        ("width = 1\n", "width", "width = {}\n"),
    ];
    for (from, key, template) in scalar_keys {
        for bad in ["nan", "inf", "-1", "1e39", "\"x\"", "true", "[]", "-inf"] {
            let text = replaced(from, &template.replace("{}", bad));
            cases.push(scene_case(
                format!("scene: {key} = {bad}"),
                &text,
                err(&["scene.toml:", key]),
            ));
        }
    }
    let vector_keys: &[(&str, &str)] = &[
        ("position = [0, 0, 2]", "position"),
        ("look_at = [0, 0, 0]", "look_at"),
        ("up = [0, 1, 0]", "up"),
        ("direction = [0, 0, 1]", "direction"),
    ];
    for (from, key) in vector_keys {
        for bad in [
            "[0, 0, 2, 5]",
            "[0, 0, 2, 5, 6]",
            "[0, 0]",
            "[]",
            "[0, nan, 1]",
            "[0, 1e7, 1]",
            "[\"a\", 0, 1]",
            "3",
        ] {
            let text = replaced(from, &format!("{key} = {bad}"));
            cases.push(scene_case(
                format!("scene: {key} = {bad}"),
                &text,
                err(&["scene.toml:", key]),
            ));
        }
    }
    for (key, bad) in [
        ("translate", "[0, 0, 0, 1]"),
        ("translate", "[1e30, 0, 0]"),
        ("rotate", "[0, 0]"),
        ("rotate", "[0, 0, nan]"),
        ("scale", "0"),
        ("scale", "-1"),
        ("scale", "1e20"),
        ("scale", "\"big\""),
    ] {
        let text = with_object(&format!("shape = \"plane\"\n{key} = {bad}"));
        cases.push(scene_case(
            format!("scene: object {key} = {bad}"),
            &text,
            err(&["scene.toml:", key]),
        ));
    }
    for (shape, key, bad) in [
        ("sphere", "radius", "0"),
        ("sphere", "radius", "nan"),
        ("sphere", "segments", "3"),
        ("sphere", "segments", "4096"),
        ("sphere", "segments", "1.5"),
        ("drape", "resolution", "4096"),
        ("drape", "resolution", "1"),
        ("drape", "curl", "0.9"),
        ("drape", "depth", "-1"),
        ("drape", "folds", "inf"),
        ("plane", "height", "-2"),
    ] {
        let text = with_object(&format!("shape = \"{shape}\"\n{key} = {bad}"));
        cases.push(scene_case(
            format!("scene: {shape} {key} = {bad}"),
            &text,
            err(&["scene.toml:", key]),
        ));
    }
    for (key, bad) in [
        ("filter_sigma", "-3"),
        ("filter_sigma", "nan"),
        ("filter", "\"lanczos\""),
        ("lod", "\"maybe\""),
        ("seed", "-1"),
        ("seed", "1.5"),
    ] {
        let text = replaced("spp = 1", &format!("spp = 1\n{key} = {bad}"));
        cases.push(scene_case(
            format!("scene: render {key} = {bad}"),
            &text,
            err(&["scene.toml:", key]),
        ));
    }
    for (light, key) in [
        (
            "type = \"point\"\nposition = [0, 0, 1]\nintensity = -1",
            "intensity",
        ),
        (
            "type = \"point\"\nposition = [0, 0, 1, 1]\nintensity = 1",
            "position",
        ),
        ("type = \"point\"\nintensity = 1", "position"),
        (
            "type = \"spot\"\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\nintensity = 1\ninner_deg = 40\nouter_deg = 30",
            "inner_deg",
        ),
        (
            "type = \"spot\"\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\nintensity = 1\nouter_deg = 95",
            "outer_deg",
        ),
        (
            "type = \"spot\"\nposition = [0, 0, 1]\nlook_at = [0, 0, 1]\nintensity = 1",
            "look_at",
        ),
        (
            "type = \"directional\"\ndirection = [0, 0, 0]\nirradiance = 1",
            "direction",
        ),
        (
            "type = \"rect\"\ncorner = [0, 0, 1]\nedge_u = [1, 0, 0]\nedge_v = [2, 0, 0]\nradiance = 1",
            "edge",
        ),
        (
            "type = \"rect\"\ncorner = [0, 0, 1]\nedge_u = [1, 0, 0]\nedge_v = [0, 1, 0]\nradiance = 3e38",
            "radiance",
        ),
        ("type = \"laser\"\nposition = [0, 0, 1]", "type"),
        ("position = [0, 0, 1]", "type"),
        (
            "type = \"point\"\nposition = [0, 0, 1]\nintensity = 1\ncolour = 2",
            "colour",
        ),
    ] {
        let text = with_extra(&format!("[[light]]\n{light}"));
        cases.push(scene_case(
            format!("scene: light {}", light.replace('\n', "; ")),
            &text,
            err(&["scene.toml:", key]),
        ));
    }
    for (material, key) in [
        (
            "type = \"diffuse\"\nname = \"m\"\nreflectance = 0.8\ntransmittance = 0.5",
            "transmittance",
        ),
        (
            "type = \"diffuse\"\nname = \"m\"\nreflectance = 0.5\nopacity = 1.5",
            "opacity",
        ),
        (
            "type = \"diffuse\"\nname = \"m\"\nreflectance = [0.5, 0.5]",
            "reflectance",
        ),
        ("type = \"diffuse\"\nname = \"m\"", "reflectance"),
        ("type = \"diffuse\"\nreflectance = 0.5", "name"),
        ("type = \"velvet\"\nname = \"m\"", "type"),
        (
            "type = \"diffuse\"\nname = \"grey\"\nreflectance = 0.5",
            "twice",
        ),
        ("type = \"cloth\"\nname = \"c\"", "wif"),
        (
            "type = \"cloth\"\nname = \"c\"\nwif = \"none.wif\"",
            "none.wif",
        ),
        (
            "type = \"cloth\"\nname = \"c\"\ndraft = \"not a draft\"",
            "draft",
        ),
        (
            &format!("type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nmm_per_uv = -1"),
            "mm_per_uv",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nmm_per_uv = [1, 2, 3]"
            ),
            "mm_per_uv",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nmm_per_uv = 1\nrepeats_per_uv = 1"
            ),
            "repeats_per_uv",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ glow = 1 }}"
            ),
            "glow",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ tau = -3 }}"
            ),
            "tau",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ tau = [1] }}"
            ),
            "tau",
        ),
        (
            &format!("type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nspacing_mm = 0"),
            "spacing_mm",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ warp = \"mohair\" }}"
            ),
            "mohair",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ weft = {{ seed = 1 }} }}"
            ),
            "weft.seed",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ warp.tau = -1 }}"
            ),
            "warp.tau",
        ),
        (
            &format!(
                "type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = {{ yarn = 3 }}"
            ),
            "yarn",
        ),
        (
            &format!("type = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nparams = 3"),
            "params",
        ),
    ] {
        let text = with_extra(&format!("[[material]]\n{material}"));
        cases.push(scene_case(
            format!("scene: material {}", clip(&material.replace('\n', "; "))),
            &text,
            err(&["scene.toml:", key]),
        ));
    }
}

fn clip(s: &str) -> String {
    s.chars().take(60).collect()
}

/// Structural mistakes in scene files.
fn scene_structure_cases(cases: &mut Vec<Case>) {
    for (name, text, word) in [
        ("empty file", String::new(), "camera"),
        ("only a comment", "# nothing\n".to_string(), "camera"),
        (
            "no objects",
            SCENE[..SCENE.find("[[object]]").unwrap()].to_string(),
            "object",
        ),
        (
            "not TOML",
            "this is not = = toml\n".to_string(),
            "scene.toml:1",
        ),
        ("unclosed table", "[camera\n".to_string(), "scene.toml:1"),
        (
            "camera twice",
            format!("{SCENE}\n[camera]\nposition = [0, 0, 1]\n"),
            "scene.toml:",
        ),
        (
            "camera as array",
            SCENE.replace("[camera]", "[[camera]]"),
            "camera",
        ),
        (
            "light as a table",
            SCENE.replace("[[light]]", "[light]"),
            "light",
        ),
        (
            "object as a number",
            format!("object = 3\n{SCENE}"),
            "object",
        ),
        (
            "unknown top-level key",
            format!("zoom = 3\n{SCENE}"),
            "zoom",
        ),
        ("unknown table", format!("{SCENE}\n[lens]\nf = 2\n"), "lens"),
        (
            "unknown render key",
            replaced("spp = 1", "spp = 1\nquality = 9"),
            "quality",
        ),
        (
            "unknown camera key",
            replaced("fov = 40", "fov = 40\nzoom = 2"),
            "zoom",
        ),
        (
            "unknown background key",
            replaced("radiance = 0.1", "radiance = 0.1\nsun = 1"),
            "sun",
        ),
        (
            "unknown material key",
            replaced("reflectance = 0.5", "reflectance = 0.5\nshine = 1"),
            "shine",
        ),
        (
            "unknown object key",
            replaced("height = 1\n", "height = 1\ncolor = 1\n"),
            "color",
        ),
        ("unknown shape", with_object("shape = \"teapot\""), "teapot"),
        ("missing shape", with_object("width = 1"), "shape"),
        (
            "missing material",
            SCENE.replace("material = \"grey\"\n", ""),
            "material",
        ),
        (
            "material nobody defined",
            SCENE.replace("material = \"grey\"", "material = \"silk\""),
            "silk",
        ),
        (
            "camera at its target",
            replaced("look_at = [0, 0, 0]", "look_at = [0, 0, 2]"),
            "look_at",
        ),
        (
            "up along the view",
            replaced("up = [0, 1, 0]", "up = [0, 0, 1]"),
            "up",
        ),
        (
            "image over the pixel cap",
            replaced("width = 8\nheight = 6", "width = 16384\nheight = 16384"),
            "DRAWLOOM_MAX_PIXELS",
        ),
        (
            "mesh without a file",
            with_object("shape = \"mesh\""),
            "file",
        ),
        (
            "mesh of an unknown kind",
            with_object("shape = \"mesh\"\nfile = \"m.stl\""),
            "m.stl",
        ),
        (
            "missing mesh",
            with_object("shape = \"mesh\"\nfile = \"none.obj\""),
            "none.obj",
        ),
        (
            "missing map",
            replaced("radiance = 0.1", "map = \"none.exr\""),
            "none.exr",
        ),
        (
            "map as a number",
            replaced("radiance = 0.1", "map = 3"),
            "map",
        ),
        (
            "a date for a number",
            replaced("spp = 1", "spp = 1979-05-27"),
            "spp",
        ),
        (
            "integer overflow",
            replaced("spp = 1", "spp = 99999999999999999999"),
            "scene.toml:",
        ),
        (
            "a 10 MB unknown key",
            format!("{}{SCENE}", "k".repeat(10 << 20) + " = 1\n"),
            "unknown key",
        ),
        (
            "a 1 MB string value",
            replaced(
                "name = \"grey\"",
                &format!("name = \"{}\"", "g".repeat(1 << 20)),
            ),
            "grey",
        ),
    ] {
        cases.push(scene_case(
            format!("scene: {name}"),
            &text,
            err(&["scene.toml", word]),
        ));
    }
    cases.push(
        Case::new(
            "scene: not UTF-8",
            &["render", "scene.toml", "-o", "out.png"],
            err(&["scene.toml", "UTF-8"]),
        )
        .file("scene.toml", b"[render]\nwidth = \xff\xfe\n".to_vec()),
    );
    cases.push(
        Case::new(
            "scene: binary garbage",
            &["render", "scene.toml", "-o", "out.png"],
            err(&["scene.toml"]),
        )
        .file(
            "scene.toml",
            (0..4096u32)
                .map(|i| ((i * 2654435761u32) >> 24) as u8)
                .collect::<Vec<u8>>(),
        ),
    );
    cases.push(
        Case::new(
            "scene: named .txt",
            &["render", "scene.txt", "-o", "out.png"],
            err(&["scene.txt", ".toml"]),
        )
        .file("scene.txt", SCENE),
    );
    cases.push(
        Case::new(
            "scene: a folder",
            &["render", "d.toml", "-o", "out.png"],
            err(&["d.toml", "folder"]),
        )
        .setup(|d| std::fs::create_dir(d.join("d.toml")).unwrap()),
    );
    #[cfg(unix)]
    {
        cases.push(
            Case::new(
                "scene: a FIFO",
                &["render", "f.toml", "-o", "out.png"],
                err(&["f.toml", "FIFO"]),
            )
            .setup(|d| fifo(&d.join("f.toml"))),
        );
        cases.push(
            Case::new(
                "scene: /dev/zero",
                &["render", "z.toml", "-o", "out.png"],
                err(&["z.toml", "device"]),
            )
            .setup(|d| symlink("/dev/zero", &d.join("z.toml"))),
        );
        cases.push(
            Case::new(
                "scene: over its size cap",
                &["render", "big.toml", "-o", "out.png"],
                err(&["big.toml", "limit"]),
            )
            .setup(|d| {
                let f = std::fs::File::create(d.join("big.toml")).unwrap();
                f.set_len(100 << 20).unwrap();
            }),
        );
    }
    // What must render.
    cases.push(scene_case(
        "scene: the base scene renders",
        SCENE,
        image("out.png", 8, 6),
    ));
    cases.push(scene_case(
        "scene: every light type renders",
        &with_extra("[[light]]\ntype = \"point\"\nposition = [0, 0, 1]\nintensity = 1\n[[light]]\ntype = \"spot\"\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\nintensity = [1, 2, 3]\n[[light]]\ntype = \"rect\"\ncorner = [-1, -1, 1]\nedge_u = [2, 0, 0]\nedge_v = [0, 2, 0]\nradiance = 1e11"),
        image("out.png", 8, 6),
    ));
    cases.push(scene_case(
        "scene: shapes render",
        &format!("{}\n[[object]]\nmaterial = \"grey\"\nshape = \"sphere\"\nsegments = 8\nradius = 0.2\n[[object]]\nmaterial = \"grey\"\nshape = \"drape\"\nresolution = 4\ntranslate = [0, 0, -1]\nrotate = [10, 20, 30]\nscale = 0.5\n", SCENE),
        image("out.png", 8, 6),
    ));
    let mut many = SCENE.to_string();
    for k in 0..20_000 {
        many += &format!(
            "[[light]]\ntype = \"point\"\nposition = [{}, 1, 1]\nintensity = 0.001\n",
            k as f32 * 1e-3
        );
    }
    cases.push(scene_case(
        "scene: 20,000 lights render",
        &many,
        image("out.png", 8, 6),
    ));
    cases.push(scene_case(
        "scene: a cloth from inline WIF text renders",
        &with_extra(&format!("[[material]]\ntype = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{DRAFT}\"\"\"\nmm_per_uv = 20\n[[object]]\nmaterial = \"c\"\nshape = \"plane\"\ntranslate = [0, 0, 0.1]\nwidth = 0.5\nheight = 0.5")),
        image("out.png", 8, 6),
    ));
}

/// OBJ files.
fn obj_cases(cases: &mut Vec<Case>) {
    cases.push(mesh_case(
        "obj: a quad renders",
        "m.obj",
        QUAD_OBJ.into(),
        image("out.png", 8, 6),
    ));
    cases.push(mesh_case(
        "obj: empty",
        "m.obj",
        Vec::new(),
        err(&["m.obj", "no faces"]),
    ));
    cases.push(mesh_case(
        "obj: a text file",
        "m.obj",
        b"Dear weaver,\nthis is a letter.\n".to_vec(),
        err(&["m.obj"]),
    ));
    cases.push(mesh_case(
        "obj: a PLY",
        "m.obj",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0 0 0\n".to_vec(),
        err(&["m.obj"]),
    ));
    cases.push(mesh_case(
        "obj: binary bytes",
        "m.obj",
        (0..2048u32).map(|i| (i * 40503) as u8).collect(),
        err(&["m.obj"]),
    ));
    // A mesh without UVs: a diffuse material takes it; cloth, which needs them, refuses it.
    cases.push(mesh_case(
        "obj: without UVs, diffuse",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
        image("out.png", 8, 6),
    ));
    cases.push(
        scene_case(
            "obj: without UVs, cloth",
            &format!(
                "{}\n[[material]]\ntype = \"cloth\"\nname = \"c\"\ndraft = \"\"\"{}\"\"\"\n\
                 [[object]]\nmaterial = \"c\"\nshape = \"mesh\"\nfile = \"m.obj\"\n",
                SCENE,
                "[WEAVING]\nShafts=2\nTreadles=0\nRising Shed=true\n[WARP]\nThreads=2\n\
                 [WEFT]\nThreads=2\n[THREADING]\n1=1\n2=2\n[LIFTPLAN]\n1=1\n2=2\n"
            ),
            err(&["m.obj", "UV", "cloth"]),
        )
        .file("m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()),
    );
    cases.push(mesh_case(
        "obj: a face past the vertices",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 9/1\n".to_vec(),
        err(&["m.obj"]),
    ));
    cases.push(mesh_case(
        "obj: a huge face index",
        "m.obj",
        b"v 0 0 0\nvt 0 0\nf 1/1 1/1 4000000000/1\n".to_vec(),
        err(&["m.obj"]),
    ));
    cases.push(mesh_case(
        "obj: NaN coordinates",
        "m.obj",
        QUAD_OBJ.replace("v 0.5 0.5 0", "v nan 0.5 0").into(),
        err(&["m.obj"]),
    ));
    cases.push(mesh_case(
        "obj: coordinates of 1e30 m",
        "m.obj",
        QUAD_OBJ.replace("v 0.5 0.5 0", "v 1e30 0.5 0").into(),
        err(&["scene.toml", "1e6"]),
    ));
    cases.push(mesh_case(
        "obj: a bad number",
        "m.obj",
        QUAD_OBJ.replace("v 0.5 0.5 0", "v 0.5 x 0").into(),
        err(&["m.obj"]),
    ));
    cases.push(mesh_case(
        "obj: mtllib of a missing file is not read",
        "m.obj",
        format!("mtllib none.mtl\nusemtl x\n{QUAD_OBJ}").into(),
        image("out.png", 8, 6),
    ));
    #[cfg(unix)]
    {
        cases.push(
            mesh_case(
                "obj: mtllib of a FIFO is not opened",
                "m.obj",
                format!("mtllib f.mtl\n{QUAD_OBJ}").into(),
                image("out.png", 8, 6),
            )
            .setup(|d| fifo(&d.join("f.mtl"))),
        );
        cases.push(mesh_case(
            "obj: mtllib of /dev/zero is not read",
            "m.obj",
            format!("mtllib /dev/zero\n{QUAD_OBJ}").into(),
            image("out.png", 8, 6),
        ));
        cases.push(
            scene_case(
                "obj: a FIFO",
                &with_object("shape = \"mesh\"\nfile = \"f.obj\""),
                err(&["f.obj", "FIFO"]),
            )
            .setup(|d| fifo(&d.join("f.obj"))),
        );
        cases.push(
            scene_case(
                "obj: /dev/zero",
                &with_object("shape = \"mesh\"\nfile = \"z.obj\""),
                err(&["z.obj", "device"]),
            )
            .setup(|d| symlink("/dev/zero", &d.join("z.obj"))),
        );
        cases.push(
            scene_case(
                "obj: a folder",
                &with_object("shape = \"mesh\"\nfile = \"d.obj\""),
                err(&["d.obj", "folder"]),
            )
            .setup(|d| std::fs::create_dir(d.join("d.obj")).unwrap()),
        );
    }
}

/// glTF and GLB files.
fn gltf_cases(cases: &mut Vec<Case>) {
    use serde_json::json;
    cases.push(gltf_case(
        "a valid triangle renders",
        |_| {},
        image("out.png", 8, 6),
    ));
    cases.push(gltf_case(
        "a triangle strip renders",
        |g| g["meshes"][0]["primitives"][0]["mode"] = json!(5),
        image("out.png", 8, 6),
    ));
    cases.push(gltf_case(
        "a byteStride smaller than the element",
        |g| g["bufferViews"][0]["byteStride"] = json!(4),
        err(&["m.gltf", "byteStride"]),
    ));
    cases.push(gltf_case(
        "a byteStride past 252",
        |g| g["bufferViews"][0]["byteStride"] = json!(256),
        err(&["m.gltf", "byteStride"]),
    ));
    cases.push(gltf_case(
        "an attribute naming a missing accessor",
        |g| g["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(9),
        err(&["m.gltf", "accessor 9"]),
    ));
    cases.push(gltf_case(
        "UVs naming a missing accessor",
        |g| g["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(99),
        err(&["m.gltf", "accessor 99"]),
    ));
    cases.push(gltf_case(
        "FLOAT indices",
        |g| g["accessors"][2]["componentType"] = json!(5126),
        err(&["m.gltf", "FLOAT"]),
    ));
    cases.push(gltf_case(
        "VEC2 positions",
        |g| g["accessors"][0]["type"] = json!("VEC2"),
        err(&["m.gltf", "POSITION"]),
    ));
    cases.push(gltf_case(
        "an unknown component type",
        |g| g["accessors"][0]["componentType"] = json!(1),
        err(&["m.gltf"]),
    ));
    cases.push(gltf_case("a sparse accessor of count 1e9", |g| {
        g["accessors"][0] = json!({"componentType": 5126, "count": 1_000_000_000u64, "type": "VEC3",
            "sparse": {"count": 1_000_000_000u64, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}}});
    }, err(&["m.gltf"])));
    cases.push(gltf_case("a sparse accessor without a view", |g| {
        g["accessors"][0] = json!({"componentType": 5126, "count": 3, "type": "VEC3",
            "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}}});
    }, image("out.png", 8, 6)));
    cases.push(gltf_case("sparse indices past the accessor", |g| {
        g["accessors"][1] = json!({"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2",
            "sparse": {"count": 3, "indices": {"bufferView": 0, "byteOffset": 12, "componentType": 5125}, "values": {"bufferView": 1}}});
    }, err(&["m.gltf", "sparse"])));
    cases.push(gltf_case(
        "nodes reused as children",
        |g| {
            let mut nodes = vec![json!({"mesh": 0})];
            for k in 1..40 {
                nodes.push(json!({"children": [k - 1, k - 1, k - 1]}));
            }
            g["nodes"] = json!(nodes);
            g["scenes"][0]["nodes"] = json!([39]);
        },
        err(&["m.gltf"]),
    ));
    cases.push(gltf_case(
        "a node that is its own child",
        |g| g["nodes"][0]["children"] = json!([0]),
        err(&["m.gltf", "cycle"]),
    ));
    cases.push(gltf_case(
        "a child that does not exist",
        |g| g["nodes"][0]["children"] = json!([7]),
        err(&["m.gltf", "node 7"]),
    ));
    cases.push(gltf_case(
        "a scene naming a missing node",
        |g| g["scenes"][0]["nodes"] = json!([5]),
        err(&["m.gltf", "node 5"]),
    ));
    cases.push(gltf_case(
        "a node naming a missing mesh",
        |g| g["nodes"][0]["mesh"] = json!(3),
        err(&["m.gltf", "mesh 3"]),
    ));
    cases.push(gltf_case(
        "no scenes",
        |g| {
            g["scenes"] = json!([]);
            g.as_object_mut().unwrap().remove("scene");
        },
        err(&["m.gltf", "scene"]),
    ));
    cases.push(gltf_case(
        "a default scene that does not exist",
        |g| g["scene"] = json!(4),
        err(&["m.gltf", "scene"]),
    ));
    cases.push(gltf_case(
        "an index accessor running past its view",
        |g| g["accessors"][2]["count"] = json!(6),
        err(&["m.gltf", "bufferView"]),
    ));
    cases.push(gltf_case(
        "a position accessor running past its view",
        |g| g["accessors"][0]["count"] = json!(300),
        err(&["m.gltf", "bufferView"]),
    ));
    cases.push(gltf_case(
        "a view running past its buffer",
        |g| g["bufferViews"][0]["byteLength"] = json!(3600),
        err(&["m.gltf", "buffer"]),
    ));
    cases.push(gltf_case(
        "a buffer shorter than it says",
        |g| g["buffers"][0]["byteLength"] = json!(1 << 20),
        err(&["m.gltf", "buffer 0"]),
    ));
    cases.push(gltf_case(
        "a view of a missing buffer",
        |g| g["bufferViews"][0]["buffer"] = json!(2),
        err(&["m.gltf", "buffer 2"]),
    ));
    cases.push(gltf_case(
        "an accessor of a missing view",
        |g| g["accessors"][0]["bufferView"] = json!(8),
        err(&["m.gltf", "bufferView 8"]),
    ));
    cases.push(gltf_case(
        "an index past the vertices",
        |g| {
            let mut d = triangle_bytes();
            d[64..66].copy_from_slice(&9u16.to_le_bytes());
            g["buffers"][0]["uri"] = json!(format!(
                "data:application/octet-stream;base64,{}",
                base64(&d)
            ));
        },
        err(&["m.gltf", "index 9"]),
    ));
    cases.push(gltf_case(
        "indices that make no whole triangle",
        |g| g["accessors"][2]["count"] = json!(2),
        err(&["m.gltf", "triangles"]),
    ));
    cases.push(gltf_case(
        "UVs of another count",
        |g| g["accessors"][1]["count"] = json!(2),
        err(&["m.gltf", "TEXCOORD_0"]),
    ));
    cases.push(gltf_case(
        "no UVs",
        |g| {
            g["meshes"][0]["primitives"][0]["attributes"]
                .as_object_mut()
                .unwrap()
                .remove("TEXCOORD_0");
        },
        err(&["m.gltf", "UV"]),
    ));
    cases.push(gltf_case(
        "only points",
        |g| g["meshes"][0]["primitives"][0]["mode"] = json!(0),
        err(&["m.gltf", "triangle"]),
    ));
    cases.push(gltf_case(
        "a base64 URI with bad characters",
        |g| g["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,$$$$"),
        err(&["m.gltf", "base64"]),
    ));
    cases.push(gltf_case(
        "an absolute buffer path",
        |g| g["buffers"][0]["uri"] = json!("/etc/passwd"),
        err(&["m.gltf", "relative"]),
    ));
    cases.push(gltf_case(
        "an http buffer",
        |g| g["buffers"][0]["uri"] = json!("http://example.com/a.bin"),
        err(&["m.gltf", "relative"]),
    ));
    cases.push(gltf_case(
        "a missing buffer file",
        |g| g["buffers"][0]["uri"] = json!("none.bin"),
        err(&["none.bin"]),
    ));
    cases.push(gltf_case(
        "a NaN transform",
        |g| g["nodes"][0]["translation"] = json!([0, 1e39, 0]),
        err(&["m.gltf"]),
    ));
    #[cfg(unix)]
    {
        cases.push(
            gltf_case(
                "a FIFO buffer",
                |g| g["buffers"][0]["uri"] = json!("f.bin"),
                err(&["f.bin", "FIFO"]),
            )
            .setup(|d| fifo(&d.join("f.bin"))),
        );
        cases.push(
            gltf_case(
                "a /dev/zero buffer",
                |g| g["buffers"][0]["uri"] = json!("z.bin"),
                err(&["z.bin", "device"]),
            )
            .setup(|d| symlink("/dev/zero", &d.join("z.bin"))),
        );
        cases.push(
            scene_case(
                "gltf: a GLB of /dev/zero",
                &with_object("shape = \"mesh\"\nfile = \"z.glb\""),
                err(&["z.glb", "device"]),
            )
            .setup(|d| symlink("/dev/zero", &d.join("z.glb"))),
        );
    }
    cases.push(
        mesh_case(
            "gltf: an external buffer renders",
            "m.gltf",
            {
                let mut g = gltf();
                g["buffers"][0]["uri"] = json!("tri%20angle.bin");
                serde_json::to_vec(&g).unwrap()
            },
            image("out.png", 8, 6),
        )
        .file("tri angle.bin", triangle_bytes()),
    );
    cases.push(mesh_case(
        "gltf: not JSON",
        "m.gltf",
        b"{ \"asset\": ".to_vec(),
        err(&["m.gltf", "glTF"]),
    ));
    cases.push(mesh_case(
        "gltf: empty",
        "m.gltf",
        Vec::new(),
        err(&["m.gltf"]),
    ));
    let valid_glb = {
        let mut g = gltf();
        g["buffers"][0].as_object_mut().unwrap().remove("uri");
        glb(&g, &triangle_bytes())
    };
    cases.push(mesh_case(
        "glb: a valid GLB renders",
        "m.glb",
        valid_glb.clone(),
        image("out.png", 8, 6),
    ));
    for cut in [11, 20, 40, valid_glb.len() - 30] {
        cases.push(mesh_case(
            format!("glb: cut at {cut} bytes"),
            "m.glb",
            valid_glb[..cut].to_vec(),
            err(&["m.glb"]),
        ));
    }
    let mut lying = valid_glb.clone();
    lying[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    cases.push(mesh_case(
        "glb: a chunk length of 4 GB",
        "m.glb",
        lying,
        err(&["m.glb"]),
    ));
    let mut lying = valid_glb.clone();
    lying[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    cases.push(mesh_case(
        "glb: a total length of 4 GB",
        "m.glb",
        lying,
        err(&["m.glb"]),
    ));
    cases.push(mesh_case(
        "glb: without its binary chunk",
        "m.glb",
        {
            let mut g = gltf();
            g["buffers"][0].as_object_mut().unwrap().remove("uri");
            let full = glb(&g, &[]);
            full[..full.len() - 8].to_vec()
        },
        err(&["m.glb"]),
    ));
}

/// EXR environment maps.
fn exr_cases(cases: &mut Vec<Case>) {
    cases.push(map_case(
        "a valid map renders",
        exr_bytes(16, 8, true, 0.5),
        image("out.png", 8, 6),
    ));
    cases.push(map_case(
        "a header declaring 100000 × 100000",
        exr_declaring(100_000, 100_000),
        err(&["sky.exr"]),
    ));
    cases.push(map_case(
        "a header declaring 10000 × 10000",
        exr_declaring(10_000, 10_000),
        err(&["sky.exr"]),
    ));
    cases.push(map_case(
        "no RGB channels",
        exr_bytes(4, 2, false, 0.5),
        err(&["sky.exr", "channels"]),
    ));
    cases.push(map_case(
        "a NaN pixel",
        exr_bytes(4, 2, true, f32::NAN),
        err(&["sky.exr", "pixel"]),
    ));
    cases.push(map_case(
        "a pixel of 1e30",
        exr_bytes(4, 2, true, 1e30),
        err(&["sky.exr", "pixel"]),
    ));
    cases.push(map_case(
        "a negative pixel",
        exr_bytes(4, 2, true, -1.0),
        err(&["sky.exr", "pixel"]),
    ));
    cases.push(map_case(
        "not an EXR",
        b"P6\n4 2\n255\n".to_vec(),
        err(&["sky.exr", "EXR"]),
    ));
    cases.push(map_case("empty", Vec::new(), err(&["sky.exr"])));
    let valid = exr_bytes(16, 8, true, 0.5);
    for cut in [4, 40, 200, valid.len() - 10] {
        cases.push(map_case(
            &format!("cut at {cut} bytes"),
            valid[..cut].to_vec(),
            err(&["sky.exr"]),
        ));
    }
    #[cfg(unix)]
    {
        cases.push(
            scene_case(
                "exr: a FIFO",
                &replaced("radiance = 0.1", "map = \"f.exr\""),
                err(&["f.exr", "FIFO"]),
            )
            .setup(|d| fifo(&d.join("f.exr"))),
        );
        cases.push(
            scene_case(
                "exr: /dev/zero",
                &replaced("radiance = 0.1", "map = \"z.exr\""),
                err(&["z.exr", "device"]),
            )
            .setup(|d| symlink("/dev/zero", &d.join("z.exr"))),
        );
    }
}

/// Drafts given through scenes and on the command line.
fn draft_cases(cases: &mut Vec<Case>) {
    let cloth = |file: &str| {
        with_extra(&format!(
            "[[material]]\ntype = \"cloth\"\nname = \"c\"\nwif = \"{file}\"\nmm_per_uv = 20\n[[object]]\nmaterial = \"c\"\nshape = \"plane\"\ntranslate = [0, 0, 0.1]"
        ))
    };
    // A draft with a quirk: its warning must reach the user through the scene.
    let quirky = format!("Version=1.1\n{DRAFT}");
    cases.push(
        scene_case(
            "wif: warnings through a scene are printed",
            &cloth("q.wif"),
            err(&["never"]),
        )
        .file("q.wif", quirky),
    );
    #[cfg(unix)]
    {
        cases.push(
            scene_case(
                "wif: a FIFO through a scene",
                &cloth("f.wif"),
                err(&["f.wif", "FIFO"]),
            )
            .setup(|d| fifo(&d.join("f.wif"))),
        );
        cases.push(
            scene_case(
                "wif: /dev/zero through a scene",
                &cloth("z.wif"),
                err(&["z.wif", "device"]),
            )
            .setup(|d| symlink("/dev/zero", &d.join("z.wif"))),
        );
        for cmd in ["info", "draft", "maps", "render", "fabric", "bake"] {
            cases.push(
                Case::new(
                    format!("wif: {cmd} of a FIFO"),
                    &[cmd, "f.wif"],
                    err(&["f.wif", "FIFO"]),
                )
                .setup(|d| fifo(&d.join("f.wif"))),
            );
            cases.push(
                Case::new(
                    format!("wif: {cmd} of /dev/zero"),
                    &[cmd, "z.wif"],
                    err(&["z.wif", "device"]),
                )
                .setup(|d| symlink("/dev/zero", &d.join("z.wif"))),
            );
            cases.push(
                Case::new(
                    format!("wif: {cmd} of a folder"),
                    &[cmd, "d.wif"],
                    err(&["d.wif", "folder"]),
                )
                .setup(|d| std::fs::create_dir(d.join("d.wif")).unwrap()),
            );
        }
    }
    for cmd in ["info", "draft", "maps", "render", "fabric", "bake"] {
        cases.push(Case::new(
            format!("wif: {cmd} of a missing file"),
            &[cmd, "none.wif"],
            err(&["none.wif", "No such file"]),
        ));
        cases.push(
            Case::new(
                format!("wif: {cmd} of garbage"),
                &[cmd, "g.wif"],
                err(&["g.wif"]),
            )
            .file("g.wif", vec![0u8; 64]),
        );
    }
    cases.push(
        Case::new(
            "wif: a 100 MB draft",
            &["info", "big.wif"],
            err(&["big.wif", "limit"]),
        )
        .setup(|d| {
            std::fs::File::create(d.join("big.wif"))
                .unwrap()
                .set_len(100 << 20)
                .unwrap();
        }),
    );
    let big = big_wif(5000, 480);
    cases.push(
        Case::new(
            "draft: --cell 64 of 5000 ends",
            &["draft", "big.wif", "--cell", "64", "-o", "d.png"],
            err(&["too large", "--cell", "DRAWLOOM_MAX_DRAWING_PIXELS"]),
        )
        .file("big.wif", big.clone()),
    );
    cases.push(
        Case::new(
            "draft: --cell 16 of 480 picks",
            &["draft", "big.wif", "--cell", "16", "-o", "d.png"],
            err(&["too large"]),
        )
        .file("big.wif", big.clone()),
    );
    cases.push(
        Case::new(
            "draft: 5000 ends at the automatic cell, cut into legible pages",
            &["draft", "big.wif", "-o", "d.png"],
            image("d-page1.png", 4037, 3001),
        )
        .file("big.wif", big),
    );
    for (size, what) in [
        ("12", "unit"),
        ("0.1mm", "5 mm"),
        ("nan cm", "5 mm"),
        ("tencm", "number"),
        ("3x3x3cm", "two sides"),
    ] {
        cases.push(Case::new(
            format!("fabric: --size {size}"),
            &["fabric", "--size", size, "-o", "f.png"],
            err(&["--size", what]),
        ));
    }
    for (flag, value, what) in [
        ("--repeats", "0", "1 to 64"),
        ("--repeats", "2x3x4", "NxM"),
        ("--repeats", "65", "1 to 64"),
        ("--depth", "12", "8 or 16"),
        ("--light", "95", "0 to 89"),
        ("--light", "moon", "sky"),
        ("--size", "8", "--size"),
        ("--mm-per-uv", "-1", "0.01"),
    ] {
        cases.push(Case::new(
            format!("bake: {flag} {value}"),
            &["bake", flag, value, "-o", "b"],
            err(&[flag, what]),
        ));
    }
    cases.push(Case::new(
        "serve: a root with no page",
        &["serve", "--root", "nowhere"],
        err(&["nowhere", "index.html"]),
    ));
    cases.push(Case::new(
        "serve: --port 70000",
        &["serve", "--port", "70000"],
        err(&["--port"]),
    ));
    cases.push(Case::new(
        "bake: --mesh that is not a mesh format",
        &["bake", "--mesh", "m.txt", "-o", "b"],
        err(&["m.txt", ".obj"]),
    ));
    cases.push(Case::new(
        "bake: --mesh that is missing",
        &["bake", "--mesh", "none.obj", "-o", "b"],
        err(&["none.obj"]),
    ));
    cases.push(
        Case::new(
            "bake: the output folder is a file",
            &["bake", "--size", "16", "-o", "b"],
            err(&["b", "not a folder"]),
        )
        .file("b", b"x".to_vec()),
    );
    cases.push(Case::new(
        "fabric: an area too tall for its picture",
        &[
            "fabric", "--size", "1cm", "--width", "10", "--height", "16000", "-o", "f.png",
        ],
        err(&["high", "--size"]),
    ));
    cases.push(Case::new(
        "draft: --cell 0",
        &["draft", "--cell", "0"],
        err(&["--cell"]),
    ));
    cases.push(Case::new(
        "draft: --cell 65",
        &["draft", "--cell", "65"],
        err(&["--cell"]),
    ));
    cases.push(Case::new(
        "draft: the built-in draft draws",
        &["draft", "-o", "d.png", "--cell", "2"],
        Expect::Success,
    ));
    cases.push(Case::new(
        "draft: -o an EXR",
        &["draft", "-o", "d.exr"],
        err(&["d.exr", ".png"]),
    ));
}

/// Command-line flags.
fn flag_cases(cases: &mut Vec<Case>) {
    let render = |name: &str, flags: &[&str], expect: Expect| {
        let mut args = vec!["render", "scene.toml", "-o", "out.png"];
        args.extend_from_slice(flags);
        Case::new(format!("flags: {name}"), &args, expect).file("scene.toml", SCENE)
    };
    for (flag, values) in [
        ("--spp", &["0", "1e12", "-1", "65537", "x", "1.5"][..]),
        ("--depth", &["0", "65", "-3", "x"][..]),
        ("--width", &["0", "16385", "abc", "-8"][..]),
        ("--height", &["0", "16385", "1e3"][..]),
        (
            "--exposure",
            &["NaN", "nan", "inf", "-inf", "65", "-65", "x"][..],
        ),
        ("--threads", &["0", "100000", "-1"][..]),
        ("--seed", &["-1", "x", "1e3"][..]),
        ("--filter", &["lanczos"][..]),
        ("--lod", &["maybe"][..]),
        ("--mode", &["photon"][..]),
        ("--aov", &["depth"][..]),
    ] {
        for v in values {
            cases.push(render(
                &format!("{flag} {v}"),
                &[&format!("{flag}={v}")],
                err(&[flag]),
            ));
        }
    }
    cases.push(render(
        "--width 16384 --height 16384",
        &["--width", "16384", "--height", "16384"],
        err(&["DRAWLOOM_MAX_PIXELS"]),
    ));
    cases.push(render(
        "--exposure -2 is accepted",
        &["--exposure", "-2"],
        image("out.png", 8, 6),
    ));
    cases.push(render(
        "--exposure=-2 is accepted",
        &["--exposure=-2"],
        image("out.png", 8, 6),
    ));
    cases.push(render(
        "--threads 1 renders",
        &["--threads", "1"],
        image("out.png", 8, 6),
    ));
    cases.push(render(
        "--width 5 --height 3 renders",
        &["--width", "5", "--height", "3"],
        image("out.png", 5, 3),
    ));
    cases.push(render(
        "--mode direct --depth 3",
        &["--mode", "direct", "--depth", "3"],
        err(&["--mode direct"]),
    ));
    cases.push(render(
        "--param with a scene",
        &["--param", "tau=0.5"],
        err(&["--param"]),
    ));
    cases.push(Case::new(
        "flags: --param without =",
        &["render", "-o", "out.png", "--param", "tau"],
        err(&["tau"]),
    ));
    cases.push(Case::new(
        "flags: --param of nothing known",
        &["render", "-o", "out.png", "--param", "glow=1"],
        err(&["glow"]),
    ));
    cases.push(Case::new(
        "flags: --param out of range",
        &["render", "-o", "out.png", "--param", "tau=-3"],
        err(&["tau"]),
    ));
    cases.push(Case::new(
        "flags: --param NaN",
        &["render", "-o", "out.png", "--param", "tau=nan"],
        err(&["tau"]),
    ));
    cases.push(Case::new(
        "flags: --param of an unknown yarn",
        &["render", "-o", "out.png", "--param", "warp=velvet"],
        err(&["velvet"]),
    ));
    cases.push(Case::new(
        "flags: --param of a yarn's unknown key",
        &["render", "-o", "out.png", "--param", "weft.seed=1"],
        err(&["weft.seed"]),
    ));
    cases.push(Case::new(
        "flags: --param of yarn presets renders",
        &[
            "render",
            "-o",
            "out.png",
            "--param",
            "warp=silk",
            "--param",
            "weft.tau=2",
            "--width",
            "8",
            "--height",
            "6",
            "--spp",
            "1",
        ],
        image("out.png", 8, 6),
    ));
    cases.push(Case::new(
        "flags: an unknown flag",
        &["render", "--zoom", "2"],
        err(&["--zoom"]),
    ));
    cases.push(Case::new(
        "flags: an unknown command",
        &["paint"],
        err(&["paint"]),
    ));
    cases.push(Case::new(
        "flags: bsdf eval --footprint NaN",
        &["bsdf", "eval", "--footprint", "NaN"],
        err(&["--footprint"]),
    ));
    cases.push(Case::new(
        "flags: bsdf eval --footprint -1",
        &["bsdf", "eval", "--footprint=-1"],
        err(&["--footprint"]),
    ));
    cases.push(Case::new(
        "flags: bsdf plot --theta-i 95",
        &["bsdf", "plot", "--theta-i", "95"],
        err(&["--theta-i"]),
    ));
    cases.push(
        Case::new(
            "flags: bsdf eval of a bad line",
            &["bsdf", "eval"],
            err(&["<stdin>:1"]),
        )
        .stdin(b"0 0 1 2 3\n".to_vec()),
    );
    cases.push(
        Case::new(
            "flags: bsdf eval of a 10 MB line",
            &["bsdf", "eval"],
            err(&["<stdin>:1", "longer"]),
        )
        .stdin(vec![b'1'; 10 << 20]),
    );
    cases.push(
        Case::new(
            "flags: bsdf eval of good lines",
            &["bsdf", "eval"],
            Expect::Success,
        )
        .stdin(b"0.1 0.2 0.5 0 0.5 3\n# a comment\n".to_vec()),
    );
    #[cfg(unix)]
    {
        cases.push(
            Case::new(
                "flags: bsdf eval --input of a FIFO",
                &["bsdf", "eval", "--input", "f.txt"],
                err(&["f.txt", "FIFO"]),
            )
            .setup(|d| fifo(&d.join("f.txt"))),
        );
        cases.push(Case::new(
            "flags: bsdf eval --input of /dev/zero",
            &["bsdf", "eval", "--input", "/dev/zero"],
            err(&["/dev/zero", "device"]),
        ));
    }
    cases.push(Case::new(
        "flags: gallery --threads 0",
        &["gallery", "--threads", "0"],
        err(&["--threads"]),
    ));
}

/// Output paths.
fn output_cases(cases: &mut Vec<Case>) {
    let render = |name: &str, out: &str, expect: Expect| {
        Case::new(
            format!("output: {name}"),
            &["render", "scene.toml", "-o", out],
            expect,
        )
        .file("scene.toml", SCENE)
    };
    cases.push(render("-o x.jpg", "x.jpg", err(&["x.jpg", ".png"])));
    cases.push(render(
        "-o without an extension",
        "x",
        err(&["x", "extension"]),
    ));
    cases.push(render(
        "-o a missing folder",
        "none/x.png",
        err(&["none/x.png"]),
    ));
    cases.push(render("-o x.exr writes an EXR", "x.exr", Expect::Success));
    let long = format!("{}.png", "n".repeat(250));
    cases.push(render("-o a 254-byte name", &long, image(&long, 8, 6)));
    cases.push(
        render("-o a folder", "d.png", err(&["d.png", "folder"]))
            .setup(|d| std::fs::create_dir(d.join("d.png")).unwrap()),
    );
    cases.push(
        render(
            "-o the scene's own map",
            "sky.exr",
            err(&["sky.exr", "input"]),
        )
        .file(
            "scene.toml",
            replaced("radiance = 0.1", "map = \"sky.exr\""),
        )
        .file("sky.exr", exr_bytes(16, 8, true, 0.5)),
    );
    cases.push(
        Case::new(
            "output: --aov onto an input",
            &["render", "scene.toml", "-o", "sky.exr", "--aov", "albedo"],
            err(&["sky-albedo.exr", "input"]),
        )
        .file(
            "scene.toml",
            replaced("radiance = 0.1", "map = \"sky-albedo.exr\""),
        )
        .file("sky-albedo.exr", exr_bytes(16, 8, true, 0.5)),
    );
    #[cfg(unix)]
    {
        cases.push(
            render("-o a FIFO", "f.png", err(&["f.png", "FIFO"])).setup(|d| fifo(&d.join("f.png"))),
        );
        cases.push(render("-o /dev/null", "/dev/null", err(&["/dev/null"])));
        cases.push(
            render(
                "-o a device named .png",
                "null.png",
                err(&["null.png", "symbolic link"]),
            )
            .setup(|d| symlink("/dev/null", &d.join("null.png"))),
        );
        cases.push(
            render(
                "-o a symlink",
                "link.png",
                err(&["link.png", "symbolic link"]),
            )
            .setup(|d| {
                std::fs::write(d.join("real.png"), b"keep").unwrap();
                symlink("real.png", &d.join("link.png"));
            }),
        );
        cases.push(
            render(
                "-o a read-only file",
                "ro.png",
                err(&["ro.png", "read-only"]),
            )
            .setup(|d| {
                use std::os::unix::fs::PermissionsExt;
                std::fs::write(d.join("ro.png"), b"keep").unwrap();
                std::fs::set_permissions(d.join("ro.png"), std::fs::Permissions::from_mode(0o444))
                    .unwrap();
            }),
        );
        cases.push(
            render(
                "-o a file that keeps its mode",
                "mode.png",
                image("mode.png", 8, 6),
            )
            .setup(|d| {
                use std::os::unix::fs::PermissionsExt;
                std::fs::write(d.join("mode.png"), b"old").unwrap();
                std::fs::set_permissions(
                    d.join("mode.png"),
                    std::fs::Permissions::from_mode(0o600),
                )
                .unwrap();
            }),
        );
    }
    cases.push(
        Case::new(
            "output: maps -o a file",
            &["maps", "-o", "f"],
            err(&["f", "not a folder"]),
        )
        .file("f", "x"),
    );
    cases.push(
        Case::new(
            "output: bsdf plot -o a file",
            &["bsdf", "plot", "-o", "f"],
            err(&["f", "not a folder"]),
        )
        .file("f", "x"),
    );
}

/// Output streams.
fn stream_cases(cases: &mut Vec<Case>) {
    let wif = DRAFT.to_string();
    cases.push(
        Case::new(
            "stream: info --json into a closed pipe",
            &["info", "--json", "a.wif"],
            Expect::Success,
        )
        .file("a.wif", wif.clone())
        .stdout(StdoutTo::ClosedPipe),
    );
    cases.push(
        Case::new(
            "stream: info into a closed pipe",
            &["info", "a.wif"],
            Expect::Success,
        )
        .file("a.wif", wif.clone())
        .stdout(StdoutTo::ClosedPipe),
    );
    cases.push(
        Case::new(
            "stream: bsdf eval into a closed pipe",
            &["bsdf", "eval"],
            Expect::Success,
        )
        .stdin("0.1 0.2 0.5 0 0.5 3\n".repeat(20000).into_bytes())
        .stdout(StdoutTo::ClosedPipe),
    );
    #[cfg(target_os = "linux")]
    {
        cases.push(
            Case::new(
                "stream: info --json onto a full device",
                &["info", "--json", "a.wif"],
                err(&["standard output", "space"]),
            )
            .file("a.wif", wif)
            .stdout(StdoutTo::Full),
        );
        cases.push(
            Case::new(
                "stream: bsdf eval onto a full device",
                &["bsdf", "eval"],
                err(&["standard output"]),
            )
            .stdin("0.1 0.2 0.5 0 0.5 3\n".repeat(20000).into_bytes())
            .stdout(StdoutTo::Full),
        );
    }
}

/// A pipe's two ends, as files.
fn pipe() -> (std::fs::File, std::fs::File) {
    use std::os::fd::FromRawFd;
    let mut fds = [0i32; 2];
    // SAFETY: `fds` has room for the two descriptors, which the files then own.
    unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0);
        (
            std::fs::File::from_raw_fd(fds[0]),
            std::fs::File::from_raw_fd(fds[1]),
        )
    }
}

/// What a run left: exit, stdout, stderr, and whether it hung.
struct Ran {
    code: Option<i32>,
    signal: Option<i32>,
    stderr: String,
    hung: bool,
}

fn run(dir: &Path, case: &Case, stderr_closed: bool) -> Ran {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_drawloom"));
    cmd.args(&case.args).current_dir(dir);
    cmd.stdin(if case.stdin.is_some() {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    let (reader, writer) = pipe();
    match case.stdout {
        StdoutTo::Null => {
            cmd.stdout(Stdio::null());
        }
        StdoutTo::ClosedPipe => {
            cmd.stdout(writer.try_clone().unwrap());
        }
        StdoutTo::Full => {
            cmd.stdout(
                std::fs::OpenOptions::new()
                    .write(true)
                    .open("/dev/full")
                    .unwrap(),
            );
        }
    }
    let err_path = dir.join("stderr.txt");
    if stderr_closed {
        cmd.stderr(writer);
    } else {
        cmd.stderr(std::fs::File::create(&err_path).unwrap());
    }
    drop(reader);
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: setrlimit is async-signal-safe and touches only the child.
        unsafe {
            cmd.pre_exec(|| {
                let limit = libc::rlimit {
                    rlim_cur: 4 << 30,
                    rlim_max: 4 << 30,
                };
                libc::setrlimit(libc::RLIMIT_AS, &limit);
                Ok(())
            });
        }
    }
    let mut child = cmd.spawn().expect("drawloom starts");
    if let Some(bytes) = &case.stdin {
        let mut input = child.stdin.take().unwrap();
        let bytes = bytes.clone();
        std::thread::spawn(move || {
            let _ = input.write_all(&bytes);
        });
    }
    let start = Instant::now();
    let mut hung = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            hung = true;
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    #[cfg(unix)]
    let signal = std::os::unix::process::ExitStatusExt::signal(&status);
    #[cfg(not(unix))]
    let signal = None;
    Ran {
        code: status.code(),
        signal,
        stderr: std::fs::read_to_string(&err_path).unwrap_or_default(),
        hung,
    }
}

/// Why the case did not hold, if it did not.
fn judge(dir: &Path, case: &Case, ran: &Ran) -> Result<(), String> {
    if ran.hung {
        return Err("hung".into());
    }
    if let Some(s) = ran.signal {
        return Err(format!("killed by signal {s}"));
    }
    let e = &ran.stderr;
    if e.contains("panicked")
        || e.contains("RUST_BACKTRACE")
        || e.contains("internal error")
        || matches!(ran.code, Some(101) | Some(70))
    {
        return Err(format!("panicked: {e}"));
    }
    if e.contains("memory allocation") {
        return Err(format!("ran out of memory: {e}"));
    }
    let leftovers: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|f| f.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    if !leftovers.is_empty() {
        return Err(format!("left temporary files {leftovers:?}"));
    }
    match &case.expect {
        Expect::Error(words) => {
            if ran.code == Some(0) {
                return Err(format!("exit 0, expected an error; stderr: {e}"));
            }
            for w in words {
                if !e.to_lowercase().contains(&w.to_lowercase()) {
                    return Err(format!("the message does not say {w:?}: {e}"));
                }
            }
            if e.len() > 2000 {
                return Err(format!("a message of {} bytes", e.len()));
            }
            let lines = e.lines().filter(|l| l.contains("error")).count();
            if lines == 0 {
                return Err(format!("no error line: {e}"));
            }
            if e.matches("(os error").count() > 1 {
                return Err(format!("an OS error printed twice: {e}"));
            }
            Ok(())
        }
        Expect::Success => {
            if ran.code != Some(0) {
                return Err(format!("exit {:?}: {e}", ran.code));
            }
            Ok(())
        }
        Expect::Image(name, w, h) => {
            if ran.code != Some(0) {
                return Err(format!("exit {:?}: {e}", ran.code));
            }
            let file =
                std::fs::File::open(dir.join(name)).map_err(|x| format!("no image: {x}; {e}"))?;
            let decoder = png::Decoder::new(std::io::BufReader::new(file));
            let reader = decoder.read_info().map_err(|x| format!("not a PNG: {x}"))?;
            let info = reader.info();
            if (info.width, info.height) != (*w, *h) {
                return Err(format!("{}×{}, expected {w}×{h}", info.width, info.height));
            }
            Ok(())
        }
    }
}

fn all_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    scene_value_cases(&mut cases);
    scene_structure_cases(&mut cases);
    obj_cases(&mut cases);
    gltf_cases(&mut cases);
    exr_cases(&mut cases);
    draft_cases(&mut cases);
    flag_cases(&mut cases);
    output_cases(&mut cases);
    stream_cases(&mut cases);
    cases
}

fn scratch(k: usize) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drawloom-hostile-{}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn lay_out(dir: &Path, case: &Case) {
    for (name, bytes) in &case.files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    if let Some(setup) = &case.setup {
        setup(dir);
    }
}

#[test]
fn every_hostile_case_is_a_clean_error_or_a_correct_image() {
    let mut cases = all_cases();
    // The one case whose error is a warning: it must render and print the warning.
    let warn_case = cases
        .iter()
        .position(|c| c.name.starts_with("wif: warnings through a scene"))
        .unwrap();
    let warn = cases.remove(warn_case);
    let mut failed = Vec::new();
    let total = cases.len() + 1;
    // Cases run four at a time: each is a process of its own.
    let results: Vec<(String, Result<String, String>)> = std::thread::scope(|s| {
        let chunks: Vec<&[Case]> = cases.chunks(cases.len().div_ceil(4)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .enumerate()
            .map(|(t, chunk)| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .enumerate()
                        .map(|(k, case)| {
                            let dir = scratch(t * 10_000 + k);
                            lay_out(&dir, case);
                            let ran = run(&dir, case, false);
                            let verdict = judge(&dir, case, &ran);
                            let _ = std::fs::remove_dir_all(&dir);
                            (case.name.clone(), verdict.map(|()| ran.stderr))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    // DRAWLOOM_HOSTILE_LOG=FILE keeps every case's message, for reading them all.
    let mut log = String::new();
    for (name, verdict) in results {
        match verdict {
            Ok(stderr) => log += &format!("## {name}\n{stderr}\n"),
            Err(why) => failed.push(format!("{name}: {why}")),
        }
    }
    if let Some(path) = std::env::var_os("DRAWLOOM_HOSTILE_LOG") {
        std::fs::write(path, log).unwrap();
    }
    // The warning reaches the user, and the image is written.
    let dir = scratch(99_999);
    lay_out(&dir, &warn);
    let ran = run(&dir, &warn, false);
    if ran.code != Some(0)
        || !ran.stderr.contains("q.wif: warning")
        || !dir.join("out.png").exists()
    {
        failed.push(format!(
            "{}: exit {:?}, stderr {}",
            warn.name, ran.code, ran.stderr
        ));
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "hostile cases: {total} tried, {} held",
        total - failed.len()
    );
    assert!(
        failed.is_empty(),
        "{} of {total} cases failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
    assert!(total >= 200, "only {total} cases");
}

#[test]
fn a_failed_stderr_does_not_fail_a_written_image() {
    let case = Case::new(
        "stderr closed",
        &["render", "scene.toml", "-o", "out.png"],
        image("out.png", 8, 6),
    )
    .file("scene.toml", SCENE);
    let dir = scratch(88_888);
    lay_out(&dir, &case);
    let ran = run(&dir, &case, true);
    let verdict = judge(&dir, &case, &ran);
    let _ = std::fs::remove_dir_all(&dir);
    verdict.unwrap();
}

#[cfg(unix)]
#[test]
fn a_signal_during_a_render_leaves_no_temporary_and_no_output() {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let dir = scratch(77_000 + signal as usize);
        std::fs::write(
            dir.join("scene.toml"),
            replaced(
                "width = 8\nheight = 6\nspp = 1",
                "width = 512\nheight = 512\nspp = 4096",
            ),
        )
        .unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_drawloom"))
            .args(["render", "scene.toml", "-o", "out.png"])
            .current_dir(&dir)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
        // SAFETY: sending a signal to our own child.
        unsafe { libc::kill(child.id() as i32, signal) };
        let status = child.wait().unwrap();
        assert!(!status.success());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|f| f.file_name())
            .collect();
        assert_eq!(
            left,
            vec![std::ffi::OsString::from("scene.toml")],
            "signal {signal}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
