//! `timeseries.csv`: a header line with the recording's columns, then one line per recorded
//! row, every value in Rust's `{:e}` form, the shortest digits that read back to it
//! ([`crate::lower_exp`]). Written from memory ([`csv`]) or streamed as the run goes
//! ([`CsvStream`], a [`RowSink`], formatting on a thread of its own);
//! both write each line by [`write_row`], so the two files are the same bytes (tested).

use crate::lower_exp::LowerExp;
use lyra_sim::recording::{Recording, RowSink};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

/// One CSV line of `values`, each laid out as `format!("{v:e}")` lays it out ([`LowerExp`]).
pub fn write_row(out: &mut impl Write, values: &[f64]) -> std::io::Result<()> {
    let mut text = LowerExp::new();
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.write_all(b",")?;
        }
        out.write_all(text.format(*v))?;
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

/// Rows handed to the writing thread at a time.
const BLOCK_ROWS: usize = 4096;

/// What the writing thread is sent.
enum Block {
    Header(Vec<String>),
    Rows { width: usize, values: Vec<f64> },
}

/// `timeseries.csv` written as a run records it. The loop only copies each row into a block;
/// a thread of its own formats and writes the blocks (two at most waiting, so memory stays
/// bounded), so the loop's time (`sim_wall_s`) is not spent formatting numbers and the file
/// is written while the run goes on. After an I/O error every row is refused, which stops the
/// run, and [`CsvStream::finish`] returns the error.
///
/// The first block is allocated and touched when the columns arrive (the recorder hands them
/// over before the loop's clock starts), and the writing thread hands every block it has
/// written back to be filled again: a long run writes into the same few blocks, whose pages
/// are already mapped, instead of faulting in fresh memory a page at a time as it records.
pub struct CsvStream {
    path: PathBuf,
    width: usize,
    block: Vec<f64>,
    to_writer: Option<SyncSender<Block>>,
    /// Blocks the writing thread has written, emptied, to be filled again.
    written: Receiver<Vec<f64>>,
    /// Blocks allocated so far: at most five, whatever the run's length (the one filled, two
    /// waiting, one being written and one made while none had come back).
    blocks_made: usize,
    writer: Option<JoinHandle<std::io::Result<()>>>,
}

impl CsvStream {
    /// Create (or truncate) the file at `path`, and start its writing thread.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let file = File::create(path)?;
        let (to_writer, blocks) = sync_channel::<Block>(2);
        // Unbounded, but it never holds more blocks than were ever made: at most the two
        // waiting, the one being written and the one being filled.
        let (give_back, written) = channel::<Vec<f64>>();
        let writer = std::thread::Builder::new()
            .name("timeseries.csv".into())
            .spawn(move || -> std::io::Result<()> {
                let mut out = BufWriter::new(file);
                for block in blocks {
                    match block {
                        Block::Header(columns) => write_header(&mut out, &columns)?,
                        Block::Rows { width, mut values } => {
                            for row in values.chunks(width.max(1)) {
                                write_row(&mut out, row)?;
                            }
                            values.clear();
                            // The loop may have finished and gone: then the block is dropped.
                            let _ = give_back.send(values);
                        }
                    }
                }
                out.flush()
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            width: 0,
            block: Vec::new(),
            to_writer: Some(to_writer),
            written,
            blocks_made: 0,
            writer: Some(writer),
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Send `block` to the writing thread. False: it has stopped (on an error).
    fn send(&mut self, block: Block) -> bool {
        self.to_writer
            .as_ref()
            .is_some_and(|tx| tx.send(block).is_ok())
    }

    /// Write what is left, wait for the file to be complete; the first error met writing it.
    pub fn finish(mut self) -> std::io::Result<()> {
        let rest = std::mem::take(&mut self.block);
        if !rest.is_empty() {
            let width = self.width;
            self.send(Block::Rows {
                width,
                values: rest,
            });
        }
        self.to_writer = None;
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(written)) => written,
            Some(Err(_)) => Err(std::io::Error::other("the timeseries.csv writer panicked")),
            None => Ok(()),
        }
    }
}

impl RowSink for CsvStream {
    fn columns(&mut self, names: &[String]) -> bool {
        self.width = names.len();
        // Touched now, so that filling it does not fault its pages in one by one.
        self.block = vec![0.0; BLOCK_ROWS * self.width];
        self.block.clear();
        self.blocks_made = 1;
        self.send(Block::Header(names.to_vec()))
    }

    fn row(&mut self, values: &[f64]) -> bool {
        self.block.extend_from_slice(values);
        if self.block.len() < BLOCK_ROWS * self.width {
            return true;
        }
        let next = match self.written.try_recv() {
            Ok(written) => written,
            Err(_) => {
                self.blocks_made += 1;
                Vec::with_capacity(BLOCK_ROWS * self.width)
            }
        };
        let full = std::mem::replace(&mut self.block, next);
        let width = self.width;
        self.send(Block::Rows {
            width,
            values: full,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fifty blocks' worth of rows go through at most five blocks, and the file is every row
    /// in order, as the in-memory writer lays them out.
    #[test]
    fn a_long_stream_fills_the_same_few_blocks_again() {
        let dir = std::env::temp_dir().join(format!("lyra-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("timeseries.csv");
        let columns: Vec<String> = ["t", "x"].map(String::from).to_vec();
        let mut stream = CsvStream::create(&path).unwrap();
        assert!(stream.columns(&columns));
        let rows = 50 * BLOCK_ROWS + 7;
        let mut expected = Recording::new(columns);
        for k in 0..rows {
            let row = [k as f64, (k as f64).sqrt()];
            assert!(stream.row(&row));
            expected.data.extend_from_slice(&row);
        }
        let made = stream.blocks_made;
        stream.finish().unwrap();
        assert!((1..=5).contains(&made), "{made} blocks for {rows} rows");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), csv(&expected));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_row_is_its_values_joined_by_commas() {
        let mut line = Vec::new();
        write_row(&mut line, &[1.5, -0.0, 1e-300, f64::NAN]).unwrap();
        assert_eq!(line, b"1.5e0,-0e0,1e-300,NaN\n");
    }
}
