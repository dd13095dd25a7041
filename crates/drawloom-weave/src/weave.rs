//! [`Weave`]: the interlacing a draft describes, with every thread's colour and geometry.
//!
//! ## Drawdown
//!
//! The shafts of pick `j` are the lift plan's list, or the union of the tie-ups of the treadles
//! pressed (as [`Draft::lifting`] says; the reader documents which it chooses when a file has
//! both). With a **rising shed** end `i` is up (warp on the front) when its threading shares a
//! shaft with that set. With a **sinking shed** the listed shafts go down: a threaded end is up
//! when none of its shafts is listed. An **unthreaded end** (no shaft) is never lifted, so it
//! lies under every pick on the front, in both sheds: on a real loom it hangs below the shed.
//!
//! ## Geometry
//!
//! End `i` sits in a slot of width `s_i` (its spacing) centred at `x_i = s_0 + … + s_{i−1} +
//! s_i/2`, picks likewise in `y`; one repeat is `W × H` millimetres. Spacing and thickness come
//! from the draft (`Units` converted); where it gives no spacing, [`WeaveOptions`] supplies one;
//! where it gives no thickness, the thread is as thick as its spacing (the WIF rule: a program
//! that knows only one of the two writes it as spacing). The options can override both.
//! Thickness is clamped to spacing: threads that overlap in the draft are drawn side by side.
//!
//! ## Colour
//!
//! Thread colours are kept as the draft's 8-bit sRGB and as linear Rec. 709 RGB, which is what
//! everything downstream averages and shades with.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use drawloom_wif::{Draft, Rgb8, ThreadSet};

use crate::color::srgb8_to_linear;

/// A multiply-rotate hasher for short rows of small numbers: the keys are the file's own
/// lists, so the flooding resistance of the standard hasher buys nothing here.
#[derive(Default)]
struct RowHasher(u64);

impl Hasher for RowHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.write_u64(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        for &b in chunks.remainder() {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// Which face of the cloth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The face the draft shows (the side the geometric normal points to).
    Front,
    /// The other face: every crossing shows the other thread.
    Back,
}

impl Side {
    /// The back where `back` is set, else the front (a command's `--back`, a page's check box).
    pub fn from_back(back: bool) -> Side {
        if back { Side::Back } else { Side::Front }
    }

    /// The other side.
    pub fn flip(self) -> Side {
        match self {
            Side::Front => Side::Back,
            Side::Back => Side::Front,
        }
    }
}

/// How to fill in what the draft does not say, or override what it does.
#[derive(Clone, Debug, PartialEq)]
pub struct WeaveOptions {
    /// Spacing (mm) for threads whose draft gives none. Default 0.5 mm (20 threads per cm).
    pub default_spacing_mm: f64,
    /// Every end's spacing (mm), overriding the draft.
    pub warp_spacing_mm: Option<f64>,
    /// Every pick's spacing (mm), overriding the draft.
    pub weft_spacing_mm: Option<f64>,
    /// Every end's thickness as a fraction of its spacing, overriding the draft.
    pub warp_thickness_ratio: Option<f64>,
    /// Every pick's thickness as a fraction of its spacing, overriding the draft.
    pub weft_thickness_ratio: Option<f64>,
}

impl Default for WeaveOptions {
    fn default() -> Self {
        WeaveOptions {
            default_spacing_mm: 0.5,
            warp_spacing_mm: None,
            weft_spacing_mm: None,
            warp_thickness_ratio: None,
            weft_thickness_ratio: None,
        }
    }
}

/// One thread of the cloth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thread {
    /// The draft's colour, 8-bit sRGB.
    pub rgb8: Rgb8,
    /// The same colour in linear RGB.
    pub color: [f32; 3],
    /// Width of the thread's slot, mm.
    pub spacing_mm: f32,
    /// Visual width of the thread, mm (at most `spacing_mm`).
    pub thickness_mm: f32,
    /// Start of the slot along the axis across the thread, mm.
    pub start_mm: f32,
}

impl Thread {
    /// Centre of the slot, mm.
    pub fn center_mm(&self) -> f32 {
        self.start_mm + 0.5 * self.spacing_mm
    }

    /// Thickness over spacing, in `[0, 1]`.
    pub fn cover(&self) -> f32 {
        if self.spacing_mm > 0.0 {
            self.thickness_mm / self.spacing_mm
        } else {
            1.0
        }
    }
}

/// Longest floats, in threads crossed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Floats {
    /// Longest run of one end over consecutive picks.
    pub warp: usize,
    /// Longest run of one pick over consecutive ends.
    pub weft: usize,
}

/// A longest float and where it is: its length in crossings, and the end and pick (0-based)
/// at which it starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FloatAt {
    /// Crossings it passes over.
    pub length: usize,
    /// The end: the floating end for a warp float, the first end passed for a weft float.
    pub end: usize,
    /// The pick: the first pick passed for a warp float, the floating pick for a weft float.
    pub pick: usize,
}

/// The longest warp and weft floats on one side, with their places.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FloatReport {
    /// The longest run of one end over consecutive picks.
    pub warp: FloatAt,
    /// The longest run of one pick over consecutive woven ends.
    pub weft: FloatAt,
}

/// The woven structure of a draft: which thread is on top at every crossing, and the threads.
#[derive(Clone, Debug, PartialEq)]
pub struct Weave {
    ends: usize,
    picks: usize,
    /// 64-bit words per pick row.
    words: usize,
    /// Bit rows by pick: bit `i` of row `j` is set when end `i` is over pick `j` on the front.
    up: Vec<u64>,
    /// Ends, left to right on the front.
    pub warp: Vec<Thread>,
    /// Picks, pick 1 first.
    pub weft: Vec<Thread>,
}

/// One thread per colour in `colors`, laid side by side. A fixed `options_spacing` or
/// thickness `ratio` overrides what `set` gives; `default_spacing` fills in where neither does.
fn threads(
    set: &ThreadSet,
    colors: &[Rgb8],
    options_spacing: Option<f64>,
    ratio: Option<f64>,
    default_spacing: f64,
) -> Vec<Thread> {
    let mut start = 0.0f64;
    colors
        .iter()
        .enumerate()
        .map(|(i, &rgb8)| {
            let s = options_spacing
                .or_else(|| set.spacing_mm(i).filter(|&s| s > 0.0))
                .unwrap_or(default_spacing);
            let t = match ratio {
                Some(r) => r.clamp(0.0, 1.0) * s,
                None => set.thickness_mm(i).filter(|&t| t > 0.0).unwrap_or(s).min(s),
            };
            let thread = Thread {
                rgb8,
                color: srgb8_to_linear(rgb8),
                spacing_mm: s as f32,
                thickness_mm: t as f32,
                start_mm: start as f32,
            };
            start += s;
            thread
        })
        .collect()
}

impl Weave {
    /// The weave of a draft.
    pub fn from_draft(draft: &Draft, options: &WeaveOptions) -> Weave {
        let ends = draft.ends();
        let picks = draft.picks();
        let words = ends.div_ceil(64).max(1);
        // For every shaft, the set of ends drawn through it, as a bit row; a pick's row is then
        // the OR of the rows of its shafts: 64 ends per operation.
        let shafts = draft.shafts as usize;
        let mut on_shaft = vec![0u64; (shafts + 1) * words];
        let mut threaded = vec![0u64; words];
        for (i, list) in draft.threading.iter().enumerate() {
            for &s in list {
                let s = s as usize;
                if s <= shafts {
                    on_shaft[s * words + i / 64] |= 1 << (i % 64);
                    threaded[i / 64] |= 1 << (i % 64);
                }
            }
        }
        let mut up = vec![0u64; words * picks];
        let mut lifted: Vec<u32> = Vec::new();
        // Drafts repeat their picks: a pick whose treadles (or lift) were seen before copies
        // that pick's row instead of OR-ing shaft rows again.
        let mut seen: HashMap<&[u32], usize, BuildHasherDefault<RowHasher>> = HashMap::default();
        let row_words = words;
        for j in 0..picks {
            let key = draft.lifting_row(j);
            if let Some(&earlier) = seen.get(key) {
                up.copy_within(
                    earlier * row_words..(earlier + 1) * row_words,
                    j * row_words,
                );
                continue;
            }
            seen.insert(key, j);
            let row = &mut up[j * row_words..(j + 1) * row_words];
            draft.shafts_on_pick_into(j, &mut lifted);
            for &s in &lifted {
                let s = s as usize;
                if s <= shafts {
                    let src = &on_shaft[s * words..(s + 1) * words];
                    row.iter_mut().zip(src).for_each(|(r, m)| *r |= m);
                }
            }
            if !draft.rising_shed {
                row.iter_mut()
                    .zip(&threaded)
                    .for_each(|(r, t)| *r = !*r & t);
            }
        }
        let warp = threads(
            &draft.warp,
            &draft.warp_colors(),
            options.warp_spacing_mm,
            options.warp_thickness_ratio,
            options.default_spacing_mm,
        );
        let weft = threads(
            &draft.weft,
            &draft.weft_colors(),
            options.weft_spacing_mm,
            options.weft_thickness_ratio,
            options.default_spacing_mm,
        );
        Weave {
            ends,
            picks,
            words,
            up,
            warp,
            weft,
        }
    }

    /// A weave from a drawdown given directly (`up[j][i]`: end `i` over pick `j` on the front),
    /// with uniform threads. For tests and procedural patterns.
    pub fn from_drawdown(
        up: &[Vec<bool>],
        warp_color: Rgb8,
        weft_color: Rgb8,
        spacing_mm: f64,
        cover: f64,
    ) -> Weave {
        let picks = up.len();
        let ends = up.first().map_or(0, Vec::len);
        let words = ends.div_ceil(64);
        let mut flat = vec![0u64; words * picks];
        for (j, row) in up.iter().enumerate() {
            for (i, &on) in row.iter().enumerate().take(ends) {
                if on {
                    flat[j * words + i / 64] |= 1 << (i % 64);
                }
            }
        }
        let mk = |n, c| {
            threads(
                &ThreadSet::default(),
                &vec![c; n],
                Some(spacing_mm),
                Some(cover),
                spacing_mm,
            )
        };
        Weave {
            ends,
            picks,
            words,
            up: flat,
            warp: mk(ends, warp_color),
            weft: mk(picks, weft_color),
        }
    }

    /// Number of ends.
    pub fn ends(&self) -> usize {
        self.ends
    }

    /// Number of picks.
    pub fn picks(&self) -> usize {
        self.picks
    }

    /// Width of one repeat, mm.
    pub fn width_mm(&self) -> f32 {
        self.warp.last().map_or(0.0, |t| t.start_mm + t.spacing_mm)
    }

    /// Height of one repeat, mm.
    pub fn height_mm(&self) -> f32 {
        self.weft.last().map_or(0.0, |t| t.start_mm + t.spacing_mm)
    }

    /// Whether end `i` lies over pick `j` on the front.
    #[inline]
    pub fn warp_up(&self, i: usize, j: usize) -> bool {
        self.up[j * self.words + i / 64] >> (i % 64) & 1 != 0
    }

    /// Whether the end is the thread on top at crossing `(i, j)` seen from `side`.
    #[inline]
    pub fn warp_on_top(&self, side: Side, i: usize, j: usize) -> bool {
        self.warp_up(i, j) == (side == Side::Front)
    }

    /// The colour as the draft gives it (sRGB bytes) seen at crossing `(i, j)` from `side`.
    pub fn top_rgb8(&self, side: Side, i: usize, j: usize) -> Rgb8 {
        if self.warp_on_top(side, i, j) {
            self.warp[i].rgb8
        } else {
            self.weft[j].rgb8
        }
    }

    /// The colour (linear RGB) seen at crossing `(i, j)` from `side`.
    pub fn top_color(&self, side: Side, i: usize, j: usize) -> [f32; 3] {
        if self.warp_on_top(side, i, j) {
            self.warp[i].color
        } else {
            self.weft[j].color
        }
    }

    /// Mean float length (cells) seen from `side`, weighted by the cells the floats cover: the
    /// float a random point of warp (or weft) on that face belongs to, on average.
    pub fn mean_floats(&self, side: Side) -> (f32, f32) {
        let (ends, picks) = (self.ends, self.picks);
        let mean = |n: usize, lines: usize, on: &dyn Fn(usize, usize) -> bool| -> f32 {
            // Σ len² / Σ len over the runs of every line, around the repeat.
            let (mut sq, mut sum) = (0f64, 0f64);
            for l in 0..lines {
                let Some(off) = (0..n).find(|&k| !on(l, k)) else {
                    sq += (n * n) as f64;
                    sum += n as f64;
                    continue;
                };
                let mut run = 0usize;
                for step in 1..=n {
                    if on(l, (off + step) % n) {
                        run += 1;
                    } else if run > 0 {
                        sq += (run * run) as f64;
                        sum += run as f64;
                        run = 0;
                    }
                }
            }
            if sum > 0.0 { (sq / sum) as f32 } else { 0.0 }
        };
        let warp = mean(picks, ends, &|i, j| self.warp_on_top(side, i, j));
        let weft = mean(ends, picks, &|j, i| !self.warp_on_top(side, i, j));
        (warp, weft)
    }

    /// The longest floats on `side` and where they start, counting only the ends `woven`
    /// says are in the cloth: an unthreaded end is not woven, so a weft float runs on past it
    /// and it floats nowhere itself. Runs wrap round the repeat, as in the cloth.
    pub fn float_report(&self, side: Side, woven: &[bool]) -> FloatReport {
        let (ends, picks) = (self.ends, self.picks);
        let is_woven = |i: usize| woven.get(i).copied().unwrap_or(true);
        let top = |i: usize, j: usize| self.warp_on_top(side, i, j);
        let mut report = FloatReport::default();
        for i in (0..ends).filter(|&i| is_woven(i)) {
            let mut run = 0;
            for jj in 0..2 * picks {
                let j = jj % picks;
                run = if top(i, j) { run + 1 } else { 0 };
                if run > report.warp.length && run <= picks {
                    let start = (jj + 1 - run) % picks;
                    report.warp = FloatAt {
                        length: run,
                        end: i,
                        pick: start,
                    };
                }
            }
        }
        let order: Vec<usize> = (0..ends).filter(|&i| is_woven(i)).collect();
        let n = order.len();
        for j in 0..picks {
            let mut run = 0;
            for kk in 0..2 * n {
                let i = order[kk % n];
                run = if top(i, j) { 0 } else { run + 1 };
                if run > report.weft.length && run <= n {
                    report.weft = FloatAt {
                        length: run,
                        end: order[(kk + 1 - run) % n],
                        pick: j,
                    };
                }
            }
        }
        report
    }

    /// The longest floats seen from `side`, counted around the repeat (the cloth repeats the
    /// draft), and capped at the repeat when a thread never interlaces.
    pub fn longest_floats(&self, side: Side) -> Floats {
        let (ends, picks) = (self.ends, self.picks);
        let top = |i: usize, j: usize| self.warp_on_top(side, i, j);
        // Warp floats: one run counter per end, over two passes of the picks so that a float
        // crossing the edge of the repeat counts whole.
        let mut run = vec![0usize; ends];
        let mut warp = 0;
        for jj in 0..2 * picks {
            let j = jj % picks;
            for (i, r) in run.iter_mut().enumerate() {
                *r = if top(i, j) { *r + 1 } else { 0 };
                warp = warp.max(*r);
            }
        }
        let mut weft = 0;
        for j in 0..picks {
            let mut r = 0;
            for ii in 0..2 * ends {
                r = if top(ii % ends, j) { 0 } else { r + 1 };
                weft = weft.max(r);
            }
        }
        Floats {
            warp: warp.min(picks),
            weft: weft.min(ends),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A float's length and place; an end that is not woven neither stops a weft float nor
    /// floats itself.
    #[test]
    fn floats_are_placed_and_skip_unwoven_ends() {
        let up = vec![
            vec![true, false, false, false],
            vec![false, true, true, true],
            vec![false, true, true, true],
        ];
        let white = Rgb8([255, 255, 255]);
        let w = Weave::from_drawdown(&up, white, white, 0.5, 0.9);
        let all = w.float_report(Side::Front, &[true; 4]);
        // Pick 1 floats over ends 2–4; end 2 (and 3, 4) floats over picks 2–3.
        assert_eq!(
            all.weft,
            FloatAt {
                length: 3,
                end: 1,
                pick: 0
            }
        );
        assert_eq!(
            all.warp,
            FloatAt {
                length: 2,
                end: 1,
                pick: 1
            }
        );
        // Without end 3 the weft float is two ends long.
        let some = w.float_report(Side::Front, &[true, true, false, true]);
        assert_eq!(some.weft.length, 2);
        assert_eq!(some.weft.end, 1);
        // On the back, end 1 shows where it was down on the front: picks 2–3.
        let back = w.float_report(Side::Back, &[true; 4]);
        assert_eq!(
            back.warp,
            FloatAt {
                length: 2,
                end: 0,
                pick: 1
            }
        );
    }
}
