//! What every sweep command shares: its flags, the scenario file, the progress bar around
//! the pipeline ([`sdmg_experiments::pipeline`]), and the output directory of a whole run
//! (or a merge) or the shard file of a slice.

use super::files::{self, TableFormat};
use super::{campaign, realizations, security, topologies};
use crate::cmd::print_json;
use crate::error::{CliError, Result};
use indicatif::{ProgressBar, ProgressStyle};
use sdmg_experiments::pipeline::{Job, MAX_THREADS, Outcome, Output, PipelineError, Slice};
use sdmg_experiments::security::worst::WorstRunError;
use sdmg_experiments::shard::Shard;
use sdmg_experiments::{ExperimentError, MAX_INDEX, Request, Source, Sweep};
use sdmg_sim::RunError;
use serde_json::json;
use std::fs;
use std::path::{Path, PathBuf};

/// Interval between the recorded samples of the security matrix's worst runs [s].
const WORST_RECORD_EVERY: f64 = 5e-3;

/// N, realizations (per graph), of the realizations and topologies experiments.
#[derive(clap::Args, Debug)]
pub struct RealizationsArg {
    /// N, realizations (per graph)
    #[arg(long, value_name = "N", default_value_t = 1000,
          value_parser = clap::value_parser!(u64).range(1..=MAX_INDEX))]
    pub realizations: u64,
}

/// A sweep command's flags: its own `S` (its sizes), then those of every sweep.
#[derive(clap::Args, Debug)]
pub struct Args<S: clap::Args> {
    #[command(flatten)]
    pub sizes: S,
    #[command(flatten)]
    pub sweep: SweepArgs,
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

/// The scenario file, or the embedded case study.
pub fn source(path: Option<&Path>) -> Result<Source> {
    let Some(path) = path else {
        return Source::case_study().map_err(CliError::from);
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

/// Bad input (exit 2), or a worst run that stopped, a pool that did not start, or an output
/// that cannot be written (exit 1).
pub fn pipeline_error(e: PipelineError) -> CliError {
    match e {
        PipelineError::Experiment(e) | PipelineError::WorstRun(WorstRunError::Experiment(e)) => {
            experiment_error(e)
        }
        PipelineError::Merge(e) => CliError::input(e),
        PipelineError::WorstRun(WorstRunError::Run {
            source: RunError::Setup(msg),
            ..
        }) => CliError::input(msg),
        PipelineError::Json(e) => CliError::run(e),
        e => CliError::run(e),
    }
}

/// The pipeline's job: `threads`, the security matrix's worst runs, `progress`.
pub fn job(threads: Option<u64>, progress: &(dyn Fn(u64) + Sync)) -> Job<'_> {
    Job {
        threads: threads.map(|t| t as usize),
        worst_runs: Some(WORST_RECORD_EVERY),
        progress,
    }
}

/// Runs the sweep of `request` on the flags' scenario and seed: the whole run to the output
/// directory or, with `--shard`, one slice to a shard file.
pub fn run(request: Request, args: &SweepArgs) -> Result<()> {
    let source = source(args.scenario.as_deref())?;
    let sweep = Sweep::new(&request, source, args.seed).map_err(experiment_error)?;
    let how = TableFormat::of(args.format, sweep.header());
    files::create_dir(&args.out)?;
    let range = sweep.range(args.shard);
    let bar = progress(range.end - range.start, sweep.header().experiment.unit());
    let outcome = sweep.run(args.shard, &job(args.threads, &|k| bar.inc(k)));
    bar.finish_and_clear();
    match outcome.map_err(pipeline_error)? {
        Outcome::Whole(output) => write(&output, &args.out, args.json, &how),
        Outcome::Slice(slice) => write_slice(&slice, &args.out, args.json),
    }
}

/// Writes every output file of a whole run (or a merge) to `dir`, then reports on stdout.
pub fn write(output: &Output, dir: &Path, json: bool, how: &TableFormat) -> Result<()> {
    let result_json = output.result_json().map_err(CliError::run)?;
    files::write_text(&dir.join("result.json"), &result_json)?;
    files::write_tables(dir, &output.tables(), how)?;
    let (describe, files) = match output {
        Output::Realizations(o) => {
            realizations::plots(o, dir)?;
            (realizations::describe(o), realizations::FILES.to_string())
        }
        Output::Topologies(o) => {
            topologies::plots(o, dir)?;
            (topologies::describe(o), topologies::FILES.to_string())
        }
        Output::Campaign(o) => {
            campaign::plots(o, dir)?;
            (campaign::describe(o), campaign::FILES.to_string())
        }
        Output::Security(run) => {
            security::plots(run, dir, how)?;
            (security::describe(&run.output), security::files())
        }
    };
    if json {
        print!("{result_json}");
    } else {
        print!("{describe}");
        println!("wrote {}: {files}", dir.display());
    }
    Ok(())
}

/// Writes a slice's shard file to `dir`, then says where it went.
fn write_slice(slice: &Slice, dir: &Path, json: bool) -> Result<()> {
    let Slice {
        shard, range, len, ..
    } = slice;
    let path = dir.join(shard.file_name());
    files::write_text(&path, &slice.text)?;
    if json {
        print_json(&json!({
            "shard": shard.to_string(),
            "start": range.start,
            "end": range.end,
            "file": path.display().to_string(),
        }))
    } else {
        println!(
            "shard {shard}: indices {}..{} of {len}, wrote {}",
            range.start,
            range.end,
            path.display()
        );
        println!("combine all N shards with `sdmg experiment merge DIR... --out DIR`");
        Ok(())
    }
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
