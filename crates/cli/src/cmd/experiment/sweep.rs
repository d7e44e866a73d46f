//! What every experiment command shares: the flags of a sweep, the scenario, the thread
//! pool, the progress bar, and the choice between a whole run and one shard.

use super::files;
use crate::cmd::print_json;
use crate::error::{CliError, Result};
use indicatif::{ProgressBar, ProgressStyle};
use sdmg_experiments::shard::{Shard, ShardFile};
use sdmg_experiments::{Experiment, ExperimentError, MAX_INDEX, compute, run};
use sdmg_sim::scenario::{CASE_STUDY, Scenario};
use serde_json::json;
use std::fs;
use std::path::{Path, PathBuf};

/// The most worker threads `--threads` starts. More than the cores gain nothing, and every
/// thread reserves a stack: 4096 of them under a memory limit ended in a worker thread's
/// panic (std's own, when it cannot map the thread's signal stack) or an aborted allocation
/// rather than an error.
pub const MAX_THREADS: u64 = 256;

/// N, realizations (per graph), of the realizations and topologies experiments.
#[derive(clap::Args, Debug)]
pub struct RealizationsArg {
    /// N, realizations (per graph)
    #[arg(long, value_name = "N", default_value_t = 1000,
          value_parser = clap::value_parser!(u64).range(1..=MAX_INDEX))]
    pub realizations: u64,
}

/// Flags of every sweep.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Scenario file (TOML) [default: the embedded case study]
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Seed of the experiment's random streams [default: the scenario's seed]
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Output directory (result.json, CSVs, plots; or the shard file with --shard)
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also print result.json (with --shard: where the shard went) to stdout
    #[arg(long)]
    pub json: bool,
    /// Compute only the K-th of N slices of the index range and write DIR/shard-K-of-N.json;
    /// `sdmg experiment merge` combines the slices
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// File format of the tables: NAME.csv, or NAME.parquet with the seed, the sdmg version
    /// and the scenario's SHA-256 in its metadata
    #[arg(long, value_enum, default_value_t = files::Format::Csv)]
    pub format: files::Format,
    /// Worker threads, at most 256 [default: all cores]; the result does not depend on it
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
    pub threads: Option<u64>,
}

/// A scenario with the text it came from.
pub struct Source {
    pub text: String,
    /// Names it in messages.
    pub origin: String,
    pub scenario: Scenario,
}

/// The scenario file, or the embedded case study.
pub fn source(path: Option<&Path>) -> Result<Source> {
    let Some(path) = path else {
        let origin = "<embedded case study>".to_string();
        return Ok(Source {
            scenario: Scenario::from_toml_str(CASE_STUDY, &origin).map_err(CliError::from)?,
            text: CASE_STUDY.to_string(),
            origin,
        });
    };
    // Parse first: it reports unreadable and non-UTF-8 files with their position.
    let scenario = crate::cmd::load_scenario(path)?;
    let text = fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("{}: cannot read file: {e}", path.display())))?;
    Ok(Source {
        text,
        origin: path.display().to_string(),
        scenario,
    })
}

/// Every experiment error is bad input: the scenario, the sizes, or the shards.
pub fn experiment_error(e: ExperimentError) -> CliError {
    match e {
        ExperimentError::Scenario(e) => CliError::from(e),
        e => CliError::input(e),
    }
}

/// A whole run (`write` gets the result) or, with `--shard`, one slice to a shard file.
pub fn execute<E: Experiment>(
    experiment: &E,
    args: &SweepArgs,
    write: impl FnOnce(&E::Output) -> Result<()> + Send,
) -> Result<()> {
    let pool = pool(args.threads)?;
    files::create_dir(&args.out)?;
    let unit = experiment.header().experiment.unit();
    let Some(shard) = args.shard else {
        let bar = progress(experiment.len(), unit);
        let output = pool.install(|| run(experiment, &|k| bar.inc(k)));
        bar.finish_and_clear();
        let output = output.map_err(experiment_error)?;
        // In the pool too: what `write` computes in parallel (the security matrix's worst
        // runs) keeps to --threads.
        return pool.install(move || write(&output));
    };
    let range = shard.range(experiment.len());
    let bar = progress(range.end - range.start, unit);
    let records = pool.install(|| compute(experiment, range.clone(), &|k| bar.inc(k)));
    bar.finish_and_clear();
    let file = ShardFile::new(
        experiment.header().clone(),
        shard,
        experiment.len(),
        records.map_err(experiment_error)?,
    );
    let path = args.out.join(shard.file_name());
    files::write_text(&path, &files::json_line(&file)?)?;
    if args.json {
        print_json(&json!({
            "shard": shard.to_string(),
            "start": range.start,
            "end": range.end,
            "file": path.display().to_string(),
        }))
    } else {
        println!(
            "shard {shard}: indices {}..{} of {}, wrote {}",
            range.start,
            range.end,
            experiment.len(),
            path.display()
        );
        println!("combine all N shards with `sdmg experiment merge DIR... --out DIR`");
        Ok(())
    }
}

/// A pool of `threads` workers (all cores by default), local to this run.
fn pool(threads: Option<u64>) -> Result<rayon::ThreadPool> {
    let n = threads.map_or(0, |t| t as usize); // 0: rayon's default, one per core
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| {
            CliError::run(format!(
                "cannot start {n} worker threads: {e}; lower --threads (the result does not \
                 depend on it)"
            ))
        })
}

/// A bar on stderr, drawn only when stderr is a terminal; `unit` names what is counted.
fn progress(total: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    let template = format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{eta}} left");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar
}
