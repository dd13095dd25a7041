//! `drawloom gallery`: the paper's claims (its §1.1 and §7), each rendered from its own scene
//! in `scenes/` and measured.
//!
//! Every capability renders its scene (and the variants its measure needs: the camera turned,
//! the light turned, level of detail off, the cloth replaced by a uniformly transparent
//! surface), measures the images against what the draft predicts, and reports figures and
//! checks. Predictions come from the drawdown and the thread geometry of the draft
//! ([`drawloom_weave::Weave`]), not from the weave maps the renderer reads, so a test of the
//! image is a test of the whole chain.
//!
//! `--quick` renders small images with few samples, for the tests (`tests/gallery.rs`) that
//! hold each check in CI; the full run writes the images and `docs/gallery.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use drawloom_cloth::{ClothMaterial, Diffuse, Rgb, Side, luminance};
use drawloom_render::{
    Camera, FabricPoint, Film, LoadedScene, Material, PathTracer, Scene, Settings,
};
use drawloom_weave::Weave;
use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use crate::output;
use crate::output::ImageFile;
use crate::thresholds::*;

/// The capabilities, in the order of the paper's list.
pub const NAMES: [&str; 7] = [
    "lod",
    "front-back",
    "colours",
    "self-design",
    "shot",
    "gaps",
    "garment",
];

/// How to run the gallery.
pub struct Options {
    /// The folder that holds the scenes.
    pub scenes: PathBuf,
    /// Where the images go.
    pub images: PathBuf,
    /// Small images and few samples (for tests).
    pub quick: bool,
}

/// One measured quantity.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Figure {
    /// A stable key (for tests and scripts).
    pub key: String,
    /// The value.
    pub value: f64,
    /// What it is, in words.
    pub what: String,
}

/// One claim held against its threshold.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Check {
    /// The claim and its threshold.
    pub what: String,
    /// Whether it holds.
    pub pass: bool,
}

/// What one capability showed.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Its name, as `--only` takes it.
    pub name: String,
    /// Its title.
    pub title: String,
    /// The figures.
    pub figures: Vec<Figure>,
    /// The checks.
    pub checks: Vec<Check>,
    /// Images written: file name (in the images folder) and caption.
    pub images: Vec<(String, String)>,
    /// Seconds it took.
    pub seconds: f64,
}

impl Report {
    fn new(name: &str, title: &str) -> Report {
        Report {
            name: name.into(),
            title: title.into(),
            figures: Vec::new(),
            checks: Vec::new(),
            images: Vec::new(),
            seconds: 0.0,
        }
    }

    fn figure(&mut self, key: &str, value: f64, what: impl Into<String>) -> f64 {
        self.figures.push(Figure {
            key: key.into(),
            value,
            what: what.into(),
        });
        value
    }

    fn check(&mut self, what: impl Into<String>, pass: bool) {
        self.checks.push(Check {
            what: what.into(),
            pass,
        });
    }

    /// Whether every check holds.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

/// Run one capability by name.
pub fn run(name: &str, opts: &Options) -> Result<Report> {
    let start = std::time::Instant::now();
    let g = Gallery { opts };
    let mut report = match name {
        "lod" => g.lod(),
        "front-back" => g.front_back(),
        "colours" => g.colours(),
        "self-design" => g.self_design(),
        "shot" => g.shot(),
        "gaps" => g.gaps(),
        "garment" => g.garment(),
        other => bail!("no capability `{other}`; there are: {}", NAMES.join(", ")),
    }
    .with_context(|| format!("gallery `{name}`"))?;
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

struct Gallery<'a> {
    opts: &'a Options,
}

/// A scene and the camera that sees it. Cloning one shares the scene: moving the camera
/// copies neither meshes nor BVH.
#[derive(Clone)]
struct View {
    scene: Arc<Scene>,
    camera: Camera,
}

impl std::ops::Deref for View {
    type Target = Scene;

    fn deref(&self) -> &Scene {
        &self.scene
    }
}

impl View {
    fn render(&self, settings: &Settings) -> Film {
        PathTracer::new(&self.scene, self.camera, *settings).render()
    }

    /// The render, and the same denoised (guided by its AOVs and its samples' variance).
    fn render_and_denoise(&self, settings: &Settings) -> (Film, Film) {
        let tracer = PathTracer::new(&self.scene, self.camera, *settings);
        let mut acc = drawloom_render::Accumulator::new(settings.width, settings.height);
        tracer.add_samples(&mut acc, settings.spp.max(1) as u32, &|| {});
        let film = acc.film();
        let denoised = drawloom_render::denoise(&film, &acc.aovs(), &acc.error_variance());
        (film, denoised)
    }

    /// The same camera on a changed copy of the scene.
    fn with_scene(&self, change: impl FnOnce(&mut Scene)) -> View {
        let mut scene = (*self.scene).clone();
        change(&mut scene);
        View {
            scene: Arc::new(scene),
            camera: self.camera,
        }
    }
}

/// A scene and the settings to render it at.
struct Shot {
    scene: View,
    settings: Settings,
}

impl Gallery<'_> {
    /// Load `scenes/NAME.toml` at the full size, or at `quick` size and spp.
    fn load(&self, name: &str, quick: (usize, usize, usize)) -> Result<Shot> {
        let path = self.opts.scenes.join(format!("{name}.toml"));
        let LoadedScene {
            scene,
            camera,
            mut settings,
            ..
        } = drawloom_render::load_scene(&path)?;
        if self.opts.quick {
            settings.width = quick.0;
            settings.height = quick.1;
            settings.spp = quick.2;
        }
        let camera = camera.with_aspect(settings.width as f32 / settings.height as f32);
        Ok(Shot {
            scene: View {
                scene: Arc::new(scene),
                camera,
            },
            settings,
        })
    }

    fn save(
        &self,
        report: &mut Report,
        film: &Film,
        file: &str,
        caption: &str,
        stops: f32,
    ) -> Result<()> {
        let linear: Vec<[f32; 3]> = film.pixels.iter().map(|p| p.to_array()).collect();
        let img = output::Image::from_radiance(
            film.width,
            film.height,
            &linear,
            2f32.powf(stops),
            drawloom_render::Tonemap::default(),
        );
        let path = self.opts.images.join(file);
        img.save_png(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        report.images.push((file.into(), caption.into()));
        Ok(())
    }

    /// Capability 1: level of detail without aliasing.
    fn lod(&self) -> Result<Report> {
        let mut r = Report::new("lod", "Level of detail without aliasing");
        let shot = self.load("lod", (128, 96, 1))?;
        let s = shot.settings;
        let on = shot.scene.render(&Settings { spp: 1, ..s });
        let off = shot.scene.render(&Settings {
            spp: 1,
            lod: false,
            ..s
        });
        let reference = shot.scene.render(&Settings {
            spp: 1024,
            lod: false,
            seed: s.seed + 1,
            ..s
        });
        let fp = fabric(&shot.scene, &s);
        let cells = cells_per_pixel(&fp, s.width, s.height, cloth(&shot.scene, &fp)?);
        r.figure(
            "cells_per_pixel",
            cells as f64,
            "cells one pixel spans, mid-image",
        );
        let e_on = r.figure(
            "rmse_lod",
            rmse(&on, &reference),
            "RMSE at 1 spp with LOD, against 1024 spp point-sampled",
        );
        let e_off = r.figure(
            "rmse_point",
            rmse(&off, &reference),
            "RMSE at 1 spp with point-sampled threads (LOD off)",
        );
        let ratio = r.figure("rmse_ratio", e_on / e_off, "RMSE with LOD / without");
        r.check(
            format!("RMSE with LOD ≤ {LOD_RMSE_RATIO} of point sampling (ratio {ratio:.3})"),
            ratio <= LOD_RMSE_RATIO,
        );
        self.save(&mut r, &on, "lod-on.png", "1 spp, level of detail on", 0.0)?;
        self.save(
            &mut r,
            &off,
            "lod-off.png",
            "1 spp, point-sampled threads",
            0.0,
        )?;
        self.save(
            &mut r,
            &reference,
            "lod-reference.png",
            "1024 spp, point-sampled threads (the reference)",
            0.0,
        )?;

        // The dolly: the camera moves along its axis so that a pixel spans from 0.15 to 16
        // cells; the mean brightness must not jump where the models blend.
        // Along the line from the camera to where its central ray meets the cloth.
        let cam = shot.scene.camera;
        let target = aim(&shot.scene).context("the lod scene's central ray meets no cloth")?;
        let axis = cam.position - target;
        let frames = 8;
        let mut means = Vec::new();
        let mut strip = Vec::new();
        for k in 0..frames {
            let want = 0.15 * (16.0f32 / 0.15).powf(k as f32 / (frames - 1) as f32);
            let mut scene = shot.scene.clone();
            scene.camera.position = target + axis * (want / cells);
            let f = scene.render(&Settings { spp: 16, ..s });
            let m = mean_luminance(&f, None);
            means.push(m);
            r.figure(
                &format!("dolly_{k}"),
                m,
                format!("mean luminance, a pixel spanning {want:.2} cells"),
            );
            strip.push(f);
        }
        let worst = means
            .windows(2)
            .map(|w| ((w[1] - w[0]) / w[0].max(1e-9)).abs())
            .fold(0.0, f64::max);
        r.figure(
            "dolly_max_step",
            worst,
            "largest change of mean brightness between neighbouring frames",
        );
        r.check(
            format!(
                "no jump at the blend: neighbouring frames within 3 % ({:.1} %)",
                worst * 100.0
            ),
            worst <= DOLLY_STEP,
        );
        self.save(
            &mut r,
            &side_by_side(&strip, 4),
            "lod-dolly.png",
            "the dolly, 0.15 to 16 cells per pixel (left to right, top to bottom)",
            0.0,
        )?;
        self.lod_bias(&mut r, &shot)?;
        Ok(r)
    }

    /// The level of detail keeps the mean: at views of 30° and 65° and from 0.25 to 16 cells a
    /// pixel, the mean of 1-spp renders with LOD (16 of them, other seeds, so that the noise of
    /// one sample a pixel does not hide a bias) against a 256-spp point-sampled render (64 with
    /// `--quick`), in luminance and per channel, and how much that bias moves between
    /// neighbouring distances; and a white furnace (a uniform sky, no lights) near and far.
    fn lod_bias(&self, r: &mut Report, shot: &Shot) -> Result<()> {
        let s = shot.settings;
        let small = Settings {
            width: (s.width / 4).max(40),
            height: (s.height / 4).max(30),
            ..s
        };
        let reference_spp = if self.opts.quick { 64 } else { 256 };
        let mean = |f: &Film| {
            let sum: Rgb = f.pixels.iter().copied().sum();
            sum / f.pixels.len().max(1) as f32
        };
        let distances = [0.25f32, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0];
        let (mut worst_lum, mut worst_channel, mut worst_step) = (0f64, 0f64, 0f64);
        let at = |scene: &View, theta: f32, want: f32| -> Result<View> {
            let mut scene = scene.clone();
            scene.camera = orbit(&scene, theta, 1.0);
            let fp = fabric(&scene, &small);
            let cells = cells_per_pixel(&fp, small.width, small.height, cloth(&scene, &fp)?);
            if !cells.is_finite() || cells <= 0.0 {
                bail!("the lod scene's centre is not on the cloth at {theta}°");
            }
            scene.camera = orbit(&scene, theta, want / cells);
            Ok(scene)
        };
        for theta in [30.0f32, 65.0] {
            let mut previous: Option<f64> = None;
            for &want in &distances {
                let scene = at(&shot.scene, theta, want)?;
                let seeds = 16;
                let a = (0..seeds)
                    .map(|k| {
                        mean(&scene.render(&Settings {
                            spp: 1,
                            seed: s.seed + 100 + k,
                            ..small
                        }))
                    })
                    .sum::<Rgb>()
                    / seeds as f32;
                let reference = scene.render(&Settings {
                    spp: reference_spp,
                    lod: false,
                    seed: s.seed + 7,
                    ..small
                });
                let b = mean(&reference);
                let bias = f64::from(luminance(a) / luminance(b).max(1e-9)) - 1.0;
                let channel = (0..3)
                    .map(|k| f64::from(a[k] / b[k].max(1e-9)) - 1.0)
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                r.figure(
                    &format!("lod_bias_{theta:.0}_{want}"),
                    bias,
                    format!(
                        "view {theta:.0}°, {want} cells a pixel: 1-spp LOD mean over the \
                         {reference_spp}-spp point-sampled mean, less 1"
                    ),
                );
                worst_lum = worst_lum.max(bias.abs());
                worst_channel = worst_channel.max(channel);
                if let Some(p) = previous {
                    worst_step = worst_step.max((bias - p).abs());
                }
                previous = Some(bias);
            }
        }
        r.figure(
            "lod_bias_worst",
            worst_lum,
            "largest |bias| of the LOD mean, both views, every distance",
        );
        r.figure(
            "lod_bias_worst_channel",
            worst_channel,
            "largest |bias| of one channel",
        );
        r.figure(
            "lod_step_worst",
            worst_step,
            "largest change of that bias between neighbouring distances",
        );
        r.check(
            format!(
                "the LOD mean within 2 % of the point-sampled one ({:.2} %)",
                worst_lum * 100.0
            ),
            worst_lum <= LOD_BIAS,
        );
        r.check(
            format!("each channel within 3 % ({:.2} %)", worst_channel * 100.0),
            worst_channel <= LOD_BIAS_CHANNEL,
        );
        r.check(
            format!(
                "no step over 1.5 % between neighbouring distances ({:.2} %)",
                worst_step * 100.0
            ),
            worst_step <= LOD_BIAS_STEP,
        );
        // A white furnace: a uniform sky and no lights, near and far, at 45°.
        let furnace = only_lights(&shot.scene, |_| false).with_scene(|s| s.environment = Rgb::ONE);
        let near = at(&furnace, 45.0, 0.25)?.render(&Settings { spp: 16, ..small });
        let far = at(&furnace, 45.0, 16.0)?.render(&Settings { spp: 16, ..small });
        let ratio = r.figure(
            "furnace_far_over_near",
            mean_luminance(&far, None) / mean_luminance(&near, None).max(1e-9),
            "under a uniform sky at 45°: mean at 16 cells a pixel over the mean at 0.25",
        );
        r.check(
            format!(
                "the furnace near and far within 2 % ({:.2} %)",
                (ratio - 1.0) * 100.0
            ),
            (ratio - 1.0).abs() <= FURNACE_NEAR_FAR,
        );
        Ok(())
    }

    /// Capability 2: front and back.
    fn front_back(&self) -> Result<Report> {
        let mut r = Report::new("front-back", "Front and back");
        let shot = self.load("front-back", (160, 120, 8))?;
        let (front, front_denoised) = shot.scene.render_and_denoise(&shot.settings);
        let back_scene = mirrored(&shot.scene);
        let back = back_scene.render(&shot.settings);
        let fp_front = fabric(&shot.scene, &shot.settings);
        let fp_back = fabric(&back_scene, &shot.settings);
        let c = cloth(&shot.scene, &fp_front)?;
        let weave = c.weave();
        let front_corr = r.figure(
            "front_vs_front",
            cell_correlation(&front, &fp_front, weave, Side::Front),
            "front render against the front pattern, by cell",
        );
        let back_corr = r.figure(
            "back_vs_back",
            cell_correlation(&back, &fp_back, weave, Side::Back),
            "back render against the back pattern (the complement), by cell",
        );
        r.figure(
            "back_vs_front",
            cell_correlation(&back, &fp_back, weave, Side::Front),
            "back render against the front pattern (negative: they are complements)",
        );
        r.check(
            format!("front correlates ≥ 0.9 with the front pattern ({front_corr:.3})"),
            front_corr >= PATTERN_CORRELATION,
        );
        r.check(
            format!("back correlates ≥ 0.9 with the back pattern ({back_corr:.3})"),
            back_corr >= PATTERN_CORRELATION,
        );
        let denoised_corr = r.figure(
            "front_denoised_vs_front",
            cell_correlation(&front_denoised, &fp_front, weave, Side::Front),
            "the front denoised (--denoise) against the front pattern, by cell",
        );
        r.check(
            format!(
                "denoising keeps the weave: the correlation moves by ≤ {DENOISE_PATTERN_MOVE} \
                 ({front_corr:.3} → {denoised_corr:.3})"
            ),
            (denoised_corr - front_corr).abs() <= DENOISE_PATTERN_MOVE,
        );
        self.save(&mut r, &front, "front-back-front.png", "the front", 0.0)?;
        self.save(
            &mut r,
            &front_denoised,
            "front-back-front-denoised.png",
            "the front, denoised",
            0.0,
        )?;
        self.save(
            &mut r,
            &back,
            "front-back-back.png",
            "the back (camera and light mirrored through the cloth)",
            0.0,
        )?;
        Ok(r)
    }

    /// Capability 3: many colours.
    fn colours(&self) -> Result<Report> {
        let mut r = Report::new("colours", "Many colours");
        let shot = self.load("colours", (200, 150, 8))?;
        let film = shot.scene.render(&shot.settings);
        let fp = fabric(&shot.scene, &shot.settings);
        let weave = cloth(&shot.scene, &fp)?.weave();
        // One thread of each colour, warp and weft alike.
        let mut palette: Vec<&drawloom_weave::Thread> = Vec::new();
        for t in weave.warp.iter().chain(&weave.weft) {
            if !palette.iter().any(|q| q.color == t.color) {
                palette.push(t);
            }
        }
        let sums = stripe_sums(&film, &fp, weave, &palette);
        // CIE 1931 xy chromaticity of linear sRGB (D65).
        let chroma = |c: Rgb| {
            let x = 0.4124 * c.x + 0.3576 * c.y + 0.1805 * c.z;
            let y = 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
            let z = 0.0193 * c.x + 0.1192 * c.y + 0.9505 * c.z;
            let s = (x + y + z).max(1e-9);
            Vec2::new(x / s, y / s)
        };
        let mut all = true;
        for (i, (sum, n)) in sums.iter().enumerate() {
            if *n == 0 {
                r.check(format!("colour {} is seen", i + 1), false);
                all = false;
                continue;
            }
            let seen = chroma(*sum / *n as f32);
            let dist: Vec<f32> = palette
                .iter()
                .map(|q| (chroma(Rgb::from(q.color)) - seen).length())
                .collect();
            // Sheen (highlights, stray fibres) pales every colour towards the white point;
            // a paler red is still red. So "nearest" is judged by the direction of the
            // chromaticity from the white point (its hue), the distance reported beside it.
            let white = Vec2::new(0.3127, 0.3290);
            let angle = |c: Vec2| {
                let d = c - white;
                d.y.atan2(d.x)
            };
            let turn = |q: &&drawloom_weave::Thread| {
                let a = (angle(chroma(Rgb::from(q.color))) - angle(seen)).abs();
                a.min(2.0 * PI - a).to_degrees()
            };
            let hue_off: Vec<f32> = palette.iter().map(turn).collect();
            r.figure(
                &format!("colour_{}_hue_off", i + 1),
                f64::from(hue_off[i]),
                format!(
                    "colour {}: its hue about the white point, off its own, degrees",
                    i + 1
                ),
            );
            let nearest_hue = (0..hue_off.len())
                .min_by(|&a, &b| hue_off[a].total_cmp(&hue_off[b]))
                .unwrap_or(i);
            all &= nearest_hue == i && hue_off[i] < HUE_OFF_DEG as f32;
            let nearest = (0..dist.len())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
                .unwrap_or(i);
            let other = (0..dist.len())
                .filter(|&k| k != i)
                .map(|k| dist[k])
                .fold(f32::INFINITY, f32::min);
            r.figure(
                &format!("colour_{}_nearest_xy", i + 1),
                (nearest + 1) as f64,
                format!(
                    "colour {}: the palette colour nearest in plain xy distance",
                    i + 1
                ),
            );
            r.figure(
                &format!("colour_{}_own", i + 1),
                f64::from(dist[i]),
                format!(
                    "colour {} ({}): xy chromaticity distance to its own colour",
                    i + 1,
                    palette[i].rgb8.hex()
                ),
            );
            r.figure(
                &format!("colour_{}_other", i + 1),
                f64::from(other),
                format!("colour {}: distance to the nearest other colour", i + 1),
            );
        }
        r.check(
            format!(
                "each of the {} colours is nearer its own chromaticity than any other (by hue \
                 about the white point), and within {HUE_OFF_DEG}° of it",
                palette.len()
            ),
            all && palette.len() == 8,
        );
        self.save(&mut r, &film, "colours.png", "eight colours", 0.0)?;
        self.colours_under_sky(&mut r, &shot, &fp, &palette)?;
        Ok(r)
    }

    /// The eight colours under a uniform white sky (no lights): how much of the chroma its
    /// threads predict each stripe keeps (at least [`CHROMA_KEPT`]) (CIELAB `C*`, the thread's colour scaled to the
    /// stripe's luminance, so that darkening is not counted as paling), and whether each is
    /// nearest its own thread by `a*b*` alone.
    fn colours_under_sky(
        &self,
        r: &mut Report,
        shot: &Shot,
        fp: &[Option<FabricPoint>],
        palette: &[&drawloom_weave::Thread],
    ) -> Result<()> {
        let sky = only_lights(&shot.scene, |_| false).with_scene(|s| s.environment = Rgb::ONE);
        let film = sky.render(&shot.settings);
        // The same camera and cloth as the lit render: the same fabric points.
        let weave = cloth(&sky, fp)?.weave();
        let sums = stripe_sums(&film, fp, weave, palette);
        let (mut worst, mut all_nearest) = (f64::INFINITY, true);
        for (i, (sum, n)) in sums.iter().enumerate() {
            if *n == 0 {
                r.check(format!("colour {} is seen under the sky", i + 1), false);
                all_nearest = false;
                continue;
            }
            let seen = *sum / *n as f32;
            let y = luminance(seen).max(1e-6);
            // A thread's colour at the stripe's luminance.
            let at_y = |c: Rgb| c * (y / luminance(c).max(1e-6));
            let lab_seen = lab(seen);
            let ab = |l: [f64; 3]| Vec2::new(l[1] as f32, l[2] as f32);
            let own = lab(at_y(Rgb::from(palette[i].color)));
            let kept = f64::from(ab(lab_seen).length()) / f64::from(ab(own).length()).max(1e-9);
            r.figure(
                &format!("colour_{}_chroma_kept", i + 1),
                kept,
                format!(
                    "colour {} under a uniform sky: C* kept of what its thread predicts",
                    i + 1
                ),
            );
            worst = worst.min(kept);
            let dist: Vec<f32> = palette
                .iter()
                .map(|q| (ab(lab(at_y(Rgb::from(q.color)))) - ab(lab_seen)).length())
                .collect();
            let nearest = (0..dist.len())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
                .unwrap_or(i);
            all_nearest &= nearest == i;
        }
        r.figure(
            "chroma_kept_worst",
            worst,
            "the least C* any stripe keeps of its thread's, under a uniform sky",
        );
        r.check(
            format!(
                "under a uniform sky every stripe keeps at least {CHROMA_KEPT} of its thread's \
                 chroma (worst {worst:.3})"
            ),
            worst >= CHROMA_KEPT,
        );
        r.check(
            "under a uniform sky each stripe is nearest its own thread by a*b* alone",
            all_nearest,
        );
        Ok(())
    }

    /// Capability 4: self-design.
    fn self_design(&self) -> Result<Report> {
        let mut r = Report::new("self-design", "Self-design");
        let shot = self.load("self-design", (160, 120, 8))?;
        let fp = fabric(&shot.scene, &shot.settings);
        let c = cloth(&shot.scene, &fp)?;
        let weave = c.weave();
        let along = shot.scene.render(&shot.settings);
        let turned = shot.scene.with_scene(|s| {
            for light in &mut s.lights {
                if let drawloom_render::Light::Directional { direction, .. } = light {
                    *direction = Vec3::new(-direction.y, direction.x, direction.z);
                }
            }
        });
        let across = turned.render(&shot.settings);
        let white = Rgb::from(c.maps().lookup(Side::Front, 0.0, 0.0, 1e9).color());
        let plain = everything_in(&shot.scene, Diffuse::opaque(white));
        let textured = plain.render(&shot.settings);
        let c_along = r.figure(
            "contrast_light_along_warp",
            block_contrast(&along, &fp, weave),
            "Michelson contrast, warp-faced against weft-faced blocks, light along the warp",
        );
        let c_across = r.figure(
            "contrast_light_across_warp",
            block_contrast(&across, &fp, weave),
            "the same with the light turned 90° about the normal",
        );
        let c_plain = r.figure(
            "contrast_plain_texture",
            block_contrast(&textured, &fp, weave),
            "the same for a plain texture of the draft in white",
        );
        r.check(
            format!("contrast ≥ 0.1 ({c_along:.3})"),
            c_along.abs() >= SELF_DESIGN_CONTRAST,
        );
        r.check(
            format!("its sign inverts with the light turned 90° ({c_along:.3} → {c_across:.3})"),
            c_along * c_across < 0.0,
        );
        r.check(
            format!("a plain white texture shows none (|{c_plain:.4}| < 0.01)"),
            c_plain.abs() < PLAIN_TEXTURE_CONTRAST,
        );
        self.self_design_afar(&mut r, &shot, &turned)?;
        // A raking light leaves white cloth dim: one stop up for the page.
        self.save(
            &mut r,
            &along,
            "self-design-along.png",
            "light along the warp",
            1.0,
        )?;
        self.save(
            &mut r,
            &across,
            "self-design-across.png",
            "light turned 90° about the normal",
            1.0,
        )?;
        self.save(
            &mut r,
            &textured,
            "self-design-texture.png",
            "a plain texture of the same draft: white",
            1.0,
        )?;
        Ok(r)
    }

    /// Self-design from afar and on a garment: a white 8-end damask with blocks 96 cells wide
    /// (so that a block spans a dozen pixels at 8 cells a pixel), in the scene's light and its
    /// yarn. From afar (8 cells a pixel, the distant model only) under both lights, against the
    /// close-up model point-sampled at 64 spp in the same view; and on the draped garment,
    /// against a plain white texture of it.
    fn self_design_afar(&self, r: &mut Report, shot: &Shot, turned: &View) -> Result<()> {
        let s = shot.settings;
        let (params, mm_per_uv) = shot
            .scene
            .materials
            .iter()
            .find_map(|m| match m {
                Material::Cloth { cloth, mm_per_uv } => Some((cloth.params().clone(), *mm_per_uv)),
                Material::Diffuse(_) => None,
            })
            .context("the self-design scene has no cloth")?;
        let step = [0usize, 3, 6, 1, 4, 7, 2, 5];
        let rows: Vec<Vec<bool>> = (0..8)
            .map(|j| {
                (0..192)
                    .map(|i| {
                        let tie = i % 8 == step[j];
                        if i < 96 { !tie } else { tie }
                    })
                    .collect()
            })
            .collect();
        let white = drawloom_wif::Rgb8([244, 242, 236]);
        let weave = Weave::from_drawdown(&rows, white, white, 0.4, 1.0);
        let damask = Material::Cloth {
            cloth: std::sync::Arc::new(ClothMaterial::new(&weave, params)?),
            mm_per_uv,
        };
        let dress = |scene: &View| {
            scene.with_scene(|out| {
                out.materials = vec![damask.clone()];
                for o in &mut out.objects {
                    o.material = 0;
                }
            })
        };
        let near = dress(&shot.scene);
        let fp = fabric(&near, &s);
        let cells = cells_per_pixel(&fp, s.width, s.height, cloth(&near, &fp)?);
        let cam = near.camera;
        let target = aim(&near).context("the self-design scene's central ray meets no cloth")?;
        let want = 8.0;
        let away = |scene: &View| {
            let mut far = dress(scene);
            far.camera.position = target + (cam.position - target) * (want / cells);
            far
        };
        let (far_along, far_across) = (away(&shot.scene), away(turned));
        let fp_far = fabric(&far_along, &s);
        r.figure(
            "afar_cells_per_pixel",
            f64::from(cells_per_pixel(
                &fp_far,
                s.width,
                s.height,
                cloth(&far_along, &fp_far)?,
            )),
            "the 96-cell damask: cells one pixel spans in the far view",
        );
        let reference = Settings {
            spp: 64,
            lod: false,
            ..s
        };
        let mut contrasts = Vec::new();
        for (name, scene) in [("along", &far_along), ("across", &far_across)] {
            let lod = block_contrast(&scene.render(&s), &fp_far, &weave);
            let point = block_contrast(&scene.render(&reference), &fp_far, &weave);
            r.figure(
                &format!("afar_contrast_{name}"),
                lod,
                format!("the 96-cell damask from afar, light {name} the warp: contrast with LOD"),
            );
            r.figure(
                &format!("afar_contrast_{name}_close_up"),
                point,
                "the same view point-sampled at 64 spp (the close-up model)",
            );
            contrasts.push((lod, point));
        }
        let (a, b) = (contrasts[0], contrasts[1]);
        r.check(
            format!(
                "from afar the contrast is ≥ {AFAR_CONTRAST} and inverts ({:.3} → {:.3})",
                a.0, b.0
            ),
            a.0.abs() >= AFAR_CONTRAST && a.0 * b.0 < 0.0,
        );
        r.check(
            format!(
                "from afar it keeps ≥ {AFAR_SHARE} of the close-up's ({:.2}, {:.2})",
                a.0 / a.1,
                b.0 / b.1
            ),
            a.0 / a.1 >= AFAR_SHARE && b.0 / b.1 >= AFAR_SHARE,
        );
        // On the draped garment, in the garment scene's light.
        let garment = self.load("garment", (180, 144, 16))?;
        let dressed = dress(&garment.scene);
        let gs = garment.settings;
        let fp_g = fabric(&dressed, &gs);
        let film = dressed.render(&gs);
        let plain = everything_in(&dressed, Diffuse::opaque(Rgb::from(weave.warp[0].color)));
        let shading = plain.render(&gs);
        // The folds shade both block kinds alike: divide them out with the plain render of
        // the same garment, so that what is left is what the weave does.
        let mut ratio = film.clone();
        for (p, q) in ratio.pixels.iter_mut().zip(&shading.pixels) {
            let l = luminance(*q);
            *p = if l > 1e-4 { *p / l } else { Rgb::ZERO };
        }
        let on_garment = block_contrast(&ratio, &fp_g, &weave);
        let control = block_contrast(&film, &fp_g, &weave);
        r.figure(
            "garment_contrast",
            on_garment,
            "the damask on the draped garment: contrast of its blocks, with the folds' shading \
             divided out (the render over a plain white render of the same garment)",
        );
        r.figure(
            "garment_contrast_raw",
            control,
            "the same contrast without dividing the shading out",
        );
        r.check(
            format!(
                "the blocks show on the garment (|{on_garment:.3}| ≥ {AFAR_CONTRAST}, \
                 shading divided out)"
            ),
            on_garment.abs() >= AFAR_CONTRAST,
        );
        self.save(
            r,
            &film,
            "self-design-garment.png",
            "the 96-cell damask on the draped garment",
            0.0,
        )?;
        Ok(())
    }

    /// Capability 5: shot cloth.
    fn shot(&self) -> Result<Report> {
        let mut r = Report::new("shot", "Shot cloth");
        let shot = self.load("shot", (96, 72, 8))?;
        let fp = fabric(&shot.scene, &shot.settings);
        let weave = cloth(&shot.scene, &fp)?.weave().clone();
        let weft_hue = hue(Rgb::from(weave.weft[0].color));
        let warp_hue = hue(Rgb::from(weave.warp[0].color));
        r.figure("warp_hue", warp_hue, "hue of the warp thread, degrees");
        r.figure("weft_hue", weft_hue, "hue of the weft thread, degrees");
        let reach = shot.scene.camera.position.length();
        let mut to_weft = Vec::new();
        let mut strip = Vec::new();
        for theta in [0.0f32, 30.0, 50.0, 65.0, 75.0, 82.0] {
            let mut scene = shot.scene.clone();
            scene.camera = orbit(&shot.scene, theta, reach);
            let film = scene.render(&shot.settings);
            let points = fabric(&scene, &shot.settings);
            let mean = mean_colour(&film, &points);
            let h = hue(mean);
            r.figure(
                &format!("hue_{theta:.0}"),
                h,
                format!("hue of the cloth's mean colour, view {theta:.0}° from the normal"),
            );
            to_weft.push(hue_distance(h, weft_hue));
            strip.push(film);
        }
        let first = to_weft[0];
        let last = to_weft[to_weft.len() - 1];
        let steady = to_weft.windows(2).all(|w| w[1] <= w[0] + 2.0);
        r.check(
            format!(
                "the hue moves towards the weft's from normal to grazing ({first:.1}° → {last:.1}° from it)"
            ),
            last < first - SHOT_HUE_SHIFT_DEG && steady,
        );
        self.save(
            &mut r,
            &side_by_side(&strip, 3),
            "shot.png",
            "the view from 0° to 82° from the normal (left to right, top to bottom)",
            0.0,
        )?;
        Ok(r)
    }

    /// Capability 6: gaps and transmission.
    fn gaps(&self) -> Result<Report> {
        let mut r = Report::new("gaps", "Gaps and transmission");
        let shot = self.load("gaps", (128, 96, 8))?;
        let s = shot.settings;
        let fp = fabric(&shot.scene, &s);
        let c = cloth(&shot.scene, &fp)?;
        let weave = c.weave().clone();
        let top = c.maps().lookup(Side::Front, 0.0, 0.0, 1e9);
        let backlit = only_lights(&shot.scene, |l| {
            matches!(l, drawloom_render::Light::Rect { .. })
        });
        let frontlit = only_lights(&shot.scene, |l| {
            !matches!(l, drawloom_render::Light::Rect { .. })
        });
        let panel = shot
            .scene
            .lights
            .iter()
            .find_map(|l| match l {
                drawloom_render::Light::Rect { radiance, .. } => Some(luminance(*radiance)),
                _ => None,
            })
            .context("the gaps scene needs its backlight (a rect light)")?;
        let opacity = 1.0 - top.gap;
        let colour = Rgb::from(top.color()) / opacity.max(1e-3);
        let uniform = everything_in(
            &backlit,
            Diffuse {
                reflectance: colour.min(Rgb::ONE),
                transmittance: Rgb::ZERO,
                opacity,
            },
        );
        r.figure("gap_fraction", f64::from(top.gap), "open area of the cloth");

        let through = backlit.render(&s);
        let through_uniform = uniform.render(&s);
        let gap_map: Vec<Option<f64>> = fp
            .iter()
            .map(|p| p.map(|p| f64::from(u8::from(thread_at(&weave, p.side, p.xy_mm).is_none()))))
            .collect();
        let corr = r.figure(
            "gap_correlation",
            pixel_correlation(&through, &gap_map),
            "light through the cloth against the gap map, by pixel",
        );
        let corr_uniform = r.figure(
            "gap_correlation_uniform",
            pixel_correlation(&through_uniform, &gap_map),
            "the same for the uniformly transparent surface",
        );
        r.check(
            format!("the light through correlates with the gap map ({corr:.3} ≥ 0.5)"),
            corr >= GAP_CORRELATION,
        );
        let diff = r.figure(
            "uniform_difference",
            rmse(&through, &through_uniform) / mean_luminance(&through, None).max(1e-9),
            "RMS difference between the cloth and the uniform surface, over the mean",
        );
        r.check(
            format!("the uniform surface differs visibly (relative RMS {diff:.2} ≥ 0.2)"),
            diff >= 0.2 && corr_uniform.abs() < 0.5 * corr,
        );

        // Transmittance against the view angle, through a narrow field so that each frame
        // stands for one angle (±2°).
        let reach = shot.scene.camera.position.length();
        let mut t_cloth = Vec::new();
        let mut strip = Vec::new();
        for theta in [0.0f32, 30.0, 50.0, 65.0, 75.0, 85.0] {
            let camera = orbit(&shot.scene, theta, reach).with_fov(4.0);
            let mut a = backlit.clone();
            a.camera = camera;
            let mut b = uniform.clone();
            b.camera = camera;
            let points = fabric(&a, &s);
            let fa = a.render(&s);
            let ta = mean_luminance(&fa, Some(&points)) / f64::from(panel);
            let tb = mean_luminance(&b.render(&s), Some(&points)) / f64::from(panel);
            r.figure(
                &format!("transmittance_{theta:.0}"),
                ta,
                format!("total transmittance, view {theta:.0}° from the normal"),
            );
            r.figure(
                &format!("transmittance_uniform_{theta:.0}"),
                tb,
                format!("the uniform surface's, view {theta:.0}°"),
            );
            t_cloth.push(ta);
            strip.push(fa);
        }
        // Falling at every step (with room for the sampling noise of the small test images),
        // to about nothing at grazing.
        let end = t_cloth[t_cloth.len() - 1];
        let falls = t_cloth.windows(2).all(|w| w[1] <= w[0] * 1.1 + 2e-3);
        r.check(
            format!(
                "transmittance falls with the view angle, to about 0 at grazing ({:.3} → {end:.3})",
                t_cloth[0]
            ),
            falls && end <= 0.1 * t_cloth[0],
        );

        // Bleeding: white weft over madder warp against white weft over white warp.
        let lit = frontlit.render(&s);
        let mut over = [(Rgb::ZERO, 0usize); 2]; // [over white, over coloured]
        let white = weave.weft[0].color;
        for (k, p) in fp.iter().enumerate() {
            let Some(p) = p else { continue };
            let Some(seen) = thread_at(&weave, p.side, p.xy_mm) else {
                continue;
            };
            if seen.warp_on_top || !seen.crossing || seen.off_centre > 0.3 {
                continue;
            }
            let below = weave.warp[seen.end].color;
            let slot = usize::from(below != white);
            over[slot].0 += lit.pixels[k];
            over[slot].1 += 1;
        }
        if over.iter().any(|o| o.1 == 0) {
            bail!("the gaps scene shows no white weft over both warp colours");
        }
        let redness = |(c, n): (Rgb, usize)| {
            let c = c / n as f32;
            f64::from(c.x / (c.x + c.y + c.z).max(1e-9))
        };
        let (plain, tinted) = (redness(over[0]), redness(over[1]));
        r.figure(
            "weft_red_share_over_white",
            plain,
            "r/(r+g+b) of white weft over white warp",
        );
        r.figure(
            "weft_red_share_over_madder",
            tinted,
            "r/(r+g+b) of white weft over madder warp",
        );
        r.check(
            format!("white threads over madder take its tint ({plain:.4} → {tinted:.4})"),
            tinted > plain + 0.003,
        );
        self.save(
            &mut r,
            &through,
            "gaps-backlit.png",
            "lit from behind",
            -1.0,
        )?;
        self.save(
            &mut r,
            &through_uniform,
            "gaps-uniform.png",
            "the same cloth as a uniformly transparent surface (the paper's figure 4b)",
            -1.0,
        )?;
        self.save(&mut r, &lit, "gaps-front.png", "lit from the front", 0.0)?;
        self.save(
            &mut r,
            &side_by_side(&strip, 3),
            "gaps-angles.png",
            "lit from behind, the view from 0° to 85° (left to right, top to bottom)",
            -1.0,
        )?;
        Ok(r)
    }

    /// Capability 7: a garment at scale.
    fn garment(&self) -> Result<Report> {
        let mut r = Report::new("garment", "A garment at scale");
        let shot = self.load("garment", (180, 144, 4))?;
        let s = shot.settings;
        r.figure(
            "triangles",
            shot.scene.triangles() as f64,
            "triangles in the scene",
        );
        r.figure("bvh_ms", shot.scene.bvh_seconds * 1e3, "BVH build, ms");
        let t = std::time::Instant::now();
        let one = shot.scene.render(&Settings { spp: 1, ..s });
        let t1 = r.figure(
            "seconds_1spp",
            t.elapsed().as_secs_f64(),
            format!("render at {}×{}, 1 spp, s", s.width, s.height),
        );
        let t = std::time::Instant::now();
        let clean = shot.scene.render(&s);
        let tn = r.figure(
            "seconds_clean",
            t.elapsed().as_secs_f64(),
            format!("render at {}×{}, {} spp, s", s.width, s.height, s.spp),
        );
        r.figure("spp_clean", s.spp as f64, "spp of the clean image");
        r.figure(
            "paper_seconds",
            42.0,
            "the paper: 51,000 polygons, 720×576, no supersampling",
        );
        let finite = clean
            .pixels
            .iter()
            .chain(&one.pixels)
            .all(|p| p.is_finite());
        let tris = shot.scene.triangles();
        r.check(
            format!("about 50k triangles ({tris})"),
            (45_000..=55_000).contains(&tris),
        );
        r.check(
            format!(
                "every pixel finite; 1 spp in {t1:.2} s, {} spp in {tn:.1} s",
                s.spp
            ),
            finite,
        );
        self.save(&mut r, &one, "garment-1spp.png", "1 spp", 0.0)?;
        self.save(
            &mut r,
            &clean,
            "garment.png",
            &format!("{} spp", s.spp),
            0.0,
        )?;
        Ok(r)
    }
}

/// The pixels' fabric points for a render at `settings`' size.
fn fabric(scene: &View, settings: &Settings) -> Vec<Option<FabricPoint>> {
    PathTracer::new(&scene.scene, scene.camera, *settings).fabric_points()
}

/// The cloth material the image mostly sees.
fn cloth<'a>(scene: &'a Scene, points: &[Option<FabricPoint>]) -> Result<&'a ClothMaterial> {
    let m = points
        .iter()
        .flatten()
        .map(|p| p.material)
        .next()
        .context("the camera sees no cloth")?;
    match &scene.materials[m] {
        Material::Cloth { cloth, .. } => Ok(cloth),
        Material::Diffuse(_) => bail!("material {m} is not cloth"),
    }
}

/// Cells spanned by the pixel at the image's centre (horizontally).
fn cells_per_pixel(
    points: &[Option<FabricPoint>],
    width: usize,
    height: usize,
    cloth: &ClothMaterial,
) -> f32 {
    let k = (height / 2) * width + width / 2;
    match (
        points.get(k).copied().flatten(),
        points.get(k + 1).copied().flatten(),
    ) {
        (Some(a), Some(b)) => (b.xy_mm - a.xy_mm).length() / cloth.maps().cell_mm(),
        _ => f32::NAN,
    }
}

/// Where the camera's central ray meets the scene: what a dolly moves towards.
fn aim(scene: &View) -> Option<Vec3> {
    let cam = scene.camera;
    scene
        .intersect(cam.position, cam.direction(0.0, 0.0), f32::INFINITY)
        .map(|h| h.p)
}

/// The summed colour and count of the pixels that see, near its centre, a thread of each
/// palette colour.
fn stripe_sums(
    film: &Film,
    points: &[Option<FabricPoint>],
    weave: &Weave,
    palette: &[&drawloom_weave::Thread],
) -> Vec<(Rgb, usize)> {
    let mut sums = vec![(Rgb::ZERO, 0usize); palette.len()];
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let Some(seen) = thread_at(weave, p.side, p.xy_mm) else {
            continue;
        };
        if seen.off_centre > 0.3 {
            continue;
        }
        let c = seen.color(weave);
        if let Some(i) = palette.iter().position(|q| q.color == c) {
            sums[i].0 += film.pixels[k];
            sums[i].1 += 1;
        }
    }
    sums
}

/// The scene's camera at `reach` from the origin, `theta_deg` from the normal (`+z`) towards
/// `−y`, looking at the origin.
fn orbit(scene: &View, theta_deg: f32, reach: f32) -> drawloom_render::Camera {
    let t = theta_deg.to_radians();
    scene.camera.moved(
        Vec3::new(0.0, -t.sin(), t.cos()) * reach,
        Vec3::ZERO,
        Vec3::Y,
    )
}

/// The same scene seen from the other side: camera and lights mirrored through `z = 0`.
fn mirrored(view: &View) -> View {
    let mut out = view.with_scene(|scene| {
        for light in &mut scene.lights {
            *light = light.mirrored(Vec3::Z);
        }
    });
    out.camera = view.camera.mirrored(Vec3::Z);
    out
}

/// The scene with every object made of `material`.
fn everything_in(view: &View, material: Diffuse) -> View {
    view.with_scene(|out| {
        out.materials = vec![Material::Diffuse(material)];
        for o in &mut out.objects {
            o.material = 0;
        }
    })
}

/// The scene with only the lights `keep` keeps, and no sky.
fn only_lights(view: &View, keep: impl Fn(&drawloom_render::Light) -> bool) -> View {
    view.with_scene(|out| {
        out.lights.retain(|l| keep(l));
        out.environment = Rgb::ZERO;
        out.environment_map = None;
    })
}

/// What the draft puts at a fabric point on `side`: the thread on top (none in a gap).
#[derive(Clone, Copy, Debug)]
struct Seen {
    end: usize,
    pick: usize,
    warp_on_top: bool,
    /// Both threads lie at the point (a crossing), not one beside a gap.
    crossing: bool,
    /// Distance from the seen thread's centre line, over its half width, in `[0, 1]`.
    off_centre: f32,
    /// The cell, counted without wrapping around the repeat.
    cell: (i64, i64),
}

impl Seen {
    fn color(&self, weave: &Weave) -> [f32; 3] {
        if self.warp_on_top {
            weave.warp[self.end].color
        } else {
            weave.weft[self.pick].color
        }
    }
}

/// The slot of `v` mm among `threads` laid side by side from 0, repeating every `period`:
/// (thread, repeat, distance from the centre line over the half width, inside the thread).
fn slot(threads: &[drawloom_weave::Thread], period: f32, v: f32) -> Option<(usize, i64, f32)> {
    if threads.is_empty() || period <= 0.0 {
        return None;
    }
    let rep = (v / period).floor();
    let local = v - rep * period;
    let k = threads
        .partition_point(|t| t.start_mm + t.spacing_mm <= local)
        .min(threads.len() - 1);
    let t = &threads[k];
    let off = ((local - t.center_mm()).abs() / (0.5 * t.thickness_mm).max(1e-9)).min(2.0);
    Some((k, rep as i64, off))
}

fn thread_at(weave: &Weave, side: Side, xy: Vec2) -> Option<Seen> {
    let (end, rep_x, off_x) = slot(&weave.warp, weave.width_mm(), xy.x)?;
    let (pick, rep_y, off_y) = slot(&weave.weft, weave.height_mm(), xy.y)?;
    let (in_warp, in_weft) = (off_x <= 1.0, off_y <= 1.0);
    let warp_on_top = match (in_warp, in_weft) {
        (true, true) => weave.warp_on_top(side, end, pick),
        (true, false) => true,
        (false, true) => false,
        (false, false) => return None,
    };
    Some(Seen {
        end,
        pick,
        warp_on_top,
        crossing: in_warp && in_weft,
        off_centre: if warp_on_top { off_x } else { off_y },
        cell: (
            rep_x * weave.ends() as i64 + end as i64,
            rep_y * weave.picks() as i64 + pick as i64,
        ),
    })
}

/// Pearson's correlation of `(a, b)` pairs.
pub(crate) fn pearson(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (ma, mb) = pairs
        .iter()
        .fold((0.0, 0.0), |(x, y), (a, b)| (x + a / n, y + b / n));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        sab += (a - ma) * (b - mb);
        saa += (a - ma) * (a - ma);
        sbb += (b - mb) * (b - mb);
    }
    sab / (saa * sbb).sqrt().max(1e-300)
}

/// The render's luminance averaged per cell (thread pixels only, central half), against the
/// luminance of the thread the drawdown puts on top of that cell on `side`.
fn cell_correlation(film: &Film, points: &[Option<FabricPoint>], weave: &Weave, side: Side) -> f64 {
    let mut cells: std::collections::HashMap<(i64, i64), (f64, usize, f64)> =
        std::collections::HashMap::new();
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        // Where the render sees the cloth from (its own side), the cell is the same crossing;
        // the prediction for `side` is what that crossing shows on `side`.
        let Some(seen) = thread_at(weave, side, p.xy_mm) else {
            continue;
        };
        if !seen.crossing {
            continue;
        }
        let expected = f64::from(luminance(Rgb::from(seen.color(weave))));
        let e = cells.entry(seen.cell).or_insert((0.0, 0, expected));
        e.0 += f64::from(luminance(film.pixels[k]));
        e.1 += 1;
    }
    let pairs: Vec<(f64, f64)> = cells
        .values()
        .filter(|c| c.1 >= 2)
        .map(|c| (c.0 / c.1 as f64, c.2))
        .collect();
    pearson(&pairs)
}

/// Pearson's correlation of the render's luminance with a per-pixel map.
fn pixel_correlation(film: &Film, map: &[Option<f64>]) -> f64 {
    let pairs: Vec<(f64, f64)> = map
        .iter()
        .enumerate()
        .filter_map(|(k, m)| m.map(|m| (f64::from(luminance(film.pixels[k])), m)))
        .collect();
    pearson(&pairs)
}

/// Michelson contrast `(L_warp − L_weft)/(L_warp + L_weft)` between the pixels of warp-faced
/// and weft-faced regions (at least 70 % of the 5 × 5 cells about a cell warp, or weft, up).
fn block_contrast(film: &Film, points: &[Option<FabricPoint>], weave: &Weave) -> f64 {
    let (ends, picks) = (weave.ends(), weave.picks());
    let share = |i: usize, j: usize| {
        let mut up = 0;
        for di in 0..5 {
            for dj in 0..5 {
                let (a, b) = (
                    (i + ends * 3 + di - 2) % ends,
                    (j + picks * 3 + dj - 2) % picks,
                );
                up += usize::from(weave.warp_up(a, b));
            }
        }
        up as f32 / 25.0
    };
    let mut sums = [(0.0f64, 0usize); 2];
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let Some(seen) = thread_at(weave, p.side, p.xy_mm) else {
            continue;
        };
        let mut s = share(seen.end, seen.pick);
        if p.side == Side::Back {
            s = 1.0 - s;
        }
        let class = if s >= 0.7 {
            0
        } else if s <= 0.3 {
            1
        } else {
            continue;
        };
        sums[class].0 += f64::from(luminance(film.pixels[k]));
        sums[class].1 += 1;
    }
    if sums.iter().any(|s| s.1 == 0) {
        return f64::NAN;
    }
    let (a, b) = (sums[0].0 / sums[0].1 as f64, sums[1].0 / sums[1].1 as f64);
    (a - b) / (a + b).max(1e-12)
}

fn rmse(a: &Film, b: &Film) -> f64 {
    let n = a.pixels.len().max(1) as f64;
    let s: f64 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| f64::from((*x - *y).length_squared()) / 3.0)
        .sum();
    (s / n).sqrt()
}

/// Mean luminance over the pixels that see cloth (all pixels when `points` is `None`).
fn mean_luminance(film: &Film, points: Option<&[Option<FabricPoint>]>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (k, p) in film.pixels.iter().enumerate() {
        if points.is_none_or(|pts| pts[k].is_some()) {
            s += f64::from(luminance(*p));
            n += 1;
        }
    }
    s / n.max(1) as f64
}

fn mean_colour(film: &Film, points: &[Option<FabricPoint>]) -> Rgb {
    let (mut s, mut n) = (Rgb::ZERO, 0usize);
    for (k, p) in film.pixels.iter().enumerate() {
        if points[k].is_some() {
            s += *p;
            n += 1;
        }
    }
    s / n.max(1) as f32
}

/// CIELAB `[L*, a*, b*]` of a linear sRGB colour (D65 white at `Y = 1`).
fn lab(c: Rgb) -> [f64; 3] {
    let (r, g, b) = (f64::from(c.x), f64::from(c.y), f64::from(c.z));
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.950_47;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.088_83;
    let f = |t: f64| {
        let d = 6.0 / 29.0;
        if t > d * d * d {
            t.cbrt()
        } else {
            t / (3.0 * d * d) + 4.0 / 29.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Hue angle in degrees, `[0, 360)`, of a linear RGB colour (the HSV hue).
fn hue(c: Rgb) -> f64 {
    let (r, g, b) = (f64::from(c.x), f64::from(c.y), f64::from(c.z));
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    if d <= 0.0 {
        return 0.0;
    }
    let h = if max == r {
        ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        (b - r) / d + 2.0
    } else {
        (r - g) / d + 4.0
    };
    60.0 * h
}

fn hue_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Films tiled `columns` across, each the size of the first, at half size (2 × 2 pixels
/// averaged) so that a strip of frames stays a page wide.
fn side_by_side(films: &[Film], columns: usize) -> Film {
    let half = |f: &Film| {
        let (w, h) = ((f.width / 2).max(1), (f.height / 2).max(1));
        let mut pixels = vec![Rgb::ZERO; w * h];
        for y in 0..h {
            for x in 0..w {
                let at = |dx: usize, dy: usize| {
                    f.pixels
                        [(2 * y + dy).min(f.height - 1) * f.width + (2 * x + dx).min(f.width - 1)]
                };
                pixels[y * w + x] = 0.25 * (at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1));
            }
        }
        Film {
            width: w,
            height: h,
            pixels,
        }
    };
    let films: Vec<Film> = films.iter().map(half).collect();
    let (w, h) = (films[0].width, films[0].height);
    let rows = films.len().div_ceil(columns);
    let gap = 4;
    let (ww, hh) = (
        columns * w + (columns - 1) * gap,
        rows * h + (rows - 1) * gap,
    );
    let mut pixels = vec![Rgb::ONE; ww * hh];
    for (k, f) in films.iter().enumerate() {
        let (ox, oy) = ((k % columns) * (w + gap), (k / columns) * (h + gap));
        for y in 0..h.min(f.height) {
            for x in 0..w.min(f.width) {
                pixels[(oy + y) * ww + ox + x] = f.pixels[y * f.width + x];
            }
        }
    }
    Film {
        width: ww,
        height: hh,
        pixels,
    }
}

/// Write `docs/gallery.md` from the reports; images are linked relative to `doc`.
pub fn write_doc(doc: &Path, images: &Path, reports: &[Report], command: &str) -> Result<()> {
    let rel = images
        .strip_prefix(doc.parent().unwrap_or(Path::new(".")))
        .unwrap_or(images);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Gallery: the paper's capabilities, measured\n\n\
         Made by `{command}`, which renders every scene in `scenes/`, measures it, and writes \
         this page and its images. Each figure below comes from the images beside it. The same \
         checks run at reduced size in CI (`crates/drawloom/tests/gallery.rs`). Predictions come \
         from each draft's drawdown and thread geometry, not from the weave maps the renderer \
         reads.\n"
    );
    for r in reports {
        let _ = writeln!(md, "## {}\n", r.title);
        let _ = writeln!(
            md,
            "Scene: [`scenes/{0}.toml`](../scenes/{0}.toml). {1}\n",
            r.name,
            intro(&r.name)
        );
        for (file, caption) in &r.images {
            let _ = writeln!(
                md,
                "![{caption}]({}/{file})  \n*{caption}*\n",
                rel.display()
            );
        }
        let _ = writeln!(md, "| measure | value |\n|---|---:|");
        for f in &r.figures {
            let _ = writeln!(md, "| {} | {} |", f.what, format_value(f.value));
        }
        let _ = writeln!(md);
        for c in &r.checks {
            let _ = writeln!(md, "- {} {}", if c.pass { "✓" } else { "✗" }, c.what);
        }
        let _ = writeln!(
            md,
            "\n**What still looks wrong.** {}\n\n*{:.1} s to render and measure.*\n",
            still_wrong(&r.name),
            r.seconds
        );
    }
    output::write_atomic(doc, md.as_bytes())
}

fn format_value(v: f64) -> String {
    if v.is_nan() {
        "—".into()
    } else if v.abs() >= 1000.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.4}")
    }
}

/// What each capability shows, for the page.
fn intro(name: &str) -> &'static str {
    match name {
        "lod" => {
            "A fine white-on-black satin a metre away, where one pixel spans several cells \
             (the paper's figures 2, 3 and 5). With level of detail, the distant model's \
             mip-mapped maps give each pixel its footprint's mean at one sample; with point \
             sampling, each sample sees one thread and the image aliases. The dolly moves the \
             camera through the blend between the close-up and the distant models."
        }
        "front-back" => {
            "A 3/1 point twill, navy warp and gold weft: warp-faced diamonds on the front, so \
             weft-faced on the back (the paper's figure 3). The back is rendered by mirroring \
             the camera and the light through the cloth; the renderer picks the back maps from \
             the side the ray arrives on."
        }
        "colours" => {
            "A twill check whose warp and weft are striped in the same eight colours (the \
             paper's figure 6b): the model takes any number of thread colours, where BRDF \
             fitting takes one pair."
        }
        "self-design" => {
            "A damask in white only: blocks of warp-faced and weft-faced satin (the paper's \
             figure 6e). The pattern exists only in how the floats take the light, so it \
             shows, and inverts, as the light turns; a texture of the same draft is plain \
             white and shows nothing, which is why the texture row measures zero."
        }
        "shot" => {
            "A taffeta of red warp and blue weft (the paper's figure 6a) under a uniform sky, \
             the camera turned from the normal to grazing: the weft lies higher, and takes \
             over the colour towards grazing."
        }
        "gaps" => {
            "A loose plain weave, white weft over white and madder warp stripes, with gaps a \
             thread wide (the paper's figure 4), before a large bright panel. Lit from behind, \
             the light comes through the gaps, and less of it as the view slants through the \
             cloth's thickness; lit from the front, white threads over madder take a red tint \
             from light that went through them and back (the paper's figure 3's bleeding). \
             The uniformly transparent surface has the cloth's mean colour and mean opacity."
        }
        "garment" => {
            "A hanging cloth with folds and a turned-up hem, about 50,000 triangles, at \
             720×576 (the paper's figure 4 timing: 42 s for 51,000 polygons without \
             supersampling on a 2 GHz Pentium 4, 2003)."
        }
        _ => "",
    }
}

/// What we still see wrong in each image, written after looking at them.
fn still_wrong(name: &str) -> &'static str {
    match name {
        "lod" => {
            "The reference itself shows faint moiré arcs near the bottom edge, where 1024 \
             samples are still too few for the finest cells; the image with level of detail \
             has none. In the dolly, the frame inside the blend (about 2 cells a pixel) shows \
             faint arcs too: the close-up share of the blend still aliases there at 16 spp."
        }
        "front-back" => {
            "The stray fibres now take their thread's colour, but they are still hard-edged \
             straight-ish strands of one width, where real fibres are thinner, curved and \
             soft. Every float has the same highlight, where real yarn varies from float to \
             float."
        }
        "colours" => {
            "Under a uniform sky the stripes keep most of their threads' chroma (56 % while half \
             the sheen was white, 76–89 % at a fifth; now the sheen is the dye's, as the \
             published fits of dyed cloth have it). What still pales them is Fresnel's white \
             rise at grazing and the crossing threads of other colours that the light meets \
             inside the cloth; the darkest stripes pale most."
        }
        "self-design" => {
            "Clear close up, where the blocks' floats catch the raking light, and from afar as \
             well: the distant model is the close-up model averaged over its classes of yarn, \
             so the blocks keep their contrast with distance."
        }
        "shot" => {
            "The hue moves towards the weft because the raised picks hide the lower-lying warp \
             when the view slants along it (`warp_depth`), in the close-up and the distant \
             model alike. The hiding is a statistical visibility per population, not traced \
             between neighbouring threads, and it depends on the azimuth only through the \
             slant along the warp."
        }
        "gaps" => {
            "The uniform surface has no stripes: our diffuse material takes no texture, so it \
             is compared with a single mean colour, not the paper's textured polygons. Lit \
             from behind, the light through the threads themselves is noisy at 16 spp."
        }
        "garment" => {
            "The drape is procedural (a hanging sheet with folds and a turned-up hem), not a \
             garment on a body. Far from the camera the pattern averages to the distant model's \
             colour, as it should."
        }
        _ => "",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weave(name: &str) -> Weave {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(name);
        let read = drawloom_wif::read_file(&path, &drawloom_wif::Limits::default()).unwrap();
        Weave::from_draft(&read.draft, &drawloom_weave::WeaveOptions::default())
    }

    /// The gallery's predictions (from the drawdown and the thread slots) and the weave maps'
    /// point query (what the renderer shades) are written apart; they must agree.
    #[test]
    fn predictions_agree_with_the_point_query() {
        for name in [
            "colours.wif",
            "gaps.wif",
            "front-back.wif",
            "self-design.wif",
        ] {
            let w = weave(name);
            let maps = drawloom_weave::WeaveMaps::new(&w);
            let mut rng = drawloom_cloth::testing::Pcg::new(3);
            let (mut agree, mut total) = (0, 0);
            for _ in 0..4000 {
                let xy = Vec2::new(
                    (rng.unit() * 3.0 - 1.0) * w.width_mm(),
                    (rng.unit() * 3.0 - 1.0) * w.height_mm(),
                );
                for side in [Side::Front, Side::Back] {
                    let q = maps.query(side, xy.x, xy.y);
                    let mine = thread_at(&w, side, xy);
                    total += 1;
                    let same = match (q.visible, mine) {
                        (None, None) => true,
                        (Some(v), Some(m)) => {
                            let warp = v.kind == drawloom_weave::ThreadKind::Warp;
                            warp == m.warp_on_top && v.index == if warp { m.end } else { m.pick }
                        }
                        _ => false,
                    };
                    agree += usize::from(same);
                }
            }
            // Points on a thread's very edge may fall either way.
            assert!(
                agree as f64 >= 0.995 * total as f64,
                "{name}: {agree}/{total}"
            );
        }
    }
}
