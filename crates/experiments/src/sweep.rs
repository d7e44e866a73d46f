//! Parallel evaluation of an index range with rayon, in whatever thread pool is installed.

use super::{Experiment, ExperimentError};
use rayon::prelude::*;
use std::ops::Range;

/// The records of `range` (a sub-range of `0..experiment.len()`), in index order.
///
/// Records are computed in parallel but collected by index, so the thread count never
/// changes the output. `progress(k)` is called from the workers as `k` more records are done.
/// On failure, the error of the lowest failing index (deterministic, too).
pub fn compute<E: Experiment>(
    experiment: &E,
    range: Range<u64>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<E::Record>, ExperimentError> {
    // usize ranges are indexed parallel iterators (u64 ranges are not), which split evenly.
    let start = to_usize(range.start);
    let end = to_usize(range.end);
    let results: Vec<Result<E::Record, ExperimentError>> = (start..end)
        .into_par_iter()
        .with_min_len(E::BATCH)
        .map(|i| {
            let record = experiment.record(i as u64);
            progress(1);
            record
        })
        .collect();
    results.into_iter().collect()
}

/// The whole experiment: every record, then the reduction.
pub fn run<E: Experiment>(
    experiment: &E,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<E::Output, ExperimentError> {
    let records = compute(experiment, 0..experiment.len(), progress)?;
    experiment.finish(&records)
}

fn to_usize(i: u64) -> usize {
    // Sizes are bounded by MAX_INDEX² < 2^64 and the records must fit in memory anyway.
    usize::try_from(i).expect("index range fits in memory")
}

/// Checks that there are `len` records and that `records[k]` is index `k`.
pub(super) fn check_complete<E: Experiment>(
    records: &[E::Record],
    len: u64,
) -> Result<(), ExperimentError> {
    let incomplete = |detail: String| ExperimentError::Incomplete { len, detail };
    if records.len() as u64 != len {
        return Err(incomplete(format!("there are {} records", records.len())));
    }
    match records
        .iter()
        .enumerate()
        .find(|&(k, r)| E::index_of(r) != k as u64)
    {
        Some((k, r)) => Err(incomplete(format!(
            "record {k} is for index {}",
            E::index_of(r)
        ))),
        None => Ok(()),
    }
}
