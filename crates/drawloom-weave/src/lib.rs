//! # drawloom-weave
//!
//! The interlacing a weaving draft describes, and the maps the renderer reads it through.
//!
//! - [`Weave`]: for every end and pick, which thread is on top, front and back; every thread's
//!   colour (linear RGB), spacing and thickness in millimetres.
//!
//! It knows nothing of files beyond the [`drawloom_wif::Draft`] it starts from, and nothing of
//! light.

#![warn(missing_docs)]

pub mod color;
mod weave;

pub use weave::{Floats, Side, Thread, Weave, WeaveOptions};
