//! From sections to a [`Draft`], with every repair reported.
//!
//! The choices this reader makes where WIF 1.1 is silent or real files break it (each one a
//! warning with its kind, see [`WarningKind`]):
//!
//! - **Counts.** A missing `Threads`, `Shafts` or `Treadles` is taken from the data. A
//!   threading, treadling or lift-plan line past `Threads`, and a shaft or treadle past
//!   `Shafts`/`Treadles`, extends the count: the data is what the weaver drew. Per-thread
//!   colour, spacing and thickness lines past `Threads` describe no thread and are ignored.
//! - **Numbering.** A data section with a key `0` is numbered from 0 (the "Glassner" files, the
//!   hand-made `wolfram.wif`); its keys are shifted by one. When the tie-up is numbered from 0,
//!   so are the treadle numbers in the treadling.
//! - **Lists.** A `0` inside a list of shafts or treadles means "none" and is dropped. An empty
//!   value is an empty list.
//! - **Shed.** An absent `Rising Shed` means rising (the spec's boolean rule says sinking, but
//!   every program we know means rising).
//! - **Treadling and lift plan.** When a file has both, the tie-up and treadling are used (the
//!   WeaveIt author's rule: a lift plan written beside them is derived from them), unless the
//!   treadling presses a treadle that has no tie-up, in which case the lift plan is used. A
//!   disagreement between the two is reported with the first pick that differs.
//! - **Colours.** `Range` scales components by `(v − min)·255/(max − min)`; components outside
//!   it are clamped. A table with no `[COLOR PALETTE]` is read with the range its values fit
//!   (0–255, 0–999 or 0–65535). Colour lines are read for their first integer only. A colour
//!   index not in the table is an **error** when a woven thread uses it (an end up to the last
//!   threaded one, a pick up to the last treadled one): the draft would be drawn in a colour the
//!   file does not define. On threads past those, it is a warning, and the thread takes the
//!   default colour.
//! - **Units.** Spacing without `Units` is read as centimetres (what 100 of our 119 files with
//!   units say). Unknown units drop the measures.
//!
//! What cannot be repaired is an error: a value that must be a number and is not, a draft
//! with neither treadling nor lift plan, a treadling with no tie-up, a treadle with no tie-up,
//! colours with no colour table, and anything past the [`Limits`].

use std::collections::BTreeMap;

use crate::Limits;
use crate::diag::{Diagnostics, ErrorKind, WarningKind, WifError};
use crate::draft::{ColorTable, Draft, Lifting, Rows, Text, ThreadSet, Units};
use crate::lex::{Entry, Section};

type Result<T> = std::result::Result<T, WifError>;

/// Sections whose lines are data this reader understands.
const KNOWN: &[&str] = &[
    "WIF",
    "CONTENTS",
    "COLOR PALETTE",
    "COLOR TABLE",
    "WARP SYMBOL PALETTE",
    "WEFT SYMBOL PALETTE",
    "WARP SYMBOL TABLE",
    "WEFT SYMBOL TABLE",
    "TEXT",
    "WEAVING",
    "WARP",
    "WEFT",
    "NOTES",
    "TIEUP",
    "THREADING",
    "TREADLING",
    "LIFTPLAN",
    "WARP COLORS",
    "WEFT COLORS",
    "WARP SPACING",
    "WEFT SPACING",
    "WARP THICKNESS",
    "WEFT THICKNESS",
    "WARP SPACING ZOOM",
    "WEFT SPACING ZOOM",
    "WARP THICKNESS ZOOM",
    "WEFT THICKNESS ZOOM",
    "WARP SYMBOLS",
    "WEFT SYMBOLS",
];

/// Sections the spec reserves or dropped: accepted and ignored without a word.
const RESERVED: &[&str] = &[
    "BITMAP IMAGE",
    "BITMAP FILE",
    "BITMAP IMAGE DATA",
    "TRANSLATIONS",
    "DESIGN",
];

/// Keys the spec marks obsolete, or that programs write and mean nothing to us.
const OBSOLETE_KEYS: &[&str] = &["FORM", "PROFILE", "COLORS", "PALETTE", "COLORMIX"];

/// The part of a numeric value before any `;` comment, trimmed.
fn numeric(value: &str) -> &str {
    let end = value.bytes().position(|b| b == b';').unwrap_or(value.len());
    value[..end].trim_ascii()
}

fn bad(entry: &Entry<'_>, what: &str) -> WifError {
    WifError::new(
        entry.line,
        ErrorKind::BadValue,
        format!(
            "{} = {:?}: expected {what}",
            entry.key.to_lowercase(),
            entry.value
        ),
    )
}

fn parse_u64(entry: &Entry<'_>) -> Result<u64> {
    let v = numeric(entry.value);
    let v = v.strip_prefix('+').unwrap_or(v);
    v.parse::<u64>().map_err(|_| bad(entry, "a whole number"))
}

fn parse_u32(entry: &Entry<'_>) -> Result<u32> {
    u32::try_from(parse_u64(entry)?).map_err(|_| bad(entry, "a whole number below 2^32"))
}

fn parse_real(entry: &Entry<'_>) -> Result<f64> {
    let v = numeric(entry.value);
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(bad(entry, "a number")),
    }
}

fn parse_bool_str(v: &str) -> Option<bool> {
    match numeric(v).to_ascii_lowercase().as_str() {
        "true" | "on" | "yes" | "1" => Some(true),
        "false" | "off" | "no" | "0" => Some(false),
        _ => None,
    }
}

fn parse_bool(entry: &Entry<'_>) -> Result<bool> {
    parse_bool_str(entry.value).ok_or_else(|| bad(entry, "true or false"))
}

/// A comma-separated list of whole numbers. Empty items (`1,,2`, a trailing comma) are
/// skipped; the list length is bounded by `limit`. Parsed byte by byte: lists are most of a
/// WIF file.
fn parse_list(entry: &Entry<'_>, limit: usize) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    parse_list_into(entry, limit, &mut out)?;
    Ok(out)
}

/// [`parse_list`], appending to `out`; returns how many numbers were read.
fn parse_list_into(entry: &Entry<'_>, limit: usize, out: &mut Vec<u32>) -> Result<usize> {
    let first = out.len();
    let mut current: Option<u32> = None;
    let mut ended = false; // blanks after the digits of an item
    let push = |n: Option<u32>, out: &mut Vec<u32>| -> Result<()> {
        if let Some(n) = n {
            if out.len() - first >= limit {
                return Err(WifError::new(
                    entry.line,
                    ErrorKind::TooLarge,
                    format!("a list longer than {limit} numbers"),
                ));
            }
            out.push(n);
        }
        Ok(())
    };
    let not_list = || bad(entry, "a comma-separated list of whole numbers");
    for b in entry.value.bytes() {
        match b {
            b'0'..=b'9' => {
                if ended {
                    return Err(not_list());
                }
                let d = u32::from(b - b'0');
                current = Some(
                    current
                        .unwrap_or(0)
                        .checked_mul(10)
                        .and_then(|n| n.checked_add(d))
                        .ok_or_else(not_list)?,
                );
            }
            b',' => {
                push(current.take(), out)?;
                ended = false;
            }
            b' ' | b'\t' => ended = current.is_some(),
            b';' => break,
            _ => return Err(not_list()),
        }
    }
    push(current, out)?;
    Ok(out.len() - first)
}

/// The first whole number of a value (colour lines may carry an obsolete `,R,G,B`).
fn parse_first_u32(entry: &Entry<'_>, diag: &mut Diagnostics, scope: &str) -> Result<u32> {
    let v = numeric(entry.value);
    let (first, rest) = match v.bytes().position(|b| b == b',') {
        Some(k) => (v[..k].trim_ascii(), Some(&v[k + 1..])),
        None => (v, None),
    };
    if rest.is_some() {
        diag.warn_folded(
            scope,
            entry.line,
            WarningKind::ObsoleteForm,
            "colour line with an obsolete R,G,B part; only the index is read",
        );
    }
    first
        .parse::<u32>()
        .map_err(|_| bad(entry, "a colour index"))
}

/// A WIF symbol: a numeral or bare character, a quoted character, or `#code`.
fn parse_symbol(entry: &Entry<'_>) -> Result<u8> {
    let v = numeric(entry.value);
    let bytes = v.as_bytes();
    if let Some(code) = v.strip_prefix('#').filter(|c| !c.is_empty()) {
        return code
            .trim()
            .parse::<u8>()
            .map_err(|_| bad(entry, "a symbol (#0 to #255)"));
    }
    match bytes {
        [b'\'', c, b'\''] => Ok(*c),
        [c] => Ok(*c),
        _ => {
            // `'` + space + `'` survives trimming only in the raw value.
            if entry.value.trim_start().starts_with("' '") {
                Ok(b' ')
            } else {
                Err(bad(entry, "a symbol"))
            }
        }
    }
}

/// The data lines of a section as `(index, entry)` with a 0-based index, skipping lines whose
/// key is not a number (with a warning) and shifting 0-based sections.
fn keyed<'a, 't>(
    section: &'a Section<'t>,
    diag: &mut Diagnostics,
) -> (Vec<(usize, &'a Entry<'t>)>, bool) {
    let mut out = Vec::with_capacity(section.entries.len());
    let mut zero_based = false;
    for e in &section.entries {
        match e.key.parse::<usize>() {
            Ok(k) => {
                zero_based |= k == 0;
                out.push((k, e));
            }
            Err(_) => diag.warn(
                e.line,
                WarningKind::BadKey,
                format!(
                    "[{}] line ignored: key {:?} is not a number",
                    section.name, e.key
                ),
            ),
        }
    }
    if zero_based {
        diag.warn(
            section.line,
            WarningKind::ZeroBasedKeys,
            format!(
                "[{}] has a key 0, so it is read as numbered from 0",
                section.name
            ),
        );
    } else {
        for (k, _) in &mut out {
            *k -= 1;
        }
    }
    // Later duplicates win: keep the last entry of each key, warn for the others. Most files
    // number their lines in order, which rules duplicates out at once.
    if out.windows(2).all(|w| w[0].0 < w[1].0) {
        return (out, zero_based);
    }
    let mut seen: BTreeMap<usize, usize> = BTreeMap::new();
    let mut keep = vec![true; out.len()];
    for (pos, (k, e)) in out.iter().enumerate() {
        if let Some(prev) = seen.insert(*k, pos) {
            keep[prev] = false;
            diag.warn_folded(
                &format!("dup@{}", section.name),
                e.line,
                WarningKind::DuplicateKey,
                format!(
                    "[{}] key {} given again (first at line {}); the later value is used",
                    section.name, e.key, out[prev].1.line
                ),
            );
        }
    }
    let out = out
        .into_iter()
        .zip(keep)
        .filter_map(|(x, k)| k.then_some(x))
        .collect();
    (out, zero_based)
}

/// Warn once for each key of a key=value section that appears twice.
fn warn_duplicate_keys(section: &Section<'_>, diag: &mut Diagnostics) {
    for (i, e) in section.entries.iter().enumerate() {
        if let Some(first) = section.entries[..i].iter().find(|p| p.key == e.key) {
            diag.warn(
                e.line,
                WarningKind::DuplicateKey,
                format!(
                    "[{}] {} given again (first at line {}); the later value is used",
                    section.name,
                    e.key.to_lowercase(),
                    first.line
                ),
            );
        }
    }
}

struct Reader<'a> {
    sections: &'a [Section<'a>],
    limits: &'a Limits,
    diag: Diagnostics,
}

impl<'a> Reader<'a> {
    fn section(&self, name: &str) -> Option<&'a Section<'a>> {
        self.sections.iter().find(|s| s.name == name)
    }

    /// A data section that exists and holds at least one line.
    fn data(&self, name: &str) -> Option<&'a Section<'a>> {
        self.section(name).filter(|s| !s.entries.is_empty())
    }

    fn check_count(&self, line: usize, what: &str, n: u64, limit: usize) -> Result<usize> {
        if n > limit as u64 {
            return Err(WifError::new(
                line,
                ErrorKind::TooLarge,
                format!("{what} is {n}, over the limit of {limit}"),
            ));
        }
        Ok(n as usize)
    }

    fn string(&self, section: &str, key: &str) -> Option<String> {
        self.section(section)
            .and_then(|s| s.get(key))
            .map(|e| e.value.to_string())
            .filter(|v| !v.is_empty())
    }

    fn read(mut self) -> Result<(Draft, Vec<crate::Warning>)> {
        self.classify_sections();
        let version = self
            .string("WIF", "VERSION")
            .unwrap_or_else(|| "1.1".to_string());
        if numeric(&version) != "1.1" {
            let line = self
                .section("WIF")
                .and_then(|s| s.get("VERSION"))
                .map_or(0, |e| e.line);
            self.diag.warn(
                line,
                WarningKind::OtherVersion,
                format!("WIF version {version:?}; read as 1.1"),
            );
        }
        for name in [
            "WIF",
            "CONTENTS",
            "WEAVING",
            "WARP",
            "WEFT",
            "COLOR PALETTE",
            "TEXT",
        ] {
            if let Some(s) = self.section(name) {
                warn_duplicate_keys(s, &mut self.diag);
            }
        }
        let text = Text {
            title: self.string("TEXT", "TITLE"),
            author: self.string("TEXT", "AUTHOR"),
            address: self.string("TEXT", "ADDRESS"),
            email: self.string("TEXT", "EMAIL"),
            telephone: self.string("TEXT", "TELEPHONE"),
            fax: self.string("TEXT", "FAX"),
        };
        let notes = match self.section("NOTES") {
            Some(s) => {
                let (lines, _) = keyed(s, &mut self.diag);
                let mut lines: Vec<_> = lines;
                lines.sort_by_key(|(k, _)| *k);
                lines
                    .into_iter()
                    .map(|(_, e)| e.value.to_string())
                    .collect()
            }
            None => Vec::new(),
        };

        // Structure first: it fixes the counts that everything else is checked against.
        let list_limit = self.limits.max_shafts.max(self.limits.max_treadles) as usize;
        let mut warp = self.thread_defaults("WARP")?;
        let mut weft = self.thread_defaults("WEFT")?;
        let threading = self.indexed_lists("THREADING", list_limit)?;
        let tieup = self.indexed_lists("TIEUP", list_limit)?;
        let mut treadling = self.indexed_lists("TREADLING", list_limit)?;
        let liftplan = self.indexed_lists("LIFTPLAN", list_limit)?;

        // Treadle numbers follow the tie-up's numbering.
        if let (Some(t), Some(tr)) = (&tieup, &mut treadling)
            && t.zero_based
        {
            for v in &mut tr.values {
                *v += 1;
            }
        }

        let threading = threading.map(|mut t| {
            t.drop_zeros(&mut self.diag, "THREADING");
            t
        });
        let tieup = tieup.map(|mut t| {
            t.drop_zeros(&mut self.diag, "TIEUP");
            t
        });
        let treadling = treadling.map(|mut t| {
            t.drop_zeros(&mut self.diag, "TREADLING");
            t
        });
        let liftplan = liftplan.map(|mut t| {
            t.drop_zeros(&mut self.diag, "LIFTPLAN");
            t
        });

        // Which description lifts the shafts.
        let has_treadling = treadling.as_ref().is_some_and(|t| !t.rows.is_empty());
        let has_liftplan = liftplan.as_ref().is_some_and(|t| !t.rows.is_empty());
        let tieup_section = self.section("TIEUP");
        let mut lifting = match (has_treadling, has_liftplan) {
            (false, false) => {
                return Err(WifError::new(
                    0,
                    ErrorKind::Missing,
                    "the draft has neither a treadling nor a lift plan, so no drawdown",
                ));
            }
            (false, true) => Lifting::Liftplan,
            (true, lp) => {
                if tieup_section.is_none() {
                    if lp {
                        self.diag.warn(
                            0,
                            WarningKind::BothLiftplanAndTreadling,
                            "treadling without a tie-up; the lift plan is used",
                        );
                        Lifting::Liftplan
                    } else {
                        return Err(WifError::new(
                            self.section("TREADLING").map_or(0, |s| s.line),
                            ErrorKind::Missing,
                            "the draft has a treadling but no [TIEUP], so no drawdown",
                        ));
                    }
                } else {
                    Lifting::TieupTreadling
                }
            }
        };

        // Counts.
        let weaving = self.section("WEAVING");
        let weaving_line = weaving.map_or(0, |s| s.line);
        let declared_shafts = match weaving.and_then(|s| s.get("SHAFTS")) {
            Some(e) => Some((parse_u32(e)?, e.line)),
            None => None,
        };
        let declared_treadles = match weaving.and_then(|s| s.get("TREADLES")) {
            Some(e) => Some((parse_u32(e)?, e.line)),
            None => None,
        };
        let rising_shed = match weaving.and_then(|s| s.get("RISING SHED")) {
            Some(e) => parse_bool(e)?,
            None => {
                self.diag.warn(
                    weaving_line,
                    WarningKind::RisingShedAssumed,
                    "no Rising Shed key; a rising shed is assumed",
                );
                true
            }
        };
        if let Some(w) = weaving {
            for e in &w.entries {
                if !matches!(e.key.as_ref(), "SHAFTS" | "TREADLES" | "RISING SHED")
                    && !OBSOLETE_KEYS.contains(&e.key.as_ref())
                {
                    self.diag.warn(
                        e.line,
                        WarningKind::UnknownKey,
                        format!("[WEAVING] key {:?} ignored", e.key),
                    );
                }
            }
        }

        // Treadles pressed that the tie-up does not define.
        if lifting == Lifting::TieupTreadling {
            let tied = tieup.as_ref().map_or(0, |t| t.len());
            let declared = declared_treadles.map_or(0, |(n, _)| n as usize);
            if let Some(tr) = &treadling {
                for &(_, e, start, len) in &tr.rows {
                    let list = &tr.values[start..start + len];
                    if let Some(&t) = list.iter().find(|&&t| t as usize > tied.max(declared)) {
                        if has_liftplan {
                            self.diag.warn(
                                e.line,
                                WarningKind::BothLiftplanAndTreadling,
                                format!(
                                    "treadle {t} has no tie-up; the lift plan is used instead of the treadling"
                                ),
                            );
                            lifting = Lifting::Liftplan;
                            break;
                        }
                        return Err(WifError::new(
                            e.line,
                            ErrorKind::Inconsistent,
                            format!(
                                "pick {} presses treadle {t}, but there are {} treadles and the tie-up has no treadle {t}",
                                e.key, declared
                            ),
                        ));
                    }
                }
            }
        }
        if has_treadling && has_liftplan {
            self.diag.warn(
                0,
                WarningKind::BothLiftplanAndTreadling,
                match lifting {
                    Lifting::TieupTreadling => {
                        "the file has both a lift plan and a tie-up with treadling; the tie-up and treadling are used"
                    }
                    Lifting::Liftplan => {
                        "the file has both a lift plan and a tie-up with treadling; the lift plan is used"
                    }
                },
            );
        }

        // Ends and picks.
        let last_threaded = threading.as_ref().map_or(0, |t| t.len());
        let last_lifted = match lifting {
            Lifting::Liftplan => liftplan.as_ref().map_or(0, |t| t.len()),
            Lifting::TieupTreadling => treadling.as_ref().map_or(0, |t| t.len()),
        };
        self.settle_count(&mut warp, "WARP", "ends", last_threaded)?;
        self.settle_count(&mut weft, "WEFT", "picks", last_lifted)?;
        if warp.count == 0 || weft.count == 0 {
            return Err(WifError::new(
                0,
                ErrorKind::Missing,
                format!(
                    "the draft has {} ends and {} picks; nothing to weave",
                    warp.count, weft.count
                ),
            ));
        }
        let cells = warp.count as u64 * weft.count as u64;
        if cells > self.limits.max_cells as u64 {
            return Err(WifError::new(
                0,
                ErrorKind::TooLarge,
                format!(
                    "{} ends × {} picks is {cells} cells, over the limit of {}",
                    warp.count, weft.count, self.limits.max_cells
                ),
            ));
        }
        warp.fit();
        weft.fit();

        let threading = threading.map_or_else(|| Rows::empty(warp.count), |t| t.dense(warp.count));
        let treadling = treadling.map(|t| t.dense(weft.count));
        let liftplan = liftplan.map(|t| t.dense(weft.count));
        let tieup_rows = tieup.map_or_else(Rows::new, |t| {
            let n = t.len();
            t.dense(n)
        });

        // Shafts.
        let max_shaft = threading
            .values()
            .iter()
            .chain(tieup_rows.values())
            .chain(liftplan.iter().flat_map(|l| l.values()))
            .copied()
            .max()
            .unwrap_or(0);
        let shafts = self.settle_limit(
            declared_shafts,
            max_shaft,
            weaving_line,
            "Shafts",
            WarningKind::ShaftBeyondCount,
            self.limits.max_shafts,
        )?;
        let max_treadle = treadling
            .iter()
            .flat_map(|l| l.values())
            .copied()
            .max()
            .unwrap_or(0)
            .max(tieup_rows.len() as u32);
        let treadles = if tieup_rows.is_empty() && treadling.is_none() {
            declared_treadles.map_or(0, |(n, _)| n)
        } else {
            self.settle_limit(
                declared_treadles,
                max_treadle,
                weaving_line,
                "Treadles",
                WarningKind::TreadleBeyondCount,
                self.limits.max_treadles,
            )?
        };
        let mut tieup = tieup_rows;
        if !tieup.is_empty() || lifting == Lifting::TieupTreadling {
            tieup.resize(treadles as usize);
        }

        let colors = self.color_table()?;
        self.measures(&mut warp, "WARP")?;
        self.measures(&mut weft, "WEFT")?;
        self.thread_colors(&mut warp, "WARP", colors.as_ref(), last_threaded, "end")?;
        self.thread_colors(&mut weft, "WEFT", colors.as_ref(), last_lifted, "pick")?;
        self.symbols(&mut warp, "WARP")?;
        self.symbols(&mut weft, "WEFT")?;

        let skipped_sections = self
            .sections
            .iter()
            .filter(|s| !KNOWN.contains(&s.name.as_str()))
            .map(|s| s.name.clone())
            .collect();
        let draft = Draft {
            version,
            date: self.string("WIF", "DATE").unwrap_or_default(),
            developers: self.string("WIF", "DEVELOPERS").unwrap_or_default(),
            source_program: self.string("WIF", "SOURCE PROGRAM"),
            source_version: self.string("WIF", "SOURCE VERSION"),
            text,
            notes,
            shafts,
            treadles,
            rising_shed,
            colors,
            warp,
            weft,
            threading,
            tieup,
            treadling,
            liftplan,
            lifting,
            skipped_sections,
        };
        self.compare_liftplan_treadling(&draft);
        Ok((draft, self.diag.finish()))
    }

    /// Unknown sections get a warning; `[CONTENTS]` is checked against what is present.
    fn classify_sections(&mut self) {
        for s in self.sections {
            let known = KNOWN.contains(&s.name.as_str())
                || RESERVED.contains(&s.name.as_str())
                || s.name.starts_with("PRIVATE")
                || s.name.starts_with("TW ");
            if !known {
                self.diag.warn(
                    s.line,
                    WarningKind::UnknownSection,
                    format!("unknown section [{}] skipped", s.name),
                );
            }
        }
        let Some(contents) = self.section("CONTENTS") else {
            return;
        };
        for e in &contents.entries {
            let listed = parse_bool_str(e.value).unwrap_or(false);
            let present = self.data(&e.key).is_some();
            if listed && !present && !e.key.starts_with("PRIVATE") {
                self.diag.warn(
                    e.line,
                    WarningKind::ContentsMismatch,
                    format!(
                        "[CONTENTS] lists {} but the file has no such section (or it is empty)",
                        e.key
                    ),
                );
            }
        }
    }

    fn thread_defaults(&mut self, name: &str) -> Result<ThreadSet> {
        let mut set = ThreadSet::default();
        let Some(s) = self.section(name) else {
            set.count = usize::MAX; // settled later from the data
            return Ok(set);
        };
        let mut threads_given = false;
        for e in &s.entries {
            match e.key.as_ref() {
                "THREADS" => {
                    let n = parse_u64(e)?;
                    set.count = self.check_count(
                        e.line,
                        &format!("[{name}] Threads"),
                        n,
                        self.limits.max_threads,
                    )?;
                    threads_given = true;
                }
                "COLOR" => {
                    if !numeric(e.value).is_empty() {
                        set.color = Some(parse_first_u32(e, &mut self.diag, name)?);
                    }
                }
                "UNITS" => {
                    let v = numeric(e.value);
                    match Units::parse(v) {
                        Some(u) => set.units = Some(u),
                        None => self.diag.warn(
                            e.line,
                            WarningKind::UnknownUnits,
                            format!("[{name}] Units {v:?} is no WIF unit; its spacing and thickness are ignored"),
                        ),
                    }
                }
                "SPACING" => set.spacing = self.measure(e, name)?,
                "THICKNESS" => set.thickness = self.measure(e, name)?,
                "SPACING ZOOM" => set.spacing_zoom = Some(parse_u32(e)?),
                "THICKNESS ZOOM" => set.thickness_zoom = Some(parse_u32(e)?),
                "SYMBOL" => set.symbol = Some(parse_symbol(e)?),
                "SYMBOL NUMBER" => set.symbol_number = Some(parse_u32(e)?),
                k if OBSOLETE_KEYS.contains(&k) => {}
                _ => self.diag.warn(
                    e.line,
                    WarningKind::UnknownKey,
                    format!("[{name}] key {:?} ignored", e.key),
                ),
            }
        }
        if !threads_given {
            set.count = usize::MAX; // settled later from the data
        }
        // Units named but not understood: the measures mean nothing.
        if s.get("UNITS").is_some() && set.units.is_none() {
            set.spacing = None;
            set.thickness = None;
        }
        Ok(set)
    }

    fn measure(&mut self, e: &Entry<'_>, scope: &str) -> Result<Option<f64>> {
        if numeric(e.value).is_empty() {
            return Ok(None);
        }
        let x = parse_real(e)?;
        if x < 0.0 {
            self.diag.warn_folded(
                &format!("neg@{scope}"),
                e.line,
                WarningKind::BadMeasure,
                format!("negative measure {x} in [{scope}] ignored"),
            );
            return Ok(None);
        }
        Ok(Some(x))
    }

    /// Settle `Threads`: missing, it comes from the data; below the data, the data wins.
    fn settle_count(
        &mut self,
        set: &mut ThreadSet,
        name: &str,
        what: &str,
        from_data: usize,
    ) -> Result<()> {
        let section = self.section(name);
        let line = section
            .and_then(|s| s.get("THREADS"))
            .map(|e| e.line)
            .or(section.map(|s| s.line))
            .unwrap_or(0);
        if set.count == usize::MAX {
            self.diag.warn(
                line,
                WarningKind::MissingCount,
                format!("no [{name}] Threads; {from_data} {what} taken from the data"),
            );
            set.count = from_data;
        } else if from_data > set.count {
            self.diag.warn(
                line,
                WarningKind::ThreadBeyondCount,
                format!(
                    "[{name}] Threads is {} but the draft has {from_data} {what}; extended",
                    set.count
                ),
            );
            set.count = from_data;
        }
        self.check_count(
            line,
            &format!("the number of {what}"),
            set.count as u64,
            self.limits.max_threads,
        )?;
        Ok(())
    }

    fn settle_limit(
        &mut self,
        declared: Option<(u32, usize)>,
        used: u32,
        line: usize,
        what: &str,
        kind: WarningKind,
        limit: u32,
    ) -> Result<u32> {
        let n = match declared {
            None => {
                self.diag.warn(
                    line,
                    WarningKind::MissingCount,
                    format!("no [WEAVING] {what}; {used} taken from the data"),
                );
                used
            }
            Some((n, l)) if used > n => {
                self.diag.warn(
                    l,
                    kind,
                    format!("{what} is {n} but the draft uses {used}; extended"),
                );
                used
            }
            Some((n, _)) => n,
        };
        if n > limit {
            return Err(WifError::new(
                declared.map_or(line, |(_, l)| l),
                ErrorKind::TooLarge,
                format!("{what} is {n}, over the limit of {limit}"),
            ));
        }
        Ok(n)
    }

    fn indexed_lists(&mut self, name: &str, list_limit: usize) -> Result<Option<Lists<'a>>> {
        let Some(s) = self.section(name) else {
            return Ok(None);
        };
        let (rows, zero_based) = keyed(s, &mut self.diag);
        let mut out = Vec::with_capacity(rows.len());
        let mut values = Vec::with_capacity(rows.len() + rows.len() / 2);
        for (k, e) in rows {
            if k >= self
                .limits
                .max_threads
                .max(self.limits.max_treadles as usize)
            {
                return Err(WifError::new(
                    e.line,
                    ErrorKind::TooLarge,
                    format!(
                        "[{name}] key {} is over the limit of {}",
                        e.key, self.limits.max_threads
                    ),
                ));
            }
            if numeric(e.value).is_empty() {
                self.diag.warn_folded(
                    &format!("empty@{name}"),
                    e.line,
                    WarningKind::EmptyValue,
                    format!("[{name}] {} has an empty value, read as none", e.key),
                );
            }
            let start = values.len();
            let len = parse_list_into(e, list_limit, &mut values)?;
            out.push((k, e, start, len));
        }
        Ok(Some(Lists {
            rows: out,
            values,
            zero_based,
        }))
    }

    fn color_table(&mut self) -> Result<Option<ColorTable>> {
        let table = self.section("COLOR TABLE");
        let palette = self.section("COLOR PALETTE");
        let Some(table) = table else {
            return Ok(None);
        };
        let (rows, _) = keyed(table, &mut self.diag);
        let mut max_index = 0usize;
        let mut parsed = Vec::with_capacity(rows.len());
        for (k, e) in rows {
            if k >= self.limits.max_colors {
                return Err(WifError::new(
                    e.line,
                    ErrorKind::TooLarge,
                    format!(
                        "colour index {} is over the limit of {}",
                        e.key, self.limits.max_colors
                    ),
                ));
            }
            let list = parse_list(e, 4)?;
            if list.len() != 3 {
                return Err(bad(e, "three colour components R,G,B"));
            }
            max_index = max_index.max(k + 1);
            parsed.push((k, e.line, [list[0], list[1], list[2]]));
        }
        let largest = parsed
            .iter()
            .flat_map(|(_, _, c)| c.iter().copied())
            .max()
            .unwrap_or(0);
        let fitted = if largest <= 255 {
            (0, 255)
        } else if largest <= 999 {
            (0, 999)
        } else {
            (0, 65535)
        };
        let mut range = None;
        let mut entries = None;
        if let Some(p) = palette {
            for e in &p.entries {
                match e.key.as_ref() {
                    "RANGE" => {
                        let r = parse_list(e, 3)?;
                        if r.len() == 2 && r[1] > r[0] {
                            range = Some((r[0], r[1]));
                        } else {
                            self.diag.warn(
                                e.line,
                                WarningKind::PaletteIncomplete,
                                format!(
                                    "Range {:?} is not min,max with max > min; {}..{} assumed",
                                    e.value, fitted.0, fitted.1
                                ),
                            );
                        }
                    }
                    "ENTRIES" => entries = Some(parse_u32(e)?),
                    k if OBSOLETE_KEYS.contains(&k) => {}
                    _ => self.diag.warn(
                        e.line,
                        WarningKind::UnknownKey,
                        format!("[COLOR PALETTE] key {:?} ignored", e.key),
                    ),
                }
            }
        }
        if range.is_none() && palette.is_some_and(|p| p.get("RANGE").is_none()) || palette.is_none()
        {
            self.diag.warn(
                palette.map_or(table.line, |p| p.line),
                WarningKind::PaletteIncomplete,
                format!(
                    "no colour Range; {}..{} assumed from the values",
                    fitted.0, fitted.1
                ),
            );
        }
        let range = range.unwrap_or(fitted);
        let entries = match entries {
            Some(n) if (n as usize) < max_index => {
                self.diag.warn(
                    palette.map_or(0, |p| p.line),
                    WarningKind::PaletteEntriesExceeded,
                    format!("the palette says {n} entries, the table has index {max_index}"),
                );
                max_index as u32
            }
            Some(n) => n,
            None => max_index as u32,
        };
        let mut table_rows = vec![None; max_index];
        for (k, line, mut c) in parsed {
            if c.iter().any(|&v| v < range.0 || v > range.1) {
                self.diag.warn_folded(
                    "color-range",
                    line,
                    WarningKind::ColorOutOfRange,
                    format!(
                        "colour {} outside Range {}..{}; clamped",
                        k + 1,
                        range.0,
                        range.1
                    ),
                );
                for v in &mut c {
                    *v = (*v).clamp(range.0, range.1);
                }
            }
            table_rows[k] = Some(c);
        }
        Ok(Some(ColorTable {
            entries,
            range,
            rows: table_rows,
        }))
    }

    fn measures(&mut self, set: &mut ThreadSet, name: &str) -> Result<()> {
        let units_ok =
            self.section(name).and_then(|s| s.get("UNITS")).is_none() || set.units.is_some();
        for (suffix, kind) in [
            ("SPACING", 0),
            ("THICKNESS", 1),
            ("SPACING ZOOM", 2),
            ("THICKNESS ZOOM", 3),
        ] {
            let sec_name = format!("{name} {suffix}");
            let Some(s) = self.section(&sec_name) else {
                continue;
            };
            let (rows, _) = keyed(s, &mut self.diag);
            for (k, e) in rows {
                if k >= set.count {
                    self.diag.warn_folded(
                        &format!("beyond@{sec_name}"),
                        e.line,
                        WarningKind::ThreadBeyondCount,
                        format!(
                            "[{sec_name}] thread {} is past Threads={}; ignored",
                            e.key, set.count
                        ),
                    );
                    continue;
                }
                match kind {
                    0 => set.spacings[k] = self.measure(e, &sec_name)?,
                    1 => set.thicknesses[k] = self.measure(e, &sec_name)?,
                    2 => set.spacing_zooms[k] = Some(parse_u32(e)?),
                    _ => set.thickness_zooms[k] = Some(parse_u32(e)?),
                }
            }
        }
        if !units_ok {
            set.spacings.iter_mut().for_each(|x| *x = None);
            set.thicknesses.iter_mut().for_each(|x| *x = None);
        } else if set.units.is_none() && set.has_measures() {
            self.diag.warn(
                self.section(name).map_or(0, |s| s.line),
                WarningKind::MissingUnits,
                format!("[{name}] gives spacing or thickness without Units; centimetres assumed"),
            );
        }
        let over = (0..set.count).filter(|&i| {
            matches!((set.thickness_mm(i), set.spacing_mm(i)), (Some(t), Some(s)) if t > s * (1.0 + 1e-9))
        });
        let (first, n) = over.fold((None, 0usize), |(f, n), i| (f.or(Some(i)), n + 1));
        if let Some(i) = first {
            let line = self
                .section(&format!("{name} THICKNESS"))
                .or(self.section(name))
                .map_or(0, |s| s.line);
            self.diag.warn(
                line,
                WarningKind::ThicknessOverSpacing,
                format!(
                    "{n} [{name}] thread(s), the first thread {}, thicker than their spacing; woven as thick as their slots",
                    i + 1
                ),
            );
        }
        Ok(())
    }

    fn thread_colors(
        &mut self,
        set: &mut ThreadSet,
        name: &str,
        table: Option<&ColorTable>,
        woven: usize,
        what: &str,
    ) -> Result<()> {
        let sec_name = format!("{name} COLORS");
        let mut lines = vec![0usize; 0];
        if let Some(s) = self.section(&sec_name) {
            let (rows, _) = keyed(s, &mut self.diag);
            lines = vec![0; set.count];
            for (k, e) in rows {
                if k >= set.count {
                    self.diag.warn_folded(
                        &format!("beyond@{sec_name}"),
                        e.line,
                        WarningKind::ThreadBeyondCount,
                        format!(
                            "[{sec_name}] thread {} is past Threads={}; ignored",
                            e.key, set.count
                        ),
                    );
                    continue;
                }
                if numeric(e.value).is_empty() {
                    continue;
                }
                // WarpEngine writes `406=NaN` for threads it lost the colour of: the thread
                // keeps the default colour.
                match parse_first_u32(e, &mut self.diag, &sec_name) {
                    Ok(c) => {
                        set.colors[k] = Some(c);
                        lines[k] = e.line;
                    }
                    Err(err) => self.diag.warn_folded(
                        &format!("badcolor@{sec_name}"),
                        e.line,
                        WarningKind::BadColorValue,
                        format!("{}; the thread takes the default colour", err.message),
                    ),
                }
            }
        }
        let default_line = self
            .section(name)
            .and_then(|s| s.get("COLOR"))
            .map_or(0, |e| e.line);
        let Some(table) = table else {
            let first = set.colors.iter().position(Option::is_some);
            if let Some(i) = first {
                return Err(WifError::new(
                    lines[i],
                    ErrorKind::Missing,
                    format!(
                        "{what} {} has colour {}, but the file has no [COLOR TABLE]",
                        i + 1,
                        set.colors[i].unwrap_or(0)
                    ),
                ));
            }
            if let Some(c) = set.color {
                return Err(WifError::new(
                    default_line,
                    ErrorKind::Missing,
                    format!("[{name}] Color={c}, but the file has no [COLOR TABLE]"),
                ));
            }
            return Ok(());
        };
        let describe = |i: u32| {
            format!(
                "colour {i}, which is not in the colour table (1..{})",
                table.rows.len()
            )
        };
        // `i` indexes the thread set and the line numbers alike.
        #[allow(clippy::needless_range_loop)]
        for i in 0..set.count {
            let Some(index) = set.color_index(i) else {
                continue;
            };
            if table.has(index) {
                continue;
            }
            let explicit = set.colors[i].is_some();
            let line = if explicit { lines[i] } else { default_line };
            if i < woven {
                let source = if explicit {
                    format!("[{sec_name}]")
                } else {
                    format!("the [{name}] default")
                };
                return Err(WifError::new(
                    line,
                    ErrorKind::Inconsistent,
                    format!(
                        "{what} {} is woven in {}, from {source}",
                        i + 1,
                        describe(index)
                    ),
                ));
            }
            self.diag.warn_folded(
                &sec_name,
                line,
                WarningKind::BadColorIndex,
                format!(
                    "{what} {} has {}; it is past the last woven {what}, default colour used",
                    i + 1,
                    describe(index)
                ),
            );
            set.colors[i] = None;
        }
        if let Some(c) = set.color
            && !table.has(c)
        {
            self.diag.warn(
                default_line,
                WarningKind::BadColorIndex,
                format!("[{name}] default {}; no woven thread uses it", describe(c)),
            );
            set.color = None;
        }
        Ok(())
    }

    fn symbols(&mut self, set: &mut ThreadSet, name: &str) -> Result<()> {
        if let Some(s) = self.section(&format!("{name} SYMBOL PALETTE")) {
            if let Some(e) = s.get("ENTRIES") {
                set.symbol_entries = Some(parse_u32(e)?);
            }
        }
        if let Some(s) = self.section(&format!("{name} SYMBOL TABLE")) {
            let (rows, _) = keyed(s, &mut self.diag);
            for (k, e) in rows {
                if k >= self.limits.max_colors {
                    return Err(WifError::new(
                        e.line,
                        ErrorKind::TooLarge,
                        "symbol index over the limit",
                    ));
                }
                if set.symbol_table.len() <= k {
                    set.symbol_table.resize(k + 1, None);
                }
                set.symbol_table[k] = Some(parse_symbol(e)?);
            }
        }
        if let Some(s) = self.section(&format!("{name} SYMBOLS")) {
            let (rows, _) = keyed(s, &mut self.diag);
            for (k, e) in rows {
                if k < set.count {
                    set.symbols[k] = Some(parse_u32(e)?);
                }
            }
        }
        Ok(())
    }

    fn compare_liftplan_treadling(&mut self, draft: &Draft) {
        let (Some(lp), Some(_)) = (&draft.liftplan, &draft.treadling) else {
            return;
        };
        if draft.lifting != Lifting::TieupTreadling {
            return;
        }
        let mut got = Vec::new();
        for (j, row) in lp.iter().enumerate() {
            // Rows are already sorted and free of duplicates.
            draft.shafts_on_pick_into(j, &mut got);
            if got != row {
                let line = self.section("LIFTPLAN").map_or(0, |s| s.line);
                self.diag.warn(
                    line,
                    WarningKind::LiftplanTreadlingDisagree,
                    format!(
                        "the lift plan and the treadling differ first at pick {}",
                        j + 1
                    ),
                );
                return;
            }
        }
    }
}

/// A data section read as `(0-based key, entry, start, length)` rows over one buffer.
struct Lists<'a> {
    rows: Vec<(usize, &'a Entry<'a>, usize, usize)>,
    values: Vec<u32>,
    zero_based: bool,
}

impl Lists<'_> {
    /// One past the largest key.
    fn len(&self) -> usize {
        self.rows.iter().map(|r| r.0 + 1).max().unwrap_or(0)
    }

    /// Drop zeros ("none"), sort and deduplicate each list in place.
    fn drop_zeros(&mut self, diag: &mut Diagnostics, name: &str) {
        for (_, e, start, len) in &mut self.rows {
            let list = &mut self.values[*start..*start + *len];
            if list.len() > 1 && list.contains(&0) {
                diag.warn_folded(
                    &format!("zero@{name}"),
                    e.line,
                    WarningKind::ZeroInList,
                    format!(
                        "[{name}] {} lists 0 among other numbers; the 0 is dropped",
                        e.key
                    ),
                );
            }
            if list.len() > 1 {
                list.sort_unstable();
            }
            let mut kept = 0;
            for k in 0..list.len() {
                let v = list[k];
                if v != 0 && (kept == 0 || list[kept - 1] != v) {
                    list[kept] = v;
                    kept += 1;
                }
            }
            *len = kept;
        }
    }

    /// `n` rows, in key order; keys without a line are empty rows.
    fn dense(mut self, n: usize) -> Rows {
        if !self.rows.windows(2).all(|w| w[0].0 < w[1].0) {
            // keyed() already kept only the last line of each key.
            self.rows.sort_by_key(|r| r.0);
        }
        let mut out = Rows::new();
        let mut next = 0;
        for &(k, _, start, len) in &self.rows {
            if k >= n {
                break;
            }
            while next < k {
                out.push(&[]);
                next += 1;
            }
            out.push(&self.values[start..start + len]);
            next += 1;
        }
        out.resize(n);
        out
    }
}

/// Read a draft from sections.
pub(crate) fn read(
    sections: &[Section<'_>],
    limits: &Limits,
    diag: Diagnostics,
) -> Result<(Draft, Vec<crate::Warning>)> {
    Reader {
        sections,
        limits,
        diag,
    }
    .read()
}
