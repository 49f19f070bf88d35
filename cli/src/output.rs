//! Trajectory files: CSV or Parquet by extension, both streamed as the run advances.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use grid_model::dynamics::output::{CsvSink, Sink};
use parquet::basic::{Compression, Encoding, Repetition, Type as Physical, ZstdLevel};
use parquet::data_type::DoubleType;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

/// Bytes of rows a Parquet writer buffers before it writes a row group.
const ROW_GROUP_BYTES: usize = 64 << 20;

/// Opens a trajectory file: `.parquet` (or `.pq`) for Parquet with `metadata` as file
/// key-value metadata, anything else CSV.
pub fn open_sink(path: &Path, metadata: &[(String, String)]) -> anyhow::Result<Box<dyn Sink>> {
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("parquet" | "pq") => Box::new(ParquetSink::new(file, metadata.to_vec())),
        _ => Box::new(CsvSink::new(BufWriter::with_capacity(1 << 20, file))),
    })
}

/// A Parquet writer of trajectory rows: one `DOUBLE` column per channel after `t`, zstd,
/// rows buffered column-wise and written as a row group every [`ROW_GROUP_BYTES`].
pub struct ParquetSink<W: io::Write + Send> {
    out: Option<W>,
    writer: Option<SerializedFileWriter<W>>,
    metadata: Vec<(String, String)>,
    /// Column-major buffer: `cols[c][r]`, column 0 is `t`.
    cols: Vec<Vec<f64>>,
    group_rows: usize,
}

fn pq(e: parquet::errors::ParquetError) -> io::Error {
    io::Error::other(e)
}

impl<W: io::Write + Send> ParquetSink<W> {
    /// A writer into `out` with file key-value `metadata`.
    pub fn new(out: W, metadata: Vec<(String, String)>) -> Self {
        ParquetSink {
            out: Some(out),
            writer: None,
            metadata,
            cols: Vec::new(),
            group_rows: 1,
        }
    }

    fn flush_group(&mut self) -> io::Result<()> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        if self.cols.first().is_none_or(|c| c.is_empty()) {
            return Ok(());
        }
        let mut rg = w.next_row_group().map_err(pq)?;
        let mut c = 0;
        while let Some(mut col) = rg.next_column().map_err(pq)? {
            col.typed::<DoubleType>()
                .write_batch(&self.cols[c], None, None)
                .map_err(pq)?;
            col.close().map_err(pq)?;
            self.cols[c].clear();
            c += 1;
        }
        rg.close().map_err(pq)?;
        Ok(())
    }
}

impl<W: io::Write + Send> Sink for ParquetSink<W> {
    fn begin(&mut self, names: &[String]) -> io::Result<()> {
        let out = self
            .out
            .take()
            .ok_or_else(|| io::Error::other("Parquet writer started twice"))?;
        let mut fields = Vec::with_capacity(names.len() + 1);
        for n in std::iter::once("t").chain(names.iter().map(String::as_str)) {
            let f = Type::primitive_type_builder(n, Physical::DOUBLE)
                .with_repetition(Repetition::REQUIRED)
                .build()
                .map_err(pq)?;
            fields.push(Arc::new(f));
        }
        let schema = Type::group_type_builder("trajectory")
            .with_fields(fields)
            .build()
            .map_err(pq)?;
        let kv = self
            .metadata
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let zstd = ZstdLevel::try_new(1).map_err(pq)?;
        let props = WriterProperties::builder()
            .set_writer_version(WriterVersion::PARQUET_2_0)
            .set_compression(Compression::ZSTD(zstd))
            .set_dictionary_enabled(false)
            .set_encoding(Encoding::BYTE_STREAM_SPLIT)
            .set_statistics_enabled(EnabledStatistics::None)
            .set_offset_index_disabled(true)
            .set_created_by(format!("gridswitch {}", env!("CARGO_PKG_VERSION")))
            .set_key_value_metadata(Some(kv))
            .build();
        let writer =
            SerializedFileWriter::new(out, Arc::new(schema), Arc::new(props)).map_err(pq)?;
        self.writer = Some(writer);
        let n = names.len() + 1;
        self.group_rows = (ROW_GROUP_BYTES / (8 * n)).clamp(64, 1 << 20);
        self.cols = (0..n)
            .map(|_| Vec::with_capacity(self.group_rows))
            .collect();
        Ok(())
    }

    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        self.cols[0].push(t);
        for (c, &v) in self.cols[1..].iter_mut().zip(values) {
            c.push(v);
        }
        if self.cols[0].len() >= self.group_rows {
            self.flush_group()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.flush_group()?;
        if let Some(w) = self.writer.take() {
            w.close().map_err(pq)?;
        }
        Ok(())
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
        let mut sink = open_sink(&path, &[("case".into(), "ieee39".into())]).unwrap();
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
}
