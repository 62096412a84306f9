//! `run.arrow`: the `run.csv` columns as an Arrow IPC file (Feather v2; `pandas.read_feather`,
//! `polars.read_ipc`, `pyarrow.ipc.open_file`), every column Float64 (flags 0/1), written in
//! record batches of [`BATCH_ROWS`] rows so memory stays bounded however long the run.

use crate::Error;
use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_ipc::writer::FileWriter;
use arrow_schema::{DataType, Field, Schema};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per record batch.
pub const BATCH_ROWS: usize = 8192;

/// An Arrow IPC file being written, column by column.
pub struct ArrowWriter {
    writer: Option<FileWriter<BufWriter<std::fs::File>>>,
    schema: Arc<Schema>,
    path: PathBuf,
    columns: Vec<Vec<f64>>,
    rows: u64,
}

impl ArrowWriter {
    /// Create (truncate) `path` for these column names.
    pub fn create(path: &Path, names: &[String]) -> Result<Self, Error> {
        let schema = Arc::new(Schema::new(
            names
                .iter()
                .map(|n| Field::new(n, DataType::Float64, false))
                .collect::<Vec<_>>(),
        ));
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let writer =
            FileWriter::try_new(BufWriter::new(file), &schema).map_err(|e| arrow_error(path, e))?;
        Ok(Self {
            writer: Some(writer),
            schema,
            path: path.to_path_buf(),
            columns: vec![Vec::with_capacity(BATCH_ROWS); names.len()],
            rows: 0,
        })
    }

    /// Append one row (`values` in column order).
    pub fn row(&mut self, values: &[f64]) -> Result<(), Error> {
        if values.len() != self.columns.len() {
            return Err(Error::Invalid(format!(
                "{}: a row of {} values for {} columns",
                self.path.display(),
                values.len(),
                self.columns.len()
            )));
        }
        for (c, v) in self.columns.iter_mut().zip(values) {
            c.push(*v);
        }
        self.rows += 1;
        if self.columns[0].len() >= BATCH_ROWS {
            self.write_batch()?;
        }
        Ok(())
    }

    fn write_batch(&mut self) -> Result<(), Error> {
        if self.columns.first().is_none_or(|c| c.is_empty()) {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .map(|c| Arc::new(Float64Array::from(std::mem::take(c))) as ArrayRef)
            .collect();
        let batch = RecordBatch::try_new(self.schema.clone(), arrays)
            .map_err(|e| arrow_error(&self.path, e))?;
        for c in &mut self.columns {
            c.reserve(BATCH_ROWS);
        }
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| Error::Invalid(format!("{}: already finished", self.path.display())))?;
        w.write(&batch).map_err(|e| arrow_error(&self.path, e))
    }

    /// Write the last batch and the file's footer (the file is readable from then on).
    pub fn finish(&mut self) -> Result<u64, Error> {
        self.write_batch()?;
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(|e| arrow_error(&self.path, e))?;
            let mut inner = w.into_inner().map_err(|e| arrow_error(&self.path, e))?;
            use std::io::Write;
            inner.flush().map_err(|e| Error::io(&self.path, e))?;
        }
        Ok(self.rows)
    }
}

fn arrow_error(path: &Path, e: arrow_schema::ArrowError) -> Error {
    match e {
        arrow_schema::ArrowError::IoError(m, io) => {
            Error::io(path, std::io::Error::new(io.kind(), m))
        }
        other => Error::Invalid(format!("{}: {other}", path.display())),
    }
}
