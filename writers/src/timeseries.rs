//! `timeseries.csv`: a header line with the recording's columns, then one line per recorded
//! row, every value in Rust's `{:e}` form (shortest exact). Written from memory ([`csv`]) or
//! streamed as the run goes ([`CsvStream`], a [`RowSink`]); both write each line by
//! [`write_row`], so the two files are the same bytes (tested).

use lyra_sim::recording::{Recording, RowSink};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// One CSV line of `values`.
pub fn write_row(out: &mut impl Write, values: &[f64]) -> std::io::Result<()> {
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.write_all(b",")?;
        }
        write!(out, "{v:e}")?;
    }
    out.write_all(b"\n")
}

/// The header line.
fn write_header(out: &mut impl Write, columns: &[String]) -> std::io::Result<()> {
    out.write_all(columns.join(",").as_bytes())?;
    out.write_all(b"\n")
}

/// The recording as CSV text with a header line.
pub fn csv(rec: &Recording) -> String {
    let mut bytes = Vec::new();
    // Writing to a Vec cannot fail.
    let _ = write_header(&mut bytes, &rec.columns);
    for i in 0..rec.rows() {
        let _ = write_row(&mut bytes, rec.row(i));
    }
    String::from_utf8(bytes).unwrap_or_default()
}

/// `timeseries.csv` written row by row as a run records it. The first I/O error is kept
/// ([`CsvStream::finish`] returns it), and every row after it is refused, which stops the run.
pub struct CsvStream {
    path: PathBuf,
    out: BufWriter<File>,
    error: Option<std::io::Error>,
}

impl CsvStream {
    /// Create (or truncate) the file at `path`.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Self {
            path: path.to_path_buf(),
            out: BufWriter::new(File::create(path)?),
            error: None,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flush the file; the first error met while writing it, if any.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }

    fn keep(&mut self, written: std::io::Result<()>) -> bool {
        if self.error.is_some() {
            return false;
        }
        match written {
            Ok(()) => true,
            Err(e) => {
                self.error = Some(e);
                false
            }
        }
    }
}

impl RowSink for CsvStream {
    fn columns(&mut self, names: &[String]) -> bool {
        let written = write_header(&mut self.out, names);
        self.keep(written)
    }

    fn row(&mut self, values: &[f64]) -> bool {
        if self.error.is_some() {
            return false;
        }
        let written = write_row(&mut self.out, values);
        self.keep(written)
    }
}
