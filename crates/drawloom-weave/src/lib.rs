//! # drawloom-weave
//!
//! The interlacing a weaving draft describes, and the maps the renderer reads it through.
//!
//! - [`Weave`]: for every end and pick, which thread is on top, front and back; every thread's
//!   colour (linear RGB), spacing and thickness in millimetres.
//! - [`WeaveMaps`]: area fractions and fraction-weighted colours per cell, front and back, their
//!   exact area-weighted mip pyramid, filtered lookups, and the close-up point query.
//!
//! It knows nothing of files beyond the [`drawloom_wif::Draft`] it starts from, and nothing of
//! light.

#![warn(missing_docs)]

pub mod color;
pub mod fastmath;
mod maps;
pub mod sett;
mod weave;

pub use maps::{
    FloatPlace, Level, PointQuery, Region, SEGMENTS, Segment, Texel, ThreadKind, Visible, WeaveMaps,
};
pub use sett::{Sett, SettOverrides, sett};
pub use weave::{FloatAt, FloatReport, Floats, Side, Thread, Weave, WeaveOptions};
