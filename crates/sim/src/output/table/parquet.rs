//! Parquet output of [`Table`]s (the `parquet` feature): Arrow arrays written by the
//! `parquet` crate, snappy-compressed, with key-value metadata.
//!
//! Column types map to Arrow as `f64` → `Float64`, `u64` → `UInt64`, `i64` → `Int64`,
//! `bool` → `Boolean`, string → `Utf8`; every field is nullable and a missing value is a
//! null. A file is one table: [`Writer`] takes it in chunks, in row groups of at most
//! [`ROW_GROUP_ROWS`] rows, so a long time series is written with flat memory.

use super::{Table, Type, Values};
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::HashMap;
use std::io::Write;
use std::sync::Arc;

pub use arrow_array;
pub use arrow_schema;
pub use parquet as parquet_crate;

/// The most rows of one row group.
pub const ROW_GROUP_ROWS: usize = 1 << 17;

/// The Arrow data type of a column type.
pub fn data_type(ty: Type) -> DataType {
    match ty {
        Type::F64 => DataType::Float64,
        Type::U64 => DataType::UInt64,
        Type::I64 => DataType::Int64,
        Type::Bool => DataType::Boolean,
        Type::Str => DataType::Utf8,
    }
}

/// The Arrow schema of `table`: one nullable field per column, in order.
pub fn schema(table: &Table) -> SchemaRef {
    Arc::new(Schema::new(
        table
            .columns()
            .iter()
            .map(|c| Field::new(&c.name, data_type(c.values.ty()), true))
            .collect::<Vec<_>>(),
    ))
}

/// `table` as one Arrow record batch (the values are copied once into Arrow buffers).
pub fn record_batch(table: &Table) -> RecordBatch {
    batch_of(table, schema(table))
}

/// `table` as a record batch of `schema` (its own, maybe with metadata).
fn batch_of(table: &Table, schema: SchemaRef) -> RecordBatch {
    let arrays: Vec<ArrayRef> = table
        .columns()
        .iter()
        .map(|c| -> ArrayRef {
            match &c.values {
                Values::F64(v) => Arc::new(v.iter().copied().collect::<Float64Array>()),
                Values::U64(v) => Arc::new(v.iter().copied().collect::<UInt64Array>()),
                Values::I64(v) => Arc::new(v.iter().copied().collect::<Int64Array>()),
                Values::Bool(v) => Arc::new(v.iter().copied().collect::<BooleanArray>()),
                Values::Str(v) => Arc::new(v.iter().map(Option::as_deref).collect::<StringArray>()),
            }
        })
        .collect();
    RecordBatch::try_new_with_options(
        schema,
        arrays,
        &arrow_array::RecordBatchOptions::new().with_row_count(Some(table.num_rows())),
    )
    .expect("a table's columns have equal lengths and their schema's types")
}

/// A Parquet file written chunk by chunk: every chunk a [`Table`] of the same columns.
pub struct Writer<W: Write + Send> {
    out: Option<W>,
    metadata: Vec<(String, String)>,
    inner: Option<ArrowWriter<W>>,
    schema: Option<SchemaRef>,
}

impl<W: Write + Send> Writer<W> {
    /// A writer to `out` whose file carries `metadata` as its key-value metadata (see
    /// [`super::provenance`]). Nothing is written before the first chunk.
    pub fn new(out: W, metadata: Vec<(String, String)>) -> Self {
        Writer {
            out: Some(out),
            metadata,
            inner: None,
            schema: None,
        }
    }

    /// Writes the rows of `chunk`; the first chunk fixes the columns, and every later one
    /// must have the same.
    pub fn write(&mut self, chunk: &Table) -> Result<(), ParquetError> {
        let own = schema(chunk);
        let schema = match &self.schema {
            None => {
                // The metadata goes both into the file's key-value metadata and onto the
                // Arrow schema (stored in the file as `ARROW:schema`), so that pyarrow shows
                // it as `ParquetFile(..).metadata.metadata` and as `read_table(..).schema.metadata`.
                let map: HashMap<String, String> = self.metadata.iter().cloned().collect();
                let schema = Arc::new(own.as_ref().clone().with_metadata(map));
                let kv = self
                    .metadata
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect();
                let props = WriterProperties::builder()
                    .set_compression(Compression::SNAPPY)
                    // A row group is held in memory until it is complete: bounded, a long
                    // time series is written with flat memory.
                    .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
                    .set_key_value_metadata(Some(kv))
                    .set_created_by(format!("sdmg {}", env!("CARGO_PKG_VERSION")))
                    .build();
                let out = self.out.take().expect("set until the first chunk");
                self.inner = Some(ArrowWriter::try_new(out, schema.clone(), Some(props))?);
                self.schema = Some(schema.clone());
                schema
            }
            Some(s) if s.fields() == own.fields() => s.clone(),
            Some(s) => {
                return Err(ParquetError::General(format!(
                    "a chunk of columns {:?} in a file of columns {:?}",
                    own.fields(),
                    s.fields()
                )));
            }
        };
        let batch = batch_of(chunk, schema);
        self.inner.as_mut().expect("created above").write(&batch)
    }

    /// Writes the file's footer and returns the output. A writer that got no chunk writes
    /// nothing (a file needs its columns).
    pub fn finish(self) -> Result<Option<W>, ParquetError> {
        match self.inner {
            Some(w) => w.into_inner().map(Some),
            None => Ok(None),
        }
    }
}

/// Writes `table` as a whole Parquet file to `out`, with `metadata` as its key-value
/// metadata.
pub fn write<W: Write + Send>(
    table: &Table,
    out: W,
    metadata: Vec<(String, String)>,
) -> Result<W, ParquetError> {
    let mut w = Writer::new(out, metadata);
    w.write(table)?;
    Ok(w.finish()?.expect("one chunk was written"))
}
