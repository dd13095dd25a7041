//! Triangle meshes with UVs and normals, and the built-in shapes: a plane, a sphere, and a
//! draped cloth with real folds.
//!
//! The warp follows the mesh's `v`: at a hit, `t_warp` is `∂p/∂v` made orthogonal to the
//! normal, so tangents come from the UVs (per triangle, from its UV edges).

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

/// A triangle mesh. Every vertex has a position, a normal and a UV.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals (unit).
    pub normals: Vec<Vec3>,
    /// Vertex UVs.
    pub uvs: Vec<Vec2>,
    /// Triangles, counter-clockwise seen from the side the normals point to.
    pub triangles: Vec<[u32; 3]>,
}

/// What a mesh cannot be, or why its file cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no UVs, so cloth cannot be laid on it.
    #[error("the mesh has no UVs; cloth needs them to lay out the weave")]
    NoUvs,
    /// A triangle names a vertex the mesh does not have.
    #[error("triangle {triangle} names a vertex the mesh does not have")]
    BadIndex {
        /// The triangle.
        triangle: usize,
    },
    /// Attribute arrays of different lengths.
    #[error("positions, normals and UVs differ in number")]
    Mismatch,
    /// A position, normal or UV is NaN or infinite.
    #[error("a position, normal or UV is not a finite number")]
    NotFinite,
    /// The file could not be read (not a regular file, too large, or the OS refused).
    #[error(transparent)]
    File(#[from] drawloom_wif::file::FileError),
    /// The OBJ reader refused the file.
    #[error("not a Wavefront OBJ file that can be read")]
    Obj(#[source] tobj::LoadError),
    /// An OBJ face names a position, UV or normal the file does not have (by then).
    #[error("line {line}: a face names {what} {index}, but the file has {count} by then")]
    ObjIndex {
        /// 1-based line.
        line: usize,
        /// `position`, `UV` or `normal`.
        what: &'static str,
        /// The index as written.
        index: i64,
        /// How many the file had declared.
        count: u64,
    },
    /// The OBJ file has no faces: empty, or not an OBJ file at all.
    #[error("no faces: empty, or not a Wavefront OBJ file")]
    NoFaces,
    /// The glTF JSON or GLB container cannot be parsed.
    #[error("not a glTF 2.0 or GLB file that can be read")]
    GltfSyntax(#[source] gltf::Error),
    /// The glTF file parses but its accessors, views, buffers or nodes are wrong; the message
    /// names which.
    #[error("{0}")]
    Gltf(String),
    /// The mesh has more triangles than the scene may still hold.
    #[error("the mesh is too large")]
    TooLarge(#[source] crate::limits::LimitError),
}

/// `(∂p/∂u, ∂p/∂v)` of a triangle from its edges `e1`, `e2` and their UV edges `d1`, `d2`, or
/// `None` where the UVs are degenerate: the one place the renderer, the demo's true scale and
/// the glTF export's tangents get them from.
#[inline]
pub fn uv_derivatives(e1: Vec3, e2: Vec3, d1: Vec2, d2: Vec2) -> Option<(Vec3, Vec3)> {
    let det = d1.x * d2.y - d1.y * d2.x;
    if det.abs() <= 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    Some(((e1 * d2.y - e2 * d1.y) * inv, (e2 * d1.x - e1 * d2.x) * inv))
}

impl Mesh {
    /// Check the mesh; compute face normals where it has none. A mesh may have no UVs at
    /// all (`uvs` empty: what needs none, a diffuse material, takes it), but not some.
    pub fn validated(mut self) -> Result<Mesh, MeshError> {
        if !self.uvs.is_empty() && self.uvs.len() != self.positions.len() {
            return Err(MeshError::Mismatch);
        }
        let n = self.positions.len() as u32;
        for (k, t) in self.triangles.iter().enumerate() {
            if t.iter().any(|&i| i >= n) {
                return Err(MeshError::BadIndex { triangle: k });
            }
        }
        if self.normals.is_empty() {
            self.normals = vec![Vec3::ZERO; self.positions.len()];
            for t in &self.triangles {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                let n = (b - a).cross(c - a);
                for &i in t {
                    self.normals[i as usize] += n;
                }
            }
            for n in &mut self.normals {
                *n = n.normalize_or(Vec3::Z);
            }
        }
        if self.normals.len() != self.positions.len() {
            return Err(MeshError::Mismatch);
        }
        let finite = self.positions.iter().all(|p| p.is_finite())
            && self.normals.iter().all(|p| p.is_finite())
            && self.uvs.iter().all(|p| p.is_finite());
        if !finite {
            return Err(MeshError::NotFinite);
        }
        Ok(self)
    }

    /// Read a Wavefront OBJ file: every object in it, triangulated, with one index per
    /// vertex (positions, UVs and normals unified); at most `budget` triangles. OBJ's `v = 0`
    /// is the bottom of a texture; drawloom's `v` runs the same way, so the warp follows the
    /// file's `v`. `mtllib` is never followed: the materials are not used, and a mesh must not
    /// make drawloom open other files.
    pub fn load_obj(path: &std::path::Path, budget: u64) -> Result<Mesh, MeshError> {
        let bytes = drawloom_wif::file::read_regular(path, crate::limits::MESH_FILE_BYTES.value())?;
        Mesh::from_obj_bytes(&bytes, budget)
    }

    /// Read a Wavefront OBJ file held in memory (see [`Mesh::load_obj`]).
    pub fn from_obj_bytes(bytes: &[u8], budget: u64) -> Result<Mesh, MeshError> {
        check_obj_faces(bytes)?;
        let (models, _) = tobj::load_obj_buf(
            &mut std::io::Cursor::new(bytes),
            &tobj::GPU_LOAD_OPTIONS,
            |_| Err(tobj::LoadError::OpenFileFailed),
        )
        .map_err(MeshError::Obj)?;
        let triangles: u64 = models.iter().map(|m| m.mesh.indices.len() as u64 / 3).sum();
        if triangles == 0 {
            return Err(MeshError::NoFaces);
        }
        if triangles > budget {
            return Err(MeshError::TooLarge(crate::limits::LimitError {
                cap: crate::limits::TRIANGLES,
                asked: triangles,
                limit: budget,
            }));
        }
        let mut mesh = Mesh::default();
        let mut any_uvs = true;
        for m in &models {
            let g = &m.mesh;
            let base = mesh.positions.len() as u32;
            let n = g.positions.len() / 3;
            if g.texcoords.len() / 2 != n {
                any_uvs = false;
            }
            for k in 0..n {
                mesh.positions.push(Vec3::new(
                    g.positions[3 * k],
                    g.positions[3 * k + 1],
                    g.positions[3 * k + 2],
                ));
                if g.normals.len() == 3 * n {
                    mesh.normals.push(Vec3::new(
                        g.normals[3 * k],
                        g.normals[3 * k + 1],
                        g.normals[3 * k + 2],
                    ));
                }
                if g.texcoords.len() == 2 * n {
                    mesh.uvs
                        .push(Vec2::new(g.texcoords[2 * k], g.texcoords[2 * k + 1]));
                }
            }
            for t in g.indices.chunks_exact(3) {
                mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
            }
        }
        if !any_uvs {
            // Some objects without UVs: the mesh has none (what needs them refuses it).
            mesh.uvs.clear();
        }
        if mesh.normals.len() != mesh.positions.len() {
            // Some objects without normals: compute them all from the faces.
            mesh.normals.clear();
        }
        mesh.validated()
    }

    /// Read a glTF 2.0 file (`.gltf` with its buffers as files or data URIs, or `.glb`);
    /// at most `budget` triangles, every instance counted. See `gltf_mesh.rs` for what is
    /// read and checked.
    pub fn load_gltf(path: &std::path::Path, budget: u64) -> Result<Mesh, MeshError> {
        crate::gltf_mesh::load(path, budget)?.validated()
    }

    /// Read a glTF or GLB held in memory whose buffers are inside it.
    pub fn from_gltf_bytes(bytes: &[u8], budget: u64) -> Result<Mesh, MeshError> {
        crate::gltf_mesh::from_slice(bytes, budget)?.validated()
    }

    /// Apply a transform (positions by `m`, normals by its inverse transpose).
    pub fn transformed(mut self, m: glam::Affine3A) -> Mesh {
        let nm = glam::Mat3::from(m.matrix3).inverse().transpose();
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        for n in &mut self.normals {
            *n = (nm * *n).normalize_or(Vec3::Z);
        }
        self
    }

    /// A `w × h` rectangle in the `xy` plane, centred on the origin, facing `+z`, with UVs
    /// from 0 to 1.
    pub fn plane(w: f32, h: f32) -> Mesh {
        Mesh::grid(1, 1, |u, v| {
            (Vec3::new((u - 0.5) * w, (v - 0.5) * h, 0.0), Vec3::Z)
        })
    }

    /// A sphere of radius `r` at the origin, `v` from pole to pole (so the warp runs along
    /// meridians) and `u` around.
    pub fn sphere(r: f32, segments: u32) -> Mesh {
        let seg = segments.max(4);
        Mesh::grid(2 * seg, seg, |u, v| {
            let (phi, theta) = (u * TAU, v * PI);
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                -theta.cos(),
            );
            (n * r, n)
        })
    }

    /// A cloth draped over a bar, as a curtain or a tablecloth's edge hangs: `w × h`, hanging
    /// from the top edge at `z = 0` along `x`, falling in folds along `−y` and billowing in
    /// `z`; `folds` deep folds across its width, with smaller ripples. Its lowest `curl` of
    /// height turns up and towards `+z`, so the back of the cloth faces the front there.
    pub fn drape(w: f32, h: f32, folds: f32, depth: f32, res: u32) -> Mesh {
        Mesh::drape_curled(w, h, folds, depth, 0.0, res)
    }

    /// [`Mesh::drape`] with the lowest `curl` (a fraction of `h`) of the cloth turned up.
    pub fn drape_curled(w: f32, h: f32, folds: f32, depth: f32, curl: f32, res: u32) -> Mesh {
        let curl = curl.clamp(0.0, 0.5);
        let flat = |u: f32, v: f32| -> Vec3 {
            // v = 1 at the top edge. Folds deepen towards the hem; the hem swings forward.
            let hang = 1.0 - v;
            let amp = depth * (0.35 + 0.65 * hang);
            let x = (u - 0.5) * w;
            let phase = TAU * folds * u;
            let z = amp * phase.sin()
                + 0.25 * amp * (2.3 * phase + 1.3 * hang).sin()
                + 0.3 * depth * hang * hang;
            let y = -hang * h + 0.02 * h * (phase * 0.5).cos() * hang;
            Vec3::new(x, y, z)
        };
        // The hem curls up over an arc of 160°, rising most at the middle of the width.
        let f = |u: f32, v: f32| -> Vec3 {
            let v0 = curl;
            if curl <= 0.0 || v >= v0 {
                return flat(u, v);
            }
            let start = flat(u, v0);
            let len = curl * h;
            let lift = 0.6 + 0.4 * (PI * u).sin();
            let radius = len / (0.9 * PI) * lift.max(0.3);
            let a = (v0 - v) * h / radius;
            start + Vec3::new(0.0, -radius * a.sin(), radius * (1.0 - a.cos()))
        };
        let e = 1e-3;
        Mesh::grid(res.max(2), res.max(2), |u, v| {
            let p = f(u, v);
            let du = f(u + e, v) - f(u - e, v);
            let dv = f(u, v + e) - f(u, v - e);
            (p, du.cross(dv).normalize_or(Vec3::Z))
        })
    }

    /// A grid of `nu × nv` quads over `(u, v) ∈ [0, 1]²`.
    fn grid(nu: u32, nv: u32, f: impl Fn(f32, f32) -> (Vec3, Vec3)) -> Mesh {
        let mut m = Mesh::default();
        for j in 0..=nv {
            for i in 0..=nu {
                let (u, v) = (i as f32 / nu as f32, j as f32 / nv as f32);
                let (p, n) = f(u, v);
                m.positions.push(p);
                m.normals.push(n);
                m.uvs.push(Vec2::new(u, v));
            }
        }
        let row = nu + 1;
        for j in 0..nv {
            for i in 0..nu {
                let a = j * row + i;
                let (b, c, d) = (a + 1, a + row, a + row + 1);
                m.triangles.push([a, b, d]);
                m.triangles.push([a, d, c]);
            }
        }
        m
    }
}

/// Check every face index of an OBJ against the positions, UVs and normals declared before
/// it, with the line, before the OBJ reader sees the file: its own checks multiply the index
/// first (which overflows on an index of 0 or near `usize::MAX`, found by fuzzing) and name no
/// line.
fn check_obj_faces(bytes: &[u8]) -> Result<(), MeshError> {
    let mut counts = [0u64; 3]; // v, vt, vn
    for (k, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = raw.trim_ascii();
        let mut words = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        match words.next() {
            Some(b"v") => counts[0] += 1,
            Some(b"vt") => counts[1] += 1,
            Some(b"vn") => counts[2] += 1,
            Some(b"f") | Some(b"l") | Some(b"p") => {
                for vertex in words {
                    for (slot, part) in vertex.split(|&b| b == b'/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        // What is not a number is the OBJ reader's to refuse.
                        let Some(index) = std::str::from_utf8(part)
                            .ok()
                            .and_then(|t| t.parse::<i64>().ok())
                        else {
                            continue;
                        };
                        let count = counts[slot];
                        let fits = match index {
                            0 => false,
                            i if i > 0 => (i as u64) <= count,
                            i => i.unsigned_abs() <= count,
                        };
                        if !fits {
                            return Err(MeshError::ObjIndex {
                                line: k + 1,
                                what: ["position", "UV", "normal"][slot],
                                index,
                                count,
                            });
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_are_valid_and_face_their_normals() {
        for (name, mesh) in [
            ("plane", Mesh::plane(2.0, 1.0)),
            ("sphere", Mesh::sphere(1.0, 16)),
            ("drape", Mesh::drape(2.0, 3.0, 3.0, 0.2, 40)),
            (
                "curled drape",
                Mesh::drape_curled(2.0, 3.0, 3.0, 0.2, 0.25, 60),
            ),
        ] {
            let mesh = mesh.validated().unwrap();
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                let face = (b - a).cross(c - a);
                let n = mesh.normals[t[0] as usize]
                    + mesh.normals[t[1] as usize]
                    + mesh.normals[t[2] as usize];
                // Triangles at a sphere's poles are degenerate.
                if face.length() > 1e-6 {
                    assert!(
                        face.dot(n) > 0.0,
                        "{name}: a triangle faces away from its normals"
                    );
                }
            }
        }
    }

    #[test]
    fn obj_files_read_with_uvs_and_without_them_fail() {
        let dir = std::env::temp_dir().join(format!("drawloom-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("quad.obj");
        std::fs::write(
            &good,
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
             vn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
        )
        .unwrap();
        let m = Mesh::load_obj(&good, 100).unwrap();
        assert_eq!((m.positions.len(), m.triangles.len()), (4, 2));
        assert_eq!(m.uvs[2], Vec2::new(1.0, 1.0));
        let bare = dir.join("bare.obj");
        std::fs::write(&bare, "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n").unwrap();
        // Without UVs: read, for what needs none.
        assert!(Mesh::load_obj(&bare, 100).unwrap().uvs.is_empty());
        assert!(matches!(
            Mesh::load_obj(&dir.join("none.obj"), 100),
            Err(MeshError::File(_))
        ));
        assert!(matches!(
            Mesh::load_obj(&good, 1),
            Err(MeshError::TooLarge(_))
        ));
        let empty = dir.join("empty.obj");
        std::fs::write(&empty, "").unwrap();
        assert!(matches!(
            Mesh::load_obj(&empty, 100),
            Err(MeshError::NoFaces)
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn gltf_files_read_with_their_transforms() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/fixtures/meshes/quad.gltf");
        let m = Mesh::load_gltf(&path, 100).unwrap();
        assert_eq!((m.positions.len(), m.triangles.len()), (4, 2));
        // The node moves it up by 1; glTF's v is flipped.
        assert!((m.positions[2] - Vec3::new(1.0, 2.0, 0.0)).length() < 1e-6);
        assert_eq!(m.uvs[2], Vec2::new(1.0, 0.0));
    }

    #[test]
    fn a_mesh_without_uvs_is_kept_but_not_one_with_some() {
        let mut m = Mesh::plane(1.0, 1.0);
        m.uvs.clear();
        assert!(m.validated().unwrap().uvs.is_empty());
        let mut m = Mesh::plane(1.0, 1.0);
        m.uvs.pop();
        assert!(matches!(m.validated(), Err(MeshError::Mismatch)));
    }
}
