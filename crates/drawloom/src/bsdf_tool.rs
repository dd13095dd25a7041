//! `drawloom bsdf`: the cloth BSDF for material work and debugging.
//!
//! - `eval` reads lines of `u v theta_i phi_i theta_o phi_o` (fabric position in millimetres,
//!   angles in radians, `phi` from the warp direction, `theta > π/2` on the far side) and prints,
//!   for each, `r g b pdf pass`: the BSDF value without the cosine, the sampling density, and
//!   the weight of light passing straight through the gaps (gaps let light through uncoloured,
//!   so one number). A view from the far side (`theta_o > π/2`) is the other face's BSDF.
//! - `plot` writes PNGs into a folder: hemispherical images of the lobes of a warp-faced and a
//!   weft-faced region of the draft, lit in the warp plane and in the weft plane, the
//!   transmission lobe, and polar slices of them all.

use std::f32::consts::{FRAC_PI_2, PI};
use std::io::{BufRead, Read};
use std::path::Path;

use anyhow::{Context, Result, bail};
use drawloom_cloth::{Bsdf, ClothMaterial, ClothParams, Footprint, Side, luminance};
use drawloom_weave::Texel;
use glam::Vec3;

use crate::output::Image;
use crate::output::ImageFile;
use drawloom_draw::canvas::{Anchor, Canvas};
use drawloom_draw::font;

/// A direction from polar angle and azimuth (from the warp).
pub fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// Parse `NAME=VALUE` material parameters.
pub fn params(pairs: &[String]) -> Result<ClothParams> {
    let mut p = ClothParams::default();
    for pair in pairs {
        let Some((k, v)) = pair.split_once('=') else {
            bail!("--param {pair:?}: expected NAME=VALUE");
        };
        p.set(k.trim(), v)
            .with_context(|| format!("--param {pair}"))?;
    }
    p.validate().context("cloth parameters")?;
    Ok(p)
}

/// The other face's frame: the same warp, the normal and `t_weft` flipped.
fn other_face(w: Vec3) -> Vec3 {
    Vec3::new(w.x, -w.y, -w.z)
}

/// `drawloom bsdf eval`.
/// The longest line `eval` reads.
const LINE_BYTES: usize = 4096;

pub fn eval(
    material: &ClothMaterial,
    side: Side,
    footprint: f32,
    input: &mut dyn BufRead,
    name: &str,
    out: &mut dyn std::io::Write,
) -> Result<()> {
    let mut line = String::new();
    let mut number = 0;
    loop {
        line.clear();
        // A line is at most LINE_BYTES: a stream without newlines must not fill memory.
        let read = (&mut *input)
            .take(LINE_BYTES as u64 + 1)
            .read_line(&mut line)
            .with_context(|| format!("reading {name}"))?;
        if read == 0 {
            break;
        }
        number += 1;
        if line.len() > LINE_BYTES {
            anyhow::bail!("{name}:{number}: a line longer than {LINE_BYTES} bytes");
        }
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let values: Vec<f32> = text
            .split_whitespace()
            .map(str::parse::<f32>)
            .collect::<Result<_, _>>()
            .ok()
            .filter(|v: &Vec<f32>| v.len() == 6 && v.iter().all(|x| x.is_finite()))
            .with_context(|| {
                format!("{name}:{number}: expected six numbers `u v theta_i phi_i theta_o phi_o`, got {text:?}")
            })?;
        let (u, v) = (values[0], values[1]);
        let mut wi = dir(values[2], values[3]);
        let mut wo = dir(values[4], values[5]);
        let mut face = side;
        if wo.z < 0.0 {
            face = side.flip();
            wi = other_face(wi);
            wo = other_face(wo);
        }
        let bsdf = material.bsdf(face, u, v, Footprint::round(footprint));
        let f = bsdf.eval(wo, wi);
        let pdf = bsdf.pdf(wo, wi);
        let pass = bsdf.pass_through(wo).x;
        writeln!(out, "{} {} {} {} {}", f.x, f.y, f.z, pdf, pass)
            .context("writing to standard output")?;
    }
    Ok(())
}

/// The level-0 texels of the most warp-faced and the most weft-faced cells of the front.
fn regions(material: &ClothMaterial) -> (Texel, Texel) {
    let l0 = &material.maps().levels()[0];
    let (mut warp, mut weft) = ((f32::MIN, Texel::default()), (f32::MAX, Texel::default()));
    for r in 0..l0.height {
        for c in 0..l0.width {
            let t = l0.texel(Side::Front, c, r);
            let g = t.grammar();
            if g > warp.0 {
                warp = (g, t);
            }
            if g < weft.0 {
                weft = (g, t);
            }
        }
    }
    (warp.1, weft.1)
}

/// A false-colour ramp for a BSDF value relative to a white Lambertian (`π f`), on a log
/// scale from 0.01 (black) through 1 (green) to 100 (white).
fn ramp(v: f32) -> [u8; 3] {
    let t = ((v.max(1e-6).log10() + 2.0) / 4.0).clamp(0.0, 1.0);
    let stops = [
        (0.0, [0.0, 0.0, 0.0]),
        (0.25, [0.15, 0.1, 0.5]),
        (0.5, [0.1, 0.6, 0.4]),
        (0.75, [0.95, 0.8, 0.2]),
        (1.0, [1.0, 1.0, 1.0]),
    ];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            return [0, 1, 2].map(|k| ((c0[k] + (c1[k] - c0[k]) * f) * 255.0) as u8);
        }
    }
    [255; 3]
}

/// A hemisphere seen from above (orthographic): each pixel is a view direction `wo`.
fn hemisphere(f: &dyn Fn(Vec3) -> f32, size: usize, light: Option<Vec3>) -> Image {
    let mut img = Image::new(size, size, [60, 60, 60]);
    let half = size as f32 / 2.0;
    for py in 0..size {
        for px in 0..size {
            let x = (px as f32 + 0.5 - half) / half;
            let y = (half - py as f32 - 0.5) / half;
            let r2 = x * x + y * y;
            if r2 >= 1.0 {
                continue;
            }
            let wo = Vec3::new(x, y, (1.0 - r2).sqrt());
            img.pixels[py * size + px] = ramp(PI * f(wo));
        }
    }
    if let Some(l) = light {
        // Mark where the light's mirror direction lands.
        let (mx, my) = (-l.x, -l.y);
        let (cx, cy) = ((half + mx * half) as usize, (half - my * half) as usize);
        img.fill_rect(cx.saturating_sub(4), cy, 9, 1, [255, 60, 60]);
        img.fill_rect(cx, cy.saturating_sub(4), 1, 9, [255, 60, 60]);
    }
    img
}

fn line(img: &mut Image, a: (f32, f32), b: (f32, f32), c: [u8; 3]) {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for k in 0..=n {
        let t = k as f32 / n as f32;
        let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        if x >= 0.0 && y >= 0.0 {
            img.fill_rect(x as usize, y as usize, 2, 2, c);
        }
    }
}

const SUBTITLE: &str =
    "seen from above: each point a view direction, rings at 30° and 60° from the normal";

/// A hemisphere picture framed for a reader: a title, rings at θo = 30° and 60°, the azimuths
/// named (φ = 0° along the warp, to the right; 90° along the weft, up), and a colour bar of
/// the ramp with its values.
fn framed_hemisphere(hemi: Image, title: &str) -> Image {
    let (size, margin) = (hemi.width, 12usize);
    let bar_w = 16;
    let top = margin + 3 * (font::height(1) + 6);
    let width = (margin + size + 3 * margin + bar_w + font::width("0.01", 1) + 2 * margin)
        .max(font::width(title, 1) + 2 * margin)
        .max(font::width(SUBTITLE, 1) + 2 * margin);
    let height = top + size + 2 * margin + font::height(1);
    let mut img = Image::new(width, height, [250, 250, 250]);
    let ink = [30, 30, 30];
    img.text(margin, margin, title, 1, ink, Anchor::Start);
    img.text(
        margin,
        margin + font::height(1) + 6,
        SUBTITLE,
        1,
        [90, 90, 90],
        Anchor::Start,
    );
    let (x0, y0) = (margin, top);
    for y in 0..size {
        let dst = (y0 + y) * width + x0;
        img.pixels[dst..dst + size].copy_from_slice(&hemi.pixels[y * size..(y + 1) * size]);
    }
    let half = size as f32 / 2.0;
    let (cx, cy) = (x0 as f32 + half, y0 as f32 + half);
    for deg in [30.0f32, 60.0] {
        let r = deg.to_radians().sin() * half;
        for k in 0..360 {
            if k % 4 < 2 {
                let a = (k as f32).to_radians();
                let (x, y) = (cx + r * a.cos(), cy - r * a.sin());
                img.fill_rect(x as usize, y as usize, 1, 1, [255, 255, 255]);
            }
        }
        img.text(
            (cx + r) as usize + 2,
            cy as usize + 2,
            &format!("{deg:.0}°"),
            1,
            [255; 3],
            Anchor::Start,
        );
    }
    img.text(
        x0 + size,
        y0 + size + 4,
        "φ = 0° (warp) →",
        1,
        ink,
        Anchor::End,
    );
    img.text(
        x0 + size / 2,
        y0.saturating_sub(font::height(1) + 3),
        "↑ φ = 90° (weft)",
        1,
        ink,
        Anchor::Middle,
    );
    // The colour bar: 100 at the top, 0.01 at the bottom, one label a decade.
    let bx = x0 + size + 3 * margin;
    for y in 0..size {
        let t = 1.0 - (y as f32 + 0.5) / size as f32;
        let v = 10f32.powf(4.0 * t - 2.0);
        img.fill_rect(bx, y0 + y, bar_w, 1, ramp(v));
    }
    for (k, label) in ["100", "10", "1", "0.1", "0.01"].iter().enumerate() {
        let y = y0 + (k * (size - 1)) / 4;
        img.fill_rect(bx + bar_w, y, 4, 1, ink);
        img.text(
            bx + bar_w + 6,
            y.saturating_sub(3),
            label,
            1,
            ink,
            Anchor::Start,
        );
    }
    img.text(bx + bar_w / 2, y0 + size + 6, "π f", 1, ink, Anchor::Middle);
    img
}

/// A polar slice: `π f · cos θo` (unit irradiance) against the view angle in one plane, one
/// curve per function, and the incident direction as a grey ray.
/// One curve of a polar plot: value against angle, its colour and its name.
type Curve<'a> = (&'a dyn Fn(f32) -> f32, [u8; 3], &'a str);

fn polar(curves: &[Curve<'_>], incident: f32, below: bool, title: &str) -> Image {
    let (w, h) = (640usize, 400usize);
    let mut img = Image::new(w, h, [250, 250, 250]);
    let (cx, cy) = (w as f32 / 2.0, h as f32 - 40.0);
    let mut top = 1e-3f32;
    let samples = 361;
    let values: Vec<Vec<f32>> = curves
        .iter()
        .map(|(f, _, _)| {
            (0..samples)
                .map(|k| {
                    let t = -FRAC_PI_2 + PI * k as f32 / (samples - 1) as f32;
                    f(t).max(0.0) * t.cos()
                })
                .collect()
        })
        .collect();
    for v in &values {
        top = top.max(v.iter().copied().fold(0.0, f32::max));
    }
    // Scale to the curves; the white Lambertian reference (a circle through the origin, of
    // diameter 1) is drawn when it fits.
    let scale = 290.0 / top;
    for k in (0..samples).filter(|_| top >= 0.5) {
        let t = -FRAC_PI_2 + PI * k as f32 / (samples - 1) as f32;
        let r = t.cos() * scale;
        let (x, y) = (cx + r * t.sin(), cy - r * t.cos());
        img.fill_rect(x as usize, y as usize, 1, 1, [180, 180, 180]);
    }
    line(&mut img, (20.0, cy), (w as f32 - 20.0, cy), [120, 120, 120]);
    // The light: where it comes from, or (from behind) where it would go straight on.
    let (sx, sy) = if below {
        (incident.sin(), incident.cos())
    } else {
        (-incident.sin(), incident.cos())
    };
    line(
        &mut img,
        (cx, cy),
        (cx + 270.0 * sx, cy - 270.0 * sy),
        [150, 150, 150],
    );
    for (v, (_, color, _)) in values.iter().zip(curves) {
        let mut prev = None;
        for (k, &r) in v.iter().enumerate() {
            let t = -FRAC_PI_2 + PI * k as f32 / (samples - 1) as f32;
            let p = (cx + r * scale * t.sin(), cy - r * scale * t.cos());
            if let Some(q) = prev {
                line(&mut img, q, p, *color);
            }
            prev = Some(p);
        }
    }
    // The axes: the view angle along the base line, the radius's meaning and its scale.
    let ink = [30, 30, 30];
    for deg in (-90..=90).step_by(30) {
        let t = (deg as f32).to_radians();
        let r = 300.0;
        let (x, y) = (cx + r * t.sin(), cy - r * t.cos());
        img.fill_rect(x as usize, y as usize, 2, 2, ink);
        let label = format!("{deg}°");
        let (lx, ly) = (cx + (r + 12.0) * t.sin(), cy - (r + 12.0) * t.cos());
        let lx = lx.clamp(16.0, w as f32 - 16.0) as usize;
        img.text(
            lx,
            (ly as usize).min(h - 12).saturating_sub(3),
            &label,
            1,
            ink,
            Anchor::Middle,
        );
    }
    img.text(
        cx as usize,
        cy as usize + 16,
        "θo, the view angle from the normal",
        1,
        ink,
        Anchor::Middle,
    );
    img.text(8, 8, title, 1, ink, Anchor::Start);
    img.text(
        8,
        22,
        &format!("radius: π f cos θo (radiance under unit irradiance); full scale {top:.3}"),
        1,
        [90, 90, 90],
        Anchor::Start,
    );
    if top >= 0.5 {
        img.text(
            8,
            34,
            "dotted grey: a white Lambertian",
            1,
            [150, 150, 150],
            Anchor::Start,
        );
    }
    img.text(
        8,
        46,
        "grey ray: the light",
        1,
        [150, 150, 150],
        Anchor::Start,
    );
    for (k, (_, color, name)) in curves.iter().enumerate() {
        let y = 8 + 14 * k;
        img.fill_rect(w - 150, y + 2, 14, 3, *color);
        img.text(w - 130, y, name, 1, ink, Anchor::Start);
    }
    img
}

/// `drawloom bsdf plot`.
pub fn plot(material: &ClothMaterial, theta_i: f32, dir_out: &Path) -> Result<Vec<String>> {
    crate::output::create_folder(dir_out)?;
    let (warp_t, weft_t) = regions(material);
    let warp = Bsdf::Distant(material.distant_from_texel(Side::Front, &warp_t));
    let weft = Bsdf::Distant(material.distant_from_texel(Side::Front, &weft_t));
    let mut written = Vec::new();
    let mut save = |img: Image, name: &str| -> Result<()> {
        img.save_png(&dir_out.join(name))?;
        written.push(name.to_string());
        Ok(())
    };
    for (plane, phi) in [("warp-plane", 0.0f32), ("weft-plane", FRAC_PI_2)] {
        let wi = dir(theta_i, phi + PI);
        for (region, b) in [("warp-faced", &warp), ("weft-faced", &weft)] {
            let img = framed_hemisphere(
                hemisphere(&|wo| luminance(b.eval(wo, wi)), 320, Some(wi)),
                &format!(
                    "{region} cloth, light at θi = {:.0}° in the {} (red cross: its mirror)",
                    theta_i.to_degrees(),
                    plane.replace('-', " ")
                ),
            );
            save(img, &format!("hemi-{region}-{plane}.png"))?;
        }
        let fw = |t: f32| luminance(warp.eval(dir(t, phi), wi)) * PI;
        let ff = |t: f32| luminance(weft.eval(dir(t, phi), wi)) * PI;
        let img = polar(
            &[
                (&fw, [200, 40, 40], "warp-faced"),
                (&ff, [40, 70, 200], "weft-faced"),
            ],
            theta_i,
            false,
            &format!(
                "reflection in the {}, light at θi = {:.0}°",
                plane.replace('-', " "),
                theta_i.to_degrees()
            ),
        );
        save(img, &format!("polar-{plane}.png"))?;
    }
    // Transmission: light from behind, at theta_i on the far side, in the warp plane.
    let wi = dir(PI - theta_i, PI);
    let mean = Bsdf::Distant(material.distant(Side::Front, 0.0, 0.0, Footprint::round(1e4)));
    save(
        framed_hemisphere(
            hemisphere(&|wo| luminance(mean.eval(wo, wi)), 320, None),
            &format!(
                "light through the cloth (far view), from behind at θi = {:.0}°",
                theta_i.to_degrees()
            ),
        ),
        "hemi-transmission.png",
    )?;
    let (tw, tf) = (
        |t: f32| luminance(warp.eval(dir(t, 0.0), wi)) * PI,
        |t: f32| luminance(weft.eval(dir(t, 0.0), wi)) * PI,
    );
    save(
        polar(
            &[
                (&tw, [200, 40, 40], "warp-faced"),
                (&tf, [40, 70, 200], "weft-faced"),
            ],
            theta_i,
            true,
            &format!(
                "transmission in the warp plane, light from behind at θi = {:.0}°",
                theta_i.to_degrees()
            ),
        ),
        "polar-transmission.png",
    )?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hemisphere's frame carries a colour bar that is the ramp itself, from 100 at the
    /// top to 0.01 at the bottom, and a title.
    #[test]
    fn a_hemisphere_has_its_colour_bar_and_title() {
        let hemi = hemisphere(&|_| 0.1 / PI, 64, None);
        let img = framed_hemisphere(hemi, "TITLE");
        // Find the bar: the column right of the picture whose top pixel is the ramp's top.
        let top = 12 + 3 * (font::height(1) + 6);
        let at = |x: usize, y: usize| img.pixels[y * img.width + x];
        let bar: Vec<usize> = (64 + 12..img.width)
            .filter(|&x| {
                at(x, top).iter().all(|&c| c > 240) && at(x, top + 63).iter().all(|&c| c < 40)
            })
            .collect();
        assert!(
            bar.len() >= 16 && bar[15] == bar[0] + 15,
            "a colour bar 16 px wide: {bar:?}"
        );
        // In between, the ramp's middle: 1 is green.
        let mid = at(bar[0], top + 32);
        assert!(mid[1] > mid[0] && mid[1] > mid[2], "{mid:?}");
        // The title's ink is in the first text row.
        assert!(
            img.pixels[12 * img.width..20 * img.width]
                .iter()
                .any(|p| p[0] < 100)
        );
    }
}
