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
            side: if back { Side::Back } else { Side::Front },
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
        let side = if back { Side::Back } else { Side::Front };
        let w = &self.weave;
        let mut out = Vec::with_capacity(w.ends() * w.picks() * 3);
        for j in 0..w.picks() {
            for i in 0..w.ends() {
                let c = if w.warp_on_top(side, i, j) {
                    w.warp[i].rgb8.0
                } else {
                    w.weft[j].rgb8.0
                };
                out.extend_from_slice(&c);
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
        let side = if back { Side::Back } else { Side::Front };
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
            .distant(side_of(back), x, y, Footprint::round(radius_mm));
        eval_pairs(dirs, |wo, wi| d.eval(wo, wi))
    }

    /// The close-up model at `(x, y)` mm, as [`WebCloth::eval_distant`].
    pub fn eval_close_up(&self, back: bool, x: f32, y: f32, dirs: &[f32]) -> Vec<f32> {
        let c = self.material.close_up(side_of(back), x, y);
        eval_pairs(dirs, |wo, wi| c.eval(wo, wi))
    }

    /// The blended model for a round footprint of `radius_mm`, as [`WebCloth::eval_distant`].
    pub fn eval_blend(&self, back: bool, x: f32, y: f32, radius_mm: f32, dirs: &[f32]) -> Vec<f32> {
        let b = self
            .material
            .bsdf(side_of(back), x, y, Footprint::round(radius_mm));
        eval_pairs(dirs, |wo, wi| b.eval(wo, wi))
    }

    /// The distant model's weight in the blend for a footprint of `radius_mm`.
    pub fn far_weight(&self, radius_mm: f32) -> f32 {
        self.material.far_weight(radius_mm)
    }
}

fn side_of(back: bool) -> Side {
    if back { Side::Back } else { Side::Front }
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
