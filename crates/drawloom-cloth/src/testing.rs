//! The statistical battery every BSDF here passes, as serious renderers test theirs (pbrt-v4's
//! `bsdfs_test`, Mitsuba 3's `chi2`): finite and non-negative values, reciprocity, a white
//! furnace bound, and a χ² goodness-of-fit of `sample` against `pdf`. Public so that each model
//! gets it for a few lines, in this crate's tests and in the renderer's.

use std::f64::consts::PI;

use glam::Vec3;

use crate::{Rgb, Scatter};

pub use crate::sampling::Pcg;

/// The 2/2 twill most tests and benches weave: rows of the drawdown, `#` where the warp is up.
pub const TWILL: [&str; 4] = ["##..", ".##.", "..##", "#..#"];

/// A drawdown from rows of `#` (warp up) and anything else (weft up).
pub fn drawdown(rows: &[&str]) -> Vec<Vec<bool>> {
    rows.iter()
        .map(|r| r.chars().map(|c| c == '#').collect())
        .collect()
}

/// The direction at polar angle `theta` and azimuth `phi` (from the warp, `x`).
pub fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// `∫ eval(wo, wi) |cos θi| dωi` over the whole sphere, by a stratified midpoint rule in
/// `(cos θ, φ)` with `n × 2n` cells per hemisphere: reflection and transmission.
pub fn albedo(bsdf: &impl Scatter, wo: Vec3, n: usize) -> (Rgb, Rgb) {
    let (mut r, mut t) = (Rgb::ZERO, Rgb::ZERO);
    let dphi = 2.0 * std::f32::consts::PI / (2 * n) as f32;
    let dmu = 1.0 / n as f32;
    for i in 0..n {
        let mu = (i as f32 + 0.5) * dmu;
        let s = (1.0 - mu * mu).sqrt();
        for j in 0..2 * n {
            let phi = (j as f32 + 0.5) * dphi;
            let up = Vec3::new(s * phi.cos(), s * phi.sin(), mu);
            let down = Vec3::new(up.x, up.y, -mu);
            r += bsdf.eval(wo, up) * mu * dmu * dphi;
            t += bsdf.eval(wo, down) * mu * dmu * dphi;
        }
    }
    (r, t)
}

/// Regularised upper incomplete gamma `Q(a, x)` (series for small `x`, a continued fraction
/// otherwise), for χ² p-values.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_gamma_a = ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - ln_gamma_a).exp()
    } else {
        // Lentz's method for the continued fraction.
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (-x + a * x.ln() - ln_gamma_a).exp() * h
    }
}

/// `ln Γ(x)` by the Lanczos approximation.
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (k, g) in G.iter().enumerate().skip(1) {
        a += g / (x + k as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The outcome of a χ² test.
#[derive(Clone, Debug)]
pub struct Chi2 {
    /// The statistic.
    pub statistic: f64,
    /// Degrees of freedom after pooling.
    pub dof: usize,
    /// `P(χ² ≥ statistic)`.
    pub p_value: f64,
    /// Samples drawn that fell where the pdf is zero (must be none).
    pub outside: usize,
    /// `∫ pdf` over the sphere (at most 1).
    pub pdf_integral: f64,
}

/// χ² goodness of fit of `sample` against `pdf` for one `wo`, over `theta_bins × 2·theta_bins`
/// cells of the whole sphere (in `cos θ` and `φ`), with `samples` draws. Cells whose expected
/// count is below 5 are pooled.
pub fn chi2(bsdf: &impl Scatter, wo: Vec3, samples: usize, theta_bins: usize, seed: u64) -> Chi2 {
    let (nt, np) = (theta_bins, 2 * theta_bins);
    let cell = |w: Vec3| -> usize {
        let t = (((1.0 - w.z.clamp(-1.0, 1.0)) * 0.5) * nt as f32) as usize;
        let phi = w.y.atan2(w.x).rem_euclid(2.0 * std::f32::consts::PI);
        let p = (phi / (2.0 * std::f32::consts::PI) * np as f32) as usize;
        t.min(nt - 1) * np + p.min(np - 1)
    };
    let mut observed = vec![0f64; nt * np];
    let mut rng = Pcg::new(seed);
    for _ in 0..samples {
        let (ul, u0, u1) = (rng.unit(), rng.unit(), rng.unit());
        if let Some(s) = bsdf.sample(wo, ul, [u0, u1]) {
            observed[cell(s.wi)] += 1.0;
        }
    }
    // Expected counts: integrate the pdf over each cell with a 6 × 6 midpoint rule.
    let sub = 6;
    let mut expected = vec![0f64; nt * np];
    let dz = 2.0 / nt as f64;
    let dphi = 2.0 * PI / np as f64;
    for t in 0..nt {
        for p in 0..np {
            let mut sum = 0.0;
            for a in 0..sub {
                let z = 1.0 - (t as f64 + (a as f64 + 0.5) / sub as f64) * dz;
                let s = (1.0 - z * z).max(0.0).sqrt();
                for b in 0..sub {
                    let phi = (p as f64 + (b as f64 + 0.5) / sub as f64) * dphi;
                    let w = Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32);
                    sum += f64::from(bsdf.pdf(wo, w));
                }
            }
            expected[t * np + p] = sum / (sub * sub) as f64 * dz * dphi;
        }
    }
    let pdf_integral: f64 = expected.iter().sum();
    let mut outside = 0;
    for (o, e) in observed.iter().zip(&expected) {
        if *e == 0.0 && *o > 0.0 {
            outside += *o as usize;
        }
    }
    // Pool low-expectation cells in order of expectation.
    let mut cells: Vec<(f64, f64)> = expected
        .iter()
        .map(|e| e * samples as f64)
        .zip(observed.iter().copied())
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut pool_e, mut pool_o) = (0.0, 0.0);
    let mut stat = 0.0;
    let mut bins = 0usize;
    for (e, o) in cells {
        if e < 5.0 {
            pool_e += e;
            pool_o += o;
            if pool_e >= 5.0 {
                stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
                bins += 1;
                pool_e = 0.0;
                pool_o = 0.0;
            }
            continue;
        }
        stat += (o - e) * (o - e) / e;
        bins += 1;
    }
    if pool_e > 0.0 {
        stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e.max(1.0);
        bins += 1;
    }
    let dof = bins.saturating_sub(1).max(1);
    Chi2 {
        statistic: stat,
        dof,
        p_value: gamma_q(dof as f64 / 2.0, stat / 2.0),
        outside,
        pdf_integral,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incomplete_gamma_matches_known_values() {
        // χ² with 1 dof: P(X ≥ 3.841) = 0.05; with 10 dof: P(X ≥ 18.307) = 0.05.
        assert!((gamma_q(0.5, 3.841 / 2.0) - 0.05).abs() < 1e-3);
        assert!((gamma_q(5.0, 18.307 / 2.0) - 0.05).abs() < 1e-3);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-10);
    }
}
