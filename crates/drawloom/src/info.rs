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
    /// Where the longest ones start, 1-based as weavers count: the warp float's end and first
    /// pick, the weft float's pick and first end. Unthreaded ends are not counted.
    warp_end: usize,
    warp_pick: usize,
    weft_pick: usize,
    weft_end: usize,
}

impl JsonFloats {
    fn of(weave: &Weave, d: &drawloom_wif::Draft, side: Side) -> JsonFloats {
        let f = weave.float_report(side, &woven_ends(d));
        JsonFloats {
            warp: f.warp.length,
            weft: f.weft.length,
            warp_end: f.warp.end + 1,
            warp_pick: f.warp.pick + 1,
            weft_pick: f.weft.pick + 1,
            weft_end: f.weft.end + 1,
        }
    }
}

/// Which ends are in the cloth: an end threaded on no shaft is not woven.
fn woven_ends(d: &drawloom_wif::Draft) -> Vec<bool> {
    (0..d.ends()).map(|i| !d.threading[i].is_empty()).collect()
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
    /// The sett the cloth is woven at (the draft's, an override, or the fallback for an
    /// implausible one), rounded as weavers write it.
    sett: JsonSett,
    /// Shafts of each end, treadles of each shaft, treadles of each pick, shafts of each pick:
    /// 1-based, as the draft numbers them.
    threading: Vec<Vec<u32>>,
    tieup: Vec<Vec<u32>>,
    treadling: Option<Vec<Vec<u32>>>,
    liftplan: Option<Vec<Vec<u32>>>,
    floats_front: JsonFloats,
    floats_back: JsonFloats,
    drawdown: Vec<String>,
    warp_colors: Vec<String>,
    weft_colors: Vec<String>,
    warnings: Vec<JsonWarning<'a>>,
}

#[derive(serde::Serialize)]
struct JsonSett {
    epi: f64,
    ppi: f64,
    ends_per_cm: f64,
    picks_per_cm: f64,
}

impl JsonSett {
    fn of(weave: &Weave) -> JsonSett {
        let per_inch = drawloom_draw::per_inch;
        let (epi, ppi) = (per_inch(&weave.warp), per_inch(&weave.weft));
        // As weavers write them: whole numbers from 10 up, halves below.
        let round = |x: f64| {
            drawloom_weave::sett::as_weavers_write(x)
                .parse()
                .unwrap_or(x)
        };
        JsonSett {
            epi: round(epi),
            ppi: round(ppi),
            ends_per_cm: round(epi / 2.54),
            picks_per_cm: round(ppi / 2.54),
        }
    }
}

fn rows(r: &drawloom_wif::Rows, n: usize) -> Vec<Vec<u32>> {
    (0..n).map(|k| r[k].to_vec()).collect()
}

/// A density to two decimals: no float noise in the JSON (`4.716981132075466`).
fn two_decimals(x: Option<f64>) -> Option<f64> {
    x.map(|v| (v * 100.0).round() / 100.0)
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
    let info = JsonInfo {
        title: d.text.title.as_deref(),
        source_program: d.source_program.as_deref(),
        ends: d.ends(),
        picks: d.picks(),
        shafts: d.shafts,
        treadles: d.treadles,
        rising_shed: d.rising_shed,
        lifting: lifting_name(d.lifting),
        ends_per_cm: two_decimals(density(d.ends(), |i| d.warp.spacing_mm(i))),
        picks_per_cm: two_decimals(density(d.picks(), |j| d.weft.spacing_mm(j))),
        sett: JsonSett::of(weave),
        threading: rows(&d.threading, d.ends()),
        tieup: rows(&d.tieup, d.tieup.len()),
        treadling: d.treadling.as_ref().map(|t| rows(t, t.len())),
        liftplan: d.liftplan.as_ref().map(|t| rows(t, t.len())),
        floats_front: JsonFloats::of(weave, d, Side::Front),
        floats_back: JsonFloats::of(weave, d, Side::Back),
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
    let fmt_density = |x: Option<f64>| {
        x.map_or("not given".to_string(), |v| {
            format!(
                "{} per inch ({} per cm)",
                drawloom_weave::sett::as_weavers_write(v * 2.54),
                drawloom_weave::sett::as_weavers_write(v)
            )
        })
    };
    let _ = writeln!(
        s,
        "density:   ends {}, picks {} (the draft's)",
        fmt_density(density(d.ends(), |i| d.warp.spacing_mm(i))),
        fmt_density(density(d.picks(), |j| d.weft.spacing_mm(j)))
    );
    let _ = writeln!(
        s,
        "sett:      {} (as woven here)",
        drawloom_draw::sett_text(weave)
    );
    let woven = woven_ends(d);
    for side in [Side::Front, Side::Back] {
        let f = weave.float_report(side, &woven);
        let _ = writeln!(
            s,
            "floats:    {}: longest warp float {} (end {}, from pick {}), longest weft float {} \
             (pick {}, from end {})",
            if side == Side::Front {
                "front"
            } else {
                "back "
            },
            f.warp.length,
            f.warp.end + 1,
            f.warp.pick + 1,
            f.weft.length,
            f.weft.pick + 1,
            f.weft.end + 1,
        );
    }
    if woven.iter().any(|w| !w) {
        let _ = writeln!(
            s,
            "           ({} unthreaded ends are not woven, and not counted)",
            woven.iter().filter(|w| !**w).count()
        );
    }
    let _ = writeln!(s, "warnings:  {}", read.warnings.len());
    for w in &read.warnings {
        let _ = writeln!(s, "  {w}");
    }
    s
}
