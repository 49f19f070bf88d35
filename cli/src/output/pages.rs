//! Parquet written page by page as the rows arrive. When a page's rows are gathered, every
//! column's values are encoded (`BYTE_STREAM_SPLIT`) and compressed (zstd, one context
//! reused for every page) at once; a row group is assembled from the compressed column
//! chunks when they reach the memory budget, and at close. On the writer thread
//! ([`grid_model::dynamics::output::Threaded`]) the compression therefore runs beside the
//! simulation instead of after it, and only the last page is left for after the run (half
//! of its columns on a [`LastPageHelper`] thread). Used for tables narrow enough that a page
//! of every column fits the budget ([`super::ParquetSink`] chooses). Wider tables are packed
//! column by column at close ([`pack_columns`]), on two threads.

use std::io::{self, Write};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;

use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::column::page::{CompressedPage, Page, PageWriter};
use parquet::column::writer::ColumnCloseResult;
use parquet::file::metadata::ColumnChunkMetaData;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::{
    SerializedFileWriter, SerializedPageWriter, SerializedRowGroupWriter, TrackedWrite,
};
use parquet::schema::types::{ColumnDescPtr, SchemaDescriptor, Type};

use super::pq;

/// zstd level of the pages. The low bytes of solver output are noise, so higher levels
/// gain little: from level 1 to −1 zstd no longer tries Huffman codes on the literals, which
/// never won on trajectories (IEEE 39's file is byte for byte the same, for 27 % fewer
/// instructions in the writer), and from −1 to −3 the file grows by 1.1 % for 13 % fewer
/// (docs/BENCHMARKS.md).
const ZSTD_LEVEL: i32 = -3;

/// Values in a page of a column packed whole at close (1 MB of `DOUBLE`s, the `parquet`
/// crate's default page size).
const COLUMN_PAGE_VALUES: usize = 128 << 10;

/// The compressed pages of one column in a row group.
#[derive(Default)]
pub(super) struct Chunk {
    out: Vec<u8>,
    uncompressed: i64,
}

/// A compressed page, header included, ready to append to a [`Chunk`].
pub(super) struct PackedPage {
    len: usize,
    uncompressed: i64,
}

impl Chunk {
    /// Appends the page `packer` holds; returns the page's size in the file.
    fn add_page(&mut self, packer: &Packer, page: PackedPage) -> usize {
        self.add_bytes(&packer.page.inner()[..page.len], page.uncompressed)
    }

    /// Appends the pages of `other` (packed on another thread); returns their size in the
    /// file.
    fn take_pages(&mut self, other: Chunk) -> usize {
        self.add_bytes(&other.out, other.uncompressed)
    }

    fn add_bytes(&mut self, pages: &[u8], uncompressed: i64) -> usize {
        self.out.extend_from_slice(pages);
        self.uncompressed += uncompressed;
        pages.len()
    }

    /// Appends the chunk, `rows` values of column `descr`, to the row group, and empties it.
    pub(super) fn append<W: Write + Send>(
        &mut self,
        rg: &mut SerializedRowGroupWriter<'_, W>,
        descr: ColumnDescPtr,
        rows: usize,
    ) -> io::Result<()> {
        let bytes = bytes::Bytes::from(std::mem::take(&mut self.out));
        let metadata = ColumnChunkMetaData::builder(descr)
            .set_compression(Compression::ZSTD(ZstdLevel::default()))
            .set_encodings(vec![Encoding::BYTE_STREAM_SPLIT])
            .set_num_values(rows as i64)
            .set_total_compressed_size(bytes.len() as i64)
            .set_total_uncompressed_size(std::mem::take(&mut self.uncompressed))
            .set_data_page_offset(0)
            .build()
            .map_err(pq)?;
        let close = ColumnCloseResult {
            bytes_written: bytes.len() as u64,
            rows_written: rows as u64,
            metadata,
            bloom_filter: None,
            column_index: None,
            offset_index: None,
        };
        rg.append_column(&bytes, close).map_err(pq)
    }
}

/// Bytes of a value of each column of `schema` (4 for `FLOAT`, 8 for `DOUBLE`).
pub(super) fn value_bytes(schema: &SchemaDescriptor) -> Vec<usize> {
    schema
        .columns()
        .iter()
        .map(|c| match c.physical_type() {
            parquet::basic::Type::FLOAT => 4,
            _ => 8,
        })
        .collect()
}

/// The column chunks of the `bytes.len()` columns of `block`, stored one after another
/// (`rows` values each, `bytes[j]` bytes a value in the file), half of them packed on a
/// second thread.
pub(super) fn pack_columns(
    block: &[f64],
    rows: usize,
    bytes: &[usize],
    packers: [&mut Packer; 2],
) -> io::Result<Vec<Chunk>> {
    let pack = |packer: &mut Packer, j: usize| -> io::Result<Chunk> {
        let mut chunk = Chunk::default();
        for page in block[j * rows..(j + 1) * rows].chunks(COLUMN_PAGE_VALUES) {
            let packed = packer.pack(page, 1, 0, bytes[j])?;
            chunk.add_page(packer, packed);
        }
        Ok(chunk)
    };
    in_two_halves(bytes.len(), packers, pack)
}

/// `pack(packer, j)` for `j` in `0..n`, in order: the first half with `packers[0]` on this
/// thread, the rest with `packers[1]` on a second, scoped one. That thread's failure to
/// start or its panic is an error.
fn in_two_halves<T: Send>(
    n: usize,
    [first, second]: [&mut Packer; 2],
    pack: impl Fn(&mut Packer, usize) -> io::Result<T> + Sync,
) -> io::Result<Vec<T>> {
    let half = n / 2;
    let pack = &pack;
    std::thread::scope(|s| {
        let other = std::thread::Builder::new()
            .name("parquet-pack".into())
            .spawn_scoped(s, move || {
                (half..n)
                    .map(|j| pack(second, j))
                    .collect::<io::Result<Vec<_>>>()
            })?;
        let mine: io::Result<Vec<T>> = (0..half).map(|j| pack(first, j)).collect();
        let theirs = other
            .join()
            .unwrap_or_else(|_| Err(io::Error::other("a Parquet compression thread panicked")));
        let mut all = mine?;
        all.extend(theirs?);
        Ok(all)
    })
}

/// A Parquet file of `DOUBLE` and `FLOAT` columns written a page of rows at a time.
pub(super) struct PageStream<W: Write + Send> {
    writer: SerializedFileWriter<W>,
    width: usize,
    page_rows: usize,
    /// The page being gathered, row-major: `cur[r * width + c]`.
    cur: Vec<f64>,
    chunks: Vec<Chunk>,
    /// Rows in the current row group.
    group_rows: usize,
    /// Compressed bytes held in `chunks`.
    held: usize,
    memory_bytes: usize,
    /// Packs this thread's columns of a page.
    packer: Packer,
    /// Packs the other half of the columns of the last page.
    helper: Option<LastPageHelper>,
    /// Bytes of a value of each column (8 for `DOUBLE`, 4 for `FLOAT`).
    bytes: Vec<usize>,
}

/// A thread, started with the stream, that packs the second half of the columns of the
/// last page at close, when the simulation's core is free. Started early and with its
/// buffers and zstd context sized on a page of zeros, so that none of that is left for
/// after the run.
struct LastPageHelper {
    rows: SyncSender<Arc<Vec<f64>>>,
    pages: Receiver<io::Result<Vec<Chunk>>>,
}

impl LastPageHelper {
    /// A thread for the columns from `w / 2` of pages of `page_rows` rows of `w` columns
    /// (`bytes[c]` bytes a value).
    fn start(w: usize, page_rows: usize, bytes: Vec<usize>) -> io::Result<Self> {
        let mut packer = Packer::new()?;
        let (rows, jobs) = mpsc::sync_channel::<Arc<Vec<f64>>>(1);
        let (done, pages) = mpsc::sync_channel(1);
        std::thread::Builder::new()
            .name("parquet-pack".into())
            .spawn(move || {
                // A failure here shows up again, and is reported, at the real pages.
                let _ = packer.pack(&vec![0.0; page_rows], 1, 0, 8);
                for page in jobs {
                    let chunks = (w / 2..w)
                        .map(|c| packer.pack(&page, w, c, bytes[c]).map(|p| packer.alone(p)))
                        .collect();
                    drop(page);
                    if done.send(chunks).is_err() {
                        break;
                    }
                }
            })?;
        Ok(LastPageHelper { rows, pages })
    }

    /// Packs the columns from `w / 2` of the row-major `rows` (`w` columns).
    fn pack(self, rows: Arc<Vec<f64>>) -> io::Result<Receiver<io::Result<Vec<Chunk>>>> {
        match self.rows.send(rows) {
            Ok(()) => Ok(self.pages),
            Err(_) => Err(io::Error::other("the Parquet packing thread stopped")),
        }
    }
}

/// Encodes and compresses one column of a page at a time, with buffers and a zstd context
/// of its own, reused for every page.
pub(super) struct Packer {
    zstd: zstd::bulk::Compressor<'static>,
    /// One column of the page as bits, and byte-stream split.
    column: Vec<u64>,
    split: Vec<u8>,
    /// The compressed values, then the page (header and values) as it goes in the file.
    packed: Vec<u8>,
    page: TrackedWrite<Vec<u8>>,
}

impl Packer {
    /// A packer with its own zstd context.
    pub(super) fn new() -> io::Result<Self> {
        Ok(Packer {
            zstd: zstd::bulk::Compressor::new(ZSTD_LEVEL)?,
            column: Vec::new(),
            split: Vec::new(),
            packed: Vec::new(),
            page: TrackedWrite::new(Vec::new()),
        })
    }

    /// Column `c` of the row-major `rows` (`w` columns) as a data page of `bytes`-byte
    /// floats (8: `DOUBLE`, 4: `FLOAT`), `BYTE_STREAM_SPLIT` and compressed, held until the
    /// next call ([`Chunk::add_page`] takes it).
    fn pack(&mut self, rows: &[f64], w: usize, c: usize, bytes: usize) -> io::Result<PackedPage> {
        let n = rows.len() / w;
        self.split.resize(bytes * n, 0);
        self.column.resize(n, 0);
        let values = self.column.iter_mut().zip(rows.chunks_exact(w));
        if bytes == 4 {
            values.for_each(|(v, row)| *v = (row[c] as f32).to_bits().into());
        } else {
            values.for_each(|(v, row)| *v = row[c].to_bits());
        }
        if bytes == 8 {
            split_bytes(&self.column, &mut self.split);
        } else {
            for (k, stream) in self.split.chunks_exact_mut(n).enumerate() {
                for (d, v) in stream.iter_mut().zip(&self.column) {
                    *d = (v >> (8 * k)) as u8;
                }
            }
        }
        self.packed.clear();
        self.packed
            .reserve(zstd::zstd_safe::compress_bound(self.split.len()));
        self.zstd
            .compress_to_buffer(&self.split, &mut self.packed)?;
        self.write_page(n, bytes)
    }

    /// The page this packer holds, as a chunk of its own.
    fn alone(&self, page: PackedPage) -> Chunk {
        let mut chunk = Chunk::default();
        chunk.add_page(self, page);
        chunk
    }

    /// Writes the compressed values of `n` values as a data page (header first) into the
    /// page buffer.
    fn write_page(&mut self, n: usize, bytes: usize) -> io::Result<PackedPage> {
        let page = Page::DataPageV2 {
            buf: bytes::Bytes::copy_from_slice(&self.packed),
            num_values: n as u32,
            encoding: Encoding::BYTE_STREAM_SPLIT,
            num_nulls: 0,
            num_rows: n as u32,
            def_levels_byte_len: 0,
            rep_levels_byte_len: 0,
            is_compressed: true,
            statistics: None,
        };
        self.page.inner_mut().clear();
        let spec = SerializedPageWriter::new(&mut self.page)
            .write_page(CompressedPage::new(page, bytes * n))
            .map_err(pq)?;
        self.page.flush()?;
        Ok(PackedPage {
            len: spec.bytes_written as usize,
            uncompressed: spec.uncompressed_size as i64,
        })
    }
}

/// The eight byte streams of `values` (`BYTE_STREAM_SPLIT` of doubles): `out[k * n + i]` is
/// byte `k` (least significant first) of `values[i]`, `n = values.len()`. Sixteen values at
/// a time are a byte transpose in SSE2 registers on x86-64 (3 instructions a value), eight
/// at a time one in general registers, the rest a byte at a time.
fn split_bytes(values: &[u64], out: &mut [u8]) {
    let n = values.len();
    assert_eq!(out.len(), 8 * n, "eight bytes a value");
    let mut i = 0;
    #[cfg(target_arch = "x86_64")]
    while i + 16 <= n {
        let block: &[u64; 16] = values[i..i + 16].try_into().expect("16 values");
        for (k, stream) in transpose16(block).iter().enumerate() {
            out[k * n + i..k * n + i + 16].copy_from_slice(stream);
        }
        i += 16;
    }
    while i + 8 <= n {
        let block: [u64; 8] = values[i..i + 8].try_into().expect("8 values");
        for (k, word) in transpose_bytes(block).iter().enumerate() {
            out[k * n + i..k * n + i + 8].copy_from_slice(&word.to_le_bytes());
        }
        i += 8;
    }
    for (j, v) in values.iter().enumerate().skip(i) {
        for k in 0..8 {
            out[k * n + j] = (v >> (8 * k)) as u8;
        }
    }
}

/// Byte `k` of each of the sixteen `values`, for `k` in `0..8`: three rounds of byte,
/// then two of dword and qword, interleaving (SSE2, part of x86-64).
#[cfg(target_arch = "x86_64")]
fn transpose16(values: &[u64; 16]) -> [[u8; 16]; 8] {
    use std::arch::x86_64::{
        __m128i, _mm_loadu_si128, _mm_storeu_si128, _mm_unpackhi_epi32, _mm_unpackhi_epi64,
        _mm_unpackhi_epi8, _mm_unpacklo_epi32, _mm_unpacklo_epi64, _mm_unpacklo_epi8,
    };
    // SAFETY: SSE2 is part of x86-64; the loads read values[2j..2j + 2] and the stores
    // write whole 16-byte arrays, all unaligned.
    unsafe {
        // r[j] holds values 2j and 2j + 1.
        let r: [__m128i; 8] =
            std::array::from_fn(|j| _mm_loadu_si128(values.as_ptr().add(2 * j).cast()));
        // Pairs (x[2p], x[2p + 1]) byte-interleaved: low halves into 2p, high ones into 2p + 1.
        let interleave = |x: [__m128i; 8]| -> [__m128i; 8] {
            std::array::from_fn(|j| {
                let (p, q) = (x[j & !1], x[j | 1]);
                if j % 2 == 0 {
                    _mm_unpacklo_epi8(p, q)
                } else {
                    _mm_unpackhi_epi8(p, q)
                }
            })
        };
        // Twice: b[2p] holds bytes 0–3 of values 4p..4p + 4, one dword per byte; b[2p + 1]
        // bytes 4–7.
        let b = interleave(interleave(r));
        // c[4h + m]: bytes 2m, 2m + 1 of values 8h..8h + 8, one qword per byte.
        let c: [__m128i; 8] = std::array::from_fn(|j| {
            let (h, m) = (j / 4, j % 4);
            let (x, y) = (b[4 * h + m / 2], b[4 * h + 2 + m / 2]);
            if m % 2 == 0 {
                _mm_unpacklo_epi32(x, y)
            } else {
                _mm_unpackhi_epi32(x, y)
            }
        });
        let mut out = [[0u8; 16]; 8];
        for (k, stream) in out.iter_mut().enumerate() {
            let (x, y) = (c[k / 2], c[4 + k / 2]);
            let s = if k % 2 == 0 {
                _mm_unpacklo_epi64(x, y)
            } else {
                _mm_unpackhi_epi64(x, y)
            };
            _mm_storeu_si128(stream.as_mut_ptr().cast(), s);
        }
        out
    }
}

/// The 8×8 byte matrix whose row `i` is `rows[i]`'s bytes (least significant first),
/// transposed: byte `i` of word `k` is byte `k` of `rows[i]`. Three rounds swap blocks of
/// 4, 2 and 1 bytes between words 4, 2 and 1 apart.
fn transpose_bytes(mut rows: [u64; 8]) -> [u64; 8] {
    for (s, mask) in [
        (4, 0x0000_0000_FFFF_FFFFu64),
        (2, 0x0000_FFFF_0000_FFFF),
        (1, 0x00FF_00FF_00FF_00FF),
    ] {
        for i in (0..8).filter(|i| i & s == 0) {
            let t = ((rows[i] >> (8 * s)) ^ rows[i + s]) & mask;
            rows[i + s] ^= t;
            rows[i] ^= t << (8 * s);
        }
    }
    rows
}

impl<W: Write + Send> PageStream<W> {
    /// A writer of `schema` (a group of required `DOUBLE` or `FLOAT` columns) into `out`, with pages of
    /// `page_rows` rows and row groups of about `memory_bytes` compressed bytes.
    pub(super) fn new(
        out: W,
        schema: Arc<Type>,
        props: WriterProperties,
        page_rows: usize,
        memory_bytes: usize,
    ) -> io::Result<Self> {
        let writer = SerializedFileWriter::new(out, schema, Arc::new(props)).map_err(pq)?;
        let width = writer.schema_descr().num_columns();
        let bytes = value_bytes(writer.schema_descr());
        Ok(PageStream {
            writer,
            width,
            page_rows: page_rows.max(1),
            cur: Vec::with_capacity(page_rows * width),
            chunks: (0..width).map(|_| Chunk::default()).collect(),
            group_rows: 0,
            held: 0,
            memory_bytes,
            packer: Packer::new()?,
            helper: match width {
                0 | 1 => None,
                _ => Some(LastPageHelper::start(
                    width,
                    page_rows.max(1),
                    bytes.clone(),
                )?),
            },
            bytes,
        })
    }

    /// Adds one row (`t` first).
    pub(super) fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        self.cur.push(t);
        self.cur.extend_from_slice(&values[..self.width - 1]);
        if self.cur.len() >= self.page_rows * self.width {
            self.end_page()?;
        }
        Ok(())
    }

    /// Writes the rows left, the last row group and the footer.
    pub(super) fn finish(mut self) -> io::Result<()> {
        self.end_last_page()?;
        if self.group_rows > 0 {
            self.end_group()?;
        }
        self.writer.close().map_err(pq)?;
        Ok(())
    }

    /// Compresses the gathered rows into one page per column.
    fn end_page(&mut self) -> io::Result<()> {
        let w = self.width;
        if self.cur.is_empty() {
            return Ok(());
        }
        for c in 0..w {
            let page = self.packer.pack(&self.cur, w, c, self.bytes[c])?;
            self.held += self.chunks[c].add_page(&self.packer, page);
        }
        self.close_page()
    }

    /// [`Self::end_page`] for the rows left at close, the second half of the columns on the
    /// [`LastPageHelper`]'s thread.
    fn end_last_page(&mut self) -> io::Result<()> {
        let w = self.width;
        let Some(helper) = self.helper.take() else {
            return self.end_page();
        };
        if self.cur.len() < 2 * w {
            return self.end_page();
        }
        let rows = Arc::new(std::mem::take(&mut self.cur));
        let theirs = helper.pack(Arc::clone(&rows))?;
        for c in 0..w / 2 {
            let page = self.packer.pack(&rows, w, c, self.bytes[c])?;
            self.held += self.chunks[c].add_page(&self.packer, page);
        }
        let pages = theirs
            .recv()
            .unwrap_or_else(|_| Err(io::Error::other("the Parquet packing thread stopped")))?;
        for (chunk, theirs) in self.chunks[w / 2..].iter_mut().zip(pages) {
            self.held += chunk.take_pages(theirs);
        }
        self.cur = Arc::try_unwrap(rows).unwrap_or_default();
        self.close_page()
    }

    /// Ends the page whose columns were added to the chunks, and the row group when full.
    fn close_page(&mut self) -> io::Result<()> {
        self.group_rows += self.cur.len() / self.width;
        self.cur.clear();
        if self.held >= self.memory_bytes {
            self.end_group()?;
        }
        Ok(())
    }

    /// Appends every column chunk to the file as one row group.
    fn end_group(&mut self) -> io::Result<()> {
        let rows = self.group_rows;
        let descr = self.writer.schema_descr().clone();
        let mut rg = self.writer.next_row_group().map_err(pq)?;
        for (c, chunk) in self.chunks.iter_mut().enumerate() {
            chunk.append(&mut rg, descr.column(c), rows)?;
        }
        rg.close().map_err(pq)?;
        self.group_rows = 0;
        self.held = 0;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{split_bytes, transpose_bytes};

    #[test]
    fn byte_streams_hold_byte_k_of_every_value_in_order() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for n in [0, 1, 7, 8, 9, 15, 16, 17, 31, 32, 40, 100] {
            let values: Vec<u64> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x
                })
                .collect();
            let mut out = vec![0u8; 8 * n];
            split_bytes(&values, &mut out);
            for (i, v) in values.iter().enumerate() {
                for (k, byte) in v.to_le_bytes().iter().enumerate() {
                    assert_eq!(out[k * n + i], *byte, "n {n} value {i} byte {k}");
                }
            }
        }
    }

    #[test]
    fn byte_transpose_moves_byte_k_of_value_i_to_byte_i_of_word_k() {
        let rows: [u64; 8] = std::array::from_fn(|i| {
            u64::from_le_bytes(std::array::from_fn(|k| (16 * i + k) as u8))
        });
        let t = transpose_bytes(rows);
        for (k, word) in t.iter().enumerate() {
            for (i, byte) in word.to_le_bytes().iter().enumerate() {
                assert_eq!(*byte, rows[i].to_le_bytes()[k], "word {k} byte {i}");
            }
        }
    }
}
