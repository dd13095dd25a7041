//! Fuzz the OBJ reader: any bytes give a valid mesh or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = drawloom_render::Mesh::from_obj_bytes(data, 1 << 16) {
        let n = mesh.positions.len() as u32;
        assert!(mesh.triangles.iter().flatten().all(|&i| i < n));
        assert_eq!(mesh.uvs.len(), mesh.positions.len());
    }
});
