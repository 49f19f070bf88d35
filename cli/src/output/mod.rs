//! Trajectory files: CSV or Parquet by extension, both streamed as the run advances.

mod pages;

use std::fs::File;
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use grid_model::dynamics::output::{CsvSink, Precision, Sink, Threaded};
use parquet::basic::{Repetition, Type as Physical};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

/// Bytes of rows a Parquet writer keeps in memory; further rows go to a spill file beside
/// the output until the file is closed.
const MEMORY_BYTES: usize = 8 << 20;
/// Bytes of rows gathered before they are stored column by column (one tile).
const TILE_BYTES: usize = 1 << 20;
/// Bytes of column values gathered from the tiles for packing at a time when closing.
const BLOCK_BYTES: usize = 2 << 20;
/// Widest table (columns, `t` included) written page by page ([`pages`]). Wider tables are
/// gathered in tiles and written as one row group at close: their pages would be short
/// (a page of every column must fit in memory), and short pages compress worse and cost
/// more (ACTIVSg2000's 3 729 columns: 1.37× the run's CPU page by page, 1.29× in one row
/// group; docs/BENCHMARKS.md), and every row group costs column-chunk metadata per column.
const STREAM_MAX_WIDTH: usize = 1024;
/// Compressed bytes of a row group written page by page: small, so that little is left to
/// copy into the file at close.
const STREAM_GROUP_BYTES: usize = 256 << 10;
/// Rows per page when written page by page: a page of every column in about
/// [`TILE_BYTES`], within these bounds (small pages keep what is left to compress at close
/// small; larger ones compress better).
const MIN_PAGE_ROWS: usize = 256;
const MAX_PAGE_ROWS: usize = 512;
/// Bytes a Parquet file gathers before a write: large writes let the page cache take the
/// file in large folios (a 1 MB file in 5.7 kB writes takes five times as long as in 256 kB
/// writes on ext4; docs/BENCHMARKS.md).
const WRITE_BYTES: usize = 256 << 10;

/// A new, empty file at `path` for output. An existing regular file there is removed
/// first rather than truncated: ext4 flushes a truncated-and-rewritten file at close, and
/// truncating pages still under writeback from the previous run waits for them (a 1 MB
/// file rewritten in a loop: 2.8–3.9 ms a time against 0.3–0.7 ms, docs/BENCHMARKS.md). A symbolic link, a
/// read-only file or another special file is opened as it is (a read-only one then fails).
pub fn create_output(path: &Path) -> anyhow::Result<File> {
    let replaceable = |m: std::fs::Metadata| m.file_type().is_file() && !m.permissions().readonly();
    if std::fs::symlink_metadata(path).is_ok_and(replaceable) {
        // If it cannot be removed, `create` below truncates it or reports why not.
        let _ = std::fs::remove_file(path);
    }
    File::create(path).with_context(|| format!("cannot create {}", path.display()))
}

/// Opens a trajectory file: `.parquet` (or `.pq`) for Parquet with `metadata` as file
/// key-value metadata, anything else CSV; channel values at `precision`. With `threaded`,
/// the file is written on its own thread ([`Threaded`]).
pub fn open_sink(
    path: &Path,
    metadata: &[(String, String)],
    precision: Precision,
    threaded: bool,
) -> anyhow::Result<Box<dyn Sink>> {
    let file = create_output(path)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let sink: Box<dyn Sink + Send> = match ext.as_deref() {
        Some("parquet" | "pq") => {
            let mut spill = path.as_os_str().to_owned();
            spill.push(format!(".spill-{}", std::process::id()));
            let out = BufWriter::with_capacity(WRITE_BYTES, file);
            let sink = ParquetSink::new(out, metadata.to_vec()).with_precision(precision);
            Box::new(sink.spill_to(spill.into()))
        }
        _ => Box::new(CsvSink::new(file).with_precision(precision)),
    };
    Ok(if threaded {
        Box::new(Threaded::new(sink).context("cannot start the writer thread")?)
    } else {
        sink
    })
}

/// A Parquet writer of trajectory rows: one `DOUBLE` column per channel after `t` (`FLOAT`
/// with [`Precision::F32`]; `t` stays `DOUBLE`), zstd, `BYTE_STREAM_SPLIT`.
///
/// Up to [`STREAM_MAX_WIDTH`] columns, pages are compressed as their rows arrive and row
/// groups hold about [`STREAM_GROUP_BYTES`] compressed ([`pages`]). Wider tables get one row
/// group: rows are gathered in tiles of about [`TILE_BYTES`], each stored column by column;
/// past [`MEMORY_BYTES`] of tiles, further tiles go to a spill file (removed on close), so
/// memory stays bounded however long or wide the run. Closing writes every column from the
/// tiles, [`BLOCK_BYTES`] of values at a time.
pub struct ParquetSink<W: io::Write + Send> {
    out: Option<W>,
    /// The page-by-page writer, for narrow tables.
    stream: Option<pages::PageStream<W>>,
    stream_max_width: usize,
    metadata: Vec<(String, String)>,
    precision: Precision,
    schema: Option<Arc<Type>>,
    /// Columns, `t` included.
    width: usize,
    /// Rows per tile.
    tile_rows: usize,
    /// The tile being gathered, row-major: `cur[r * width + c]`, column 0 is `t`.
    cur: Vec<f64>,
    /// Finished tiles, in order.
    tiles: Vec<Tile>,
    /// Bytes of tiles held in memory.
    held: usize,
    spill_path: Option<PathBuf>,
    spill: Option<File>,
    spill_len: u64,
    /// Scratch for transposing a tile (column-major) and reading one back.
    scratch: Vec<f64>,
    bytes: Vec<u8>,
    memory_bytes: usize,
    tile_bytes: usize,
}

/// Rows stored column-major: column `c` is `[c * rows, (c + 1) * rows)`.
enum Tile {
    Memory { rows: usize, values: Vec<f64> },
    Spilled { rows: usize, offset: u64 },
}

impl Tile {
    fn rows(&self) -> usize {
        match *self {
            Tile::Memory { rows, .. } | Tile::Spilled { rows, .. } => rows,
        }
    }
}

fn pq(e: parquet::errors::ParquetError) -> io::Error {
    io::Error::other(e)
}

impl<W: io::Write + Send> ParquetSink<W> {
    /// A writer into `out` with file key-value `metadata`; without [`Self::spill_to`] it
    /// holds every row in memory until it closes.
    pub fn new(out: W, metadata: Vec<(String, String)>) -> Self {
        ParquetSink {
            out: Some(out),
            stream: None,
            stream_max_width: STREAM_MAX_WIDTH,
            metadata,
            precision: Precision::F64,
            schema: None,
            width: 1,
            tile_rows: 1,
            cur: Vec::new(),
            tiles: Vec::new(),
            held: 0,
            spill_path: None,
            spill: None,
            spill_len: 0,
            scratch: Vec::new(),
            bytes: Vec::new(),
            memory_bytes: MEMORY_BYTES,
            tile_bytes: TILE_BYTES,
        }
    }

    /// Other budgets than [`MEMORY_BYTES`] and [`TILE_BYTES`] (before [`Sink::begin`]; the
    /// tests' small budgets).
    #[cfg(test)]
    pub fn with_budget(mut self, memory_bytes: usize, tile_bytes: usize) -> Self {
        self.memory_bytes = memory_bytes;
        self.tile_bytes = tile_bytes;
        self
    }

    /// Tiles and one row group whatever the width (the tests of that path).
    #[cfg(test)]
    pub fn tiles_only(mut self) -> Self {
        self.stream_max_width = 0;
        self
    }

    /// Channel columns stored at `precision` (before [`Sink::begin`]).
    pub fn with_precision(mut self, precision: Precision) -> Self {
        self.precision = precision;
        self
    }

    /// Tiles beyond the memory budget go to a file at `path` (created when first needed,
    /// removed on close or drop).
    pub fn spill_to(mut self, path: PathBuf) -> Self {
        self.spill_path = Some(path);
        self
    }

    /// Stores the gathered rows as a tile: in memory while under budget, else spilled.
    fn end_tile(&mut self) -> io::Result<()> {
        let (w, n) = (self.width, self.cur.len() / self.width);
        if n == 0 {
            return Ok(());
        }
        self.scratch.resize(n * w, 0.0);
        for (r, row) in self.cur.chunks_exact(w).enumerate() {
            for (c, &v) in row.iter().enumerate() {
                self.scratch[c * n + r] = v;
            }
        }
        self.cur.clear();
        let size = 8 * n * w;
        match &self.spill_path {
            Some(path) if self.held + size > self.memory_bytes => {
                if self.spill.is_none() {
                    let f = File::options()
                        .read(true)
                        .write(true)
                        .create_new(true)
                        .open(path)?;
                    self.spill = Some(f);
                }
                self.bytes.clear();
                for v in &self.scratch {
                    self.bytes.extend_from_slice(&v.to_le_bytes());
                }
                let f = self.spill.as_mut().expect("opened above");
                f.seek(SeekFrom::Start(self.spill_len))?;
                f.write_all(&self.bytes)?;
                self.tiles.push(Tile::Spilled {
                    rows: n,
                    offset: self.spill_len,
                });
                self.spill_len += size as u64;
            }
            _ => {
                self.held += size;
                self.tiles.push(Tile::Memory {
                    rows: n,
                    values: std::mem::take(&mut self.scratch),
                });
            }
        }
        Ok(())
    }

    /// Writes the file: one row group of every tile, then the footer. Columns are gathered
    /// [`BLOCK_BYTES`] at a time and packed on two threads (the run is over, so both cores
    /// are free for what keeps it from finishing).
    fn write_file(&mut self) -> io::Result<()> {
        let (Some(out), Some(schema)) = (self.out.take(), self.schema.take()) else {
            return Err(io::Error::other("Parquet writer closed before it began"));
        };
        let props = self.props();
        let mut writer = SerializedFileWriter::new(out, schema, Arc::new(props)).map_err(pq)?;
        let total: usize = self.tiles.iter().map(Tile::rows).sum();
        if total > 0 {
            let descr = writer.schema_descr().clone();
            let bytes = pages::value_bytes(&descr);
            let group = (BLOCK_BYTES / (8 * total)).clamp(1, self.width);
            let mut block = vec![0.0; group * total];
            let (mut first, mut second) = (pages::Packer::new()?, pages::Packer::new()?);
            let mut rg = writer.next_row_group().map_err(pq)?;
            for c0 in (0..self.width).step_by(group) {
                let g = group.min(self.width - c0);
                self.gather(c0, g, total, &mut block)?;
                let widths = &bytes[c0..c0 + g];
                let chunks = pages::pack_columns(
                    &block[..g * total],
                    total,
                    widths,
                    [&mut first, &mut second],
                )?;
                for (j, mut chunk) in chunks.into_iter().enumerate() {
                    chunk.append(&mut rg, descr.column(c0 + j), total)?;
                }
            }
            rg.close().map_err(pq)?;
        }
        writer.close().map_err(pq)?;
        Ok(())
    }

    /// The file's properties: Parquet 2, no statistics or offset index, the run's key-value
    /// metadata. The column chunks are encoded and compressed by [`pages`] and appended
    /// whole, so the column-writer settings do not apply.
    fn props(&self) -> WriterProperties {
        let kv = self
            .metadata
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        WriterProperties::builder()
            .set_writer_version(WriterVersion::PARQUET_2_0)
            .set_statistics_enabled(EnabledStatistics::None)
            .set_offset_index_disabled(true)
            .set_created_by(format!("gridswitch {}", env!("CARGO_PKG_VERSION")))
            .set_key_value_metadata(Some(kv))
            .build()
    }

    /// Fills `block[j * total + r]` with row `r` of column `c0 + j`, `j < g`.
    fn gather(&mut self, c0: usize, g: usize, total: usize, block: &mut [f64]) -> io::Result<()> {
        let mut r0 = 0;
        for tile in &self.tiles {
            let n = tile.rows();
            match tile {
                Tile::Memory { values, .. } => {
                    for j in 0..g {
                        let src = &values[(c0 + j) * n..(c0 + j + 1) * n];
                        block[j * total + r0..j * total + r0 + n].copy_from_slice(src);
                    }
                }
                Tile::Spilled { offset, .. } => {
                    let f = self.spill.as_mut().expect("a spilled tile has a file");
                    f.seek(SeekFrom::Start(offset + (8 * c0 * n) as u64))?;
                    self.bytes.resize(8 * g * n, 0);
                    f.read_exact(&mut self.bytes)?;
                    for j in 0..g {
                        let dst = &mut block[j * total + r0..j * total + r0 + n];
                        let src = &self.bytes[8 * j * n..8 * (j + 1) * n];
                        for (d, s) in dst.iter_mut().zip(src.chunks_exact(8)) {
                            *d = f64::from_le_bytes(s.try_into().expect("8 bytes"));
                        }
                    }
                }
            }
            r0 += n;
        }
        Ok(())
    }

    fn remove_spill(&mut self) {
        if self.spill.take().is_some() {
            if let Some(p) = &self.spill_path {
                let _ = std::fs::remove_file(p);
            }
        }
    }
}

impl<W: io::Write + Send> Drop for ParquetSink<W> {
    fn drop(&mut self) {
        self.remove_spill();
    }
}

impl<W: io::Write + Send> Sink for ParquetSink<W> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        if self.schema.is_some() || self.stream.is_some() || self.out.is_none() {
            return Err(io::Error::other("Parquet writer started twice"));
        }
        let mut fields = Vec::with_capacity(names.len() + 1);
        let channel = match self.precision {
            Precision::F64 => Physical::DOUBLE,
            Precision::F32 => Physical::FLOAT,
        };
        for (i, n) in std::iter::once("t")
            .chain(names.iter().map(String::as_str))
            .enumerate()
        {
            let physical = if i == 0 { Physical::DOUBLE } else { channel };
            let f = Type::primitive_type_builder(n, physical)
                .with_repetition(Repetition::REQUIRED)
                .build()
                .map_err(pq)?;
            fields.push(Arc::new(f));
        }
        let schema = Type::group_type_builder("trajectory")
            .with_fields(fields)
            .build()
            .map_err(pq)?;
        self.width = names.len() + 1;
        if self.width <= self.stream_max_width {
            let rows = (self.tile_bytes / (8 * self.width)).clamp(MIN_PAGE_ROWS, MAX_PAGE_ROWS);
            let out = self.out.take().expect("checked above");
            let props = self.props();
            let group = STREAM_GROUP_BYTES.min(self.memory_bytes);
            let stream = pages::PageStream::new(out, Arc::new(schema), props, rows, group)?;
            self.stream = Some(stream);
            return Ok(());
        }
        self.schema = Some(Arc::new(schema));
        self.tile_rows = (self.tile_bytes / (8 * self.width)).max(1);
        self.cur = Vec::with_capacity(self.tile_rows * self.width);
        Ok(())
    }

    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        if let Some(stream) = &mut self.stream {
            return stream.row(t, values);
        }
        self.cur.push(t);
        self.cur.extend_from_slice(&values[..self.width - 1]);
        if self.cur.len() >= self.tile_rows * self.width {
            self.end_tile()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        if let Some(stream) = self.stream.take() {
            return stream.finish();
        }
        self.end_tile()?;
        let written = self.write_file();
        self.remove_spill();
        self.tiles.clear();
        written
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    #[test]
    fn parquet_rows_read_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("gs-pq-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.parquet");
        let names = vec!["omega_30".to_string(), "V_1".to_string()];
        let meta = [("case".into(), "ieee39".into())];
        let mut sink = open_sink(&path, &meta, Precision::F64, false).unwrap();
        sink.begin(&names).unwrap();
        let rows: Vec<(f64, [f64; 2])> = (0..5000)
            .map(|k| {
                let t = k as f64 / 120.0;
                (t, [1.0 + 1e-3 * t.sin(), (0.3 * t).cos() / 3.0])
            })
            .collect();
        for (t, v) in &rows {
            sink.row(*t, v).unwrap();
        }
        sink.finish().unwrap();
        let reader = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
        let meta = reader.metadata().file_metadata();
        let kv = meta.key_value_metadata().unwrap();
        assert!(kv
            .iter()
            .any(|k| k.key == "case" && k.value.as_deref() == Some("ieee39")));
        let cols: Vec<&str> = meta
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name())
            .collect();
        assert_eq!(cols, ["t", "omega_30", "V_1"]);
        let mut n = 0;
        for (r, rec) in reader.get_row_iter(None).unwrap().enumerate() {
            let rec = rec.unwrap();
            let vals: Vec<f64> = rec
                .get_column_iter()
                .map(|(_, f)| match f {
                    Field::Double(v) => *v,
                    other => panic!("not a double: {other:?}"),
                })
                .collect();
            let (t, v) = rows[r];
            assert_eq!(vals[0].to_bits(), t.to_bits());
            assert_eq!(vals[1].to_bits(), v[0].to_bits());
            assert_eq!(vals[2].to_bits(), v[1].to_bits());
            n += 1;
        }
        assert_eq!(n, rows.len());
    }

    #[test]
    fn create_output_replaces_a_file_and_writes_through_a_link() {
        let dir = std::env::temp_dir().join(format!("gs-create-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.csv");
        std::fs::write(&path, "an older and longer file").unwrap();
        create_output(&path).unwrap().write_all(b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        #[cfg(unix)]
        {
            let link = dir.join("link.csv");
            std::os::unix::fs::symlink(&path, &link).unwrap();
            create_output(&link)
                .unwrap()
                .write_all(b"via link")
                .unwrap();
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(std::fs::read_to_string(&path).unwrap(), "via link");
        }
        let locked = dir.join("locked.csv");
        std::fs::write(&locked, "keep").unwrap();
        let mut perms = std::fs::metadata(&locked).unwrap().permissions();
        perms.set_readonly(true);
        std::fs::set_permissions(&locked, perms).unwrap();
        // Root may write a read-only file anyway; nobody may replace it unasked.
        if create_output(&locked).is_ok() {
            assert!(std::fs::metadata(&locked).unwrap().permissions().readonly());
        }
        let missing = dir.join("no-such-dir").join("r.csv");
        let err = create_output(&missing).unwrap_err();
        assert!(format!("{err:#}").contains("cannot create"), "{err:#}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Reads every row of a trajectory Parquet file.
    fn read_rows(path: &Path) -> Vec<Vec<f64>> {
        let reader = SerializedFileReader::new(File::open(path).unwrap()).unwrap();
        reader
            .get_row_iter(None)
            .unwrap()
            .map(|rec| {
                rec.unwrap()
                    .get_column_iter()
                    .map(|(_, f)| match f {
                        Field::Double(v) => *v,
                        Field::Float(v) => f64::from(*v),
                        other => panic!("not a float: {other:?}"),
                    })
                    .collect()
            })
            .collect()
    }

    /// Seven channels over 3001 rows (`t` first in every row).
    fn seven_channels() -> (Vec<String>, Vec<Vec<f64>>) {
        let names = (0..7).map(|c| format!("V_{c}")).collect();
        let rows = (0..3001)
            .map(|k| {
                let t = k as f64 / 120.0;
                std::iter::once(t)
                    .chain((0..7).map(|c| (t * (c + 1) as f64).sin() / 7.0 + 1.0))
                    .collect()
            })
            .collect();
        (names, rows)
    }

    /// Writes `rows` (`t` first) through a begun `sink` and closes it.
    fn finish_with(sink: &mut ParquetSink<File>, rows: &[Vec<f64>]) {
        for r in rows {
            sink.row(r[0], &r[1..]).unwrap();
        }
        sink.finish().unwrap();
    }

    fn assert_same_bits(back: &[Vec<f64>], rows: &[Vec<f64>]) {
        assert_eq!(back.len(), rows.len());
        for (a, b) in back.iter().zip(rows) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn spilled_tiles_read_back_bit_for_bit_and_the_spill_file_goes() {
        let dir = std::env::temp_dir().join(format!("gs-spill-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.parquet");
        let spill = dir.join("s.parquet.spill");
        let (names, rows) = seven_channels();
        // 64 rows a tile (4 kB), 4 tiles in memory: most tiles are spilled, and the last
        // one is partial. Then the same tiles all in memory.
        for memory in [16 << 10, 1 << 30] {
            let mut sink = ParquetSink::new(File::create(&path).unwrap(), Vec::new())
                .spill_to(spill.clone())
                .with_budget(memory, 4 << 10)
                .tiles_only();
            sink.begin(&names).unwrap();
            let mut saw_spill = false;
            for r in &rows {
                sink.row(r[0], &r[1..]).unwrap();
                saw_spill |= spill.exists();
            }
            sink.finish().unwrap();
            assert_eq!(
                saw_spill,
                memory < rows.len() * 64,
                "spill file only past the budget"
            );
            assert!(!spill.exists(), "the spill file is removed on close");
            assert_same_bits(&read_rows(&path), &rows);
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn pages_read_back_bit_for_bit_across_row_groups() {
        let dir = std::env::temp_dir().join(format!("gs-pages-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.parquet");
        let (names, rows) = seven_channels();
        // Pages of 256 rows; a 16 kB budget closes a row group every page or two, and the
        // last page and row group are partial. Then one row group for the whole run. Then
        // whole pages only (no last page for the helper thread), one row, and no row.
        let cases = [
            (16 << 10, 3001, Some(true)),
            (1 << 30, 3001, Some(false)),
            (16 << 10, 512, None),
            (16 << 10, 1, None),
            (16 << 10, 0, None),
        ];
        for (memory, n, many) in cases {
            let mut sink = ParquetSink::new(File::create(&path).unwrap(), Vec::new())
                .with_budget(memory, 4 << 10);
            sink.begin(&names).unwrap();
            assert!(sink.stream.is_some(), "8 columns are written page by page");
            finish_with(&mut sink, &rows[..n]);
            if let Some(many) = many {
                let reader = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
                let groups = reader.metadata().num_row_groups();
                assert_eq!(groups > 1, many, "{groups} row groups");
            }
            assert_same_bits(&read_rows(&path), &rows[..n]);
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn f32_channels_read_back_as_the_values_rounded_to_f32() {
        let dir = std::env::temp_dir().join(format!("gs-f32-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.parquet");
        let (names, rows) = seven_channels();
        let rounded: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| {
                let channels = r[1..].iter().map(|&v| f64::from(v as f32));
                std::iter::once(r[0]).chain(channels).collect()
            })
            .collect();
        for tiles in [false, true] {
            let mut sink = ParquetSink::new(File::create(&path).unwrap(), Vec::new())
                .with_precision(Precision::F32)
                .with_budget(16 << 10, 4 << 10);
            if tiles {
                sink = sink.tiles_only();
            }
            sink.begin(&names).unwrap();
            finish_with(&mut sink, &rows);
            let reader = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
            let schema = reader.metadata().file_metadata().schema_descr_ptr();
            let types: Vec<_> = schema.columns().iter().map(|c| c.physical_type()).collect();
            assert_eq!(types[0], Physical::DOUBLE, "t stays DOUBLE");
            assert!(types[1..].iter().all(|&p| p == Physical::FLOAT));
            assert_same_bits(&read_rows(&path), &rounded);
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
