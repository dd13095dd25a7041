//! # drawloom-draw
//!
//! Pictures for people, with no image codec and no font file: the draft as weaving programs draw
//! it ([`draft`]), on any [`canvas::Canvas`] — an 8-bit [`Raster`] labelled with a 5 × 7 font of
//! our own ([`font`]), or an [`canvas::Svg`] document with real text. The `drawloom` command
//! encodes the rasters as PNG; the web viewer takes the SVG.

#![warn(missing_docs)]

pub mod canvas;
pub mod draft;
pub mod font;

/// An 8-bit RGB picture, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// `width × height` pixels, sRGB.
    pub pixels: Vec<[u8; 3]>,
}

impl Raster {
    /// A picture filled with `fill`.
    pub fn new(width: usize, height: usize, fill: [u8; 3]) -> Raster {
        Raster {
            width,
            height,
            pixels: vec![fill; width * height],
        }
    }

    /// Fill `w × h` pixels from `(x, y)`, clipped to the picture.
    pub fn fill_rect(&mut self, x: usize, y: usize, w: usize, h: usize, c: [u8; 3]) {
        for yy in y..(y + h).min(self.height) {
            let row = &mut self.pixels[yy * self.width..(yy + 1) * self.width];
            for px in &mut row[x.min(self.width)..(x + w).min(self.width)] {
                *px = c;
            }
        }
    }
}

/// Threads per inch at the mean spacing of `threads` (0 for none).
pub fn per_inch(threads: &[drawloom_weave::Thread]) -> f64 {
    let mean =
        threads.iter().map(|t| f64::from(t.spacing_mm)).sum::<f64>() / threads.len().max(1) as f64;
    if mean > 0.0 { 25.4 / mean } else { 0.0 }
}

/// The sett of `weave` as weavers write it: `24 epi × 20 ppi (9.5 × 8 per cm)`.
pub fn sett_text(weave: &drawloom_weave::Weave) -> String {
    let w = drawloom_weave::sett::as_weavers_write;
    let (epi, ppi) = (per_inch(&weave.warp), per_inch(&weave.weft));
    format!(
        "{} epi × {} ppi ({} × {} per cm)",
        w(epi),
        w(ppi),
        w(epi / 2.54),
        w(ppi / 2.54)
    )
}
