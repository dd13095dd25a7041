//! Each quirk real files have is repaired with a warning of a stable kind at the right line,
//! and the repair is the documented one (see `parse.rs`). Errors name the line.

use drawloom_wif::{ErrorKind, Limits, WarningKind as W, read_str};

/// A small valid draft to bend: 4 ends, 4 picks, 2/2 twill on a tie-up. Its lines: 1 `[WIF]`,
/// 3 `[WEAVING]`, 4 `Shafts`, 7 `[WARP]`, 8 `Threads`, 9 `[WEFT]`, 11 `[THREADING]` (12–15),
/// 16 `[TIEUP]` (17–20), 21 `[TREADLING]` (22–25).
fn base() -> String {
    "[WIF]\nVersion=1.1\n\
     [WEAVING]\nShafts=4\nTreadles=4\nRising Shed=true\n\
     [WARP]\nThreads=4\n\
     [WEFT]\nThreads=4\n\
     [THREADING]\n1=1\n2=2\n3=3\n4=4\n\
     [TIEUP]\n1=1,2\n2=2,3\n3=3,4\n4=4,1\n\
     [TREADLING]\n1=1\n2=2\n3=3\n4=4\n"
        .to_string()
}

fn warnings(text: &str) -> Vec<(usize, W)> {
    let read = read_str(text, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    read.warnings.iter().map(|w| (w.line, w.kind)).collect()
}

fn has(text: &str, line: usize, kind: W) {
    let got = warnings(text);
    assert!(
        got.contains(&(line, kind)),
        "want {kind} at line {line}, got {got:?}\n{text}"
    );
}

#[test]
fn the_base_draft_is_clean() {
    assert!(warnings(&base()).is_empty());
}

#[test]
fn structure_quirks() {
    // Keys before any header: read as [WIF]; the missing header is reported too.
    let t = format!(
        "Version=1.1\n{}",
        base().replace("[WIF]\nVersion=1.1\n", "")
    );
    has(&t, 1, W::KeysBeforeSection);
    has(&t, 0, W::MissingWifHeader);
    // Junk, text after a header, a duplicated section (merged, later keys win).
    let t = base().replace("[TIEUP]\n", "[TIEUP] (sparse)\nACTUAL\n");
    has(&t, 16, W::TextAfterHeader);
    has(&t, 17, W::JunkLine);
    let t = format!("{}[THREADING]\n4=1\n", base());
    let read = read_str(&t, &Limits::default()).unwrap();
    assert!(
        read.warnings
            .iter()
            .any(|w| w.kind == W::DuplicateSection && w.line == 26)
    );
    assert_eq!(read.draft.threading[3], [1]);
    // Unknown sections warn; private ones are skipped silently; reserved ones too. A line
    // starting with `[` inside a private section is one the spec forbids: it reads as a new
    // (unknown) section, with warnings, and reading goes on.
    let t = format!(
        "{}[MY NOTES]\na=b\n[PRIVATE XYZ STUFF]\nx=1\n[weird]=1\n[BITMAP FILE]\nPath=x\n",
        base()
    );
    let got = warnings(&t);
    let unknown: Vec<usize> = got
        .iter()
        .filter(|(_, k)| *k == W::UnknownSection)
        .map(|(l, _)| *l)
        .collect();
    assert_eq!(unknown, vec![26, 30], "{got:?}");
    assert!(got.contains(&(30, W::TextAfterHeader)));
}

#[test]
fn key_and_value_quirks() {
    let t = base().replace("2=2\n3=3\n4=4\n[TIEUP]", "2=2\n2=3\n3=3\n4=4\n[TIEUP]");
    has(&t, 14, W::DuplicateKey);
    let t = base().replace("[TREADLING]\n1=1\n", "[TREADLING]\n1=0,1\n");
    has(&t, 22, W::ZeroInList);
    let t = base().replace("[TIEUP]\n1=1,2\n", "[TIEUP]\n1=\n");
    has(&t, 17, W::EmptyValue);
    let t = base().replace("3=3\n4=4\n[TIEUP]", "3=3\n(4=4)\n[TIEUP]");
    has(&t, 15, W::BadKey);
    // Numbered from 0: the whole section shifts.
    let t = base().replace(
        "[THREADING]\n1=1\n2=2\n3=3\n4=4\n",
        "[THREADING]\n0=1\n1=2\n2=3\n3=4\n",
    );
    let read = read_str(&t, &Limits::default()).unwrap();
    assert!(read.warnings.iter().any(|w| w.kind == W::ZeroBasedKeys));
    assert_eq!(read.draft.threading[0], [1]);
    // `;` after a number is a comment; in text it is text.
    let t = base()
        .replace("Shafts=4", "Shafts=4 ; four")
        .replace("[WIF]", "[TEXT]\nTitle=A; B\n[WIF]");
    let read = read_str(&t, &Limits::default()).unwrap();
    assert_eq!(read.draft.shafts, 4);
    assert_eq!(read.draft.text.title.as_deref(), Some("A; B"));
}

#[test]
fn count_quirks() {
    // Data past the declared counts extends them.
    let t = base().replace("[THREADING]\n1=1\n", "[THREADING]\n1=1\n5=2\n");
    has(&t, 8, W::ThreadBeyondCount);
    assert_eq!(read_str(&t, &Limits::default()).unwrap().draft.ends(), 5);
    let t = base().replace("4=4\n[TIEUP]", "4=6\n[TIEUP]");
    has(&t, 4, W::ShaftBeyondCount);
    let t = base()
        .replace("[TIEUP]\n", "[TIEUP]\n5=1\n")
        .replace("4=4\n", "4=4\n5=5\n");
    let read = read_str(&t, &Limits::default()).unwrap();
    assert!(
        read.warnings
            .iter()
            .any(|w| w.kind == W::TreadleBeyondCount)
    );
    assert_eq!(read.draft.treadles, 5);
    // Missing counts come from the data.
    let t = base().replace("Shafts=4\n", "");
    has(&t, 3, W::MissingCount);
    let t = base().replace("Rising Shed=true\n", "");
    has(&t, 3, W::RisingShedAssumed);
    assert!(read_str(&t, &Limits::default()).unwrap().draft.rising_shed);
}

#[test]
fn colour_quirks() {
    let table = "[COLOR TABLE]\n1=999,0,0\n2=0,0,999\n";
    // No palette: the range is inferred from the values.
    let t = format!("{}{table}", base());
    has(&t, 26, W::PaletteIncomplete);
    let read = read_str(&t, &Limits::default()).unwrap();
    assert_eq!(read.draft.colors.as_ref().unwrap().range, (0, 999));
    // Out of range: clamped.
    let t = format!(
        "{}[COLOR PALETTE]\nEntries=2\nRange=0,255\n[COLOR TABLE]\n1=300,0,0\n2=0,0,9\n",
        base()
    );
    has(&t, 30, W::ColorOutOfRange);
    // An unused bad default colour: a warning, and the thread keeps a fallback.
    let t = format!(
        "{}[COLOR PALETTE]\nEntries=2\nRange=0,255\n[COLOR TABLE]\n1=255,0,0\n2=0,0,255\n",
        base()
            .replace("[WEFT]\nThreads=4\n", "[WEFT]\nThreads=6\nColor=9\n")
            .replace(
                "[TREADLING]\n",
                "[WEFT COLORS]\n1=1\n2=1\n3=1\n4=2\n[TREADLING]\n"
            )
    );
    has(&t, 11, W::BadColorIndex);
    // Colours with no table, or a woven thread in an undefined colour: errors at the line.
    let t = base().replace("[WARP]\nThreads=4\n", "[WARP]\nThreads=4\nColor=1\n");
    let e = read_str(&t, &Limits::default()).unwrap_err();
    assert_eq!((e.line, e.kind.clone()), (9, ErrorKind::Missing));
    let t = format!(
        "{}[COLOR PALETTE]\nEntries=2\nRange=0,255\n[COLOR TABLE]\n1=255,0,0\n2=0,0,255\n[WARP COLORS]\n2=7\n",
        base()
    );
    let e = read_str(&t, &Limits::default()).unwrap_err();
    assert_eq!((e.line, e.kind.clone()), (33, ErrorKind::Inconsistent));
}

#[test]
fn measure_quirks() {
    let t = base().replace("[WARP]\nThreads=4\n", "[WARP]\nThreads=4\nSpacing=0.1\n");
    has(&t, 7, W::MissingUnits);
    let t = base().replace(
        "[WARP]\nThreads=4\n",
        "[WARP]\nThreads=4\nUnits=furlongs\nSpacing=0.1\n",
    );
    has(&t, 9, W::UnknownUnits);
    assert_eq!(
        read_str(&t, &Limits::default())
            .unwrap()
            .draft
            .warp
            .spacing_mm(0),
        None
    );
    let t = base().replace(
        "[WARP]\nThreads=4\n",
        "[WARP]\nThreads=4\nUnits=Decipoints\nSpacing=72\nThickness=90\n",
    );
    has(&t, 7, W::ThicknessOverSpacing);
    let d = read_str(&t, &Limits::default()).unwrap().draft;
    assert!((d.warp.spacing_mm(0).unwrap() - 2.54).abs() < 1e-9);
}

#[test]
fn lifting_choices() {
    // Both: the tie-up and treadling are used, and a disagreement is reported.
    let t = format!("{}[LIFTPLAN]\n1=1,2\n2=2,3\n3=3,4\n4=1,3\n", base());
    let got = warnings(&t);
    assert!(got.iter().any(|(_, k)| *k == W::BothLiftplanAndTreadling));
    assert!(got.iter().any(|(_, k)| *k == W::LiftplanTreadlingDisagree));
    // A treadle with no tie-up and no lift plan to fall back on: an error at its line.
    let t = base().replace("[TREADLING]\n1=1\n", "[TREADLING]\n1=7\n");
    let e = read_str(&t, &Limits::default()).unwrap_err();
    assert_eq!((e.line, e.kind.clone()), (22, ErrorKind::Inconsistent));
    // Not a number: an error naming the key and the line.
    let t = base().replace("Shafts=4", "Shafts=four");
    let e = read_str(&t, &Limits::default()).unwrap_err();
    assert_eq!(e.line, 4);
    assert!(e.message.contains("shafts"), "{}", e.message);
}

#[test]
fn limits_refuse_at_once() {
    let limits = Limits {
        max_threads: 100,
        ..Limits::default()
    };
    let t = base().replace("[WARP]\nThreads=4\n", "[WARP]\nThreads=1000000000000\n");
    let e = read_str(&t, &limits).unwrap_err();
    assert_eq!((e.line, e.kind.clone()), (8, ErrorKind::TooLarge));
    let t = base().replace("[THREADING]\n1=1\n", "[THREADING]\n1=1\n150=1\n");
    assert_eq!(read_str(&t, &limits).unwrap_err().kind, ErrorKind::TooLarge);
    let tiny = Limits {
        max_file_bytes: 10,
        ..Limits::default()
    };
    assert_eq!(
        read_str(&base(), &tiny).unwrap_err().kind,
        ErrorKind::TooLarge
    );
}

/// What is not a WIF file is refused by its content, whatever its name: binary data (a PNG),
/// or text with none of a draft's sections.
#[test]
fn what_is_not_a_wif_is_refused() {
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01\0\0\0\x01\x08\x02\0\0\0";
    let e = drawloom_wif::read_bytes(png, &Limits::default()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotWif);
    assert!(e.message.contains("not a WIF file"), "{e}");
    for text in [
        "",
        "hello\nworld\n",
        "[SETTINGS]\ncolour=red\n",
        "a=1\nb=2\n",
    ] {
        let e = read_str(text, &Limits::default()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::NotWif, "{text:?}: {e}");
    }
    // Keys before the first header are still a WIF (WarpEngine writes them).
    assert!(read_str(&base().replace("[WIF]\n", ""), &Limits::default()).is_ok());
}

/// A title written by a Windows program (curly quotes, an en dash, the euro sign) reads as
/// those characters, with one warning at its line.
#[test]
fn windows_1252_text_reads_as_windows_wrote_it() {
    let mut bytes = base()
        .replace("[WIF]\nVersion=1.1\n", "[WIF]\nVersion=1.1\n[TEXT]\n")
        .into_bytes();
    let at = bytes.windows(7).position(|w| w == b"[TEXT]\n").unwrap() + 7;
    bytes.splice(
        at..at,
        b"Title=\x93Summer\x94 \x96 \x80 5\n".iter().copied(),
    );
    let read = drawloom_wif::read_bytes(&bytes, &Limits::default()).unwrap();
    assert_eq!(read.draft.text.title.as_deref(), Some("“Summer” – € 5"));
    let kinds: Vec<(usize, W)> = read.warnings.iter().map(|w| (w.line, w.kind)).collect();
    assert_eq!(kinds, vec![(4, W::Windows1252Fallback)]);
}
