//! glTF 2.0 (`.gltf` with its buffers as files or data URIs, or `.glb`) read into a [`Mesh`].
//!
//! The `gltf` crate parses the JSON and the GLB container; everything after that is read here
//! from the JSON structures, because its accessor reader trusts the file: a `byteStride`
//! smaller than an element, an attribute naming a missing accessor or FLOAT indices panic
//! inside it, and a sparse accessor's count is allocated before it is checked. Here every
//! index is looked up, every view and stride is checked against its buffer, component types
//! are matched to what each attribute may be, and the triangles of every instance are counted
//! against the caller's budget before any vertex is decoded.
//!
//! What is read: every triangle primitive (triangles, strips and fans) of the default scene
//! (else the first), with its node transforms; `POSITION` (FLOAT VEC3), `TEXCOORD_0` (FLOAT,
//! or normalised UNSIGNED_BYTE or UNSIGNED_SHORT, VEC2), `NORMAL` (FLOAT VEC3) and indices
//! (UNSIGNED_BYTE, _SHORT or _INT), sparse accessors included. Primitives without UVs are
//! skipped. glTF's UV `v` runs down an image, so it is flipped to drawloom's upward `v`.

use std::path::Path;

use glam::{Mat3, Mat4, Quat, Vec2, Vec3};
use gltf::json::accessor::{ComponentType, GenericComponentType, IndexComponentType, Type};
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;
use gltf::json::{Accessor, Root};

use crate::limits::{self, LimitError};
use crate::mesh::{Mesh, MeshError};

/// Deepest node hierarchy followed (a cycle would be infinitely deep).
const MAX_NODE_DEPTH: usize = 256;
/// Most node visits, instances of reused nodes counted.
const MAX_NODE_VISITS: usize = 1 << 20;

fn bad(message: String) -> MeshError {
    MeshError::Gltf(message)
}

/// Read a glTF or GLB file; at most `budget` triangles, every instance counted.
pub(crate) fn load(path: &Path, budget: u64) -> Result<Mesh, MeshError> {
    let cap = limits::MESH_FILE_BYTES.value();
    let bytes = drawloom_wif::file::read_regular(path, cap)?;
    let (json, blob) = container(&bytes)?;
    let gltf = gltf::Gltf::from_slice_without_validation(json).map_err(MeshError::GltfSyntax)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let root = gltf.document.as_json();
    let buffers = load_buffers(root, blob, base, cap)?;
    read_root(root, &buffers, budget)
}

/// Read a glTF or GLB held in memory, whose buffers are all inside it (GLB or data URIs).
pub fn from_slice(bytes: &[u8], budget: u64) -> Result<Mesh, MeshError> {
    let (json, blob) = container(bytes)?;
    let gltf = gltf::Gltf::from_slice_without_validation(json).map_err(MeshError::GltfSyntax)?;
    let root = gltf.document.as_json();
    let buffers = load_buffers(root, blob, Path::new(""), 0)?;
    read_root(root, &buffers, budget)
}

const GLB_JSON: u32 = 0x4E4F_534A;
const GLB_BIN: u32 = 0x004E_4942;

/// The JSON and the binary chunk of a GLB, or the bytes themselves when they are glTF JSON.
/// Read here with checked arithmetic: the `gltf` crate's container reader overflows on a
/// chunk length past the file (found by fuzzing).
fn container(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), MeshError> {
    if !bytes.starts_with(b"glTF") {
        return Ok((bytes, None));
    }
    let word = |at: usize| -> Option<u32> {
        bytes
            .get(at..at.checked_add(4)?)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(bad("GLB: shorter than its 12-byte header".into()));
    };
    if version != 2 {
        return Err(bad(format!(
            "GLB version {version}: only version 2 is read"
        )));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(bad(format!(
            "GLB: the header says {length} bytes but the file holds {}",
            bytes.len()
        )));
    }
    let bytes = &bytes[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at < bytes.len() {
        let (Some(chunk_length), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(bad(format!("GLB: a chunk header cut off at byte {at}")));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_length as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                bad(format!(
                    "GLB: a chunk of {chunk_length} bytes at byte {at} runs past the file's {}",
                    bytes.len()
                ))
            })?;
        let data = &bytes[start..end];
        match kind {
            GLB_JSON if json.is_none() => json = Some(data),
            GLB_BIN if json.is_some() && bin.is_none() => bin = Some(data),
            GLB_JSON | GLB_BIN => {
                return Err(bad(format!(
                    "GLB: a JSON or BIN chunk out of place at byte {at}"
                )));
            }
            // Chunks of other kinds are to be ignored (glTF 2.0, GLB section).
            _ => {}
        }
        at = end;
    }
    let json = json.ok_or_else(|| bad("GLB: no JSON chunk".into()))?;
    // A JSON chunk that is itself a GLB would be read as one by the gltf crate.
    if json.starts_with(b"glTF") {
        return Err(bad("GLB: the JSON chunk is not JSON".into()));
    }
    Ok((json, bin))
}

/// Every buffer's bytes, cut to its declared length. External files are read only from
/// relative paths (no schemes, no absolute paths) and only when `file_cap > 0`.
fn load_buffers(
    root: &Root,
    blob: Option<&[u8]>,
    base: &Path,
    file_cap: u64,
) -> Result<Vec<Vec<u8>>, MeshError> {
    let mut out = Vec::with_capacity(root.buffers.len().min(1024));
    let mut total = 0u64;
    for (k, buffer) in root.buffers.iter().enumerate() {
        let length = buffer.byte_length.0;
        let mut data = match &buffer.uri {
            None => blob
                .ok_or_else(|| {
                    bad(format!(
                        "buffer {k} has no uri and the file has no GLB binary chunk"
                    ))
                })?
                .to_vec(),
            Some(uri) if uri.starts_with("data:") => {
                let b64 = uri
                    .split_once(";base64,")
                    .map(|(_, d)| d)
                    .ok_or_else(|| bad(format!("buffer {k}: a data URI that is not base64")))?;
                decode_base64(b64)
                    .ok_or_else(|| bad(format!("buffer {k}: a data URI with bad base64")))?
            }
            Some(uri) => {
                let relative = percent_decode(uri)
                    .filter(|p| is_relative_file(p))
                    .ok_or_else(|| {
                        bad(format!(
                            "buffer {k}: uri \"{}\": only relative file paths and data: URIs are read",
                            crate::scene_file::clip(uri)
                        ))
                    })?;
                if file_cap == 0 {
                    return Err(bad(format!(
                        "buffer {k}: uri \"{}\": external buffers cannot be read here",
                        crate::scene_file::clip(uri)
                    )));
                }
                total = total.saturating_add(length);
                if let Err(e) = limits::MESH_FILE_BYTES.check(total) {
                    return Err(MeshError::TooLarge(e));
                }
                drawloom_wif::file::read_regular(&base.join(relative), file_cap)?
            }
        };
        if (data.len() as u64) < length {
            return Err(bad(format!(
                "buffer {k} says it has {length} bytes but holds {}",
                data.len()
            )));
        }
        data.truncate(length as usize);
        out.push(data);
    }
    Ok(out)
}

/// A URI reference that names a file below or beside the glTF: no scheme, not absolute.
fn is_relative_file(p: &str) -> bool {
    let path = Path::new(p);
    !p.is_empty()
        && !path.is_absolute()
        && !p.starts_with('\\')
        && !p.split('/').next().is_some_and(|first| first.contains(':'))
}

/// `%XX` escapes decoded; `None` on a bad escape or bytes that are not UTF-8.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            let hex = std::str::from_utf8(bytes.get(k + 1..k + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn generic_kind(c: &Checked<GenericComponentType>) -> Option<ComponentType> {
    match c {
        Checked::Valid(c) => Some(c.0),
        Checked::Invalid => None,
    }
}

fn index_kind(c: &Checked<IndexComponentType>) -> Option<ComponentType> {
    match c {
        Checked::Valid(c) => Some(c.0),
        Checked::Invalid => None,
    }
}

/// Bytes per component.
fn component_size(c: ComponentType) -> u64 {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

fn components(t: Type) -> u64 {
    match t {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 | Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

/// One component at `at` as a number; normalised integers map to [0, 1] (unsigned).
fn component(bytes: &[u8], at: usize, c: ComponentType, normalized: bool) -> f64 {
    // f64 so that UNSIGNED_INT indices stay exact.
    let b = |n: usize| &bytes[at..at + n];
    match c {
        ComponentType::F32 => f32::from_le_bytes(b(4).try_into().unwrap_or_default()) as f64,
        ComponentType::U32 => u32::from_le_bytes(b(4).try_into().unwrap_or_default()) as f64,
        ComponentType::U16 => {
            let v = u16::from_le_bytes(b(2).try_into().unwrap_or_default()) as f64;
            if normalized { v / 65535.0 } else { v }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes(b(2).try_into().unwrap_or_default()) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = bytes[at] as f64;
            if normalized { v / 255.0 } else { v }
        }
        ComponentType::I8 => {
            let v = bytes[at] as i8 as f64;
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
    }
}

/// A checked accessor: where its elements lie and how to read them.
struct CheckedAccessor<'a> {
    index: usize,
    accessor: &'a Accessor,
    count: u64,
    kind: ComponentType,
    n: u64,
}

/// Look up and check accessor `index`, used as `what`, against the allowed component types
/// and element type.
fn check_accessor<'a>(
    root: &'a Root,
    buffers: &[Vec<u8>],
    index: usize,
    what: &str,
    allowed: &[ComponentType],
    want: Type,
) -> Result<CheckedAccessor<'a>, MeshError> {
    let accessor = root.accessors.get(index).ok_or_else(|| {
        bad(format!(
            "{what} names accessor {index}, but the file has {} accessors",
            root.accessors.len()
        ))
    })?;
    let Some(kind) = generic_kind(&accessor.component_type) else {
        return Err(bad(format!(
            "accessor {index} ({what}) has an unknown componentType"
        )));
    };
    let Checked::Valid(t) = accessor.type_ else {
        return Err(bad(format!(
            "accessor {index} ({what}) has an unknown type"
        )));
    };
    if t != want || !allowed.contains(&kind) {
        return Err(bad(format!(
            "accessor {index} ({what}) is {} {}: expected {} of {}",
            component_name(kind),
            type_name(t),
            type_name(want),
            allowed
                .iter()
                .map(|c| component_name(*c))
                .collect::<Vec<_>>()
                .join(" or ")
        )));
    }
    let count = accessor.count.0;
    let n = components(t);
    let elem = component_size(kind) * n;
    if let Some(view_index) = accessor.buffer_view {
        let offset = accessor.byte_offset.map_or(0, |o| o.0);
        let stride = view_span(root, buffers, view_index.value(), index, what, elem)?.1;
        let view_len = root.buffer_views[view_index.value()].byte_length.0;
        let end = count
            .checked_sub(1)
            .and_then(|last| last.checked_mul(stride))
            .and_then(|x| x.checked_add(offset))
            .and_then(|x| x.checked_add(elem))
            .unwrap_or(if count == 0 { 0 } else { u64::MAX });
        if count > 0 && end > view_len {
            return Err(bad(format!(
                "accessor {index} ({what}): {count} elements of {elem} bytes from offset {offset} \
                 run past the {view_len} bytes of bufferView {}",
                view_index.value()
            )));
        }
        if offset % component_size(kind) != 0 {
            return Err(bad(format!(
                "accessor {index} ({what}): byteOffset {offset} is not a multiple of its \
                 component size"
            )));
        }
    } else if accessor.sparse.is_none() {
        return Err(bad(format!(
            "accessor {index} ({what}) has neither a bufferView nor sparse values"
        )));
    }
    if let Some(sparse) = &accessor.sparse {
        let m = sparse.count.0;
        if m == 0 || m > count {
            return Err(bad(format!(
                "accessor {index} ({what}): sparse count {m} must be 1 to the accessor's count {count}"
            )));
        }
        let Some(ikind) = index_kind(&sparse.indices.component_type) else {
            return Err(bad(format!(
                "accessor {index} ({what}): sparse indices of an unknown componentType"
            )));
        };
        if !matches!(
            ikind,
            ComponentType::U8 | ComponentType::U16 | ComponentType::U32
        ) {
            return Err(bad(format!(
                "accessor {index} ({what}): sparse indices are {}: expected an unsigned integer type",
                component_name(ikind)
            )));
        }
        for (view, offset, size, part) in [
            (
                sparse.indices.buffer_view.value(),
                sparse.indices.byte_offset.0,
                component_size(ikind),
                "indices",
            ),
            (
                sparse.values.buffer_view.value(),
                sparse.values.byte_offset.0,
                elem,
                "values",
            ),
        ] {
            view_span(root, buffers, view, index, what, 1)?;
            let view_len = root.buffer_views[view].byte_length.0;
            let end = m
                .checked_mul(size)
                .and_then(|x| x.checked_add(offset))
                .unwrap_or(u64::MAX);
            if end > view_len {
                return Err(bad(format!(
                    "accessor {index} ({what}): {m} sparse {part} of {size} bytes run past \
                     the {view_len} bytes of bufferView {view}"
                )));
            }
        }
    }
    Ok(CheckedAccessor {
        index,
        accessor,
        count,
        kind,
        n,
    })
}

/// Check buffer view `view` (used by accessor `accessor` with `elem`-byte elements): its
/// buffer exists and holds it, its stride fits. Returns its start in the buffer and the stride.
fn view_span(
    root: &Root,
    buffers: &[Vec<u8>],
    view: usize,
    accessor: usize,
    what: &str,
    elem: u64,
) -> Result<(u64, u64), MeshError> {
    let v = root.buffer_views.get(view).ok_or_else(|| {
        bad(format!(
            "accessor {accessor} ({what}) names bufferView {view}, but the file has {}",
            root.buffer_views.len()
        ))
    })?;
    let buffer = v.buffer.value();
    let data = buffers.get(buffer).ok_or_else(|| {
        bad(format!(
            "bufferView {view} names buffer {buffer}, but the file has {}",
            buffers.len()
        ))
    })?;
    let start = v.byte_offset.map_or(0, |o| o.0);
    let end = start.saturating_add(v.byte_length.0);
    if end > data.len() as u64 {
        return Err(bad(format!(
            "bufferView {view}: bytes {start} to {end} run past the {} bytes of buffer {buffer}",
            data.len()
        )));
    }
    let stride = match v.byte_stride {
        Some(s) => {
            let s = s.0 as u64;
            if s < elem || s > 252 {
                return Err(bad(format!(
                    "bufferView {view}: byteStride {s} must be from accessor {accessor}'s \
                     {elem}-byte elements to 252"
                )));
            }
            s
        }
        None => elem,
    };
    Ok((start, stride))
}

/// Decode a checked accessor into `N`-component rows of f64.
fn decode<const N: usize>(
    root: &Root,
    buffers: &[Vec<u8>],
    a: &CheckedAccessor<'_>,
    what: &str,
) -> Result<Vec<[f32; N]>, MeshError> {
    debug_assert_eq!(a.n as usize, N);
    let size = component_size(a.kind) as usize;
    let normalized = a.accessor.normalized;
    let mut out = vec![[0.0f32; N]; a.count as usize];
    if let Some(view) = a.accessor.buffer_view {
        let v = &root.buffer_views[view.value()];
        let data = &buffers[v.buffer.value()];
        let start = v.byte_offset.map_or(0, |o| o.0) as usize
            + a.accessor.byte_offset.map_or(0, |o| o.0) as usize;
        let stride = v.byte_stride.map_or(size * N, |s| s.0);
        for (k, row) in out.iter_mut().enumerate() {
            let at = start + k * stride;
            for (c, x) in row.iter_mut().enumerate() {
                *x = component(data, at + c * size, a.kind, normalized) as f32;
            }
        }
    }
    if let Some(sparse) = &a.accessor.sparse {
        let iv = &root.buffer_views[sparse.indices.buffer_view.value()];
        let vv = &root.buffer_views[sparse.values.buffer_view.value()];
        let Some(ikind) = index_kind(&sparse.indices.component_type) else {
            return Err(bad(format!(
                "accessor {} ({what}): bad sparse indices",
                a.index
            )));
        };
        let isize_ = component_size(ikind) as usize;
        let idata = &buffers[iv.buffer.value()];
        let vdata = &buffers[vv.buffer.value()];
        let istart =
            iv.byte_offset.map_or(0, |o| o.0) as usize + sparse.indices.byte_offset.0 as usize;
        let vstart =
            vv.byte_offset.map_or(0, |o| o.0) as usize + sparse.values.byte_offset.0 as usize;
        for j in 0..sparse.count.0 as usize {
            let target = component(idata, istart + j * isize_, ikind, false) as u64;
            let row = out.get_mut(target as usize).ok_or_else(|| {
                bad(format!(
                    "accessor {} ({what}): sparse index {target} is past its {} elements",
                    a.index, a.count
                ))
            })?;
            for (c, x) in row.iter_mut().enumerate() {
                *x = component(vdata, vstart + (j * N + c) * size, a.kind, normalized) as f32;
            }
        }
    }
    Ok(out)
}

/// Decode an index accessor exactly (no sparse part: glTF indices are plain).
fn decode_indices(
    root: &Root,
    buffers: &[Vec<u8>],
    a: &CheckedAccessor<'_>,
) -> Result<Vec<u64>, MeshError> {
    if a.accessor.sparse.is_some() || a.accessor.buffer_view.is_none() {
        return Err(bad(format!(
            "accessor {}: sparse indices of triangles are not read",
            a.index
        )));
    }
    let size = component_size(a.kind) as usize;
    let v = &root.buffer_views[a.accessor.buffer_view.map_or(0, |b| b.value())];
    let data = &buffers[v.buffer.value()];
    let start = v.byte_offset.map_or(0, |o| o.0) as usize
        + a.accessor.byte_offset.map_or(0, |o| o.0) as usize;
    let stride = v.byte_stride.map_or(size, |s| s.0);
    Ok((0..a.count as usize)
        .map(|k| component(data, start + k * stride, a.kind, false) as u64)
        .collect())
}

/// One triangle primitive, checked: its accessors and how many triangles it makes.
struct Prim<'a> {
    what: String,
    positions: CheckedAccessor<'a>,
    uvs: CheckedAccessor<'a>,
    normals: Option<CheckedAccessor<'a>>,
    indices: Option<CheckedAccessor<'a>>,
    mode: Mode,
    triangles: u64,
}

/// Check mesh `m`'s primitives; `missing_uvs` notes primitives skipped for want of UVs.
fn check_mesh<'a>(
    root: &'a Root,
    buffers: &[Vec<u8>],
    m: usize,
    missing_uvs: &mut bool,
) -> Result<Vec<Prim<'a>>, MeshError> {
    let mesh = &root.meshes[m];
    let mut out = Vec::new();
    for (p, prim) in mesh.primitives.iter().enumerate() {
        let what = format!("mesh {m} primitive {p}");
        let Checked::Valid(mode) = prim.mode else {
            return Err(bad(format!("{what} has an unknown mode")));
        };
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            continue;
        }
        let attr = |s: Semantic| {
            prim.attributes
                .iter()
                .find(|(k, _)| matches!(k, Checked::Valid(x) if *x == s))
                .map(|(_, v)| v.value())
        };
        let Some(pos) = attr(Semantic::Positions) else {
            continue;
        };
        let Some(uv) = attr(Semantic::TexCoords(0)) else {
            *missing_uvs = true;
            continue;
        };
        let positions = check_accessor(
            root,
            buffers,
            pos,
            &format!("POSITION of {what}"),
            &[ComponentType::F32],
            Type::Vec3,
        )?;
        let uvs = check_accessor(
            root,
            buffers,
            uv,
            &format!("TEXCOORD_0 of {what}"),
            &[ComponentType::F32, ComponentType::U8, ComponentType::U16],
            Type::Vec2,
        )?;
        if uvs.kind != ComponentType::F32 && !uvs.accessor.normalized {
            return Err(bad(format!(
                "accessor {uv} (TEXCOORD_0 of {what}) is integer but not normalized"
            )));
        }
        let normals = attr(Semantic::Normals)
            .map(|n| {
                check_accessor(
                    root,
                    buffers,
                    n,
                    &format!("NORMAL of {what}"),
                    &[ComponentType::F32],
                    Type::Vec3,
                )
            })
            .transpose()?;
        let vertices = positions.count;
        let most = limits::TRIANGLES.value().saturating_mul(3);
        if vertices > most {
            return Err(MeshError::TooLarge(LimitError {
                cap: limits::TRIANGLES,
                asked: vertices / 3,
                limit: limits::TRIANGLES.value(),
            }));
        }
        for (name, other) in [("TEXCOORD_0", Some(&uvs)), ("NORMAL", normals.as_ref())] {
            if let Some(o) = other.filter(|o| o.count != vertices) {
                return Err(bad(format!(
                    "{what}: {name} has {} elements but POSITION has {vertices}",
                    o.count
                )));
            }
        }
        let indices = prim
            .indices
            .map(|i| {
                check_accessor(
                    root,
                    buffers,
                    i.value(),
                    &format!("indices of {what}"),
                    &[ComponentType::U8, ComponentType::U16, ComponentType::U32],
                    Type::Scalar,
                )
            })
            .transpose()?;
        let n = indices.as_ref().map_or(vertices, |i| i.count);
        let triangles = match mode {
            Mode::Triangles => {
                if n % 3 != 0 {
                    return Err(bad(format!(
                        "{what}: {n} vertex indices do not make whole triangles"
                    )));
                }
                n / 3
            }
            _ => n.saturating_sub(2),
        };
        out.push(Prim {
            what,
            positions,
            uvs,
            normals,
            indices,
            mode,
            triangles,
        });
    }
    Ok(out)
}

/// A node's local transform, checked for finite numbers.
fn local_transform(root: &Root, k: usize) -> Result<Mat4, MeshError> {
    let node = &root.nodes[k];
    let m = match node.matrix {
        Some(m) => Mat4::from_cols_array(&m),
        None => Mat4::from_scale_rotation_translation(
            node.scale.map_or(Vec3::ONE, Vec3::from),
            node.rotation
                .map_or(Quat::IDENTITY, |q| Quat::from_array(q.0).normalize()),
            node.translation.map_or(Vec3::ZERO, Vec3::from),
        ),
    };
    if !m.is_finite() {
        return Err(bad(format!("node {k} has a transform that is not finite")));
    }
    Ok(m)
}

/// Walk the scene's nodes: every instance of a mesh with its world transform.
fn instances(root: &Root) -> Result<Vec<(usize, Mat4)>, MeshError> {
    let scene = match root.scene {
        Some(s) => s.value(),
        None => 0,
    };
    let Some(scene) = root.scenes.get(scene) else {
        return Err(bad(if root.scenes.is_empty() {
            "the file has no scene".to_string()
        } else {
            format!("the default scene {scene} does not exist")
        }));
    };
    let node_at = |k: usize, from: &str| -> Result<usize, MeshError> {
        if k < root.nodes.len() {
            Ok(k)
        } else {
            Err(bad(format!(
                "{from} names node {k}, but the file has {} nodes",
                root.nodes.len()
            )))
        }
    };
    let mut stack = Vec::new();
    for n in &scene.nodes {
        stack.push((node_at(n.value(), "the scene")?, Mat4::IDENTITY, 0usize));
    }
    let mut out = Vec::new();
    let mut visits = 0usize;
    while let Some((k, parent, depth)) = stack.pop() {
        visits += 1;
        if visits > MAX_NODE_VISITS {
            return Err(bad(format!(
                "the scene's nodes, counted with every reuse, pass {MAX_NODE_VISITS}"
            )));
        }
        if depth > MAX_NODE_DEPTH {
            return Err(bad(format!(
                "node {k} lies deeper than {MAX_NODE_DEPTH} levels: the hierarchy has a cycle?"
            )));
        }
        let m = parent * local_transform(root, k)?;
        let node = &root.nodes[k];
        if let Some(mesh) = node.mesh {
            let mesh = mesh.value();
            if mesh >= root.meshes.len() {
                return Err(bad(format!(
                    "node {k} names mesh {mesh}, but the file has {} meshes",
                    root.meshes.len()
                )));
            }
            out.push((mesh, m));
        }
        for c in node.children.iter().flatten() {
            stack.push((node_at(c.value(), &format!("node {k}"))?, m, depth + 1));
        }
    }
    Ok(out)
}

fn read_root(root: &Root, buffers: &[Vec<u8>], budget: u64) -> Result<Mesh, MeshError> {
    let instances = instances(root)?;
    // Check each mesh used once, and count the triangles of every instance before decoding.
    let mut checked: Vec<Option<Vec<Prim<'_>>>> = (0..root.meshes.len()).map(|_| None).collect();
    let mut missing_uvs = false;
    let mut total = 0u64;
    let mut vertices = 0u64;
    for (m, _) in &instances {
        if checked[*m].is_none() {
            checked[*m] = Some(check_mesh(root, buffers, *m, &mut missing_uvs)?);
        }
        let prims = checked[*m].iter().flatten();
        let tris: u64 = prims.clone().map(|p| p.triangles).sum();
        let verts: u64 = prims.map(|p| p.positions.count).sum();
        total = total.saturating_add(tris);
        vertices = vertices.saturating_add(verts);
        // Unused vertices cost memory too: at most three per triangle allowed.
        if total > budget || vertices > budget.saturating_mul(3) {
            return Err(MeshError::TooLarge(LimitError {
                cap: limits::TRIANGLES,
                asked: total.max(vertices / 3),
                limit: budget,
            }));
        }
    }
    // Decode each mesh once; place each instance.
    type Decoded = (Vec<Vec3>, Vec<Vec2>, Option<Vec<Vec3>>, Vec<[u32; 3]>);
    let mut decoded: Vec<Option<Vec<Decoded>>> = (0..root.meshes.len()).map(|_| None).collect();
    let mut mesh = Mesh::default();
    let mut all_normals = true;
    for (m, world) in &instances {
        if decoded[*m].is_none() {
            let mut prims = Vec::new();
            for p in checked[*m].iter().flatten() {
                prims.push(decode_prim(root, buffers, p)?);
            }
            decoded[*m] = Some(prims);
        }
        let normal_matrix = Mat3::from_mat4(*world).inverse().transpose();
        for (positions, uvs, normals, triangles) in decoded[*m].iter().flatten() {
            let base = mesh.positions.len() as u32;
            mesh.positions
                .extend(positions.iter().map(|p| world.transform_point3(*p)));
            mesh.uvs.extend_from_slice(uvs);
            match normals {
                Some(ns) if all_normals => mesh.normals.extend(
                    ns.iter()
                        .map(|n| (normal_matrix * *n).normalize_or(Vec3::Z)),
                ),
                _ => all_normals = false,
            }
            mesh.triangles
                .extend(triangles.iter().map(|t| t.map(|i| base + i)));
        }
    }
    if mesh.triangles.is_empty() {
        return Err(if missing_uvs {
            MeshError::NoUvs
        } else {
            bad("the scene has no triangle primitives".into())
        });
    }
    if !all_normals {
        mesh.normals.clear();
    }
    Ok(mesh)
}

/// Decode one checked primitive: positions, flipped UVs, normals, triangles.
#[allow(clippy::type_complexity)]
fn decode_prim(
    root: &Root,
    buffers: &[Vec<u8>],
    p: &Prim<'_>,
) -> Result<(Vec<Vec3>, Vec<Vec2>, Option<Vec<Vec3>>, Vec<[u32; 3]>), MeshError> {
    let positions: Vec<Vec3> = decode::<3>(root, buffers, &p.positions, &p.what)?
        .into_iter()
        .map(Vec3::from)
        .collect();
    let uvs: Vec<Vec2> = decode::<2>(root, buffers, &p.uvs, &p.what)?
        .into_iter()
        .map(|v| Vec2::new(v[0], 1.0 - v[1]))
        .collect();
    let normals = p
        .normals
        .as_ref()
        .map(|n| {
            decode::<3>(root, buffers, n, &p.what)
                .map(|v| v.into_iter().map(Vec3::from).collect::<Vec<_>>())
        })
        .transpose()?;
    let n = positions.len() as u64;
    let index: Vec<u32> = match &p.indices {
        Some(a) => decode_indices(root, buffers, a)?
            .into_iter()
            .map(|i| {
                if i < n {
                    Ok(i as u32)
                } else {
                    Err(bad(format!(
                        "accessor {} (indices of {}): index {i} is past the {n} vertices",
                        a.index, p.what
                    )))
                }
            })
            .collect::<Result<_, _>>()?,
        None => (0..n as u32).collect(),
    };
    let triangles: Vec<[u32; 3]> = match p.mode {
        Mode::Triangles => index.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => (0..index.len().saturating_sub(2))
            .map(|k| {
                if k % 2 == 0 {
                    [index[k], index[k + 1], index[k + 2]]
                } else {
                    [index[k + 1], index[k], index[k + 2]]
                }
            })
            .collect(),
        _ => (1..index.len().saturating_sub(1))
            .map(|k| [index[0], index[k], index[k + 1]])
            .collect(),
    };
    Ok((positions, uvs, normals, triangles))
}

/// Standard base64 (with or without padding); `None` on a character outside the alphabet.
fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let bytes: Vec<u8> = text
        .bytes()
        .filter(|&c| c != b'=' && !c.is_ascii_whitespace())
        .collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * k as u32);
        }
        let n = chunk.len();
        if n < 2 {
            return None;
        }
        out.push((acc >> 16) as u8);
        if n > 2 {
            out.push((acc >> 8) as u8);
        }
        if n > 3 {
            out.push(acc as u8);
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_uris_decode() {
        assert_eq!(decode_base64("aGVsbG8="), Some(b"hello".to_vec()));
        assert_eq!(decode_base64("a$=="), None);
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("a%2"), None);
        assert!(is_relative_file("buffers/a.bin"));
        assert!(!is_relative_file("/etc/passwd"));
        assert!(!is_relative_file("http://example.com/a.bin"));
        assert!(!is_relative_file("C:/a.bin"));
    }
}
