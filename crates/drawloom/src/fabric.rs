//! `drawloom fabric`: what a weaver checks before weaving. The cloth flat and seen from
//! straight above, at true scale, front or back, rendered with the cloth model under soft
//! light, with rulers in centimetres and inches.
//!
//! - **Orientation** as in `drawloom draft`: end 1 at the left and pick 1 at the top of the
//!   front, and the back as the weaver sees the same piece after turning it over left to
//!   right (so end 1 and pick 1 are at its top right).
//!   (The renderer's cloth has pick 1 at `v = 0`, the bottom of a plane seen from its front;
//!   the rendered picture is turned upside down by rows, a mirror that only the light's
//!   direction could betray, and the light is soft and comes from the picture's top left
//!   either way.)
//! - **Scale.** The area shown is `--size` (default 10 cm across, the height from the image's
//!   aspect); the cloth is the draft's sett (or the sett flags') at that size, so one pixel is
//!   `size / width`, and the rulers say so.
//! - **Light.** A uniform sky for soft fill and a large square lamp at 45° from the top left for
//!   the yarns' relief, over a mid-grey table a little behind the cloth, which shows through the
//!   gaps as it would.
//! - **Camera.** A 2° field of view from far away: parallax across the picture is below 0.02 %,
//!   so the view is, to a pixel, the orthographic one a weaver's eye gives.

use std::sync::Arc;

use anyhow::{Result, bail};
use drawloom_cloth::{ClothMaterial, ClothParams, Diffuse, Rgb};
use drawloom_render::{Camera, Light, Material, Mesh, Object, Scene};
use drawloom_weave::{Side, Weave};
use glam::{Affine3A, Vec2, Vec3};

use crate::output::Image;
use drawloom_draw::canvas::{Anchor, Canvas};
use drawloom_draw::font;

/// The area a fabric view shows, in millimetres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Area {
    pub width_mm: f32,
    /// `None`: from the image's aspect.
    pub height_mm: Option<f32>,
}

/// The least and greatest side of the area shown, millimetres.
const AREA_MM: (f32, f32) = (5.0, 2000.0);

impl std::str::FromStr for Area {
    type Err = String;

    /// `10cm`, `4in`, `80mm`, or `W×H` / `WxH` with one unit: `12x8cm`.
    fn from_str(s: &str) -> Result<Area, String> {
        let t = s.trim().to_ascii_lowercase();
        let (number, per) = if let Some(n) = t.strip_suffix("cm") {
            (n, 10.0)
        } else if let Some(n) = t.strip_suffix("mm") {
            (n, 1.0)
        } else if let Some(n) = t.strip_suffix("in") {
            (n, 25.4)
        } else {
            return Err(format!(
                "`{s}`: give the area with a unit, as 10cm, 80mm, 4in or 12x8cm"
            ));
        };
        let parse = |v: &str| -> Result<f32, String> {
            let x: f32 = v
                .trim()
                .parse()
                .map_err(|_| format!("`{s}`: `{}` is not a number", v.trim()))?;
            let mm = x * per;
            if !(AREA_MM.0..=AREA_MM.1).contains(&mm) {
                return Err(format!(
                    "`{s}`: each side must be {} mm to {} m",
                    AREA_MM.0,
                    AREA_MM.1 / 1000.0
                ));
            }
            Ok(mm)
        };
        let mut parts = number.split(['x', '×']);
        let w = parse(parts.next().unwrap_or(""))?;
        let h = parts.next().map(parse).transpose()?;
        if parts.next().is_some() {
            return Err(format!("`{s}`: at most two sides, as 12x8cm"));
        }
        Ok(Area {
            width_mm: w,
            height_mm: h,
        })
    }
}

/// The fabric view's scene and camera: the cloth over `area_mm` (width, height) at true scale,
/// seen from the `side` given, the picture `aspect` wide.
pub fn scene(
    weave: &Weave,
    params: ClothParams,
    side: Side,
    area_mm: Vec2,
) -> Result<(Scene, Camera)> {
    let cloth = ClothMaterial::new(weave, params)?;
    let (w, h) = (area_mm.x / 1000.0, area_mm.y / 1000.0);
    // The cloth reaches past the view on the right and the far edge, so that no pixel's filter
    // sees past it; its `uv = (0, 0)` corner is the view's, so end 1 and pick 1 start there.
    let cloth_mesh = Mesh::plane(2.0 * w, 2.0 * h)
        .validated()?
        .transformed(Affine3A::from_translation(Vec3::new(w / 2.0, h / 2.0, 0.0)));
    let mm_per_uv = Vec2::new(2.0 * area_mm.x, 2.0 * area_mm.y);
    let facing = match side {
        Side::Front => 1.0,
        Side::Back => -1.0,
    };
    let size = w.max(h);
    // A table behind the cloth as seen from the camera, a tenth of the view's size away.
    let table = Mesh::plane(8.0 * size, 8.0 * size).validated()?;
    let table = if facing > 0.0 {
        table.transformed(Affine3A::from_translation(Vec3::new(0.0, 0.0, -0.1 * size)))
    } else {
        table.transformed(
            Affine3A::from_translation(Vec3::new(0.0, 0.0, 0.1 * size))
                * Affine3A::from_rotation_x(std::f32::consts::PI),
        )
    };
    // The field of view is vertical: it spans the area's height.
    let fov = 2.0f32;
    let distance = 0.5 * h / (0.5 * fov).to_radians().tan();
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, facing * distance),
        Vec3::ZERO,
        Vec3::Y,
        fov,
        w / h,
    );
    // The lamp: a square of twice the view's size, at 45° from the picture's top left (which,
    // after the picture is turned by rows, is the plane's bottom left seen from the camera).
    let lamp_size = 2.0 * size;
    let toward = Vec3::new(-facing, -1.0, facing * 2f32.sqrt()).normalize();
    let centre = toward * 4.0 * size;
    let (edge_u, edge_v) = {
        let u = toward.cross(Vec3::Z).normalize_or(Vec3::X);
        let v = toward.cross(u).normalize();
        // A rectangle emits towards `edge_u × edge_v`: here `−toward`, at the cloth.
        (v * lamp_size, u * lamp_size)
    };
    let lights = vec![Light::Rect {
        corner: centre - 0.5 * (edge_u + edge_v),
        edge_u,
        edge_v,
        // About 1.6 of irradiance from the lamp at the cloth: with the sky's 0.45 a white
        // cloth sits near 0.6 of the picture's range, below the tone curve's shoulder.
        radiance: Rgb::splat(1.6 / lamp_solid_angle(lamp_size, 4.0 * size)),
    }];
    let materials = vec![
        Material::Cloth {
            cloth: Arc::new(cloth),
            mm_per_uv,
        },
        Material::Diffuse(Diffuse::opaque(Rgb::splat(0.35))),
    ];
    let scene = Scene::new(
        vec![
            Object {
                mesh: cloth_mesh,
                material: 0,
            },
            Object {
                mesh: table,
                material: 1,
            },
        ],
        materials,
        lights,
        Rgb::splat(0.45),
    );
    Ok((scene, camera))
}

/// The solid angle of a square of side `a` seen face on from `d` away, times the cosine the
/// light falls at (45°): what turns the lamp's wanted irradiance into its radiance.
fn lamp_solid_angle(a: f32, d: f32) -> f32 {
    let x = a / (2.0 * d);
    4.0 * (x * x / (1.0 + 2.0 * x * x).sqrt()).asin() * std::f32::consts::FRAC_1_SQRT_2
}

/// Pixels of the rulers' and header's strips.
const RULER: usize = 34;
const HEADER: usize = 36;
const MARGIN: usize = 8;
const INK: [u8; 3] = [24, 24, 24];
const LABEL: [u8; 3] = [70, 70, 70];
const PAPER: [u8; 3] = [255, 255, 255];

/// The rendered cloth (`cloth`, its rows already turned so that pick 1 is at the top), framed:
/// a header of `lines`, a ruler in centimetres along the left edge, and one along the bottom
/// in centimetres (above) and inches (below). `mm_per_px` is the cloth's scale.
pub fn framed(cloth: &Image, mm_per_px: f32, lines: &[String]) -> Image {
    let left = MARGIN + RULER;
    let top = MARGIN + HEADER;
    // Wide enough for the header, however narrow the picture.
    let header_w = lines
        .iter()
        .take(3)
        .enumerate()
        .map(|(k, l)| font::width(l, if k == 0 { 2 } else { 1 }))
        .max()
        .unwrap_or(0);
    let width = (left + cloth.width + MARGIN).max(header_w + 2 * MARGIN);
    let height = top + cloth.height + 2 * RULER + MARGIN;
    let mut img = Image::new(width, height, PAPER);
    for (k, line) in lines.iter().take(3).enumerate() {
        let scale = if k == 0 { 2 } else { 1 };
        let y = MARGIN + if k == 0 { 0 } else { 14 + 10 * (k - 1) };
        img.text(
            MARGIN,
            y,
            line,
            scale,
            if k == 0 { INK } else { LABEL },
            Anchor::Start,
        );
    }
    for y in 0..cloth.height {
        let dst = (top + y) * width + left;
        img.pixels[dst..dst + cloth.width]
            .copy_from_slice(&cloth.pixels[y * cloth.width..(y + 1) * cloth.width]);
    }
    let px_per_mm = 1.0 / mm_per_px;
    // Centimetres along the bottom, from the cloth's left edge.
    let base = top + cloth.height;
    img.rect(left, base, cloth.width, 1, INK);
    let cm_label_every = label_every(10.0 * px_per_mm, font::width("100", 1) + 6);
    for (at, len, label) in cm_ticks(cloth.width, px_per_mm, cm_label_every) {
        img.rect(left + at, base, 1, len, INK);
        if let Some(cm) = label {
            img.text(
                left + at,
                base + 11,
                &cm.to_string(),
                1,
                LABEL,
                Anchor::Middle,
            );
        }
    }
    img.text(left + cloth.width, base + 11, "cm", 1, INK, Anchor::End);
    // Inches below, ticks up from the strip's bottom.
    let base_in = base + 2 * RULER - 4;
    img.rect(left, base_in, cloth.width, 1, INK);
    let px_per_in = 25.4 * px_per_mm;
    let eighths = (cloth.width as f32 / px_per_in * 8.0).floor() as usize;
    let in_label_every = label_every(px_per_in, font::width("100", 1) + 6);
    for e in 0..=eighths {
        let x = left + (e as f32 * px_per_in / 8.0).round() as usize;
        if x >= left + cloth.width {
            break;
        }
        let len = if e % 8 == 0 {
            10
        } else if e % 4 == 0 {
            7
        } else if e % 2 == 0 && px_per_in >= 24.0 {
            5
        } else if px_per_in >= 48.0 {
            3
        } else {
            continue;
        };
        img.rect(x, base_in + 1 - len, 1, len, INK);
        if e % 8 == 0 && (e / 8) % in_label_every == 0 {
            img.text(
                x,
                base_in - 19,
                &(e / 8).to_string(),
                1,
                LABEL,
                Anchor::Middle,
            );
        }
    }
    img.text(left + cloth.width, base_in - 19, "in", 1, INK, Anchor::End);
    // Centimetres down the left, from the cloth's top edge.
    let edge = left - 1;
    img.rect(edge, top, 1, cloth.height, INK);
    for (at, len, label) in cm_ticks(cloth.height, px_per_mm, cm_label_every) {
        img.rect(edge + 1 - len, top + at, len, 1, INK);
        if let Some(cm) = label.filter(|&cm| cm > 0) {
            img.text(
                edge - 11,
                (top + at).saturating_sub(3),
                &cm.to_string(),
                1,
                LABEL,
                Anchor::End,
            );
        }
    }
    img
}

/// The millimetre ticks of a centimetre ruler `length_px` long: each tick's offset in pixels,
/// its length, and the centimetre it labels (every `label_every` cm).
fn cm_ticks(
    length_px: usize,
    px_per_mm: f32,
    label_every: usize,
) -> Vec<(usize, usize, Option<usize>)> {
    let mm_ticks = px_per_mm >= 3.0;
    let total_mm = (length_px as f32 / px_per_mm).floor() as usize;
    (0..=total_mm)
        .filter_map(|mm| {
            let at = (mm as f32 * px_per_mm).round() as usize;
            let len = if mm % 10 == 0 {
                10
            } else if mm % 5 == 0 {
                6
            } else if mm_ticks {
                3
            } else {
                return None;
            };
            let label = (mm % 10 == 0 && (mm / 10) % label_every == 0).then_some(mm / 10);
            (at < length_px).then_some((at, len, label))
        })
        .collect()
}

/// The smallest of 1, 2, 5, 10, … units between labels that leaves `need` pixels for each.
fn label_every(px_per_unit: f32, need: usize) -> usize {
    let mut step = 1usize;
    loop {
        for m in [1, 2, 5] {
            if (step * m) as f32 * px_per_unit >= need as f32 || step > 1 << 20 {
                return step * m;
            }
        }
        step *= 10;
    }
}

/// The rows of `img` in the other order.
pub fn turned(mut img: Image) -> Image {
    let w = img.width;
    let rows: Vec<[u8; 3]> = img.pixels.chunks(w).rev().flatten().copied().collect();
    img.pixels = rows;
    img
}

/// The area's height when the picture's aspect decides it.
pub fn area_mm(area: Area, width_px: usize, height_px: usize) -> Result<Vec2> {
    let h = area
        .height_mm
        .unwrap_or(area.width_mm * height_px as f32 / width_px.max(1) as f32);
    if !(AREA_MM.0..=AREA_MM.1).contains(&h) {
        bail!("the area shown would be {h:.1} mm high; give --size with both sides");
    }
    Ok(Vec2::new(area.width_mm, h))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::ImageFile;

    #[test]
    fn areas_read_as_weavers_write_them() {
        let a: Area = "10cm".parse().unwrap();
        assert_eq!(
            a,
            Area {
                width_mm: 100.0,
                height_mm: None
            }
        );
        let a: Area = "4in".parse().unwrap();
        assert!((a.width_mm - 101.6).abs() < 1e-3);
        let a: Area = "12x8cm".parse().unwrap();
        assert_eq!(a.height_mm, Some(80.0));
        for bad in ["10", "ten cm", "0cm", "9999cm", "1x2x3cm", "-3in"] {
            assert!(bad.parse::<Area>().is_err(), "{bad}");
        }
    }

    /// The fabric view at true scale, front and back: each cell's mean colour correlates with
    /// the drawdown's colour of the thread on top there (`draft`'s picture, `draft --back`'s
    /// for the back), and the picture's first end and pick sit at its top-left corner.
    #[test]
    fn the_fabric_view_shows_the_drawdown_at_true_scale() {
        let draft = drawloom_wif::read_str(crate::EXAMPLE_WIF, &drawloom_wif::Limits::default())
            .unwrap()
            .draft;
        let weave = Weave::from_draft(&draft, &drawloom_weave::WeaveOptions::default());
        let (w_px, h_px) = (160usize, 120usize);
        let pitch = weave.warp[0].spacing_mm;
        // Five pixels a thread.
        let area = Vec2::new(w_px as f32 * pitch / 5.0, h_px as f32 * pitch / 5.0);
        for side in [Side::Front, Side::Back] {
            let (scene, camera) = scene(&weave, ClothParams::default(), side, area).unwrap();
            let settings = drawloom_render::Settings {
                width: w_px,
                height: h_px,
                spp: 4,
                max_depth: 3,
                ..drawloom_render::Settings::default()
            };
            let tracer = drawloom_render::PathTracer::new(&scene, camera, settings);
            let mut acc = drawloom_render::Accumulator::unguided(w_px, h_px);
            tracer.add_samples(&mut acc, 4, &|| {});
            let px: Vec<[f32; 3]> = acc.film().pixels.iter().map(|p| p.to_array()).collect();
            let img = turned(Image::from_radiance(
                w_px,
                h_px,
                &px,
                1.0,
                drawloom_render::Tonemap::Filmic,
            ));
            let mm_per_px = area.x / w_px as f32;
            let repeat_w: f32 = weave.warp.iter().map(|t| t.spacing_mm).sum();
            let repeat_h: f32 = weave.weft.iter().map(|t| t.spacing_mm).sum();
            let find = |t: &[drawloom_weave::Thread], mm: f32| {
                t.iter()
                    .position(|t| mm >= t.start_mm && mm < t.start_mm + t.spacing_mm)
                    .unwrap_or(t.len() - 1)
            };
            // Per cell: the mean rendered colour against the drawdown's.
            let mut cells =
                std::collections::HashMap::<(usize, usize), ([f32; 3], f32, [u8; 3])>::new();
            for y in 0..h_px {
                for x in 0..w_px {
                    let (xm, ym) = ((x as f32 + 0.5) * mm_per_px, (y as f32 + 0.5) * mm_per_px);
                    // The back is the same piece turned over left to right: its left edge
                    // is the front's right edge.
                    let xc = match side {
                        Side::Front => xm,
                        Side::Back => area.x - xm,
                    };
                    let col = ((xc / repeat_w).floor(), find(&weave.warp, xc % repeat_w));
                    let j = find(&weave.weft, ym % repeat_h);
                    let i = col.1;
                    let want = weave.top_rgb8(side, i, j).0;
                    let key = (
                        col.0 as usize * 1000 + col.1,
                        (ym / repeat_h) as usize * 1000 + j,
                    );
                    let e = cells.entry(key).or_insert(([0.0; 3], 0.0, want));
                    let p = img.pixels[y * w_px + x];
                    for (sum, v) in e.0.iter_mut().zip(p) {
                        *sum += f32::from(v);
                    }
                    e.1 += 1.0;
                }
            }
            let pairs: Vec<(f64, f64)> = cells
                .values()
                .flat_map(|(sum, n, want)| {
                    (0..3).map(move |c| (f64::from(sum[c] / n), f64::from(want[c])))
                })
                .collect();
            let r = crate::gallery::pearson(&pairs);
            eprintln!(
                "{side:?}: the fabric view's cells correlate {r:.3} with the drawdown's colours"
            );
            assert!(
                r >= 0.9,
                "{side:?}: cell colours correlate {r:.3} with the drawdown's"
            );
        }
    }

    #[test]
    fn the_lamp_gives_the_irradiance_it_is_sized_for() {
        // A small lamp far away: solid angle → a²/d² (times cos 45°).
        let (a, d) = (0.01f32, 10.0f32);
        let want = a * a / (d * d) * std::f32::consts::FRAC_1_SQRT_2;
        assert!((lamp_solid_angle(a, d) / want - 1.0).abs() < 1e-3);
    }
}
