//! The cloth baked into a PBR texture set (metallic-roughness with sheen, anisotropy, alpha and
//! transmission, as glTF 2.0 and U3M take it), for tools that take textures, not a BSDF.
//!
//! ## What each map holds
//!
//! Each texel is the **area mean of the model over the texel**. The maps' level-0 cells it
//! overlaps are weighted by the area they share with it ([`drawloom_weave::WeaveMaps::cells_over`]).
//! So a texture's own mip levels, which average texels, stay the means of the model over larger
//! areas. Per cell, with the distant model (`distant.rs`) of the cell's texel:
//!
//! - **Base colour**: the distant model's albedo seen along the normal under the light set-up
//!   ([`BakeLight`]). For the sky, `∫ f(n, wi) cos θi dωi` by 12 × 12 stratified cosine samples.
//!   For a lamp at `θ`, `π f(n, wi)` averaged over 8 azimuths. Linear RGB; the writer encodes it
//!   as sRGB.
//! - **Roughness and anisotropy**, fitted to the model's lobe.
//!   - Light comes at 45° in the plane of the warp (local `x`) and in the plane of the weft
//!     (local `y`). The reflection in that plane, seen at 69 angles from −85° to 85°, is matched
//!     by least squares to a GGX slice over a floor, `s · D(h; α) / (4 cos θi cos θo) + c` (the
//!     floor is the body's diffuse part). `s` and `c` are fitted in closed form for each of 48
//!     values of `α` from 0.02 to 1; the best `α` wins.
//!   - That gives `α_warp` and `α_weft`.
//!   - glTF's roughness is `√min(α)`.
//!   - The anisotropy strength is `√((max α − min α)/(1 − min α))`, which makes
//!     KHR_materials_anisotropy's `α_t = mix(α, 1, strength²)` give back the larger `α`.
//!   - The direction is the axis whose lobe is wider: along the warp (the texture's `v`) or the
//!     weft (`u`).
//!   - The fit's relative RMS error over each slice is kept, and [`Baker::fit`] reports its mean
//!     and worst over the cells.
//! - **Sheen**: the stray fibres' share of the reflection, `φ · k_r c (1 + c)/2` (eq. 4 as the
//!   distant model takes it), as sheen colour. The fibres are diffuse, so the sheen roughness is
//!   [`SHEEN_ROUGHNESS`], the rough end of glTF's Charlie sheen.
//! - **Alpha**: `1 − f_gap`, what the gaps let through seen along the normal.
//! - **Transmission**: light through the threads (not the gaps). It is the diffuse
//!   transmittance `∫ f(n, wi) |cos θi| dωi` over the far hemisphere, as a fraction of the
//!   threads' cover.
//! - **Normal**: the close-up model's tilted yarn normal (`ClothMaterial::thread_normal`, the
//!   stray fibres left out: they do not repeat with the weave), averaged over `k × k` points of
//!   the texel and normalised. It is in tangent space with `x` along `u` (the
//!   ends' axis, fabric `x`) and `y` along `v` (the picks' axis, fabric `y`), the OpenGL
//!   convention. On the back, `u` still runs along fabric `x`: the back's maps are indexed by the
//!   same fabric coordinates, so the back texture sits on the same UVs.
//!
//! The texture covers a whole number of repeats, so it tiles without a seam.

use std::collections::HashMap;
use std::f32::consts::PI;

use drawloom_weave::{Side, Texel};
use glam::Vec3;

use crate::{ClothMaterial, Rgb, luminance, sample_cosine};

/// The sheen roughness of the stray fibres: diffuse scatterers standing off the surface.
pub const SHEEN_ROUGHNESS: f32 = 0.8;

/// The light a base colour is the albedo under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BakeLight {
    /// A uniform sky over the face.
    Sky,
    /// A distant lamp at this angle from the normal, radians, averaged over azimuth.
    Lamp(f32),
}

/// What to bake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeOptions {
    /// Texels across the texture.
    pub width: usize,
    /// Texels down.
    pub height: usize,
    /// Repeats the texture covers, across and down.
    pub repeats: [u32; 2],
    /// The light the base colour is the albedo under.
    pub light: BakeLight,
    /// Points a texel's normal is averaged over, each way.
    pub normal_samples: usize,
}

impl BakeOptions {
    /// Texels across and down for an area of `w_mm × h_mm` baked `long` texels along its longer
    /// side, the other side in proportion (at least one).
    pub fn texture_size(w_mm: f32, h_mm: f32, long: usize) -> (usize, usize) {
        let short = |a: f32, b: f32| ((long as f32 * a / b).round() as usize).max(1);
        if w_mm >= h_mm {
            (long, short(h_mm, w_mm))
        } else {
            (short(w_mm, h_mm), long)
        }
    }
}

/// What a cell (a level-0 texel) bakes to.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellLook {
    /// Albedo under the light set-up, linear RGB.
    pub base_color: Rgb,
    /// `α` of the lobe's GGX fit along the warp.
    pub alpha_warp: f32,
    /// `α` of the lobe's GGX fit along the weft.
    pub alpha_weft: f32,
    /// The stray fibres' reflection, linear RGB.
    pub sheen: Rgb,
    /// `1 − f_gap`.
    pub alpha: f32,
    /// Light through the threads, a share of their cover.
    pub transmission: f32,
    /// The fit's relative RMS error (worse of the two planes).
    pub fit_error: f32,
}

/// One texel of every map of one face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BakedTexel {
    /// Linear RGB.
    pub base_color: [f32; 3],
    /// Unit tangent-space normal, `x` along `u`, `y` along `v`.
    pub normal: [f32; 3],
    /// glTF roughness (`√α`).
    pub roughness: f32,
    /// KHR_materials_anisotropy's strength, and its direction in tangent space (unit).
    pub anisotropy: f32,
    /// The direction of the wider lobe, `[u, v]`.
    pub anisotropy_direction: [f32; 2],
    /// Sheen colour, linear RGB.
    pub sheen: [f32; 3],
    /// Coverage, `1 − f_gap`.
    pub alpha: f32,
    /// Light through the threads.
    pub transmission: f32,
}

/// How well the lobes fit, over the cells baked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitReport {
    /// Mean relative RMS error of the GGX slices, weighted by the cells' area.
    pub mean: f32,
    /// The worst cell's.
    pub worst: f32,
}

/// A material ready to bake: each distinct cell of each face looked at once.
pub struct Baker<'a> {
    material: &'a ClothMaterial,
    options: BakeOptions,
    /// Per face: each cell's index into `looks`.
    cell_look: [Vec<u32>; 2],
    looks: [Vec<CellLook>; 2],
    ends: usize,
    fit: FitReport,
}

/// The bit pattern of a texel, to find cells that are alike.
fn texel_key(t: &Texel) -> Vec<u32> {
    let mut k = vec![
        t.warp.to_bits(),
        t.weft.to_bits(),
        t.gap.to_bits(),
        t.warp_cross.to_bits(),
        t.weft_cross.to_bits(),
    ];
    for c in t
        .warp_color
        .iter()
        .chain(&t.weft_color)
        .chain(&t.cross_color)
        .chain(&t.hider_color)
    {
        k.push(c.to_bits());
    }
    for row in &t.classes {
        k.extend(row.iter().map(|v| v.to_bits()));
    }
    k
}

fn face(side: Side) -> usize {
    usize::from(side == Side::Back)
}

/// `GGX D(h; α) / (4 cos θi cos θo)`, the slice shape the lobe is fitted to.
fn ggx_slice(alpha: f32, wi: Vec3, wo: Vec3) -> f32 {
    let h = (wi + wo).normalize_or(Vec3::Z);
    let c2 = h.z * h.z;
    let a2 = alpha * alpha;
    let d = a2 / (PI * ((a2 - 1.0) * c2 + 1.0).powi(2));
    d / (4.0 * wi.z * wo.z).max(1e-4)
}

/// The `α` of the GGX slice that best fits `f`'s reflection of light at 45° in the plane at
/// azimuth `phi`, and the fit's relative RMS error.
fn fit_plane(f: &dyn Fn(Vec3, Vec3) -> f32, phi: f32) -> (f32, f32) {
    let (s45, c45) = (
        std::f32::consts::FRAC_1_SQRT_2,
        std::f32::consts::FRAC_1_SQRT_2,
    );
    let wi = Vec3::new(s45 * phi.cos(), s45 * phi.sin(), c45);
    let wos: Vec<Vec3> = (0..69)
        .map(|k| {
            let t = (-85.0 + 2.5 * k as f32).to_radians();
            Vec3::new(-t.sin() * phi.cos(), -t.sin() * phi.sin(), t.cos())
        })
        .collect();
    let g: Vec<f32> = wos.iter().map(|&wo| f(wo, wi)).collect();
    let n = g.len() as f32;
    let (mut best, mut best_err, mut best_energy) = (1.0f32, f32::INFINITY, 1.0f32);
    for k in 0..48 {
        let alpha = 0.02 * 50f32.powf(k as f32 / 47.0);
        let m: Vec<f32> = wos.iter().map(|&wo| ggx_slice(alpha, wi, wo)).collect();
        // Least squares for `g ≈ s m + c`: the lobe's scale and the body's floor.
        let (sm, sg) = (m.iter().sum::<f32>(), g.iter().sum::<f32>());
        let smm: f32 = m.iter().map(|v| v * v).sum();
        let smg: f32 = m.iter().zip(&g).map(|(a, b)| a * b).sum();
        let det = n * smm - sm * sm;
        let (s, c) = if det.abs() > 1e-12 {
            let s = (n * smg - sm * sg) / det;
            (s.max(0.0), (sg - s.max(0.0) * sm) / n)
        } else {
            (0.0, sg / n)
        };
        let err: f32 = m.iter().zip(&g).map(|(a, b)| (b - s * a - c).powi(2)).sum();
        let energy: f32 = g.iter().map(|b| (b - c).powi(2)).sum();
        if err < best_err {
            (best, best_err, best_energy) = (alpha, err, energy);
        }
    }
    if best_energy <= 1e-12 {
        return (1.0, 0.0);
    }
    (best, (best_err / best_energy).sqrt())
}

impl<'a> Baker<'a> {
    /// Look at every distinct cell of both faces of `material`.
    pub fn new(material: &'a ClothMaterial, options: BakeOptions) -> Baker<'a> {
        let l0 = &material.maps().levels()[0];
        let (ends, picks) = (l0.width, l0.height);
        let mut cell_look = [
            Vec::with_capacity(ends * picks),
            Vec::with_capacity(ends * picks),
        ];
        let mut looks = [Vec::new(), Vec::new()];
        let (mut err_sum, mut worst) = (0.0f64, 0.0f32);
        for side in [Side::Front, Side::Back] {
            let s = face(side);
            let mut seen: HashMap<Vec<u32>, u32> = HashMap::new();
            for r in 0..picks {
                for c in 0..ends {
                    let t = l0.texel(side, c, r);
                    let id = *seen.entry(texel_key(&t)).or_insert_with(|| {
                        looks[s].push(Self::look(material, side, &t, options.light));
                        (looks[s].len() - 1) as u32
                    });
                    cell_look[s].push(id);
                    let e = looks[s][id as usize].fit_error;
                    err_sum += f64::from(e * l0.col_width[c] * l0.row_height[r]);
                    worst = worst.max(e);
                }
            }
        }
        let area = 2.0 * f64::from(material.maps().width_mm() * material.maps().height_mm());
        Baker {
            material,
            options,
            cell_look,
            looks,
            ends,
            fit: FitReport {
                mean: (err_sum / area.max(1e-12)) as f32,
                worst,
            },
        }
    }

    /// What one cell's texel bakes to.
    pub fn look(material: &ClothMaterial, side: Side, t: &Texel, light: BakeLight) -> CellLook {
        let d = material.distant_from_texel(side, t);
        let n = Vec3::Z;
        let base_color = match light {
            BakeLight::Sky => {
                let mut sum = Rgb::ZERO;
                for i in 0..12 {
                    for j in 0..12 {
                        let u = [(i as f32 + 0.5) / 12.0, (j as f32 + 0.5) / 12.0];
                        sum += PI * d.eval(n, sample_cosine(u));
                    }
                }
                sum / 144.0
            }
            BakeLight::Lamp(theta) => {
                let mut sum = Rgb::ZERO;
                for k in 0..8 {
                    let phi = 2.0 * PI * (k as f32 + 0.5) / 8.0;
                    let wi = Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    );
                    sum += PI * d.eval(n, wi);
                }
                sum / 8.0
            }
        };
        let lum = |wo: Vec3, wi: Vec3| luminance(d.eval(wo, wi));
        let (alpha_warp, e_warp) = fit_plane(&lum, 0.0);
        let (alpha_weft, e_weft) = fit_plane(&lum, std::f32::consts::FRAC_PI_2);
        let mut through = Rgb::ZERO;
        for i in 0..8 {
            for j in 0..8 {
                let u = [(i as f32 + 0.5) / 8.0, (j as f32 + 0.5) / 8.0];
                let w = sample_cosine(u);
                through += PI * d.eval(n, Vec3::new(w.x, w.y, -w.z));
            }
        }
        let cover = (t.warp + t.weft).max(1e-6);
        CellLook {
            base_color,
            alpha_warp,
            alpha_weft,
            sheen: d.fibre_cover * d.fibre_albedo,
            alpha: (1.0 - t.gap).clamp(0.0, 1.0),
            transmission: (luminance(through) / 64.0 / cover).clamp(0.0, 1.0),
            fit_error: e_warp.max(e_weft),
        }
    }

    /// The lobe fit's error over the cells.
    pub fn fit(&self) -> FitReport {
        self.fit
    }

    /// The millimetres the texture spans, across and down.
    pub fn size_mm(&self) -> [f32; 2] {
        let m = self.material.maps();
        [
            m.width_mm() * self.options.repeats[0] as f32,
            m.height_mm() * self.options.repeats[1] as f32,
        ]
    }

    /// Row `y` (from the top, `v = 0`) of face `side`: `width` texels.
    pub fn row(&self, side: Side, y: usize) -> Vec<BakedTexel> {
        let o = &self.options;
        let [w_mm, h_mm] = self.size_mm();
        let (dx, dy) = (w_mm / o.width as f32, h_mm / o.height as f32);
        let s = face(side);
        let (y0, y1) = (y as f32 * dy, (y + 1) as f32 * dy);
        let mut scratch = [Vec::new(), Vec::new()];
        let mut cells = Vec::new();
        let k = o.normal_samples.max(1);
        // The back's local `y` runs along fabric −x (see the local frame's contract).
        let u_sign = if side == Side::Front { 1.0 } else { -1.0 };
        (0..o.width)
            .map(|x| {
                let (x0, x1) = (x as f32 * dx, (x + 1) as f32 * dx);
                self.material
                    .maps()
                    .cells_over([x0, y0], [x1, y1], &mut scratch, &mut cells);
                let area = dx * dy;
                let mut base = Rgb::ZERO;
                let mut sheen = Rgb::ZERO;
                let (mut aw, mut af, mut alpha, mut trans) = (0.0, 0.0, 0.0, 0.0);
                for &(c, r, a) in &cells {
                    let look = &self.looks[s][self.cell_look[s][r * self.ends + c] as usize];
                    let w = a / area;
                    base += w * look.base_color;
                    sheen += w * look.sheen;
                    aw += w * look.alpha_warp;
                    af += w * look.alpha_weft;
                    alpha += w * look.alpha;
                    trans += w * look.transmission;
                }
                let (amin, amax) = (aw.min(af), aw.max(af));
                let strength = ((amax - amin) / (1.0 - amin).max(1e-6))
                    .clamp(0.0, 1.0)
                    .sqrt();
                // The warp runs along `v`, the weft along `u`.
                let direction = if aw >= af { [0.0, 1.0] } else { [1.0, 0.0] };
                let mut nsum = Vec3::ZERO;
                for i in 0..k {
                    for j in 0..k {
                        let px = x0 + (i as f32 + 0.5) / k as f32 * dx;
                        let py = y0 + (j as f32 + 0.5) / k as f32 * dy;
                        let nl = self.material.thread_normal(side, px, py);
                        nsum += Vec3::new(u_sign * nl.y, nl.x, nl.z);
                    }
                }
                let normal = nsum.normalize_or(Vec3::Z);
                BakedTexel {
                    base_color: base.to_array(),
                    normal: normal.to_array(),
                    roughness: amin.sqrt(),
                    anisotropy: strength,
                    anisotropy_direction: direction,
                    sheen: sheen.to_array(),
                    alpha,
                    transmission: trans,
                }
            })
            .collect()
    }

    /// The options baked with.
    pub fn options(&self) -> &BakeOptions {
        &self.options
    }
}

/// One texture map of a baked face, as image files take it: its file stem, channels, whether
/// it is a colour (its values then sRGB-encoded), and its values in `[0, 1]`, row by row.
#[derive(Clone, Debug)]
pub struct TextureMap {
    /// The file stem: `basecolor`, `normal`, `roughness`, ….
    pub name: &'static str,
    /// 1, 3 or 4.
    pub channels: usize,
    /// Whether the values are sRGB-encoded colours.
    pub srgb: bool,
    /// The values, `channels` a texel.
    pub values: Vec<f32>,
    /// The linear values for EXR (RGB), where the map has a meaning as a float image.
    pub linear: Option<Vec<[f32; 3]>>,
}

/// Every map of one baked face (`texels`, row by row), with the transmission map when
/// `transmission`: what `drawloom bake` writes as PNG and EXR, and the web viewer as PNG.
/// Normal and anisotropy maps take tangent space's `y` towards the image's top (`−v`).
pub fn texture_maps(texels: &[BakedTexel], transmission: bool) -> Vec<TextureMap> {
    let encode = |v: f32| {
        // sRGB at full precision (the 8-bit table would cap a 16-bit PNG at 8 bits).
        let v = v.clamp(0.0, 1.0);
        if v <= 0.003_130_8 {
            12.92 * v
        } else {
            1.055 * v.powf(1.0 / 2.4) - 0.055
        }
    };
    let mut maps = vec![
        TextureMap {
            name: "basecolor",
            channels: 4,
            srgb: true,
            values: texels
                .iter()
                .flat_map(|t| {
                    [
                        encode(t.base_color[0]),
                        encode(t.base_color[1]),
                        encode(t.base_color[2]),
                        t.alpha,
                    ]
                })
                .collect(),
            linear: Some(texels.iter().map(|t| t.base_color).collect()),
        },
        TextureMap {
            name: "normal",
            channels: 3,
            srgb: false,
            // Green towards the image's top, which is `−v`.
            values: texels
                .iter()
                .flat_map(|t| {
                    [
                        0.5 + 0.5 * t.normal[0],
                        0.5 - 0.5 * t.normal[1],
                        0.5 + 0.5 * t.normal[2],
                    ]
                })
                .collect(),
            linear: Some(
                texels
                    .iter()
                    .map(|t| [t.normal[0], -t.normal[1], t.normal[2]])
                    .collect(),
            ),
        },
        TextureMap {
            name: "roughness",
            channels: 1,
            srgb: false,
            values: texels.iter().map(|t| t.roughness).collect(),
            linear: Some(texels.iter().map(|t| [t.roughness; 3]).collect()),
        },
        TextureMap {
            name: "metallic-roughness",
            channels: 3,
            srgb: false,
            values: texels
                .iter()
                .flat_map(|t| [0.0, t.roughness, 0.0])
                .collect(),
            linear: None,
        },
        TextureMap {
            name: "anisotropy",
            channels: 3,
            srgb: false,
            values: texels
                .iter()
                .flat_map(|t| {
                    let [du, dv] = t.anisotropy_direction;
                    // Tangent space's y is `−v` (see the normal map).
                    [0.5 + 0.5 * du, 0.5 - 0.5 * dv, t.anisotropy]
                })
                .collect(),
            linear: None,
        },
        TextureMap {
            name: "anisotropy-strength",
            channels: 1,
            srgb: false,
            values: texels.iter().map(|t| t.anisotropy).collect(),
            linear: None,
        },
        TextureMap {
            name: "anisotropy-rotation",
            channels: 1,
            srgb: false,
            // A share of a full turn from `u`: 0 along the weft, a quarter along the warp.
            values: texels
                .iter()
                .map(|t| {
                    if t.anisotropy_direction[1].abs() > 0.5 {
                        0.25
                    } else {
                        0.0
                    }
                })
                .collect(),
            linear: None,
        },
        TextureMap {
            name: "sheen",
            channels: 3,
            srgb: true,
            values: texels.iter().flat_map(|t| t.sheen.map(encode)).collect(),
            linear: Some(texels.iter().map(|t| t.sheen).collect()),
        },
        TextureMap {
            name: "alpha",
            channels: 1,
            srgb: false,
            values: texels.iter().map(|t| t.alpha).collect(),
            linear: None,
        },
    ];
    if transmission {
        maps.push(TextureMap {
            name: "transmission",
            channels: 1,
            srgb: false,
            values: texels.iter().map(|t| t.transmission).collect(),
            linear: None,
        });
    }
    maps
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ClothParams;
    use drawloom_weave::Weave;
    use drawloom_wif::Rgb8;

    fn twill(warp: [u8; 3], weft: [u8; 3], cover: f64) -> ClothMaterial {
        let rows: Vec<Vec<bool>> = ["##..", ".##.", "..##", "#..#"]
            .iter()
            .map(|r| r.chars().map(|c| c == '#').collect())
            .collect();
        let weave = Weave::from_drawdown(&rows, Rgb8(warp), Rgb8(weft), 0.5, cover);
        ClothMaterial::new(&weave, ClothParams::default()).unwrap()
    }

    fn options(width: usize, repeats: u32) -> BakeOptions {
        BakeOptions {
            width,
            height: width,
            repeats: [repeats, repeats],
            light: BakeLight::Sky,
            normal_samples: 2,
        }
    }

    fn all(baker: &Baker, side: Side) -> Vec<BakedTexel> {
        (0..baker.options().height)
            .flat_map(|y| baker.row(side, y))
            .collect()
    }

    /// The mean of the baked base colour is the distant model's albedo under the same light,
    /// over the whole repeat (its coarsest texel), within 2 %, front and back, and with gaps.
    #[test]
    fn the_base_colour_averages_to_the_distant_albedo() {
        for m in [
            twill([200, 30, 40], [30, 60, 200], 1.0),
            twill([240, 240, 230], [20, 20, 20], 0.7),
        ] {
            let baker = Baker::new(&m, options(32, 1));
            for side in [Side::Front, Side::Back] {
                let texels = all(&baker, side);
                let mean = texels
                    .iter()
                    .fold(Rgb::ZERO, |a, t| a + Rgb::from(t.base_color))
                    / texels.len() as f32;
                let top = m.maps().levels().last().unwrap().texel(side, 0, 0);
                let far = Baker::look(&m, side, &top, BakeLight::Sky).base_color;
                for c in 0..3 {
                    let rel = (mean[c] / far[c] - 1.0).abs();
                    eprintln!(
                        "{side:?} channel {c}: the mean is off the far albedo by {:.3} %",
                        100.0 * rel
                    );
                    assert!(
                        rel < 0.02,
                        "{side:?} channel {c}: baked {} far {}",
                        mean[c],
                        far[c]
                    );
                }
            }
        }
    }

    /// A texture of two repeats is the texture of one, tiled: it has no seam.
    #[test]
    fn two_repeats_are_one_tiled() {
        let m = twill([200, 30, 40], [30, 60, 200], 0.8);
        let one = Baker::new(&m, options(16, 1));
        let two = Baker::new(&m, options(32, 2));
        let (a, b) = (all(&one, Side::Front), all(&two, Side::Front));
        for y in 0..32 {
            for x in 0..32 {
                let (p, q) = (&b[y * 32 + x], &a[(y % 16) * 16 + x % 16]);
                for c in 0..3 {
                    let (pb, qb) = (p.base_color[c], q.base_color[c]);
                    assert!((pb - qb).abs() < 1e-4, "base {x} {y}: {pb} {qb}");
                    let (pn, qn) = (p.normal[c], q.normal[c]);
                    assert!((pn - qn).abs() < 1e-3, "normal {x} {y}: {pn} {qn}");
                }
                assert!((p.alpha - q.alpha).abs() < 1e-5);
            }
        }
    }

    /// The normal map carries the yarn's relief: normals lean across each thread (both ways
    /// within a thread's width), and the gaps' alpha is below one.
    #[test]
    fn the_normals_show_the_relief_and_the_gaps_show_in_alpha() {
        let m = twill([220, 220, 220], [220, 220, 220], 0.7);
        let baker = Baker::new(&m, options(64, 1));
        let texels = all(&baker, Side::Front);
        let tilt: Vec<f32> = texels
            .iter()
            .map(|t| t.normal[0].hypot(t.normal[1]))
            .collect();
        let leaning = tilt.iter().filter(|&&t| t > 0.2).count();
        assert!(
            leaning > texels.len() / 5,
            "{leaning} of {} lean",
            texels.len()
        );
        let lean_u: Vec<f32> = texels.iter().map(|t| t.normal[0]).collect();
        assert!(lean_u.iter().any(|&v| v > 0.2) && lean_u.iter().any(|&v| v < -0.2));
        let open = texels.iter().filter(|t| t.alpha < 0.99).count();
        assert!(open > 0);
    }

    /// A GGX lobe fits itself: the slice of a GGX BRDF of `α` gives back `α` and no error.
    #[test]
    fn the_fit_finds_a_ggx_lobe_again() {
        for alpha in [0.05f32, 0.2, 0.6] {
            let f = |wo: Vec3, wi: Vec3| 0.02 + ggx_slice(alpha, wi, wo);
            let (fit, err) = fit_plane(&f, 0.3);
            assert!((fit / alpha - 1.0).abs() < 0.1, "{alpha}: {fit}");
            assert!(err < 0.05, "{alpha}: {err}");
        }
    }
}
