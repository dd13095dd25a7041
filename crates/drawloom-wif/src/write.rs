//! [`Draft`] → WIF 1.1 text.
//!
//! The writer is plain and explicit, for the pickiest readers (some dobby drivers choke on
//! spaces around `=`, on `yes` instead of `true`, or on a missing `Rising Shed`): no spaces
//! around `=`, booleans as `true`/`false`, the shed always stated, `[CONTENTS]` listing exactly
//! the sections written. Threading, treadling and lift plan are written for every thread, with
//! `0` for "none", because weavers edit these files by hand; per-thread colours and measures
//! are written only where they override the default. A draft whose [`Draft::lifting`] is the
//! lift plan is written without its treadling (if it has one), since a reader prefers a
//! treadling to a lift plan.

use std::fmt::Write as _;

use crate::draft::{Draft, Lifting, Rows, ThreadSet};

struct Out {
    text: String,
    contents: Vec<&'static str>,
}

impl Out {
    fn section(&mut self, name: &'static str) {
        self.contents.push(name);
        let _ = write!(self.text, "\n[{name}]\n");
    }

    fn kv(&mut self, key: impl std::fmt::Display, value: impl std::fmt::Display) {
        let _ = writeln!(self.text, "{key}={value}");
    }
}

/// Text values cannot hold line breaks in WIF: write them as spaces.
fn one_line(s: &str) -> String {
    s.replace(['\r', '\n'], " ")
}

fn list(values: &[u32]) -> String {
    if values.is_empty() {
        return "0".to_string();
    }
    values
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

fn write_lists(out: &mut Out, name: &'static str, rows: &Rows) {
    out.section(name);
    for (k, row) in rows.iter().enumerate() {
        out.kv(k + 1, list(row));
    }
}

fn write_sparse<T: std::fmt::Display>(out: &mut Out, name: &'static str, values: &[Option<T>]) {
    if values.iter().all(Option::is_none) {
        return;
    }
    out.section(name);
    for (k, v) in values.iter().enumerate() {
        if let Some(v) = v {
            out.kv(k + 1, v);
        }
    }
}

fn write_thread_defaults(out: &mut Out, name: &'static str, set: &ThreadSet) {
    out.section(name);
    out.kv("Threads", set.count);
    if let Some(c) = set.color {
        out.kv("Color", c);
    }
    if let Some(u) = set.units {
        out.kv("Units", u.wif_name());
    }
    if let Some(s) = set.spacing {
        out.kv("Spacing", s);
    }
    if let Some(t) = set.thickness {
        out.kv("Thickness", t);
    }
    if let Some(z) = set.spacing_zoom {
        out.kv("Spacing Zoom", z);
    }
    if let Some(z) = set.thickness_zoom {
        out.kv("Thickness Zoom", z);
    }
    if let Some(s) = set.symbol {
        out.kv("Symbol", format!("#{s}"));
    }
    if let Some(n) = set.symbol_number {
        out.kv("Symbol Number", n);
    }
}

/// Write a draft as WIF 1.1 text.
pub fn write_wif(draft: &Draft) -> String {
    let mut out = Out {
        text: String::new(),
        contents: Vec::new(),
    };
    // Informational sections first, then data: the order the spec's appendix recommends for
    // single-pass readers.
    if let Some(colors) = &draft.colors {
        out.section("COLOR PALETTE");
        out.kv("Entries", colors.entries);
        out.kv("Range", format!("{},{}", colors.range.0, colors.range.1));
    }
    for (name, set) in [
        ("WARP SYMBOL PALETTE", &draft.warp),
        ("WEFT SYMBOL PALETTE", &draft.weft),
    ] {
        if let Some(n) = set.symbol_entries {
            out.section(name);
            out.kv("Entries", n);
        }
    }
    let t = &draft.text;
    let text_fields = [
        ("Title", &t.title),
        ("Author", &t.author),
        ("Address", &t.address),
        ("EMail", &t.email),
        ("Telephone", &t.telephone),
        ("FAX", &t.fax),
    ];
    if text_fields.iter().any(|(_, v)| v.is_some()) {
        out.section("TEXT");
        for (key, value) in text_fields {
            if let Some(v) = value {
                out.kv(key, one_line(v));
            }
        }
    }
    out.section("WEAVING");
    out.kv("Shafts", draft.shafts);
    out.kv("Treadles", draft.treadles);
    out.kv("Rising Shed", draft.rising_shed);
    write_thread_defaults(&mut out, "WARP", &draft.warp);
    write_thread_defaults(&mut out, "WEFT", &draft.weft);

    if !draft.notes.is_empty() {
        out.section("NOTES");
        for (k, line) in draft.notes.iter().enumerate() {
            out.kv(k + 1, one_line(line));
        }
    }
    if let Some(colors) = &draft.colors {
        out.section("COLOR TABLE");
        for (k, row) in colors.rows.iter().enumerate() {
            if let Some([r, g, b]) = row {
                out.kv(k + 1, format!("{r},{g},{b}"));
            }
        }
    }
    for (name, set) in [
        ("WARP SYMBOL TABLE", &draft.warp),
        ("WEFT SYMBOL TABLE", &draft.weft),
    ] {
        let symbols: Vec<Option<String>> = set
            .symbol_table
            .iter()
            .map(|s| s.map(|c| format!("#{c}")))
            .collect();
        write_sparse(&mut out, name, &symbols);
    }
    write_lists(&mut out, "THREADING", &draft.threading);
    if !draft.tieup.is_empty() || draft.lifting == Lifting::TieupTreadling {
        write_lists(&mut out, "TIEUP", &draft.tieup);
    }
    if let (Some(rows), Lifting::TieupTreadling) = (&draft.treadling, draft.lifting) {
        write_lists(&mut out, "TREADLING", rows);
    }
    if let Some(rows) = &draft.liftplan {
        write_lists(&mut out, "LIFTPLAN", rows);
    }
    for (set, names) in [
        (
            &draft.warp,
            [
                "WARP COLORS",
                "WARP SPACING",
                "WARP THICKNESS",
                "WARP SPACING ZOOM",
                "WARP THICKNESS ZOOM",
                "WARP SYMBOLS",
            ],
        ),
        (
            &draft.weft,
            [
                "WEFT COLORS",
                "WEFT SPACING",
                "WEFT THICKNESS",
                "WEFT SPACING ZOOM",
                "WEFT THICKNESS ZOOM",
                "WEFT SYMBOLS",
            ],
        ),
    ] {
        write_sparse(&mut out, names[0], &set.colors);
        write_sparse(&mut out, names[1], &set.spacings);
        write_sparse(&mut out, names[2], &set.thicknesses);
        write_sparse(&mut out, names[3], &set.spacing_zooms);
        write_sparse(&mut out, names[4], &set.thickness_zooms);
        write_sparse(&mut out, names[5], &set.symbols);
    }

    let mut head = String::new();
    let _ = writeln!(head, "[WIF]");
    let _ = writeln!(head, "Version={}", one_line(&draft.version));
    let date = if draft.date.is_empty() {
        "April 20, 1997"
    } else {
        &draft.date
    };
    let _ = writeln!(head, "Date={}", one_line(date));
    let developers = if draft.developers.is_empty() {
        "wif@mhsoft.com"
    } else {
        &draft.developers
    };
    let _ = writeln!(head, "Developers={}", one_line(developers));
    if let Some(p) = &draft.source_program {
        let _ = writeln!(head, "Source Program={}", one_line(p));
    }
    if let Some(v) = &draft.source_version {
        let _ = writeln!(head, "Source Version={}", one_line(v));
    }
    let _ = write!(head, "\n[CONTENTS]\n");
    for name in &out.contents {
        let _ = writeln!(head, "{name}=true");
    }
    head.push_str(&out.text);
    head
}
