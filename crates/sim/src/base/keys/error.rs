//! [`ScenarioError`]: what is wrong with a scenario file, where, and for which key.

use std::fmt;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The class of a [`ScenarioError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The file could not be read (missing, unreadable, not UTF-8).
    Io(std::io::ErrorKind),
    /// The text is not valid TOML (unclosed bracket, unquoted string, duplicate key, …).
    Syntax,
    /// Valid TOML that does not fit the format: unknown key, wrong type, unknown variant.
    Schema,
    /// Well-formed but not a valid scenario: a value out of range, a missing required key, a
    /// reference to an unknown id, a duplicate id, an inconsistent grid or timing.
    Invalid,
}

/// An error in a scenario: the file, the position (1-based line and column) when known, the key
/// (a dotted path such as `der.capacity`) when known, and a message.
///
/// `Display` gives one line, `origin:line:column: key: message`, e.g.
/// `scenario.toml:12:12: der.capacity: must be >= 0 W, got -5`; parts that are unknown are left
/// out (`scenario.toml: cannot read file: …`). [`ScenarioError::snippet`] renders the offending
/// source line with a caret for a CLI that wants to show more.
///
/// The error is one pointer wide (the details are boxed), so `Result<_, ScenarioError>` stays
/// small.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioError(Box<Details>);

#[derive(Debug, Clone, PartialEq, Eq)]
struct Details {
    origin: String,
    kind: ErrorKind,
    line: Option<usize>,
    column: Option<usize>,
    key: Option<String>,
    message: String,
    source_line: Option<String>,
}

impl ScenarioError {
    /// The class of the error.
    pub fn kind(&self) -> ErrorKind {
        self.0.kind
    }

    /// The file name (or other origin) shown in the message.
    pub fn origin(&self) -> &str {
        &self.0.origin
    }

    /// 1-based line of the offending text, when known.
    pub fn line(&self) -> Option<usize> {
        self.0.line
    }

    /// 1-based column (in characters) of the offending text, when known.
    pub fn column(&self) -> Option<usize> {
        self.0.column
    }

    /// Dotted key path (`grid.line.resistance`, `event.der`), when known.
    pub fn key(&self) -> Option<&str> {
        self.0.key.as_deref()
    }

    /// The message without origin, position and key.
    pub fn message(&self) -> &str {
        &self.0.message
    }

    /// The offending source line and a caret under the column, e.g.
    ///
    /// ```text
    ///    12 | capacity = -5
    ///       |            ^
    /// ```
    ///
    /// `None` when the error has no position.
    pub fn snippet(&self) -> Option<String> {
        let (line, column, text) = (self.0.line?, self.0.column?, self.0.source_line.as_deref()?);
        let gutter = line.to_string().len().max(4);
        Some(format!(
            "{line:>gutter$} | {text}\n{blank:>gutter$} | {pad}^",
            blank = "",
            pad = " ".repeat(column.saturating_sub(1)),
        ))
    }

    pub(crate) fn io(origin: &str, err: &std::io::Error) -> Self {
        Self::bare(
            origin,
            ErrorKind::Io(err.kind()),
            format!("cannot read file: {err}"),
        )
    }

    pub(crate) fn bare(origin: &str, kind: ErrorKind, message: String) -> Self {
        ScenarioError(Box::new(Details {
            origin: origin.to_owned(),
            kind,
            line: None,
            column: None,
            key: None,
            message,
            source_line: None,
        }))
    }

    /// A semantic error without position (something is missing from the whole file).
    pub(crate) fn keyed(origin: &str, key: &str, message: String) -> Self {
        let mut e = Self::bare(origin, ErrorKind::Invalid, message);
        e.0.key = Some(key.to_owned());
        e
    }

    /// An error at byte offset `at` of `text` (clamped into the text).
    pub(crate) fn at(
        origin: &str,
        text: &str,
        kind: ErrorKind,
        at: usize,
        key: Option<String>,
        message: String,
    ) -> Self {
        let (line, column, source_line) = locate(text, at);
        ScenarioError(Box::new(Details {
            origin: origin.to_owned(),
            kind,
            line: Some(line),
            column: Some(column),
            key,
            message,
            source_line: Some(source_line.to_owned()),
        }))
    }

    /// Bytes that are not UTF-8, positioned after their valid prefix.
    pub(crate) fn not_utf8(origin: &str, bytes: &[u8], err: std::str::Utf8Error) -> Self {
        let valid = err.valid_up_to();
        let prefix = std::str::from_utf8(&bytes[..valid]).unwrap_or_default();
        Self::at(
            origin,
            prefix,
            ErrorKind::Io(std::io::ErrorKind::InvalidData),
            valid,
            None,
            format!("the file is not valid UTF-8 (byte {valid})"),
        )
    }

    /// Translates an error of the `toml` crate (syntax, unknown key, wrong type).
    pub(crate) fn from_toml(origin: &str, text: &str, err: &toml::de::Error) -> Self {
        let syntax = DeTable::parse(text).is_err();
        let kind = if syntax {
            ErrorKind::Syntax
        } else {
            ErrorKind::Schema
        };
        let mut message = polish_toml_message(err.message());
        let Some(span) = err.span() else {
            return Self::bare(origin, kind, message);
        };
        let key = if syntax {
            None
        } else {
            key_path_at(text, span.start)
        };
        if message == "duplicate key" {
            if let Some(k) = text.get(span.clone()).filter(|k| !k.trim().is_empty()) {
                message = format!("duplicate key `{}`", k.trim());
            }
        }
        Self::at(origin, text, kind, span.start, key, message)
    }
}

impl ScenarioError {
    /// The error of a text that was `inner` placed after `offset` lines of another: its
    /// position moved into `inner` (and the origin renamed) when it lies there.
    pub(crate) fn relocated(mut self, origin: &str, inner: &str, offset: usize) -> Self {
        self.0.origin = origin.to_owned();
        if let Some(line) = self.0.line.filter(|&l| l > offset) {
            let line = line - offset;
            self.0.line = Some(line);
            self.0.source_line = inner.lines().nth(line - 1).map(str::to_owned);
        }
        self
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0.origin)?;
        if let Some(line) = self.0.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.0.column {
                write!(f, ":{column}")?;
            }
        }
        if let Some(key) = &self.0.key {
            write!(f, ": {key}")?;
        }
        write!(f, ": {}", self.0.message)
    }
}

impl std::error::Error for ScenarioError {}

/// 1-based line, 1-based column (in characters) and the text of that line, for byte offset `at`.
/// Never panics: the offset is clamped and moved back to a character boundary.
pub(crate) fn locate(text: &str, at: usize) -> (usize, usize, &str) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let line = text[..line_start].matches('\n').count() + 1;
    let column = text[line_start..at].chars().count() + 1;
    let source_line = text[line_start..line_end].trim_end_matches('\r');
    (line, column, source_line)
}

/// Serde speaks Rust; say it in TOML terms.
fn polish_toml_message(message: &str) -> String {
    let mut m = message.trim().replace('\n', "; ");
    for (rust, toml) in [
        ("expected f64", "expected a number"),
        ("expected i64", "expected an integer"),
        ("expected a boolean", "expected true or false"),
        ("expected a sequence", "expected an array"),
        ("floating point", "float"),
        ("unknown field", "unknown key"),
    ] {
        m = m.replace(rust, toml);
    }
    // "expected struct RawGrid" -> "expected a table"
    if let Some(i) = m.find("expected struct ") {
        let end = m[i + 16..]
            .find(|c: char| !c.is_alphanumeric() && c != '_')
            .map_or(m.len(), |e| i + 16 + e);
        m.replace_range(i..end, "expected a table");
    }
    m
}

/// The dotted key path of the innermost key or value whose span contains byte `pos`.
/// Indices of arrays are left out (`der.position`), the line number tells which entry.
fn key_path_at(text: &str, pos: usize) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    let mut path = Vec::new();
    find_in_table(doc.get_ref(), pos, &mut path).then(|| path.join("."))
}

fn contains(span: &Range<usize>, pos: usize) -> bool {
    span.contains(&pos) || (span.is_empty() && span.start == pos)
}

fn find_in_table(table: &DeTable<'_>, pos: usize, path: &mut Vec<String>) -> bool {
    for (key, value) in table {
        path.push(key.get_ref().to_string());
        if contains(&key.span(), pos) || find_in_value(value, pos, path) {
            return true;
        }
        path.pop();
    }
    false
}

fn find_in_value(value: &Spanned<DeValue<'_>>, pos: usize, path: &mut Vec<String>) -> bool {
    match value.get_ref() {
        DeValue::Table(table) => find_in_table(table, pos, path),
        DeValue::Array(items) => {
            items.iter().any(|item| find_in_value(item, pos, path))
                || (items.iter().all(|item| !item.get_ref().is_table())
                    && contains(&value.span(), pos))
        }
        _ => contains(&value.span(), pos),
    }
}
