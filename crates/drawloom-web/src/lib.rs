//! drawloom in the browser (`web/`): the WIF reader with its line-numbered warnings and errors,
//! the draft as `drawloom draft` draws it (SVG), the fabric view at true scale, and the cloth
//! model's tables for the 3-D view's shaders ([`WebCloth`], `drawloom_cloth::gpu`), compiled to
//! WebAssembly through wasm-bindgen (`web/build.sh`).
//!
//! The same functions run natively, so `cargo test` checks them without a browser.

use drawloom_cloth::gpu::{GpuMaps, GpuTables, GpuThreads};
use drawloom_cloth::{ClothMaterial, ClothParams, Footprint};
use drawloom_draw::draft::{Cells, DraftStyle, Layout, PAPER, Plan};
use drawloom_weave::{SettOverrides, Side, Weave, WeaveMaps};
use drawloom_wif::{Draft, Limits};
use glam::Vec3;
use wasm_bindgen::prelude::*;

/// The built-in example draft, as the command has it.
const EXAMPLE_WIF: &str = include_str!("../../drawloom/src/drafts/snowflake.wif");

/// The most pixels a drawn draft may have in the browser (one page).
const MAX_DRAWING_PIXELS: u64 = 1 << 25;

/// A draft opened in the page, with the sett it is woven at.
#[wasm_bindgen]
pub struct WebDraft {
    draft: Draft,
    name: String,
    warnings: Vec<String>,
    overrides: SettOverrides,
    weave: Weave,
    /// The weave's maps, for the fabric view: rebuilt with the sett, not with each redraw.
    maps: WeaveMaps,
    sett_warnings: Vec<String>,
}

fn woven(draft: &Draft, overrides: &SettOverrides) -> (Weave, Vec<String>) {
    let sett = drawloom_weave::sett(draft, overrides);
    (Weave::from_draft(draft, &sett.options), sett.warnings)
}

#[wasm_bindgen]
impl WebDraft {
    /// Read WIF `text` named `name`; the error names the file and the line.
    #[wasm_bindgen(constructor)]
    pub fn new(text: &str, name: &str) -> Result<WebDraft, JsError> {
        WebDraft::read(text, name).map_err(|e| JsError::new(&e))
    }

    /// The built-in example draft.
    pub fn example() -> WebDraft {
        WebDraft::read(EXAMPLE_WIF, "drawloom's example draft").expect("the built-in draft reads")
    }

    /// The reader's repairs and the sett's, one line each (`NAME:LINE: …`).
    pub fn warnings(&self) -> Vec<String> {
        self.warnings
            .iter()
            .chain(&self.sett_warnings)
            .cloned()
            .collect()
    }

    /// The draft's title, or its name.
    pub fn title(&self) -> String {
        self.draft
            .text
            .title
            .clone()
            .filter(|t| !t.trim().is_empty())
            .unwrap_or_else(|| self.name.clone())
    }

    /// Ends across.
    pub fn ends(&self) -> usize {
        self.weave.ends()
    }

    /// Picks down.
    pub fn picks(&self) -> usize {
        self.weave.picks()
    }

    /// Weave at `epi` ends and `ppi` picks an inch (0 keeps the draft's own, or the fallback
    /// for an implausible one).
    pub fn set_sett(&mut self, epi: f64, ppi: f64) {
        self.overrides = SettOverrides {
            epi: (epi > 0.0).then_some(epi.clamp(1.0, 500.0)),
            ppi: (ppi > 0.0).then_some(ppi.clamp(1.0, 500.0)),
            thickness: None,
        };
        let (weave, warnings) = woven(&self.draft, &self.overrides);
        self.maps = WeaveMaps::new(&weave);
        self.weave = weave;
        self.sett_warnings = warnings;
    }

    /// The sett in use, as weavers write it.
    pub fn sett_text(&self) -> String {
        drawloom_draw::sett_text(&self.weave)
    }

    /// Width and height of one repeat, mm.
    pub fn repeat_mm(&self) -> Vec<f32> {
        let w = self.weave.warp.iter().map(|t| t.spacing_mm).sum();
        let h = self.weave.weft.iter().map(|t| t.spacing_mm).sum();
        vec![w, h]
    }

    /// Where each end starts across the repeat, mm, and where the last ends (`ends + 1`).
    pub fn warp_edges_mm(&self) -> Vec<f32> {
        edges(&self.weave.warp)
    }

    /// Where each pick starts down the repeat, mm, and where the last ends (`picks + 1`).
    pub fn weft_edges_mm(&self) -> Vec<f32> {
        edges(&self.weave.weft)
    }

    /// The draft as `drawloom draft` draws it, its first page, as SVG.
    pub fn draft_svg(&self, back: bool) -> Result<String, JsError> {
        let style = DraftStyle {
            cell: None,
            side: Side::from_back(back),
            layout: Layout::default(),
            cells: Cells::Auto,
            number_every: None,
            title: self.title(),
        };
        let plan = Plan::new(&self.draft, &self.weave, &style, MAX_DRAWING_PIXELS)
            .map_err(|e| JsError::new(&e.to_string()))?;
        let page = &plan.pages()[0];
        let mut svg = drawloom_draw::canvas::Svg::new(page.width, page.height, PAPER);
        plan.draw(0, &mut svg);
        Ok(svg.finish())
    }

    /// The colour of the thread on top of each cell, `picks × ends × 3` bytes, row by row
    /// (pick 1 first), as the drawdown has it.
    pub fn drawdown_colors(&self, back: bool) -> Vec<u8> {
        let side = Side::from_back(back);
        let w = &self.weave;
        let mut out = Vec::with_capacity(w.ends() * w.picks() * 3);
        for j in 0..w.picks() {
            for i in 0..w.ends() {
                out.extend_from_slice(&w.top_rgb8(side, i, j).0);
            }
        }
        out
    }

    /// The fabric view: `width × height` pixels of `mm_per_px` millimetres, RGBA, pick 1 at
    /// the top and end 1 at the left. Each pixel shows the thread on top at its centre in the
    /// thread's colour, shaded across the thread's width as a round yarn is, and the gaps as
    /// a dark table behind the cloth.
    pub fn fabric_rgba(&self, width: usize, height: usize, mm_per_px: f32, back: bool) -> Vec<u8> {
        let maps = &self.maps;
        let side = Side::from_back(back);
        let (width, height) = (width.min(4096), height.min(4096));
        let mut out = Vec::with_capacity(width * height * 4);
        for y in 0..height {
            for x in 0..width {
                let (fx, fy) = ((x as f32 + 0.5) * mm_per_px, (y as f32 + 0.5) * mm_per_px);
                let q = maps.query(side, fx, fy);
                let rgb = match q.visible {
                    Some(v) => {
                        // Light on the crown of the yarn, darker at its edges.
                        let shade = 0.72 + 0.28 * (1.0 - v.across * v.across).max(0.0).sqrt();
                        drawloom_weave::color::linear_to_srgb8(v.color.map(|c| c * shade))
                    }
                    None => [40, 40, 44],
                };
                out.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
            }
        }
        out
    }
}

/// The cloth model of a draft, for the 3-D view: the tables its shaders read, and the crate's
/// own evaluation of the same directions, which the browser test holds the shaders to.
#[wasm_bindgen]
pub struct WebCloth {
    material: ClothMaterial,
    tables: GpuTables,
    maps: GpuMaps,
    threads: GpuThreads,
}

#[wasm_bindgen]
impl WebCloth {
    /// The cloth of `draft` at its sett, with the default parameters.
    #[wasm_bindgen(constructor)]
    pub fn new(draft: &WebDraft) -> Result<WebCloth, JsError> {
        let material = ClothMaterial::new(&draft.weave, ClothParams::default())
            .map_err(|e| JsError::new(&e.to_string()))?;
        Ok(WebCloth {
            tables: material.gpu_tables(),
            maps: GpuMaps::new(material.maps()),
            threads: material.gpu_threads(),
            material,
        })
    }

    /// The constants, in `drawloom_cloth::gpu::CONSTANT_NAMES` order.
    pub fn constants(&self) -> Vec<f32> {
        self.tables.constants.clone()
    }

    /// `[d_nodes, dir_nodes, albedo cos nodes, albedo sine nodes]`.
    pub fn table_sizes(&self) -> Vec<u32> {
        let t = &self.tables;
        [t.d_nodes, t.dir_nodes, t.albedo_grid[0], t.albedo_grid[1]]
            .map(|n| n as u32)
            .to_vec()
    }

    /// The half-vector class tables, both sides.
    pub fn class_d(&self) -> Vec<f32> {
        self.tables.class_d.clone()
    }

    /// The direction class tables, both sides.
    pub fn class_dir(&self) -> Vec<f32> {
        self.tables.class_dir.clone()
    }

    /// Each class's coupling and body means, both sides.
    pub fn class_consts(&self) -> Vec<f32> {
        self.tables.class_consts.clone()
    }

    /// The flat weft's half-vector table, both sides.
    pub fn flat_weft_d(&self) -> Vec<f32> {
        self.tables.flat_weft_d.clone()
    }

    /// The facet distributions of both yarns.
    pub fn facet_d(&self) -> Vec<f32> {
        self.tables.facet_d.clone()
    }

    /// The facet lobes' albedo tables of both yarns.
    pub fn facet_albedo(&self) -> Vec<f32> {
        self.tables.facet_albedo.clone()
    }

    /// Cells across one period of the stray-fibre layer (0 without fibres).
    pub fn fibre_res(&self) -> usize {
        self.tables.fibres.as_ref().map_or(0, |f| f.res)
    }

    /// The stray-fibre layer of one side, a byte per cell.
    pub fn fibre_cells(&self, back: bool) -> Vec<u8> {
        self.tables
            .fibres
            .as_ref()
            .map_or_else(Vec::new, |f| f.cells[usize::from(back)].clone())
    }

    /// How many levels the maps have.
    pub fn levels(&self) -> usize {
        self.maps.levels.len()
    }

    /// `[width, height]` of a level.
    pub fn level_size(&self, level: usize) -> Vec<u32> {
        let l = &self.maps.levels[level.min(self.maps.levels.len() - 1)];
        vec![l.width as u32, l.height as u32]
    }

    /// Where a level's columns start, mm, and where the last ends.
    pub fn level_col_start(&self, level: usize) -> Vec<f32> {
        self.maps.levels[level.min(self.maps.levels.len() - 1)]
            .col_start
            .clone()
    }

    /// Where a level's rows start, mm, and where the last ends.
    pub fn level_row_start(&self, level: usize) -> Vec<f32> {
        self.maps.levels[level.min(self.maps.levels.len() - 1)]
            .row_start
            .clone()
    }

    /// A level's texels of one side.
    pub fn level_texels(&self, level: usize, back: bool) -> Vec<f32> {
        self.maps.levels[level.min(self.maps.levels.len() - 1)].texels[usize::from(back)].clone()
    }

    /// The yarn's shape, sixteen numbers.
    pub fn shape(&self) -> Vec<f32> {
        self.tables.shape.to_vec()
    }

    /// Each end's centre, half thickness and colour (`drawloom_cloth::gpu::THREAD_FLOATS` each).
    pub fn warp_threads(&self) -> Vec<f32> {
        self.threads.warp.clone()
    }

    /// Each pick's, as [`WebCloth::warp_threads`].
    pub fn weft_threads(&self) -> Vec<f32> {
        self.threads.weft.clone()
    }

    /// The drawdown, `ends × picks` bytes row by row, 255 where the end is up.
    pub fn drawdown_up(&self) -> Vec<u8> {
        self.threads.up.clone()
    }

    /// The distant model at `(x, y)` mm for a round footprint of `radius_mm`, for each pair
    /// `(wo, wi)` of `dirs` (six numbers a pair, local frame): RGB, three numbers a pair.
    pub fn eval_distant(
        &self,
        back: bool,
        x: f32,
        y: f32,
        radius_mm: f32,
        dirs: &[f32],
    ) -> Vec<f32> {
        let d = self
            .material
            .distant(Side::from_back(back), x, y, Footprint::round(radius_mm));
        eval_pairs(dirs, |wo, wi| d.eval(wo, wi))
    }

    /// The close-up model at `(x, y)` mm, as [`WebCloth::eval_distant`].
    pub fn eval_close_up(&self, back: bool, x: f32, y: f32, dirs: &[f32]) -> Vec<f32> {
        let c = self.material.close_up(Side::from_back(back), x, y);
        eval_pairs(dirs, |wo, wi| c.eval(wo, wi))
    }

    /// The blended model for a round footprint of `radius_mm`, as [`WebCloth::eval_distant`].
    pub fn eval_blend(&self, back: bool, x: f32, y: f32, radius_mm: f32, dirs: &[f32]) -> Vec<f32> {
        let b = self
            .material
            .bsdf(Side::from_back(back), x, y, Footprint::round(radius_mm));
        eval_pairs(dirs, |wo, wi| b.eval(wo, wi))
    }

    /// The baked texture set of one repeat, both faces, `size` texels along its longer side
    /// (the maps `drawloom bake` writes, without its glTF and U3M files).
    pub fn bake(&self, size: usize) -> WebBake {
        use drawloom_cloth::bake::{BakeLight, BakeOptions, Baker, texture_maps};
        let (w_mm, h_mm) = (
            self.material.maps().width_mm(),
            self.material.maps().height_mm(),
        );
        let (width, height) = BakeOptions::texture_size(w_mm, h_mm, size.clamp(16, 2048));
        let options = BakeOptions {
            width,
            height,
            repeats: [1, 1],
            light: BakeLight::Sky,
            normal_samples: 3,
        };
        let baker = Baker::new(&self.material, options);
        let mut maps = Vec::new();
        for (side, face) in [(Side::Front, "front"), (Side::Back, "back")] {
            let texels: Vec<_> = (0..height).flat_map(|y| baker.row(side, y)).collect();
            maps.extend(texture_maps(&texels, true).into_iter().map(|m| (face, m)));
        }
        WebBake {
            width,
            height,
            maps,
        }
    }

    /// The distant model's weight in the blend for a footprint of `radius_mm`.
    pub fn far_weight(&self, radius_mm: f32) -> f32 {
        self.material.far_weight(radius_mm)
    }
}

/// A baked texture set ([`WebCloth::bake`]): its maps, each as RGBA bytes for a canvas.
#[wasm_bindgen]
pub struct WebBake {
    width: usize,
    height: usize,
    maps: Vec<(&'static str, drawloom_cloth::bake::TextureMap)>,
}

#[wasm_bindgen]
impl WebBake {
    /// Texels across.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Texels down.
    pub fn height(&self) -> usize {
        self.height
    }

    /// How many maps.
    pub fn count(&self) -> usize {
        self.maps.len()
    }

    /// Map `k`'s name, `FACE-MAP` (`front-basecolor`, …).
    pub fn name(&self, k: usize) -> String {
        self.maps
            .get(k)
            .map_or_else(String::new, |(face, m)| format!("{face}-{}", m.name))
    }

    /// Map `k` as RGBA bytes, rows from the top: grey maps in all three colours, opaque where
    /// the map has no alpha.
    pub fn rgba(&self, k: usize) -> Vec<u8> {
        let Some((_, m)) = self.maps.get(k) else {
            return Vec::new();
        };
        let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        m.values
            .chunks_exact(m.channels)
            .flat_map(|v| match v {
                [g] => [byte(*g), byte(*g), byte(*g), 255],
                [r, g, b] => [byte(*r), byte(*g), byte(*b), 255],
                [r, g, b, a, ..] => [byte(*r), byte(*g), byte(*b), byte(*a)],
                _ => [0, 0, 0, 255],
            })
            .collect()
    }
}

/// A path-traced still of the 3-D view's scene, rendered in passes (the page runs it in a Web
/// Worker and shows each pass): drawloom's own path tracer on the same cloth, mesh, camera and
/// light as the real-time view, with what the real-time view leaves out: shadows, light between
/// the folds, the sky from every direction and the backlight panel as an area light.
#[wasm_bindgen]
pub struct WebStill {
    scene: drawloom_render::Scene,
    camera: drawloom_render::Camera,
    settings: drawloom_render::Settings,
    acc: drawloom_render::Accumulator,
}

/// The most pixels a still may have.
const MAX_STILL_PIXELS: usize = 1 << 21;

#[wasm_bindgen]
impl WebStill {
    /// The still of `draft`'s cloth laid on a mesh (`positions` and `normals` in mm, three
    /// numbers a vertex; `uvs` two; `triangles` three indices), its UVs spanning `mesh_mm` of
    /// fabric; seen from `eye` towards `target` (mm) with a vertical field of view of `fov_deg`,
    /// `width × height` pixels; lit by a sun from `sun_dir` (unit, towards it) of irradiance
    /// `sun`, a uniform sky of radiance `sky`, and, when `panel` is not black, a square panel of
    /// that radiance behind the cloth as the camera sees it.
    #[wasm_bindgen(constructor)]
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        draft: &WebDraft,
        positions: &[f32],
        normals: &[f32],
        uvs: &[f32],
        triangles: &[u32],
        mesh_mm: f32,
        eye: &[f32],
        target: &[f32],
        fov_deg: f32,
        width: usize,
        height: usize,
        light: &[f32],
    ) -> Result<WebStill, JsError> {
        use drawloom_render::{Camera, Light, Material, Mesh, Object, Scene, Settings};
        use glam::Vec2;
        let bad = |what: &str| JsError::new(&format!("the still's {what} is malformed"));
        let n = positions.len() / 3;
        if n == 0 || normals.len() != 3 * n || uvs.len() != 2 * n || triangles.len() % 3 != 0 {
            return Err(bad("mesh"));
        }
        if triangles.iter().any(|&t| t as usize >= n) {
            return Err(bad("mesh's triangles"));
        }
        if eye.len() != 3 || target.len() != 3 || light.len() != 12 {
            return Err(bad("camera or light"));
        }
        if width == 0 || height == 0 || width * height > MAX_STILL_PIXELS {
            return Err(bad("size"));
        }
        let v3 = |v: &[f32]| Vec3::new(v[0], v[1], v[2]);
        let mesh = Mesh {
            positions: positions.chunks_exact(3).map(|p| v3(p) / 1000.0).collect(),
            normals: normals
                .chunks_exact(3)
                .map(|p| v3(p).normalize_or(Vec3::Z))
                .collect(),
            uvs: uvs.chunks_exact(2).map(|p| Vec2::new(p[0], p[1])).collect(),
            triangles: triangles
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
        };
        let cloth = ClothMaterial::new(&draft.weave, ClothParams::default())
            .map_err(|e| JsError::new(&e.to_string()))?;
        let (sun_dir, sun, sky, panel) = (
            v3(&light[0..3]),
            v3(&light[3..6]),
            v3(&light[6..9]),
            v3(&light[9..12]),
        );
        let (eye, target) = (v3(eye) / 1000.0, v3(target) / 1000.0);
        let mut lights = vec![Light::Directional {
            direction: sun_dir.normalize_or(Vec3::Z),
            irradiance: sun,
        }];
        if panel.max_element() > 0.0 {
            // A square twice the mesh's size, as far behind the target as the mesh is wide,
            // facing the camera.
            let size = 2.0 * mesh_mm / 1000.0;
            let toward = (eye - target).normalize_or(Vec3::Z);
            let centre = target - toward * (0.5 * size);
            let u = toward.any_orthonormal_vector();
            let v = toward.cross(u);
            lights.push(Light::Rect {
                corner: centre - 0.5 * size * (u + v),
                edge_u: u * size,
                edge_v: v * size,
                radiance: panel,
            });
        }
        let scene = Scene::new(
            vec![Object { mesh, material: 0 }],
            vec![Material::Cloth {
                cloth: std::sync::Arc::new(cloth),
                mm_per_uv: Vec2::splat(mesh_mm),
            }],
            lights,
            sky,
        );
        let settings = Settings {
            width,
            height,
            spp: 1,
            max_depth: 4,
            ..Settings::default()
        };
        let camera = Camera::look_at(eye, target, Vec3::Z, fov_deg, width as f32 / height as f32);
        Ok(WebStill {
            scene,
            camera,
            settings,
            acc: drawloom_render::Accumulator::unguided(width, height),
        })
    }

    /// Add one sample per pixel; the samples so far.
    pub fn pass(&mut self) -> u32 {
        let tracer = drawloom_render::PathTracer::new(&self.scene, self.camera, self.settings);
        tracer.add_samples(&mut self.acc, 1, &|| {});
        self.acc.samples
    }

    /// The estimated noise: the pixels' standard error as a share of the mean.
    pub fn noise(&self) -> f32 {
        self.acc.relative_noise()
    }

    /// The still so far, RGBA, row by row from the top, tone-mapped (filmic) at `exposure`.
    pub fn rgba(&self, exposure: f32) -> Vec<u8> {
        let film = self.acc.film();
        let px: Vec<[f32; 3]> = film.pixels.iter().map(|p| p.to_array()).collect();
        let mut out = Vec::with_capacity(px.len() * 4);
        for p in px {
            let c = p.map(|v| drawloom_render::Tonemap::Filmic.curve(v * exposure));
            let s = drawloom_weave::color::linear_to_srgb8(c);
            out.extend_from_slice(&[s[0], s[1], s[2], 255]);
        }
        out
    }
}

fn eval_pairs(dirs: &[f32], f: impl Fn(Vec3, Vec3) -> drawloom_cloth::Rgb) -> Vec<f32> {
    dirs.chunks_exact(6)
        .flat_map(|p| {
            let v = f(Vec3::new(p[0], p[1], p[2]), Vec3::new(p[3], p[4], p[5]));
            [v.x, v.y, v.z]
        })
        .collect()
}

fn edges(threads: &[drawloom_weave::Thread]) -> Vec<f32> {
    let mut out: Vec<f32> = threads.iter().map(|t| t.start_mm).collect();
    out.push(threads.last().map_or(0.0, |t| t.start_mm + t.spacing_mm));
    out
}

impl WebDraft {
    fn read(text: &str, name: &str) -> Result<WebDraft, String> {
        // The reader names a text it was given `<wif>`: here it has a name.
        let named = |m: String| {
            if m.contains("<wif>") {
                m.replacen("<wif>", name, 1)
            } else {
                format!("{name}: {m}")
            }
        };
        let read =
            drawloom_wif::read_str(text, &Limits::default()).map_err(|e| named(e.to_string()))?;
        let overrides = SettOverrides::default();
        let (weave, sett_warnings) = woven(&read.draft, &overrides);
        Ok(WebDraft {
            warnings: read.warnings.iter().map(|w| named(w.to_string())).collect(),
            draft: read.draft,
            name: name.to_string(),
            overrides,
            maps: WeaveMaps::new(&weave),
            weave,
            sett_warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_example_draws_and_its_fabric_shows_its_colours() {
        let d = WebDraft::example();
        let svg = d.draft_svg(false).unwrap();
        assert!(svg.starts_with("<?xml") && svg.contains(">10</text>"));
        let cells = d.drawdown_colors(false);
        assert_eq!(cells.len(), d.ends() * d.picks() * 3);
        let [w, _] = d.repeat_mm()[..] else { panic!() };
        let px = d.fabric_rgba(64, 64, w / 64.0, false);
        assert_eq!(px.len(), 64 * 64 * 4);
        assert!(
            px.chunks(4).any(|p| p[0] > 150 && p[2] < 100),
            "red ends show"
        );
    }

    #[test]
    fn the_cloth_exports_its_tables_and_evaluates_as_the_crate() {
        let d = WebDraft::example();
        let c = WebCloth::new(&d).unwrap();
        assert_eq!(c.drawdown_up().len(), d.ends() * d.picks());
        assert_eq!(c.shape().len(), 16);
        let dirs = [0.3, 0.1, 0.95, -0.2, 0.4, 0.89];
        let rgb = c.eval_distant(false, 1.0, 1.0, 10.0, &dirs);
        assert_eq!(rgb.len(), 3);
        assert!(rgb.iter().all(|v| v.is_finite() && *v > 0.0));
        assert_eq!(c.eval_blend(false, 1.0, 1.0, 10.0, &dirs), rgb);
    }

    #[test]
    fn the_bake_has_every_map_of_both_faces() {
        let c = WebCloth::new(&WebDraft::example()).unwrap();
        let b = c.bake(32);
        assert_eq!((b.width(), b.height()), (32, 32));
        let names: Vec<String> = (0..b.count()).map(|k| b.name(k)).collect();
        for want in [
            "front-basecolor",
            "front-normal",
            "back-roughness",
            "back-transmission",
        ] {
            assert!(names.iter().any(|n| n == want), "{names:?}");
        }
        assert!((0..b.count()).all(|k| b.rgba(k).len() == 32 * 32 * 4));
    }

    #[test]
    fn a_still_renders_in_passes() {
        let d = WebDraft::example();
        let s = 100.0;
        let positions = [-s, -s, 0.0, s, -s, 0.0, s, s, 0.0, -s, s, 0.0];
        let normals = [0.0, 0.0, 1.0].repeat(4);
        let uvs = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let light = [0.3, -0.3, 0.9, 2.0, 2.0, 2.0, 0.2, 0.2, 0.2, 0.0, 0.0, 0.0];
        let mut still = WebStill::new(
            &d,
            &positions,
            &normals,
            &uvs,
            &[0, 1, 2, 0, 2, 3],
            200.0,
            &[0.0, -150.0, 250.0],
            &[0.0, 0.0, 0.0],
            35.0,
            32,
            24,
            &light,
        )
        .unwrap();
        assert_eq!(still.pass(), 1);
        assert_eq!(still.pass(), 2);
        let px = still.rgba(1.0);
        assert_eq!(px.len(), 32 * 24 * 4);
        let lum: Vec<f32> = px.chunks(4).map(|p| f32::from(p[1])).collect();
        let mean = lum.iter().sum::<f32>() / lum.len() as f32;
        assert!(mean > 20.0, "the cloth is lit: {mean}");
        assert!(still.noise().is_finite());
    }

    #[test]
    fn a_broken_draft_names_its_line_and_the_sett_can_change() {
        let bad = include_str!("../../../tests/fixtures/bad/not_a_number.wif");
        let err = WebDraft::read(bad, "bad.wif").err().unwrap();
        assert!(err.contains("bad.wif") && err.contains(":4:"), "{err}");
        let mut d = WebDraft::example();
        let before = d.repeat_mm()[0];
        d.set_sett(10.0, 10.0);
        assert!((d.repeat_mm()[0] - d.ends() as f32 * 2.54).abs() < 0.01);
        assert!(d.repeat_mm()[0] > before);
        assert!(d.sett_text().starts_with("10 epi"), "{}", d.sett_text());
    }
}
