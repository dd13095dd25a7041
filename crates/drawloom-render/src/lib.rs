//! # drawloom-render
//!
//! A path tracer for woven cloth: triangle meshes with UVs (OBJ, glTF) and the built-in
//! shapes, a binned-SAH bounding volume hierarchy traversed four boxes at a time, a pinhole
//! camera with ray differentials, point, spot, directional and rectangular area lights with a
//! constant or an EXR environment, all sampling themselves and chosen by power, and a
//! [`PathTracer`] with next-event estimation, multiple importance sampling and
//! Owen-scrambled Sobol samples, that treats cloth as two-sided, lets light through its gaps
//! and from behind through its threads. Renders come whole or in passes ([`Accumulator`]),
//! and [`denoise()`] and [`Tonemap`] finish them. Scenes come from TOML files
//! (`docs/scene-format.md`); level of detail can be turned off for comparison, and
//! [`PathTracer::fabric_points`] tells what cloth each pixel sees, for measuring images
//! against the draft.

#![warn(missing_docs)]

pub mod bvh;
pub mod denoise;
pub mod envmap;
mod gltf_mesh;
pub mod integrator;
pub mod lights;
pub mod limits;
pub mod mesh;
pub mod sampling;
pub mod scene;
pub mod scene_file;
pub mod tonemap;

pub use denoise::denoise;
pub use envmap::{EnvMap, EnvMapError};
pub use integrator::{Accumulator, Aovs, FabricPoint, Film, Filter, PathTracer, Settings};
pub use mesh::{Mesh, MeshError};
pub use scene::{Camera, Light, Material, Object, Scene};
pub use scene_file::{LoadedScene, SceneError, load_scene, parse_scene};
pub use tonemap::Tonemap;
