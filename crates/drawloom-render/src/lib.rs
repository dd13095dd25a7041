//! # drawloom-render
//!
//! A path tracer for woven cloth (work in progress): triangle meshes with UVs and the built-in
//! shapes, and a bounding volume hierarchy.

#![warn(missing_docs)]

pub mod bvh;
pub mod mesh;
