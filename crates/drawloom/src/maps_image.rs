//! `drawloom maps`: the weave maps as the paper's figure 8 draws them.
//!
//! For every pyramid level, four images at the same size, laid out in millimetres (so an uneven
//! sett shows its real proportions and coarser levels show what they average):
//!
//! - `front-L{k}.png`, `back-L{k}.png`: the colour maps, `f_warp·c_warp + f_weft·c_weft`
//!   (gaps are black);
//! - `grammar-L{k}.png`: the grammar map, `f_warp/(f_warp + f_weft)` (white is warp);
//! - `gaps-L{k}.png`: the gaps map, `f_gap` (white is open).
//!
//! `contact.png` shows them all: one row per map in that order, one column per level, finest
//! first.

use std::path::Path;

use anyhow::Result;
use drawloom_weave::color::linear_to_srgb8;
use drawloom_weave::{Side, Texel, WeaveMaps};

use crate::output::Image;

/// The four views of a texel, in the contact sheet's row order.
const VIEWS: [&str; 4] = ["front", "back", "grammar", "gaps"];

fn view(kind: &str, front: &Texel, back: &Texel) -> [u8; 3] {
    let grey = |v: f32| {
        let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        [g; 3]
    };
    match kind {
        "front" => linear_to_srgb8(front.color()),
        "back" => linear_to_srgb8(back.color()),
        "grammar" => grey(front.grammar()),
        _ => grey(front.gap),
    }
}

/// Render one view of one level at `width × height` pixels over the repeat.
fn render(maps: &WeaveMaps, kind: &str, level: usize, width: usize, height: usize) -> Image {
    let mut img = Image::new(width, height, [0, 0, 0]);
    let (w, h) = (maps.width_mm(), maps.height_mm());
    for py in 0..height {
        let y = (py as f32 + 0.5) / height as f32 * h;
        for px in 0..width {
            let x = (px as f32 + 0.5) / width as f32 * w;
            let f = maps.texel_at(Side::Front, level, x, y);
            let b = maps.texel_at(Side::Back, level, x, y);
            img.pixels[py * width + px] = view(kind, &f, &b);
        }
    }
    img
}

/// Pixel size for a repeat of `w × h` mm whose longest side gets `longest` pixels.
fn fit(w: f32, h: f32, longest: usize) -> (usize, usize) {
    let s = longest as f32 / w.max(h).max(f32::MIN_POSITIVE);
    (
        ((w * s).round() as usize).max(1),
        ((h * s).round() as usize).max(1),
    )
}

/// Write every level's four maps and the contact sheet into `dir`; returns the files written.
pub fn write_all(maps: &WeaveMaps, dir: &Path, threads: usize) -> Result<Vec<String>> {
    crate::output::create_folder(dir)?;
    let (w, h) = (maps.width_mm(), maps.height_mm());
    let longest = (8 * threads).clamp(256, 1024);
    let (iw, ih) = fit(w, h, longest);
    let (tw, th) = fit(w, h, 160);
    let levels = maps.levels().len();
    let margin = 8;
    let mut sheet = Image::new(
        margin + levels * (tw + margin),
        margin + VIEWS.len() * (th + margin),
        [128, 128, 128],
    );
    let mut written = Vec::new();
    for level in 0..levels {
        for (row, kind) in VIEWS.iter().enumerate() {
            let img = render(maps, kind, level, iw, ih);
            let name = format!("{kind}-L{level}.png");
            img.save_png(&dir.join(&name))?;
            written.push(name);
            let thumb = render(maps, kind, level, tw, th);
            let (x0, y0) = (margin + level * (tw + margin), margin + row * (th + margin));
            for y in 0..th {
                let dst = (y0 + y) * sheet.width + x0;
                sheet.pixels[dst..dst + tw].copy_from_slice(&thumb.pixels[y * tw..(y + 1) * tw]);
            }
        }
    }
    sheet.save_png(&dir.join("contact.png"))?;
    written.push("contact.png".to_string());
    Ok(written)
}
