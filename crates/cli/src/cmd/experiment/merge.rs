//! `sdmg experiment merge DIR... --out DIR`: the shard files of one sweep, checked and
//! combined, give the output directory a single run would have written, byte for byte.

use super::files;
use super::sweep::{job, pipeline_error, write};
use crate::error::{CliError, Result};
use sdmg_experiments::Sweep;
use sdmg_experiments::shard;
use std::fs;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Directories holding shard-K-of-N.json files (or the shard files themselves); one per
    /// cluster job, or one for all
    #[arg(value_name = "DIR", required = true)]
    inputs: Vec<PathBuf>,
    /// Output directory: result.json, CSVs and plots, as a single run writes them
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Also print result.json to stdout
    #[arg(long)]
    json: bool,
    /// File format of the tables: NAME.csv, or NAME.parquet with the seed, the sdmg version
    /// and the scenario's SHA-256 in its metadata
    #[arg(long, value_enum, default_value_t = files::Format::Csv)]
    format: files::Format,
}

pub fn run(args: &Args) -> Result<()> {
    let mut shards = Vec::new();
    for path in shard_paths(&args.inputs)? {
        let name = path.display().to_string();
        let text = fs::read_to_string(&path)
            .map_err(|e| CliError::input(format!("{name}: cannot read: {e}")))?;
        shards.push(shard::parse(&name, &text).map_err(CliError::input)?);
    }
    let sweep = Sweep::of_shards(&mut shards).map_err(pipeline_error)?;
    files::create_dir(&args.out)?;
    let how = files::TableFormat::of(args.format, sweep.header());
    let output = sweep
        .merge(shards, &job(None, &|_| {}))
        .map_err(pipeline_error)?;
    write(&output, &args.out, args.json, &how)
}

/// The shard files named by `inputs`: files as given, directories' `shard-K-of-N.json`
/// entries in name order.
fn shard_paths(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for input in inputs {
        if input.is_file() {
            paths.push(input.clone());
            continue;
        }
        let entries = fs::read_dir(input).map_err(|e| {
            CliError::input(format!(
                "{}: cannot read shard directory: {e}",
                input.display()
            ))
        })?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| is_shard_name(p))
            .collect();
        if found.is_empty() {
            return Err(CliError::input(format!(
                "{} holds no shard-K-of-N.json file; write shards with `sdmg experiment \
                 realizations|topologies|campaign|security --shard K/N --out {}`",
                input.display(),
                input.display()
            )));
        }
        found.sort();
        paths.extend(found);
    }
    Ok(paths)
}

/// `shard-K-of-N.json` with whole numbers K and N.
fn is_shard_name(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return false;
    };
    let Some(rest) = name
        .strip_prefix("shard-")
        .and_then(|r| r.strip_suffix(".json"))
    else {
        return false;
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    rest.split_once("-of-")
        .is_some_and(|(k, n)| digits(k) && digits(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_file_names() {
        assert!(is_shard_name(Path::new("d/shard-2-of-10.json")));
        for bad in [
            "shard-2-of-.json",
            "shard-a-of-2.json",
            "result.json",
            "shard-1-of-2.json.partial",
        ] {
            assert!(!is_shard_name(Path::new(bad)), "{bad}");
        }
    }
}
