//! Fuzz the glTF and GLB reader: any bytes give a valid mesh or an error, never a panic, and
//! never more triangles than the budget.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let budget = 1 << 16;
    if let Ok(mesh) = drawloom_render::Mesh::from_gltf_bytes(data, budget) {
        let n = mesh.positions.len() as u32;
        assert!(mesh.triangles.len() as u64 <= budget);
        assert!(mesh.triangles.iter().flatten().all(|&i| i < n));
        assert_eq!(mesh.uvs.len(), mesh.positions.len());
    }
});
