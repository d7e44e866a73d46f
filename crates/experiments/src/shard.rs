//! Sharding a sweep over many processes: `--shard K/N` computes the K-th of N contiguous
//! slices of the index range and writes its records to a shard file; [`merge`] puts shard
//! files back together into the records of the whole range, which reduce to the same result
//! as one run (the reduction sees the same records in the same order).
//!
//! A shard file (`shard-K-of-N.json`) is one JSON object:
//! `{"format": "sdmg-experiment-shard", "format_version": 1, "header": {..}, "shard":
//! {"k", "n", "start", "end"}, "records": [..]}`, with the experiment's [`Header`] (scenario
//! text included, so a shard is self-contained) and the records of indices `start..end`.

use super::{CampaignParams, Experiment, Header, Kind};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// The `format` of a shard file.
pub const FORMAT: &str = "sdmg-experiment-shard";
/// The `format_version` this version writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// `K/N`: the K-th (from 1) of N slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 1 ..= N.
    pub k: u64,
    /// N >= 1.
    pub n: u64,
}

impl Shard {
    /// The K-th of N contiguous, near-equal slices of `0..total`:
    /// `⌊total·(K−1)/N⌋ .. ⌊total·K/N⌋`. Empty when N > total for some K; the slices of
    /// K = 1..=N cover `0..total` exactly once.
    pub fn range(&self, total: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(total) * u128::from(k) / u128::from(self.n)) as u64;
        at(self.k - 1)..at(self.k)
    }

    /// `shard-K-of-N.json`.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.json", self.k, self.n)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let usage = "write it as K/N with whole numbers 1 <= K <= N, e.g. 2/8 for the \
                     second of eight slices";
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not K/N; {usage}"))?;
        let number = |t: &str, what: &str| {
            t.trim()
                .parse::<u64>()
                .map_err(|_| format!("{what} in `{s}` is not a whole number; {usage}"))
        };
        let (k, n) = (number(k, "K")?, number(n, "N")?);
        if n == 0 {
            return Err(format!("N = 0 slices in `{s}`; {usage}"));
        }
        if k == 0 || k > n {
            return Err(format!(
                "K = {k} is not one of the {n} slices 1..={n} in `{s}`; {usage}"
            ));
        }
        Ok(Shard { k, n })
    }
}

/// Where a shard sits in the index range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Place {
    /// K.
    pub k: u64,
    /// N.
    pub n: u64,
    /// First index.
    pub start: u64,
    /// One past the last index.
    pub end: u64,
}

/// A shard file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile<R> {
    /// [`FORMAT`].
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The experiment.
    pub header: Header,
    /// The slice.
    pub shard: Place,
    /// The records of `shard.start..shard.end`, in index order.
    pub records: Vec<R>,
}

impl<R> ShardFile<R> {
    /// The shard file of `records` (those of `shard.range(total)`).
    pub fn new(header: Header, shard: Shard, total: u64, records: Vec<R>) -> ShardFile<R> {
        let range = shard.range(total);
        ShardFile {
            format: FORMAT.to_string(),
            format_version: FORMAT_VERSION,
            header,
            shard: Place {
                k: shard.k,
                n: shard.n,
                start: range.start,
                end: range.end,
            },
            records,
        }
    }
}

/// A shard file without its records.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Head {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    format_version: u32,
    header: Header,
    shard: Place,
}

/// A shard file read but not yet checked against the others; `records` still untyped.
#[derive(Debug)]
pub struct Loaded {
    /// Its name in messages (the path).
    pub name: String,
    /// The experiment.
    pub header: Header,
    /// The slice.
    pub shard: Place,
    records: serde_json::Value,
}

/// Why shard files do not merge.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No shard file given.
    #[error("no shard files to merge{0}")]
    Nothing(String),
    /// Not a shard file of this format.
    #[error("{name}: not an sdmg experiment shard file: {why}")]
    NotAShard {
        /// The file.
        name: String,
        /// What is wrong.
        why: String,
    },
    /// Shards of different experiments.
    #[error(
        "{other} does not belong to the same experiment as {first}: {what}; merge only the \
         shards of one run (same scenario, --seed, --realizations, --graphs, --runs, --duration, \
         --no-trips, sdmg version)"
    )]
    Mismatch {
        /// The reference shard.
        first: String,
        /// The shard that differs.
        other: String,
        /// The differing parameter.
        what: String,
    },
    /// Two shards cover the same indices.
    #[error(
        "{a} (indices {a_range:?}) and {b} (indices {b_range:?}) overlap; every index must come \
         from exactly one shard (a shard passed twice, or slices of different --shard K/N runs?)"
    )]
    Overlap {
        /// One shard.
        a: String,
        /// Its indices.
        a_range: Range<u64>,
        /// The other.
        b: String,
        /// Its indices.
        b_range: Range<u64>,
    },
    /// Indices no shard covers.
    #[error(
        "no shard of {shards} covers indices {missing:?} of 0..{total}; run the missing --shard \
         K/N slice(s) and merge again"
    )]
    Gap {
        /// The shard files given (at most 8 named).
        shards: String,
        /// The first uncovered stretch.
        missing: Range<u64>,
        /// Number of indices of the experiment.
        total: u64,
    },
}

/// Reads the text of one shard file named `name`.
pub fn parse(name: &str, text: &str) -> Result<Loaded, MergeError> {
    let not = |why: String| MergeError::NotAShard {
        name: name.to_string(),
        why,
    };
    let mut value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| not(format!("invalid JSON: {e}")))?;
    let format = value.get("format").and_then(|f| f.as_str());
    if format != Some(FORMAT) {
        return Err(not(format!(
            "its `format` is {format:?}, expected {FORMAT:?}"
        )));
    }
    let version = value.get("format_version").and_then(|v| v.as_u64());
    if version != Some(u64::from(FORMAT_VERSION)) {
        return Err(not(format!(
            "its `format_version` is {version:?}; this sdmg reads version {FORMAT_VERSION}"
        )));
    }
    let records = value
        .as_object_mut()
        .and_then(|o| o.remove("records"))
        .ok_or_else(|| not("it has no `records`".into()))?;
    // Everything but the records, whose type depends on the experiment.
    let head: Head = serde_json::from_value(value).map_err(|e| not(e.to_string()))?;
    let place = head.shard;
    if place.k == 0 || place.k > place.n || place.start > place.end {
        return Err(not(format!("its slice {place:?} is not valid")));
    }
    let Some(count) = records.as_array().map(Vec::len) else {
        return Err(not("its `records` is not an array".into()));
    };
    if count as u64 != place.end - place.start {
        return Err(not(format!(
            "it has {count} records for the {} indices {}..{} of its slice",
            place.end - place.start,
            place.start,
            place.end
        )));
    }
    Ok(Loaded {
        name: name.to_string(),
        header: head.header,
        shard: place,
        records,
    })
}

/// Checks that every shard has the first one's header, and returns it.
pub fn same_experiment(shards: &[Loaded]) -> Result<&Header, MergeError> {
    let first = shards
        .first()
        .ok_or_else(|| MergeError::Nothing(String::new()))?;
    let a = &first.header;
    for other in &shards[1..] {
        let b = &other.header;
        let what = if a.experiment != b.experiment {
            format!(
                "it is a {} shard, not a {} shard",
                b.experiment.name(),
                a.experiment.name()
            )
        } else if a.sdmg != b.sdmg {
            format!("computed by sdmg {} rather than {}", b.sdmg, a.sdmg)
        } else if a.seed != b.seed {
            format!("seed {} rather than {}", b.seed, a.seed)
        } else if a.realizations != b.realizations {
            let unit = match a.experiment {
                Kind::Campaign | Kind::Security => "runs",
                _ => "realizations",
            };
            format!("{} {unit} rather than {}", b.realizations, a.realizations)
        } else if a.graphs != b.graphs {
            format!(
                "{} graphs rather than {}",
                b.graphs.unwrap_or(0),
                a.graphs.unwrap_or(0)
            )
        } else if a.campaign != b.campaign {
            let show = |c: Option<CampaignParams>| match c {
                Some(c) => format!(
                    "{} tertiary periods (--duration) {} trips",
                    c.periods,
                    if c.trips {
                        "with"
                    } else {
                        "without (--no-trips)"
                    }
                ),
                None => "no campaign parameters".to_string(),
            };
            format!("{} rather than {}", show(b.campaign), show(a.campaign))
        } else if a.scenario != b.scenario {
            "its scenario text differs".to_string()
        } else {
            continue;
        };
        return Err(MergeError::Mismatch {
            first: first.name.clone(),
            other: other.name.clone(),
            what,
        });
    }
    Ok(a)
}

/// The number of indices of the experiment of `header`: N, G·N for the topologies
/// experiment, or cells·N for the security matrix (saturating; the experiment bounds both).
pub fn total(header: &Header) -> u64 {
    match header.experiment {
        Kind::Security => header
            .realizations
            .saturating_mul(super::security::matrix::CELLS),
        Kind::Topologies => header
            .realizations
            .saturating_mul(header.graphs.unwrap_or(0)),
        Kind::Realizations | Kind::Campaign => header.realizations,
    }
}

/// The names of `shards` for a message: at most 8, then `…`.
fn names(shards: &[Loaded]) -> String {
    let mut shown: Vec<&str> = shards.iter().take(8).map(|s| s.name.as_str()).collect();
    if shards.len() > 8 {
        shown.push("…");
    }
    shown.join(", ")
}

/// Checks that the slices of `shards` are those of `0..total` they claim, and cover it
/// exactly once. [`parse`] checked that each shard holds one record per index of its slice,
/// so `total` is then no more than the records read: a header claiming 2^32 realizations is
/// refused here, before an experiment of that size is set up or its records allocated.
pub fn check_cover(shards: &mut [Loaded], total: u64) -> Result<(), MergeError> {
    for s in shards.iter() {
        let slice = Shard {
            k: s.shard.k,
            n: s.shard.n,
        };
        if slice.range(total) != (s.shard.start..s.shard.end) {
            return Err(MergeError::NotAShard {
                name: s.name.clone(),
                why: format!(
                    "its indices {}..{} are not slice {slice} of the experiment's 0..{total}",
                    s.shard.start, s.shard.end
                ),
            });
        }
    }
    shards.sort_by_key(|s| (s.shard.start, s.shard.end));
    let gap = |missing: Range<u64>| MergeError::Gap {
        shards: names(shards),
        missing,
        total,
    };
    let mut covered = 0;
    let mut prev: Option<(&str, Range<u64>)> = None;
    for s in shards.iter() {
        let range = s.shard.start..s.shard.end;
        if range.is_empty() {
            continue;
        }
        if range.start < covered {
            let (a, a_range) = prev.clone().expect("covered > 0 only after a shard");
            return Err(MergeError::Overlap {
                a: a.to_string(),
                a_range,
                b: s.name.clone(),
                b_range: range,
            });
        }
        if range.start > covered {
            return Err(gap(covered..range.start));
        }
        covered = range.end;
        prev = Some((&s.name, range));
    }
    // Every slice lies within 0..total (checked above).
    if covered != total {
        return Err(gap(covered..total));
    }
    Ok(())
}

/// The records of the whole index range of `experiment` from `shards` (of its header, see
/// [`same_experiment`]): the shards must cover `0..experiment.len()` exactly once
/// ([`check_cover`]), and every record must be for its index and pass
/// [`Experiment::check`]. Every error names the shard file.
pub fn merge<E: Experiment>(
    experiment: &E,
    mut shards: Vec<Loaded>,
) -> Result<Vec<E::Record>, MergeError> {
    let total = experiment.len();
    check_cover(&mut shards, total)?;
    // total <= the records read (check_cover), so this allocation is bounded by the input.
    let mut records = Vec::with_capacity(total as usize);
    for s in shards {
        let not = |why: String| MergeError::NotAShard {
            name: s.name.clone(),
            why,
        };
        let part: Vec<E::Record> =
            serde_json::from_value(s.records).map_err(|e| not(format!("bad records: {e}")))?;
        let expect = s.shard.end - s.shard.start;
        if part.len() as u64 != expect {
            return Err(not(format!(
                "it has {} records for the {expect} indices {}..{}",
                part.len(),
                s.shard.start,
                s.shard.end
            )));
        }
        for (k, record) in part.into_iter().enumerate() {
            let want = s.shard.start + k as u64;
            if E::index_of(&record) != want {
                return Err(not(format!(
                    "record {k} is for index {}, expected {want}",
                    E::index_of(&record)
                )));
            }
            experiment
                .check(&record)
                .map_err(|why| not(format!("record {k} (index {want}): {why}")))?;
            records.push(record);
        }
    }
    Ok(records)
}
