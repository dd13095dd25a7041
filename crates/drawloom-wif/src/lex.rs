//! From bytes to sections of `key=value` entries, with line numbers.
//!
//! Decoding: a UTF-8 BOM is dropped; UTF-8 is tried first, and bytes that are not UTF-8 are read
//! as Windows-1252, which is what weaving programs on Windows write, and is Latin-1 with
//! printable characters where Latin-1 has controls (every byte is a character, so this never
//! fails). Lines end at CRLF, LF or a
//! lone CR. Section and key names are matched case-insensitively: they are kept upper-cased with
//! runs of blanks folded to one space. Keys and values are trimmed; a line splits at its first
//! `=`. Comments (`;` at the start of a line) are dropped here; a `;` after a value is kept,
//! since only the reader knows whether the value is text (where `;` is text) or a number
//! (where it starts a comment).

use std::borrow::Cow;

use crate::diag::{Diagnostics, WarningKind};

/// One `key=value` line.
#[derive(Clone, Debug)]
pub(crate) struct Entry<'a> {
    /// Upper-cased, blank-folded key.
    pub key: Cow<'a, str>,
    /// The value, trimmed, comment not yet stripped.
    pub value: &'a str,
    /// 1-based line number.
    pub line: usize,
}

/// One `[section]` and its entries (duplicate sections already merged).
#[derive(Clone, Debug)]
pub(crate) struct Section<'a> {
    /// Upper-cased, blank-folded name.
    pub name: String,
    /// Line of the (first) header; 0 for the implied `[WIF]` of a header-less file.
    pub line: usize,
    pub entries: Vec<Entry<'a>>,
}

impl<'a> Section<'a> {
    /// Last entry with this key (later duplicates win).
    pub fn get(&self, key: &str) -> Option<&Entry<'a>> {
        self.entries.iter().rev().find(|e| e.key == key)
    }
}

/// Decode the file's bytes to text.
pub(crate) fn decode<'a>(bytes: &'a [u8], diag: &mut Diagnostics) -> Cow<'a, str> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            diag.warn(
                line,
                WarningKind::Windows1252Fallback,
                "the file is not UTF-8; read as Windows-1252",
            );
            Cow::Owned(bytes.iter().map(|&b| windows_1252(b)).collect())
        }
    }
}

/// A byte of Windows-1252: Latin-1, but for the printable characters Windows puts at
/// 0x80–0x9F (curly quotes, dashes, the euro sign), where Latin-1 has control characters.
/// The five bytes Windows leaves undefined there keep their Latin-1 meaning.
fn windows_1252(b: u8) -> char {
    const HIGH: [char; 32] = [
        '€', '\u{81}', '‚', 'ƒ', '„', '…', '†', '‡', 'ˆ', '‰', 'Š', '‹', 'Œ', '\u{8d}', 'Ž',
        '\u{8f}', '\u{90}', '‘', '’', '“', '”', '•', '–', '—', '˜', '™', 'š', '›', 'œ', '\u{9d}',
        'ž', 'Ÿ',
    ];
    match b {
        0x80..=0x9f => HIGH[usize::from(b - 0x80)],
        _ => char::from(b),
    }
}

/// Fold a key: as [`fold_name`], without copying the keys that need no change (numbers, the
/// great majority).
pub(crate) fn fold_key(s: &str) -> Cow<'_, str> {
    let s = s.trim_ascii();
    let plain = s
        .bytes()
        .all(|b| b.is_ascii_digit() || b.is_ascii_uppercase());
    if plain {
        Cow::Borrowed(s)
    } else {
        Cow::Owned(fold_name(s))
    }
}

/// Fold a name: upper case, trimmed, inner runs of white space as one space.
pub(crate) fn fold_name(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for word in s.split_whitespace() {
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(&word.to_uppercase());
    }
    out
}

/// Split text into lines at CRLF, LF or CR; each line comes with the position of its first
/// `=`, found in the same pass (most of a WIF file is short `key=value` lines).
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (usize, &str, Option<usize>)> {
    let bytes = text.as_bytes();
    let mut pos = 0usize;
    let mut number = 0usize;
    std::iter::from_fn(move || {
        if pos >= bytes.len() {
            return None;
        }
        number += 1;
        let start = pos;
        let mut eq = None;
        while pos < bytes.len() {
            match bytes[pos] {
                b'\n' | b'\r' => break,
                b'=' if eq.is_none() => eq = Some(pos - start),
                _ => {}
            }
            pos += 1;
        }
        let line = &text[start..pos];
        if pos < bytes.len() {
            pos += if bytes[pos] == b'\r' && bytes.get(pos + 1) == Some(&b'\n') {
                2
            } else {
                1
            };
        }
        Some((number, line, eq))
    })
}

/// Whether a section's lines are skipped unread (private data of other programs).
fn is_private(name: &str) -> bool {
    name.starts_with("PRIVATE") || name.starts_with("TW ")
}

/// Split the text into sections. Private sections are kept as empty sections (their names
/// matter for reporting; their lines are not ours to read).
pub(crate) fn sections<'a>(text: &'a str, diag: &mut Diagnostics) -> Vec<Section<'a>> {
    let mut out: Vec<Section> = Vec::new();
    let mut current: Option<usize> = None;
    let mut private = false;
    let mut saw_wif = false;
    let mut warned_before = false;
    for (number, raw, eq) in lines(text) {
        let line = raw.trim_ascii();
        if line.is_empty() || line.starts_with(';') {
            continue;
        }
        if let Some(rest) = line.strip_prefix('[') {
            let (name, after) = match rest.find(']') {
                Some(close) => (&rest[..close], rest[close + 1..].trim()),
                None => (rest, ""),
            };
            let name = fold_name(name);
            if !after.is_empty() {
                diag.warn(
                    number,
                    WarningKind::TextAfterHeader,
                    format!("text after the header of [{name}] ignored: {after:?}"),
                );
            }
            private = is_private(&name);
            saw_wif |= name == "WIF";
            current = Some(match out.iter().position(|s| s.name == name) {
                Some(existing) => {
                    if !private {
                        diag.warn(
                            number,
                            WarningKind::DuplicateSection,
                            format!(
                                "section [{name}] appears again (first at line {}); merged, later keys win",
                                out[existing].line
                            ),
                        );
                    }
                    existing
                }
                None => {
                    out.push(Section {
                        name,
                        line: number,
                        entries: Vec::new(),
                    });
                    out.len() - 1
                }
            });
            continue;
        }
        if private {
            continue;
        }
        let Some((key, value)) = eq.map(|k| (&raw[..k], &raw[k + 1..])) else {
            diag.warn_folded(
                &format!("junk@{current:?}"),
                number,
                WarningKind::JunkLine,
                format!("line ignored, it is neither a header nor key=value: {line:?}"),
            );
            continue;
        };
        let index = match current {
            Some(i) => i,
            None => {
                // Keys before any header: the WarpEngine files start with `Version=` etc.
                if !warned_before {
                    warned_before = true;
                    diag.warn(
                        number,
                        WarningKind::KeysBeforeSection,
                        "key lines before the first section header; read as part of [WIF]",
                    );
                }
                match out.iter().position(|s| s.name == "WIF") {
                    Some(i) => i,
                    None => {
                        out.push(Section {
                            name: "WIF".to_string(),
                            line: 0,
                            entries: Vec::new(),
                        });
                        out.len() - 1
                    }
                }
            }
        };
        out[index].entries.push(Entry {
            key: fold_key(key),
            value: value.trim_ascii(),
            line: number,
        });
    }
    if !saw_wif {
        diag.warn(
            0,
            WarningKind::MissingWifHeader,
            "the file has no [WIF] section header",
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_endings_all_split() {
        let got: Vec<_> = lines("a\r\nb=1\nc\rd").map(|(n, l, _)| (n, l)).collect();
        assert_eq!(got, vec![(1, "a"), (2, "b=1"), (3, "c"), (4, "d")]);
        let got: Vec<_> = lines("a\r\rb").map(|(n, l, _)| (n, l)).collect();
        assert_eq!(got, vec![(1, "a"), (2, ""), (3, "b")]);
        let eqs: Vec<_> = lines("k=v=w\nnone\n=x").map(|(_, _, e)| e).collect();
        assert_eq!(eqs, vec![Some(1), None, Some(0)]);
    }

    #[test]
    fn names_fold() {
        assert_eq!(fold_name("  Color   table "), "COLOR TABLE");
    }

    #[test]
    fn windows_1252_is_read_when_not_utf8() {
        let mut d = Diagnostics::default();
        // “Café” – 5 €, as Windows writes it: curly quotes, an en dash and the euro sign
        // where Latin-1 has control characters, and é where both agree.
        let text = decode(b"[TEXT]\nTitle=\x93Caf\xe9\x94 \x96 5 \x80\n", &mut d);
        assert!(text.contains("Title=“Café” – 5 €"), "{text}");
        assert!(!text.chars().any(|c| ('\u{80}'..='\u{9f}').contains(&c)));
        let w = d.finish();
        assert_eq!(w[0].kind, WarningKind::Windows1252Fallback);
        assert_eq!(w[0].line, 2);
        // The five bytes Windows-1252 leaves undefined keep their Latin-1 meaning.
        let mut d = Diagnostics::default();
        assert_eq!(
            decode(b"\x81\x8d\x8f\x90\x9d", &mut d),
            "\u{81}\u{8d}\u{8f}\u{90}\u{9d}"
        );
    }

    #[test]
    fn bom_is_dropped() {
        let mut d = Diagnostics::default();
        assert_eq!(decode(b"\xEF\xBB\xBF[WIF]", &mut d), "[WIF]");
    }
}
