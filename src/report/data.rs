//! Reading a dataset for the report: the manifest, the committed runs rows (each grid index
//! once, from the parts [`store::scan`] lists as live) and the spectra / time-series rows of one
//! run (from the part of the same name as the run's runs part, docs/SWEEPS.md §3–4).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow::array::{
    Array, BooleanArray, Float64Array, Int64Array, ListArray, StringArray,
    TimestampMicrosecondArray,
};
use arrow::datatypes::{DataType, Field};

use crate::sweep::store::{self, Layout, Manifest};
use crate::sweep::tables::TableKind;

use super::ReportError;

/// One cell of a runs row.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// float64.
    F64(f64),
    /// int64.
    I64(i64),
    /// string.
    Str(String),
    /// bool.
    Bool(bool),
    /// list<float64>.
    List(Vec<f64>),
    /// null.
    Null,
}

impl Cell {
    /// The cell as a float (integers converted; `None` for null, strings, lists).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::F64(v) => Some(*v),
            Self::I64(v) => Some(*v as f64),
            _ => None,
        }
    }

    /// The cell as text for labels and keys.
    pub fn label(&self) -> String {
        match self {
            Self::F64(v) => format!("{v}"),
            Self::I64(v) => v.to_string(),
            Self::Str(s) => s.clone(),
            Self::Bool(b) => b.to_string(),
            Self::List(l) => format!("{l:?}"),
            Self::Null => "null".into(),
        }
    }

    /// The cell as a TOML value (for re-applying an axis value to a system table).
    pub fn to_toml(&self) -> Option<toml::Value> {
        Some(match self {
            Self::F64(v) => toml::Value::Float(*v),
            Self::I64(v) => toml::Value::Integer(*v),
            Self::Str(s) => toml::Value::String(s.clone()),
            Self::Bool(b) => toml::Value::Boolean(*b),
            Self::List(_) | Self::Null => return None,
        })
    }
}

/// One runs row.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// `run_id`.
    pub run_id: String,
    /// `grid_index`.
    pub grid_index: i64,
    /// `status` is `ok`.
    pub ok: bool,
    /// Every column by name.
    pub cells: BTreeMap<String, Cell>,
    /// File name of the runs part holding the row (its spectra / time series are in the
    /// same-named parts of those tables).
    pub part: String,
}

impl RunRow {
    /// A float column (`None` when null or absent).
    pub fn f64(&self, col: &str) -> Option<f64> {
        self.cells.get(col).and_then(Cell::as_f64)
    }
}

/// One spectra or time-series row.
#[derive(Debug, Clone)]
pub struct ChannelRow {
    /// Channel name.
    pub channel: String,
    /// Planet (−1 if not per planet).
    pub planet: i64,
    /// Unit of `values`.
    pub unit: String,
    /// Abscissa: `frequency_hz` or `time_s`.
    pub x: Vec<f64>,
    /// Abscissa in carrier orders / revolutions.
    pub x_orders: Vec<f64>,
    /// `amplitude` or `value`.
    pub values: Vec<f64>,
}

/// An opened dataset.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Folder.
    pub root: PathBuf,
    /// `sweep.json`.
    pub manifest: Manifest,
    /// Text of the frozen `sweep.toml`.
    pub frozen_spec: String,
    /// Base system (manifest `base_system`, `[set]` applied) as a TOML table.
    pub base: toml::Table,
    /// Committed runs, ascending in grid index, each once.
    pub runs: Vec<RunRow>,
}

fn not_dataset(root: &Path, why: impl std::fmt::Display) -> ReportError {
    ReportError::NotADataset {
        path: root.display().to_string(),
        why: why.to_string(),
    }
}

impl Dataset {
    /// Open `root`: manifest, frozen spec, base system and every committed runs row.
    pub fn open(root: &Path) -> Result<Self, ReportError> {
        if !root.is_dir() {
            return Err(not_dataset(root, "no such folder"));
        }
        let layout = Layout::new(root);
        let manifest = Manifest::read(&layout).map_err(|e| not_dataset(root, e))?;
        let frozen_path = root.join("sweep.toml");
        let frozen_spec = std::fs::read_to_string(&frozen_path).map_err(|e| {
            not_dataset(
                root,
                format!(
                    "{}: cannot read the frozen spec: {e}",
                    frozen_path.display()
                ),
            )
        })?;
        let runs_dir = layout.table(TableKind::Runs);
        if !runs_dir.is_dir() {
            return Err(not_dataset(
                root,
                format!("{} is missing", runs_dir.display()),
            ));
        }
        let base: toml::Table = manifest.base_system.parse().map_err(|e| {
            not_dataset(
                root,
                format!("{}: `base_system`: {e}", layout.manifest().display()),
            )
        })?;
        let scan =
            store::scan(&layout, manifest.total, &manifest.spec_hash, false).map_err(|e| {
                ReportError::Read {
                    path: runs_dir.display().to_string(),
                    msg: e.to_string(),
                }
            })?;
        let context = context_cells(&base, &manifest);
        let mut by_index: BTreeMap<i64, RunRow> = BTreeMap::new();
        for p in &scan.parts {
            let path = runs_dir.join(&p.name);
            for mut row in read_runs_part(&path)? {
                for (col, cell) in &context {
                    row.cells.entry(col.clone()).or_insert_with(|| cell.clone());
                }
                by_index.entry(row.grid_index).or_insert(RunRow {
                    part: p.name.clone(),
                    ..row
                });
            }
        }
        Ok(Self {
            root: root.to_path_buf(),
            manifest,
            frozen_spec,
            base,
            runs: by_index.into_values().collect(),
        })
    }

    /// Axis column names (`planets__count`, …), in plan order.
    pub fn axis_columns(&self) -> Vec<String> {
        self.manifest.axes.iter().map(|a| a.1.clone()).collect()
    }

    /// Key path of an axis column.
    pub fn axis_key(&self, column: &str) -> Option<&str> {
        self.manifest
            .axes
            .iter()
            .find(|a| a.1 == column)
            .map(|a| a.0.as_str())
    }

    /// The ring model of a run: its `ring__model` axis value, else the base system's
    /// `ring.model` (default `rigid`, docs/RING.md §1.1).
    pub fn ring_model(&self, r: &RunRow) -> String {
        if let Some(Cell::Str(s)) = r.cells.get("ring__model") {
            return s.clone();
        }
        self.base
            .get("ring")
            .and_then(|t| t.get("model"))
            .and_then(|v| v.as_str())
            .unwrap_or("rigid")
            .to_string()
    }

    /// Whether the sweep samples random axes (a tolerance study): its frozen spec has a
    /// `[random]` table.
    pub fn is_random(&self) -> bool {
        let body: String = self
            .frozen_spec
            .lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        body.parse::<toml::Table>()
            .map(|t| t.contains_key("random"))
            .unwrap_or(false)
    }

    /// The spectra (`TableKind::Spectra`) or time-series rows of one run.
    pub fn channels(&self, kind: TableKind, run: &RunRow) -> Result<Vec<ChannelRow>, ReportError> {
        let path = self.root.join(kind.as_str()).join(&run.part);
        if !path.exists() {
            return Ok(Vec::new());
        }
        let (batches, _) = store::read_part(&path).map_err(|msg| ReportError::Read {
            path: path.display().to_string(),
            msg,
        })?;
        let (xn, on, vn) = match kind {
            TableKind::Timeseries => ("time_s", "revolutions", "value"),
            _ => ("frequency_hz", "order", "amplitude"),
        };
        let mut out = Vec::new();
        for b in &batches {
            let col = |n: &str| {
                b.column_by_name(n).ok_or_else(|| ReportError::Read {
                    path: path.display().to_string(),
                    msg: format!("column `{n}` missing"),
                })
            };
            let bad = |n: &str| ReportError::Read {
                path: path.display().to_string(),
                msg: format!("column `{n}` has an unexpected type"),
            };
            let ids = col("run_id")?
                .as_any()
                .downcast_ref::<StringArray>()
                .ok_or_else(|| bad("run_id"))?;
            let ch = col("channel")?
                .as_any()
                .downcast_ref::<StringArray>()
                .ok_or_else(|| bad("channel"))?;
            let pl = col("planet")?
                .as_any()
                .downcast_ref::<Int64Array>()
                .ok_or_else(|| bad("planet"))?;
            let un = col("unit")?
                .as_any()
                .downcast_ref::<StringArray>()
                .ok_or_else(|| bad("unit"))?;
            let lists = |n: &str| -> Result<&ListArray, ReportError> {
                col(n)?
                    .as_any()
                    .downcast_ref::<ListArray>()
                    .ok_or_else(|| bad(n))
            };
            let (x, o, v) = (lists(xn)?, lists(on)?, lists(vn)?);
            for i in 0..b.num_rows() {
                if ids.value(i) != run.run_id {
                    continue;
                }
                out.push(ChannelRow {
                    channel: ch.value(i).to_string(),
                    planet: pl.value(i),
                    unit: un.value(i).to_string(),
                    x: list_at(x, i),
                    x_orders: list_at(o, i),
                    values: list_at(v, i),
                });
            }
        }
        Ok(out)
    }
}

/// System parameters the report reads for every run whether or not the sweep varies them.
pub const CONTEXT_KEYS: [&str; 2] = ["operating.sun_speed_rpm", "planets.count"];

/// The cells of the [`CONTEXT_KEYS`] the sweep does not vary: their base-system values under
/// their axis column names (`operating__sun_speed_rpm`, `planets__count`), so that every run
/// row has them (the runs table holds a parameter once: as an axis column when varied).
fn context_cells(base: &toml::Table, manifest: &Manifest) -> Vec<(String, Cell)> {
    CONTEXT_KEYS
        .iter()
        .filter(|k| !manifest.axes.iter().any(|a| a.0 == **k))
        .filter_map(|k| {
            let v = crate::sweep::keypath::get(base, k).ok().flatten()?;
            let cell = match v {
                toml::Value::Integer(n) => Cell::I64(*n),
                toml::Value::Float(f) => Cell::F64(*f),
                _ => return None,
            };
            Some((crate::sweep::plan::column_name(k), cell))
        })
        .collect()
}

fn list_at(a: &ListArray, i: usize) -> Vec<f64> {
    if a.is_null(i) {
        return Vec::new();
    }
    let v = a.value(i);
    v.as_any()
        .downcast_ref::<Float64Array>()
        .map(|f| f.values().to_vec())
        .unwrap_or_default()
}

fn read_runs_part(path: &Path) -> Result<Vec<RunRow>, ReportError> {
    let (batches, _) = store::read_part(path).map_err(|msg| ReportError::Read {
        path: path.display().to_string(),
        msg,
    })?;
    let mut out = Vec::new();
    for b in &batches {
        let schema = b.schema();
        for i in 0..b.num_rows() {
            let mut cells = BTreeMap::new();
            for (f, c) in schema.fields().iter().zip(b.columns()) {
                let cell = if c.is_null(i) {
                    Cell::Null
                } else {
                    cell_at(path, f, c.as_ref(), i)?
                };
                cells.insert(f.name().clone(), cell);
            }
            out.push(run_row(path, cells)?);
        }
    }
    Ok(out)
}

/// The non-null cell of column `c` (field `f`) at row `i` of the part file `path`; an
/// unsupported column type is an error naming the column.
fn cell_at(path: &Path, f: &Field, c: &dyn Array, i: usize) -> Result<Cell, ReportError> {
    Ok(match f.data_type() {
        DataType::Float64 => Cell::F64(
            c.as_any()
                .downcast_ref::<Float64Array>()
                .expect("float64")
                .value(i),
        ),
        DataType::Int64 => Cell::I64(
            c.as_any()
                .downcast_ref::<Int64Array>()
                .expect("int64")
                .value(i),
        ),
        DataType::Utf8 => Cell::Str(
            c.as_any()
                .downcast_ref::<StringArray>()
                .expect("utf8")
                .value(i)
                .to_string(),
        ),
        DataType::Boolean => Cell::Bool(
            c.as_any()
                .downcast_ref::<BooleanArray>()
                .expect("bool")
                .value(i),
        ),
        DataType::Timestamp(_, _) => Cell::I64(
            c.as_any()
                .downcast_ref::<TimestampMicrosecondArray>()
                .map_or(0, |a| a.value(i)),
        ),
        DataType::List(_) => Cell::List(list_at(
            c.as_any().downcast_ref::<ListArray>().expect("list"),
            i,
        )),
        other => {
            return Err(ReportError::Read {
                path: path.display().to_string(),
                msg: format!("column `{}` has unsupported type {other}", f.name()),
            });
        }
    })
}

/// A run row from its cells (keyed by column name) read from the part file `path`: `run_id`
/// and `grid_index` are required, `ok` is `status == "ok"`.
fn run_row(path: &Path, cells: BTreeMap<String, Cell>) -> Result<RunRow, ReportError> {
    let run_id = match cells.get("run_id") {
        Some(Cell::Str(s)) => s.clone(),
        _ => {
            return Err(ReportError::Read {
                path: path.display().to_string(),
                msg: "column `run_id` missing".into(),
            });
        }
    };
    let grid_index = match cells.get("grid_index") {
        Some(Cell::I64(g)) => *g,
        _ => {
            return Err(ReportError::Read {
                path: path.display().to_string(),
                msg: "column `grid_index` missing".into(),
            });
        }
    };
    let ok = matches!(cells.get("status"), Some(Cell::Str(s)) if s == "ok");
    Ok(RunRow {
        run_id,
        grid_index,
        ok,
        cells,
        part: String::new(),
    })
}
