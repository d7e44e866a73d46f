//! Output files of the experiments: the directory, JSON, and the tables as CSV or Parquet,
//! written atomically (a temporary name, then a rename, so a reader never sees half a file).

use crate::error::{CliError, Result};
use sdmg_sim::table::Table;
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

/// Writes `table` as CSV to `path` through `path.partial`.
pub fn write_table(path: &Path, table: &Table) -> Result<()> {
    write_text(path, &table.to_csv())
}

/// The file format of tables and time series.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    /// CSV text
    #[default]
    Csv,
    /// Parquet, with the seed, the sdmg version and the scenario's SHA-256 in its metadata
    Parquet,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
        }
    }
}

/// How the tables of an experiment are written: the format and, for Parquet, the files'
/// key-value metadata ([`sdmg_sim::table::provenance`]).
#[derive(Clone, Debug, Default)]
pub struct TableFormat {
    pub format: Format,
    pub metadata: Vec<(String, String)>,
}

impl TableFormat {
    /// `format`, with the provenance of the experiment of `header`: its seed and the SHA-256
    /// of its scenario text (the file's bytes, or the embedded case study's).
    pub fn of(format: Format, header: &sdmg_experiments::Header) -> TableFormat {
        TableFormat {
            format,
            metadata: sdmg_sim::table::provenance(header.seed, header.scenario.as_bytes(), None),
        }
    }
}

impl TableFormat {
    /// The same, with the interval between the rows of a time series in the metadata.
    pub fn with_record_every(&self, record_every: f64) -> TableFormat {
        let mut how = self.clone();
        how.metadata.push((
            "sdmg.record_every".to_string(),
            ryu::Buffer::new().format(record_every).to_string(),
        ));
        how
    }
}

/// Writes each `(NAME, table)` of `tables` to `dir/NAME.csv` (or `.parquet`), each through a
/// temporary name.
pub fn write_tables(dir: &Path, tables: &[(&str, Table)], how: &TableFormat) -> Result<()> {
    for (name, table) in tables {
        let path = dir.join(format!("{name}.{}", how.format.extension()));
        match how.format {
            Format::Csv => write_table(&path, table)?,
            Format::Parquet => write_parquet(&path, table, how.metadata.clone())?,
        }
    }
    Ok(())
}

/// Writes `table` as a Parquet file with `metadata` to `path` through `path.partial`.
pub fn write_parquet(path: &Path, table: &Table, metadata: Vec<(String, String)>) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = Path::new(&tmp);
    let file = fs::File::create(tmp)
        .map_err(|e| CliError::run(format!("cannot create {}: {e}", tmp.display())))?;
    let mut out = sdmg_sim::table::parquet::write(table, std::io::BufWriter::new(file), metadata)
        .map_err(|e| CliError::run(format!("cannot write {}: {e}", tmp.display())))?;
    std::io::Write::flush(&mut out)
        .map_err(|e| CliError::run(format!("cannot write {}: {e}", tmp.display())))?;
    drop(out);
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
