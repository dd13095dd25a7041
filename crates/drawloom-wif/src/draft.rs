//! The [`Draft`]: what a WIF file says, normalised.
//!
//! Everything here is what the file states, after the repairs the reader makes (each reported
//! as a warning): counts are at least as large as the data they index, lists hold no zeros, the
//! thread numbering starts at 1 and is stored 0-based in vectors. Per-thread values are kept
//! sparse, as overrides of the `[WARP]`/`[WEFT]` defaults, so a draft written back out says
//! what the original said; the `resolved_*` methods apply the defaults.

/// Length units of `[WARP]`/`[WEFT]` spacing and thickness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// 1/720 inch (a tenth of a typographic point).
    Decipoints,
    /// 25.4 mm.
    Inches,
    /// 10 mm.
    Centimeters,
}

impl Units {
    /// Millimetres per unit.
    pub fn mm(self) -> f64 {
        match self {
            Units::Decipoints => 25.4 / 720.0,
            Units::Inches => 25.4,
            Units::Centimeters => 10.0,
        }
    }

    /// The spelling WIF uses.
    pub fn wif_name(self) -> &'static str {
        match self {
            Units::Decipoints => "Decipoints",
            Units::Inches => "Inches",
            Units::Centimeters => "Centimeters",
        }
    }

    pub(crate) fn parse(s: &str) -> Option<Units> {
        match s.trim().to_ascii_lowercase().as_str() {
            "decipoints" | "decipoint" => Some(Units::Decipoints),
            "inches" | "inch" => Some(Units::Inches),
            "centimeters" | "centimetres" | "centimeter" | "centimetre" => Some(Units::Centimeters),
            _ => None,
        }
    }
}

/// An 8-bit sRGB colour, as WIF colour tables mean them once `Range` is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgb8(pub [u8; 3]);

impl Rgb8 {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0[0], self.0[1], self.0[2])
    }
}

/// Colour used for warp threads when a draft has no colours at all: an indigo, so that warp
/// and weft read apart in the drawdown (weaving programs draw warp-up cells dark).
pub const DEFAULT_WARP_COLOR: Rgb8 = Rgb8([38, 52, 110]);
/// Colour used for weft threads when a draft has no colours at all: undyed cotton.
pub const DEFAULT_WEFT_COLOR: Rgb8 = Rgb8([236, 228, 208]);

/// `[COLOR PALETTE]` and `[COLOR TABLE]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColorTable {
    /// `Entries`: the declared table size (an upper bound; real tables can be shorter).
    pub entries: u32,
    /// `Range`: the value of a component that means 0 and the one that means 255.
    pub range: (u32, u32),
    /// Rows, `rows[k]` is colour index `k + 1`; `None` where the table has no such row.
    pub rows: Vec<Option<[u32; 3]>>,
}

impl ColorTable {
    /// The colour at a 1-based index, scaled to 8-bit by `(v - min) * 255 / (max - min)`.
    pub fn rgb8(&self, index: u32) -> Option<Rgb8> {
        let row = (*self.rows.get((index as usize).checked_sub(1)?)?)?;
        let (lo, hi) = self.range;
        let span = f64::from(hi.saturating_sub(lo)).max(1.0);
        let scale = |v: u32| -> u8 {
            let t = f64::from(v.clamp(lo, hi) - lo) / span;
            (t * 255.0).round() as u8
        };
        Some(Rgb8([scale(row[0]), scale(row[1]), scale(row[2])]))
    }

    /// Whether the 1-based index names a row.
    pub fn has(&self, index: u32) -> bool {
        (index as usize)
            .checked_sub(1)
            .and_then(|k| self.rows.get(k))
            .is_some_and(Option::is_some)
    }
}

/// The defaults of `[WARP]` or `[WEFT]`, and the per-thread overrides of the data sections.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ThreadSet {
    /// `Threads`: ends (warp) or picks (weft).
    pub count: usize,
    /// `Color`: default colour index.
    pub color: Option<u32>,
    /// `Units` of spacing and thickness.
    pub units: Option<Units>,
    /// `Spacing`: default centre-to-centre distance, in `units`.
    pub spacing: Option<f64>,
    /// `Thickness`: default visual width, in `units`.
    pub thickness: Option<f64>,
    /// `Spacing Zoom`: default spacing magnification.
    pub spacing_zoom: Option<u32>,
    /// `Thickness Zoom`: default thickness magnification.
    pub thickness_zoom: Option<u32>,
    /// `Symbol`: default symbol (a byte, from any of WIF's symbol spellings).
    pub symbol: Option<u8>,
    /// `Symbol Number`: default index into the symbol table.
    pub symbol_number: Option<u32>,
    /// `[WARP COLORS]`/`[WEFT COLORS]`, per thread.
    pub colors: Vec<Option<u32>>,
    /// `[… SPACING]`, per thread, in `units`.
    pub spacings: Vec<Option<f64>>,
    /// `[… THICKNESS]`, per thread, in `units`.
    pub thicknesses: Vec<Option<f64>>,
    /// `[… SPACING ZOOM]`, per thread.
    pub spacing_zooms: Vec<Option<u32>>,
    /// `[… THICKNESS ZOOM]`, per thread.
    pub thickness_zooms: Vec<Option<u32>>,
    /// `[… SYMBOLS]`, per thread.
    pub symbols: Vec<Option<u32>>,
    /// `[… SYMBOL PALETTE]` `Entries`.
    pub symbol_entries: Option<u32>,
    /// `[… SYMBOL TABLE]`: `symbol_table[k]` is symbol number `k + 1`.
    pub symbol_table: Vec<Option<u8>>,
}

impl ThreadSet {
    /// A set of `count` threads with no values of their own.
    pub fn new(count: usize) -> Self {
        ThreadSet {
            count,
            ..Default::default()
        }
    }

    /// Make every per-thread vector exactly `count` long.
    pub(crate) fn fit(&mut self) {
        let n = self.count;
        self.colors.resize(n, None);
        self.spacings.resize(n, None);
        self.thicknesses.resize(n, None);
        self.spacing_zooms.resize(n, None);
        self.thickness_zooms.resize(n, None);
        self.symbols.resize(n, None);
    }

    /// The colour index of thread `i` (0-based), override or default.
    #[inline]
    pub fn color_index(&self, i: usize) -> Option<u32> {
        self.colors.get(i).copied().flatten().or(self.color)
    }

    /// Millimetres per unit (centimetres when the file names none).
    #[inline]
    fn unit_mm(&self) -> f64 {
        self.units.unwrap_or(Units::Centimeters).mm()
    }

    /// Spacing of thread `i` (0-based) in millimetres, when the file gives one.
    ///
    /// A zoom multiplies the base value: WIF calls zoom "a magnification factor applied to
    /// the base" and gives no other rule; no program in our corpus writes one.
    #[inline]
    pub fn spacing_mm(&self, i: usize) -> Option<f64> {
        let base = self.spacings.get(i).copied().flatten().or(self.spacing)?;
        let zoom = self
            .spacing_zooms
            .get(i)
            .copied()
            .flatten()
            .or(self.spacing_zoom)
            .unwrap_or(1);
        Some(base * f64::from(zoom) * self.unit_mm())
    }

    /// Thickness of thread `i` (0-based) in millimetres, when the file gives one.
    #[inline]
    pub fn thickness_mm(&self, i: usize) -> Option<f64> {
        let base = self
            .thicknesses
            .get(i)
            .copied()
            .flatten()
            .or(self.thickness)?;
        let zoom = self
            .thickness_zooms
            .get(i)
            .copied()
            .flatten()
            .or(self.thickness_zoom)
            .unwrap_or(1);
        Some(base * f64::from(zoom) * self.unit_mm())
    }

    /// Whether any spacing or thickness is given at all.
    pub fn has_measures(&self) -> bool {
        self.spacing.is_some()
            || self.thickness.is_some()
            || self.spacings.iter().any(Option::is_some)
            || self.thicknesses.iter().any(Option::is_some)
    }
}

/// Rows of short lists of numbers (the shafts of each end, the treadles of each pick, …),
/// stored flat: one allocation for a whole section instead of one per line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rows {
    offsets: Vec<u32>, // len + 1 entries
    values: Vec<u32>,
}

impl Default for Rows {
    fn default() -> Self {
        Rows::new()
    }
}

impl Rows {
    /// No rows.
    pub fn new() -> Rows {
        Rows {
            offsets: vec![0],
            values: Vec::new(),
        }
    }

    /// `n` empty rows.
    pub fn empty(n: usize) -> Rows {
        Rows {
            offsets: vec![0; n + 1],
            values: Vec::new(),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `k`, if there is one.
    pub fn get(&self, k: usize) -> Option<&[u32]> {
        let (a, b) = (*self.offsets.get(k)?, *self.offsets.get(k + 1)?);
        Some(&self.values[a as usize..b as usize])
    }

    /// Append a row.
    pub fn push(&mut self, row: &[u32]) {
        self.values.extend_from_slice(row);
        self.offsets.push(self.values.len() as u32);
    }

    /// Make it `n` rows long, dropping rows or adding empty ones.
    pub fn resize(&mut self, n: usize) {
        if n < self.len() {
            self.offsets.truncate(n + 1);
            let end = self.offsets[n] as usize;
            self.values.truncate(end);
        } else {
            let end = *self.offsets.last().unwrap_or(&0);
            self.offsets.resize(n + 1, end);
        }
    }

    /// The rows in order.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> + '_ {
        self.offsets
            .windows(2)
            .map(|w| &self.values[w[0] as usize..w[1] as usize])
    }

    /// Every number of every row.
    pub fn values(&self) -> &[u32] {
        &self.values
    }
}

impl std::ops::Index<usize> for Rows {
    type Output = [u32];
    fn index(&self, k: usize) -> &[u32] {
        let a = self.offsets[k] as usize;
        let b = self.offsets[k + 1] as usize;
        &self.values[a..b]
    }
}

impl<R: AsRef<[u32]>> FromIterator<R> for Rows {
    fn from_iter<I: IntoIterator<Item = R>>(iter: I) -> Rows {
        let mut rows = Rows::new();
        for r in iter {
            rows.push(r.as_ref());
        }
        rows
    }
}

impl From<Vec<Vec<u32>>> for Rows {
    fn from(v: Vec<Vec<u32>>) -> Rows {
        v.iter().collect()
    }
}

/// `[TEXT]`.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Text {
    /// `Title` (WIF writes line breaks in titles as `//`).
    pub title: Option<String>,
    /// `Author`.
    pub author: Option<String>,
    /// `Address`.
    pub address: Option<String>,
    /// `EMail`.
    pub email: Option<String>,
    /// `Telephone`.
    pub telephone: Option<String>,
    /// `FAX`.
    pub fax: Option<String>,
}

/// Which description of the shed the draft carries and the drawdown uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lifting {
    /// Tie-up plus treadling (a treadle loom).
    TieupTreadling,
    /// Lift plan (a dobby or table loom).
    Liftplan,
}

/// A weaving draft, as read from a WIF file.
#[derive(Clone, Debug, PartialEq)]
pub struct Draft {
    /// `[WIF] Version`.
    pub version: String,
    /// `[WIF] Date` (opaque text: the spec wants its own date, programs write theirs).
    pub date: String,
    /// `[WIF] Developers`.
    pub developers: String,
    /// `[WIF] Source Program`.
    pub source_program: Option<String>,
    /// `[WIF] Source Version`.
    pub source_version: Option<String>,
    /// `[TEXT]`.
    pub text: Text,
    /// `[NOTES]`, one string per line, in key order.
    pub notes: Vec<String>,
    /// `[WEAVING] Shafts`.
    pub shafts: u32,
    /// `[WEAVING] Treadles` (0 for a lift-plan draft).
    pub treadles: u32,
    /// `[WEAVING] Rising Shed`: true when the tie-up or lift plan names shafts that rise.
    pub rising_shed: bool,
    /// `[COLOR PALETTE]` with `[COLOR TABLE]`, when the file has colours.
    pub colors: Option<ColorTable>,
    /// `[WARP]` and the per-end sections.
    pub warp: ThreadSet,
    /// `[WEFT]` and the per-pick sections.
    pub weft: ThreadSet,
    /// `[THREADING]`: per end, the shafts it is drawn through (empty: unthreaded).
    pub threading: Rows,
    /// `[TIEUP]`: per treadle, the shafts it is tied to. Empty when the draft has no tie-up.
    pub tieup: Rows,
    /// `[TREADLING]`: per pick, the treadles pressed. `None` when absent.
    pub treadling: Option<Rows>,
    /// `[LIFTPLAN]`: per pick, the shafts lifted. `None` when absent.
    pub liftplan: Option<Rows>,
    /// Which of treadling and lift plan the drawdown uses.
    pub lifting: Lifting,
    /// Names of `[PRIVATE …]` and other unknown sections the file carried (not written back).
    pub skipped_sections: Vec<String>,
}

impl Draft {
    /// An empty draft of `ends × picks`, lifted by a lift plan, with the header constants of
    /// WIF 1.1. Useful as a start for drafts made in code.
    pub fn new(ends: usize, picks: usize, shafts: u32) -> Draft {
        Draft {
            version: "1.1".to_string(),
            date: "April 20, 1997".to_string(),
            developers: "wif@mhsoft.com".to_string(),
            source_program: Some("drawloom".to_string()),
            source_version: Some(env!("CARGO_PKG_VERSION").to_string()),
            text: Text::default(),
            notes: Vec::new(),
            shafts,
            treadles: 0,
            rising_shed: true,
            colors: None,
            warp: {
                let mut t = ThreadSet::new(ends);
                t.fit();
                t
            },
            weft: {
                let mut t = ThreadSet::new(picks);
                t.fit();
                t
            },
            threading: Rows::empty(ends),
            tieup: Rows::new(),
            treadling: None,
            liftplan: Some(Rows::empty(picks)),
            lifting: Lifting::Liftplan,
            skipped_sections: Vec::new(),
        }
    }

    /// Number of ends (warp threads).
    pub fn ends(&self) -> usize {
        self.warp.count
    }

    /// Number of picks (weft threads).
    pub fn picks(&self) -> usize {
        self.weft.count
    }

    /// Shafts lifted (rising shed) or lowered (sinking shed) on pick `j` (0-based), by the
    /// description in [`Draft::lifting`].
    pub fn shafts_on_pick(&self, j: usize) -> Vec<u32> {
        let mut out = Vec::new();
        self.shafts_on_pick_into(j, &mut out);
        out
    }

    /// What pick `j` (0-based) says in the description the drawdown uses: the treadles pressed
    /// (tie-up and treadling) or the shafts lifted (lift plan). Two picks with the same row
    /// weave alike.
    pub fn lifting_row(&self, j: usize) -> &[u32] {
        let rows = match self.lifting {
            Lifting::Liftplan => self.liftplan.as_ref(),
            Lifting::TieupTreadling => self.treadling.as_ref(),
        };
        rows.and_then(|r| r.get(j)).unwrap_or(&[])
    }

    /// [`Draft::shafts_on_pick`] into a buffer that is reused (cleared first).
    pub fn shafts_on_pick_into(&self, j: usize, out: &mut Vec<u32>) {
        out.clear();
        match self.lifting {
            Lifting::Liftplan => {
                if let Some(row) = self.liftplan.as_ref().and_then(|l| l.get(j)) {
                    out.extend_from_slice(row);
                }
            }
            Lifting::TieupTreadling => {
                if let Some(row) = self.treadling.as_ref().and_then(|t| t.get(j)) {
                    for &t in row {
                        if let Some(tied) =
                            (t as usize).checked_sub(1).and_then(|k| self.tieup.get(k))
                        {
                            out.extend_from_slice(tied);
                        }
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The colour of every end, 8-bit sRGB (the default warp colour where the draft has none).
    pub fn warp_colors(&self) -> Vec<Rgb8> {
        self.thread_colors(&self.warp, DEFAULT_WARP_COLOR)
    }

    /// The colour of every pick, 8-bit sRGB (the default weft colour where the draft has none).
    pub fn weft_colors(&self) -> Vec<Rgb8> {
        self.thread_colors(&self.weft, DEFAULT_WEFT_COLOR)
    }

    /// Each thread's colour, with the table scaled once rather than once per thread.
    fn thread_colors(&self, set: &ThreadSet, fallback: Rgb8) -> Vec<Rgb8> {
        let scaled: Vec<Option<Rgb8>> = self.colors.as_ref().map_or_else(Vec::new, |t| {
            (1..=t.rows.len() as u32).map(|k| t.rgb8(k)).collect()
        });
        (0..set.count)
            .map(|i| {
                set.color_index(i)
                    .and_then(|k| scaled.get((k as usize).checked_sub(1)?).copied().flatten())
                    .unwrap_or(fallback)
            })
            .collect()
    }
}
