//! A denoiser guided by the albedo and normal AOVs: an edge-avoiding à-trous wavelet filter
//! (Dammertz et al. 2010) with the luminance edge stop scaled by each pixel's own noise (as
//! SVGF does, Schied et al. 2017).
//!
//! **The weave is kept by construction.** The image is first divided by the albedo AOV (the
//! weave's colour at each pixel, the texture a plain renderer would use), so that what is
//! filtered is the light falling on the cloth, not the pattern; the pattern is multiplied back
//! afterwards, pixel by pixel. The filter also stops at changes of albedo and normal, so that
//! light is not smeared across a thread of another colour or round a fold.
//!
//! Five passes of a 5 × 5 B3-spline kernel, with holes of 1, 2, 4, 8 and 16 pixels: a
//! footprint of 61 pixels for 125 taps a pixel. Each tap's weight is
//!
//! ```text
//! w = h(i) h(j) · exp(−|n_p − n_q|² / σ_n²) · exp(−|a_p − a_q|² / σ_a²)
//!       · exp(−|l_p − l_q| / (σ_l √var_p + ε))
//! ```
//!
//! with `n` the normal, `a` the albedo, `l` the luminance of the light being filtered and
//! `var` its variance, filtered alongside (by the squared weights) so that each pass stops at
//! what is left of the noise. Parameters: `σ_n = 0.3`, `σ_a = 0.1`, `σ_l = 1`. SVGF's
//! `σ_l = 4` blurred the shading of sub-pixel threads, which is signal here, not noise: at
//! 16 spp it made the close-up benchmark 43 % worse against a 4096-spp reference, where
//! `σ_l = 1` makes it 12 % better (the demo 25 %, the gaps lit from behind 24 %).
//!
//! `var` is the error variance of each pixel's mean as its two blocks of Sobol samples
//! measure it ([`crate::Accumulator::error_variance`]), not the spread of its samples, which
//! for stratified points overstates the error and made the filter blur what the samples had
//! already resolved.
//!
//! The guides are the albedo and normal of what each pixel's samples meet first, averaged
//! like the image ([`crate::Accumulator::aovs`]): a guide taken at the pixel's centre alone
//! differs from the pixel's mean wherever threads are smaller than a pixel, and dividing by
//! it leaves the pattern in what is filtered.

use drawloom_cloth::{Rgb, luminance};
use glam::Vec3;
use rayon::prelude::*;

use crate::integrator::{Aovs, Film};

/// The B3-spline kernel's taps.
const KERNEL: [f32; 5] = [1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0];
const PASSES: usize = 5;
const SIGMA_NORMAL: f32 = 0.3;
const SIGMA_ALBEDO: f32 = 0.1;
const SIGMA_LUMINANCE: f32 = 1.0;
/// Albedo below which a pixel is taken as having none (it keeps its value undivided).
const MIN_ALBEDO: f32 = 1e-3;

/// Denoise `film`, whose pixels have the variance of their mean luminance `variance`, guided
/// by `aovs` of the same size.
pub fn denoise(film: &Film, aovs: &Aovs, variance: &[f32]) -> Film {
    let (w, h) = (film.width, film.height);
    let n = w * h;
    assert!(
        aovs.width == w && aovs.height == h && variance.len() == n && film.pixels.len() == n,
        "the film, its AOVs and its variance are of one size"
    );
    // Divide out the albedo: the light on the cloth, not its pattern, is filtered.
    let albedo: Vec<Rgb> = aovs
        .albedo
        .iter()
        .map(|a| {
            if a.max_element() > MIN_ALBEDO {
                a.max(Rgb::splat(MIN_ALBEDO))
            } else {
                Rgb::ONE
            }
        })
        .collect();
    let mut light: Vec<Rgb> = film
        .pixels
        .iter()
        .zip(&albedo)
        .map(|(c, a)| *c / *a)
        .collect();
    let mut var: Vec<f32> = variance
        .iter()
        .zip(&albedo)
        .map(|(v, a)| v / luminance(*a).max(MIN_ALBEDO).powi(2))
        .collect();
    let normal: &[Vec3] = &aovs.normal;
    let guide_albedo: &[Rgb] = &aovs.albedo;
    for pass in 0..PASSES {
        let step = 1usize << pass;
        let (src, src_var) = (&light, &var);
        let out: Vec<(Rgb, f32)> = (0..n)
            .into_par_iter()
            .map(|p| {
                let (x, y) = ((p % w) as i64, (p / w) as i64);
                let (lp, np, ap) = (luminance(src[p]), normal[p], guide_albedo[p]);
                let scale = SIGMA_LUMINANCE * src_var[p].max(0.0).sqrt() + 1e-6;
                let (mut sum, mut wsum, mut vsum) = (Rgb::ZERO, 0.0f32, 0.0f32);
                for (j, kj) in KERNEL.iter().enumerate() {
                    let qy = y + (j as i64 - 2) * step as i64;
                    if qy < 0 || qy >= h as i64 {
                        continue;
                    }
                    for (i, ki) in KERNEL.iter().enumerate() {
                        let qx = x + (i as i64 - 2) * step as i64;
                        if qx < 0 || qx >= w as i64 {
                            continue;
                        }
                        let q = qy as usize * w + qx as usize;
                        let dn = (np - normal[q]).length_squared();
                        let da = (ap - guide_albedo[q]).length_squared();
                        let dl = (lp - luminance(src[q])).abs();
                        let wt = ki
                            * kj
                            * (-dn / (SIGMA_NORMAL * SIGMA_NORMAL)
                                - da / (SIGMA_ALBEDO * SIGMA_ALBEDO)
                                - dl / scale)
                                .exp();
                        sum += src[q] * wt;
                        wsum += wt;
                        vsum += wt * wt * src_var[q];
                    }
                }
                // The centre tap always has weight, so `wsum > 0`.
                (sum / wsum, vsum / (wsum * wsum))
            })
            .collect();
        light = out.iter().map(|v| v.0).collect();
        var = out.iter().map(|v| v.1).collect();
    }
    Film {
        width: w,
        height: h,
        pixels: light.iter().zip(&albedo).map(|(l, a)| *l * *a).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn aovs(w: usize, h: usize, albedo: impl Fn(usize, usize) -> Rgb) -> Aovs {
        Aovs {
            width: w,
            height: h,
            albedo: (0..w * h).map(|k| albedo(k % w, k / w)).collect(),
            normal: vec![Vec3::Z; w * h],
            level: vec![0.0; w * h],
        }
    }

    /// Noise on a flat light goes; a pattern in the albedo stays, pixel for pixel.
    #[test]
    fn the_noise_goes_and_the_pattern_stays() {
        let (w, h) = (64, 64);
        let pattern = |x: usize, y: usize| {
            if (x / 3 + y / 3) % 2 == 0 {
                Rgb::new(0.8, 0.2, 0.1)
            } else {
                Rgb::new(0.1, 0.3, 0.7)
            }
        };
        let mut rng = crate::sampling::Pcg::new(5);
        let noise: Vec<f32> = (0..w * h).map(|_| 1.0 + 0.6 * (rng.unit() - 0.5)).collect();
        let film = Film {
            width: w,
            height: h,
            pixels: (0..w * h)
                .map(|k| pattern(k % w, k / w) * noise[k])
                .collect(),
        };
        // The variance of each pixel's luminance the noise gives: 0.6² / 12 of its square.
        let variance: Vec<f32> = (0..w * h)
            .map(|k| luminance(pattern(k % w, k / w)).powi(2) * 0.6 * 0.6 / 12.0)
            .collect();
        let a = aovs(w, h, pattern);
        let out = denoise(&film, &a, &variance);
        let error = |f: &Film| {
            f.pixels
                .iter()
                .enumerate()
                .map(|(k, p)| (*p - pattern(k % w, k / w)).length_squared())
                .sum::<f32>()
                / (w * h) as f32
        };
        let (before, after) = (error(&film), error(&out));
        assert!(after < 0.5 * before, "error {before} → {after}");
    }

    /// An edge of light (a shadow) with no noise is kept.
    #[test]
    fn a_clean_edge_is_kept() {
        let (w, h) = (32, 16);
        let film = Film {
            width: w,
            height: h,
            pixels: (0..w * h)
                .map(|k| {
                    if k % w < 16 {
                        Rgb::splat(0.05)
                    } else {
                        Rgb::splat(1.0)
                    }
                })
                .collect(),
        };
        let out = denoise(
            &film,
            &aovs(w, h, |_, _| Rgb::splat(0.5)),
            &vec![1e-6; w * h],
        );
        for (p, q) in film.pixels.iter().zip(&out.pixels) {
            assert!(
                (*p - *q).abs().max_element() < 0.02 * p.max_element().max(0.05),
                "{p} → {q}"
            );
        }
    }
}
