//! `drawloom info`: a draft described for a weaver, as text or as one JSON object.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::Result;
use drawloom_weave::{Side, Weave};
use drawloom_wif::{Lifting, ReadDraft};
use serde::Serialize;

#[derive(Serialize)]
struct JsonWarning<'a> {
    line: usize,
    kind: &'a str,
    message: &'a str,
}

#[derive(Serialize)]
struct JsonFloats {
    warp: usize,
    weft: usize,
}

#[derive(Serialize)]
struct JsonInfo<'a> {
    title: Option<&'a str>,
    source_program: Option<&'a str>,
    ends: usize,
    picks: usize,
    shafts: u32,
    treadles: u32,
    rising_shed: bool,
    lifting: &'static str,
    ends_per_cm: Option<f64>,
    picks_per_cm: Option<f64>,
    floats_front: JsonFloats,
    floats_back: JsonFloats,
    drawdown: Vec<String>,
    warp_colors: Vec<String>,
    weft_colors: Vec<String>,
    warnings: Vec<JsonWarning<'a>>,
}

fn lifting_name(l: Lifting) -> &'static str {
    match l {
        Lifting::TieupTreadling => "tieup",
        Lifting::Liftplan => "liftplan",
    }
}

/// Threads per centimetre, when the draft gives every thread a spacing.
fn density(count: usize, spacing: impl Fn(usize) -> Option<f64>) -> Option<f64> {
    let total: Option<f64> = (0..count).map(spacing).sum();
    total.filter(|&t| t > 0.0).map(|t| count as f64 * 10.0 / t)
}

fn drawdown_rows(weave: &Weave) -> Vec<String> {
    (0..weave.picks())
        .map(|j| {
            (0..weave.ends())
                .map(|i| if weave.warp_up(i, j) { '#' } else { '.' })
                .collect()
        })
        .collect()
}

pub fn json(read: &ReadDraft, weave: &Weave) -> Result<String> {
    let d = &read.draft;
    let ff = weave.longest_floats(Side::Front);
    let fb = weave.longest_floats(Side::Back);
    let info = JsonInfo {
        title: d.text.title.as_deref(),
        source_program: d.source_program.as_deref(),
        ends: d.ends(),
        picks: d.picks(),
        shafts: d.shafts,
        treadles: d.treadles,
        rising_shed: d.rising_shed,
        lifting: lifting_name(d.lifting),
        ends_per_cm: density(d.ends(), |i| d.warp.spacing_mm(i)),
        picks_per_cm: density(d.picks(), |j| d.weft.spacing_mm(j)),
        floats_front: JsonFloats {
            warp: ff.warp,
            weft: ff.weft,
        },
        floats_back: JsonFloats {
            warp: fb.warp,
            weft: fb.weft,
        },
        drawdown: drawdown_rows(weave),
        warp_colors: d.warp_colors().iter().map(|c| c.hex()).collect(),
        weft_colors: d.weft_colors().iter().map(|c| c.hex()).collect(),
        warnings: read
            .warnings
            .iter()
            .map(|w| JsonWarning {
                line: w.line,
                kind: w.kind.as_str(),
                message: &w.message,
            })
            .collect(),
    };
    Ok(serde_json::to_string_pretty(&info)?)
}

fn color_counts(colors: impl Iterator<Item = String>) -> String {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for c in colors {
        *counts.entry(c).or_default() += 1;
    }
    let mut v: Vec<_> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v.iter()
        .map(|(c, n)| format!("{c} ×{n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn text(read: &ReadDraft, weave: &Weave) -> String {
    let d = &read.draft;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "title:     {}",
        d.text.title.as_deref().unwrap_or("(none)")
    );
    let _ = writeln!(
        s,
        "program:   {}{}",
        d.source_program.as_deref().unwrap_or("(unknown)"),
        d.source_version
            .as_deref()
            .map(|v| format!(" {v}"))
            .unwrap_or_default()
    );
    let _ = writeln!(s, "size:      {} ends × {} picks", d.ends(), d.picks());
    let _ = writeln!(
        s,
        "loom:      {} shafts, {} treadles, {} shed, {}",
        d.shafts,
        d.treadles,
        if d.rising_shed { "rising" } else { "sinking" },
        match d.lifting {
            Lifting::TieupTreadling => "tie-up and treadling",
            Lifting::Liftplan => "lift plan",
        }
    );
    let _ = writeln!(
        s,
        "warp:      {}",
        color_counts(d.warp_colors().iter().map(|c| c.hex()))
    );
    let _ = writeln!(
        s,
        "weft:      {}",
        color_counts(d.weft_colors().iter().map(|c| c.hex()))
    );
    let fmt_density = |x: Option<f64>| x.map_or("unknown".to_string(), |v| format!("{v:.1}/cm"));
    let _ = writeln!(
        s,
        "density:   ends {}, picks {}",
        fmt_density(density(d.ends(), |i| d.warp.spacing_mm(i))),
        fmt_density(density(d.picks(), |j| d.weft.spacing_mm(j)))
    );
    for side in [Side::Front, Side::Back] {
        let f = weave.longest_floats(side);
        let _ = writeln!(
            s,
            "floats:    {}: longest warp float {}, longest weft float {}",
            if side == Side::Front {
                "front"
            } else {
                "back "
            },
            f.warp,
            f.weft
        );
    }
    let _ = writeln!(s, "warnings:  {}", read.warnings.len());
    for w in &read.warnings {
        let _ = writeln!(s, "  {w}");
    }
    s
}
