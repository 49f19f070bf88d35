//! Sweep results as Parquet (`gridswitch sweep --out results.parquet`): one row per
//! record, sorted by `index`. Scalar fields are typed columns (optional ones nullable);
//! the nested `contingency` and `experiments` are JSON-encoded strings, and each
//! experiment's `value` and `served_mva` are also flattened to `value.<key>` and
//! `served_mva.<key>` (nullable: a record without that experiment has none). The schema is
//! in docs/sweeps.md ("Parquet results").

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use parquet::basic::{Compression, ConvertedType, Repetition, Type as Physical, ZstdLevel};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use policy_switch::SweepRecord;

/// One column's values; `None` is a null (only in optional columns).
enum Col {
    I64(Vec<Option<i64>>),
    F64(Vec<Option<f64>>),
    Str(Vec<Option<String>>),
}

struct Column {
    name: String,
    optional: bool,
    values: Col,
}

fn json<T: serde::Serialize>(v: &T) -> anyhow::Result<String> {
    serde_json::to_string(v).context("serialising a record field")
}

/// A serde-serialised value as its bare string (`Budget`, `OutcomeType`).
fn plain<T: serde::Serialize>(v: &T) -> anyhow::Result<String> {
    match serde_json::to_value(v).context("serialising a record field")? {
        serde_json::Value::String(s) => Ok(s),
        other => Ok(other.to_string()),
    }
}

fn columns(records: &[SweepRecord]) -> anyhow::Result<Vec<Column>> {
    let i64s = |f: &dyn Fn(&SweepRecord) -> Option<i64>| Col::I64(records.iter().map(f).collect());
    let f64s = |f: &dyn Fn(&SweepRecord) -> Option<f64>| Col::F64(records.iter().map(f).collect());
    let col = |name: &str, optional: bool, values: Col| Column {
        name: name.to_string(),
        optional,
        values,
    };
    let strs = |f: &dyn Fn(&SweepRecord) -> anyhow::Result<Option<String>>| {
        records
            .iter()
            .map(f)
            .collect::<anyhow::Result<Vec<_>>>()
            .map(Col::Str)
    };
    let mut cols = vec![
        col("index", false, i64s(&|r| Some(r.index as i64))),
        col("total", false, i64s(&|r| Some(r.total as i64))),
        col(
            "contingency",
            false,
            strs(&|r| json(&r.contingency).map(Some))?,
        ),
        col("load_scale", false, f64s(&|r| Some(r.load_scale))),
        col("op_sample", true, i64s(&|r| r.op_sample.map(|s| s as i64))),
        col("outcome", false, strs(&|r| plain(&r.outcome).map(Some))?),
        col("t_first_dispatch", true, f64s(&|r| r.t_first_dispatch)),
        col("theorem1_gap", true, f64s(&|r| r.theorem1_gap)),
        col("rollouts", false, i64s(&|r| Some(r.rollouts as i64))),
        col("budget", false, strs(&|r| plain(&r.budget).map(Some))?),
        col("error", true, strs(&|r| Ok(r.error.clone()))?),
        col("wall_s", false, f64s(&|r| Some(r.wall_s))),
        col(
            "experiments",
            false,
            strs(&|r| json(&r.experiments).map(Some))?,
        ),
    ];
    let keys: BTreeSet<&str> = records
        .iter()
        .flat_map(|r| r.experiments.keys().map(String::as_str))
        .collect();
    for k in keys {
        cols.push(col(
            &format!("value.{k}"),
            true,
            f64s(&|r| r.experiments.get(k).map(|e| e.value)),
        ));
        cols.push(col(
            &format!("served_mva.{k}"),
            true,
            f64s(&|r| r.experiments.get(k).map(|e| e.served_mva)),
        ));
    }
    Ok(cols)
}

/// Writes `records` (sorted here by `index`, then load scale and sample) to `path`.
pub fn write_results(path: &Path, records: &[SweepRecord]) -> anyhow::Result<()> {
    let mut records = records.to_vec();
    records.sort_by(|a, b| {
        (a.index, a.op_sample)
            .cmp(&(b.index, b.op_sample))
            .then(a.load_scale.total_cmp(&b.load_scale))
    });
    let cols = columns(&records)?;
    let mut fields = Vec::with_capacity(cols.len());
    for c in &cols {
        let rep = if c.optional {
            Repetition::OPTIONAL
        } else {
            Repetition::REQUIRED
        };
        let b = match c.values {
            Col::I64(_) => Type::primitive_type_builder(&c.name, Physical::INT64),
            Col::F64(_) => Type::primitive_type_builder(&c.name, Physical::DOUBLE),
            Col::Str(_) => Type::primitive_type_builder(&c.name, Physical::BYTE_ARRAY)
                .with_converted_type(ConvertedType::UTF8),
        };
        fields.push(Arc::new(b.with_repetition(rep).build()?));
    }
    let schema = Type::group_type_builder("sweep_record")
        .with_fields(fields)
        .build()?;
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(3)?))
        .set_created_by(format!("gridswitch {}", env!("CARGO_PKG_VERSION")))
        .build();
    let file = crate::output::create_output(path)?;
    let mut w = SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props))?;
    let mut rg = w.next_row_group()?;
    let mut k = 0;
    while let Some(mut cw) = rg.next_column()? {
        let c = &cols[k];
        let def: Option<Vec<i16>> = c.optional.then(|| {
            let present =
                |n: usize, f: &dyn Fn(usize) -> bool| (0..n).map(|i| f(i) as i16).collect();
            match &c.values {
                Col::I64(v) => present(v.len(), &|i| v[i].is_some()),
                Col::F64(v) => present(v.len(), &|i| v[i].is_some()),
                Col::Str(v) => present(v.len(), &|i| v[i].is_some()),
            }
        });
        match &c.values {
            Col::I64(v) => {
                let vals: Vec<i64> = v.iter().flatten().copied().collect();
                cw.typed::<Int64Type>()
                    .write_batch(&vals, def.as_deref(), None)?;
            }
            Col::F64(v) => {
                let vals: Vec<f64> = v.iter().flatten().copied().collect();
                cw.typed::<DoubleType>()
                    .write_batch(&vals, def.as_deref(), None)?;
            }
            Col::Str(v) => {
                let vals: Vec<ByteArray> = v
                    .iter()
                    .flatten()
                    .map(|s| ByteArray::from(s.as_str()))
                    .collect();
                cw.typed::<ByteArrayType>()
                    .write_batch(&vals, def.as_deref(), None)?;
            }
        }
        cw.close()?;
        k += 1;
    }
    rg.close()?;
    w.close()?;
    Ok(())
}

/// Reads a results file written by [`write_results`] back into records (the tests'
/// round trip; pandas or polars read the file directly).
#[cfg(test)]
pub fn read_results(path: &Path) -> anyhow::Result<Vec<SweepRecord>> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let reader = SerializedFileReader::new(file)
        .with_context(|| format!("{} is not a Parquet file", path.display()))?;
    let mut out = Vec::new();
    for (r, row) in reader.get_row_iter(None)?.enumerate() {
        let row = row.with_context(|| format!("{}: row {r}", path.display()))?;
        let mut obj = serde_json::Map::new();
        for (name, field) in row.get_column_iter() {
            if name.contains('.') {
                continue; // flattened copies of `experiments`
            }
            let v = match field {
                Field::Null => serde_json::Value::Null,
                Field::Long(i) => serde_json::Value::from(*i),
                Field::Double(x) => serde_json::Value::from(*x),
                Field::Str(s) if name == "contingency" || name == "experiments" => {
                    serde_json::from_str(s)
                        .with_context(|| format!("{}: row {r}, column {name}", path.display()))?
                }
                Field::Str(s) => serde_json::Value::String(s.clone()),
                other => anyhow::bail!(
                    "{}: row {r}, column {name}: unexpected {other:?}",
                    path.display()
                ),
            };
            obj.insert(name.clone(), v);
        }
        let rec = serde_json::from_value(serde_json::Value::Object(obj))
            .with_context(|| format!("{}: row {r} is not a sweep record", path.display()))?;
        out.push(rec);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records with every optional field both present and absent, and experiments that
    /// not every record has.
    fn records() -> Vec<SweepRecord> {
        let lines = [
            r#"{"index":3,"total":10,"contingency":["16-17-1","2-25-1"],"load_scale":1.05,"outcome":"saved","t_first_dispatch":1.1,"experiments":{"I":{"value":0.8123456789012345,"served_mva":5100.5,"band_ok":true,"collapsed":false,"buses_lost":0,"generators_lost":1,"full_loads_lost":0,"lines_lost":2,"path":["I","none"],"rollouts":0},"I+LS":{"value":0.9,"served_mva":5200.0,"band_ok":true,"collapsed":false,"buses_lost":0,"generators_lost":0,"full_loads_lost":0,"lines_lost":2,"path":["LS","none"],"rollouts":32}},"theorem1_gap":0.0,"rollouts":32,"budget":"uniform","error":null,"wall_s":0.0625}"#,
            r#"{"index":1,"total":10,"contingency":["4-5-1"],"load_scale":1.0,"op_sample":2,"outcome":"stable","t_first_dispatch":null,"experiments":{"LS":{"value":1.0,"served_mva":6097.1,"band_ok":true,"collapsed":false,"buses_lost":0,"generators_lost":0,"full_loads_lost":0,"lines_lost":1,"path":[],"rollouts":0}},"theorem1_gap":null,"rollouts":0,"budget":"halving:2","error":"numerical failure at t = 3 s","wall_s":0.031}"#,
        ];
        lines
            .iter()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }

    #[test]
    fn sweep_results_round_trip_through_parquet() {
        let dir = std::env::temp_dir().join(format!("gs-res-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.parquet");
        let recs = records();
        write_results(&path, &recs).unwrap();
        let back = read_results(&path).unwrap();
        // Sorted by index on the way out.
        assert_eq!(back, vec![recs[1].clone(), recs[0].clone()]);
        // The flattened columns: one per experiment key, null where a record lacks it.
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let names: Vec<String> = reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        for k in ["I", "I+LS", "LS"] {
            assert!(names.contains(&format!("value.{k}")), "{names:?}");
            assert!(names.contains(&format!("served_mva.{k}")), "{names:?}");
        }
        let row = reader.get_row_iter(None).unwrap().next().unwrap().unwrap();
        let get = |n: &str| {
            row.get_column_iter()
                .find(|(name, _)| name.as_str() == n)
                .map(|(_, f)| f.clone())
                .unwrap()
        };
        assert_eq!(get("value.LS"), parquet::record::Field::Double(1.0));
        assert_eq!(get("value.I"), parquet::record::Field::Null);
        std::fs::remove_dir_all(&dir).ok();
    }
}
