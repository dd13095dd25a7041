//! The weaver's draft as weaving programs draw it.
//!
//! ```text
//!  warp colours
//!  threading (shaft 1 at the bottom)        tie-up
//!  drawdown (pick 1 at the top,             treadling   weft
//!  end 1 at the left, in thread colours)    or lift plan colours
//! ```
//!
//! `--back` draws the draft of the back of the cloth as the weaver sees it after turning the
//! cloth over left to right: ends in mirror order, every crossing showing the other thread,
//! and the tie-up (or lift plan) inverted, which is the draft that weaves that face up.

use drawloom_weave::{Side, Weave};
use drawloom_wif::{Draft, Lifting};

use crate::output::Image;

const PAPER: [u8; 3] = [255, 255, 255];
const GRID: [u8; 3] = [190, 190, 190];
const INK: [u8; 3] = [24, 24, 24];

/// Options of the drawing.
pub struct DraftStyle {
    /// Pixels per cell; `None` picks one that keeps the image legible and bounded.
    pub cell: Option<usize>,
    /// Draw the back of the cloth.
    pub side: Side,
}

/// The cell size that fits `cells_w × cells_h` cells into about 1600 pixels, 2 to 16 each
/// (1 for drafts too large for 2).
pub fn auto_cell(cells_w: usize, cells_h: usize) -> usize {
    let longest = cells_w.max(cells_h).max(1);
    (1600 / longest).clamp(1, 16)
}

/// Draw `draft` (woven as `weave`). A drawing of more than
/// [`drawloom_render::limits::DRAWING_PIXELS`] is refused before it is allocated.
pub fn draw(draft: &Draft, weave: &Weave, style: &DraftStyle) -> anyhow::Result<Image> {
    let ends = weave.ends();
    let picks = weave.picks();
    let shafts = draft.shafts as usize;
    let lifting_cols = match draft.lifting {
        Lifting::TieupTreadling => draft.treadles as usize,
        Lifting::Liftplan => shafts,
    };
    let cols = ends + 1 + lifting_cols + 1 + 1;
    let rows = 1 + 1 + shafts + 1 + picks;
    let c = style.cell.unwrap_or_else(|| auto_cell(cols, rows)).max(1);
    let (width, height) = (cols as u64 * c as u64, rows as u64 * c as u64);
    if let Err(e) = drawloom_render::limits::DRAWING_PIXELS.check(width * height) {
        return Err(anyhow::Error::new(e).context(format!(
            "a drawing of {width} × {height} pixels ({cols} × {rows} cells of {c} px) is too large; \
             give a smaller --cell"
        )));
    }
    let mut img = Image::new(cols * c, rows * c, PAPER);
    let grid = c >= 5;
    let back = style.side == Side::Back;
    let end_at = |col: usize| if back { ends - 1 - col } else { col };

    let cell = |img: &mut Image, col: usize, row: usize, color: Option<[u8; 3]>| {
        let (x, y) = (col * c, row * c);
        if grid {
            img.fill_rect(x, y, c, c, GRID);
            img.fill_rect(x + 1, y + 1, c - 1, c - 1, color.unwrap_or(PAPER));
        } else if let Some(color) = color {
            img.fill_rect(x, y, c, c, color);
        }
    };

    let threading_top = 2;
    let drawdown_top = 2 + shafts + 1;
    let side_left = ends + 1;
    // Warp colour bar and threading.
    for col in 0..ends {
        let i = end_at(col);
        cell(&mut img, col, 0, Some(weave.warp[i].rgb8.0));
        for s in 1..=shafts {
            let on = draft.threading[i].contains(&(s as u32));
            cell(&mut img, col, threading_top + shafts - s, on.then_some(INK));
        }
    }
    let sinking = !draft.rising_shed && draft.lifting == Lifting::TieupTreadling;
    // Tie-up (shafts × treadles) or, for a lift plan, the identity that lift plans imply.
    for s in 1..=shafts {
        for t in 1..=lifting_cols {
            let tied = match draft.lifting {
                Lifting::TieupTreadling => draft
                    .tieup
                    .get(t - 1)
                    .is_some_and(|row| row.contains(&(s as u32))),
                Lifting::Liftplan => s == t,
            };
            let mark = tied != (back && draft.lifting == Lifting::TieupTreadling);
            let (col, row) = (side_left + t - 1, threading_top + shafts - s);
            cell(&mut img, col, row, mark.then_some(INK));
            // A sinking shed's tie-up marks the shafts that sink: drawn hollow, as weaving
            // programs draw its O against a rising shed's filled X, so that the two never
            // look alike.
            if mark && sinking && c >= 4 {
                let inset = (c / 4).max(1);
                img.fill_rect(
                    col * c + inset + 1,
                    row * c + inset + 1,
                    c - 2 * inset - 1,
                    c - 2 * inset - 1,
                    PAPER,
                );
            }
        }
    }
    // Drawdown, treadling or lift plan, weft colours.
    for j in 0..picks {
        let row = drawdown_top + j;
        for col in 0..ends {
            let i = end_at(col);
            let color = if weave.warp_on_top(style.side, i, j) {
                weave.warp[i].rgb8.0
            } else {
                weave.weft[j].rgb8.0
            };
            cell(&mut img, col, row, Some(color));
        }
        let pressed: &[u32] = match draft.lifting {
            Lifting::TieupTreadling => draft
                .treadling
                .as_ref()
                .and_then(|t| t.get(j))
                .unwrap_or(&[]),
            Lifting::Liftplan => draft
                .liftplan
                .as_ref()
                .and_then(|l| l.get(j))
                .unwrap_or(&[]),
        };
        for t in 1..=lifting_cols {
            let on = pressed.contains(&(t as u32));
            let mark = on != (back && draft.lifting == Lifting::Liftplan);
            cell(&mut img, side_left + t - 1, row, mark.then_some(INK));
        }
        cell(
            &mut img,
            side_left + lifting_cols + 1,
            row,
            Some(weave.weft[j].rgb8.0),
        );
    }
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drawn(wif: &str) -> (Image, usize, Draft) {
        let draft = drawloom_wif::read_str(wif, &drawloom_wif::Limits::default())
            .unwrap()
            .draft;
        let weave = Weave::from_draft(&draft, &drawloom_weave::WeaveOptions::default());
        let style = DraftStyle {
            cell: Some(12),
            side: Side::Front,
        };
        (draw(&draft, &weave, &style).unwrap(), 12, draft)
    }

    /// A sinking shed's tie-up is drawn hollow, a rising shed's filled: the two never look
    /// alike.
    #[test]
    fn a_sinking_tie_up_looks_unlike_a_rising_one() {
        let sinking = include_str!("../../../tests/fixtures/sinking.wif");
        let rising = sinking.replace("Rising Shed=false", "Rising Shed=true");
        for (text, hollow) in [(sinking, true), (rising.as_str(), false)] {
            let (img, c, draft) = drawn(text);
            let (ends, shafts) = (draft.ends(), draft.shafts as usize);
            // The first tied cell of the tie-up: its centre and its edge.
            let (t, s) = (0..draft.treadles as usize)
                .flat_map(|t| (1..=shafts).map(move |s| (t, s)))
                .find(|&(t, s)| draft.tieup.get(t).is_some_and(|r| r.contains(&(s as u32))))
                .unwrap();
            let (col, row) = (ends + 1 + t, 2 + shafts - s);
            let at = |x: usize, y: usize| img.pixels[y * img.width + x];
            let centre = at(col * c + c / 2, row * c + c / 2);
            let edge = at(col * c + 2, row * c + 2);
            assert_eq!(edge, INK);
            assert_eq!(
                centre == PAPER,
                hollow,
                "hollow {hollow}: centre {centre:?}"
            );
        }
    }
}
