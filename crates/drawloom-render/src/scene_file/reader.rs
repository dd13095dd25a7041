//! Typed reading of a TOML table with the line of every value: each getter names the key,
//! says what it expected and shows what it found, and [`Table::finish`] refuses the keys
//! nobody asked for.
//!
//! The scene is read from toml's spanned document rather than through serde, because serde's
//! messages cannot say which of three numbers is wrong, untagged enums report "did not match
//! any variant", and fixed-size arrays drop extra elements without a word.

use std::cell::RefCell;
use std::ops::Range as Span;
use std::path::Path;

use drawloom_cloth::Rgb;
use glam::Vec3;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::SceneError;
use crate::limits::Range;

/// The longest piece of a value or a key quoted in a message.
const QUOTE_CHARS: usize = 48;

/// Cut `text` to a length fit for quoting in a message.
pub(crate) fn clip(text: &str) -> String {
    clip_to(text, QUOTE_CHARS)
}

/// `text`'s first line, cut to `max` characters, with `…` where anything was cut.
pub(crate) fn clip_to(text: &str, max: usize) -> String {
    let text = text.trim();
    let one_line = text.lines().next().unwrap_or("");
    let mut out: String = one_line.chars().take(max).collect();
    if out.len() < text.len() {
        out.push('…');
    }
    out
}

/// The scene's text and name, for lines and messages.
pub(crate) struct Source<'a> {
    pub path: &'a Path,
    pub text: &'a str,
}

impl Source<'_> {
    /// The 1-based line of a byte offset.
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        1 + self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    }

    /// An error at `span`.
    pub fn err(&self, span: &Span<usize>, message: impl Into<String>) -> SceneError {
        SceneError::new(self.path, self.line_of(span.start), message.into())
    }

    /// The text of `span`, cut for a message.
    pub fn quote(&self, span: &Span<usize>) -> String {
        self.text
            .get(span.clone())
            .map(clip)
            .unwrap_or_else(|| "?".into())
    }
}

/// One table of the scene, read key by key.
pub(crate) struct Table<'a, 'i> {
    pub src: &'a Source<'a>,
    /// How messages name the table (`camera`, `light[2]`).
    pub name: String,
    pub table: &'a DeTable<'i>,
    pub span: Span<usize>,
    used: RefCell<Vec<&'static str>>,
}

/// What kind of TOML value `v` is, in words.
fn kind(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a number",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// The number `v` holds, integer or float.
fn as_number(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .ok()
            .map(|x| x as f64),
        DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
        _ => None,
    }
}

impl<'a, 'i> Table<'a, 'i> {
    pub fn new(
        src: &'a Source<'a>,
        name: impl Into<String>,
        table: &'a DeTable<'i>,
        span: Span<usize>,
    ) -> Self {
        Table {
            src,
            name: name.into(),
            table,
            span,
            used: RefCell::new(Vec::new()),
        }
    }

    /// The full name of `key` in messages.
    pub fn key_name(&self, key: &str) -> String {
        if self.name.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.name)
        }
    }

    /// An error about the table as a whole.
    pub fn err(&self, message: impl Into<String>) -> SceneError {
        let message = message.into();
        let message = if self.name.is_empty() {
            message
        } else {
            format!("{}: {message}", self.name)
        };
        self.src.err(&self.span, message)
    }

    /// The value of `key`, marked as read.
    pub fn raw(&self, key: &'static str) -> Option<&'a Spanned<DeValue<'i>>> {
        self.used.borrow_mut().push(key);
        self.table.get(key)
    }

    /// An error about `key`'s value: `NAME = VALUE: message`.
    pub fn bad(&self, key: &str, value: &Spanned<DeValue<'_>>, message: &str) -> SceneError {
        self.src.err(
            &value.span(),
            format!(
                "{} = {}: {message}",
                self.key_name(key),
                self.src.quote(&value.span())
            ),
        )
    }

    /// A required key is missing.
    pub fn missing(&self, key: &str, what: &str) -> SceneError {
        self.err(format!("`{key}` is missing: expected {what}"))
    }

    /// A number in `range`, or `None` when the key is absent.
    pub fn number(&self, key: &'static str, range: Range) -> Result<Option<f64>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let Some(x) = as_number(v.get_ref()) else {
            return Err(self.bad(
                key,
                v,
                &format!("expected a number, found {}", kind(v.get_ref())),
            ));
        };
        if !range.contains(x) {
            return Err(self.bad(
                key,
                v,
                &format!("expected a number from {}", range.describe()),
            ));
        }
        Ok(Some(x))
    }

    /// An `f32` in `range`, `default` when absent.
    pub fn f32_or(&self, key: &'static str, range: Range, default: f32) -> Result<f32, SceneError> {
        Ok(self.number(key, range)?.map_or(default, |x| x as f32))
    }

    /// A whole number in `range`, or `None` when absent.
    pub fn integer(&self, key: &'static str, range: Range) -> Result<Option<u64>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let x = match v.get_ref() {
            DeValue::Integer(_) => as_number(v.get_ref()),
            other => {
                return Err(self.bad(
                    key,
                    v,
                    &format!("expected a whole number, found {}", kind(other)),
                ));
            }
        };
        match x {
            Some(x) if range.contains(x) => Ok(Some(x as u64)),
            _ => Err(self.bad(
                key,
                v,
                &format!("expected a whole number from {}", range.describe()),
            )),
        }
    }

    /// A boolean, or `None` when absent.
    pub fn boolean(&self, key: &'static str) -> Result<Option<bool>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::Boolean(b) => Ok(Some(*b)),
            other => Err(self.bad(
                key,
                v,
                &format!("expected true or false, found {}", kind(other)),
            )),
        }
    }

    /// A string, or `None` when absent.
    pub fn string(&self, key: &'static str) -> Result<Option<String>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::String(s) => Ok(Some(s.to_string())),
            other => Err(self.bad(key, v, &format!("expected a string, found {}", kind(other)))),
        }
    }

    /// One of `choices`, or `None` when absent.
    pub fn choice(
        &self,
        key: &'static str,
        choices: &[&'static str],
    ) -> Result<Option<&'static str>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let expected = format!(
            "expected one of {}",
            choices
                .iter()
                .map(|c| format!("\"{c}\""))
                .collect::<Vec<_>>()
                .join(", ")
        );
        match v.get_ref() {
            DeValue::String(s) => choices
                .iter()
                .find(|c| **c == s.as_ref())
                .copied()
                .map(Some)
                .ok_or_else(|| self.bad(key, v, &expected)),
            other => Err(self.bad(key, v, &format!("{expected}, found {}", kind(other)))),
        }
    }

    /// Exactly `N` numbers, each in `range`, or `None` when absent.
    pub fn numbers<const N: usize>(
        &self,
        key: &'static str,
        range: Range,
    ) -> Result<Option<[f32; N]>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.bad(
                key,
                v,
                &format!(
                    "expected an array of {N} numbers, found {}",
                    kind(v.get_ref())
                ),
            ));
        };
        if items.len() != N {
            return Err(self.bad(
                key,
                v,
                &format!("expected {N} numbers, found {}", items.len()),
            ));
        }
        let mut out = [0.0f32; N];
        for (k, item) in items.iter().enumerate() {
            match as_number(item.get_ref()) {
                Some(x) if range.contains(x) => out[k] = x as f32,
                Some(_) => {
                    return Err(self.bad(
                        key,
                        v,
                        &format!(
                            "element {} is {}: expected numbers from {}",
                            k + 1,
                            self.src.quote(&item.span()),
                            range.describe()
                        ),
                    ));
                }
                None => {
                    return Err(self.bad(
                        key,
                        v,
                        &format!(
                            "element {} is {}: expected a number",
                            k + 1,
                            kind(item.get_ref())
                        ),
                    ));
                }
            }
        }
        Ok(Some(out))
    }

    /// A point or a vector: three coordinates.
    pub fn vec3(&self, key: &'static str, range: Range) -> Result<Option<Vec3>, SceneError> {
        Ok(self.numbers::<3>(key, range)?.map(Vec3::from))
    }

    /// A colour or a radiance: one number for grey or three for RGB, each in `range`.
    pub fn color(&self, key: &'static str, range: Range) -> Result<Option<Rgb>, SceneError> {
        Ok(self
            .one_or_many::<3>(key, range, "a number (grey) or an array of 3 (RGB)")?
            .map(Rgb::from))
    }

    /// One number for both, or two: `[u, v]`, each in `range`.
    pub fn pair(&self, key: &'static str, range: Range) -> Result<Option<[f32; 2]>, SceneError> {
        self.one_or_many::<2>(key, range, "a number or an array of 2")
    }

    /// One number for all `N`, or `N` of them, each in `range`; `expected` says so.
    fn one_or_many<const N: usize>(
        &self,
        key: &'static str,
        range: Range,
        expected: &str,
    ) -> Result<Option<[f32; N]>, SceneError> {
        let Some(v) = self.table.get(key) else {
            self.used.borrow_mut().push(key);
            return Ok(None);
        };
        if matches!(v.get_ref(), DeValue::Array(_)) {
            return self.numbers::<N>(key, range);
        }
        match self.number(key, range) {
            Ok(x) => Ok(x.map(|s| [s as f32; N])),
            Err(_) if as_number(v.get_ref()).is_none() => Err(self.bad(
                key,
                v,
                &format!("expected {expected}, found {}", kind(v.get_ref())),
            )),
            Err(e) => Err(e),
        }
    }

    /// A sub-table, or `None` when absent.
    pub fn table(&self, key: &'static str) -> Result<Option<Table<'a, 'i>>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::Table(t) => Ok(Some(Table::new(self.src, self.key_name(key), t, v.span()))),
            other => Err(self.bad(key, v, &format!("expected a table, found {}", kind(other)))),
        }
    }

    /// The tables of an array of tables (`[[light]]`), empty when absent.
    pub fn tables(&self, key: &'static str) -> Result<Vec<Table<'a, 'i>>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(Vec::new());
        };
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.bad(
                key,
                v,
                &format!(
                    "expected an array of tables ([[{key}]]), found {}",
                    kind(v.get_ref())
                ),
            ));
        };
        items
            .iter()
            .enumerate()
            .map(|(k, item)| match item.get_ref() {
                DeValue::Table(t) => Ok(Table::new(
                    self.src,
                    format!("{key}[{}]", k + 1),
                    t,
                    item.span(),
                )),
                other => Err(self.src.err(
                    &item.span(),
                    format!("{key}[{}]: expected a table, found {}", k + 1, kind(other)),
                )),
            })
            .collect()
    }

    /// Every key of the table with its value, for tables of free keys (cloth params).
    pub fn entries(&self) -> impl Iterator<Item = (&'a str, &'a Spanned<DeValue<'i>>)> {
        self.table.iter().map(|(k, v)| (k.get_ref().as_ref(), v))
    }

    /// Refuse any key no getter asked for.
    pub fn finish(self) -> Result<(), SceneError> {
        let used = self.used.borrow();
        for (key, _) in self.table.iter() {
            let name: &str = key.get_ref();
            if !used.contains(&name) {
                let mut expected: Vec<&str> = used.clone();
                expected.sort_unstable();
                expected.dedup();
                return Err(self.src.err(
                    &key.span(),
                    format!(
                        "{}: unknown key `{}` (expected one of: {})",
                        if self.name.is_empty() {
                            "the scene"
                        } else {
                            &self.name
                        },
                        clip(name),
                        expected.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A number or string value as text, for keys whose values are parsed elsewhere.
pub(crate) fn scalar_text(v: &DeValue<'_>) -> Option<String> {
    match v {
        DeValue::String(s) => Some(s.to_string()),
        DeValue::Integer(_) | DeValue::Float(_) => as_number(v).map(|x| x.to_string()),
        DeValue::Boolean(b) => Some(b.to_string()),
        _ => None,
    }
}

/// What kind of TOML value `v` is, for messages outside this module.
pub(crate) fn kind_of(v: &DeValue<'_>) -> &'static str {
    kind(v)
}
