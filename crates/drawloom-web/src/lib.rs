//! drawloom in the browser (`web/`): the WIF reader with its line-numbered warnings and errors,
//! the draft as `drawloom draft` draws it (SVG), and the fabric view at true scale, compiled to
//! WebAssembly through wasm-bindgen (`web/build.sh`).
//!
//! The same functions run natively, so `cargo test` checks them without a browser.

use drawloom_draw::draft::{Cells, DraftStyle, Layout, PAPER, Plan};
use drawloom_weave::{SettOverrides, Side, Weave, WeaveMaps};
use drawloom_wif::{Draft, Limits};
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
