//! `sdmg simulate --format parquet`: the time series as Parquet, read back with the parquet
//! crate: the CSV's columns and values, and the provenance in the file's metadata.

mod common;
use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use common::*;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use sdmg_sim::table::parquet::arrow_schema::DataType;
use std::collections::HashMap;
use std::fs;
use std::path::Path;

/// The file's key-value metadata.
fn key_values(builder: &ParquetRecordBatchReaderBuilder<fs::File>) -> HashMap<String, String> {
    builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .into_iter()
        .flatten()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect()
}

/// The file's column names, in order.
fn column_names(builder: &ParquetRecordBatchReaderBuilder<fs::File>) -> Vec<String> {
    builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect()
}

/// The columns of a Parquet time series as text cells, the CSV's way (ryu for the numbers),
/// and the file's key-value metadata.
fn read_parquet(path: &Path) -> (Vec<String>, Vec<Vec<String>>, HashMap<String, String>) {
    let builder = ParquetRecordBatchReaderBuilder::try_new(fs::File::open(path).unwrap()).unwrap();
    let kv = key_values(&builder);
    let names = column_names(&builder);
    let mut columns = vec![Vec::new(); names.len()];
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        for (k, column) in columns.iter_mut().enumerate() {
            let array = batch.column(k);
            if names[k].starts_with("mode_") {
                column.extend(
                    array
                        .as_string::<i32>()
                        .iter()
                        .map(|s| s.unwrap().to_string()),
                );
            } else {
                column.extend(
                    array
                        .as_primitive::<Float64Type>()
                        .iter()
                        .map(|x| ryu::Buffer::new().format(x.unwrap()).to_string()),
                );
            }
        }
    }
    (names, columns, kv)
}

/// The CSV's header and columns.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut columns = vec![Vec::new(); names.len()];
    for line in lines {
        for (column, cell) in columns.iter_mut().zip(line.split(',')) {
            column.push(cell.to_string());
        }
    }
    (names, columns)
}

fn simulate_every_10ms(scenario: &Path, out: &Path, extra: &[&str]) -> Run {
    simulate(
        scenario,
        out,
        &[&["--record-every", "0.01"][..], extra].concat(),
    )
}

/// SHA-256 of a file by coreutils' `sha256sum`, independent of the code under test.
fn sha256sum(path: &Path) -> String {
    let out = std::process::Command::new("sha256sum")
        .arg(path)
        .output()
        .unwrap();
    String::from_utf8(out.stdout).unwrap()[..64].to_string()
}

#[test]
fn parquet_holds_the_csv_columns_and_the_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let example = sdmg(&["example"]).stdout;
    // 30 s: one tertiary period and a half, with a power-talk channel.
    let scenario = write(
        dir.path(),
        "case.toml",
        &example.replace("duration = 60.0", "duration = 30.0"),
    );
    let (csv_dir, pq_dir) = (dir.path().join("csv"), dir.path().join("pq"));
    assert_eq!(simulate_every_10ms(&scenario, &csv_dir, &[]).code, 0);
    let r = simulate_every_10ms(&scenario, &pq_dir, &["--format", "parquet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("timeseries.parquet"), "{}", r.stdout);
    assert!(!pq_dir.join("timeseries.csv").exists());
    assert!(!pq_dir.join(".timeseries.parquet.partial").exists());
    // The summary does not depend on the format.
    assert_eq!(
        fs::read(csv_dir.join("summary.json")).unwrap(),
        fs::read(pq_dir.join("summary.json")).unwrap()
    );

    let (csv_names, csv_columns) = read_csv(&csv_dir.join("timeseries.csv"));
    let (names, columns, kv) = read_parquet(&pq_dir.join("timeseries.parquet"));
    assert_eq!(names, csv_names);
    assert_eq!(names.len(), 1 + 1 + 9 + 9);
    assert_eq!(columns[0].len(), 3001);
    // Every value, as the CSV writes it: the same f64s and mode names.
    assert_eq!(columns, csv_columns);

    let seed = example
        .lines()
        .find_map(|l| l.strip_prefix("seed = "))
        .and_then(|s| s.split_whitespace().next())
        .unwrap()
        .to_string();
    assert_eq!(kv.get("sdmg.seed"), Some(&seed));
    assert_eq!(
        kv.get("sdmg.version").map(String::as_str),
        Some(env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(kv.get("sdmg.scenario_sha256"), Some(&sha256sum(&scenario)));
    assert_eq!(
        kv.get("sdmg.record_every").map(String::as_str),
        Some("0.01")
    );
}

/// A run that blows up leaves a complete, readable Parquet file of the rows up to then, as
/// partial, beside an earlier run's outputs.
#[test]
fn a_failed_run_leaves_a_readable_partial_parquet() {
    let (_dir, out, r) = blow_up_over(
        &[("timeseries.parquet", "earlier")],
        &["--record-every", "0.01", "--format", "parquet"],
    );
    assert!(
        r.stderr.contains("timeseries.partial.parquet"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("timeseries.parquet and"), "{}", r.stderr);
    assert_eq!(
        fs::read_to_string(out.join("timeseries.parquet")).unwrap(),
        "earlier"
    );
    let (names, columns, kv) = read_parquet(&out.join("timeseries.partial.parquet"));
    assert_eq!(names, ["time", "v_bus", "i_1", "mode_1"]);
    assert!(!columns[0].is_empty());
    assert!(kv.contains_key("sdmg.scenario_sha256"));
}

#[test]
fn an_unknown_format_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "case.toml", &sdmg(&["example"]).stdout);
    let r = simulate_every_10ms(&scenario, &dir.path().join("o"), &["--format", "xlsx"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("xlsx"), "{}", r.stderr);
}

/// An experiment's tables as Parquet: the same columns and values as its CSVs (read back
/// through the same cells), with the experiment's seed and scenario hash in the metadata.
#[test]
fn experiment_tables_as_parquet_match_the_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let (csv_dir, pq_dir) = (dir.path().join("csv"), dir.path().join("pq"));
    for (out, format) in [(&csv_dir, "csv"), (&pq_dir, "parquet")] {
        let r = experiment(
            "realizations",
            out.to_str().unwrap(),
            &["--realizations", "20", "--seed", "5", "--format", format],
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    assert_eq!(
        fs::read(csv_dir.join("result.json")).unwrap(),
        fs::read(pq_dir.join("result.json")).unwrap()
    );
    for name in ["histogram", "cdf", "samples"] {
        assert!(!pq_dir.join(format!("{name}.csv")).exists());
        let builder = ParquetRecordBatchReaderBuilder::try_new(
            fs::File::open(pq_dir.join(format!("{name}.parquet"))).unwrap(),
        )
        .unwrap();
        let kv = key_values(&builder);
        assert_eq!(kv.get("sdmg.seed").map(String::as_str), Some("5"));
        // The embedded case study's text.
        assert_eq!(
            kv.get("sdmg.scenario_sha256"),
            Some(&sdmg_sim::table::sha256_hex(
                sdmg_sim::scenario::CASE_STUDY.as_bytes()
            ))
        );
        // Every cell as CSV text: numbers by ryu, integers and strings as they are.
        let mut cells: Vec<Vec<String>> = Vec::new();
        let names = column_names(&builder);
        for batch in builder.build().unwrap() {
            let batch = batch.unwrap();
            for r in 0..batch.num_rows() {
                let row = (0..batch.num_columns())
                    .map(|k| {
                        let a = batch.column(k);
                        match a.data_type() {
                            DataType::Float64 => ryu::Buffer::new()
                                .format(a.as_primitive::<Float64Type>().value(r))
                                .to_string(),
                            DataType::UInt64 => a
                                .as_primitive::<arrow_array::types::UInt64Type>()
                                .value(r)
                                .to_string(),
                            DataType::Utf8 => {
                                let s = a.as_string::<i32>().value(r);
                                if s.contains(',') {
                                    format!("\"{s}\"")
                                } else {
                                    s.to_string()
                                }
                            }
                            other => panic!("unexpected column type {other}"),
                        }
                    })
                    .collect();
                cells.push(row);
            }
        }
        let text: String = std::iter::once(names.join(","))
            .chain(cells.iter().map(|r| r.join(",")))
            .map(|l| l + "\n")
            .collect();
        assert_eq!(
            text,
            fs::read_to_string(csv_dir.join(format!("{name}.csv"))).unwrap(),
            "{name}"
        );
    }
}
