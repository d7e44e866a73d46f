//! [`ScenarioWarning`]: a valid scenario that a run does not follow as written,
//! [`Validated`], a scenario together with the warnings of its validation, and [`Site`], where
//! a check made after validation (the power-talk channel's fit, `crate::fit`) points in the
//! file.

use std::fmt;
use std::path::Path;

use super::{Scenario, ScenarioError};

/// Something a valid scenario says that a run will not do: the file, the 1-based line and the
/// key (a dotted path such as `der.capacity`) of the value, and a message.
///
/// `Display` gives one line, `origin:line: key: message`, as a CLI prints it after
/// `warning: `.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioWarning {
    /// The file name (or other origin) shown in the message.
    pub origin: String,
    /// 1-based line of the value the warning is about.
    pub line: usize,
    /// Dotted key path of that value.
    pub key: String,
    /// The message without origin, line and key.
    pub message: String,
}

impl fmt::Display for ScenarioWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: {}: {}",
            self.origin, self.line, self.key, self.message
        )
    }
}

/// A validated scenario and the warnings of its validation (file order). The warnings are
/// not part of the [`Scenario`]: two files that validate to the same scenario are equal
/// whatever their lines, and a scenario edited in code has no stale warning attached.
#[derive(Debug, Clone, PartialEq)]
pub struct Validated {
    /// The scenario, as [`Scenario::from_toml_str`] gives it.
    pub scenario: Scenario,
    /// What a run will not do as the file says.
    pub warnings: Vec<ScenarioWarning>,
    /// Where the checks after validation report in the file.
    pub site: Site,
}

/// Where the power-talk channel's fit (`crate::fit`) reports a misfit in a scenario file: byte
/// offsets into its text of the values a message names. A scenario built in code has none
/// ([`Site::unplaced`]): its messages name the key only.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Site {
    /// The file name (or other origin) shown in messages.
    pub(crate) origin: String,
    /// The file's text, for the line, column and quote of a message.
    pub(crate) text: String,
    /// `control.tertiary_period`'s value.
    pub(crate) tertiary: Option<usize>,
    /// `powertalk.discovery`'s value.
    pub(crate) discovery: Option<usize>,
    /// The `[powertalk]` table.
    pub(crate) powertalk: Option<usize>,
    /// Where a misfit of default periods points: `[control]` (where to set the tertiary
    /// period), else `[powertalk]`, else the last `[[der]]` (the DERs make the length).
    pub(crate) fallback: Option<usize>,
}

impl Site {
    /// The site of a scenario that has no file, named `origin` in messages.
    pub fn unplaced(origin: &str) -> Site {
        Site {
            origin: origin.to_owned(),
            ..Site::default()
        }
    }

    /// The 1-based line of byte offset `at` of the text.
    pub(crate) fn line_at(&self, at: usize) -> usize {
        let at = at.min(self.text.len());
        self.text.as_bytes()[..at]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }
}

impl Validated {
    /// Reads, parses and validates a scenario file; messages name the file as given.
    pub fn from_path(path: &Path) -> Result<Validated, ScenarioError> {
        let origin = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ScenarioError::io(&origin, &e))?;
        Validated::from_bytes(bytes, &origin)
    }

    /// Parses and validates the bytes of a scenario file (UTF-8 checked first); `origin` is
    /// the file name shown in messages.
    pub fn from_bytes(bytes: Vec<u8>, origin: &str) -> Result<Validated, ScenarioError> {
        match String::from_utf8(bytes) {
            Ok(text) => Validated::from_toml_str(&text, origin),
            Err(e) => Err(ScenarioError::not_utf8(
                origin,
                e.as_bytes(),
                e.utf8_error(),
            )),
        }
    }

    /// Parses and validates scenario text; `origin` is the file name shown in messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Validated, ScenarioError> {
        let raw: super::raw::RawScenario =
            toml::from_str(text).map_err(|e| ScenarioError::from_toml(origin, text, &e))?;
        super::validate::validate(raw, text, origin)
    }
}
