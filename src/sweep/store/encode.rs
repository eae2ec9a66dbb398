//! Encoding: the frozen schemas and footer metadata of a sweep's three tables ([`Schemas`]),
//! [`RunRecord`]s as Arrow record batches (one runs row per record, one channel row per
//! spectrum or time series), and a table's batches as Parquet bytes (ZSTD level 1, no
//! dictionary, the `gearsweep.*` footer keys of docs/DATASET.md).

use std::sync::Arc;

use arrow::array::{
    ArrayRef, BooleanBuilder, Float64Builder, Int64Array, Int64Builder, ListBuilder, RecordBatch,
    StringBuilder,
};
use arrow::datatypes::SchemaRef;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use super::{Manifest, RunRecord, StoreError};
use crate::post::record::{
    Channel, ColumnDef, ColumnType, METRIC_COLUMNS, RunOutput, Value as MValue,
};
use crate::sweep::plan::{AxisType, Plan};
use crate::sweep::tables::{self, DocColumn, TableKind};

/// Why a batch could not be encoded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EncodeError {
    /// A run's metric value does not have its column's type (the run output broke the
    /// contract of `post::record::METRIC_COLUMNS`).
    #[error("run {grid_index}: metric `{column}` is {value}, expected {expected}")]
    MetricType {
        /// Global run index of the offending record.
        grid_index: u64,
        /// Metric column name.
        column: &'static str,
        /// The value found (its `Debug` text).
        value: String,
        /// The column's type name (`float64`, `int64`, …).
        expected: &'static str,
    },
    /// Arrow rejected the columns (length or type mismatch with the schema).
    #[error(transparent)]
    Arrow(#[from] arrow::error::ArrowError),
    /// The Parquet writer failed.
    #[error(transparent)]
    Parquet(#[from] parquet::errors::ParquetError),
}

/// The schemas and footer metadata of one sweep's tables (frozen per sweep).
#[derive(Debug, Clone)]
pub struct Schemas {
    /// Runs table columns.
    pub runs_cols: Vec<DocColumn>,
    /// Runs schema.
    pub runs: SchemaRef,
    /// Spectra schema.
    pub spectra: SchemaRef,
    /// Time-series schema.
    pub timeseries: SchemaRef,
    /// Axis types.
    pub axis_types: Vec<AxisType>,
    /// Spec hash.
    pub spec_hash: String,
    /// Units JSON per table.
    units: [String; 3],
}

impl Schemas {
    /// The schemas of a plan.
    pub fn of(plan: &Plan) -> Self {
        let runs_cols = tables::runs_columns(plan.columns());
        let sp = tables::channel_columns(TableKind::Spectra);
        let ts = tables::channel_columns(TableKind::Timeseries);
        Self {
            runs: tables::arrow_schema(&runs_cols),
            spectra: tables::arrow_schema(&sp),
            timeseries: tables::arrow_schema(&ts),
            units: [
                tables::units_json(&runs_cols),
                tables::units_json(&sp),
                tables::units_json(&ts),
            ],
            runs_cols,
            axis_types: plan.columns().iter().map(|c| c.ty).collect(),
            spec_hash: plan.spec_hash().to_string(),
        }
    }

    /// The schemas of an existing dataset, from its manifest.
    pub fn from_manifest(m: &Manifest) -> Result<Self, StoreError> {
        let mut columns = Vec::new();
        for (key, column, ty, _) in &m.axes {
            let ty = match ty.as_str() {
                "int64" => AxisType::Int,
                "float64" => AxisType::Float,
                "string" => AxisType::Str,
                "bool" => AxisType::Bool,
                other => {
                    return Err(StoreError::NotADataset(format!(
                        "manifest: unknown axis type `{other}`"
                    )));
                }
            };
            columns.push(crate::sweep::plan::AxisColumn {
                key: key.clone(),
                column: column.clone(),
                ty,
                unit: crate::sweep::plan::unit_of(key),
            });
        }
        let runs_cols = tables::runs_columns(&columns);
        let sp = tables::channel_columns(TableKind::Spectra);
        let ts = tables::channel_columns(TableKind::Timeseries);
        Ok(Self {
            runs: tables::arrow_schema(&runs_cols),
            spectra: tables::arrow_schema(&sp),
            timeseries: tables::arrow_schema(&ts),
            units: [
                tables::units_json(&runs_cols),
                tables::units_json(&sp),
                tables::units_json(&ts),
            ],
            runs_cols,
            axis_types: columns.iter().map(|c| c.ty).collect(),
            spec_hash: m.spec_hash.clone(),
        })
    }

    pub(super) fn schema(&self, t: TableKind) -> &SchemaRef {
        match t {
            TableKind::Runs => &self.runs,
            TableKind::Spectra => &self.spectra,
            TableKind::Timeseries => &self.timeseries,
        }
    }

    fn metadata(&self, t: TableKind, merged_from: &[String]) -> Vec<KeyValue> {
        let units = match t {
            TableKind::Runs => &self.units[0],
            TableKind::Spectra => &self.units[1],
            TableKind::Timeseries => &self.units[2],
        };
        let mut v = vec![
            KeyValue::new(
                "gearsweep.schema_version".into(),
                tables::TABLE_SCHEMA_VERSION.to_string(),
            ),
            KeyValue::new("gearsweep.spec_hash".into(), self.spec_hash.clone()),
            KeyValue::new(
                "gearsweep.engine_version".into(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
            KeyValue::new("gearsweep.units".into(), units.clone()),
            KeyValue::new("gearsweep.table".into(), t.as_str().to_string()),
        ];
        if !merged_from.is_empty() {
            v.push(KeyValue::new(
                "gearsweep.merged_from".into(),
                serde_json::to_string(merged_from).expect("strings serialise"),
            ));
        }
        v
    }
}

fn list_builder() -> ListBuilder<Float64Builder> {
    ListBuilder::new(Float64Builder::new())
}

/// Encode the runs rows (ordered by grid index by the caller): identity columns, axis
/// columns, status and error, then one column per metric.
pub fn encode_runs(s: &Schemas, recs: &[&RunRecord]) -> Result<RecordBatch, EncodeError> {
    let mut cols: Vec<ArrayRef> = Vec::with_capacity(s.runs.fields().len());
    push_identity_columns(recs, &mut cols);
    for (i, ty) in s.axis_types.iter().enumerate() {
        cols.push(axis_column(*ty, i, recs));
    }
    push_status_columns(recs, &mut cols);
    for (m, c) in METRIC_COLUMNS.iter().enumerate() {
        cols.push(metric_column(c, m, recs)?);
    }
    Ok(RecordBatch::try_new(s.runs.clone(), cols)?)
}

/// `run_id`, `grid_index`, `shard`.
fn push_identity_columns(recs: &[&RunRecord], cols: &mut Vec<ArrayRef>) {
    let mut b = StringBuilder::new();
    recs.iter().for_each(|r| b.append_value(&r.run_id));
    cols.push(Arc::new(b.finish()));
    let ints = |f: &dyn Fn(&RunRecord) -> i64| -> ArrayRef {
        Arc::new(Int64Array::from_iter_values(recs.iter().map(|r| f(r))))
    };
    cols.push(ints(&|r| r.grid_index as i64));
    cols.push(ints(&|r| r.shard as i64));
}

/// Axis column `i` of type `ty` (a value of another type is null; integers widen to float).
fn axis_column(ty: AxisType, i: usize, recs: &[&RunRecord]) -> ArrayRef {
    match ty {
        AxisType::Int => {
            let mut b = Int64Builder::new();
            for r in recs {
                b.append_option(r.axes[i].as_integer());
            }
            Arc::new(b.finish())
        }
        AxisType::Float => {
            let mut b = Float64Builder::new();
            for r in recs {
                b.append_option(match &r.axes[i] {
                    toml::Value::Float(f) => Some(*f),
                    toml::Value::Integer(n) => Some(*n as f64),
                    _ => None,
                });
            }
            Arc::new(b.finish())
        }
        AxisType::Str => {
            let mut b = StringBuilder::new();
            for r in recs {
                b.append_option(r.axes[i].as_str());
            }
            Arc::new(b.finish())
        }
        AxisType::Bool => {
            let mut b = BooleanBuilder::new();
            for r in recs {
                b.append_option(r.axes[i].as_bool());
            }
            Arc::new(b.finish())
        }
    }
}

/// `status` (`ok` / `failed`), `error` (the failure message, null when ok) and `warnings`
/// (the run's warnings joined by `; `, empty when none).
fn push_status_columns(recs: &[&RunRecord], cols: &mut Vec<ArrayRef>) {
    let mut st = StringBuilder::new();
    let mut er = StringBuilder::new();
    let mut wa = StringBuilder::new();
    for r in recs {
        wa.append_value(r.warnings.join("; "));
        match &r.outcome {
            Ok(_) => {
                st.append_value("ok");
                er.append_null();
            }
            Err(e) => {
                st.append_value("failed");
                er.append_value(e);
            }
        }
    }
    cols.push(Arc::new(st.finish()));
    cols.push(Arc::new(er.finish()));
    cols.push(Arc::new(wa.finish()));
}

/// Fill builder `$b` with metric `$m` of every record: null for failed runs and null values,
/// `$append` for values of variant `$var`, a [`EncodeError::MetricType`] otherwise.
macro_rules! fill_metric {
    ($recs:expr, $c:expr, $m:expr, $b:ident, $var:ident, |$v:ident| $append:expr) => {{
        for r in $recs {
            match r.outcome.as_ref().ok().and_then(|o| o.metrics.get($m)) {
                None | Some(MValue::Null) => $b.append_null(),
                Some(MValue::$var($v)) => $append,
                Some(other) => {
                    return Err(EncodeError::MetricType {
                        grid_index: r.grid_index,
                        column: $c.name,
                        value: format!("{other:?}"),
                        expected: $c.ty.as_str(),
                    });
                }
            }
        }
        Arc::new($b.finish()) as ArrayRef
    }};
}

/// The column of metric `m` (definition `c`) over `recs`.
fn metric_column(c: &ColumnDef, m: usize, recs: &[&RunRecord]) -> Result<ArrayRef, EncodeError> {
    Ok(match c.ty {
        ColumnType::F64 => {
            let mut b = Float64Builder::with_capacity(recs.len());
            fill_metric!(recs, c, m, b, F64, |v| b.append_value(*v))
        }
        ColumnType::I64 => {
            let mut b = Int64Builder::with_capacity(recs.len());
            fill_metric!(recs, c, m, b, I64, |v| b.append_value(*v))
        }
        ColumnType::Str => {
            let mut b = StringBuilder::new();
            fill_metric!(recs, c, m, b, Str, |v| b.append_value(v))
        }
        ColumnType::Bool => {
            let mut b = BooleanBuilder::new();
            fill_metric!(recs, c, m, b, Bool, |v| b.append_value(*v))
        }
        ColumnType::ListF64 => {
            let mut b = list_builder();
            fill_metric!(recs, c, m, b, ListF64, |v| {
                b.values().append_slice(v);
                b.append(true);
            })
        }
    })
}

/// Encode the channel rows (spectra or time series) of `recs`.
pub fn encode_channels(
    s: &Schemas,
    kind: TableKind,
    recs: &[&RunRecord],
) -> Result<Option<RecordBatch>, EncodeError> {
    let chans = |o: &RunOutput| -> Vec<Channel> {
        match kind {
            TableKind::Spectra => o.spectra.clone(),
            _ => o.timeseries.clone(),
        }
    };
    let mut id = StringBuilder::new();
    let mut gi = Int64Builder::new();
    let mut ch = StringBuilder::new();
    let mut pl = Int64Builder::new();
    let mut un = StringBuilder::new();
    let (mut x, mut xo, mut v) = (list_builder(), list_builder(), list_builder());
    let mut rows = 0usize;
    for r in recs {
        let Ok(o) = &r.outcome else { continue };
        for c in chans(o) {
            id.append_value(&r.run_id);
            gi.append_value(r.grid_index as i64);
            ch.append_value(&c.name);
            pl.append_value(c.planet);
            un.append_value(c.unit);
            x.values().append_slice(&c.x);
            x.append(true);
            xo.values().append_slice(&c.x_orders);
            xo.append(true);
            v.values().append_slice(&c.values);
            v.append(true);
            rows += 1;
        }
    }
    if rows == 0 {
        return Ok(None);
    }
    let cols: Vec<ArrayRef> = vec![
        Arc::new(id.finish()),
        Arc::new(gi.finish()),
        Arc::new(ch.finish()),
        Arc::new(pl.finish()),
        Arc::new(un.finish()),
        Arc::new(x.finish()),
        Arc::new(xo.finish()),
        Arc::new(v.finish()),
    ];
    Ok(Some(RecordBatch::try_new(s.schema(kind).clone(), cols)?))
}

/// Encode a batch into Parquet bytes (ZSTD, footer metadata).
pub fn parquet_bytes(
    s: &Schemas,
    kind: TableKind,
    batches: &[RecordBatch],
    merged_from: &[String],
) -> Result<Vec<u8>, EncodeError> {
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(1)?))
        .set_dictionary_enabled(false)
        .set_key_value_metadata(Some(s.metadata(kind, merged_from)))
        .build();
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, s.schema(kind).clone(), Some(props))?;
    for b in batches {
        w.write(b)?;
    }
    w.close()?;
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schemas() -> Schemas {
        let m = Manifest {
            name: "t".into(),
            spec_hash: "h".into(),
            total: 2,
            batch_size: 2,
            shards: None,
            shard_count: None,
            schema_version: tables::TABLE_SCHEMA_VERSION,
            model_version: crate::MODEL_VERSION.into(),
            engine_version: env!("CARGO_PKG_VERSION").into(),
            timeseries: false,
            axes: vec![(
                "planets.count".into(),
                "planets__count".into(),
                "int64".into(),
                "1".into(),
            )],
            base_system: String::new(),
        };
        Schemas::from_manifest(&m).unwrap()
    }

    fn record(g: u64, metrics: Option<Vec<MValue>>) -> RunRecord {
        RunRecord {
            grid_index: g,
            run_id: format!("id{g}"),
            shard: 0,
            axes: vec![toml::Value::Integer(3)],
            outcome: metrics
                .map(|metrics| RunOutput {
                    metrics,
                    spectra: Vec::new(),
                    timeseries: Vec::new(),
                })
                .ok_or_else(|| "diverged".to_string()),
            warnings: if g == 0 {
                vec!["a".into(), "b".into()]
            } else {
                Vec::new()
            },
        }
    }

    #[test]
    fn runs_rows_encode_and_a_mistyped_metric_is_a_typed_error() {
        let s = schemas();
        let nulls = vec![MValue::Null; METRIC_COLUMNS.len()];
        let (ok, failed) = (record(0, Some(nulls.clone())), record(1, None));
        let b = encode_runs(&s, &[&ok, &failed]).unwrap();
        assert_eq!(b.num_rows(), 2);
        assert_eq!(b.num_columns(), s.runs.fields().len());
        let w = b
            .column_by_name("warnings")
            .unwrap()
            .as_any()
            .downcast_ref::<arrow::array::StringArray>()
            .unwrap()
            .clone();
        assert_eq!((w.value(0), w.value(1)), ("a; b", ""));
        assert_eq!(arrow::array::Array::null_count(&w), 0);
        assert!(
            !parquet_bytes(&s, TableKind::Runs, &[b], &[])
                .unwrap()
                .is_empty()
        );
        assert!(
            encode_channels(&s, TableKind::Spectra, &[&ok, &failed])
                .unwrap()
                .is_none()
        );
        let mut bad = nulls;
        let m = METRIC_COLUMNS
            .iter()
            .position(|c| c.ty == ColumnType::F64)
            .unwrap();
        bad[m] = MValue::Str("x".into());
        let e = encode_runs(&s, &[&record(7, Some(bad))]).unwrap_err();
        assert!(
            matches!(e, EncodeError::MetricType { grid_index: 7, column, expected: "float64", .. } if column == METRIC_COLUMNS[m].name),
            "{e}"
        );
        assert!(e.to_string().starts_with("run 7: metric `"), "{e}");
    }
}
