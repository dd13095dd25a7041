//! Our own fixture drafts (`tests/fixtures/*.wif` at the workspace root), each read and woven,
//! with its drawdown asserted cell by cell. `#` is an end over the pick on the front.

use std::path::Path;

use drawloom_weave::{Side, Weave, WeaveOptions};
use drawloom_wif::{Limits, Rgb8, WarningKind, read_file};

fn load(name: &str) -> (drawloom_wif::ReadDraft, Weave) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(name);
    let read = read_file(&path, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    let weave = Weave::from_draft(&read.draft, &WeaveOptions::default());
    (read, weave)
}

fn drawdown(weave: &Weave, side: Side) -> Vec<String> {
    (0..weave.picks())
        .map(|j| {
            (0..weave.ends())
                .map(|i| {
                    if weave.warp_on_top(side, i, j) {
                        '#'
                    } else {
                        '.'
                    }
                })
                .collect()
        })
        .collect()
}

fn assert_drawdown(name: &str, expected: &[&str]) -> (drawloom_wif::ReadDraft, Weave) {
    let (read, weave) = load(name);
    assert_eq!(drawdown(&weave, Side::Front), expected, "{name} front");
    // The back shows the other thread at every crossing.
    let back: Vec<String> = expected
        .iter()
        .map(|row| {
            row.chars()
                .map(|c| if c == '#' { '.' } else { '#' })
                .collect()
        })
        .collect();
    assert_eq!(drawdown(&weave, Side::Back), back, "{name} back");
    (read, weave)
}

fn kinds(read: &drawloom_wif::ReadDraft) -> Vec<WarningKind> {
    read.warnings.iter().map(|w| w.kind).collect()
}

const TWILL: [&str; 4] = ["##..", ".##.", "..##", "#..#"];
const PLAIN: [&str; 4] = ["#.#.", ".#.#", "#.#.", ".#.#"];

#[test]
fn plain_weave() {
    let (read, _) = assert_drawdown("plain.wif", &PLAIN);
    assert!(read.warnings.is_empty(), "{:?}", read.warnings);
}

#[test]
fn twill_2_2() {
    let (read, weave) = assert_drawdown("twill22.wif", &TWILL);
    assert!(read.warnings.is_empty(), "{:?}", read.warnings);
    let f = weave.longest_floats(Side::Front);
    assert_eq!((f.warp, f.weft), (2, 2));
}

#[test]
fn satin_5_end() {
    let (_, weave) = assert_drawdown("satin5.wif", &["#....", "..#..", "....#", ".#...", "...#."]);
    // Warp-faced on the back: 4-pick warp floats there, 4-end weft floats on the front.
    assert_eq!(weave.longest_floats(Side::Front).weft, 4);
    assert_eq!(weave.longest_floats(Side::Back).warp, 4);
}

#[test]
fn lift_plan() {
    let (read, _) = assert_drawdown("liftplan.wif", &TWILL);
    assert_eq!(read.draft.lifting, drawloom_wif::Lifting::Liftplan);
    assert_eq!(read.draft.treadles, 0);
}

#[test]
fn sinking_shed_with_unthreaded_end() {
    let (read, _) = assert_drawdown("sinking.wif", &[".###.", "#.##.", "##.#.", "###.."]);
    assert!(!read.draft.rising_shed);
}

#[test]
fn multi_shaft_end_and_multi_treadle_pick() {
    assert_drawdown("multi.wif", &["#.#.", ".#..", "..#.", "###."]);
}

#[test]
fn sparse_colours_range_0_999() {
    let (read, weave) = assert_drawdown("colors999.wif", &PLAIN);
    let red = Rgb8([255, 0, 0]);
    let green = Rgb8([0, 255, 0]);
    let blue = Rgb8([0, 0, 255]);
    let warp: Vec<_> = weave.warp.iter().map(|t| t.rgb8).collect();
    let weft: Vec<_> = weave.weft.iter().map(|t| t.rgb8).collect();
    assert_eq!(warp, vec![red, red, blue, red]);
    assert_eq!(weft, vec![green, blue, green, red]);
    assert!(read.warnings.is_empty(), "{:?}", read.warnings);
    assert!((weave.warp[0].color[0] - 1.0).abs() < 1e-6);
}

#[test]
fn both_lift_plan_and_treadling() {
    let (read, _) = assert_drawdown("both.wif", &TWILL);
    assert_eq!(read.draft.lifting, drawloom_wif::Lifting::TieupTreadling);
    assert!(kinds(&read).contains(&WarningKind::BothLiftplanAndTreadling));
    assert!(!kinds(&read).contains(&WarningKind::LiftplanTreadlingDisagree));
}

#[test]
fn no_wif_header_lower_case_sections_and_comments() {
    let (read, _) = assert_drawdown("noheader_lowercase.wif", &TWILL);
    assert!(kinds(&read).contains(&WarningKind::MissingWifHeader));
    // `;` in text is text; after a number it is a comment.
    assert_eq!(read.draft.text.title.as_deref(), Some("Twill; the classic"));
    assert_eq!(read.draft.shafts, 4);
}

#[test]
fn latin1_text_and_crlf() {
    let (read, _) = assert_drawdown("latin1_crlf.wif", &PLAIN);
    assert_eq!(
        read.draft.text.title.as_deref(),
        Some("Toile de Jouy, café crème")
    );
    assert_eq!(read.draft.text.author.as_deref(), Some("Åsa Müller"));
    assert_eq!(kinds(&read), vec![WarningKind::Windows1252Fallback]);
}

#[test]
fn cr_only_line_endings() {
    let (read, _) = assert_drawdown("cr_only.wif", &TWILL);
    assert!(read.warnings.is_empty(), "{:?}", read.warnings);
}

#[test]
fn geometry_follows_spacing() {
    let (_, weave) = load("plain.wif");
    // No spacing in the file: 0.5 mm slots, thickness equal to spacing.
    assert!((weave.width_mm() - 2.0).abs() < 1e-6);
    assert!((weave.warp[2].center_mm() - 1.25).abs() < 1e-6);
    assert_eq!(weave.warp[0].cover(), 1.0);
}
