//! Diagnostics: the warnings a tolerant read collects, and the errors that stop it.
//!
//! A warning says what was wrong with the file and which repair was made. Its [`WarningKind`]
//! is stable (its [`WarningKind::as_str`] name is part of the JSON output of `drawloom info`),
//! its line is the 1-based line of the file where the problem was seen (0 when the problem is
//! the absence of something, which has no line).

use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

use crate::file::{FileError, FileErrorKind};

/// What kind of quirk a [`Warning`] reports. The names are stable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum WarningKind {
    /// The bytes were not UTF-8; they were read as Windows-1252.
    Windows1252Fallback,
    /// The file has no `[WIF]` section header.
    MissingWifHeader,
    /// A line that is neither a section header, a `key=value` line nor a comment.
    JunkLine,
    /// `key=value` lines before the first section header (read as part of `[WIF]`).
    KeysBeforeSection,
    /// Text after the closing `]` of a section header.
    TextAfterHeader,
    /// A section that appears twice; its lines are merged, later keys win.
    DuplicateSection,
    /// A key that appears twice in a section; the later value wins.
    DuplicateKey,
    /// A key a data section cannot have (not a thread, treadle or colour number).
    BadKey,
    /// A key this reader does not know, in a section it knows. Ignored.
    UnknownKey,
    /// A section this reader does not know (and that is not `PRIVATE`). Skipped.
    UnknownSection,
    /// `[CONTENTS]` disagrees with the sections actually present.
    ContentsMismatch,
    /// A data line with an empty value.
    EmptyValue,
    /// A `0` inside a list of shafts or treadles, where 0 means "none". Dropped.
    ZeroInList,
    /// A data section numbered from 0; its keys were shifted to count from 1.
    ZeroBasedKeys,
    /// A thread number beyond `Threads`: the count was extended, or the line ignored.
    ThreadBeyondCount,
    /// A shaft number beyond `Shafts`: the count was extended.
    ShaftBeyondCount,
    /// A treadle number beyond `Treadles`: the count was extended.
    TreadleBeyondCount,
    /// A required count (`Threads`, `Shafts`, `Treadles`) is missing; taken from the data.
    MissingCount,
    /// `Rising Shed` is absent; a rising shed is assumed (what nearly every program means).
    RisingShedAssumed,
    /// The file has both a lift plan and a tie-up with treadling; the latter is used.
    BothLiftplanAndTreadling,
    /// The lift plan and the treadling of the same file describe different cloth.
    LiftplanTreadlingDisagree,
    /// The colour table is present but `[COLOR PALETTE]` is not (range 0..255 assumed) or
    /// is incomplete.
    PaletteIncomplete,
    /// A colour component outside the palette's `Range`; clamped.
    ColorOutOfRange,
    /// A colour index that is not in the colour table, where no woven thread uses it.
    BadColorIndex,
    /// A per-thread colour line whose value is not a colour index; the default is used.
    BadColorValue,
    /// The table has more rows than `Entries` says.
    PaletteEntriesExceeded,
    /// Spacing or thickness without `Units`; centimetres are assumed.
    MissingUnits,
    /// `Units` names no unit WIF knows; spacing and thickness are ignored.
    UnknownUnits,
    /// A thread thicker than its spacing (WIF says nothing of overlap); it is woven as thick as
    /// its slot.
    ThicknessOverSpacing,
    /// A negative spacing, thickness or zoom; ignored.
    BadMeasure,
    /// The file's `Version` is not 1.1 (read as 1.1 all the same).
    OtherVersion,
    /// A per-thread line that repeats the information of another line in a different form.
    ObsoleteForm,
}

impl WarningKind {
    /// The stable, kebab-case name of this kind.
    pub fn as_str(self) -> &'static str {
        use WarningKind::*;
        match self {
            Windows1252Fallback => "windows-1252-fallback",
            MissingWifHeader => "missing-wif-header",
            JunkLine => "junk-line",
            KeysBeforeSection => "keys-before-section",
            TextAfterHeader => "text-after-header",
            DuplicateSection => "duplicate-section",
            DuplicateKey => "duplicate-key",
            BadKey => "bad-key",
            UnknownKey => "unknown-key",
            UnknownSection => "unknown-section",
            ContentsMismatch => "contents-mismatch",
            EmptyValue => "empty-value",
            ZeroInList => "zero-in-list",
            ZeroBasedKeys => "zero-based-keys",
            ThreadBeyondCount => "thread-beyond-count",
            ShaftBeyondCount => "shaft-beyond-count",
            TreadleBeyondCount => "treadle-beyond-count",
            MissingCount => "missing-count",
            RisingShedAssumed => "rising-shed-assumed",
            BothLiftplanAndTreadling => "both-liftplan-and-treadling",
            LiftplanTreadlingDisagree => "liftplan-treadling-disagree",
            PaletteIncomplete => "palette-incomplete",
            ColorOutOfRange => "color-out-of-range",
            BadColorIndex => "bad-color-index",
            BadColorValue => "bad-color-value",
            PaletteEntriesExceeded => "palette-entries-exceeded",
            MissingUnits => "missing-units",
            UnknownUnits => "unknown-units",
            ThicknessOverSpacing => "thickness-over-spacing",
            BadMeasure => "bad-measure",
            OtherVersion => "other-version",
            ObsoleteForm => "obsolete-form",
        }
    }
}

impl fmt::Display for WarningKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A repaired quirk of the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// 1-based line of the file; 0 when the problem has no line (something absent).
    pub line: usize,
    /// What kind of quirk.
    pub kind: WarningKind,
    /// What was found and what was done about it.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: {} [{}]", self.line, self.message, self.kind)
        } else {
            write!(f, "{} [{}]", self.message, self.kind)
        }
    }
}

/// Why a file could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The file could not be opened or read.
    Io(String),
    /// The file, or a count it declares, is over a [`crate::Limits`] bound.
    TooLarge,
    /// A value that must be a number, a list of numbers or a boolean is not one.
    BadValue,
    /// A structural part is missing (no threading, neither treadling nor lift plan, …).
    Missing,
    /// The parts of the draft contradict each other in a way that cannot be repaired.
    Inconsistent,
    /// The file is not a WIF file at all: binary data, or text with no WIF section.
    NotWif,
}

/// An error that stops the read, with the file and line it concerns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WifError {
    /// The file, when the read was of a file.
    pub path: Option<PathBuf>,
    /// 1-based line; 0 when the problem has no line.
    pub line: usize,
    /// What kind of problem.
    pub kind: ErrorKind,
    /// The problem, in words.
    pub message: String,
    /// The file could not be read: why, with the operating system's error as its source.
    pub file: Option<Arc<FileError>>,
}

impl WifError {
    pub(crate) fn new(line: usize, kind: ErrorKind, message: impl Into<String>) -> Self {
        WifError {
            path: None,
            line,
            kind,
            message: message.into(),
            file: None,
        }
    }

    /// The file could not be read.
    pub(crate) fn from_file(e: FileError) -> Self {
        let kind = match e.kind {
            FileErrorKind::TooLarge { .. } => ErrorKind::TooLarge,
            _ => ErrorKind::Io(e.to_string()),
        };
        WifError {
            path: Some(e.path.clone()),
            line: 0,
            kind,
            message: e.to_string(),
            file: Some(Arc::new(e)),
        }
    }

    /// Attach the path of the file the error concerns.
    pub fn with_path(mut self, path: impl Into<PathBuf>) -> Self {
        self.path = Some(path.into());
        self
    }
}

impl std::error::Error for WifError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        // The file error's own words are this error's; its cause is the next link.
        self.file.as_deref().and_then(std::error::Error::source)
    }
}

impl fmt::Display for WifError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            return write!(f, "{file}");
        }
        let path = self
            .path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "<wif>".to_string());
        if self.line > 0 {
            write!(f, "{path}:{}: {}", self.line, self.message)
        } else {
            write!(f, "{path}: {}", self.message)
        }
    }
}

/// Collects warnings, folding repeats of the same kind in the same section into one line so a
/// file with ten thousand identical quirks yields a readable report (and bounded memory).
#[derive(Default)]
pub(crate) struct Diagnostics {
    pub warnings: Vec<Warning>,
    folded: Vec<(WarningKind, String, usize, usize)>, // kind, scope, index into warnings, extra
}

impl Diagnostics {
    pub fn warn(&mut self, line: usize, kind: WarningKind, message: impl Into<String>) {
        self.warnings.push(Warning {
            line,
            kind,
            message: message.into(),
        });
    }

    /// Warn once per `(kind, scope)`; later occurrences are counted into the first message.
    pub fn warn_folded(
        &mut self,
        scope: &str,
        line: usize,
        kind: WarningKind,
        message: impl Into<String>,
    ) {
        if let Some(entry) = self
            .folded
            .iter_mut()
            .find(|(k, s, _, _)| *k == kind && s == scope)
        {
            entry.3 += 1;
            return;
        }
        self.folded
            .push((kind, scope.to_string(), self.warnings.len(), 0));
        self.warn(line, kind, message);
    }

    pub fn finish(mut self) -> Vec<Warning> {
        for (_, _, index, extra) in &self.folded {
            if *extra > 0 {
                let w = &mut self.warnings[*index];
                w.message
                    .push_str(&format!(" (and {extra} more like it in this section)"));
            }
        }
        self.warnings
    }
}
