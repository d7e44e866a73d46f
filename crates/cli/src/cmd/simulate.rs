//! `sdmg simulate`: the co-simulation of a scenario, written to a directory.

use super::experiment::files::Format;
use super::{load_runnable, print_json, record_interval};
use crate::error::{CliError, Result};
use crate::table::{Table, compact_set};
use indicatif::{ProgressBar, ProgressStyle};
use sdmg_sim::series::recorder::{self, Sink};
use sdmg_sim::summary::{Blackout, Summary};
use sdmg_sim::{Options, RunError, run_to};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); `sdmg example` prints one to start from
    scenario: PathBuf,
    /// Output directory: timeseries.csv (or .parquet) and summary.json are written there
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Interval between rows of the time series [s]; by default 1 ms, or every primary period
    /// when a step is longer
    #[arg(long, value_name = "S")]
    record_every: Option<f64>,
    /// File format of the time series: timeseries.csv, or timeseries.parquet with the seed,
    /// the sdmg version, the scenario file's SHA-256 and the record interval in its metadata
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Also print summary.json to stdout
    #[arg(long)]
    json: bool,
}

pub fn run(args: &Args) -> Result<()> {
    let scenario = load_runnable(&args.scenario)?;
    // The bytes whose SHA-256 a Parquet file carries (read after the parse, which reports an
    // unreadable file with its cause).
    let source = fs::read(&args.scenario).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read file: {e}",
            args.scenario.display()
        ))
    })?;
    let record_every = record_interval(args.record_every, 1e-3, scenario.control.primary_period)?;
    fs::create_dir_all(&args.out).map_err(|e| {
        CliError::input(format!(
            "cannot create output directory {}: {e}",
            args.out.display()
        ))
    })?;
    let options = Options { record_every };
    // Both files are written under temporary names and renamed when complete, so an earlier
    // run's outputs are never left half-overwritten.
    let ext = args.format.extension();
    let csv_path = args.out.join(format!("timeseries.{ext}"));
    let csv_tmp = args.out.join(format!(".timeseries.{ext}.partial"));
    let file = fs::File::create(&csv_tmp)
        .map_err(|e| CliError::run(format!("cannot create {}: {e}", csv_tmp.display())))?;
    let file = std::io::BufWriter::new(file);
    let mut sink: Box<dyn Sink> = match args.format {
        Format::Csv => Box::new(recorder::Csv::new(file)),
        Format::Parquet => Box::new(recorder::Parquet::new(
            file,
            sdmg_sim::table::provenance(scenario.seed, &source, Some(record_every)),
        )),
    };
    let bar = progress_bar();
    let mut progress = |done: u64, total: u64| {
        bar.set_length(total);
        bar.set_position(done);
    };
    let result = run_to(&scenario, &options, &mut *sink, &mut progress);
    drop(sink);
    bar.finish_and_clear();
    let (summary, failure) = match result {
        Ok(s) => (Some(s), None),
        Err(f) => (f.partial, Some(f.error)),
    };
    if matches!(failure, Some(RunError::Setup(_))) {
        let _ = fs::remove_file(&csv_tmp);
        let e = failure.expect("matched");
        return Err(CliError::input(format!("{}: {e}", args.scenario.display())));
    }
    // A run that failed leaves its partial outputs beside an earlier run's complete ones,
    // named as partial; a complete run clears the partial ones an earlier failure left.
    let partial = format!("timeseries.partial.{ext}");
    let (csv_path, summary_path) = if failure.is_some() {
        (
            args.out.join(&partial),
            args.out.join("summary.partial.json"),
        )
    } else {
        for stale in [partial.as_str(), "summary.partial.json"] {
            let _ = fs::remove_file(args.out.join(stale));
        }
        (csv_path, args.out.join("summary.json"))
    };
    rename(&csv_tmp, &csv_path)?;
    if let Some(summary) = &summary {
        write_summary(&summary_path, summary)?;
        if args.json {
            print_json(&serde_json::to_value(summary).map_err(CliError::run)?)?;
        } else {
            print!("{}", period_table(summary));
            println!(
                "wrote {} and {}",
                csv_path.display(),
                summary_path.display()
            );
        }
    }
    match failure {
        // A run that left the grid without any DER is complete, but not a success.
        None => match summary.as_ref().map_or(&[][..], |s| &s.blackouts[..]) {
            [] => Ok(()),
            [first, rest @ ..] => Err(CliError::NoSource(blackout_message(
                first,
                rest.len(),
                &args.out.join("summary.json"),
            ))),
        },
        Some(e) => Err(CliError::run(format!(
            "{e} (the run up to then is in {} and {}; an earlier run's timeseries.{ext} and \
             summary.json there are kept)",
            csv_path.display(),
            summary_path.display()
        ))),
    }
}

/// One line on the `first` blackout and how many came after it.
fn blackout_message(first: &Blackout, more: usize, summary: &Path) -> String {
    let until = first
        .end
        .map_or("the end of the run".to_owned(), |t| format!("t = {t} s"));
    let more = match more {
        0 => String::new(),
        n => format!(" (and {n} more time(s))"),
    };
    format!(
        "every DER was offline from t = {} s to {until}{more}, the grid had no source; the \
         outputs are complete, {} lists the blackouts",
        first.start,
        summary.display()
    )
}

fn progress_bar() -> ProgressBar {
    // Drawn on stderr, and only when stderr is a terminal.
    let bar = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {percent:>3}% simulated, {eta} left")
    {
        bar.set_style(style);
    }
    bar
}

fn rename(from: &Path, to: &Path) -> Result<()> {
    fs::rename(from, to).map_err(|e| {
        CliError::run(format!(
            "cannot move {} to {}: {e}",
            from.display(),
            to.display()
        ))
    })
}

fn write_summary(path: &Path, summary: &Summary) -> Result<()> {
    let tmp = path.with_extension("json.partial");
    let text = serde_json::to_string_pretty(summary).map_err(CliError::run)?;
    let mut f = fs::File::create(&tmp)
        .map_err(|e| CliError::run(format!("cannot create {}: {e}", tmp.display())))?;
    f.write_all(text.as_bytes())
        .and_then(|_| f.write_all(b"\n"))
        .map_err(|e| CliError::run(format!("cannot write {}: {e}", tmp.display())))?;
    drop(f);
    rename(&tmp, path)
}

/// Table III: per period, the static run's and the dynamic run's set, J^cq and J^sc.
pub fn comparison_table(stat: &Summary, dynamic: &Summary) -> String {
    let mut t = Table::new([
        "period", "static V", "J^cq", "J^sc [A]", "DVSSS V", "J^cq", "J^sc [A]", "agreed",
    ]);
    for (a, b) in stat.periods.iter().zip(&dynamic.periods) {
        let j = |j: Option<f64>| j.map_or("-".into(), |j| format!("{j:.3}"));
        t.row([
            (a.index + 1).to_string(),
            compact_set(&a.vsc),
            format!("{:.2e}", a.j_cq),
            j(a.j_sc),
            compact_set(&b.vsc),
            format!("{:.2e}", b.j_cq),
            j(b.j_sc),
            b.agreed
                .map_or("-".into(), |x| if x { "yes" } else { "no" }.into()),
        ]);
    }
    t.render()
}

/// One row per tertiary period: its VSC set, J^cq and J^sc at its end, and for a dynamic
/// run its power-talk channel, collisions and whether all views agreed.
pub fn period_table(summary: &Summary) -> String {
    let dynamic = summary.periods.iter().any(|p| p.ptch.is_some());
    let mut header = vec!["period", "start [s]", "V", "J^cq", "J^sc [A]"];
    if dynamic {
        header.extend(["PTCh [s]", "collisions", "agreed"]);
    }
    let mut t = Table::new(header);
    for p in &summary.periods {
        let mut row = vec![
            (p.index + 1).to_string(),
            format!("{:.1}", p.start),
            compact_set(&p.vsc),
            format!("{:.2e}", p.j_cq),
            p.j_sc.map_or("-".into(), |j| format!("{j:.3}")),
        ];
        if dynamic {
            row.push(
                p.ptch
                    .map_or("-".into(), |w| format!("{:.2}+{:.2}", w.start, w.duration)),
            );
            row.push(p.collisions.map_or("-".into(), |c| c.to_string()));
            row.push(
                p.agreed
                    .map_or("-".into(), |a| if a { "yes" } else { "no" }.into()),
            );
        }
        t.row(row);
    }
    t.render()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sdmg_sim::scenario::{Policy, Scenario};

    /// The case study's run, its sets replaced by `vsc`: what a 255-DER run would print.
    fn with_sets(policy: Policy, vsc: &[u32]) -> Summary {
        let mut s = Scenario::case_study();
        s.selection.policy = policy;
        let options = Options { record_every: 1.0 };
        let mut summary = sdmg_sim::run(&s, &options, std::io::sink(), &mut |_, _| {})
            .expect("the case study runs");
        for p in &mut summary.periods {
            p.vsc = vsc.to_vec();
        }
        summary
    }

    #[test]
    fn the_dynamic_tables_stay_narrow_at_255_ders() {
        let every_other: Vec<u32> = (1..=255).step_by(2).collect();
        let dynamic = with_sets(Policy::Dynamic, &every_other);
        let stat = with_sets(Policy::Static, &every_other);
        for table in [period_table(&dynamic), comparison_table(&stat, &dynamic)] {
            assert_eq!(table.lines().count(), 4, "{table}");
            for line in table.lines() {
                assert!(line.chars().count() < 100, "{line}");
            }
            assert!(table.contains("128 DERs: 1, 3, 5, …"), "{table}");
        }
    }
}
