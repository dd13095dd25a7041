//! The weaver's draft as weaving programs draw it, in PNG or SVG.
//!
//! ```text
//!  title, the loom, the sett, the repeats
//!                     10        20           1 2 3 4   (end and treadle numbers)
//!  ⌊repeat⌋ ⌊repeat⌋                                   (repeat marks)
//!  warp colours
//!  threading (shaft 1 nearest the drawdown)  tie-up     4
//!                                                      1   (shaft numbers)
//!  drawdown (pick 1 nearest the threading,   treadling   weft     1
//!  in the threads' colours)                  or lift plan colours 10 (pick numbers)
//! ```
//!
//! - **Layout.** [`Layout`] puts the threading at the top (pick 1 at the top, as in North
//!   American programs) or the bottom (pick 1 at the bottom, as in Scandinavian drafts), the
//!   tie-up on the right or the left, and end 1 on the left or the right, the options weaving
//!   programs offer. Shaft 1 and treadle 1 always stand nearest the drawdown.
//! - **Numbers** every 4 or 10 threads (`number_every`; wider apart where the cells are too
//!   small for them), with the grid drawn bold at the same threads, and every shaft and treadle
//!   numbered where the cells leave room.
//! - **Repeats.** The shortest period of the threading and of the treadling (or lift plan) is
//!   found, and each repeat is bracketed beside the numbers and named in the header.
//! - **A sinking shed** (`Rising Shed=false`) draws its tie-up hollow, unlike a rising shed's
//!   filled marks, and the header says which it is.
//! - **Proportional cells.** With `Cells::Proportional`, or by default when a thick-and-thin
//!   sett gives threads of different spacing, each end and pick is as wide as its spacing, at
//!   one scale for both, so the drawdown has the cloth's proportions.
//! - **Long drafts stay legible.** Cells are at least [`MIN_LEGIBLE_CELL`] pixels when chosen
//!   automatically; a drawing larger than [`PAGE_PIXELS`] on a side is cut into pages that each
//!   repeat the threading and tie-up of their ends and picks, and name their range. The pages
//!   together are refused past the caller's cap (`max_pixels`; the `drawloom` command's is its
//!   `DRAWING_PIXELS` limit) before anything is allocated.
//!
//! `--back` draws the draft of the back of the cloth as the weaver sees it after turning the
//! cloth over left to right: ends in mirror order, every crossing showing the other thread,
//! and the tie-up (or lift plan) inverted, which is the draft that weaves that face up.

use std::ops::Range;

use drawloom_weave::{Side, Weave};
use drawloom_wif::{Draft, Lifting};

use crate::canvas::{Anchor, Canvas};
use crate::font;

/// The drawing's background.
pub const PAPER: [u8; 3] = [255, 255, 255];
const GRID: [u8; 3] = [190, 190, 190];
const GRID_BOLD: [u8; 3] = [90, 90, 90];
const INK: [u8; 3] = [24, 24, 24];
const LABEL: [u8; 3] = [60, 60, 60];
const REPEAT: [u8; 3] = [196, 56, 40];

/// The smallest cell, in pixels, an automatic size goes down to while the drawing fits.
pub const MIN_LEGIBLE_CELL: usize = 6;
/// The longest side of one page, in pixels.
pub const PAGE_PIXELS: usize = 4096;
/// Empty pixels round the drawing.
const MARGIN: usize = 8;
/// The most characters of the title shown.
const TITLE_CHARS: usize = 80;

/// Which way one side of the draft goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vertical {
    /// Above the drawdown.
    Top,
    /// Below the drawdown.
    Bottom,
}

/// Which way one side of the draft goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Horizontal {
    /// At the left.
    Left,
    /// At the right.
    Right,
}

/// Where the draft's parts stand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The threading above the drawdown (pick 1 at the top) or below it (pick 1 at the bottom).
    pub threading: Vertical,
    /// The tie-up and treadling right or left of the drawdown.
    pub tie_up: Horizontal,
    /// End 1 at the left or the right of the threading.
    pub end_1: Horizontal,
}

impl Default for Layout {
    fn default() -> Layout {
        Layout {
            threading: Vertical::Top,
            tie_up: Horizontal::Right,
            end_1: Horizontal::Left,
        }
    }
}

/// How wide each end and pick is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Cells {
    /// Proportional when the draft's threads differ in spacing, square otherwise.
    #[default]
    Auto,
    /// Every cell square.
    Square,
    /// Each thread as wide as its spacing, at one scale for ends and picks.
    Proportional,
}

/// Options of the drawing.
#[derive(Clone, Debug)]
pub struct DraftStyle {
    /// Pixels per cell (a thread of mean spacing); `None` picks one that keeps the drawing
    /// legible and bounded.
    pub cell: Option<usize>,
    /// Draw the back of the cloth.
    pub side: Side,
    /// Where the parts stand.
    pub layout: Layout,
    /// How wide each end and pick is drawn.
    pub cells: Cells,
    /// Number every this many threads; `None`: every 10 on drafts of more than 40 threads,
    /// every 4 on smaller ones.
    pub number_every: Option<usize>,
    /// The first line of the header.
    pub title: String,
}

/// A drawing larger than the cap it was given, at the smallest cell tried.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "a drawing of {pixels} pixels in {pages} page(s) ({ends} ends × {picks} picks at {cell} px a \
     cell) is too large; give a smaller cell"
)]
pub struct TooLarge {
    /// Pixels of all the pages together.
    pub pixels: u64,
    /// Pages.
    pub pages: usize,
    /// The draft's ends.
    pub ends: usize,
    /// The draft's picks.
    pub picks: usize,
    /// Pixels a cell.
    pub cell: usize,
}

/// One page: the drawdown's display columns and rows it shows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Page {
    /// The drawdown's display columns on the page.
    pub cols: Range<usize>,
    /// The drawdown's display rows on the page.
    pub rows: Range<usize>,
    /// The page's width in pixels.
    pub width: usize,
    /// The page's height in pixels.
    pub height: usize,
}

/// A draft laid out: cell sizes, numbering and pages, ready to draw on any [`Canvas`].
pub struct Plan<'a> {
    draft: &'a Draft,
    weave: &'a Weave,
    style: &'a DraftStyle,
    /// Pixels per shaft, treadle and colour cell.
    cell: usize,
    grid: bool,
    /// Width of each display column of the drawdown, left to right.
    col_w: Vec<usize>,
    /// Height of each display row of the drawdown, top to bottom.
    row_h: Vec<usize>,
    end_step: usize,
    pick_step: usize,
    shaft_step: usize,
    treadle_step: usize,
    threading_repeat: Option<usize>,
    lifting_repeat: Option<usize>,
    lifting_cols: usize,
    header: Vec<(String, usize)>,
    pages: Vec<Page>,
}

/// The shortest `p` with `seq[i] == seq[i - p]` for every `i ≥ p`, if the sequence holds at
/// least two whole repeats of it (a prefix function, so linear in the length).
pub fn repeat_of<T: PartialEq>(seq: &[T]) -> Option<usize> {
    let n = seq.len();
    if n < 2 {
        return None;
    }
    let mut pi = vec![0usize; n];
    for i in 1..n {
        let mut k = pi[i - 1];
        while k > 0 && seq[i] != seq[k] {
            k = pi[k - 1];
        }
        if seq[i] == seq[k] {
            k += 1;
        }
        pi[i] = k;
    }
    let p = n - pi[n - 1];
    (2 * p <= n).then_some(p)
}

/// The smallest of `base`, 2·`base`, 5·`base`, 10·`base`, … whose span of `size` pixels per
/// thread holds `need` pixels.
fn step_for(base: usize, size: f32, need: usize) -> usize {
    let base = base.max(1);
    let mut decade = 1usize;
    loop {
        for m in [1, 2, 5] {
            let step = base * m * decade;
            if step as f32 * size >= need as f32 || step >= 1 << 20 {
                return step;
            }
        }
        decade *= 10;
    }
}

/// Prefix sums: `starts[k]` is the offset of element `k`, and the last entry the total.
fn offsets(sizes: &[usize]) -> Vec<usize> {
    let mut out = Vec::with_capacity(sizes.len() + 1);
    let mut at = 0;
    out.push(0);
    for s in sizes {
        at += s;
        out.push(at);
    }
    out
}

/// Where one page's parts stand, in pixels.
struct Geometry {
    /// Left of the tie-up, treadling or lift plan.
    side_x: usize,
    /// Left of the weft colours.
    weft_x: usize,
    /// Left of the band of pick and shaft numbers.
    band_x: usize,
    /// Top of the band of end and treadle numbers.
    band_y: usize,
    /// Top of the warp colours.
    warp_y: usize,
    /// Top of the threading and tie-up.
    thr_y: usize,
    /// The drawdown's column boundaries, left to right (one more than its columns).
    xs: Vec<usize>,
    /// The drawdown's row boundaries, top to bottom.
    ys: Vec<usize>,
}

/// A cell's fill.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fill {
    Blank,
    Solid([u8; 3]),
    /// Ink round the edge, paper inside: a sinking shed's tie-up.
    Hollow,
}

impl<'a> Plan<'a> {
    /// Lay out `draft` (woven as `weave`). A drawing whose pages together pass `max_pixels` is
    /// refused before anything is drawn.
    pub fn new(
        draft: &'a Draft,
        weave: &'a Weave,
        style: &'a DraftStyle,
        max_pixels: u64,
    ) -> Result<Plan<'a>, TooLarge> {
        let (ends, picks) = (weave.ends(), weave.picks());
        let shafts = draft.shafts as usize;
        let lifting_cols = match draft.lifting {
            Lifting::TieupTreadling => draft.treadles as usize,
            Lifting::Liftplan => shafts,
        };
        let spacing_varies = |t: &[drawloom_weave::Thread]| {
            let (lo, hi) = t.iter().fold((f32::MAX, 0.0f32), |(lo, hi), t| {
                (lo.min(t.spacing_mm), hi.max(t.spacing_mm))
            });
            hi > lo * 1.01
        };
        let proportional = match style.cells {
            Cells::Square => false,
            Cells::Proportional => true,
            Cells::Auto => spacing_varies(&weave.warp) || spacing_varies(&weave.weft),
        };
        let threading_repeat = repeat_of(
            &(0..ends)
                .map(|i| draft.threading.get(i).unwrap_or(&[]))
                .collect::<Vec<_>>(),
        );
        let lifting_rows = match draft.lifting {
            Lifting::TieupTreadling => draft.treadling.as_ref(),
            Lifting::Liftplan => draft.liftplan.as_ref(),
        };
        let lifting_repeat = lifting_rows.and_then(|rows| {
            repeat_of(
                &(0..picks)
                    .map(|j| rows.get(j).unwrap_or(&[]))
                    .collect::<Vec<_>>(),
            )
        });
        let mut plan = Plan {
            draft,
            weave,
            style,
            cell: 1,
            grid: false,
            col_w: Vec::new(),
            row_h: Vec::new(),
            end_step: 1,
            pick_step: 1,
            shaft_step: 1,
            treadle_step: 1,
            threading_repeat,
            lifting_repeat,
            lifting_cols,
            header: Vec::new(),
            pages: Vec::new(),
        };
        let longest = (ends + lifting_cols + 3).max(picks + shafts + 3);
        let candidates: Vec<usize> = match style.cell {
            Some(c) => vec![c.max(1)],
            // From a size that fits about 1600 pixels, kept legible, then smaller only if the
            // pages together would pass the limit.
            None => {
                let first = (1600 / longest.max(1)).clamp(MIN_LEGIBLE_CELL, 16);
                (1..=first).rev().collect()
            }
        };
        let mut last_total = 0u64;
        for &c in &candidates {
            plan.lay_out(c, proportional);
            let total: u64 = plan
                .pages
                .iter()
                .map(|p| p.width as u64 * p.height as u64)
                .sum();
            last_total = total;
            if total <= max_pixels {
                return Ok(plan);
            }
        }
        Err(TooLarge {
            pixels: last_total,
            pages: plan.pages.len(),
            ends,
            picks,
            cell: plan.cell,
        })
    }

    /// The pages, in reading order (across, then down).
    pub fn pages(&self) -> &[Page] {
        &self.pages
    }

    fn ends_reversed(&self) -> bool {
        (self.style.layout.end_1 == Horizontal::Right) != (self.style.side == Side::Back)
    }

    /// The end (from 0) a display column shows.
    fn end_at(&self, col: usize) -> usize {
        if self.ends_reversed() {
            self.weave.ends() - 1 - col
        } else {
            col
        }
    }

    /// The pick (from 0) a display row shows.
    fn pick_at(&self, row: usize) -> usize {
        match self.style.layout.threading {
            Vertical::Top => row,
            Vertical::Bottom => self.weave.picks() - 1 - row,
        }
    }

    fn shafts(&self) -> usize {
        self.draft.shafts as usize
    }

    /// Height of the band of end and treadle numbers, with its repeat marks.
    fn number_band_h(&self) -> usize {
        font::GLYPH_H + 2 + 5 + 3
    }

    /// Width of the band of pick and shaft numbers, with its repeat marks.
    fn number_band_w(&self) -> usize {
        let widest = self.weave.picks().max(self.shafts()).max(1);
        3 + 5 + 3 + font::width(&widest.to_string(), 1) + 2
    }

    fn header_h(&self) -> usize {
        self.header
            .iter()
            .map(|(_, s)| font::height(*s) + 4)
            .sum::<usize>()
            + 2
    }

    /// Pixels across everything but the drawdown.
    fn fixed_w(&self) -> usize {
        let c = self.cell;
        2 * MARGIN + c + self.lifting_cols * c + c + c + self.number_band_w() + 1
    }

    /// Pixels down everything but the drawdown.
    fn fixed_h(&self) -> usize {
        let c = self.cell;
        2 * MARGIN + self.header_h() + self.number_band_h() + c + c + self.shafts() * c + c + 1
    }

    fn lay_out(&mut self, c: usize, proportional: bool) {
        let (ends, picks) = (self.weave.ends(), self.weave.picks());
        self.cell = c;
        self.grid = c >= 5;
        let min_w = if self.grid { 3 } else { 1 };
        let mean = self
            .weave
            .warp
            .iter()
            .chain(&self.weave.weft)
            .map(|t| t.spacing_mm)
            .sum::<f32>()
            / (ends + picks).max(1) as f32;
        let size = |t: &drawloom_weave::Thread| {
            if proportional && mean > 0.0 {
                ((t.spacing_mm / mean * c as f32).round() as usize).max(min_w)
            } else {
                c
            }
        };
        self.col_w = (0..ends)
            .map(|col| size(&self.weave.warp[self.end_at(col)]))
            .collect();
        self.row_h = (0..picks)
            .map(|row| size(&self.weave.weft[self.pick_at(row)]))
            .collect();
        let mean_w = self.col_w.iter().sum::<usize>() as f32 / ends.max(1) as f32;
        let mean_h = self.row_h.iter().sum::<usize>() as f32 / picks.max(1) as f32;
        let base = self
            .style
            .number_every
            .unwrap_or(if ends.max(picks) > 40 { 10 } else { 4 });
        self.end_step = step_for(base, mean_w, font::width(&ends.to_string(), 1) + 4);
        self.pick_step = step_for(base, mean_h, font::GLYPH_H + 2);
        self.shaft_step = step_for(1, c as f32, font::GLYPH_H + 2);
        let widest_treadle = font::width(&self.lifting_cols.to_string(), 1);
        self.treadle_step = step_for(1, c as f32, widest_treadle + 4);
        self.header = self.header_lines(1);
        self.pages = self.paginate();
        if self.pages.len() > 1 {
            let n = self.pages.len();
            self.header = self.header_lines(n);
            self.pages = self.paginate();
        }
    }

    fn header_lines(&self, pages: usize) -> Vec<(String, usize)> {
        let d = self.draft;
        let title: String = if self.style.title.chars().count() > TITLE_CHARS {
            let mut t: String = self.style.title.chars().take(TITLE_CHARS - 1).collect();
            t.push('…');
            t
        } else {
            self.style.title.clone()
        };
        let title_scale = if self.cell >= 8 { 2 } else { 1 };
        let lifting = match d.lifting {
            Lifting::TieupTreadling => format!("{} treadles", d.treadles),
            Lifting::Liftplan => "lift plan".to_string(),
        };
        let shed = if d.rising_shed {
            "rising shed"
        } else {
            "sinking shed: the tie-up marks the shafts that sink (drawn hollow)"
        };
        let face = match self.style.side {
            Side::Front => "",
            Side::Back => " · back of the cloth",
        };
        let mut lines = vec![
            (title, title_scale),
            (
                format!(
                    "{} ends × {} picks · {} shafts · {lifting} · {}{face}",
                    self.weave.ends(),
                    self.weave.picks(),
                    d.shafts,
                    crate::sett_text(self.weave)
                ),
                1,
            ),
            (shed.to_string(), 1),
        ];
        let mut repeats = Vec::new();
        if let Some(p) = self.threading_repeat {
            repeats.push(format!("threading repeats every {p} ends"));
        }
        if let Some(p) = self.lifting_repeat {
            let what = match d.lifting {
                Lifting::TieupTreadling => "treadling",
                Lifting::Liftplan => "lift plan",
            };
            repeats.push(format!("{what} every {p} picks"));
        }
        if !repeats.is_empty() {
            lines.push((repeats.join(" · "), 1));
        }
        if pages > 1 {
            // Filled in per page by `draw`; here it only holds its line's room.
            lines.push((String::new(), 1));
        }
        lines
    }

    /// Cut the drawdown into pages no side of which passes [`PAGE_PIXELS`], breaking at
    /// numbered threads where it can.
    fn paginate(&self) -> Vec<Page> {
        let header_w = self
            .header
            .iter()
            .map(|(t, s)| font::width(t, *s))
            .max()
            .unwrap_or(0)
            .max(font::width(
                "page 99 of 99 · ends 99999–99999 · picks 99999–99999",
                1,
            ));
        let cuts = |sizes: &[usize], budget: usize, step: usize| -> Vec<Range<usize>> {
            let mut out = Vec::new();
            let mut start = 0;
            while start < sizes.len() {
                let (mut end, mut used) = (start, 0);
                while end < sizes.len() && (end == start || used + sizes[end] <= budget) {
                    used += sizes[end];
                    end += 1;
                }
                let n = end - start;
                if end < sizes.len() && n > step {
                    end = start + n / step * step;
                }
                out.push(start..end);
                start = end;
            }
            if out.is_empty() {
                out.push(0..0);
            }
            out
        };
        let budget_w = PAGE_PIXELS.saturating_sub(self.fixed_w()).max(1);
        let budget_h = PAGE_PIXELS.saturating_sub(self.fixed_h()).max(1);
        let col_pages = cuts(&self.col_w, budget_w, self.end_step);
        let row_pages = cuts(&self.row_h, budget_h, self.pick_step);
        let mut pages = Vec::new();
        for rows in &row_pages {
            for cols in &col_pages {
                let w: usize = self.col_w[cols.clone()].iter().sum();
                let h: usize = self.row_h[rows.clone()].iter().sum();
                pages.push(Page {
                    cols: cols.clone(),
                    rows: rows.clone(),
                    width: (self.fixed_w() + w).max(header_w + 2 * MARGIN),
                    height: self.fixed_h() + h,
                });
            }
        }
        pages
    }

    /// Where page `k`'s parts stand.
    fn geometry(&self, k: usize) -> Geometry {
        let page = &self.pages[k];
        let c = self.cell;
        let layout = self.style.layout;
        let (shafts, lc) = (self.shafts(), self.lifting_cols);
        let dd_w: usize = self.col_w[page.cols.clone()].iter().sum();
        let dd_h: usize = self.row_h[page.rows.clone()].iter().sum();
        let band_w = self.number_band_w();
        let (dd_x, side_x, weft_x, band_x) = match layout.tie_up {
            Horizontal::Right => {
                let dd_x = MARGIN;
                let side_x = dd_x + dd_w + c;
                let weft_x = side_x + lc * c + c;
                (dd_x, side_x, weft_x, weft_x + c)
            }
            Horizontal::Left => {
                let band_x = MARGIN;
                let weft_x = band_x + band_w;
                let side_x = weft_x + c + c;
                (side_x + lc * c + c, side_x, weft_x, band_x)
            }
        };
        let top = MARGIN + self.header_h();
        let band_h = self.number_band_h();
        let (band_y, warp_y, thr_y, dd_y) = match layout.threading {
            Vertical::Top => {
                let warp_y = top + band_h;
                let thr_y = warp_y + 2 * c;
                (top, warp_y, thr_y, thr_y + shafts * c + c)
            }
            Vertical::Bottom => {
                let dd_y = top;
                let thr_y = dd_y + dd_h + c;
                let warp_y = thr_y + shafts * c + c;
                (warp_y + c + 1, warp_y, thr_y, dd_y)
            }
        };
        Geometry {
            side_x,
            weft_x,
            band_x,
            band_y,
            warp_y,
            thr_y,
            xs: offsets(&self.col_w[page.cols.clone()])
                .iter()
                .map(|x| dd_x + x)
                .collect(),
            ys: offsets(&self.row_h[page.rows.clone()])
                .iter()
                .map(|y| dd_y + y)
                .collect(),
        }
    }

    /// Draw page `k` (from 0) of [`Plan::pages`] onto `canvas`, which is the page's size and
    /// already filled with paper.
    pub fn draw(&self, k: usize, canvas: &mut dyn Canvas) {
        let page = &self.pages[k];
        let c = self.cell;
        let layout = self.style.layout;
        let (shafts, lc) = (self.shafts(), self.lifting_cols);
        let back = self.style.side == Side::Back;
        let Geometry {
            side_x,
            weft_x,
            band_x,
            band_y,
            warp_y,
            thr_y,
            xs,
            ys,
            ..
        } = self.geometry(k);
        let band_w = self.number_band_w();

        // The header.
        let mut y = MARGIN;
        for (line, (text, scale)) in self.header.iter().enumerate() {
            let text = if line == self.header.len() - 1 && self.pages.len() > 1 {
                let (e0, e1) = self.true_range(page.cols.clone(), |col| self.end_at(col));
                let (p0, p1) = self.true_range(page.rows.clone(), |row| self.pick_at(row));
                format!(
                    "page {} of {} · ends {e0}–{e1} · picks {p0}–{p1}",
                    k + 1,
                    self.pages.len()
                )
            } else {
                text.clone()
            };
            let color = if line == 0 { INK } else { LABEL };
            canvas.text(MARGIN, y, &text, *scale, color, Anchor::Start);
            y += font::height(*scale) + 4;
        }

        let square = |origin: usize, n: usize| (0..=n).map(|k| origin + k * c).collect::<Vec<_>>();
        let shaft_row = |s: usize| match layout.threading {
            Vertical::Top => shafts - s,
            Vertical::Bottom => s - 1,
        };
        let treadle_col = |t: usize| match layout.tie_up {
            Horizontal::Right => t - 1,
            Horizontal::Left => lc - t,
        };
        // Their inverses: the shaft (from 1) a threading row shows, the treadle a column.
        let shaft_at = |row: usize| match layout.threading {
            Vertical::Top => shafts - row,
            Vertical::Bottom => row + 1,
        };
        let treadle_at = |col: usize| match layout.tie_up {
            Horizontal::Right => col + 1,
            Horizontal::Left => lc - col,
        };
        let bold_col = |k: usize| {
            let global = page.cols.start + k;
            let left = if self.ends_reversed() {
                self.weave.ends() - global
            } else {
                global
            };
            left % self.end_step == 0
        };
        let bold_row = |k: usize| {
            let global = page.rows.start + k;
            let above = match layout.threading {
                Vertical::Top => global,
                Vertical::Bottom => self.weave.picks() - global,
            };
            above % self.pick_step == 0
        };
        let never = |_: usize| false;

        // Warp colours and threading.
        let ends_on_page: Vec<usize> = page.cols.clone().map(|col| self.end_at(col)).collect();
        self.block(
            canvas,
            &xs,
            &square(warp_y, 1),
            &|col, _| Fill::Solid(self.weave.warp[ends_on_page[col]].rgb8.0),
            &bold_col,
            &never,
        );
        let thr_ys = square(thr_y, shafts);
        self.block(
            canvas,
            &xs,
            &thr_ys,
            &|col, row| {
                let s = shaft_at(row);
                let on = self
                    .draft
                    .threading
                    .get(ends_on_page[col])
                    .is_some_and(|t| t.contains(&(s as u32)));
                if on { Fill::Solid(INK) } else { Fill::Blank }
            },
            &bold_col,
            &never,
        );

        // Tie-up (or, for a lift plan, the identity that lift plans imply).
        let sinking = !self.draft.rising_shed && self.draft.lifting == Lifting::TieupTreadling;
        let side_xs = square(side_x, lc);
        self.block(
            canvas,
            &side_xs,
            &thr_ys,
            &|col, row| {
                let t = treadle_at(col);
                let s = shaft_at(row);
                let tied = match self.draft.lifting {
                    Lifting::TieupTreadling => self
                        .draft
                        .tieup
                        .get(t - 1)
                        .is_some_and(|r| r.contains(&(s as u32))),
                    Lifting::Liftplan => s == t,
                };
                let mark = tied != (back && self.draft.lifting == Lifting::TieupTreadling);
                match (mark, sinking) {
                    (false, _) => Fill::Blank,
                    (true, false) => Fill::Solid(INK),
                    (true, true) => Fill::Hollow,
                }
            },
            &never,
            &never,
        );

        // Drawdown, treadling or lift plan, weft colours.
        let picks_on_page: Vec<usize> = page.rows.clone().map(|row| self.pick_at(row)).collect();
        self.block(
            canvas,
            &xs,
            &ys,
            &|col, row| {
                let (i, j) = (ends_on_page[col], picks_on_page[row]);
                Fill::Solid(self.weave.top_rgb8(self.style.side, i, j).0)
            },
            &bold_col,
            &bold_row,
        );
        let lifting_rows = match self.draft.lifting {
            Lifting::TieupTreadling => self.draft.treadling.as_ref(),
            Lifting::Liftplan => self.draft.liftplan.as_ref(),
        };
        self.block(
            canvas,
            &side_xs,
            &ys,
            &|col, row| {
                let t = treadle_at(col);
                let pressed = lifting_rows
                    .and_then(|r| r.get(picks_on_page[row]))
                    .unwrap_or(&[]);
                let on = pressed.contains(&(t as u32));
                let mark = on != (back && self.draft.lifting == Lifting::Liftplan);
                if mark { Fill::Solid(INK) } else { Fill::Blank }
            },
            &never,
            &bold_row,
        );
        self.block(
            canvas,
            &square(weft_x, 1),
            &ys,
            &|_, row| Fill::Solid(self.weave.weft[picks_on_page[row]].rgb8.0),
            &never,
            &bold_row,
        );

        // Numbers. End and treadle numbers across the top band, pick and shaft numbers down
        // the side band, each skipped where it would touch the one before.
        let text_y = match layout.threading {
            Vertical::Top => band_y,
            Vertical::Bottom => band_y + 5 + 3,
        };
        let bracket_y = match layout.threading {
            Vertical::Top => band_y + font::GLYPH_H + 2,
            Vertical::Bottom => band_y + 1,
        };
        // Numbered from thread 1 outward, so that thread 1's number is never the one left out.
        let mut ends_numbered = numbered(&ends_on_page, &xs, self.end_step);
        ends_numbered.sort_by_key(|(x, _)| {
            if self.ends_reversed() {
                usize::MAX - x
            } else {
                *x
            }
        });
        numbers_across(canvas, &ends_numbered, text_y);
        let treadles: Vec<(usize, String)> = (1..=lc)
            .filter(|t| *t == 1 || t % self.treadle_step == 0)
            .map(|t| (side_x + treadle_col(t) * c + c / 2, t.to_string()))
            .collect();
        numbers_across(canvas, &treadles, text_y);
        let (side_anchor, side_text_x) = match layout.tie_up {
            Horizontal::Right => (Anchor::Start, band_x + 3 + 5 + 3),
            Horizontal::Left => (Anchor::End, band_x + band_w - (3 + 5 + 3)),
        };
        let bracket_x = match layout.tie_up {
            Horizontal::Right => band_x + 3,
            Horizontal::Left => band_x + band_w - 3 - 5,
        };
        let mut picks_numbered = numbered(&picks_on_page, &ys, self.pick_step);
        if layout.threading == Vertical::Bottom {
            picks_numbered.reverse();
        }
        numbers_down(canvas, &picks_numbered, side_text_x, side_anchor);
        let shaft_numbers: Vec<(usize, String)> = (1..=shafts)
            .filter(|s| *s == 1 || s % self.shaft_step == 0)
            .map(|s| (thr_y + shaft_row(s) * c + c / 2, s.to_string()))
            .collect();
        numbers_down(canvas, &shaft_numbers, side_text_x, side_anchor);

        // Repeat marks: a bracket under each repeat of the threading, beside each repeat of
        // the treadling.
        if let Some(p) = self.threading_repeat {
            for (col_a, col_b) in self.repeat_spans(&ends_on_page, p) {
                let (x0, x1) = (xs[col_a] + 2, xs[col_b + 1].saturating_sub(2));
                bracket(canvas, x0, x1, bracket_y, true);
            }
        }
        if let Some(p) = self.lifting_repeat {
            for (row_a, row_b) in self.repeat_spans(&picks_on_page, p) {
                let (y0, y1) = (ys[row_a] + 2, ys[row_b + 1].saturating_sub(2));
                bracket(canvas, y0, y1, bracket_x, false);
            }
        }
    }

    /// The display spans (first and last index on the page) of each repeat of period `p`,
    /// given the threads (from 0) the page shows in display order.
    fn repeat_spans(&self, threads: &[usize], p: usize) -> Vec<(usize, usize)> {
        let mut spans: Vec<(usize, usize, usize)> = Vec::new();
        for (k, &t) in threads.iter().enumerate() {
            let r = t / p;
            match spans.last_mut() {
                Some((rep, _, last)) if *rep == r => *last = k,
                _ => spans.push((r, k, k)),
            }
        }
        spans.into_iter().map(|(_, a, b)| (a, b)).collect()
    }

    /// The first and last thread (numbered from 1) among display indices `range`.
    fn true_range(&self, range: Range<usize>, at: impl Fn(usize) -> usize) -> (usize, usize) {
        let (mut lo, mut hi) = (usize::MAX, 0);
        for k in range {
            let t = at(k) + 1;
            lo = lo.min(t);
            hi = hi.max(t);
        }
        if lo == usize::MAX { (0, 0) } else { (lo, hi) }
    }

    /// Fill a block of cells bounded by `xs` and `ys` (one more boundary than cells), runs of
    /// one colour as one rectangle, then its grid, bold where `bold_x` and `bold_y` say.
    fn block(
        &self,
        canvas: &mut dyn Canvas,
        xs: &[usize],
        ys: &[usize],
        fill: &dyn Fn(usize, usize) -> Fill,
        bold_x: &dyn Fn(usize) -> bool,
        bold_y: &dyn Fn(usize) -> bool,
    ) {
        let (nx, ny) = (xs.len() - 1, ys.len() - 1);
        let mut hollow = Vec::new();
        for row in 0..ny {
            let (y, h) = (ys[row], ys[row + 1] - ys[row]);
            let mut col = 0;
            while col < nx {
                let f = fill(col, row);
                let mut end = col + 1;
                while end < nx && fill(end, row) == f {
                    end += 1;
                }
                match f {
                    Fill::Blank => {}
                    Fill::Solid(rgb) => canvas.rect(xs[col], y, xs[end] - xs[col], h, rgb),
                    Fill::Hollow => {
                        canvas.rect(xs[col], y, xs[end] - xs[col], h, INK);
                        hollow.extend((col..end).map(|k| (k, row)));
                    }
                }
                col = end;
            }
        }
        // A sinking shed's marks drawn hollow, as weaving programs draw its O against a
        // rising shed's filled X, so that the two never look alike.
        for (col, row) in hollow {
            let (w, h) = (xs[col + 1] - xs[col], ys[row + 1] - ys[row]);
            let inset = (w.min(h) / 4).max(1);
            if w > 2 * inset + 1 && h > 2 * inset + 1 {
                canvas.rect(
                    xs[col] + inset + 1,
                    ys[row] + inset + 1,
                    w - 2 * inset - 1,
                    h - 2 * inset - 1,
                    PAPER,
                );
            }
        }
        if !self.grid {
            return;
        }
        let (x0, x1, y0, y1) = (xs[0], xs[nx], ys[0], ys[ny]);
        for (k, &x) in xs.iter().enumerate() {
            let color = if bold_x(k) { GRID_BOLD } else { GRID };
            canvas.rect(x, y0, 1, y1 - y0 + 1, color);
        }
        for (k, &y) in ys.iter().enumerate() {
            let color = if bold_y(k) { GRID_BOLD } else { GRID };
            canvas.rect(x0, y, x1 - x0 + 1, 1, color);
        }
        // Bold lines cross plain ones: draw them again over the other direction's.
        for (k, &x) in xs.iter().enumerate() {
            if bold_x(k) {
                canvas.rect(x, y0, 1, y1 - y0 + 1, GRID_BOLD);
            }
        }
    }
}

/// The numbers of `threads` (from 0, in display order, bounded by `edges`) that are labelled:
/// thread 1 and every `step`-th, each at its centre.
fn numbered(threads: &[usize], edges: &[usize], step: usize) -> Vec<(usize, String)> {
    threads
        .iter()
        .enumerate()
        .filter(|&(_, &t)| t == 0 || (t + 1) % step == 0)
        .map(|(k, &t)| ((edges[k] + edges[k + 1]) / 2, (t + 1).to_string()))
        .collect()
}

/// Numbers centred on `(x, y)` for each `(x, text)`, in priority order, each left out where it
/// would come within two pixels of one already drawn.
fn numbers_across(canvas: &mut dyn Canvas, items: &[(usize, String)], y: usize) {
    let mut taken: Vec<(usize, usize)> = Vec::new();
    for (x, text) in items {
        let w = font::width(text, 1);
        let (a, b) = (x.saturating_sub(w / 2), x + w.div_ceil(2));
        if taken.iter().all(|&(l, r)| b + 2 < l || a > r + 2) {
            canvas.text(*x, y, text, 1, LABEL, Anchor::Middle);
            taken.push((a, b));
        }
    }
}

/// Numbers centred on row `y` for each `(y, text)`, at `x` anchored by `at`, in priority order,
/// each left out where it would come within two pixels of one already drawn.
fn numbers_down(canvas: &mut dyn Canvas, items: &[(usize, String)], x: usize, at: Anchor) {
    let mut taken: Vec<(usize, usize)> = Vec::new();
    for (y, text) in items {
        let top = y.saturating_sub(font::GLYPH_H / 2);
        let bottom = top + font::GLYPH_H;
        if taken.iter().all(|&(t, b)| bottom + 2 <= t || top >= b + 2) {
            canvas.text(x, top, text, 1, LABEL, at);
            taken.push((top, bottom));
        }
    }
}

/// A bracket from `a` to `b` along one axis at `at` across it: a line with a tick at each end,
/// opening towards the draft.
fn bracket(canvas: &mut dyn Canvas, a: usize, b: usize, at: usize, across: bool) {
    if b <= a {
        return;
    }
    if across {
        canvas.rect(a, at + 3, b - a + 1, 2, REPEAT);
        canvas.rect(a, at, 1, 5, REPEAT);
        canvas.rect(b, at, 1, 5, REPEAT);
    } else {
        canvas.rect(at, a, 2, b - a + 1, REPEAT);
        canvas.rect(at, a, 5, 1, REPEAT);
        canvas.rect(at, b, 5, 1, REPEAT);
    }
}

#[cfg(test)]
impl Plan<'_> {
    /// The display column of end `i` (from 0) on page `k`, if the page shows it.
    fn col_of(&self, k: usize, i: usize) -> Option<usize> {
        let cols = self.pages[k].cols.clone();
        cols.clone()
            .find(|&c| self.end_at(c) == i)
            .map(|c| c - cols.start)
    }

    fn row_of(&self, k: usize, j: usize) -> Option<usize> {
        let rows = self.pages[k].rows.clone();
        rows.clone()
            .find(|&r| self.pick_at(r) == j)
            .map(|r| r - rows.start)
    }

    /// The centre of the drawdown's cell of end `i` and pick `j` on page `k`.
    fn drawdown_centre(&self, k: usize, i: usize, j: usize) -> Option<(usize, usize)> {
        let g = self.geometry(k);
        let (col, row) = (self.col_of(k, i)?, self.row_of(k, j)?);
        Some((
            (g.xs[col] + g.xs[col + 1]) / 2,
            (g.ys[row] + g.ys[row + 1]) / 2,
        ))
    }

    /// The centre of the threading's cell of end `i` and shaft `s` (from 1).
    fn threading_centre(&self, k: usize, i: usize, s: usize) -> Option<(usize, usize)> {
        let g = self.geometry(k);
        let col = self.col_of(k, i)?;
        let row = match self.style.layout.threading {
            Vertical::Top => self.shafts() - s,
            Vertical::Bottom => s - 1,
        };
        Some((
            (g.xs[col] + g.xs[col + 1]) / 2,
            g.thr_y + row * self.cell + self.cell / 2,
        ))
    }

    /// The top-left corner of the tie-up's cell of treadle `t` and shaft `s` (both from 1).
    fn tie_up_corner(&self, k: usize, t: usize, s: usize) -> (usize, usize) {
        let g = self.geometry(k);
        let col = match self.style.layout.tie_up {
            Horizontal::Right => t - 1,
            Horizontal::Left => self.lifting_cols - t,
        };
        let row = match self.style.layout.threading {
            Vertical::Top => self.shafts() - s,
            Vertical::Bottom => s - 1,
        };
        (g.side_x + col * self.cell, g.thr_y + row * self.cell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Raster as Image;

    fn read(wif: &str) -> (Draft, Weave) {
        let draft = drawloom_wif::read_str(wif, &drawloom_wif::Limits::default())
            .unwrap()
            .draft;
        let weave = Weave::from_draft(&draft, &drawloom_weave::WeaveOptions::default());
        (draft, weave)
    }

    fn style(cell: usize, side: Side, layout: Layout) -> DraftStyle {
        DraftStyle {
            cell: Some(cell),
            side,
            layout,
            cells: Cells::Auto,
            number_every: None,
            title: "test".into(),
        }
    }

    fn page(plan: &Plan, k: usize) -> Image {
        let p = &plan.pages()[k];
        let mut img = Image::new(p.width, p.height, PAPER);
        plan.draw(k, &mut img);
        img
    }

    fn layouts() -> Vec<Layout> {
        let mut out = Vec::new();
        for threading in [Vertical::Top, Vertical::Bottom] {
            for tie_up in [Horizontal::Right, Horizontal::Left] {
                for end_1 in [Horizontal::Left, Horizontal::Right] {
                    out.push(Layout {
                        threading,
                        tie_up,
                        end_1,
                    });
                }
            }
        }
        out
    }

    #[test]
    fn repeats_are_the_shortest_period_with_two_whole_repeats() {
        assert_eq!(repeat_of(&[1, 2, 3, 1, 2, 3, 1]), Some(3));
        assert_eq!(repeat_of(&[1, 2, 3, 2, 1, 2, 3, 2]), Some(4));
        assert_eq!(repeat_of(&[1, 1, 1]), Some(1));
        assert_eq!(repeat_of(&[1, 2, 3, 4, 1, 2]), None);
        assert_eq!(repeat_of::<u8>(&[]), None);
    }

    /// In every layout, front and back, each drawdown cell shows the thread on top in its
    /// colour, and each threading cell is inked where the end is threaded on that shaft, with
    /// shaft 1 nearest the drawdown.
    #[test]
    fn every_layout_draws_each_cell_where_it_belongs() {
        let (draft, weave) = read(include_str!("../../drawloom/src/drafts/snowflake.wif"));
        for layout in layouts() {
            for side in [Side::Front, Side::Back] {
                let st = style(8, side, layout);
                let plan = Plan::new(&draft, &weave, &st, u64::MAX).unwrap();
                assert_eq!(plan.pages().len(), 1);
                let img = page(&plan, 0);
                let at = |(x, y): (usize, usize)| img.pixels[y * img.width + x];
                for j in 0..weave.picks() {
                    for i in 0..weave.ends() {
                        let want = weave.top_rgb8(side, i, j).0;
                        let got = at(plan.drawdown_centre(0, i, j).unwrap());
                        assert_eq!(got, want, "{layout:?} {side:?} end {i} pick {j}");
                    }
                }
                for i in 0..weave.ends() {
                    for s in 1..=draft.shafts as usize {
                        let on = draft.threading[i].contains(&(s as u32));
                        let got = at(plan.threading_centre(0, i, s).unwrap());
                        assert_eq!(got == INK, on, "{layout:?} end {i} shaft {s}");
                    }
                }
                // Shaft 1 is the threading row nearest the drawdown.
                let g = plan.geometry(0);
                let (_, y1) = plan.threading_centre(0, 0, 1).unwrap();
                let (_, yn) = plan.threading_centre(0, 0, draft.shafts as usize).unwrap();
                let dd_mid = (g.ys[0] + g.ys[g.ys.len() - 1]) / 2;
                assert!(y1.abs_diff(dd_mid) < yn.abs_diff(dd_mid), "{layout:?}");
            }
        }
    }

    /// A sinking shed's tie-up is drawn hollow, a rising shed's filled: the two never look
    /// alike, and the header says which.
    #[test]
    fn a_sinking_tie_up_looks_unlike_a_rising_one() {
        let sinking = include_str!("../../../tests/fixtures/sinking.wif");
        let rising = sinking.replace("Rising Shed=false", "Rising Shed=true");
        for (text, hollow) in [(sinking, true), (rising.as_str(), false)] {
            let (draft, weave) = read(text);
            let st = style(12, Side::Front, Layout::default());
            let plan = Plan::new(&draft, &weave, &st, u64::MAX).unwrap();
            let img = page(&plan, 0);
            let (t, s) = (1..=draft.treadles as usize)
                .flat_map(|t| (1..=draft.shafts as usize).map(move |s| (t, s)))
                .find(|&(t, s)| {
                    draft
                        .tieup
                        .get(t - 1)
                        .is_some_and(|r| r.contains(&(s as u32)))
                })
                .unwrap();
            let (x, y) = plan.tie_up_corner(0, t, s);
            let at = |x: usize, y: usize| img.pixels[y * img.width + x];
            assert_eq!(at(x + 2, y + 2), INK);
            assert_eq!(at(x + 6, y + 6) == PAPER, hollow, "hollow {hollow}");
            let said = plan
                .header
                .iter()
                .any(|(l, _)| l.starts_with("sinking shed"));
            assert_eq!(said, hollow);
        }
    }

    /// A thick-and-thin sett draws each thread as wide as its spacing; `Cells::Square`
    /// draws them all alike.
    #[test]
    fn a_thick_and_thin_sett_draws_proportional_cells() {
        let (draft, weave) = read(include_str!("../../../tests/fixtures/thick_thin.wif"));
        let st = style(8, Side::Front, Layout::default());
        let plan = Plan::new(&draft, &weave, &st, u64::MAX).unwrap();
        // Ends 1–4 are 2.5 mm apart, ends 5–8 1 mm.
        let ratio = plan.col_w[0] as f32 / plan.col_w[4] as f32;
        assert!((ratio - 2.5).abs() < 0.35, "{:?}", &plan.col_w[..8]);
        let ratio = plan.row_h[0] as f32 / plan.row_h[8] as f32;
        assert!((ratio - 2.5).abs() < 0.35, "{:?}", &plan.row_h[..10]);
        let square = DraftStyle {
            cells: Cells::Square,
            ..st.clone()
        };
        let plan = Plan::new(&draft, &weave, &square, u64::MAX).unwrap();
        assert!(plan.col_w.iter().chain(&plan.row_h).all(|&w| w == 8));
    }

    /// A long draft is cut into pages, none past the page size, that show every end and pick
    /// exactly once and say which they show.
    #[test]
    fn a_long_draft_is_cut_into_pages_that_cover_it_once() {
        let mut draft = Draft::new(40, 1500, 4);
        draft.threading = (0..40).map(|i| [(i % 4 + 1) as u32]).collect();
        draft.liftplan = Some((0..1500).map(|j| [(j % 4 + 1) as u32]).collect());
        let weave = Weave::from_draft(&draft, &drawloom_weave::WeaveOptions::default());
        let st = DraftStyle {
            cell: None,
            ..style(1, Side::Front, Layout::default())
        };
        let plan = Plan::new(&draft, &weave, &st, u64::MAX).unwrap();
        assert!(plan.cell >= MIN_LEGIBLE_CELL);
        let pages = plan.pages();
        assert!(pages.len() >= 2, "{}", pages.len());
        let mut seen = vec![0; 1500];
        for p in pages {
            assert!(p.width <= PAGE_PIXELS && p.height <= PAGE_PIXELS, "{p:?}");
            assert_eq!(p.cols, 0..40);
            for r in p.rows.clone() {
                seen[r] += 1;
            }
            // Pages break at numbered picks.
            assert!(p.rows.start % plan.pick_step == 0, "{p:?}");
        }
        assert!(seen.iter().all(|&n| n == 1));
        let mut svg = crate::canvas::Svg::new(pages[1].width, pages[1].height, PAPER);
        plan.draw(1, &mut svg);
        let doc = svg.finish();
        let first = pages[1].rows.start + 1;
        assert!(doc.contains(&format!("picks {first}–")), "page header");
    }

    /// The SVG carries the numbers as text: ends every 10, shafts and treadles, picks.
    #[test]
    fn the_svg_numbers_threads_shafts_and_treadles() {
        let (draft, weave) = read(include_str!("../../drawloom/src/drafts/snowflake.wif"));
        let st = style(12, Side::Front, Layout::default());
        let plan = Plan::new(&draft, &weave, &st, u64::MAX).unwrap();
        let mut svg = crate::canvas::Svg::new(plan.pages()[0].width, plan.pages()[0].height, PAPER);
        plan.draw(0, &mut svg);
        let doc = svg.finish();
        let texts: Vec<&str> = doc
            .split("</text>")
            .filter_map(|t| t.rsplit('>').next())
            .collect();
        for n in ["1", "10", "20", "50", "8"] {
            assert!(texts.contains(&n), "no {n} in {texts:?}");
        }
        // Shafts 1–8 and treadles 1–8 at 12 px a cell: each number twice (shaft and
        // treadle), besides any end or pick it names.
        for n in 2..=7 {
            let count = texts.iter().filter(|t| **t == n.to_string()).count();
            assert!(count >= 2, "{n}: {count}");
        }
        assert!(
            texts
                .iter()
                .any(|t| t.contains("threading repeats every 14 ends"))
        );
    }
}
