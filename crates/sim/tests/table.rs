//! Tests of the typed tables: CSV text of every type, columns and rows that must agree, the
//! provenance metadata, and a Parquet file that reads back as the same table.

use sdmg_sim::table::{Cell, Column, Table, TableError, Type, Values, provenance};

fn sample() -> Table {
    let mut t = Table::new([
        ("x", Type::F64),
        ("n", Type::U64),
        ("d", Type::I64),
        ("ok", Type::Bool),
        ("set", Type::Str),
    ]);
    t.row(vec![
        0.5.into(),
        3u64.into(),
        (-2i64).into(),
        true.into(),
        "{1, 2}".into(),
    ]);
    t.row(vec![
        1e-12.into(),
        None::<u64>.into(),
        None::<i64>.into(),
        Some(false).into(),
        "a\"b".into(),
    ]);
    t.row(vec![
        None::<f64>.into(),
        7u32.into(),
        0i64.into(),
        None::<bool>.into(),
        None::<String>.into(),
    ]);
    t
}

#[test]
fn csv_text_of_every_type() {
    assert_eq!(
        sample().to_csv(),
        "x,n,d,ok,set\n0.5,3,-2,true,\"{1, 2}\"\n1e-12,,,false,\"a\"\"b\"\n,7,0,,\n"
    );
    let mut t = Table::new([("v", Type::F64)]);
    for x in [1.0, f64::NAN, f64::INFINITY, -0.0] {
        t.row(vec![x.into()]);
    }
    assert_eq!(t.to_csv(), "v\n1.0\nNaN\ninf\n-0.0\n");
    // A header cell is quoted like any other.
    assert_eq!(Table::new([("a,b", Type::Str)]).to_csv(), "\"a,b\"\n");
    // Either line break is quoted; other text is not.
    let mut t = Table::new([("s", Type::Str)]);
    for s in ["a\nb", "a\rb", "a;b c"] {
        t.row(vec![s.into()]);
    }
    assert_eq!(t.to_csv(), "s\n\"a\nb\"\n\"a\rb\"\na;b c\n");
}

#[test]
fn columns_must_agree() {
    let long = Column::new("a", Values::F64(vec![Some(1.0), None]));
    let short = Column::new("b", Values::U64(vec![Some(1)]));
    assert_eq!(
        Table::from_columns(vec![long.clone(), short]),
        Err(TableError::Length {
            name: "b".into(),
            len: 1,
            expected: 2
        })
    );
    assert_eq!(
        Table::from_columns(vec![long.clone(), long.clone()]),
        Err(TableError::Duplicate("a".into()))
    );
    let t = Table::from_columns(vec![long]).unwrap();
    assert_eq!(t.num_rows(), 2);
    assert_eq!(t.column("a").unwrap().values.get(1), Cell::F64(None));
    assert!(t.column("b").is_none());
}

#[test]
fn append_needs_the_same_columns() {
    let mut a = sample();
    a.append(sample()).unwrap();
    assert_eq!(a.num_rows(), 6);
    assert_eq!(a.columns()[4].values.get(3), Cell::from("{1, 2}"));
    let other = Table::new([("x", Type::U64)]);
    assert!(matches!(a.append(other), Err(TableError::Schema(_))));
    a.clear();
    assert_eq!(a.num_rows(), 0);
    assert_eq!(a.schema(), sample().schema());
}

#[test]
#[should_panic(expected = "a Str cell for column \"n\" of type U64")]
fn a_cell_of_another_type_is_a_bug() {
    let mut t = Table::new([("n", Type::U64)]);
    t.row(vec!["3".into()]);
}

#[test]
#[should_panic(expected = "a row of 2 cells for the 1 columns")]
fn a_row_of_another_length_is_a_bug() {
    let mut t = Table::new([("n", Type::U64)]);
    t.row(vec![1u64.into(), 2u64.into()]);
}

#[test]
fn provenance_names_seed_version_and_hash() {
    let kv = provenance(42, b"abc", Some(1e-3));
    let get = |k: &str| kv.iter().find(|(key, _)| key == k).map(|(_, v)| v.as_str());
    assert_eq!(get("sdmg.seed"), Some("42"));
    assert_eq!(get("sdmg.version"), Some(env!("CARGO_PKG_VERSION")));
    // The SHA-256 of "abc" (FIPS 180-2, appendix B.1).
    assert_eq!(
        get("sdmg.scenario_sha256"),
        Some("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad")
    );
    assert_eq!(get("sdmg.record_every"), Some("0.001"));
    assert!(
        provenance(1, b"", None)
            .iter()
            .all(|(k, _)| k != "sdmg.record_every")
    );
}

#[cfg(feature = "parquet")]
mod parquet_files {
    use super::*;
    use ::parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type, UInt64Type};

    /// A Parquet file written in two chunks reads back as the same columns, values, nulls
    /// and metadata.
    #[test]
    fn round_trip() {
        let mut w = sdmg_sim::table::parquet::Writer::new(Vec::new(), provenance(9, b"x", None));
        w.write(&sample()).unwrap();
        w.write(&sample()).unwrap();
        // A chunk of other columns is refused.
        assert!(w.write(&Table::new([("x", Type::U64)])).is_err());
        let bytes = bytes::Bytes::from(w.finish().unwrap().unwrap());
        let builder = ParquetRecordBatchReaderBuilder::try_new(bytes).unwrap();
        let kv = builder
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .unwrap()
            .clone();
        assert!(
            kv.iter()
                .any(|k| k.key == "sdmg.seed" && k.value.as_deref() == Some("9"))
        );
        // Also on the Arrow schema, where pyarrow's `read_table(..).schema.metadata` looks.
        assert_eq!(
            builder
                .schema()
                .metadata()
                .get("sdmg.seed")
                .map(String::as_str),
            Some("9")
        );
        let batches: Vec<_> = builder.build().unwrap().map(Result::unwrap).collect();
        let names: Vec<String> = batches[0]
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names, ["x", "n", "d", "ok", "set"]);
        let mut x: Vec<Option<f64>> = Vec::new();
        let mut n: Vec<Option<u64>> = Vec::new();
        let mut d: Vec<Option<i64>> = Vec::new();
        let mut ok: Vec<Option<bool>> = Vec::new();
        let mut set: Vec<Option<String>> = Vec::new();
        for b in &batches {
            x.extend(b.column(0).as_primitive::<Float64Type>().iter());
            n.extend(b.column(1).as_primitive::<UInt64Type>().iter());
            d.extend(b.column(2).as_primitive::<Int64Type>().iter());
            ok.extend(b.column(3).as_boolean().iter());
            set.extend(
                b.column(4)
                    .as_string::<i32>()
                    .iter()
                    .map(|s| s.map(str::to_owned)),
            );
        }
        assert_eq!(x.len(), 6);
        assert_eq!(x[..3], [Some(0.5), Some(1e-12), None]);
        assert_eq!(n[3..], [Some(3), None, Some(7)]);
        assert_eq!(d[..3], [Some(-2), None, Some(0)]);
        assert_eq!(ok[..3], [Some(true), Some(false), None]);
        assert_eq!(
            set[..3],
            [Some("{1, 2}".to_string()), Some("a\"b".to_string()), None]
        );
    }
}
