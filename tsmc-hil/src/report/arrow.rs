//! `trace.arrow`: the trace as an Apache Arrow IPC file (the Feather v2 format), for
//! users who load traces into pandas, polars or DuckDB without parsing text.
//!
//! The same columns, in the same order and with the same names, as `trace.csv`; each
//! value in its own precision, as a typed column rather than as text: the plant's and
//! the reference's columns (`t`, `q`, `qd`, `q_des`, `qd_des`, `e`) are `Float64`, the
//! controller's (`tau`, `s`, `ef`, `a`) `Float32` when the controller ran in `f32`
//! (those are `f32` values: stored exactly, at half the size) and `Float64` otherwise.
//! The schema's metadata carries `precision`, `joints` and `parameters`. Rows are in
//! record batches of [`BATCH_ROWS`], so a streamed trace (`--stream-trace`) never holds
//! more than one batch.
//!
//! ```text
//! import pyarrow.feather, polars
//! t = pyarrow.feather.read_table("out/trace.arrow")   # or pandas.read_feather
//! df = polars.read_ipc("out/trace.arrow")
//! ```

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use arrow_array::{ArrayRef, Float32Array, Float64Array, RecordBatch};
use arrow_ipc::writer::FileWriter;
use arrow_schema::{DataType, Field, Schema};

use super::io_err;
use crate::run::{Row, TraceSink};
use crate::scenario::Precision;
use crate::Error;

/// Rows in one record batch.
pub const BATCH_ROWS: usize = 65_536;

/// Writes `rows` as an Arrow IPC file (see the module documentation).
pub fn write_trace_arrow(path: &Path, rows: &[Row], precision: Precision) -> Result<(), Error> {
    let file = ArrowFile::create(path, precision)?;
    for row in rows {
        file.write(row)?;
    }
    file.finish()
}

/// The open file: the schema is fixed by the first row (its joint and parameter
/// counts); the columns of the batch being filled.
struct Open {
    writer: FileWriter<std::io::BufWriter<fs::File>>,
    schema: Arc<Schema>,
    /// Where the `Float32` columns start (`tau1`), or `usize::MAX` for an `f64` run.
    narrow_from: usize,
    columns: Vec<Vec<f64>>,
}

/// `trace.arrow` written row by row as a run makes them (a [`TraceSink`]), a record
/// batch every [`BATCH_ROWS`] rows, the footer at [`ArrowFile::finish`].
pub struct ArrowFile {
    path: PathBuf,
    precision: Precision,
    file: Mutex<Option<fs::File>>,
    open: Mutex<Option<Open>>,
}

impl ArrowFile {
    /// Creates (or truncates) `path`.
    pub fn create(path: &Path, precision: Precision) -> Result<ArrowFile, Error> {
        let f = fs::File::create(path).map_err(|e| io_err(path, e))?;
        Ok(ArrowFile {
            path: path.to_owned(),
            precision,
            file: Mutex::new(Some(f)),
            open: Mutex::new(None),
        })
    }

    fn start(&self, row: &Row) -> Result<Open, Error> {
        let (n, q) = (row.q().len(), row.a().len());
        let narrow_from = match self.precision {
            Precision::F32 => Row::controller_from(n),
            Precision::F64 => usize::MAX,
        };
        let fields: Vec<Field> = Row::header(n, q)
            .into_iter()
            .enumerate()
            .map(|(i, name)| {
                let ty = if i >= narrow_from {
                    DataType::Float32
                } else {
                    DataType::Float64
                };
                Field::new(name, ty, false)
            })
            .collect();
        let metadata = [
            ("precision", self.precision.name().to_owned()),
            ("joints", n.to_string()),
            ("parameters", q.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect();
        let schema = Arc::new(Schema::new_with_metadata(fields, metadata));
        let file = self
            .file
            .lock()
            .map_err(|_| io_err(&self.path, "writer poisoned"))?
            .take()
            .ok_or_else(|| io_err(&self.path, "already finished"))?;
        let writer = FileWriter::try_new(std::io::BufWriter::with_capacity(1 << 20, file), &schema)
            .map_err(|e| io_err(&self.path, e))?;
        let columns = vec![Vec::with_capacity(BATCH_ROWS); schema.fields().len()];
        Ok(Open {
            writer,
            schema,
            narrow_from,
            columns,
        })
    }

    fn write(&self, row: &Row) -> Result<(), Error> {
        let mut g = self
            .open
            .lock()
            .map_err(|_| io_err(&self.path, "writer poisoned"))?;
        if g.is_none() {
            *g = Some(self.start(row)?);
        }
        let Some(open) = g.as_mut() else {
            return Err(io_err(&self.path, "writer not started"));
        };
        if row.values().len() != open.columns.len() {
            return Err(io_err(
                &self.path,
                format!(
                    "a row of {} values in a trace of {} columns",
                    row.values().len(),
                    open.columns.len()
                ),
            ));
        }
        for (c, &x) in open.columns.iter_mut().zip(row.values()) {
            c.push(x);
        }
        if open.columns[0].len() >= BATCH_ROWS {
            flush(open).map_err(|e| io_err(&self.path, e))?;
        }
        Ok(())
    }

    /// Writes the last batch and the footer. A trace without rows gets an empty file
    /// (as `trace.csv` does: there is no schema without a row).
    pub fn finish(&self) -> Result<(), Error> {
        let mut g = self
            .open
            .lock()
            .map_err(|_| io_err(&self.path, "writer poisoned"))?;
        if let Some(mut open) = g.take() {
            flush(&mut open).map_err(|e| io_err(&self.path, e))?;
            open.writer.finish().map_err(|e| io_err(&self.path, e))?;
            use std::io::Write as _;
            open.writer
                .get_mut()
                .flush()
                .map_err(|e| io_err(&self.path, e))?;
        }
        Ok(())
    }
}

/// The filled columns as one record batch, each in its type (the `f32` columns narrowed
/// back: exact, they were `f32` values widened).
fn flush(open: &mut Open) -> Result<(), arrow_schema::ArrowError> {
    if open.columns.first().is_none_or(|c| c.is_empty()) {
        return Ok(());
    }
    let arrays: Vec<ArrayRef> = open
        .columns
        .iter_mut()
        .enumerate()
        .map(|(i, c)| {
            let values = std::mem::take(c);
            if i >= open.narrow_from {
                Arc::new(Float32Array::from_iter_values(
                    values.iter().map(|&x| x as f32),
                )) as ArrayRef
            } else {
                Arc::new(Float64Array::from(values)) as ArrayRef
            }
        })
        .collect();
    let batch = RecordBatch::try_new(open.schema.clone(), arrays)?;
    open.writer.write(&batch)?;
    for c in &mut open.columns {
        c.reserve(BATCH_ROWS);
    }
    Ok(())
}

impl TraceSink for ArrowFile {
    fn row(&self, row: &Row) -> Result<(), String> {
        self.write(row).map_err(|e| e.to_string())
    }
}

/// Two sinks fed the same rows (`--stream-trace --arrow`: `trace.csv` and
/// `trace.arrow` as the run goes).
pub struct Both<'a>(pub &'a dyn TraceSink, pub &'a dyn TraceSink);

impl TraceSink for Both<'_> {
    fn row(&self, row: &Row) -> Result<(), String> {
        self.0.row(row)?;
        self.1.row(row)
    }
}
