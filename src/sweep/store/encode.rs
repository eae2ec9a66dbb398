//! Encoding: the frozen schemas and footer metadata of a sweep's three tables ([`Schemas`]),
//! [`RunRecord`]s as Arrow record batches (one runs row per record, one channel row per
//! spectrum or time series), and a table's batches as Parquet bytes (ZSTD level 1, no
//! dictionary, the `gearsweep.*` footer keys of docs/DATASET.md).

use std::sync::Arc;

use arrow::array::{
    ArrayRef, BooleanBuilder, Float64Builder, Int64Array, Int64Builder, ListBuilder, RecordBatch,
    StringBuilder, TimestampMicrosecondArray,
};
use arrow::datatypes::SchemaRef;
use parquet::arrow::ArrowWriter;
use parquet::basic::{ColumnOrder, Compression, ZstdLevel};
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
    push_chain_columns(recs, &mut cols);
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

/// `status` (`ok` / `failed`), `error` (the failure message, null when ok), `warnings` (the
/// run's warnings joined by `; `, empty when none) and `finished_at`.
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
    let at = TimestampMicrosecondArray::from_iter_values(recs.iter().map(|r| r.finished_at_us));
    cols.push(Arc::new(at.with_timezone("UTC")));
}

/// The continuation columns (`tables::runs_chain`): null for a record without a chain.
fn push_chain_columns(recs: &[&RunRecord], cols: &mut Vec<ArrayRef>) {
    let (mut branch, mut pos) = (Int64Builder::new(), Int64Builder::new());
    let (mut dir, mut pred) = (StringBuilder::new(), StringBuilder::new());
    let mut change = Float64Builder::new();
    let mut end = list_builder();
    for r in recs {
        let c = r.chain.as_ref();
        branch.append_option(c.map(|c| c.branch as i64));
        dir.append_option(c.map(|c| c.direction));
        pos.append_option(c.map(|c| c.position as i64));
        pred.append_option(c.and_then(|c| c.predecessor.as_deref()));
        change.append_option(c.and_then(|c| c.state_change));
        match c.and_then(|c| c.end_state.as_ref()) {
            Some(v) => {
                end.values().append_slice(v);
                end.append(true);
            }
            None => end.append_null(),
        }
    }
    cols.push(Arc::new(branch.finish()));
    cols.push(Arc::new(dir.finish()));
    cols.push(Arc::new(pos.finish()));
    cols.push(Arc::new(pred.finish()));
    cols.push(Arc::new(change.finish()));
    cols.push(Arc::new(end.finish()));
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
    let meta = w.close()?;
    let orders = meta
        .file_metadata()
        .column_orders()
        .cloned()
        .unwrap_or_default();
    type_defined_float_orders(&mut buf, &orders)?;
    Ok(buf)
}

/// Thrift compact bytes of one `ColumnOrder` union element: field 1 (`TYPE_ORDER`) or field 2
/// (`IEEE_754_TOTAL_ORDER`), an empty struct, the union's stop byte.
const TYPE_ORDER_BYTES: [u8; 3] = [0x1C, 0x00, 0x00];
const IEEE_754_ORDER_BYTES: [u8; 3] = [0x2C, 0x00, 0x00];

/// Declare the float columns' statistics in `TYPE_DEFINED_ORDER` instead of
/// `IEEE_754_TOTAL_ORDER`, in place in the footer of the Parquet file `buf`.
///
/// Why: parquet-rs 60 marks every FLOAT/DOUBLE column with the `IEEE_754_TOTAL_ORDER` column
/// order (Parquet format 2.12) and writes its statistics only to `min_value`/`max_value`
/// (the deprecated `min`/`max` only for signed sort orders). A reader that does not know that
/// union member (Arrow C++ through pyarrow 26) takes the column order as undefined, reads
/// the deprecated `min`/`max`, finds none and reports `has_min_max: False`: no row group or
/// file is pruned by a float predicate. Under the type-defined order a DOUBLE is compared as
/// a signed float with NaN left out of the statistics, which is what the writer computed
/// (NaN skipped; its total order puts −0.0 below +0.0, as the type-defined rules ask of
/// writers), so the statistics stay exact and every reader uses them.
///
/// Both union members encode to three bytes, so the footer keeps its length and every offset
/// in it; `column_orders` is the last field the writer emits (no encryption), so its bytes end
/// right before the footer's stop byte. A layout other than that expected is an error, not a
/// silent no-op (a test reads the orders back).
fn type_defined_float_orders(buf: &mut [u8], orders: &[ColumnOrder]) -> Result<(), EncodeError> {
    let bad = |why: &str| {
        EncodeError::Parquet(parquet::errors::ParquetError::General(format!(
            "footer column orders: {why}"
        )))
    };
    if !orders.contains(&ColumnOrder::IEEE_754_TOTAL_ORDER) {
        return Ok(());
    }
    let n = buf.len();
    if n < 12 || &buf[n - 4..] != b"PAR1" {
        return Err(bad("no Parquet footer"));
    }
    let footer_len = u32::from_le_bytes(buf[n - 8..n - 4].try_into().expect("4 bytes")) as usize;
    let end = (n - 8).checked_sub(1).ok_or_else(|| bad("empty footer"))?;
    if footer_len > n - 8 || buf[end] != 0x00 {
        return Err(bad("footer does not end in a stop byte"));
    }
    let elems = 3 * orders.len();
    let start = end
        .checked_sub(elems)
        .ok_or_else(|| bad("footer too short"))?;
    for (i, o) in orders.iter().enumerate() {
        let at = start + 3 * i;
        let want = match o {
            ColumnOrder::IEEE_754_TOTAL_ORDER => IEEE_754_ORDER_BYTES,
            ColumnOrder::TYPE_DEFINED_ORDER(_) => TYPE_ORDER_BYTES,
            _ => return Err(bad("a column order other than type-defined or IEEE 754")),
        };
        if buf[at..at + 3] != want {
            return Err(bad("unexpected bytes where the orders should be"));
        }
    }
    for (i, o) in orders.iter().enumerate() {
        if *o == ColumnOrder::IEEE_754_TOTAL_ORDER {
            let at = start + 3 * i;
            buf[at..at + 3].copy_from_slice(&TYPE_ORDER_BYTES);
        }
    }
    Ok(())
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
            chain_runs: None,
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
            finished_at_us: 1_700_000_000_000_000,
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
            chain: None,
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

    /// The float columns of a written part declare the type-defined order and keep their
    /// statistics (the footer patch of `type_defined_float_orders` parses back).
    #[test]
    fn float_columns_are_written_in_the_type_defined_order_with_statistics() {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let s = schemas();
        let mut metrics = vec![MValue::Null; METRIC_COLUMNS.len()];
        let m = METRIC_COLUMNS
            .iter()
            .position(|c| c.ty == ColumnType::F64)
            .unwrap();
        metrics[m] = MValue::F64(-2.5);
        let mut hi = metrics.clone();
        hi[m] = MValue::F64(8000.5);
        let (a, b) = (record(0, Some(metrics)), record(1, Some(hi)));
        let batch = encode_runs(&s, &[&a, &b]).unwrap();
        let bytes = parquet_bytes(&s, TableKind::Runs, &[batch], &[]).unwrap();
        let mut f = tempfile::tempfile().unwrap();
        std::io::Write::write_all(&mut f, &bytes).unwrap();
        let r = SerializedFileReader::new(f).unwrap();
        let md = r.metadata();
        let orders = md.file_metadata().column_orders().unwrap();
        assert!(
            !orders.contains(&ColumnOrder::IEEE_754_TOTAL_ORDER),
            "{orders:?}"
        );
        let leaf = md
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .position(|c| c.name() == METRIC_COLUMNS[m].name)
            .unwrap();
        assert_eq!(
            orders[leaf],
            ColumnOrder::TYPE_DEFINED_ORDER(parquet::basic::SortOrder::SIGNED)
        );
        let st = md.row_group(0).column(leaf).statistics().unwrap();
        match st {
            parquet::file::statistics::Statistics::Double(v) => {
                assert_eq!((v.min_opt(), v.max_opt()), (Some(&-2.5), Some(&8000.5)));
            }
            other => panic!("{other:?}"),
        }
    }
}
