//! The three dataset tables: their columns, Arrow schemas and the `schemas/*.v2.json` files.
//!
//! Owns: the fixed columns of `runs`, `spectra` and `timeseries` (name, type, unit, meaning),
//! the Arrow schema of each table for one sweep (the runs table adds one column per varied key
//! and one per [`METRIC_COLUMNS`] entry; frozen per sweep), the units map written into every
//! part's footer, and the JSON documents `gearsweep schema runs|spectra|timeseries` prints and
//! a test keeps equal to `schemas/`.

use std::sync::Arc;

use arrow::datatypes::{DataType, Field, Schema, SchemaRef, TimeUnit};

use crate::post::record::{ColumnType, METRIC_COLUMNS};
use crate::sweep::plan::{AxisColumn, AxisType};

/// Version of the dataset tables (`schemas/<table>.v2.json`); a change of columns is v3.
pub const TABLE_SCHEMA_VERSION: u32 = 2;

/// Unit of a column that is not a quantity (identifiers, names, messages).
pub const NO_UNIT: &str = "-";

/// Arrow field metadata key of a column's unit.
pub const UNIT_KEY: &str = "unit";

/// Runs columns whose values depend on the execution (which shard, how long, when), not on the
/// run's parameters: two computations of the same run differ only there.
pub const EXECUTION_COLUMNS: [&str; 3] = ["shard", "wall_time_s", "finished_at"];

/// Type name of the `finished_at` column (Arrow `timestamp[us, tz=UTC]`).
pub const TIMESTAMP: &str = "timestamp[us, UTC]";

/// Which table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// One row per run.
    Runs,
    /// One row per (run, spectrum channel).
    Spectra,
    /// One row per (run, time-series channel).
    Timeseries,
}

impl TableKind {
    /// Folder (and schema) name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Runs => "runs",
            Self::Spectra => "spectra",
            Self::Timeseries => "timeseries",
        }
    }

    /// All tables, runs last (the commit order: a run is done iff its runs row is committed).
    pub const COMMIT_ORDER: [TableKind; 3] = [Self::Spectra, Self::Timeseries, Self::Runs];

    /// Parse a table name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "runs" => Some(Self::Runs),
            "spectra" => Some(Self::Spectra),
            "timeseries" => Some(Self::Timeseries),
            _ => None,
        }
    }
}

/// A documented column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DocColumn {
    /// Name.
    pub name: String,
    /// Type (`string`, `int64`, `float64`, `bool`, `list<float64>`).
    pub ty: String,
    /// Unit (`1` dimensionless, [`NO_UNIT`] for a column that is not a quantity).
    pub unit: String,
    /// Meaning.
    pub description: String,
    /// Whether the column may hold nulls.
    pub nullable: bool,
}

fn doc(name: &str, ty: &str, unit: &str, description: &str, nullable: bool) -> DocColumn {
    DocColumn {
        name: name.into(),
        ty: ty.into(),
        unit: unit.into(),
        description: description.into(),
        nullable,
    }
}

/// Leading columns of the runs table (before the axis columns).
pub fn runs_head() -> Vec<DocColumn> {
    vec![
        doc(
            "run_id",
            "string",
            NO_UNIT,
            "hex blake3 of the canonical parameters of the run and the model version (identity; not the grid position)",
            false,
        ),
        doc(
            "grid_index",
            "int64",
            "1",
            "global index of the run in the sweep's mixed-radix product (0-based)",
            false,
        ),
        doc(
            "shard",
            "int64",
            "1",
            "shard that computed the row (depends on the shard split, not on the physics)",
            false,
        ),
    ]
}

/// Columns between the axis columns and the metrics.
pub fn runs_status() -> Vec<DocColumn> {
    vec![
        doc("status", "string", NO_UNIT, "`ok` or `failed`", false),
        doc(
            "error",
            "string",
            NO_UNIT,
            "why the run failed (null when ok)",
            true,
        ),
        doc(
            "warnings",
            "string",
            NO_UNIT,
            "plausibility warnings of the run's system, `; `-separated (empty when none): valid values far outside what the model was built for (docs/SWEEPS.md)",
            false,
        ),
        doc(
            "finished_at",
            TIMESTAMP,
            "us",
            "when the run finished computing (UTC, microseconds since 1970-01-01; depends on the execution, like shard and wall_time_s)",
            false,
        ),
    ]
}

/// Continuation columns (after the status columns): where a run sits in its chain, what it
/// started from, and the end state its successor starts from; null for a sweep without
/// `[continuation]`.
pub fn runs_chain() -> Vec<DocColumn> {
    vec![
        doc(
            "branch",
            "int64",
            "1",
            "continuation chain of the run (0-based; its runs are grid_index branch·L .. branch·L + L − 1 for L values of the continuation axis); null without [continuation]",
            true,
        ),
        doc(
            "direction",
            "string",
            NO_UNIT,
            "`up` (ascending values of the continuation axis) or `down`; null without [continuation]",
            true,
        ),
        doc(
            "chain_position",
            "int64",
            "1",
            "position of the run in its chain (0 = first run, started like an independent run); null without [continuation]",
            true,
        ),
        doc(
            "predecessor_run_id",
            "string",
            NO_UNIT,
            "run_id of the chain predecessor whose end state this run started from; null for a first run, without [continuation], or when the predecessor failed (the run then started like an independent run)",
            true,
        ),
        doc(
            "state_change",
            "float64",
            "1",
            "relative change of the carrier-frame state from the run's start (its predecessor's end state) to its own end state, ‖s_end − s_start‖ / ‖s_end − s_static‖ (docs/SWEEPS.md, \"Continuation\"); null without a predecessor state",
            true,
        ),
        doc(
            "end_state",
            "list<float64>",
            "m | m/rad",
            "end state the successor starts from: carrier-frame displacements q (m; ring modes rotated back to the carrier position of t = 0) then their derivatives per mesh phase dq/dθ (m/rad, θ = 2π f_mesh t), at an integer number of mesh cycles; null without [continuation] or for a failed run",
            true,
        ),
    ]
}

/// Columns of the spectra or time-series table: the shared identity and channel columns, then
/// the table's three list columns; each (name, type, unit, meaning), none nullable.
pub fn channel_columns(kind: TableKind) -> Vec<DocColumn> {
    type Row = (&'static str, &'static str, &'static str, &'static str);
    const SHARED: [Row; 5] = [
        (
            "run_id",
            "string",
            NO_UNIT,
            "run identity (joins with runs.run_id)",
        ),
        (
            "grid_index",
            "int64",
            "1",
            "global run index (joins with runs.grid_index)",
        ),
        (
            "channel",
            "string",
            NO_UNIT,
            "channel name, e.g. rel_acc_sun, force_ring, rim_disp",
        ),
        (
            "planet",
            "int64",
            "1",
            "planet index (0-based) of a per-planet channel, -1 otherwise",
        ),
        (
            "unit",
            "string",
            NO_UNIT,
            "SI unit of the amplitudes / values",
        ),
    ];
    const SPECTRA: [Row; 3] = [
        (
            "frequency_hz",
            "list<float64>",
            "Hz",
            "frequency of each spectral line",
        ),
        (
            "order",
            "list<float64>",
            "1",
            "frequency in carrier orders f / f_carrier",
        ),
        (
            "amplitude",
            "list<float64>",
            "see `unit`",
            "one-sided amplitude of each line",
        ),
    ];
    const TIMESERIES: [Row; 3] = [
        (
            "time_s",
            "list<float64>",
            "s",
            "sample times over the steady window",
        ),
        (
            "revolutions",
            "list<float64>",
            "1",
            "sample times in carrier revolutions",
        ),
        ("value", "list<float64>", "see `unit`", "samples"),
    ];
    let own = match kind {
        TableKind::Spectra => &SPECTRA,
        TableKind::Timeseries => &TIMESERIES,
        TableKind::Runs => unreachable!("runs has no channel columns"),
    };
    SHARED
        .iter()
        .chain(own)
        .map(|&(name, ty, unit, meaning)| doc(name, ty, unit, meaning, false))
        .collect()
}

/// Documentation of one axis column of this sweep.
pub fn axis_doc(c: &AxisColumn) -> DocColumn {
    doc(
        &c.column,
        c.ty.as_str(),
        c.unit,
        &format!("varied system parameter `{}`", c.key),
        false,
    )
}

/// The metric columns, from [`METRIC_COLUMNS`].
pub fn metric_docs() -> Vec<DocColumn> {
    METRIC_COLUMNS
        .iter()
        .map(|c| doc(c.name, c.ty.as_str(), c.unit, c.description, true))
        .collect()
}

/// Every column of the runs table of a sweep with these axis columns.
pub fn runs_columns(axes: &[AxisColumn]) -> Vec<DocColumn> {
    let mut v = runs_head();
    v.extend(axes.iter().map(axis_doc));
    v.extend(runs_status());
    v.extend(runs_chain());
    v.extend(metric_docs());
    v
}

fn arrow_type(ty: &str) -> DataType {
    match ty {
        "string" => DataType::Utf8,
        "int64" => DataType::Int64,
        "float64" => DataType::Float64,
        "bool" => DataType::Boolean,
        "list<float64>" => DataType::List(Arc::new(Field::new_list_field(DataType::Float64, true))),
        TIMESTAMP => DataType::Timestamp(TimeUnit::Microsecond, Some("UTC".into())),
        other => unreachable!("unknown column type {other}"),
    }
}

/// Arrow type of a metric column.
pub fn metric_type(ty: ColumnType) -> DataType {
    arrow_type(ty.as_str())
}

/// Arrow type of an axis column.
pub fn axis_type(ty: AxisType) -> DataType {
    arrow_type(ty.as_str())
}

/// Arrow schema of documented columns, each field with its unit as metadata [`UNIT_KEY`].
pub fn arrow_schema(cols: &[DocColumn]) -> SchemaRef {
    Arc::new(Schema::new(
        cols.iter()
            .map(|c| {
                Field::new(&c.name, arrow_type(&c.ty), c.nullable).with_metadata(
                    std::collections::HashMap::from([(UNIT_KEY.to_string(), c.unit.clone())]),
                )
            })
            .collect::<Vec<_>>(),
    ))
}

/// Column → unit, as JSON (footer key `gearsweep.units`).
pub fn units_json(cols: &[DocColumn]) -> String {
    let m: serde_json::Map<String, serde_json::Value> = cols
        .iter()
        .map(|c| (c.name.clone(), serde_json::Value::String(c.unit.clone())))
        .collect();
    serde_json::to_string(&m).expect("a map serialises")
}

fn col_json(c: &DocColumn) -> serde_json::Value {
    serde_json::json!({
        "name": c.name, "type": c.ty, "unit": c.unit, "nullable": c.nullable, "description": c.description
    })
}

/// The JSON document of a table's schema, as stored in `schemas/<table>.v2.json`.
pub fn table_schema_json(kind: TableKind) -> String {
    let v = match kind {
        TableKind::Runs => serde_json::json!({
            "$id": format!("https://gearsweep.invalid/schemas/runs.v{TABLE_SCHEMA_VERSION}.json"),
            "table": "runs",
            "version": TABLE_SCHEMA_VERSION,
            "description": "One row per run of a sweep (OUT/runs/part-*.parquet). Columns in this order: the head columns, one column per varied key, the status columns, the continuation columns, the metric columns. Parquet, ZSTD, signed integers; footer key-value metadata gearsweep.schema_version, gearsweep.spec_hash, gearsweep.engine_version, gearsweep.units (JSON map column -> unit); every Arrow field carries its unit as field metadata `unit` (`1` dimensionless, `-` not a quantity). Column names of quantities end in their unit (`_m`, `_n`, `_hz`, `_s`, `_nm` for N m, `_m_s2` for m/s^2, `_rpm`, ...).",
            "head": runs_head().iter().map(col_json).collect::<Vec<_>>(),
            "axes": {
                "name": "<system key path with `.` replaced by `__` and `[i]` by `__i`>, e.g. operating__sun_speed_rpm",
                "type": "int64 | float64 | string | bool: int64 when every value of the axis is an integer, float64 when any is a float (random keys are float64)",
                "unit": "from the key's suffix: _rpm rpm, _mm mm, _um um, _deg deg, _kw kW, _nm N m, _n_per_m N/m, _gpa GPa, _kg kg, _kg_m2 kg m^2, _kg_m3 kg/m^3; otherwise 1",
                "nullable": false,
                "description": "value of the varied system parameter in this run"
            },
            "status": runs_status().iter().map(col_json).collect::<Vec<_>>(),
            "continuation": runs_chain().iter().map(col_json).collect::<Vec<_>>(),
            "metrics": metric_docs().iter().map(col_json).collect::<Vec<_>>(),
        }),
        k => serde_json::json!({
            "$id": format!("https://gearsweep.invalid/schemas/{}.v{TABLE_SCHEMA_VERSION}.json", k.as_str()),
            "table": k.as_str(),
            "version": TABLE_SCHEMA_VERSION,
            "description": format!("One row per (run, channel) of a sweep (OUT/{}/part-*.parquet); a part has the same file name as the runs part of its runs. Parquet, ZSTD, signed integers; the same footer metadata as runs.", k.as_str()),
            "columns": channel_columns(k).iter().map(col_json).collect::<Vec<_>>(),
        }),
    };
    serde_json::to_string_pretty(&v).expect("a JSON value serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The name of every metric that is a quantity ends in its unit, so a reader never needs
    /// the schema to know it (the suffixes of the system file: `_m`, `_hz`, `_nm`, …).
    #[test]
    fn quantity_columns_name_their_unit() {
        let suffix = |unit: &str| -> Option<&str> {
            Some(match unit {
                "1" | NO_UNIT => return None,
                "m" => "_m",
                "N" => "_n",
                "N m" => "_nm",
                "Hz" => "_hz",
                "s" => "_s",
                "m/s^2" => "_m_s2",
                "rpm" => "_rpm",
                "N/mm" => "_n_per_mm",
                "mesh cycles" => "_cycles",
                other => panic!("unit `{other}` has no suffix rule"),
            })
        };
        for c in METRIC_COLUMNS {
            if let Some(sfx) = suffix(c.unit) {
                assert!(
                    c.name.ends_with(sfx),
                    "{} ({}) should end in {sfx}",
                    c.name,
                    c.unit
                );
            }
        }
    }

    #[test]
    fn every_field_carries_its_unit() {
        let cols = runs_columns(&[]);
        let schema = arrow_schema(&cols);
        for (f, c) in schema.fields().iter().zip(&cols) {
            assert!(!c.unit.is_empty(), "{}", c.name);
            assert_eq!(f.metadata().get(UNIT_KEY), Some(&c.unit), "{}", c.name);
        }
        for c in EXECUTION_COLUMNS {
            assert!(cols.iter().any(|d| d.name == c), "{c}");
        }
    }
}
