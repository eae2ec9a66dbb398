//! The dataset on disk: frozen spec, Parquet parts, the commit protocol, scan, quarantine,
//! compaction.
//!
//! Owns: the folder layout (`sweep.toml`, `sweep.json`, `runs/`, `spectra/`, `timeseries/`, and
//! beside them `.staging/`, `.status/`, `.quarantine/`), encoding [`RunRecord`]s as Arrow
//! record batches, writing a part durably (staging file, fsync, rename, fsync of the folder;
//! spectra and time-series parts before the runs part), and reading the committed state back
//! (which runs are done, which parts are damaged or orphaned). `inputs/` holds a copy of every
//! input file of the sweep (`inputs`).
//!
//! Part names are deterministic: `part-s{shard}-b{batch}-g{first}-{last}.parquet` from the
//! shard, the batch number (first grid index / batch size) and the first and last grid index
//! of its rows, so two processes running the same shard commit files of the same names and the
//! second rename atomically replaces the first (same rows, same values). No lock files.
//!
//! Files: `encode` (the tables' schemas and footers, record batches, Parquet bytes), `commit`
//! (part names, durable file placement, opening a dataset, committing a batch), `scan` (the
//! committed state: done and failed runs, quarantine, orphans), `compact` (merging small parts),
//! `states` (a committed run's end state, where a resumed continuation chain starts).

mod checksum;
mod commit;
mod compact;
mod encode;
mod inputs;
mod scan;
mod states;

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use crate::post::record::RunOutput;
use crate::sweep::plan::Plan;
use crate::sweep::tables::{self, TableKind};

pub use checksum::{BatchRecord, PartSum, checksum_dir};
pub use commit::{
    commit_batch, commit_file, create_exclusive, open_dataset, parse_part_name, part_name,
};
pub use compact::{CompactReport, compact};
pub use encode::{EncodeError, Schemas, encode_channels, encode_runs, parquet_bytes};
pub use inputs::{
    FILE_KEYS, FrozenIndex, INPUTS_DIR, freeze_inputs, frozen_sweep_dir, input_sources,
    replan_frozen,
};
pub use scan::{
    Bits, Damage, ORPHAN_AGE, PartInfo, Problem, ScanOptions, ScanResult, Verify, read_part, scan,
    scan_with,
};
pub use states::read_end_state;

/// Errors of the store.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// Cause.
        source: io::Error,
    },
    /// Encoding a part (Arrow batch or Parquet bytes) failed.
    #[error("{path}: {source}")]
    Encode {
        /// Part name or path.
        path: String,
        /// Cause.
        source: EncodeError,
    },
    /// A committed part could not be read back (compaction).
    #[error("{path}: {msg}")]
    Read {
        /// Path.
        path: String,
        /// What the Parquet reader reported.
        msg: String,
    },
    /// The folder holds another sweep's dataset.
    #[error("{dir} belongs to sweep `{name}` (hash {hash}); use another --out")]
    WrongSweep {
        /// Folder.
        dir: String,
        /// Its sweep name.
        name: String,
        /// Its spec hash.
        hash: String,
    },
    /// A `run` whose layout (batch size, shard count) differs from the dataset's.
    #[error("{dir}: {what} is {this} here but {dataset} in the dataset (sweep.json); {how}")]
    LayoutMismatch {
        /// Folder.
        dir: String,
        /// What differs.
        what: String,
        /// The dataset's value.
        dataset: String,
        /// This run's value.
        this: String,
        /// How to proceed.
        how: String,
    },
    /// `--resume` without a dataset, or a folder that is not a dataset.
    #[error("{0}")]
    NotADataset(String),
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// One run's result as the store writes it.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Global run index.
    pub grid_index: u64,
    /// Run identity.
    pub run_id: String,
    /// Shard that computed it.
    pub shard: u64,
    /// When the run finished computing: microseconds since 1970-01-01 UTC (the `finished_at`
    /// column).
    pub finished_at_us: i64,
    /// Axis values, one per plan column.
    pub axes: Vec<toml::Value>,
    /// Output, or the failure message.
    pub outcome: Result<RunOutput, String>,
    /// Plausibility warnings of the run's system (`model::check::plausibility`, and the
    /// system's other non-fatal findings); empty when none.
    pub warnings: Vec<String>,
    /// The continuation columns (`None` for a sweep without `[continuation]`).
    pub chain: Option<ChainRecord>,
}

/// The continuation columns of a chained run (`tables::runs_chain`).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainRecord {
    /// Chain index (`branch`).
    pub branch: u64,
    /// `up` or `down`.
    pub direction: &'static str,
    /// Position in the chain.
    pub position: u64,
    /// Run id of the predecessor whose end state the run started from.
    pub predecessor: Option<String>,
    /// Relative state change from start to end (`state_change`).
    pub state_change: Option<f64>,
    /// End state (`end_state`; `None` for a failed run).
    pub end_state: Option<Vec<f64>>,
}

/// The folder of a dataset.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Root folder (`--out`).
    pub root: PathBuf,
}

impl Layout {
    /// A layout rooted at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }
    /// Folder of a table.
    pub fn table(&self, t: TableKind) -> PathBuf {
        self.root.join(t.as_str())
    }
    /// Staging folder.
    pub fn staging(&self) -> PathBuf {
        self.root.join(".staging")
    }
    /// Shard status folder.
    pub fn status(&self) -> PathBuf {
        self.root.join(".status")
    }
    /// Quarantine folder.
    pub fn quarantine(&self) -> PathBuf {
        self.root.join(".quarantine")
    }
    /// The manifest.
    pub fn manifest(&self) -> PathBuf {
        self.root.join("sweep.json")
    }
}

/// `DIR/sweep.json`: what the folder holds, written once when the dataset is created.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// Sweep name.
    pub name: String,
    /// Spec hash (hex blake3).
    pub spec_hash: String,
    /// Runs in the plan.
    pub total: u64,
    /// Runs per part.
    pub batch_size: u64,
    /// Shard count of the sweep file (`[output] shards`), if any.
    pub shards: Option<u64>,
    /// Shard count the dataset was created with (`--shard I/N`, `--shards N`; 1 without
    /// sharding): batch boundaries and part names follow from it and the batch size, so a
    /// `run` with another count is refused. Absent in manifests that predate the field (not
    /// checked then).
    #[serde(default)]
    pub shard_count: Option<u64>,
    /// Runs per continuation chain (the values of the continuation axis; `None` without
    /// `[continuation]`): a chained plan's runs form chains of this many consecutive global
    /// indices and shards hold whole chains, so `status` and `slurm --missing` count shards
    /// from it. Absent in manifests that predate the field (read as unchained).
    #[serde(default)]
    pub chain_runs: Option<u64>,
    /// Dataset schema version.
    pub schema_version: u32,
    /// Model version.
    pub model_version: String,
    /// Engine version that created the dataset.
    pub engine_version: String,
    /// Whether time series are recorded.
    pub timeseries: bool,
    /// Axis columns: (key path, column, type, unit).
    pub axes: Vec<(String, String, String, String)>,
    /// The resolved base system (with `[set]` applied) as TOML text, so the dataset is
    /// self-contained even when the sweep file names its system by a relative path.
    #[serde(default)]
    pub base_system: String,
}

impl Manifest {
    /// The manifest of a plan.
    pub fn of(plan: &Plan) -> Self {
        Self {
            name: plan.name().to_string(),
            spec_hash: plan.spec_hash().to_string(),
            total: plan.total(),
            batch_size: plan.output().batch_size,
            shards: plan.output().shards,
            shard_count: None,
            chain_runs: plan.chain().map(|c| c.len()),
            schema_version: tables::TABLE_SCHEMA_VERSION,
            model_version: crate::MODEL_VERSION.into(),
            engine_version: env!("CARGO_PKG_VERSION").into(),
            timeseries: plan.output().timeseries,
            axes: plan
                .columns()
                .iter()
                .map(|c| {
                    (
                        c.key.clone(),
                        c.column.clone(),
                        c.ty.as_str().into(),
                        c.unit.into(),
                    )
                })
                .collect(),
            base_system: toml::to_string(plan.base()).unwrap_or_default(),
        }
    }

    /// Read a dataset's manifest.
    pub fn read(layout: &Layout) -> Result<Self, StoreError> {
        let p = layout.manifest();
        let text = fs::read_to_string(&p).map_err(|e| {
            StoreError::NotADataset(format!(
                "{} is not a gearsweep dataset ({}: {e})",
                layout.root.display(),
                p.display()
            ))
        })?;
        serde_json::from_str(&text)
            .map_err(|e| StoreError::NotADataset(format!("{}: damaged manifest: {e}", p.display())))
    }
}

/// The current time as microseconds since 1970-01-01 UTC (for [`RunRecord::finished_at_us`]).
pub fn now_us() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_micros()).unwrap_or(i64::MAX))
}
