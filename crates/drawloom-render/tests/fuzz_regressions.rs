//! Every input the fuzzers (`fuzz/run.sh`) ever crashed drawloom with, kept in
//! `tests/fixtures/fuzz/TARGET/`, run through the same checks as the fuzz target: each must
//! now give a valid result or an error, never a panic.

use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/fuzz")
        .join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut out: Vec<_> = entries
        .flatten()
        .map(|e| {
            let p = e.path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    out.sort();
    out
}

#[test]
fn gltf_inputs_that_crashed_are_errors_or_valid_meshes() {
    for (path, bytes) in inputs("mesh_gltf") {
        let budget = 1 << 16;
        if let Ok(mesh) = drawloom_render::Mesh::from_gltf_bytes(&bytes, budget) {
            let n = mesh.positions.len() as u32;
            assert!(mesh.triangles.len() as u64 <= budget, "{}", path.display());
            assert!(mesh.triangles.iter().flatten().all(|&i| i < n));
        }
    }
}

#[test]
fn obj_inputs_that_crashed_are_errors_or_valid_meshes() {
    for (path, bytes) in inputs("mesh_obj") {
        if let Ok(mesh) = drawloom_render::Mesh::from_obj_bytes(&bytes, 1 << 16) {
            let n = mesh.positions.len() as u32;
            assert!(
                mesh.triangles.iter().flatten().all(|&i| i < n),
                "{}",
                path.display()
            );
        }
    }
}

#[test]
fn scene_inputs_that_crashed_are_errors_or_scenes() {
    for (path, bytes) in inputs("scene_toml") {
        if let Ok(text) = std::str::from_utf8(&bytes)
            && let Err(e) = drawloom_render::parse_scene(text, Path::new("fuzz.toml"))
        {
            assert!(
                e.to_string().starts_with("fuzz.toml"),
                "{}: {e}",
                path.display()
            );
        }
    }
}

#[test]
fn exr_inputs_that_crashed_are_errors_or_maps() {
    for (path, bytes) in inputs("map_exr") {
        if let Ok(map) = drawloom_render::EnvMap::from_exr_bytes(&bytes) {
            let (_, value, pdf) = map.sample(0.3, 0.7);
            assert!(value.is_finite() && pdf.is_finite(), "{}", path.display());
        }
    }
}
