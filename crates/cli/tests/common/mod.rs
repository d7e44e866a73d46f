//! Running the `sdmg` binary from integration tests.
#![allow(dead_code)]

pub mod layouts;
pub mod plots;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl From<Output> for Run {
    fn from(o: Output) -> Self {
        Run {
            code: o.status.code().expect("sdmg was killed by a signal"),
            stdout: String::from_utf8(o.stdout).expect("stdout is UTF-8"),
            stderr: String::from_utf8(o.stderr).expect("stderr is UTF-8"),
        }
    }
}

pub fn sdmg(args: &[&str]) -> Run {
    sdmg_with_env(args, &[])
}

/// `sdmg ARGS` with the environment variables `env` set.
pub fn sdmg_with_env(args: &[&str], env: &[(&str, &str)]) -> Run {
    Command::new(env!("CARGO_BIN_EXE_sdmg"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("sdmg runs")
        .into()
}

pub fn json(run: &Run) -> serde_json::Value {
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    serde_json::from_str(&run.stdout).expect("stdout is one JSON value")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write scenario");
    path
}

/// A temporary directory holding the scenario `text` as `name`, and the file's path.
pub fn scenario_in_temp_dir(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = write(dir.path(), name, text);
    (dir, path)
}

/// `sdmg simulate SCENARIO --out OUT` and `more` flags.
pub fn simulate(scenario: &Path, out: &Path, more: &[&str]) -> Run {
    let (scenario, out) = (scenario.display().to_string(), out.display().to_string());
    sdmg(&[&["simulate", &scenario, "--out", &out][..], more].concat())
}

/// The JSON file at `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The names of the entries of directory `dir`, sorted.
pub fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

/// `sdmg report DIR`, which must succeed; the `DIR/report.html` it writes.
pub fn report(dir: &Path) -> String {
    let r = sdmg(&["report", &dir.display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    String::from_utf8(read(dir, "report.html")).expect("report.html is UTF-8")
}

/// Asserts a clean input error: exit 2, one message, no panic, every `needle` present.
pub fn assert_input_error(run: &Run, needles: &[&str]) {
    assert_eq!(run.code, 2, "expected exit 2; stderr: {}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "panic: {}", run.stderr);
    assert!(!run.stderr.contains("RUST_BACKTRACE"), "{}", run.stderr);
    for n in needles {
        assert!(run.stderr.contains(n), "stderr lacks {n:?}: {}", run.stderr);
    }
}

/// Asserts that `text` has every one of `needles`.
pub fn assert_contains_all(text: &str, needles: &[&str]) {
    for needle in needles {
        assert!(text.contains(needle), "{needle:?} missing from\n{text}");
    }
}

/// Runs [`BLOW_UP`] with `more` flags into `DIR/out`, which already holds the `earlier`
/// `(name, text)` files of a good run; asserts exit 1. Returns `DIR`, `DIR/out` and the run.
pub fn blow_up_over(earlier: &[(&str, &str)], more: &[&str]) -> (tempfile::TempDir, PathBuf, Run) {
    let (dir, scenario) = scenario_in_temp_dir("blow.toml", BLOW_UP);
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).expect("create the output directory");
    for (name, text) in earlier {
        write(&out, name, text);
    }
    let r = simulate(&scenario, &out, more);
    assert_eq!(r.code, 1, "{}", r.stderr);
    (dir, out, r)
}

/// Runs `run(variant, dir/variant)` for both `variants`, each of which must succeed, and
/// asserts that the two wrote the same bytes to every one of `files`; returns the first
/// run's bytes of them.
pub fn assert_both_write_the_same(
    dir: &Path,
    variants: [&str; 2],
    run: &dyn Fn(&str, &Path) -> Run,
    files: &[&str],
) -> Vec<Vec<u8>> {
    let [first, second] = variants.map(|v| {
        let out = dir.join(v);
        let r = run(v, &out);
        assert_eq!(r.code, 0, "{v}: {}", r.stderr);
        files.iter().map(|f| read(&out, f)).collect::<Vec<_>>()
    });
    for (k, f) in files.iter().enumerate() {
        assert!(
            first[k] == second[k],
            "{f}: {} vs {}",
            variants[0],
            variants[1]
        );
    }
    first
}

/// The bytes of `dir/name`, panicking with the path.
pub fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}/{name}: {e}", dir.display()))
}

/// The CSV file `dir/name`.
pub fn table(dir: &Path, name: &str) -> Table {
    Table::parse(&String::from_utf8(read(dir, name)).unwrap())
}

/// `sdmg experiment EXPERIMENT --out OUT` and `more` flags.
pub fn experiment(experiment: &str, out: &str, more: &[&str]) -> Run {
    sdmg(&[&["experiment", experiment, "--out", out][..], more].concat())
}

/// `sdmg experiment merge INPUTS... --out OUT`.
pub fn merge(inputs: &[&str], out: &str) -> Run {
    sdmg(&[&["experiment", "merge"][..], inputs, &["--out", out]].concat())
}

/// Copies `shard-1-of-2.json` of the shard directory `from` into `into` (made if missing),
/// merges `into` to `out` and asserts a clean input error naming every one of `needles`.
pub fn assert_merge_refused_with_shard_1_of_2(
    from: &Path,
    into: &Path,
    out: &Path,
    needles: &[&str],
) {
    let name = "shard-1-of-2.json";
    std::fs::create_dir_all(into).expect("create the shard directory");
    std::fs::copy(from.join(name), into.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let m = merge(&[&into.display().to_string()], &out.display().to_string());
    assert_input_error(&m, needles);
}

/// Runs EXPERIMENT on [`SHORT_CAMPAIGN`] with `runs` on 1 and on 2 threads (stdout has
/// `heading`) and as the slices `shards` (each writing only its shard file), merged; asserts
/// that the data files `data(dir)` are the same bytes in all three. Returns the directory of
/// the merge.
pub fn assert_shards_merge_whatever_the_threads(
    dir: &Path,
    (experiment, runs): (&str, &str),
    heading: &str,
    shards: &[&str],
    data: &dyn Fn(&Path) -> Vec<String>,
) -> PathBuf {
    let (one, two) = (dir.join("one"), dir.join("two"));
    for (out, threads) in [(&one, "1"), (&two, "2")] {
        let r = experiment_on_short(experiment, out, runs, &["--threads", threads]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(r.stdout.contains(heading), "{}", r.stdout);
    }
    for f in data(&one) {
        assert_eq!(read(&one, &f), read(&two, &f), "{f}: 1 vs 2 threads");
    }
    let slices = dir.join("shards");
    for k in shards {
        let r = experiment_on_short(experiment, &slices, runs, &["--shard", k]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    assert!(
        !slices.join("result.json").exists(),
        "a shard writes only its shard file"
    );
    let merged = dir.join("merged");
    let m = merge(
        &[&slices.display().to_string()],
        &merged.display().to_string(),
    );
    assert_eq!(m.code, 0, "{}", m.stderr);
    for f in data(&one) {
        assert_eq!(
            read(&merged, &f),
            read(&one, &f),
            "{f}: merged vs single run"
        );
    }
    merged
}

/// `sdmg experiment EXPERIMENT --scenario SHORT_CAMPAIGN --runs N --out DIR` and `more` flags.
pub fn experiment_on_short(experiment: &str, dir: &Path, runs: &str, more: &[&str]) -> Run {
    let out = dir.display().to_string();
    let args = [
        &[
            "experiment",
            experiment,
            "--scenario",
            SHORT_CAMPAIGN,
            "--runs",
            runs,
            "--out",
            &out,
        ][..],
        more,
    ]
    .concat();
    sdmg(&args)
}

/// One DER of 1e300 W under a primary gain of 1e6, the static set: the run blows up within
/// its one second.
pub const BLOW_UP: &str = "[[der]]\nid = 1\nposition = [0, 0]\ncapacity = 1e300\n\n\
     [[load]]\npower = 10000\n\n[control]\nkp_primary = 1e6\n\n[run]\nduration = 1.0\n\n\
     [selection]\npolicy = \"static\"\nstatic = [1]\n";

/// The short case study of the campaign tests (two 10 s tertiary periods), shared with the
/// sim crate's tests.
pub const SHORT_CAMPAIGN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim/tests/fixtures/short-campaign.toml"
);

/// A CSV table as written by sdmg: its header and rows, fields in double quotes unquoted.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn parse(text: &str) -> Table {
        let mut lines = text.lines().map(split_csv_line);
        let header = lines.next().expect("a header line");
        let rows: Vec<Vec<String>> = lines.collect();
        for r in &rows {
            assert_eq!(r.len(), header.len(), "row {r:?} under {header:?}");
        }
        Table { header, rows }
    }

    /// The cells of column `name`.
    pub fn column(&self, name: &str) -> Vec<&str> {
        let k = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[k].as_str()).collect()
    }

    /// Column `name` as numbers (empty cells as `None`).
    pub fn numbers(&self, name: &str) -> Vec<Option<f64>> {
        self.column(name)
            .iter()
            .map(|c| (!c.is_empty()).then(|| c.parse().expect("a number")))
            .collect()
    }
}

fn split_csv_line(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                cells.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(String::new()),
            (c, _) => cells.last_mut().unwrap().push(c),
        }
    }
    cells
}
