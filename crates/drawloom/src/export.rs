//! `drawloom bake`: the cloth as a texture set, a glTF 2.0 material and a U3M material, for
//! tools that take textures.
//!
//! What each map holds, and how it is fitted, is `drawloom_cloth::bake`'s doc. This module
//! writes them out:
//!
//! - **Textures**, per face (`front-…`, `back-…`), 8- or 16-bit PNG and, with `--exr`, float EXR:
//!   - `basecolor` (sRGB, with alpha from the gaps);
//!   - `normal` (OpenGL convention: green towards the image's top);
//!   - `roughness` (grey) and `metallic-roughness` (glTF's packing: roughness in green,
//!     metalness 0 in blue);
//!   - `anisotropy` (KHR_materials_anisotropy's packing: direction in red and green, strength
//!     in blue), with `anisotropy-strength` and `anisotropy-rotation` (U3M's, a share of a
//!     turn);
//!   - `sheen` (sRGB);
//!   - `alpha`;
//!   - with `--transmission`, `transmission`.
//! - **glTF** (`NAME.gltf` + `NAME.bin`, or one `NAME.glb` with the images inside): by default a
//!   plane of the baked area at true size, standing in `x`–`y` and facing `+z`. It has two
//!   single-sided primitives, the front facing `+z` and the back `−z`, so each face shows its
//!   own material. Its UVs are in metres, and `KHR_texture_transform` scales every texture to the
//!   baked area, so the cloth is at true scale on any mesh whose UVs are in metres.
//!   `--mesh FILE` writes that mesh instead, its UVs taken as `--mm-per-uv` millimetres each.
//! - **U3M 1.1** (`NAME.u3m`): front, back and side (the front's maps) visualisations, each
//!   image's physical size from the sett.
//! - **Blender**: `NAME-blender.py`, a script for Blender's Python that builds a Principled BSDF
//!   from the set.

use std::path::Path;

use anyhow::{Context, Result, bail};
use drawloom_cloth::bake::{
    BakeLight, BakeOptions, BakedTexel, Baker, SHEEN_ROUGHNESS, texture_maps,
};
use drawloom_cloth::{ClothMaterial, Side};
use rayon::prelude::*;
use serde_json::{Value, json};

use crate::output;

/// The faces, with the names their files carry.
const FACES: [(Side, &str); 2] = [(Side::Front, "front"), (Side::Back, "back")];

/// What `bake` writes, beyond the options of the baking itself.
pub struct ExportOptions {
    /// Bits per PNG channel: 8 or 16.
    pub depth: u8,
    pub exr: bool,
    pub glb: bool,
    pub transmission: bool,
    /// A mesh to carry the material instead of the plane, and the millimetres a unit of its UVs
    /// spans.
    pub mesh: Option<(drawloom_render::Mesh, f32)>,
}

/// Both faces baked, row by row across the threads.
pub struct BakedSet {
    pub width: usize,
    pub height: usize,
    /// `[front, back]`, rows from the top (`v = 0`).
    pub faces: [Vec<BakedTexel>; 2],
    pub size_mm: [f32; 2],
    pub fit: drawloom_cloth::bake::FitReport,
}

/// Bake both faces of `material`.
pub fn bake(material: &ClothMaterial, options: BakeOptions) -> BakedSet {
    let baker = Baker::new(material, options);
    let faces = FACES.map(|(side, _)| {
        (0..options.height)
            .into_par_iter()
            .flat_map_iter(|y| baker.row(side, y))
            .collect()
    });
    BakedSet {
        width: options.width,
        height: options.height,
        faces,
        size_mm: baker.size_mm(),
        fit: baker.fit(),
    }
}

/// A PNG of `channels` (1, 3 or 4) of `depth` bits from values in `[0, 1]`, sRGB-tagged when
/// `srgb` (the values are then already encoded).
fn png_bytes(
    width: usize,
    height: usize,
    channels: usize,
    depth: u8,
    srgb: bool,
    values: &[f32],
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(match channels {
            1 => png::ColorType::Grayscale,
            3 => png::ColorType::Rgb,
            _ => png::ColorType::Rgba,
        });
        if srgb {
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        }
        let data: Vec<u8> = if depth == 16 {
            enc.set_depth(png::BitDepth::Sixteen);
            values
                .iter()
                .flat_map(|v| ((v.clamp(0.0, 1.0) * 65535.0).round() as u16).to_be_bytes())
                .collect()
        } else {
            enc.set_depth(png::BitDepth::Eight);
            values
                .iter()
                .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
                .collect()
        };
        let mut w = enc.write_header().context("PNG header")?;
        w.write_image_data(&data).context("PNG data")?;
    }
    Ok(out)
}

/// Little-endian bytes of `f32`s and `u32`s, for the glTF buffer.
fn le_f32(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The geometry of the glTF: `(positions, normals, tangents, uvs, indices)` per primitive.
type Primitive = (
    Vec<[f32; 3]>,
    Vec<[f32; 3]>,
    Vec<[f32; 4]>,
    Vec<[f32; 2]>,
    Vec<u32>,
);

/// The plane of `w × h` metres, front (`+z`) and back (`−z`): end 1 at the left of the front and
/// pick 1 at the top, UVs in metres.
fn plane(w: f32, h: f32) -> [Primitive; 2] {
    let pos = vec![[0.0, h, 0.0], [w, h, 0.0], [w, 0.0, 0.0], [0.0, 0.0, 0.0]];
    // UV (0, 0) is the image's top left: the top of the plane.
    let uv = vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]];
    let front = (
        pos.clone(),
        vec![[0.0, 0.0, 1.0]; 4],
        // B = N × T · w = +y: the image's top.
        vec![[1.0, 0.0, 0.0, 1.0]; 4],
        uv.clone(),
        vec![0, 3, 2, 0, 2, 1],
    );
    let back = (
        pos,
        vec![[0.0, 0.0, -1.0]; 4],
        vec![[1.0, 0.0, 0.0, -1.0]; 4],
        uv,
        vec![0, 1, 2, 0, 2, 3],
    );
    [front, back]
}

/// A mesh's triangles as both faces, its UVs scaled to metres of cloth by `m_per_uv`, with
/// tangents along `u` from its UV layout.
fn mesh_primitives(mesh: &drawloom_render::Mesh, m_per_uv: f32) -> Result<[Primitive; 2]> {
    if mesh.uvs.len() != mesh.positions.len() {
        bail!("--mesh: the mesh has no UVs, so the cloth cannot be laid on it");
    }
    let n = mesh.positions.len();
    let mut tangent = vec![glam::Vec3::ZERO; n];
    let mut bitangent = vec![glam::Vec3::ZERO; n];
    let mut normal = vec![glam::Vec3::ZERO; n];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| v as usize);
        let (e1, e2) = (
            mesh.positions[b] - mesh.positions[a],
            mesh.positions[c] - mesh.positions[a],
        );
        let (d1, d2) = (mesh.uvs[b] - mesh.uvs[a], mesh.uvs[c] - mesh.uvs[a]);
        let derivatives = drawloom_render::mesh::uv_derivatives(e1, e2, d1, d2);
        let fnorm = e1.cross(e2);
        for &v in &[a, b, c] {
            normal[v] += fnorm;
            if let Some((dpdu, dpdv)) = derivatives {
                tangent[v] += dpdu;
                bitangent[v] += dpdv;
            }
        }
    }
    let mut prims = Vec::new();
    for flip in [false, true] {
        let mut nrm = Vec::with_capacity(n);
        let mut tan = Vec::with_capacity(n);
        for v in 0..n {
            let nn = normal[v].normalize_or(glam::Vec3::Z) * if flip { -1.0 } else { 1.0 };
            let t =
                (tangent[v] - nn * nn.dot(tangent[v])).normalize_or(nn.any_orthonormal_vector());
            // B = N × T · w must point to the image's top, which is where `v` decreases.
            let w = if nn.cross(t).dot(bitangent[v]) > 0.0 {
                -1.0
            } else {
                1.0
            };
            tan.push([t.x, t.y, t.z, w]);
            nrm.push(nn.to_array());
        }
        let idx: Vec<u32> = if flip {
            mesh.triangles
                .iter()
                .flat_map(|t| [t[0], t[2], t[1]])
                .collect()
        } else {
            mesh.triangles
                .iter()
                .flat_map(|t| [t[0], t[1], t[2]])
                .collect()
        };
        prims.push((
            mesh.positions.iter().map(|p| p.to_array()).collect(),
            nrm,
            tan,
            // The texture's rows run with fabric `y`, which is drawloom's `v`; glTF's `v` runs
            // down the image, so the same `v` reads the same row.
            mesh.uvs
                .iter()
                .map(|u| [u.x * m_per_uv, u.y * m_per_uv])
                .collect(),
            idx,
        ));
    }
    Ok([prims.remove(0), prims.remove(0)])
}

/// The glTF document and its binary buffer; images as `uris` (file names) or, for a GLB,
/// `embedded` (their bytes go into the buffer).
fn gltf_document(
    name: &str,
    set: &BakedSet,
    prims: &[Primitive; 2],
    images: &[(String, Vec<u8>)],
    embed: bool,
    transmission: bool,
) -> (Value, Vec<u8>) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push_view = |bin: &mut Vec<u8>, bytes: &[u8], target: Option<u32>| -> usize {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let mut view = json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        bin.extend_from_slice(bytes);
        views.push(view);
        views.len() - 1
    };
    let mut primitives = Vec::new();
    for (k, (pos, nrm, tan, uv, idx)) in prims.iter().enumerate() {
        let mut attr = serde_json::Map::new();
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in pos {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let flat3 = |v: &Vec<[f32; 3]>| le_f32(&v.iter().flatten().copied().collect::<Vec<_>>());
        let data: [(&str, Vec<u8>, &str, usize); 4] = [
            ("POSITION", flat3(pos), "VEC3", pos.len()),
            ("NORMAL", flat3(nrm), "VEC3", nrm.len()),
            (
                "TANGENT",
                le_f32(&tan.iter().flatten().copied().collect::<Vec<_>>()),
                "VEC4",
                tan.len(),
            ),
            (
                "TEXCOORD_0",
                le_f32(&uv.iter().flatten().copied().collect::<Vec<_>>()),
                "VEC2",
                uv.len(),
            ),
        ];
        for (attr_name, bytes, ty, count) in data {
            let view = push_view(&mut bin, &bytes, Some(34962));
            let mut acc =
                json!({"bufferView": view, "componentType": 5126, "count": count, "type": ty});
            if attr_name == "POSITION" {
                acc["min"] = json!(lo);
                acc["max"] = json!(hi);
            }
            accessors.push(acc);
            attr.insert(attr_name.into(), json!(accessors.len() - 1));
        }
        let ib: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = push_view(&mut bin, &ib, Some(34963));
        accessors.push(json!({"bufferView": view, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}));
        primitives.push(json!({"attributes": attr, "indices": accessors.len() - 1, "material": k}));
    }
    let mut image_json = Vec::new();
    for (file, bytes) in images {
        if embed {
            let view = push_view(&mut bin, bytes, None);
            image_json.push(json!({"bufferView": view, "mimeType": "image/png", "name": file}));
        } else {
            image_json.push(json!({"uri": file}));
        }
    }
    let index_of = |file: &str| images.iter().position(|(f, _)| f == file);
    // The UVs are metres: one metre of cloth is `1000 / size` repeats of the texture.
    let scale = [1000.0 / set.size_mm[0], 1000.0 / set.size_mm[1]];
    let tex = |file: String| -> Value {
        json!({"index": index_of(&file).unwrap_or(0), "extensions": {"KHR_texture_transform": {"scale": scale}}})
    };
    let materials: Vec<Value> = FACES
        .iter()
        .map(|(_, face)| {
            let mut m = json!({
                "name": format!("{name} {face}"),
                "pbrMetallicRoughness": {
                    "baseColorTexture": tex(format!("{name}-{face}-basecolor.png")),
                    "metallicRoughnessTexture": tex(format!("{name}-{face}-metallic-roughness.png")),
                    "metallicFactor": 1.0,
                    "roughnessFactor": 1.0
                },
                "normalTexture": tex(format!("{name}-{face}-normal.png")),
                "alphaMode": "BLEND",
                "extensions": {
                    "KHR_materials_sheen": {
                        "sheenColorFactor": [1.0, 1.0, 1.0],
                        "sheenColorTexture": tex(format!("{name}-{face}-sheen.png")),
                        "sheenRoughnessFactor": SHEEN_ROUGHNESS
                    },
                    "KHR_materials_anisotropy": {
                        "anisotropyStrength": 1.0,
                        "anisotropyTexture": tex(format!("{name}-{face}-anisotropy.png"))
                    }
                }
            });
            if transmission {
                m["extensions"]["KHR_materials_transmission"] = json!({
                    "transmissionFactor": 1.0,
                    "transmissionTexture": tex(format!("{name}-{face}-transmission.png"))
                });
            }
            m
        })
        .collect();
    let textures: Vec<Value> = (0..images.len())
        .map(|i| json!({"source": i, "sampler": 0}))
        .collect();
    let mut used = vec![
        "KHR_materials_sheen",
        "KHR_materials_anisotropy",
        "KHR_texture_transform",
    ];
    if transmission {
        used.push("KHR_materials_transmission");
    }
    let mut buffer = json!({"byteLength": bin.len()});
    if !embed {
        buffer["uri"] = json!(format!("{name}.bin"));
    }
    let doc = json!({
        "asset": {"version": "2.0", "generator": format!("drawloom {}", env!("CARGO_PKG_VERSION"))},
        "extensionsUsed": used,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name}],
        "meshes": [{"name": name, "primitives": primitives}],
        "materials": materials,
        "textures": textures,
        "images": image_json,
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}],
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors
    });
    (doc, bin)
}

/// A GLB container of `doc` and `bin`.
fn glb(doc: &Value, mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).unwrap_or_default();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A version-4 UUID from the bytes of `seed` (the same material gets the same id).
fn uuid4(seed: &[u8]) -> String {
    let mut h = [0u64; 2];
    for (k, part) in h.iter_mut().enumerate() {
        let mut x = 0xcbf2_9ce4_8422_2325u64 ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        for b in seed {
            x ^= u64::from(*b);
            x = x.wrapping_mul(0x0100_0000_01b3);
        }
        *part = x;
    }
    let mut b = [0u8; 16];
    b[..8].copy_from_slice(&h[0].to_be_bytes());
    b[8..].copy_from_slice(&h[1].to_be_bytes());
    b[6] = (b[6] & 0x0f) | 0x40;
    b[8] = (b[8] & 0x3f) | 0x80;
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..]
    )
}

/// The U3M 1.1 document: front, back and side (the front's maps), every field the schema asks.
fn u3m_document(name: &str, set: &BakedSet, transmission: bool, created: &str) -> Value {
    let [w, h] = set.size_mm;
    let dpi = json!({"x": set.width as f32 / (w / 25.4), "y": set.height as f32 / (h / 25.4)});
    let image = |file: String| json!({"width": w, "height": h, "dpi": dpi, "path": file, "repeat": {"rotation": 0.0, "mode": "normal"}});
    let scalar = |constant: f32, file: Option<String>| json!({"constant": constant, "texture": file.map(|f| json!({"factor": 1.0, "offset": 0.0, "image": image(f)}))});
    let face = |face: &str| {
        let f = |map: &str| Some(format!("{name}-{face}-{map}.png"));
        json!({
            "alpha": scalar(1.0, f("alpha")),
            "anisotropy_value": scalar(0.0, f("anisotropy-strength")),
            "anisotropy_rotation": scalar(0.0, f("anisotropy-rotation")),
            "clearcoat_value": scalar(0.0, None),
            "clearcoat_normal": {"constant": {"x": 0.0, "y": 0.0, "z": 1.0}, "texture": null},
            "clearcoat_roughness": scalar(0.0, None),
            "ior": scalar(1.4, None),
            "metalness": scalar(0.0, None),
            "normal": {"constant": {"x": 0.0, "y": 0.0, "z": 1.0}, "texture": {"scale": 1.0, "image": image(format!("{name}-{face}-normal.png"))}},
            "displacement": scalar(0.0, None),
            "roughness": scalar(0.7, f("roughness")),
            "sheen_value": scalar(1.0, None),
            "sheen_tint": scalar(1.0, None),
            "specular_value": scalar(0.5, None),
            "specular_tint": scalar(0.0, None),
            "subsurface_radius": scalar(0.0, None),
            "subsurface_value": scalar(0.0, None),
            "transmission": scalar(0.0, if transmission { f("transmission") } else { None }),
            "basecolor": {
                "constant": {"r": 1.0, "g": 1.0, "b": 1.0},
                "texture": {"mode": "multiply", "factor": {"r": 1.0, "g": 1.0, "b": 1.0}, "image": image(format!("{name}-{face}-basecolor.png"))}
            },
            "subsurface_color": {"constant": {"r": 1.0, "g": 1.0, "b": 1.0}, "texture": null},
            "shader": "principled",
            "preview": null
        })
    };
    json!({
        "schema": "1.1",
        "material": {
            "id": uuid4(format!("{name}{w}{h}").as_bytes()),
            "name": name,
            "description": format!("Woven cloth baked by drawloom {}: {w:.2} × {h:.2} mm", env!("CARGO_PKG_VERSION")),
            "created": created,
            "modified": created,
            "front": face("front"),
            "back": face("back"),
            "side": face("front"),
            "physics": null,
            "metadata": null
        },
        "custom": null
    })
}

/// A Blender script that builds a Principled BSDF from the set, on the active object.
fn blender_script(name: &str, set: &BakedSet) -> String {
    format!(
        r#"# Builds a Principled BSDF from drawloom's bake of "{name}" on the active object.
# Run it in Blender: blender --background scene.blend --python {name}-blender.py
# (or from the Text Editor). The texture covers {w:.2} × {h:.2} mm; UVs in metres give true scale.
import os
import bpy

here = os.path.dirname(os.path.abspath(__file__))

def image(face, kind, colour):
    img = bpy.data.images.load(os.path.join(here, "{name}-%s-%s.png" % (face, kind)), check_existing=True)
    img.colorspace_settings.name = "sRGB" if colour else "Non-Color"
    return img

def material(face):
    mat = bpy.data.materials.new("{name} " + face)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = nodes["Principled BSDF"]
    coords = nodes.new("ShaderNodeTexCoord")
    scale = nodes.new("ShaderNodeMapping")
    scale.inputs["Scale"].default_value = ({sx}, {sy}, 1.0)
    links.new(coords.outputs["UV"], scale.inputs["Vector"])
    def tex(kind, colour):
        node = nodes.new("ShaderNodeTexImage")
        node.image = image(face, kind, colour)
        links.new(scale.outputs["Vector"], node.inputs["Vector"])
        return node
    base = tex("basecolor", True)
    links.new(base.outputs["Color"], bsdf.inputs["Base Color"])
    links.new(base.outputs["Alpha"], bsdf.inputs["Alpha"])
    links.new(tex("roughness", False).outputs["Color"], bsdf.inputs["Roughness"])
    normal = nodes.new("ShaderNodeNormalMap")
    links.new(tex("normal", False).outputs["Color"], normal.inputs["Color"])
    links.new(normal.outputs["Normal"], bsdf.inputs["Normal"])
    aniso = tex("anisotropy-strength", False)
    for key in ("Anisotropic", "Specular Anisotropic"):
        if key in bsdf.inputs:
            links.new(aniso.outputs["Color"], bsdf.inputs[key])
    rot = tex("anisotropy-rotation", False)
    for key in ("Anisotropic Rotation", "Specular Anisotropic Rotation"):
        if key in bsdf.inputs:
            links.new(rot.outputs["Color"], bsdf.inputs[key])
    for key in ("Sheen", "Sheen Weight"):
        if key in bsdf.inputs:
            bsdf.inputs[key].default_value = 1.0
    if "Sheen Tint" in bsdf.inputs and bsdf.inputs["Sheen Tint"].type == "RGBA":
        links.new(tex("sheen", True).outputs["Color"], bsdf.inputs["Sheen Tint"])
    if "Sheen Roughness" in bsdf.inputs:
        bsdf.inputs["Sheen Roughness"].default_value = {sheen}
    if hasattr(mat, "blend_method"):
        mat.blend_method = "BLEND"
    return mat

obj = bpy.context.active_object
if obj is not None and obj.type == "MESH":
    obj.data.materials.clear()
    obj.data.materials.append(material("front"))
else:
    material("front")
material("back")
"#,
        w = set.size_mm[0],
        h = set.size_mm[1],
        sx = 1000.0 / set.size_mm[0],
        sy = 1000.0 / set.size_mm[1],
        sheen = SHEEN_ROUGHNESS,
    )
}

/// Write the whole set into `dir`; returns the files written.
pub fn write(
    dir: &Path,
    name: &str,
    set: &BakedSet,
    opts: &ExportOptions,
    created: &str,
) -> Result<Vec<String>> {
    output::create_folder(dir)?;
    let mut written = Vec::new();
    let mut pngs: Vec<(String, Vec<u8>)> = Vec::new();
    for (k, (_, face)) in FACES.iter().enumerate() {
        for map in texture_maps(&set.faces[k], opts.transmission) {
            let file = format!("{name}-{face}-{}.png", map.name);
            let bytes = png_bytes(
                set.width,
                set.height,
                map.channels,
                opts.depth,
                map.srgb,
                &map.values,
            )?;
            pngs.push((file, bytes));
            if let (true, Some(linear)) = (opts.exr, &map.linear) {
                let file = format!("{name}-{face}-{}.exr", map.name);
                output::save_exr(&dir.join(&file), set.width, set.height, linear)?;
                written.push(file);
            }
        }
    }
    // glTF takes its own packings; the grey maps are U3M's and Blender's.
    let gltf_maps = [
        "basecolor",
        "metallic-roughness",
        "normal",
        "sheen",
        "anisotropy",
        "transmission",
    ];
    let gltf_images: Vec<(String, Vec<u8>)> = pngs
        .iter()
        .filter(|(f, _)| gltf_maps.iter().any(|m| f.ends_with(&format!("-{m}.png"))))
        .cloned()
        .collect();
    let prims = match &opts.mesh {
        Some((mesh, mm_per_uv)) => mesh_primitives(mesh, mm_per_uv / 1000.0)?,
        None => plane(set.size_mm[0] / 1000.0, set.size_mm[1] / 1000.0),
    };
    if opts.glb {
        let (doc, bin) = gltf_document(name, set, &prims, &gltf_images, true, opts.transmission);
        let file = format!("{name}.glb");
        output::write_atomic(&dir.join(&file), &glb(&doc, bin))?;
        written.push(file);
    } else {
        let (doc, bin) = gltf_document(name, set, &prims, &gltf_images, false, opts.transmission);
        let file = format!("{name}.gltf");
        output::write_atomic(&dir.join(&file), &serde_json::to_vec_pretty(&doc)?)?;
        written.push(file);
        let file = format!("{name}.bin");
        output::write_atomic(&dir.join(&file), &bin)?;
        written.push(file);
    }
    for (file, bytes) in &pngs {
        output::write_atomic(&dir.join(file), bytes)?;
        written.push(file.clone());
    }
    let file = format!("{name}.u3m");
    let u3m = u3m_document(name, set, opts.transmission, created);
    output::write_atomic(&dir.join(&file), &serde_json::to_vec_pretty(&u3m)?)?;
    written.push(file);
    let file = format!("{name}-blender.py");
    output::write_atomic(&dir.join(&file), blender_script(name, set).as_bytes())?;
    written.push(file);
    Ok(written)
}

/// Today's date and time as RFC 3339, UTC, from the system clock.
pub fn now_rfc3339() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm, in our words).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

/// The light set-up in words.
pub fn light_name(l: BakeLight) -> String {
    match l {
        BakeLight::Sky => "a uniform sky".into(),
        BakeLight::Lamp(t) => format!("a lamp at {:.0}°", t.to_degrees()),
    }
}
