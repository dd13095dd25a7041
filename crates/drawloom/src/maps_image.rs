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
//! first, each row and column labelled; a gaps map with no gap at all says "no gaps" rather
//! than showing a black square that looks like a failure.

use std::path::Path;

use anyhow::Result;
use drawloom_weave::color::linear_to_srgb8;
use drawloom_weave::{Side, Texel, WeaveMaps};

use crate::output::Image;
use crate::output::ImageFile;
use drawloom_draw::canvas::{Anchor, Canvas};
use drawloom_draw::font;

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
    let label_w = font::width("grammar", 1) + 2 * margin;
    let label_h = font::height(1) * 2 + 3 * margin;
    let title_h = font::height(1) + margin;
    let mut sheet = Image::new(
        label_w + levels * (tw + margin),
        title_h + label_h + VIEWS.len() * (th + margin),
        [128, 128, 128],
    );
    let ink = [255, 255, 255];
    sheet.text(
        margin,
        margin / 2,
        &format!(
            "weave maps of a {:.1} × {:.1} mm repeat, finest level first",
            w, h
        ),
        1,
        ink,
        Anchor::Start,
    );
    let mut written = Vec::new();
    for level in 0..levels {
        let x0 = label_w + level * (tw + margin);
        let lv = &maps.levels()[level];
        sheet.text(
            x0 + tw / 2,
            title_h + margin,
            &format!("level {level}"),
            1,
            ink,
            Anchor::Middle,
        );
        sheet.text(
            x0 + tw / 2,
            title_h + margin + font::height(1) + 3,
            &format!("{}×{} texels", lv.width, lv.height),
            1,
            ink,
            Anchor::Middle,
        );
        let most_open = (0..lv.height)
            .flat_map(|r| (0..lv.width).map(move |c| (c, r)))
            .map(|(c, r)| lv.texel(Side::Front, c, r).gap)
            .fold(0.0f32, f32::max);
        for (row, kind) in VIEWS.iter().enumerate() {
            let img = render(maps, kind, level, iw, ih);
            let name = format!("{kind}-L{level}.png");
            img.save_png(&dir.join(&name))?;
            written.push(name);
            let thumb = render(maps, kind, level, tw, th);
            let y0 = title_h + label_h + row * (th + margin);
            for y in 0..th {
                let dst = (y0 + y) * sheet.width + x0;
                sheet.pixels[dst..dst + tw].copy_from_slice(&thumb.pixels[y * tw..(y + 1) * tw]);
            }
            if *kind == "gaps" {
                // A dark square alone reads as a failure: say what it holds.
                let what = if most_open <= 0.0 {
                    "no gaps".to_string()
                } else {
                    format!("open up to {:.1} %", 100.0 * most_open)
                };
                let (x, y) = (x0 + tw / 2, y0 + th / 2 - 3);
                let w = font::width(&what, 1);
                sheet.rect(
                    x - w / 2 - 3,
                    y - 3,
                    w + 6,
                    font::height(1) + 6,
                    [40, 40, 40],
                );
                sheet.text(x, y, &what, 1, ink, Anchor::Middle);
            }
            if level == 0 {
                sheet.text(label_w - margin, y0 + th / 2 - 3, kind, 1, ink, Anchor::End);
            }
        }
    }
    sheet.save_png(&dir.join("contact.png"))?;
    written.push("contact.png".to_string());
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cloth with no gap at all says so on the contact sheet: the gaps thumbnails hold a
    /// label, not a plain black square.
    #[test]
    fn the_contact_sheet_says_no_gaps() {
        let draft = drawloom_wif::read_str(
            include_str!("../../../tests/fixtures/plain.wif"),
            &drawloom_wif::Limits::default(),
        )
        .unwrap()
        .draft;
        let options = drawloom_weave::WeaveOptions {
            warp_thickness_ratio: Some(1.0),
            weft_thickness_ratio: Some(1.0),
            ..Default::default()
        };
        let weave = drawloom_weave::Weave::from_draft(&draft, &options);
        let maps = WeaveMaps::new(&weave);
        let dir = std::env::temp_dir().join(format!("drawloom-contact-{}", std::process::id()));
        write_all(&maps, &dir, 1).unwrap();
        let bytes = std::fs::read(dir.join("contact.png")).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let (w, h) = (info.width as usize, info.height as usize);
        // The last row of thumbnails (gaps): its middle band holds white label pixels, right
        // of the rows' own labels.
        let band = (h - 8 - 80)..(h - 8 - 70);
        let first_thumb = font::width("grammar", 1) + 16;
        let white = band
            .flat_map(|y| (first_thumb..w).map(move |x| (y * w + x) * 3))
            .filter(|&i| buf[i] == 255 && buf[i + 1] == 255 && buf[i + 2] == 255)
            .count();
        assert!(white > 20, "{white} label pixels");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
