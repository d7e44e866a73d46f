//! Statistics of samples of `J^cq` (and of `J^sc`): quartiles, Tukey boxplots, empirical CDFs
//! on a log grid.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A count and its fraction of a total (the campaign's periods or runs, the security
/// matrix's runs or periods).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Share {
    /// What was counted in.
    pub of: u64,
    /// What has the property.
    pub count: u64,
    /// `count / of` (`null` when `of` is 0).
    pub fraction: Option<f64>,
}

impl Share {
    pub fn new(count: u64, of: u64) -> Share {
        Share {
            of,
            count,
            fraction: (of > 0).then(|| count as f64 / of as f64),
        }
    }
}

/// The `p`-quantile of an ascending, non-empty sample: linear interpolation between order
/// statistics, `h = (n − 1)·p`, `Q(p) = x_⌊h⌋ + (h − ⌊h⌋)·(x_⌊h⌋+1 − x_⌊h⌋)` (Hyndman and
/// Fan's type 7, the default of R and NumPy).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    match sorted.get(lo + 1) {
        Some(&next) => sorted[lo] + (h - lo as f64) * (next - sorted[lo]),
        None => sorted[lo],
    }
}

/// The statistics of a sample drawn as a boxplot, and its extremes and mean.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxStats {
    /// Smallest value.
    pub min: f64,
    /// Q1, the 0.25-quantile ([`quantile`]).
    pub q1: f64,
    /// The 0.5-quantile.
    pub median: f64,
    /// Q3, the 0.75-quantile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean (summed in sample order).
    pub mean: f64,
    /// Lower whisker: the smallest value `>= Q1 − 1.5·(Q3 − Q1)` (Tukey).
    pub whisker_low: f64,
    /// Upper whisker: the largest value `<= Q3 + 1.5·(Q3 − Q1)`.
    pub whisker_high: f64,
    /// How many values lie outside the whiskers.
    pub outliers: u64,
}

/// The boxplot of a non-empty `sample` and its outliers, ascending.
pub fn box_stats(sample: &[f64]) -> (BoxStats, Vec<f64>) {
    let sorted = sorted(sample);
    let q1 = quantile(&sorted, 0.25);
    let q3 = quantile(&sorted, 0.75);
    let iqr = q3 - q1;
    let (lo_fence, hi_fence) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside = |v: f64| v >= lo_fence && v <= hi_fence;
    // Q1 and Q3 interpolate between data, so at least one datum lies within each fence.
    let whisker_low = sorted.iter().copied().find(|&v| inside(v)).unwrap_or(q1);
    let whisker_high = sorted
        .iter()
        .rev()
        .copied()
        .find(|&v| inside(v))
        .unwrap_or(q3);
    let outliers: Vec<f64> = sorted.iter().copied().filter(|&v| !inside(v)).collect();
    let stats = BoxStats {
        min: sorted[0],
        q1,
        median: quantile(&sorted, 0.5),
        q3,
        max: sorted[sorted.len() - 1],
        mean: sample.iter().sum::<f64>() / sample.len() as f64,
        whisker_low,
        whisker_high,
        outliers: outliers.len() as u64,
    };
    (stats, outliers)
}

/// `sample` in ascending order (`J^cq` is never NaN; `total_cmp` keeps it total anyway).
pub fn sorted(sample: &[f64]) -> Vec<f64> {
    let mut s = sample.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

/// The empirical probability `P(J < x)` (strictly below) from an ascending sample.
pub fn fraction_below(sorted: &[f64], x: f64) -> f64 {
    sorted.partition_point(|&v| v < x) as f64 / sorted.len() as f64
}

/// Points per decade of [`log_grid`].
pub const GRID_PER_DECADE: i32 = 50;
/// The grid never starts below `10^GRID_LOWEST_DECADE`: smaller `J^cq` count as below every
/// grid point.
pub const GRID_LOWEST_DECADE: i32 = -12;
/// The grid always starts at or below `10^GRID_HIGHEST_START`.
pub const GRID_HIGHEST_START: i32 = -3;

/// The `x` grid of the CDF plot: `x_k = 10^(k/50)` from `10^d` to `10^0 = 1`, where `d` is the
/// decade of the smallest positive value of all `samples` (`⌊log10 min⌋`), clamped to
/// `[−12, −3]` (−12 when no value is positive).
pub fn log_grid(samples: &[&[f64]]) -> Vec<f64> {
    log_grid_to(samples, 0)
}

/// [`log_grid`] up to `10^top` rather than 1 (`top >= 0`).
pub fn log_grid_to(samples: &[&[f64]], top: i32) -> Vec<f64> {
    let smallest = samples
        .iter()
        .flat_map(|s| s.iter().copied())
        .filter(|&v| v > 0.0)
        .min_by(f64::total_cmp);
    let decade = smallest.map_or(GRID_LOWEST_DECADE, |v| libm::floor(libm::log10(v)) as i32);
    let decade = decade.clamp(GRID_LOWEST_DECADE, GRID_HIGHEST_START);
    (decade * GRID_PER_DECADE..=top * GRID_PER_DECADE)
        .map(|k| libm::pow(10.0, f64::from(k) / f64::from(GRID_PER_DECADE)))
        .collect()
}

/// The empirical `P(J < x)` of both policies on a grid `x`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cdf {
    /// The grid `x`.
    pub x: Vec<f64>,
    /// DVSSS, one value per `x`.
    pub dynamic: Vec<f64>,
    /// The static set, one value per `x`.
    pub static_policy: Vec<f64>,
}

impl Cdf {
    /// The CDFs of the ascending samples `dynamic` and `fixed` (each non-empty) on `x`.
    pub fn on(x: Vec<f64>, dynamic: &[f64], fixed: &[f64]) -> Cdf {
        Cdf {
            dynamic: x.iter().map(|&x| fraction_below(dynamic, x)).collect(),
            static_policy: x.iter().map(|&x| fraction_below(fixed, x)).collect(),
            x,
        }
    }
}

/// How often one VSC set was selected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SetCount {
    /// The DER ids of `V`, ascending.
    pub set: Vec<u32>,
    /// Number of draws that selected it.
    pub count: u64,
}

/// The distinct sets of `sets` with their counts, most frequent first; equal counts in
/// lexicographic order of the id lists (so the first is the mode, ties broken towards the
/// lexicographically smallest set).
pub fn set_histogram<'a>(sets: impl IntoIterator<Item = &'a [u32]>) -> Vec<SetCount> {
    let mut counts: std::collections::BTreeMap<&[u32], u64> = Default::default();
    for set in sets {
        *counts.entry(set).or_default() += 1;
    }
    let mut out: Vec<SetCount> = counts
        .into_iter()
        .map(|(set, count)| SetCount {
            set: set.to_vec(),
            count,
        })
        .collect();
    // Stable: the BTreeMap order (lexicographic) stays among equal counts.
    out.sort_by_key(|c| std::cmp::Reverse(c.count));
    out
}

/// The key of a set in the JSON outputs: its ids joined by commas, `"1,2,4,5"`.
pub fn set_key(set: &[u32]) -> String {
    let ids: Vec<String> = set.iter().map(u32::to_string).collect();
    ids.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_7_quantiles() {
        let s = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&s, 0.0), 1.0);
        assert_eq!(quantile(&s, 0.25), 1.75);
        assert_eq!(quantile(&s, 0.5), 2.5);
        assert_eq!(quantile(&s, 0.75), 3.25);
        assert_eq!(quantile(&s, 1.0), 4.0);
        assert_eq!(quantile(&[7.0], 0.3), 7.0);
    }

    #[test]
    fn tukey_whiskers_and_outliers() {
        // Sorted 1, 2, 3, 4, 5, 100: Q1 = 2.25, Q3 = 4.75, fences at -1.5 and 8.5.
        let sample = [5.0, 1.0, 100.0, 3.0, 2.0, 4.0];
        let (b, out) = box_stats(&sample);
        assert_eq!((b.q1, b.median, b.q3), (2.25, 3.5, 4.75));
        assert_eq!((b.whisker_low, b.whisker_high), (1.0, 5.0));
        assert_eq!(out, vec![100.0]);
        assert_eq!(b.outliers, 1);
        assert_eq!((b.min, b.max), (1.0, 100.0));
        assert_eq!(b.mean, 115.0 / 6.0);
    }

    #[test]
    fn strict_cdf_and_grid() {
        let s = [0.001, 0.01, 0.01, 0.5];
        assert_eq!(fraction_below(&s, 0.01), 0.25);
        assert_eq!(fraction_below(&s, 0.0100001), 0.75);
        let g = log_grid(&[&s]);
        assert_eq!(g.len(), 3 * 50 + 1);
        assert_eq!((g[0], g[50], g[150]), (0.001, 0.01, 1.0));
        assert_eq!(log_grid(&[&[0.0]]).len(), 12 * 50 + 1);
        assert_eq!(log_grid(&[&[1e-300]])[0], 1e-12);
        let g = log_grid_to(&[&s], 2);
        assert_eq!(g.len(), 5 * 50 + 1);
        assert_eq!((g[150], g[250]), (1.0, 100.0));
        let c = Cdf::on(vec![0.01, 1.0], &s, &[0.5]);
        assert_eq!(
            (c.dynamic, c.static_policy),
            (vec![0.25, 1.0], vec![0.0, 1.0])
        );
    }

    #[test]
    fn sets_by_frequency_then_lexicographic() {
        let sets: [&[u32]; 6] = [&[2, 3], &[1, 10], &[2, 3], &[1, 2], &[1, 10], &[5]];
        let h = set_histogram(sets);
        let got: Vec<(String, u64)> = h.iter().map(|c| (set_key(&c.set), c.count)).collect();
        let want = [("1,10", 2), ("2,3", 2), ("1,2", 1), ("5", 1)];
        let want: Vec<(String, u64)> = want.iter().map(|&(k, c)| (k.to_string(), c)).collect();
        assert_eq!(got, want);
    }
}
