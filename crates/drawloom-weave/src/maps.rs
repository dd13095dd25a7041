//! [`WeaveMaps`]: the weave as area fractions per cell, their mip pyramid, and the point query.
//!
//! This is the paper's §4.1 (its grammar map, front and back colour maps and gaps map), stored
//! so that every view of it can be drawn and every coarser level is exact.
//!
//! ## Level 0
//!
//! One texel per cell (the paper's "one pixel per thread"). Cell `(i, j)` is the `s_i × s_j`
//! rectangle where end `i` crosses pick `j`. With `a = t_i/s_i` and `b = t_j/s_j` (thickness over
//! spacing), the front's area fractions are
//!
//! ```text
//! f_warp = a(1 − b) + ab·[end up]      f_weft = (1 − a)b + ab·[end down]      f_gap = (1 − a)(1 − b)
//! ```
//!
//! and the back swaps `[end up]` and `[end down]`. Each texel stores what averages linearly:
//! `f_warp`, `f_weft`, `f_gap` and the fraction-weighted colours `f_warp·c_warp`, `f_weft·c_weft`
//! (linear RGB); and, for the light that gets through a thread, the crossing fractions
//! `ab·[end up]`, `ab·[end down]` and `ab·c_warp⊙c_weft`, so that the BSDF knows what lies
//! beneath the thread seen (the paper's colour bleeding). The paper's maps are views: grammar `f_warp/(f_warp + f_weft)`, colour
//! `f_warp·c_warp + f_weft·c_weft`, gaps `f_gap`.
//!
//! ## The pyramid
//!
//! Level `k + 1` texel `(c, r)` covers level-`k` texels `2c, 2c + 1` × `2r, 2r + 1` (those that
//! exist: an odd size leaves the last texel of a row covering one), so level-`k` column `c`
//! covers level-0 columns `c·2^k … (c+1)·2^k − 1`, and one search at level 0 finds the texel at
//! every level. A texel's value is the **area-weighted** average of what it covers, with each
//! cell's physical area `s_i·s_j`: the area-weighted mean of every level is the mean of level 0,
//! for any sett, even or uneven, any size, down to one texel.
//!
//! ## Lookups
//!
//! [`WeaveMaps::lookup`] takes a point and a footprint radius in millimetres, picks the level
//! whose texels match the footprint's diameter, interpolates bilinearly in space (wrapping: the
//! pattern is periodic) and linearly between the two nearest levels. [`WeaveMaps::lookup_aniso`]
//! takes the footprint's two axes (ray differentials in fabric millimetres) and averages up to
//! eight trilinear probes along the longer one, at the level of the shorter.
//!
//! ## The point query
//!
//! [`WeaveMaps::query`] says what is at a point for the close-up model: the cell, the region
//! (two threads, one thread, a gap), the visible thread and its colour, the offset across the
//! thread in its own half-widths, the position along its float, the float's length in cells,
//! and whether the float dives under the crossing thread at its ends.

// Texels hold parallel arrays (channels, populations, segments) indexed together.
#![allow(clippy::needless_range_loop)]

use crate::fastmath::floor as fast_floor;
use crate::weave::{Side, Weave};

/// What one texel holds, for one side of the cloth. Everything here averages linearly.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Texel {
    /// Area fraction where the warp is seen.
    pub warp: f32,
    /// Area fraction where the weft is seen.
    pub weft: f32,
    /// Area fraction of open gap.
    pub gap: f32,
    /// `f_warp · c_warp`, linear RGB.
    pub warp_color: [f32; 3],
    /// `f_weft · c_weft`, linear RGB.
    pub weft_color: [f32; 3],
    /// Area fraction where the warp is seen lying over a pick (the rest of `warp` is the end
    /// beside a gap). Light through the warp there meets the pick beneath.
    pub warp_cross: f32,
    /// Area fraction where the weft is seen lying over an end.
    pub weft_cross: f32,
    /// `f_cross · c_warp ⊙ c_weft` over both kinds of crossing: the colour light takes through
    /// both threads (it commutes, so one sum serves either thread on top).
    pub cross_color: [f32; 3],
    /// `[warp, weft][segment]`: the area fraction where that population is seen in each
    /// segment of the yarn's shape, [`Segment`] order (rise, flat, dive, dip). Each row sums to
    /// `warp` or `weft`. The cloth model's distant view weighs its per-segment tables by these.
    pub classes: [[f32; SEGMENTS]; 2],
    /// `f_warp · c_weft`: the colour of the picks beside the warp seen, weighted by it. Where
    /// the weft lies higher it hides part of the warp at a slant (shot cloth), and what hides
    /// it has this colour.
    pub hider_color: [f32; 3],
}

/// How many [`Segment`]s there are.
pub const SEGMENTS: usize = 4;

/// The part of a thread's shape a point of it lies in, by half cells along the thread: a float
/// rises from under the crossing thread in the first half of its first cell, lies flat, and
/// dives in the second half of its last cell; a thread that is down in a cell is seen (beside
/// the crossing thread, over the gaps) in its dip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Segment {
    /// The half cell where a float comes up from under the last crossing thread.
    Rise = 0,
    /// The flat middle of a float.
    Flat = 1,
    /// The half cell where a float goes down under the next crossing thread.
    Dive = 2,
    /// A thread seen in a cell where it lies under the crossing thread.
    Dip = 3,
}

impl Texel {
    /// `self + w · other`, component by component.
    #[inline(always)]
    fn add_scaled(&mut self, other: &Texel, w: f32) {
        self.warp += w * other.warp;
        self.weft += w * other.weft;
        self.gap += w * other.gap;
        self.warp_cross += w * other.warp_cross;
        self.weft_cross += w * other.weft_cross;
        for p in 0..2 {
            for k in 0..SEGMENTS {
                self.classes[p][k] += w * other.classes[p][k];
            }
        }
        for k in 0..3 {
            self.warp_color[k] += w * other.warp_color[k];
            self.weft_color[k] += w * other.weft_color[k];
            self.cross_color[k] += w * other.cross_color[k];
            self.hider_color[k] += w * other.hider_color[k];
        }
    }

    #[inline(always)]
    fn scaled(&self, w: f32) -> Texel {
        let mut t = Texel::default();
        t.add_scaled(self, w);
        t
    }

    /// The paper's grammar map: the share of warp among the threads seen (0.5 where no
    /// thread is seen at all).
    pub fn grammar(&self) -> f32 {
        let threads = self.warp + self.weft;
        if threads > 0.0 {
            self.warp / threads
        } else {
            0.5
        }
    }

    /// The paper's colour map: the area-weighted colour of the threads seen (gaps add none).
    pub fn color(&self) -> [f32; 3] {
        [0, 1, 2].map(|k| self.warp_color[k] + self.weft_color[k])
    }
}

/// One level of the pyramid.
#[derive(Clone, Debug)]
pub struct Level {
    /// Texels across (columns).
    pub width: usize,
    /// Texels down (rows).
    pub height: usize,
    /// Physical width of each column, mm.
    pub col_width: Vec<f32>,
    /// Physical height of each row, mm.
    pub row_height: Vec<f32>,
    col_start: Vec<f32>,
    row_start: Vec<f32>,
    data: LevelData,
}

/// Level 0 is computed from the threads and the drawdown bits on demand: it is exact, four
/// times smaller than level 1 would be stored in texels ×4, and what a lookup touches stays
/// in cache. Coarser levels are stored.
#[derive(Clone, Debug)]
enum LevelData {
    Cells(Cells),
    Texels { front: Vec<Texel>, back: Vec<Texel> },
}

/// What level 0 is computed from.
#[derive(Clone, Debug)]
struct Cells {
    warp: Vec<(f32, [f32; 3])>, // cover, colour
    weft: Vec<(f32, [f32; 3])>,
    bits: Bits,
}

impl Cells {
    #[inline(always)]
    fn texel(&self, side: Side, i: usize, j: usize) -> Texel {
        let (a, cw) = self.warp[i];
        let (b, cf) = self.weft[j];
        let warp_on_top = self.bits.get_row(j, i) == (side == Side::Front);
        let both = a * b;
        let fw = a * (1.0 - b) + if warp_on_top { both } else { 0.0 };
        let ff = (1.0 - a) * b + if warp_on_top { 0.0 } else { both };
        Texel {
            warp: fw,
            weft: ff,
            gap: (1.0 - a) * (1.0 - b),
            warp_color: cw.map(|c| c * fw),
            weft_color: cf.map(|c| c * ff),
            warp_cross: if warp_on_top { both } else { 0.0 },
            weft_cross: if warp_on_top { 0.0 } else { both },
            cross_color: [0, 1, 2].map(|k| both * cw[k] * cf[k]),
            classes: self.classes(side, i, j),
            hider_color: cf.map(|c| c * fw),
        }
    }

    /// Whether the warp is on top at `(i, j)` seen from `side`, indices wrapping.
    #[inline(always)]
    fn warp_top(&self, front: bool, i: usize, j: usize) -> bool {
        self.bits.get_row(j, i) == front
    }

    /// The area fractions of cell `(i, j)` in each [`Segment`], `[warp, weft][segment]`. The
    /// thread on top covers its whole width `a` (or `b`) of the cell, half of it in each half
    /// cell: the first half rises if the float starts here, the second dives if it ends here,
    /// and the rest is flat. The thread beneath is seen only beside the one on top, over the
    /// gaps: `a(1 − b)` or `(1 − a)b`, all of it in its dip.
    #[inline(always)]
    fn classes(&self, side: Side, i: usize, j: usize) -> [[f32; SEGMENTS]; 2] {
        let (a, b) = (self.warp[i].0, self.weft[j].0);
        let front = side == Side::Front;
        let (ends, picks) = (self.bits.ends, self.bits.picks);
        let mut out = [[0.0; SEGMENTS]; 2];
        let on_top = |cover: f32, first: bool, last: bool| {
            let rise = if first { 0.5 * cover } else { 0.0 };
            let dive = if last { 0.5 * cover } else { 0.0 };
            [rise, cover - rise - dive, dive, 0.0]
        };
        if self.warp_top(front, i, j) {
            let first = !self.warp_top(front, i, prev_of(j, picks));
            let last = !self.warp_top(front, i, next_of(j, picks));
            out[0] = on_top(a, first, last);
            out[1][Segment::Dip as usize] = (1.0 - a) * b;
        } else {
            let first = self.warp_top(front, prev_of(i, ends), j);
            let last = self.warp_top(front, next_of(i, ends), j);
            out[1] = on_top(b, first, last);
            out[0][Segment::Dip as usize] = a * (1.0 - b);
        }
        out
    }
}

impl Cells {
    /// [`Cells::bilinear`]'s `gap` alone, summed in the same order (the same bits).
    #[inline(always)]
    fn gap_bilinear(&self, cols: [usize; 2], rows: [usize; 2], fu: f32, fv: f32) -> f32 {
        let wu = [1.0 - fu, fu];
        let wv = [1.0 - fv, fv];
        let mut gap = 0.0;
        for (ri, &j) in rows.iter().enumerate() {
            let b = self.weft[j].0;
            for (ci, &i) in cols.iter().enumerate() {
                let a = self.warp[i].0;
                gap += wu[ci] * wv[ri] * (1.0 - a) * (1.0 - b);
            }
        }
        gap
    }

    /// Bilinear mix of the four cells `cols × rows` (weights `1 − fu, fu` and `1 − fv, fv`),
    /// written out so the shared thread data is read once.
    #[inline(always)]
    fn bilinear(&self, side: Side, cols: [usize; 2], rows: [usize; 2], fu: f32, fv: f32) -> Texel {
        let wu = [1.0 - fu, fu];
        let wv = [1.0 - fv, fv];
        let front = side == Side::Front;
        let mut t = Texel::default();
        let mut warp_w = [0.0f32; 2]; // per column: Σ weight · f_warp
        let mut weft_w = [0.0f32; 2]; // per row: Σ weight · f_weft
        for (ri, &j) in rows.iter().enumerate() {
            let b = self.weft[j].0;
            for (ci, &i) in cols.iter().enumerate() {
                let a = self.warp[i].0;
                let w = wu[ci] * wv[ri];
                let on_top = self.bits.get_row(j, i) == front;
                let both = a * b;
                let fw = a - both + if on_top { both } else { 0.0 };
                let ff = b - both + if on_top { 0.0 } else { both };
                warp_w[ci] += w * fw;
                weft_w[ri] += w * ff;
                t.gap += w * (1.0 - a) * (1.0 - b);
                let cross = w * both;
                if on_top {
                    t.warp_cross += cross;
                } else {
                    t.weft_cross += cross;
                }
                let (cw, cf) = (self.warp[i].1, self.weft[j].1);
                for k in 0..3 {
                    t.cross_color[k] += cross * cw[k] * cf[k];
                }
                for k in 0..3 {
                    t.hider_color[k] += w * fw * cf[k];
                }
                let classes = self.classes(side, i, j);
                for p in 0..2 {
                    for k in 0..SEGMENTS {
                        t.classes[p][k] += w * classes[p][k];
                    }
                }
            }
        }
        t.warp = warp_w[0] + warp_w[1];
        t.weft = weft_w[0] + weft_w[1];
        for k in 0..3 {
            t.warp_color[k] =
                warp_w[0] * self.warp[cols[0]].1[k] + warp_w[1] * self.warp[cols[1]].1[k];
            t.weft_color[k] =
                weft_w[0] * self.weft[rows[0]].1[k] + weft_w[1] * self.weft[rows[1]].1[k];
        }
        t
    }
}

/// The drawdown as bits, by rows (picks) and by columns (ends), so that floats along either
/// thread are found 64 cells at a time.
#[derive(Clone, Debug)]
struct Bits {
    ends: usize,
    picks: usize,
    row_words: usize,
    col_words: usize,
    rows: Vec<u64>,
    cols: Vec<u64>,
}

impl Bits {
    fn new(weave: &Weave) -> Bits {
        let (ends, picks) = (weave.ends(), weave.picks());
        let row_words = ends.div_ceil(64).max(1);
        let col_words = picks.div_ceil(64).max(1);
        let mut rows = vec![0u64; row_words * picks];
        let mut cols = vec![0u64; col_words * ends];
        for j in 0..picks {
            for i in 0..ends {
                if weave.warp_up(i, j) {
                    rows[j * row_words + i / 64] |= 1 << (i % 64);
                    cols[i * col_words + j / 64] |= 1 << (j % 64);
                }
            }
        }
        Bits {
            ends,
            picks,
            row_words,
            col_words,
            rows,
            cols,
        }
    }

    /// Whether end `i` is up on pick `j` (front).
    #[inline]
    fn get_row(&self, j: usize, i: usize) -> bool {
        self.rows[j * self.row_words + i / 64] >> (i % 64) & 1 != 0
    }

    /// Around position `k` of a cyclic line of `n` bits whose bit `k` equals `value`: how many
    /// positions the run of `value` extends back from `k`, and its length (at most `n`).
    fn run(line: &[u64], n: usize, k: usize, value: bool) -> (u32, u32) {
        let bit = |p: usize| (line[p / 64] >> (p % 64) & 1 != 0) == value;
        let flip = if value { 0 } else { u64::MAX };
        let word = |w: usize| line[w] ^ flip; // ones where the line equals `value`
        // Forward from k.
        let mut fwd = 0usize; // cells after k in the run
        let mut p = k + 1;
        while fwd + 1 < n {
            if p == n {
                p = 0;
            }
            if p % 64 == 0 && p + 64 <= n && word(p / 64) == u64::MAX {
                fwd += 64;
                p += 64;
                continue;
            }
            if !bit(p) {
                break;
            }
            fwd += 1;
            p += 1;
        }
        if fwd + 1 >= n {
            return (k as u32, n as u32);
        }
        let mut back = 0usize;
        let mut p = k;
        while back + fwd + 1 < n {
            p = if p == 0 { n - 1 } else { p - 1 };
            if p % 64 == 63 && p < n && word(p / 64) == u64::MAX {
                back += 64;
                p -= 63;
                continue;
            }
            if !bit(p) {
                break;
            }
            back += 1;
        }
        (back as u32, (back + fwd + 1).min(n) as u32)
    }

    /// The float through cell `(i, j)` of the thread on top there, seen from `side`.
    fn float_at(&self, side: Side, i: usize, j: usize) -> (u32, u32) {
        let up = self.get_row(j, i);
        let warp_on_top = up == (side == Side::Front);
        if warp_on_top {
            let col = &self.cols[i * self.col_words..(i + 1) * self.col_words];
            Bits::run(col, self.picks, j, up)
        } else {
            let row = &self.rows[j * self.row_words..(j + 1) * self.row_words];
            Bits::run(row, self.ends, i, up)
        }
    }
}

impl Level {
    /// Where each column starts, mm, and where the last ends (`width + 1` values).
    pub fn col_start(&self) -> &[f32] {
        &self.col_start
    }

    /// Where each row starts, mm, and where the last ends (`height + 1` values).
    pub fn row_start(&self) -> &[f32] {
        &self.row_start
    }

    /// Texel `(c, r)` of `side`.
    #[inline(always)]
    pub fn texel(&self, side: Side, c: usize, r: usize) -> Texel {
        match &self.data {
            LevelData::Cells(cells) => cells.texel(side, c, r),
            LevelData::Texels { front, back } => match side {
                Side::Front => front[r * self.width + c],
                Side::Back => back[r * self.width + c],
            },
        }
    }

    /// The area-weighted mean over the level.
    pub fn mean(&self, side: Side) -> Texel {
        let mut sum = [0f64; 14];
        let mut classes = [[0f64; SEGMENTS]; 2];
        let mut hider = [0f64; 3];
        let mut area = 0f64;
        for r in 0..self.height {
            for c in 0..self.width {
                let w = f64::from(self.col_width[c]) * f64::from(self.row_height[r]);
                let t = self.texel(side, c, r);
                let v = [
                    t.warp,
                    t.weft,
                    t.gap,
                    t.warp_color[0],
                    t.warp_color[1],
                    t.warp_color[2],
                    t.weft_color[0],
                    t.weft_color[1],
                    t.weft_color[2],
                    t.warp_cross,
                    t.weft_cross,
                    t.cross_color[0],
                    t.cross_color[1],
                    t.cross_color[2],
                ];
                for k in 0..14 {
                    sum[k] += w * f64::from(v[k]);
                }
                for p in 0..2 {
                    for k in 0..SEGMENTS {
                        classes[p][k] += w * f64::from(t.classes[p][k]);
                    }
                }
                for k in 0..3 {
                    hider[k] += w * f64::from(t.hider_color[k]);
                }
                area += w;
            }
        }
        let m = sum.map(|s| (s / area) as f32);
        Texel {
            warp: m[0],
            weft: m[1],
            gap: m[2],
            warp_color: [m[3], m[4], m[5]],
            weft_color: [m[6], m[7], m[8]],
            warp_cross: m[9],
            weft_cross: m[10],
            cross_color: [m[11], m[12], m[13]],
            classes: classes.map(|row| row.map(|c| (c / area) as f32)),
            hider_color: hider.map(|c| (c / area) as f32),
        }
    }
}

/// Which region of a cell a point falls in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    /// Both threads are there; the one on top is seen.
    TwoThreads,
    /// Only the end (beside the pick, next to a gap).
    WarpOnly,
    /// Only the pick (beside the end, next to a gap).
    WeftOnly,
    /// Neither: light passes.
    Gap,
}

/// Which thread system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThreadKind {
    /// An end.
    Warp,
    /// A pick.
    Weft,
}

/// The thread seen at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Visible {
    /// Warp or weft.
    pub kind: ThreadKind,
    /// The end's or pick's index.
    pub index: usize,
    /// Its colour, linear RGB.
    pub color: [f32; 3],
    /// Offset across the thread, in half-widths: −1 at one edge, 0 on its axis, 1 at the other.
    /// For a warp it is along `x`, for a weft along `y`.
    pub across: f32,
    /// Position along the thread within this cell, in half cells from the cell's centre: −1 at
    /// the edge the float comes from, 1 at the edge it goes to.
    pub along_cell: f32,
    /// The part of the thread's shape the point lies in.
    pub segment: Segment,
}

/// Where the thread a point sees lies along its float ([`WeaveMaps::float_place`]): asked for
/// apart from the point query, which a renderer calls at every hit and which needs no float.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatPlace {
    /// Position along the float, 0 where it rises from under the last crossing thread, 1 where
    /// it dives under the next. Where the thread is seen in its dip between two crossings (it
    /// lies under the crossing thread of this cell), the position across that dip.
    pub along: f32,
    /// Length of the float in cells (0 where the thread is seen in a dip).
    pub cells: usize,
    /// Whether the float goes under a crossing thread at its ends (false only for a thread that
    /// floats over the whole repeat; true for a dip, which rises at both ends).
    pub dives_at_ends: bool,
}

/// What is at a point of the cloth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointQuery {
    /// The cell `(end, pick)`.
    pub cell: (usize, usize),
    /// The region of the cell.
    pub region: Region,
    /// Offset from the cell centre, mm.
    pub offset_mm: (f32, f32),
    /// The thread seen; `None` in a gap.
    pub visible: Option<Visible>,
    /// In a two-thread region, the colour of the thread beneath the one seen.
    pub beneath: Option<[f32; 3]>,
    /// The colours of the end and the pick that cross in this cell, `[warp, weft]`.
    pub cell_colors: [[f32; 3]; 2],
}

/// Finds the slot holding a coordinate in O(1): a bucket table over uneven slot widths.
#[derive(Clone, Debug)]
struct SlotIndex {
    start: Vec<f32>, // n + 1 boundaries, start[n] = period
    bucket: Vec<u32>,
    scale: f32,
    /// `start[n]`, and its inverse (0 for an empty index): what wrapping a coordinate takes
    /// at every query, where the division took a close-up sample 14 instructions more.
    period: f32,
    inv_period: f32,
}

impl SlotIndex {
    fn new(widths: impl Iterator<Item = f32>) -> SlotIndex {
        let mut start = vec![0.0f32];
        let mut acc = 0.0f64;
        for w in widths {
            acc += f64::from(w);
            start.push(acc as f32);
        }
        let n = start.len() - 1;
        let period = start[n].max(f32::MIN_POSITIVE);
        let buckets = (2 * n).max(1);
        let scale = buckets as f32 / period;
        let mut bucket = Vec::with_capacity(buckets);
        let mut slot = 0usize;
        for b in 0..buckets {
            let x = b as f32 / scale;
            while slot + 1 < n && start[slot + 1] <= x {
                slot += 1;
            }
            bucket.push(slot as u32);
        }
        let inv_period = if start[n] > 0.0 { 1.0 / start[n] } else { 0.0 };
        SlotIndex {
            period: start[n],
            inv_period,
            start,
            bucket,
            scale,
        }
    }

    fn period(&self) -> f32 {
        self.period
    }

    /// The slots `[a, b)` overlaps, each with the length it shares with it, in order; the
    /// interval may pass the period's ends (the slots repeat). Walks slot by slot from `a`'s, so
    /// the lengths sum to `b − a` without a lookup landing on a boundary twice.
    fn spans(&self, a: f32, b: f32, out: &mut Vec<(usize, f32)>) {
        out.clear();
        let n = self.start.len() - 1;
        // (Written so that a NaN bound is empty too.)
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) || n == 0 {
            return;
        }
        let (mut i, xm) = self.find(a);
        let mut pos = a;
        let mut end = a + (self.start[i + 1] - xm);
        // At most every slot of as many periods as the interval spans, and one more.
        let limit = n * (((b - a) / self.period()).ceil() as usize + 2);
        for _ in 0..limit {
            let stop = end.min(b);
            if stop > pos {
                out.push((i, stop - pos));
            }
            if end >= b {
                break;
            }
            pos = end;
            i = (i + 1) % n;
            end = pos + (self.start[i + 1] - self.start[i]);
        }
    }

    /// Wrap `x` into the period and find its slot.
    #[inline(always)]
    fn find(&self, x: f32) -> (usize, f32) {
        let p = self.period;
        let mut x = x;
        if !(0.0..p).contains(&x) {
            x -= p * fast_floor(x * self.inv_period);
            // The inverse's rounding can leave `x` a period off by an ulp or so.
            if x < 0.0 {
                x += p;
            } else if x >= p {
                x -= p;
            }
            if !(0.0..p).contains(&x) {
                x = 0.0; // rounding at the top edge, or a NaN input
            }
        }
        let n = self.start.len() - 1;
        let b = crate::fastmath::index(x * self.scale).min(self.bucket.len() - 1);
        let mut s = self.bucket[b] as usize;
        while s + 1 < n && self.start[s + 1] <= x {
            s += 1;
        }
        (s, x)
    }
}

/// The weave maps of a [`Weave`], front and back, with their pyramid and the data the point
/// query needs.
#[derive(Clone, Debug)]
pub struct WeaveMaps {
    levels: Vec<Level>,
    cols: SlotIndex,
    rows: SlotIndex,
    /// Geometric mean cell size, mm: the footprint that level 0 matches.
    cell_mm: f32,
    ends: usize,
    picks: usize,
    warp: Vec<SlotThread>,
    weft: Vec<SlotThread>,
}

/// The thread of one column (an end) or one row (a pick), as the point query takes it: the
/// inverses of the two half widths it divides by stored, which took a close-up sample two
/// divisions.
#[derive(Clone, Copy, Debug)]
struct SlotThread {
    /// Centre across, mm.
    centre: f32,
    /// Half the thread's thickness, mm.
    half: f32,
    /// `1 / half`, 0 where the thread has no thickness.
    inv_half: f32,
    /// One over half the slot's width, 0 where it has none.
    inv_half_slot: f32,
    color: [f32; 3],
}

impl SlotThread {
    fn new(t: &crate::weave::Thread) -> SlotThread {
        let half = 0.5 * t.thickness_mm;
        let inverse = |h: f32| if h > 0.0 { 1.0 / h } else { 0.0 };
        SlotThread {
            centre: t.center_mm(),
            half,
            inv_half: inverse(half),
            inv_half_slot: inverse(0.5 * t.spacing_mm),
            color: t.color,
        }
    }
}

impl WeaveMaps {
    /// Build the maps and the whole pyramid.
    pub fn new(weave: &Weave) -> WeaveMaps {
        let (ends, picks) = (weave.ends(), weave.picks());
        let col_width: Vec<f32> = weave.warp.iter().map(|t| t.spacing_mm).collect();
        let row_height: Vec<f32> = weave.weft.iter().map(|t| t.spacing_mm).collect();
        let level0 = Level {
            width: ends,
            height: picks,
            col_start: prefix(&col_width),
            row_start: prefix(&row_height),
            col_width,
            row_height,
            data: LevelData::Cells(Cells {
                warp: weave.warp.iter().map(|t| (t.cover(), t.color)).collect(),
                weft: weave.weft.iter().map(|t| (t.cover(), t.color)).collect(),
                bits: Bits::new(weave),
            }),
        };
        let mut levels = vec![level0];
        while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
            let next = Self::downsample(levels.last().expect("a level"));
            levels.push(next);
        }
        let cols = SlotIndex::new(weave.warp.iter().map(|t| t.spacing_mm));
        let rows = SlotIndex::new(weave.weft.iter().map(|t| t.spacing_mm));
        let cell_mm = ((cols.period() / ends.max(1) as f32)
            * (rows.period() / picks.max(1) as f32))
            .sqrt()
            .max(f32::MIN_POSITIVE);
        WeaveMaps {
            levels,
            cols,
            rows,
            cell_mm,
            ends,
            picks,
            warp: weave.warp.iter().map(SlotThread::new).collect(),
            weft: weave.weft.iter().map(SlotThread::new).collect(),
        }
    }

    fn bits(&self) -> &Bits {
        match &self.levels[0].data {
            LevelData::Cells(cells) => &cells.bits,
            LevelData::Texels { .. } => unreachable!("level 0 is always computed from cells"),
        }
    }

    // `c` and `r` index the fine level's texels and sizes and the coarse level's sizes alike.
    #[allow(clippy::needless_range_loop)]
    fn downsample(fine: &Level) -> Level {
        let width = fine.width.div_ceil(2);
        let height = fine.height.div_ceil(2);
        let pair = |v: &[f32], k: usize| v[2 * k] + v.get(2 * k + 1).copied().unwrap_or(0.0);
        let col_width: Vec<f32> = (0..width).map(|c| pair(&fine.col_width, c)).collect();
        let row_height: Vec<f32> = (0..height).map(|r| pair(&fine.row_height, r)).collect();
        let mut front = Vec::with_capacity(width * height);
        let mut back = Vec::with_capacity(width * height);
        for r in 0..height {
            for c in 0..width {
                let (mut f, mut b) = (Texel::default(), Texel::default());
                let area = col_width[c] * row_height[r];
                for rr in [2 * r, 2 * r + 1] {
                    if rr >= fine.height {
                        continue;
                    }
                    for cc in [2 * c, 2 * c + 1] {
                        if cc >= fine.width {
                            continue;
                        }
                        let w = fine.col_width[cc] * fine.row_height[rr] / area;
                        f.add_scaled(&fine.texel(Side::Front, cc, rr), w);
                        b.add_scaled(&fine.texel(Side::Back, cc, rr), w);
                    }
                }
                front.push(f);
                back.push(b);
            }
        }
        Level {
            width,
            height,
            col_start: prefix(&col_width),
            row_start: prefix(&row_height),
            col_width,
            row_height,
            data: LevelData::Texels { front, back },
        }
    }

    /// The levels, finest first; the last is one texel.
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// Width of one repeat, mm.
    pub fn width_mm(&self) -> f32 {
        self.cols.period()
    }

    /// Height of one repeat, mm.
    pub fn height_mm(&self) -> f32 {
        self.rows.period()
    }

    /// The geometric-mean cell size, mm.
    pub fn cell_mm(&self) -> f32 {
        self.cell_mm
    }

    /// The level-0 cells (`(end, pick)`) that the rectangle `[x0, x1) × [y0, y1)` mm overlaps,
    /// each with the area it shares with it, mm²: the weights of the exact area mean of the
    /// maps, or of anything linear in them, over the rectangle. The rectangle may pass the
    /// repeat's edges (the maps tile). `out` is cleared first; `scratch` holds the spans.
    pub fn cells_over(
        &self,
        [x0, y0]: [f32; 2],
        [x1, y1]: [f32; 2],
        scratch: &mut [Vec<(usize, f32)>; 2],
        out: &mut Vec<(usize, usize, f32)>,
    ) {
        out.clear();
        let [xs, ys] = scratch;
        self.cols.spans(x0, x1, xs);
        self.rows.spans(y0, y1, ys);
        for &(r, h) in ys.iter() {
            for &(c, w) in xs.iter() {
                out.push((c, r, w * h));
            }
        }
    }

    /// The level (fractional) whose texels match a footprint of radius `radius_mm`.
    #[inline]
    pub fn level_for(&self, radius_mm: f32) -> f32 {
        let top = (self.levels.len() - 1) as f32;
        let ratio = (2.0 * radius_mm / self.cell_mm).max(1.0);
        ratio.log2().clamp(0.0, top)
    }

    /// The texels a bilinear lookup at one level mixes, and the weights of the second column
    /// and row: `([ca, cb], fu, [ra, rb], fv)`, wrapping.
    #[inline(always)]
    fn bilinear_cells(
        &self,
        level: usize,
        c0: usize,
        x: f32,
        r0: usize,
        y: f32,
    ) -> ([usize; 2], f32, [usize; 2], f32) {
        let l = &self.levels[level];
        let c = c0 >> level;
        let r = r0 >> level;
        let u = (x - l.col_start[c]) / l.col_width[c] - 0.5;
        let v = (y - l.row_start[r]) / l.row_height[r] - 0.5;
        let (ca, cb, fu) = neighbours(c, u, l.width);
        let (ra, rb, fv) = neighbours(r, v, l.height);
        ([ca, cb], fu, [ra, rb], fv)
    }

    /// Bilinear at one level, wrapping.
    #[inline]
    fn bilinear(&self, side: Side, level: usize, c0: usize, x: f32, r0: usize, y: f32) -> Texel {
        let l = &self.levels[level];
        let ([ca, cb], fu, [ra, rb], fv) = self.bilinear_cells(level, c0, x, r0, y);
        if let LevelData::Cells(cells) = &l.data {
            return cells.bilinear(side, [ca, cb], [ra, rb], fu, fv);
        }
        let mut t = l.texel(side, ca, ra).scaled((1.0 - fu) * (1.0 - fv));
        t.add_scaled(&l.texel(side, cb, ra), fu * (1.0 - fv));
        t.add_scaled(&l.texel(side, ca, rb), (1.0 - fu) * fv);
        t.add_scaled(&l.texel(side, cb, rb), fu * fv);
        t
    }

    /// [`WeaveMaps::bilinear`]'s `gap` alone, in the same order of operations.
    #[inline]
    fn gap_bilinear(&self, side: Side, level: usize, c0: usize, x: f32, r0: usize, y: f32) -> f32 {
        let l = &self.levels[level];
        let ([ca, cb], fu, [ra, rb], fv) = self.bilinear_cells(level, c0, x, r0, y);
        let texels = match &l.data {
            LevelData::Cells(cells) => return cells.gap_bilinear([ca, cb], [ra, rb], fu, fv),
            LevelData::Texels { front, back } => match side {
                Side::Front => front,
                Side::Back => back,
            },
        };
        let gap = |c: usize, r: usize| texels[r * l.width + c].gap;
        let mut g = (1.0 - fu) * (1.0 - fv) * gap(ca, ra);
        g += fu * (1.0 - fv) * gap(cb, ra);
        g += (1.0 - fu) * fv * gap(ca, rb);
        g += fu * fv * gap(cb, rb);
        g
    }

    /// The level below a fractional level, and the weight of the one above where there is
    /// one (0 otherwise).
    #[inline(always)]
    fn levels_around(&self, level: f32) -> (usize, f32) {
        let lo = fast_floor(level) as usize;
        let f = level - lo as f32;
        (lo, if lo + 1 < self.levels.len() { f } else { 0.0 })
    }

    fn trilinear_at(&self, side: Side, x: f32, y: f32, level: f32) -> Texel {
        let (c0, x) = self.cols.find(x);
        let (r0, y) = self.rows.find(y);
        let (lo, f) = self.levels_around(level);
        let mut t = self.bilinear(side, lo, c0, x, r0, y);
        if f > 0.0 {
            t = t.scaled(1.0 - f);
            t.add_scaled(&self.bilinear(side, lo + 1, c0, x, r0, y), f);
        }
        t
    }

    /// [`WeaveMaps::trilinear_at`]'s `gap` alone, the same bits.
    fn gap_trilinear_at(&self, side: Side, x: f32, y: f32, level: f32) -> f32 {
        let (c0, x) = self.cols.find(x);
        let (r0, y) = self.rows.find(y);
        let (lo, f) = self.levels_around(level);
        let mut g = self.gap_bilinear(side, lo, c0, x, r0, y);
        if f > 0.0 {
            g *= 1.0 - f;
            g += f * self.gap_bilinear(side, lo + 1, c0, x, r0, y);
        }
        g
    }

    /// The texel of `level` that holds `(x, y)` mm, unfiltered (point sampling). Coordinates wrap.
    pub fn texel_at(&self, side: Side, level: usize, x: f32, y: f32) -> Texel {
        let level = level.min(self.levels.len() - 1);
        let (c, _) = self.cols.find(x);
        let (r, _) = self.rows.find(y);
        self.levels[level].texel(side, c >> level, r >> level)
    }

    /// The maps filtered over a round footprint of radius `radius_mm` at `(x, y)` mm.
    pub fn lookup(&self, side: Side, x: f32, y: f32, radius_mm: f32) -> Texel {
        self.trilinear_at(side, x, y, self.level_for(radius_mm))
    }

    /// The maps filtered over an elliptical footprint with axes `a` and `b` (mm vectors in the
    /// fabric plane), by up to eight probes along the longer axis.
    pub fn lookup_aniso(&self, side: Side, x: f32, y: f32, a: [f32; 2], b: [f32; 2]) -> Texel {
        let (major, level, probes) = self.probes(a, b);
        if probes == 1 {
            return self.trilinear_at(side, x, y, level);
        }
        let mut sum = Texel::default();
        let w = 1.0 / probes as f32;
        for k in 0..probes {
            let s = probe_offset(k, probes);
            let t = self.trilinear_at(side, x + s * major[0], y + s * major[1], level);
            sum.add_scaled(&t, w);
        }
        sum
    }

    /// `lookup_aniso(side, x, y, a, b).gap`, the same bits, from the gap channel alone: all a
    /// shadow ray that crosses the cloth at a distance asks of the maps. The whole texel
    /// took about 1,200 instructions a crossing on the bench's drape.
    pub fn gap_aniso(&self, side: Side, x: f32, y: f32, a: [f32; 2], b: [f32; 2]) -> f32 {
        let (major, level, probes) = self.probes(a, b);
        if probes == 1 {
            return self.gap_trilinear_at(side, x, y, level);
        }
        let mut sum = 0.0;
        let w = 1.0 / probes as f32;
        for k in 0..probes {
            let s = probe_offset(k, probes);
            sum += w * self.gap_trilinear_at(side, x + s * major[0], y + s * major[1], level);
        }
        sum
    }

    /// How [`WeaveMaps::lookup_aniso`] covers the footprint with axes `a` and `b`: the major
    /// axis, the level of the minor one, and the number of probes along the major one.
    #[inline(always)]
    fn probes(&self, a: [f32; 2], b: [f32; 2]) -> ([f32; 2], f32, usize) {
        // Neither `hypot` nor `ceil`, library calls here: a footprint is far from overflowing.
        let la = (a[0] * a[0] + a[1] * a[1]).sqrt();
        let lb = (b[0] * b[0] + b[1] * b[1]).sqrt();
        let (major, lmaj, lmin) = if la >= lb { (a, la, lb) } else { (b, lb, la) };
        let minor = lmin.max(lmaj / 8.0);
        let probes = (-fast_floor(-lmaj / minor.max(f32::MIN_POSITIVE)) as usize).clamp(1, 8);
        (major, self.level_for(minor), probes)
    }

    /// What is at `(x, y)` mm on `side`. Coordinates wrap.
    pub fn query(&self, side: Side, x: f32, y: f32) -> PointQuery {
        let (i, x) = self.cols.find(x);
        let (j, y) = self.rows.find(y);
        let (end, pick) = (&self.warp[i], &self.weft[j]);
        let (warp_color, weft_color) = (end.color, pick.color);
        let (dx, dy) = (x - end.centre, y - pick.centre);
        let on_warp = dx.abs() <= end.half;
        let on_weft = dy.abs() <= pick.half;
        let bits = self.bits();
        let warp_top = bits.get_row(j, i) == (side == Side::Front);
        let region = match (on_warp, on_weft) {
            (true, true) => Region::TwoThreads,
            (true, false) => Region::WarpOnly,
            (false, true) => Region::WeftOnly,
            (false, false) => Region::Gap,
        };
        // `d / h` in [-1, 1], 0 where `h` is 0 (its inverse is stored as 0).
        let offset = |d: f32, inv_h: f32| (d * inv_h).clamp(-1.0, 1.0);
        let visible = (region != Region::Gap).then(|| {
            let warp_seen =
                region == Region::WarpOnly || (region == Region::TwoThreads && warp_top);
            // A thread not on top dips under the crossing thread and is seen beside it.
            let on_top = warp_seen == warp_top;
            let (kind, index, color, across) = if warp_seen {
                (ThreadKind::Warp, i, warp_color, offset(dx, end.inv_half))
            } else {
                (ThreadKind::Weft, j, weft_color, offset(dy, pick.inv_half))
            };
            let front = side == Side::Front;
            let top = |i: usize, j: usize| bits.get_row(j, i) == front;
            let (along_cell, first, last) = if warp_seen {
                let (prev, next) = (prev_of(j, self.picks), next_of(j, self.picks));
                (offset(dy, pick.inv_half_slot), !top(i, prev), !top(i, next))
            } else {
                let (prev, next) = (prev_of(i, self.ends), next_of(i, self.ends));
                (offset(dx, end.inv_half_slot), top(prev, j), top(next, j))
            };
            let segment = if !on_top {
                Segment::Dip
            } else if along_cell < 0.0 {
                if first { Segment::Rise } else { Segment::Flat }
            } else if last {
                Segment::Dive
            } else {
                Segment::Flat
            };
            Visible {
                kind,
                index,
                color,
                across,
                along_cell,
                segment,
            }
        });
        let beneath = match (region, warp_top) {
            (Region::TwoThreads, true) => Some(weft_color),
            (Region::TwoThreads, false) => Some(warp_color),
            _ => None,
        };
        PointQuery {
            cell: (i, j),
            region,
            offset_mm: (dx, dy),
            visible,
            beneath,
            cell_colors: [warp_color, weft_color],
        }
    }

    /// Where the thread seen at `(x, y)` mm on `side` lies along its float; `None` in a gap.
    pub fn float_place(&self, side: Side, x: f32, y: f32) -> Option<FloatPlace> {
        let v = self.query(side, x, y).visible?;
        let (i, x) = self.cols.find(x);
        let (j, y) = self.rows.find(y);
        // The float is found only for a thread seen on top.
        let float = (v.segment != Segment::Dip).then(|| self.bits().float_at(side, i, j));
        let (along, cells, dives_at_ends) = match v.kind {
            ThreadKind::Warp => self.along_float(&self.rows, j, y, float, self.picks),
            ThreadKind::Weft => self.along_float(&self.cols, i, x, float, self.ends),
        };
        Some(FloatPlace {
            along,
            cells,
            dives_at_ends,
        })
    }

    /// Where a thread is along its length, at `pos` mm in slot `k` of the crossing threads
    /// (`slots`, `repeat` of them): `(along, float_cells, dives_at_ends)`. `float` is the
    /// thread's `(back, cells)` float when it is on top of this cell; `None` when it dips
    /// under the crossing thread, where `along` runs across the slot alone.
    #[inline]
    fn along_float(
        &self,
        slots: &SlotIndex,
        k: usize,
        pos: f32,
        float: Option<(u32, u32)>,
        repeat: usize,
    ) -> (f32, usize, bool) {
        match float {
            Some((back, cells)) => {
                let start = slots.start[k] - self.span_back(slots, k, back);
                let len = self.span(slots, k, back, cells);
                let along = ((pos - start) / len).clamp(0.0, 1.0);
                (along, cells as usize, (cells as usize) < repeat)
            }
            None => {
                let width = slots.start[k + 1] - slots.start[k];
                (((pos - slots.start[k]) / width).clamp(0.0, 1.0), 0, true)
            }
        }
    }

    /// Length (mm) of the `back` slots before slot `k`, around the repeat.
    #[inline]
    fn span_back(&self, index: &SlotIndex, k: usize, back: u32) -> f32 {
        let back = back as usize;
        if back <= k {
            index.start[k] - index.start[k - back]
        } else {
            index.start[k] + index.period() - index.start[index.start.len() - 1 - (back - k)]
        }
    }

    /// Length (mm) of a run of `len` slots that starts `back` slots before slot `k`.
    #[inline]
    fn span(&self, index: &SlotIndex, k: usize, back: u32, len: u32) -> f32 {
        let n = index.start.len() - 1;
        let first = (k + n - back as usize % n) % n;
        let last = first + len as usize; // exclusive, may pass the end
        if last <= n {
            index.start[last] - index.start[first]
        } else {
            index.period() - index.start[first] + index.start[last - n]
        }
    }
}

/// `(k + 1) mod n` for `k < n`, by a comparison: a division is the dearest instruction of
/// a lookup, and these run several times in each.
#[inline(always)]
fn next_of(k: usize, n: usize) -> usize {
    debug_assert!(k < n);
    if k + 1 >= n { 0 } else { k + 1 }
}

/// Where probe `k` of `probes` lies along the major axis, in `[−1, 1]`.
#[inline(always)]
fn probe_offset(k: usize, probes: usize) -> f32 {
    (k as f32 + 0.5) / probes as f32 * 2.0 - 1.0
}

/// `(k + n − 1) mod n` for `k < n`, by a comparison.
#[inline(always)]
fn prev_of(k: usize, n: usize) -> usize {
    debug_assert!(k < n);
    if k == 0 { n - 1 } else { k - 1 }
}

/// The two texels a bilinear lookup mixes around texel `c` at offset `u` (texel units from its
/// centre), wrapping in `n`, with the weight of the second.
#[inline]
fn neighbours(c: usize, u: f32, n: usize) -> (usize, usize, f32) {
    if u >= 0.0 {
        (c, next_of(c, n), u.min(1.0))
    } else {
        (prev_of(c, n), c, (1.0 + u).max(0.0))
    }
}

fn prefix(widths: &[f32]) -> Vec<f32> {
    let mut out = Vec::with_capacity(widths.len() + 1);
    let mut acc = 0.0f64;
    out.push(0.0);
    for &w in widths {
        acc += f64::from(w);
        out.push(acc as f32);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slots an interval overlaps share its whole length, across the period's ends too,
    /// and each the part it holds.
    #[test]
    fn an_interval_is_shared_among_the_slots_it_overlaps() {
        let axis = SlotIndex::new([1.0f32, 2.5, 0.5].into_iter());
        let mut out = Vec::new();
        axis.spans(0.5, 4.5, &mut out);
        assert_eq!(out.len(), 4);
        assert_eq!(out[0], (0, 0.5));
        assert_eq!(out[1], (1, 2.5));
        assert_eq!(out[2], (2, 0.5));
        assert!((out[3].1 - 0.5).abs() < 1e-6 && out[3].0 == 0);
        axis.spans(-0.25, 0.25, &mut out);
        assert_eq!(out.iter().map(|s| s.0).collect::<Vec<_>>(), vec![2, 0]);
        let total: f32 = out.iter().map(|s| s.1).sum();
        assert!((total - 0.5).abs() < 1e-6);
        axis.spans(1.0, 1.0, &mut out);
        assert!(out.is_empty());
    }
}
