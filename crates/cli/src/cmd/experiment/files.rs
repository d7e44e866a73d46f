//! Output files of the experiments: the directory, JSON and CSV written atomically (a
//! temporary name, then a rename, so a reader never sees half a file).

use crate::error::{CliError, Result};
use serde::Serialize;
use std::fs;
use std::path::Path;

/// Creates `dir` (and its parents); failure is the user's to fix (exit 2).
pub fn create_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).map_err(|e| {
        CliError::input(format!(
            "cannot create output directory {}: {e}",
            dir.display()
        ))
    })
}

/// Writes `text` to `path` through `path.partial`.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = Path::new(&tmp);
    fs::write(tmp, text)
        .map_err(|e| CliError::run(format!("cannot write {}: {e}", tmp.display())))?;
    fs::rename(tmp, path).map_err(|e| {
        CliError::run(format!(
            "cannot move {} to {}: {e}",
            tmp.display(),
            path.display()
        ))
    })
}

/// `value` as pretty JSON with a final newline, the text of `result.json` and of `--json`.
pub fn json_text(value: &impl Serialize) -> Result<String> {
    let mut text = serde_json::to_string_pretty(value).map_err(CliError::run)?;
    text.push('\n');
    Ok(text)
}

/// `value` as one line of JSON: shard files, which are read by programs and can be large.
pub fn json_line(value: &impl Serialize) -> Result<String> {
    let mut text = serde_json::to_string(value).map_err(CliError::run)?;
    text.push('\n');
    Ok(text)
}

/// A CSV table built in memory: a header, then rows. Numbers are written by `ryu`
/// (shortest text that reads back to the same `f64`), fields with commas or quotes quoted.
pub struct Csv {
    text: String,
}

impl Csv {
    pub fn new(header: &[&str]) -> Csv {
        let mut csv = Csv {
            text: String::new(),
        };
        csv.row(header.iter().map(|h| h.to_string()));
        csv
    }

    pub fn row(&mut self, cells: impl IntoIterator<Item = String>) {
        for (k, cell) in cells.into_iter().enumerate() {
            if k > 0 {
                self.text.push(',');
            }
            if cell.contains([',', '"', '\n']) {
                self.text.push('"');
                self.text.push_str(&cell.replace('"', "\"\""));
                self.text.push('"');
            } else {
                self.text.push_str(&cell);
            }
        }
        self.text.push('\n');
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        write_text(path, &self.text)
    }
}

/// `x` as CSV/JSON-style number text (`0.5`, `1e-12`).
pub fn num(x: f64) -> String {
    ryu::Buffer::new().format(x).to_string()
}

/// A set of DER ids as `{1, 2, 4, 5}`, the way plots and tables show it.
pub fn set_label(ids: &[u32]) -> String {
    crate::table::id_set(ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_only_what_needs_it() {
        let mut c = Csv::new(&["set", "count"]);
        c.row(["1,2".to_string(), "3".to_string()]);
        c.row(["a\"b".to_string(), num(1e-12)]);
        assert_eq!(c.text, "set,count\n\"1,2\",3\n\"a\"\"b\",1e-12\n");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(1.0), "1.0");
    }
}
