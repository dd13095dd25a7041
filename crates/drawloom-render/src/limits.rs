//! Every limit on what an input may ask for, in one place: the scene file's keys and the
//! command line's flags read the same ranges, and every reader checks what a file asks for
//! against these caps before it allocates for it.
//!
//! Two kinds of limit:
//!
//! - [`Range`]s on numbers a user gives (samples, depth, threads, coordinates, radiances).
//!   They are fixed: a value outside one is a mistake, not a big job.
//! - [`Cap`]s on sizes that cost memory (pixels, triangles, file sizes). Their defaults keep
//!   every documented maximum within 4 GiB; each can be raised by an environment variable
//!   for a machine that has the memory, and the error that refuses an input names it.

use std::fmt;

/// A closed range of numbers a key or a flag accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The least accepted value.
    pub min: f64,
    /// The greatest accepted value.
    pub max: f64,
}

impl Range {
    /// Whether `v` is a finite number in the range.
    pub fn contains(self, v: f64) -> bool {
        v.is_finite() && self.min <= v && v <= self.max
    }

    /// The range in words, for messages.
    pub fn describe(self) -> String {
        format!("{} to {}", number(self.min), number(self.max))
    }
}

/// A number as a person writes it: integers without a fraction, large ones in scientific form.
fn number(v: f64) -> String {
    if v.abs() >= 1e6 && v.fract() == 0.0 && v.abs() < 1e16 {
        format!("{v:e}")
    } else if v.fract() == 0.0 && v.abs() < 1e16 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// Image width or height in pixels (`render.width`, `--width`, …).
pub const IMAGE_SIDE: Range = Range {
    min: 1.0,
    max: 16384.0,
};
/// Samples per pixel (`render.spp`, `--spp`).
pub const SPP: Range = Range {
    min: 1.0,
    max: 65536.0,
};
/// Longest path in segments (`render.max_depth`, `--depth`).
pub const MAX_DEPTH: Range = Range {
    min: 1.0,
    max: 64.0,
};
/// Worker threads (`--threads`, `gallery --threads`).
pub const THREADS: Range = Range {
    min: 1.0,
    max: 1024.0,
};
/// Exposure in stops (`--exposure`).
pub const EXPOSURE: Range = Range {
    min: -64.0,
    max: 64.0,
};
/// Ends or picks per inch (`--epi`, `--ppi`, a scene's `sett`).
pub const SETT_PER_INCH: Range = Range {
    min: 1.0,
    max: 500.0,
};
/// Ends or picks per centimetre (`--ends-per-cm`, `--picks-per-cm`).
pub const SETT_PER_CM: Range = Range {
    min: 0.4,
    max: 200.0,
};
/// Thread thickness as a fraction of its spacing (`--thickness`).
pub const THICKNESS_RATIO: Range = Range {
    min: 0.05,
    max: 1.0,
};
/// Seconds a time-limited render may take (`--time`).
pub const RENDER_TIME: Range = Range {
    min: 0.01,
    max: 1e6,
};
/// The Gaussian pixel filter's standard deviation in pixels (`render.filter_sigma`).
pub const FILTER_SIGMA: Range = Range {
    min: 0.01,
    max: 4.0,
};
/// Any coordinate of a position, a point, an edge or a translation, in metres (a
/// thousand kilometres either way: far past any scene, well inside `f32`'s precision for
/// rays).
pub const COORDINATE: Range = Range {
    min: -1e6,
    max: 1e6,
};
/// An object's scale and a built-in shape's size, in metres.
pub const SIZE: Range = Range {
    min: 1e-6,
    max: 1e6,
};
/// Each channel of a radiance (W/(sr·m²)), an intensity (W/sr) or an irradiance (W/m²): so
/// that a sum over a pixel's samples, 2¹⁶ of them, stays finite in `f32`.
pub const RADIANCE: Range = Range {
    min: 0.0,
    max: 1e12,
};
/// A sphere's segments.
pub const SPHERE_SEGMENTS: Range = Range {
    min: 4.0,
    max: 1024.0,
};
/// A drape's quads along each side.
pub const DRAPE_RESOLUTION: Range = Range {
    min: 2.0,
    max: 2048.0,
};

/// A cap on a size that costs memory, with its default and the environment variable that
/// raises it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cap {
    /// What is counted, in words ("pixels in the image").
    pub what: &'static str,
    /// The unit counted ("pixels").
    pub unit: &'static str,
    /// The default cap.
    pub default: u64,
    /// The environment variable that replaces the default.
    pub env: &'static str,
}

/// Pixels in a rendered image (`width × height`); with every AOV, about 70 bytes each.
pub const IMAGE_PIXELS: Cap = Cap {
    what: "pixels in the image",
    unit: "pixels",
    default: 1 << 25,
    env: "DRAWLOOM_MAX_PIXELS",
};
/// Triangles in a scene, every instance counted; about 160 bytes each with the BVH and the
/// per-triangle shading record.
pub const TRIANGLES: Cap = Cap {
    what: "triangles in the scene",
    unit: "triangles",
    default: 1 << 24,
    env: "DRAWLOOM_MAX_TRIANGLES",
};
/// Bytes of a scene file.
pub const SCENE_FILE_BYTES: Cap = Cap {
    what: "bytes of a scene file",
    unit: "bytes",
    default: 64 << 20,
    env: "DRAWLOOM_MAX_SCENE_BYTES",
};
/// Bytes of a mesh file (OBJ, glTF, GLB) or one glTF buffer.
pub const MESH_FILE_BYTES: Cap = Cap {
    what: "bytes of a mesh file",
    unit: "bytes",
    default: 2 << 30,
    env: "DRAWLOOM_MAX_MESH_BYTES",
};
/// Pixels in an environment map (8192 × 4096 by default; 12 bytes each).
pub const MAP_PIXELS: Cap = Cap {
    what: "pixels in an environment map",
    unit: "pixels",
    default: 1 << 25,
    env: "DRAWLOOM_MAX_MAP_PIXELS",
};
/// Bytes of an environment map file.
pub const MAP_FILE_BYTES: Cap = Cap {
    what: "bytes of an environment map",
    unit: "bytes",
    default: 1 << 30,
    env: "DRAWLOOM_MAX_MAP_BYTES",
};
/// Pixels in a drawn draft, all its pages together: the work and the output it asks for. Only
/// one page (at most 4096 pixels on a side, 3 bytes a pixel, twice while encoding) is in
/// memory at a time.
pub const DRAWING_PIXELS: Cap = Cap {
    what: "pixels in the drawing",
    unit: "pixels",
    default: 1 << 29,
    env: "DRAWLOOM_MAX_DRAWING_PIXELS",
};

impl Cap {
    /// The cap in force: the environment variable's value when it is a positive integer,
    /// else the default.
    pub fn value(self) -> u64 {
        std::env::var(self.env)
            .ok()
            .and_then(|v| v.trim().parse::<u64>().ok())
            .filter(|&v| v > 0)
            .unwrap_or(self.default)
    }

    /// Refuse `asked` units past the cap.
    pub fn check(self, asked: u64) -> Result<(), LimitError> {
        let cap = self.value();
        if asked > cap {
            Err(LimitError {
                cap: self,
                asked,
                limit: cap,
            })
        } else {
            Ok(())
        }
    }
}

/// An input asked for more than a [`Cap`] allows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LimitError {
    /// The cap.
    pub cap: Cap,
    /// What the input asked for.
    pub asked: u64,
    /// The cap in force.
    pub limit: u64,
}

impl fmt::Display for LimitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {}, over the limit of {} {} (set {} to raise it)",
            self.asked, self.cap.unit, self.limit, self.cap.what, self.cap.env
        )
    }
}

impl std::error::Error for LimitError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_take_their_ends_and_refuse_non_numbers() {
        assert!(SPP.contains(1.0) && SPP.contains(65536.0));
        assert!(!SPP.contains(0.0) && !SPP.contains(65537.0) && !SPP.contains(f64::NAN));
        assert_eq!(COORDINATE.describe(), "-1e6 to 1e6");
        assert_eq!(EXPOSURE.describe(), "-64 to 64");
        let e = TRIANGLES.check(TRIANGLES.default + 1).unwrap_err();
        assert!(e.to_string().contains("DRAWLOOM_MAX_TRIANGLES"), "{e}");
        assert!(TRIANGLES.check(TRIANGLES.default).is_ok());
    }
}
