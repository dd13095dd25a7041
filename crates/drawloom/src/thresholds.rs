//! The gallery's thresholds, in one place. The gallery checks its figures against these, and
//! `tests/gallery.rs`, which includes this file, checks the same figures against the same
//! numbers: a threshold changed here changes both, and nowhere else.

/// Level of detail: the RMSE of a 1-spp render with LOD, over that of point sampling, against
/// a 1024-spp reference (the paper's claim that mipmaps answer aliasing), at most.
pub const LOD_RMSE_RATIO: f64 = 0.25;
/// The dolly from close-up to distant: the largest change of the mean between frames.
pub const DOLLY_STEP: f64 = 0.03;
/// The mean of 1-spp LOD renders against a point-sampled reference, at views of 30° and 65°
/// and 0.25 to 16 cells a pixel: at most this far off in luminance…
pub const LOD_BIAS: f64 = 0.02;
/// …in any one channel…
pub const LOD_BIAS_CHANNEL: f64 = 0.03;
/// …and moving at most this much between neighbouring distances.
pub const LOD_BIAS_STEP: f64 = 0.015;
/// A white furnace (uniform sky, no lights): the mean far over the mean near, less 1, at most.
pub const FURNACE_NEAR_FAR: f64 = 0.02;
/// Front and back: the correlation of each face with its own pattern, at least.
pub const PATTERN_CORRELATION: f64 = 0.9;
/// Denoising: how far the front's correlation with its pattern may move when denoised.
pub const DENOISE_PATTERN_MOVE: f64 = 0.02;
/// Eight colours: how far (degrees of hue) a stripe may lie from its own thread's hue.
pub const HUE_OFF_DEG: f64 = 22.5;
/// Eight colours under a uniform sky: the share of its thread's chroma (CIELAB `C*` at the
/// stripe's luminance) every stripe keeps, at least.
pub const CHROMA_KEPT: f64 = 0.85;
/// Self-design: the contrast of warp-faced against weft-faced blocks, at least.
pub const SELF_DESIGN_CONTRAST: f64 = 0.1;
/// Self-design: a plain white texture of the same draft shows at most this contrast.
pub const PLAIN_TEXTURE_CONTRAST: f64 = 0.01;
/// Self-design from afar (8 cells a pixel) and on the draped garment: the block contrast, at
/// least…
pub const AFAR_CONTRAST: f64 = 0.05;
/// …and, from afar, the share of the close-up model's contrast in the same view it keeps.
pub const AFAR_SHARE: f64 = 0.7;
/// Shot cloth: how much nearer the weft's hue (degrees) the cloth lies at grazing than at the
/// normal, at least.
pub const SHOT_HUE_SHIFT_DEG: f64 = 5.0;
/// Gaps: the correlation of the light through with the gap map, at least.
pub const GAP_CORRELATION: f64 = 0.5;
