//! An equirectangular environment map (read from EXR), importance-sampled by its luminance.
//!
//! Directions map to the image with `+y` up: `θ = acos(y)` runs down the rows from the top,
//! `φ = atan2(z, x)` across the columns. Sampling picks a row by its marginal distribution and
//! a column within it, each weighted by luminance × `sin θ` (the solid angle of a row), so the
//! pdf in solid angle is `p(u, v) / (2π² sin θ)`.

use std::f32::consts::PI;
use std::path::Path;

use drawloom_cloth::{Rgb, luminance};

use crate::limits;
use glam::Vec3;

/// Why an environment map cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvMapError {
    /// The file could not be read.
    #[error(transparent)]
    File(#[from] drawloom_wif::file::FileError),
    /// The EXR reader refused the file.
    #[error("not an OpenEXR image that can be read")]
    Exr(#[source] exr::error::Error),
    /// No layer has R, G and B channels.
    #[error("no layer has R, G and B channels (channels found: {})", if .0.is_empty() { "none".to_string() } else { .0.join(", ") })]
    NoRgb(Vec<String>),
    /// More pixels than the cap.
    #[error("the map is too large")]
    TooLarge(#[source] limits::LimitError),
    /// The pixel count does not match the size.
    #[error("a map of {width}×{height} with {pixels} pixels")]
    Size {
        /// Width.
        width: usize,
        /// Height.
        height: usize,
        /// Pixels given.
        pixels: usize,
    },
    /// A pixel that is not a usable radiance.
    #[error("pixel ({x}, {y}) is {value:?}: every channel must be a finite radiance from 0 to {max:e}", max = limits::RADIANCE.max)]
    BadPixel {
        /// Column.
        x: usize,
        /// Row from the top.
        y: usize,
        /// Its value.
        value: [f32; 3],
    },
}

/// The first layer with R, G and B channels of an EXR held in memory: width, height and the
/// pixels row by row from the top. Its header is read first, so that a layer larger than
/// [`limits::MAP_PIXELS`] is refused before its pixels are allocated.
pub fn read_rgb_exr(bytes: &[u8]) -> Result<(usize, usize, Vec<Rgb>), EnvMapError> {
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .map_err(EnvMapError::Exr)?;
    let has = |h: &exr::meta::header::Header, name: &str| {
        h.channels
            .list
            .iter()
            .any(|c| c.name.to_string().eq_ignore_ascii_case(name))
    };
    let Some(header) = meta
        .headers
        .iter()
        .find(|h| !h.deep && has(h, "R") && has(h, "G") && has(h, "B"))
    else {
        let found: Vec<String> = meta
            .headers
            .iter()
            .flat_map(|h| h.channels.list.iter().map(|c| c.name.to_string()))
            .take(16)
            .collect();
        return Err(EnvMapError::NoRgb(found));
    };
    let size = header.layer_size;
    let pixels = (size.0 as u64).saturating_mul(size.1 as u64);
    limits::MAP_PIXELS
        .check(pixels)
        .map_err(EnvMapError::TooLarge)?;
    use exr::prelude::{ReadChannels, ReadLayers};
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: exr::math::Vec2<usize>, _: &exr::image::RgbaChannels| {
                (size.0, vec![Rgb::ZERO; size.0 * size.1])
            },
            |(w, px): &mut (usize, Vec<Rgb>),
             pos: exr::math::Vec2<usize>,
             (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.1 * *w + pos.0] = Rgb::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(EnvMapError::Exr)?;
    let (w, pixels) = image.layer_data.channel_data.pixels;
    let h = pixels.len() / w.max(1);
    Ok((w, h, pixels))
}

/// An environment map.
#[derive(Clone, Debug)]
pub struct EnvMap {
    width: usize,
    height: usize,
    pixels: Vec<Rgb>,
    /// Cumulative row weights, `height + 1` entries, normalised.
    marginal: Vec<f32>,
    /// Cumulative column weights per row, `(width + 1) × height`, normalised per row.
    conditional: Vec<f32>,
    /// The sum of all weights (for the pdf).
    total: f32,
}

impl EnvMap {
    /// Read an EXR file's first layer with R, G and B channels: a regular file of at most
    /// [`limits::MAP_FILE_BYTES`], whose header is read first so that a map larger than
    /// [`limits::MAP_PIXELS`] is refused before its pixels are allocated.
    pub fn load(path: &Path) -> Result<EnvMap, EnvMapError> {
        let bytes = drawloom_wif::file::read_regular(path, limits::MAP_FILE_BYTES.value())?;
        EnvMap::from_exr_bytes(&bytes)
    }

    /// Read an EXR held in memory (see [`EnvMap::load`]).
    pub fn from_exr_bytes(bytes: &[u8]) -> Result<EnvMap, EnvMapError> {
        let (w, h, pixels) = read_rgb_exr(bytes)?;
        EnvMap::new(w, h, pixels)
    }

    /// A map from pixels (row by row from the top).
    pub fn new(width: usize, height: usize, pixels: Vec<Rgb>) -> Result<EnvMap, EnvMapError> {
        if width == 0 || height == 0 || pixels.len() != width * height {
            return Err(EnvMapError::Size {
                width,
                height,
                pixels: pixels.len(),
            });
        }
        if let Some(k) = pixels.iter().position(|p| {
            !p.is_finite()
                || p.min_element() < limits::RADIANCE.min as f32
                || p.max_element() > limits::RADIANCE.max as f32
        }) {
            return Err(EnvMapError::BadPixel {
                x: k % width,
                y: k / width,
                value: pixels[k].to_array(),
            });
        }
        let mut conditional = Vec::with_capacity((width + 1) * height);
        let mut row_mass = Vec::with_capacity(height);
        for y in 0..height {
            let sin = (PI * (y as f32 + 0.5) / height as f32).sin();
            let mut acc = 0.0f32;
            conditional.push(0.0);
            for x in 0..width {
                acc += luminance(pixels[y * width + x]).max(0.0) * sin;
                conditional.push(acc);
            }
            row_mass.push(acc);
            let row = &mut conditional[y * (width + 1)..(y + 1) * (width + 1)];
            if acc > 0.0 {
                row.iter_mut().for_each(|c| *c /= acc);
            } else {
                for (k, c) in row.iter_mut().enumerate() {
                    *c = k as f32 / width as f32;
                }
            }
        }
        let total: f32 = row_mass.iter().sum();
        let mut marginal = Vec::with_capacity(height + 1);
        marginal.push(0.0);
        let mut acc = 0.0;
        for m in &row_mass {
            acc += if total > 0.0 {
                m / total
            } else {
                1.0 / height as f32
            };
            marginal.push(acc);
        }
        Ok(EnvMap {
            width,
            height,
            pixels,
            marginal,
            conditional,
            total,
        })
    }

    fn texel(&self, d: Vec3) -> (usize, usize) {
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let phi = d.z.atan2(d.x).rem_euclid(2.0 * PI);
        let x = ((phi / (2.0 * PI) * self.width as f32) as usize).min(self.width - 1);
        let y = ((theta / PI * self.height as f32) as usize).min(self.height - 1);
        (x, y)
    }

    /// Radiance arriving from direction `d` (unit).
    pub fn eval(&self, d: Vec3) -> Rgb {
        let (x, y) = self.texel(d);
        self.pixels[y * self.width + x]
    }

    /// The solid-angle density of [`EnvMap::sample`] for direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let (x, y) = self.texel(d);
        let total = self.total;
        if total <= 0.0 {
            return 1.0 / (4.0 * PI);
        }
        let sin_row = (PI * (y as f32 + 0.5) / self.height as f32).sin();
        let w = luminance(self.pixels[y * self.width + x]).max(0.0) * sin_row;
        // The texel's probability over its (u, v) area 1/(W·H), then over the solid angle
        // dω = 2π² sin θ du dv at d itself: samples are uniform in (u, v) within a texel.
        let p_uv = w / total * (self.width * self.height) as f32;
        let sin = (1.0 - d.y * d.y).max(0.0).sqrt();
        p_uv / (2.0 * PI * PI * sin.max(1e-6))
    }

    /// The luminance of the map averaged over the sphere of directions.
    pub fn mean_luminance(&self) -> f32 {
        // Σ L sin θ over the texels, each of solid angle (π / H)(2π / W) / sin θ · sin θ,
        // over 4π.
        self.total * PI / (2.0 * (self.width * self.height) as f32)
    }

    /// Draw a direction: `(direction, radiance, pdf)`.
    pub fn sample(&self, u0: f32, u1: f32) -> (Vec3, Rgb, f32) {
        let pick = |cdf: &[f32], u: f32| -> (usize, f32) {
            let n = cdf.len() - 1;
            let k = cdf.partition_point(|&c| c <= u).clamp(1, n) - 1;
            let (a, b) = (cdf[k], cdf[k + 1]);
            (k, if b > a { (u - a) / (b - a) } else { 0.5 })
        };
        let (y, fy) = pick(&self.marginal, u0);
        let row = &self.conditional[y * (self.width + 1)..(y + 1) * (self.width + 1)];
        let (x, fx) = pick(row, u1);
        let theta = PI * (y as f32 + fy) / self.height as f32;
        let phi = 2.0 * PI * (x as f32 + fx) / self.width as f32;
        let d = Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        );
        (d, self.pixels[y * self.width + x], self.pdf(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sky() -> EnvMap {
        // A dim sky with one bright patch.
        let (w, h) = (32, 16);
        let mut px = vec![Rgb::splat(0.2); w * h];
        for y in 3..5 {
            for x in 20..23 {
                px[y * w + x] = Rgb::splat(50.0);
            }
        }
        EnvMap::new(w, h, px).unwrap()
    }

    #[test]
    fn pdf_integrates_to_one_and_samples_land_where_the_light_is() {
        let m = sky();
        let n = 400;
        let mut sum = 0.0;
        for i in 0..n {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - z * z).sqrt();
            for j in 0..2 * n {
                let phi = (j as f32 + 0.5) / (2 * n) as f32 * 2.0 * PI;
                sum += m.pdf(Vec3::new(r * phi.cos(), z, r * phi.sin()));
            }
        }
        let integral = sum * (2.0 / n as f32) * (2.0 * PI / (2 * n) as f32);
        assert!((integral - 1.0).abs() < 0.02, "{integral}");
        let mut bright = 0;
        for k in 0..1000 {
            let (d, l, pdf) = m.sample(
                (k as f32 + 0.5) / 1000.0,
                ((k * 7919) % 1000) as f32 / 1000.0,
            );
            assert!((d.length() - 1.0).abs() < 1e-4 && pdf > 0.0);
            assert_eq!(l, m.eval(d));
            if l.x > 1.0 {
                bright += 1;
            }
        }
        // The patch holds about 76 % of the sky's luminance × solid angle.
        assert!((700..830).contains(&bright), "{bright}");
    }
}
