//! # drawloom-wif
//!
//! A tolerant reader and a writer for WIF 1.1, the Weaving Information File format that every
//! weaving program reads and writes. It has no graphics dependencies: loom drivers and weaving
//! tools can use it alone.
//!
//! ```
//! let text = "[WIF]\nVersion=1.1\n[WEAVING]\nShafts=2\nTreadles=2\nRising Shed=true\n\
//!             [WARP]\nThreads=2\n[WEFT]\nThreads=2\n[THREADING]\n1=1\n2=2\n\
//!             [TIEUP]\n1=1\n2=2\n[TREADLING]\n1=1\n2=2\n";
//! let read = drawloom_wif::read_str(text, &drawloom_wif::Limits::default()).unwrap();
//! assert_eq!(read.draft.ends(), 2);
//! assert_eq!(read.draft.shafts_on_pick(0), vec![1]);
//! ```
//!
//! ## What it reads
//!
//! Every section and key of WIF 1.1: `[WIF]`, `[CONTENTS]`, `[COLOR PALETTE]`, `[COLOR TABLE]`,
//! the symbol palettes and tables, `[TEXT]`, `[WEAVING]`, `[WARP]`, `[WEFT]`, `[NOTES]`,
//! `[TIEUP]`, `[THREADING]` (several shafts per end), `[TREADLING]` (several treadles per pick),
//! `[LIFTPLAN]`, and the per-thread colour, spacing, thickness, zoom and symbol sections.
//! Private (`[PRIVATE …]`, TempoWeave's `[TW …]`) and unknown sections are skipped.
//!
//! ## How it reads
//!
//! As real files demand rather than as the spec hopes (see `parse.rs` for every choice):
//! names are case-insensitive, sections come in any order, a missing `[WIF]` header or
//! `[CONTENTS]` is fine, sparse data takes the defaults, CRLF, LF and CR line endings all read,
//! a BOM is dropped and non-UTF-8 bytes are read as Windows-1252. A `;` after a number starts a
//! comment; in a text value it is text. Every repair is a [`Warning`] with a stable
//! [`WarningKind`] and the line. What cannot be repaired is a [`WifError`] with the line.
//!
//! [`Limits`] bound every count read from a file before anything is allocated for it.
//!
//! ## Writing
//!
//! [`write_wif`] writes a [`Draft`] as WIF 1.1 text that this reader reads back to an equal
//! draft: the shed is stated explicitly and `[CONTENTS]` lists exactly the sections written.

#![warn(missing_docs)]

mod diag;
mod draft;
pub mod file;
mod lex;
mod parse;
mod write;

use std::path::Path;

pub use diag::{ErrorKind, Warning, WarningKind, WifError};
pub use draft::{
    ColorTable, DEFAULT_WARP_COLOR, DEFAULT_WEFT_COLOR, Draft, Lifting, Rgb8, Rows, Text,
    ThreadSet, Units,
};
pub use write::write_wif;

/// Bounds on what a file may ask for. Every count is checked against these before anything is
/// allocated for it, so a hostile file is refused at once.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest file read, in bytes (the largest real WIF we know is 366 KB).
    pub max_file_bytes: usize,
    /// Most ends, and most picks.
    pub max_threads: usize,
    /// Most shafts.
    pub max_shafts: u32,
    /// Most treadles.
    pub max_treadles: u32,
    /// Most drawdown cells (ends × picks).
    pub max_cells: usize,
    /// Largest colour (or symbol) index.
    pub max_colors: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_file_bytes: 64 << 20,
            max_threads: 100_000,
            max_shafts: 4096,
            max_treadles: 4096,
            max_cells: 1 << 26,
            max_colors: 1 << 16,
        }
    }
}

/// A draft and the repairs made to read it.
#[derive(Clone, Debug)]
pub struct ReadDraft {
    /// The draft.
    pub draft: Draft,
    /// Every repair, in the order found.
    pub warnings: Vec<Warning>,
}

/// Read a WIF file from bytes.
pub fn read_bytes(bytes: &[u8], limits: &Limits) -> Result<ReadDraft, WifError> {
    if bytes.len() > limits.max_file_bytes {
        return Err(WifError::new(
            0,
            ErrorKind::TooLarge,
            format!(
                "the file is {} bytes, over the limit of {}",
                bytes.len(),
                limits.max_file_bytes
            ),
        ));
    }
    // By content, not by name: text has no NUL byte, and a WIF file has WIF sections.
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(WifError::new(
            0,
            ErrorKind::NotWif,
            format!("not a WIF file: it holds binary data (a NUL byte at offset {at})"),
        ));
    }
    let mut diag = diag::Diagnostics::default();
    let text = lex::decode(bytes, &mut diag);
    let sections = lex::sections(&text, &mut diag);
    const WIF_SECTIONS: [&str; 10] = [
        "WIF",
        "CONTENTS",
        "WEAVING",
        "WARP",
        "WEFT",
        "THREADING",
        "TIEUP",
        "TREADLING",
        "LIFTPLAN",
        "COLOR TABLE",
    ];
    if !sections
        .iter()
        .any(|s| s.line > 0 && WIF_SECTIONS.contains(&s.name.as_str()))
    {
        return Err(WifError::new(
            0,
            ErrorKind::NotWif,
            "not a WIF file: it has none of the sections a draft has ([WIF], [WEAVING], \
             [THREADING], …)",
        ));
    }
    let (draft, warnings) = parse::read(&sections, limits, diag)?;
    Ok(ReadDraft { draft, warnings })
}

/// Read a WIF file from text.
pub fn read_str(text: &str, limits: &Limits) -> Result<ReadDraft, WifError> {
    read_bytes(text.as_bytes(), limits)
}

/// Read a WIF file from disk: a regular file of at most `limits.max_file_bytes`. Errors carry
/// the path.
pub fn read_file(path: impl AsRef<Path>, limits: &Limits) -> Result<ReadDraft, WifError> {
    let path = path.as_ref();
    let bytes =
        file::read_regular(path, limits.max_file_bytes as u64).map_err(WifError::from_file)?;
    read_bytes(&bytes, limits).map_err(|e| e.with_path(path))
}
