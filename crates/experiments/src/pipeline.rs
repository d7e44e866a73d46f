//! The run pipeline of a sweep, the one the CLI's `sdmg experiment X` and Python's
//! `sdmg.X` both call: a [`Source`] (the scenario with its text) and a [`Request`] (which
//! experiment, its sizes) give, with the seed (given, or the scenario's), the [`Header`] and
//! the experiment ([`Sweep::new`]); [`Sweep::run`] computes it whole or one `--shard K/N`
//! slice in a thread pool of its own, reporting progress; [`Sweep::of_shards`] and
//! [`Sweep::merge`] do the same for the shard files of one sweep. What comes out is an
//! [`Output`] (whole runs and merges) or a shard file's text: all a writer needs, so that
//! writers only write.

use crate::campaign::result::CampaignOutput;
use crate::campaign::{Campaign, setup};
use crate::realizations::{Realizations, RealizationsOutput};
use crate::security::SecurityMatrix;
use crate::security::result::SecurityOutput;
use crate::security::worst::{WorstRun, WorstRunError};
use crate::shard::{self, Loaded, MergeError, Shard, ShardFile};
use crate::tables::Tables;
use crate::topologies::{Topologies, TopologiesOutput};
use crate::{CampaignParams, Experiment, ExperimentError, Header, Kind, compute};
use sdmg_sim::scenario::{CASE_STUDY, Scenario, ScenarioError, Validated};
use std::ops::Range;

/// The most worker threads a sweep starts. More than the cores gain nothing, and every
/// thread reserves a stack: 4096 of them under a memory limit ended in a worker thread's
/// panic (std's own, when it cannot map the thread's signal stack) or an aborted allocation
/// rather than an error.
pub const MAX_THREADS: u64 = 256;

/// A scenario with the text it came from: the text travels in the header (and so in shard
/// files), the origin names it in messages.
#[derive(Clone, Debug)]
pub struct Source {
    /// The scenario file's text (TOML).
    pub text: String,
    /// The file, `<embedded case study>`, or what Python names it.
    pub origin: String,
    /// The text, validated.
    pub scenario: Scenario,
}

impl Source {
    /// The embedded case study ([`CASE_STUDY`]).
    pub fn case_study() -> Result<Source, ScenarioError> {
        let origin = "<embedded case study>".to_string();
        Ok(Source {
            scenario: Scenario::from_toml_str(CASE_STUDY, &origin)?,
            text: CASE_STUDY.to_string(),
            origin,
        })
    }

    /// Its scenario's power-talk channel checked to fit the tertiary period as DVSSS runs it
    /// ([`sdmg_sim::fit::check_dvsss`]), a misfit reported at the text's line: the attack
    /// experiment's check, whose DVSSS run is of any scenario.
    pub fn check_dvsss(&self) -> Result<(), ScenarioError> {
        let site = Validated::from_toml_str(&self.text, &self.origin)?.site;
        sdmg_sim::fit::check_dvsss(&self.scenario, &site)
    }
}

/// Which sweep, with its sizes and parameters: the flags of `sdmg experiment X`, Python's
/// keywords.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    /// Fig. 9 ([`crate::realizations`]).
    Realizations {
        /// N, draws of `P_M`.
        realizations: u64,
    },
    /// Fig. 10 ([`crate::topologies`]).
    Topologies {
        /// G, wireless layouts.
        graphs: u64,
        /// N, draws per layout.
        realizations: u64,
    },
    /// The fault campaign ([`crate::campaign`]).
    Campaign {
        /// N, variants.
        runs: u64,
        /// Simulated time of every run [s] (None: the scenario's `run.duration`).
        duration: Option<f64>,
        /// Whether the variants draw DER trips.
        trips: bool,
    },
    /// The attack × defence matrix ([`crate::security`]).
    Security {
        /// N, runs per cell.
        runs: u64,
    },
}

impl Request {
    /// The header of this request on `source`, with `seed` or the scenario's.
    pub fn header(&self, source: Source, seed: Option<u64>) -> Result<Header, ExperimentError> {
        let seed = seed.unwrap_or(source.scenario.seed);
        let text = source.text;
        Ok(match *self {
            Request::Realizations { realizations } => {
                Header::new(Kind::Realizations, text, seed, realizations, None)
            }
            Request::Topologies {
                graphs,
                realizations,
            } => Header::new(Kind::Topologies, text, seed, realizations, Some(graphs)),
            Request::Campaign {
                runs,
                duration,
                trips,
            } => {
                let periods = setup::periods(&source.scenario, &source.origin, duration)?;
                Header::campaign(text, seed, runs, CampaignParams { periods, trips })
            }
            Request::Security { runs } => Header::new(Kind::Security, text, seed, runs, None),
        })
    }
}

/// How a sweep runs.
#[derive(Clone, Copy)]
pub struct Job<'a> {
    /// Worker threads, `1..=`[`MAX_THREADS`] (None: one per core), in a pool of the job's
    /// own; the result does not depend on it.
    pub threads: Option<usize>,
    /// The interval [s] at which the security matrix's worst runs are simulated again with
    /// their time series recorded ([`SecurityMatrix::worst_runs`]); None: they are not.
    pub worst_runs: Option<f64>,
    /// Called from the workers as `k` more records are done.
    pub progress: &'a (dyn Fn(u64) + Sync),
}

/// One of the sweeps, set up from its header.
// One is made a run and moved a few times: boxing the larger variants would save nothing.
#[allow(clippy::large_enum_variant)]
pub enum Sweep {
    Realizations(Realizations),
    Topologies(Topologies),
    Campaign(Campaign),
    Security(SecurityMatrix),
}

/// `body` with `$e` bound to the experiment of whichever sweep `$sweep` is.
macro_rules! each {
    ($sweep:expr, $e:ident => $body:expr) => {
        match $sweep {
            Sweep::Realizations($e) => $body,
            Sweep::Topologies($e) => $body,
            Sweep::Campaign($e) => $body,
            Sweep::Security($e) => $body,
        }
    };
}

impl Sweep {
    /// The sweep `request` asks for on `source`, with `seed` or the scenario's.
    pub fn new(
        request: &Request,
        source: Source,
        seed: Option<u64>,
    ) -> Result<Sweep, ExperimentError> {
        let origin = source.origin.clone();
        Sweep::of(request.header(source, seed)?, &origin)
    }

    /// The experiment of `header`; `origin` names its scenario in messages.
    pub fn of(header: Header, origin: &str) -> Result<Sweep, ExperimentError> {
        Ok(match header.experiment {
            Kind::Realizations => Sweep::Realizations(Realizations::new(header, origin)?),
            Kind::Topologies => Sweep::Topologies(Topologies::new(header, origin)?),
            Kind::Campaign => Sweep::Campaign(Campaign::new(header, origin)?),
            Kind::Security => Sweep::Security(SecurityMatrix::new(header, origin)?),
        })
    }

    /// The sweep the shard files of `shards` (parsed with [`shard::parse`]) are slices of,
    /// once they are checked to be of one sweep and to cover it once.
    pub fn of_shards(shards: &mut [Loaded]) -> Result<Sweep, PipelineError> {
        let header = shard::same_experiment(shards)?.clone();
        // Before the experiment is set up: its size is then bounded by the records read.
        shard::check_cover(shards, shard::total(&header))?;
        // The scenario travels inside the shards; messages about it name the first shard.
        let origin = format!("{} (its scenario)", shards[0].name);
        Ok(Sweep::of(header, &origin)?)
    }

    /// What the sweep is.
    pub fn header(&self) -> &Header {
        each!(self, e => e.header())
    }

    /// The indices [`Sweep::run`] computes: all of them, or the slice `shard`.
    pub fn range(&self, shard: Option<Shard>) -> Range<u64> {
        let len = each!(self, e => e.len());
        shard.map_or(0..len, |s| s.range(len))
    }

    /// The whole sweep (its [`Output`]), or with `shard` its slice (the shard file).
    pub fn run(self, shard: Option<Shard>, job: &Job) -> Result<Outcome, PipelineError> {
        in_pool(
            job.threads,
            || each!(self, e => whole_or_slice(e, shard, job)),
        )?
    }

    /// The output of a single run, from the records of `shards` (those
    /// [`Sweep::of_shards`] set this sweep up from).
    pub fn merge(self, shards: Vec<Loaded>, job: &Job) -> Result<Output, PipelineError> {
        in_pool(job.threads, || {
            each!(self, e => {
                let records = shard::merge(&e, shards)?;
                let output = e.finish(&records)?;
                e.output(output, job)
            })
        })?
    }
}

/// A run's outcome.
pub enum Outcome {
    /// The whole sweep.
    Whole(Output),
    /// One slice.
    Slice(Slice),
}

/// One slice of a sweep, as its shard file.
pub struct Slice {
    /// Which slice.
    pub shard: Shard,
    /// Its indices.
    pub range: Range<u64>,
    /// The number of indices of the whole sweep.
    pub len: u64,
    /// The shard file's text: one line of JSON (shard files are read by programs and can be
    /// large).
    pub text: String,
}

/// The output of a whole sweep (boxed: they are large).
pub enum Output {
    Realizations(Box<RealizationsOutput>),
    Topologies(Box<TopologiesOutput>),
    Campaign(Box<CampaignOutput>),
    Security(Box<SecurityRun>),
}

/// The security matrix's output, with the matrix (its tables need the runs' draws) and the
/// worst runs simulated again ([`Job::worst_runs`]; empty when not asked for).
pub struct SecurityRun {
    pub matrix: SecurityMatrix,
    pub output: SecurityOutput,
    pub worst: Vec<WorstRun>,
}

impl Output {
    /// Which experiment.
    pub fn kind(&self) -> Kind {
        match self {
            Output::Realizations(_) => Kind::Realizations,
            Output::Topologies(_) => Kind::Topologies,
            Output::Campaign(_) => Kind::Campaign,
            Output::Security(_) => Kind::Security,
        }
    }

    /// `result.json`'s text: pretty JSON with a final newline.
    pub fn result_json(&self) -> Result<String, serde_json::Error> {
        let mut text = match self {
            Output::Realizations(o) => serde_json::to_string_pretty(&o.result),
            Output::Topologies(o) => serde_json::to_string_pretty(&o.result),
            Output::Campaign(o) => serde_json::to_string_pretty(&o.result),
            Output::Security(s) => serde_json::to_string_pretty(&s.output.result),
        }?;
        text.push('\n');
        Ok(text)
    }

    /// The experiment's tables, `(NAME, table)` in the order they are written.
    pub fn tables(&self) -> Tables {
        match self {
            Output::Realizations(o) => o.tables(),
            Output::Topologies(o) => o.tables(),
            Output::Campaign(o) => o.tables(),
            Output::Security(s) => s.output.tables(&s.matrix),
        }
    }
}

/// Why a sweep gave no output.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The scenario, the sizes, or a record that cannot be computed.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// Shard files that do not merge.
    #[error(transparent)]
    Merge(#[from] MergeError),
    /// A worst run of the security matrix that cannot be simulated again.
    #[error(transparent)]
    WorstRun(#[from] WorstRunError),
    /// The thread pool did not start.
    #[error(
        "cannot start {threads} worker threads: {source}; lower --threads (the result does \
         not depend on it)"
    )]
    Pool {
        /// The threads asked for (0: one per core).
        threads: usize,
        source: rayon::ThreadPoolBuildError,
    },
    /// An output that cannot be written as JSON (a bug).
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// Runs `f` in a rayon pool of its own with `threads` workers (None: one per core). The
/// experiments' results do not depend on it.
pub fn in_pool<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, PipelineError> {
    let threads = threads.unwrap_or(0); // 0: rayon's default, one per core
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|source| PipelineError::Pool { threads, source })?;
    Ok(pool.install(f))
}

/// An experiment's output as an [`Output`].
trait IntoOutput: Experiment + Sized {
    fn output(self, output: Self::Output, job: &Job) -> Result<Output, PipelineError>;
}

impl IntoOutput for Realizations {
    fn output(self, output: RealizationsOutput, _: &Job) -> Result<Output, PipelineError> {
        Ok(Output::Realizations(Box::new(output)))
    }
}

impl IntoOutput for Topologies {
    fn output(self, output: TopologiesOutput, _: &Job) -> Result<Output, PipelineError> {
        Ok(Output::Topologies(Box::new(output)))
    }
}

impl IntoOutput for Campaign {
    fn output(self, output: CampaignOutput, _: &Job) -> Result<Output, PipelineError> {
        Ok(Output::Campaign(Box::new(output)))
    }
}

impl IntoOutput for SecurityMatrix {
    fn output(self, output: SecurityOutput, job: &Job) -> Result<Output, PipelineError> {
        let worst = match job.worst_runs {
            Some(every) => self.worst_runs(&output, every)?,
            None => Vec::new(),
        };
        Ok(Output::Security(Box::new(SecurityRun {
            matrix: self,
            output,
            worst,
        })))
    }
}

/// `experiment` whole, or the slice `shard`.
fn whole_or_slice<E: IntoOutput>(
    experiment: E,
    shard: Option<Shard>,
    job: &Job,
) -> Result<Outcome, PipelineError> {
    let len = experiment.len();
    let Some(shard) = shard else {
        let output = crate::run(&experiment, job.progress)?;
        return Ok(Outcome::Whole(experiment.output(output, job)?));
    };
    let range = shard.range(len);
    let records = compute(&experiment, range.clone(), job.progress)?;
    let file = ShardFile::new(experiment.header().clone(), shard, len, records);
    let mut text = serde_json::to_string(&file)?;
    text.push('\n');
    Ok(Outcome::Slice(Slice {
        shard,
        range,
        len,
        text,
    }))
}
