//! The validated sweep plan: base system, axes as a mixed-radix product, lazy index decoding.
//!
//! Owns: [`Plan::load`] / [`Plan::from_text`] / [`Plan::from_raw`], the one constructor that
//! turns a [`RawSweep`] into a plan (every plan-time check of the sweep file, each a
//! [`SpecError`] with file, line, key path and rule), the map global run index → parameter
//! assignment ([`Plan::assignment`], no run is materialised), the resolved system of a run
//! ([`Plan::resolve`]), shard ranges and the spec hash.
//!
//! The constructor does no I/O: the base system file and the files it names are read through
//! the caller's [`ReadFile`] ([`read_fs`] for the filesystem, which [`Plan::load`] passes).
//!
//! Steps of [`Plan::from_raw`], one file each: `base` (base system, `[set]`, validation),
//! `axes` (columns and digits of the product), then here the product size, the output options
//! and the spec hash; `index` decodes a global index, `shard` splits the index range.
//!
//! Order of the product: `[axes]` in file order, then each `[[zip]]` group (one axis), then the
//! random samples; the first varies slowest, the last fastest.

mod axes;
mod base;
mod chain;
mod index;
mod shard;
mod structures;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use toml::{Table, Value};

use crate::model::ring_fe::RingFeCache;
use crate::source::{SourceMap, SpecError};
use crate::sweep::identity;
use crate::sweep::spec::{self, RawOutput, RawSweep};

pub use axes::{AxisColumn, AxisType, Dim, Dist, Values, column_name, unit_of};
pub use base::raw_from_table;
pub use chain::{ChainPos, ChainSpec, DEFAULT_MAX_STATE_CHANGE, Direction};
pub use index::{Assignment, Resolved};
pub use shard::{MAX_SHARDS, check_shard_count, shard_of, shard_range};
pub use structures::{MAX_ENUMERATED, StructureCount};

/// Largest grid accepted without `--yes`.
pub const MAX_RUNS_WITHOUT_YES: u64 = 1_000_000_000;
/// Default runs per committed part.
pub const DEFAULT_BATCH_SIZE: u64 = 64;

/// Reads a file a plan needs, by its path: the base system file (the sweep's `system` path
/// joined to the sweep file's folder) and the files the base system names (ring modal table,
/// mesh tables; joined to [`Plan::files_dir`]). [`read_fs`] reads the filesystem; a test can
/// serve the texts from memory.
pub type ReadFile<'a> = dyn Fn(&Path) -> std::io::Result<String> + 'a;

/// Largest input file read (sweep file, system file, the tables a system names), bytes.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// The filesystem [`ReadFile`]: a regular file of at most [`MAX_INPUT_BYTES`], as UTF-8.
/// Devices, FIFOs and folders are refused before they are opened (reading `/dev/zero` or a
/// FIFO would never end). Absolute paths and `..` are allowed (a system may name a table
/// shared by several projects); the errors name the path and never quote the content.
pub fn read_fs(path: &Path) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a folder, device or FIFO)",
        ));
    }
    let too_big = || {
        Error::new(
            ErrorKind::InvalidData,
            format!("larger than the input limit of {MAX_INPUT_BYTES} bytes"),
        )
    };
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big());
    }
    String::from_utf8(bytes).map_err(|_| Error::new(ErrorKind::InvalidData, "not UTF-8 text"))
}

/// The reader [`crate::model::system::System::from_raw`] takes: a name as written in the
/// system, joined to `dir`, read through `read`; the error names the joined path.
fn files_reader<'a>(
    dir: &'a Path,
    read: &'a ReadFile<'a>,
) -> impl Fn(&str) -> Result<String, String> + 'a {
    move |name: &str| {
        let p = dir.join(name);
        read(&p).map_err(|e| format!("{}: {e}", p.display()))
    }
}

/// Output and execution options, validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputSpec {
    /// Record time series.
    pub timeseries: bool,
    /// Time-series decimation (≥ 1).
    pub decimation: usize,
    /// Runs per committed part.
    pub batch_size: u64,
    /// Shard count of the sweep file (for jobs that only get an index).
    pub shards: Option<u64>,
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct Plan {
    name: String,
    file: String,
    text: String,
    base: Table,
    columns: Vec<AxisColumn>,
    dims: Vec<Dim>,
    total: u64,
    output: OutputSpec,
    spec_hash: String,
    files_dir: PathBuf,
    /// The ring structures' FE results, shared by every run the plan resolves (and by its
    /// clones): each distinct structure is analysed once per process.
    ring_cache: Arc<RingFeCache>,
    chain: Option<ChainSpec>,
}

/// Locates errors of a sweep file.
struct Ctx<'a> {
    map: &'a SourceMap,
}

impl Ctx<'_> {
    fn err(&self, key: &str, rule: impl Into<String>) -> SpecError {
        self.map.error(key, rule)
    }
}

impl Plan {
    /// Read, parse and validate a sweep file (files it names from the filesystem). `allow_huge`
    /// is `--yes`.
    pub fn load(path: &Path, allow_huge: bool) -> Result<Self, SpecError> {
        let file = path.display().to_string();
        let text = read_fs(path).map_err(|e| SpecError {
            file: file.clone(),
            line: None,
            key: String::new(),
            rule: format!("cannot read the sweep file: {e}"),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_text(&file, &text, dir, allow_huge, &read_fs)
    }

    /// Parse and validate sweep text; `dir` resolves a relative `system` path, `read` reads
    /// the files named.
    pub fn from_text(
        file: &str,
        text: &str,
        dir: &Path,
        allow_huge: bool,
        read: &ReadFile<'_>,
    ) -> Result<Self, SpecError> {
        let (raw, map) = spec::parse(file, text)?;
        Self::from_raw(raw, &map, text, dir, allow_huge, read)
    }

    /// Validate a raw sweep into a plan (every plan-time rule): the base system, the axes, the
    /// size of the product, the output options, then the spec hash. `map` locates errors in the
    /// sweep file, `text` is its text (frozen into the dataset), `dir` its folder.
    pub fn from_raw(
        raw: RawSweep,
        map: &SourceMap,
        text: &str,
        dir: &Path,
        allow_huge: bool,
        read: &ReadFile<'_>,
    ) -> Result<Self, SpecError> {
        let cx = Ctx { map };
        let ring_cache = Arc::new(RingFeCache::new());
        let base = base::base_system(&cx, &raw, dir, read, &ring_cache)?;
        let axes = axes::build(&cx, &raw, &base.table)?;
        let chain = raw
            .continuation
            .as_ref()
            .map(|c| chain::build(&cx, c, &axes.columns, &axes.dims))
            .transpose()?;
        let ways = chain.as_ref().map_or(1, |c| c.directions.len() as u64);
        let total = product_size(&cx, &raw, &axes.dims, ways, allow_huge)?;
        let output = output_spec(&cx, &raw.output, chain.is_some())?;
        let mut plan = Self {
            name: raw.name.clone(),
            file: map.file().to_string(),
            text: text.to_string(),
            base: base.table,
            columns: axes.columns,
            dims: axes.dims,
            total,
            output,
            spec_hash: String::new(),
            files_dir: base.files_dir,
            ring_cache,
            chain,
        };
        plan.spec_hash = plan
            .compute_hash()
            .map_err(|e| cx.err("system", e.to_string()))?;
        Ok(plan)
    }

    /// Sweep name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Label of the sweep file (its path as given).
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Text of the sweep file (frozen into the dataset).
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Base system table (with `[set]` applied).
    pub fn base(&self) -> &Table {
        &self.base
    }

    /// Varied columns, in product order.
    pub fn columns(&self) -> &[AxisColumn] {
        &self.columns
    }

    /// Digits of the product, first slowest.
    pub fn dims(&self) -> &[Dim] {
        &self.dims
    }

    /// Total number of runs.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Output options.
    pub fn output(&self) -> &OutputSpec {
        &self.output
    }

    /// Hash of everything that determines the results (base system, axes, random, output
    /// content options, model version); not the name, comments or batch size.
    pub fn spec_hash(&self) -> &str {
        &self.spec_hash
    }

    /// Folder the files named by the system (ring modal table, mesh tables) are relative to:
    /// the base system file's folder, or the sweep file's for an inline system.
    pub fn files_dir(&self) -> &Path {
        &self.files_dir
    }

    /// The ring structures' FE cache the plan's runs share (what it computed: its counters).
    pub fn ring_cache(&self) -> &RingFeCache {
        &self.ring_cache
    }

    /// The continuation chains of the plan (`None`: every run independent).
    pub fn chain(&self) -> Option<&ChainSpec> {
        self.chain.as_ref()
    }

    /// Where run `g` sits in its chain (`None` for a plan without continuation).
    pub fn chain_of(&self, g: u64) -> Option<ChainPos> {
        let c = self.chain.as_ref()?;
        let len = c.len();
        let chain = g / len;
        Some(ChainPos {
            chain,
            position: g % len,
            len,
            direction: c.directions[(chain % c.directions.len() as u64) as usize],
        })
    }

    /// Number of chains (the total for a plan without continuation: every run its own).
    pub fn chains(&self) -> u64 {
        self.chain
            .as_ref()
            .map_or(self.total, |c| self.total / c.len())
    }

    /// Check a shard count for this plan: 1 ≤ n ≤ min(chains, [`MAX_SHARDS`]) (whole chains
    /// go to shards, so a chained sweep has at most one shard per chain). The error is the
    /// rule.
    pub fn check_shard_count(&self, n: u64) -> Result<(), String> {
        match &self.chain {
            None => check_shard_count(n, self.total),
            Some(c) => check_shard_count(n, self.chains()).map_err(|e| {
                format!(
                    "{e}; whole chains go to shards and this sweep has {} chains of {} runs",
                    self.chains(),
                    c.len()
                )
            }),
        }
    }

    fn compute_hash(&self) -> Result<String, identity::CanonError> {
        let mut s = String::new();
        identity::write_canonical(&Value::Table(self.base.clone()), "system", &mut s)?;
        s.push('\n');
        for d in &self.dims {
            match d {
                Dim::Grid { columns, values } => {
                    for (c, v) in columns.iter().zip(values) {
                        s.push_str(&format!("{}:{};", self.columns[*c].key, v.hash_text()));
                    }
                }
                Dim::Random {
                    seed,
                    samples,
                    keys,
                } => {
                    s.push_str(&format!("random {seed} {samples}:"));
                    for (c, _, dist) in keys {
                        s.push_str(&format!("{}:{dist:?};", self.columns[*c].key));
                    }
                }
            }
            s.push('\n');
        }
        if let Some(c) = &self.chain {
            s.push_str(&c.hash_text());
            s.push('\n');
        }
        s.push_str(&format!(
            "timeseries={} decimation={} model={}",
            self.output.timeseries,
            self.output.decimation,
            crate::MODEL_VERSION
        ));
        Ok(identity::hash_text("gearsweep-spec", &s))
    }
}

/// Number of runs: the product of the digits' radices times `ways` (the chain directions of a
/// continuation, else 1); more than [`MAX_RUNS_WITHOUT_YES`] needs `allow_huge`, more than
/// 2^63 is refused.
fn product_size(
    cx: &Ctx,
    raw: &RawSweep,
    dims: &[Dim],
    ways: u64,
    allow_huge: bool,
) -> Result<u64, SpecError> {
    let mut total: u64 = ways;
    for d in dims {
        total = total.saturating_mul(d.len());
    }
    if total > MAX_RUNS_WITHOUT_YES && !allow_huge {
        return Err(cx.err(
            if raw.axes.0.is_empty() {
                "name"
            } else {
                "axes"
            },
            format!("the grid multiplies to {total} runs (more than 10^9); pass --yes to accept"),
        ));
    }
    if total > i64::MAX as u64 {
        return Err(cx.err("axes", "the grid has more than 2^63 runs"));
    }
    Ok(total)
}

/// Validate `[output]`. A continuation sweep (`chained`) commits every run on its own (a kill
/// loses at most the runs in flight): its batch size is 1.
fn output_spec(cx: &Ctx, o: &RawOutput, chained: bool) -> Result<OutputSpec, SpecError> {
    if chained && o.batch_size.is_some_and(|b| b != 1) {
        return Err(cx.err(
            "output.batch_size",
            "a continuation sweep commits every run on its own, so a kill loses at most the runs in flight: batch_size must be 1 or absent",
        ));
    }
    let decimation = match o.timeseries_decimation {
        None => 1,
        Some(d) if d >= 1 => d as usize,
        Some(d) => {
            return Err(cx.err(
                "output.timeseries_decimation",
                format!("must be an integer ≥ 1 (got {d})"),
            ));
        }
    };
    let batch_size = match o.batch_size {
        None if chained => 1,
        None => DEFAULT_BATCH_SIZE,
        Some(b) if (1..=1_000_000).contains(&b) => b as u64,
        Some(b) => {
            return Err(cx.err(
                "output.batch_size",
                format!("must be an integer in 1..=1000000 (got {b})"),
            ));
        }
    };
    let shards = match o.shards {
        None => None,
        Some(s) if (1..=MAX_SHARDS as i64).contains(&s) => Some(s as u64),
        Some(s) => {
            return Err(cx.err(
                "output.shards",
                format!("must be an integer in 1..={MAX_SHARDS} (got {s})"),
            ));
        }
    };
    Ok(OutputSpec {
        timeseries: o.timeseries,
        decimation,
        batch_size,
        shards,
    })
}

/// A plan over the shipped paper system (`sweeps/systems/paper-l-ring.toml`) with the sweep
/// body `body` (axes, output), for the tests of the layers that take a plan.
#[cfg(test)]
pub(crate) fn paper_plan(body: &str) -> Plan {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps"));
    let text = format!("name = \"t\"\nsystem = \"systems/paper-l-ring.toml\"\n{body}");
    Plan::from_text("t.toml", &text, dir, false, &read_fs).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(body: &str) -> Result<Plan, SpecError> {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps"));
        let text = format!("name = \"t\"\nsystem = \"systems/paper-l-ring.toml\"\n{body}");
        Plan::from_text("t.toml", &text, dir, false, &read_fs)
    }

    #[test]
    fn files_are_read_through_the_callers_reader_only() {
        let system = include_str!("../../../sweeps/systems/paper-l-ring.toml");
        let modes = include_str!("../../../sweeps/systems/paper-l-ring-modes.csv");
        let asked = std::cell::RefCell::new(Vec::new());
        let read = |p: &Path| -> std::io::Result<String> {
            asked.borrow_mut().push(p.to_path_buf());
            match p.to_str() {
                Some("/nowhere/systems/paper-l-ring.toml") => Ok(system.to_string()),
                Some("/nowhere/systems/paper-l-ring-modes.csv") => Ok(modes.to_string()),
                _ => Err(std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "not served",
                )),
            }
        };
        let text = "name = \"t\"\nsystem = \"systems/paper-l-ring.toml\"\n[axes]\n\"planets.count\" = [3, 5]\n";
        let p = Plan::from_text("t.toml", text, Path::new("/nowhere"), false, &read).unwrap();
        assert_eq!(p.total(), 2);
        assert_eq!(p.files_dir(), Path::new("/nowhere/systems"));
        // The base system file first; anything else it names from its folder.
        let asked = asked.take();
        assert_eq!(asked[0], Path::new("/nowhere/systems/paper-l-ring.toml"));
        assert!(
            asked.iter().all(|p| p.starts_with("/nowhere/systems")),
            "{asked:?}"
        );
        let e = Plan::from_text("t.toml", text, Path::new("/elsewhere"), false, &read).unwrap_err();
        assert_eq!(e.key, "system");
        assert!(
            e.rule.contains("/elsewhere/systems/paper-l-ring.toml"),
            "{e}"
        );
        assert!(e.rule.contains("not served"), "{e}");
    }

    #[test]
    fn mixed_radix_decoding_last_axis_fastest() {
        let p = plan(
            "[axes]\n\"planets.count\" = [3, 5]\n\"operating.sun_speed_rpm\" = { from = 100, to = 300, step = 100 }\n[[zip]]\n\"supports.sun_bearing_n_per_m\" = [1e8, 2e8]\n\"supports.ring_bearing_n_per_m\" = [3e8, 4e8]\n",
        )
        .unwrap();
        assert_eq!(p.total, 2 * 3 * 2);
        let a = p.assignment(0);
        assert_eq!(
            a.values,
            vec![
                Value::Integer(3),
                Value::Integer(100),
                Value::Float(1e8),
                Value::Float(3e8)
            ]
        );
        let a = p.assignment(1);
        assert_eq!(
            a.values,
            vec![
                Value::Integer(3),
                Value::Integer(100),
                Value::Float(2e8),
                Value::Float(4e8)
            ]
        );
        let a = p.assignment(2);
        assert_eq!(a.values[1], Value::Integer(200));
        let a = p.assignment(11);
        assert_eq!(
            a.values,
            vec![
                Value::Integer(5),
                Value::Integer(300),
                Value::Float(2e8),
                Value::Float(4e8)
            ]
        );
        // Every index decodes to a distinct combination.
        let mut all: Vec<String> = (0..p.total)
            .map(|i| format!("{:?}", p.assignment(i).values))
            .collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len() as u64, p.total);
    }

    #[test]
    fn float_ranges_do_not_accumulate_and_include_the_end() {
        let p =
            plan("[axes]\n\"operating.sun_speed_rpm\" = { from = 0.1, to = 0.7, step = 0.1 }\n")
                .unwrap();
        assert_eq!(p.total, 7);
        assert_eq!(p.assignment(6).values[0], Value::Float(0.1 + 6.0 * 0.1));
        let p =
            plan("[axes]\n\"operating.sun_speed_rpm\" = { from = 7000, to = 100, step = -10 }\n")
                .unwrap();
        assert_eq!(p.total, 691);
    }

    #[test]
    fn integer_ranges_are_counted_in_integers() {
        // Beyond 2^53 the ends round to one float: counted in floats this range had 1 value.
        let p = plan(
            "[axes]\n\"solver.steps_per_mesh_cycle\" = { from = 9223372036854775800, to = 9223372036854775807, step = 1 }\n",
        )
        .unwrap();
        assert_eq!(p.total, 8);
        let values: Vec<Value> = (0..8).map(|i| p.assignment(i).values[0].clone()).collect();
        let want: Vec<Value> = (i64::MAX - 7..=i64::MAX).map(Value::Integer).collect();
        assert_eq!(values, want);
        let mut ids: Vec<String> = (0..8).map(|i| p.resolve(i).run_id).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), 8);
        let p = plan("[axes]\n\"planets.count\" = { from = 5, to = -7, step = -4 }\n").unwrap();
        let v: Vec<Value> = (0..p.total)
            .map(|i| p.assignment(i).values[0].clone())
            .collect();
        assert_eq!(v, [5, 1, -3, -7].map(Value::Integer));
    }

    #[test]
    fn range_hash_text_keeps_the_form_datasets_were_written_with() {
        // The spec hash of an integer range exact in floats is that of a float range with an
        // `int` flag (the form existing datasets were hashed with).
        let int = Values::IntRange {
            from: 500,
            step: 250,
            n: 23,
        };
        assert_eq!(
            int.hash_text(),
            "Range { from: 500.0, step: 250.0, n: 23, int: true }"
        );
        let float = Values::Range {
            from: 0.1,
            step: 0.1,
            n: 7,
        };
        assert_eq!(
            float.hash_text(),
            "Range { from: 0.1, step: 0.1, n: 7, int: false }"
        );
        let list = Values::List(vec![Value::Integer(3), Value::Integer(5)]);
        assert_eq!(list.hash_text(), "List([Integer(3), Integer(5)])");
    }

    #[test]
    fn duplicate_values_are_refused_but_zipped_repeats_are_not() {
        let e = plan("[axes]\n\"planets.count\" = [3, 5, 3]\n").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("axes.planets.count[2]", Some(4)),
            "{e}"
        );
        assert!(e.rule.contains("duplicate axis value"), "{e}");
        // A zip group repeats a value in one column; its entries are distinct.
        let p =
            plan("[[zip]]\n\"planets.count\" = [3, 3]\n\"operating.sun_speed_rpm\" = [100, 200]\n")
                .unwrap();
        assert_eq!(p.total, 2);
        let e =
            plan("[[zip]]\n\"planets.count\" = [3, 3]\n\"operating.sun_speed_rpm\" = [100, 100]\n")
                .unwrap_err();
        assert!(e.rule.contains("duplicate zipped values"), "{e}");
        let e = plan(
            "[axes]\n\"operating.sun_speed_rpm\" = { from = 1e17, to = 1.00000000000001e17, step = 1.0 }\n",
        )
        .unwrap_err();
        assert!(e.rule.contains("floating-point resolution"), "{e}");
    }

    #[test]
    fn random_samples_are_independent_of_order_and_seeded() {
        let body = "[axes]\n\"planets.count\" = [3, 5]\n[random]\nseed = 42\nsamples = 4\n[random.axes]\n\"supports.sun_bearing_n_per_m\" = { distribution = \"normal\", mean = 1e8, std = 1e7 }\n";
        let p = plan(body).unwrap();
        let q = plan(body).unwrap();
        assert_eq!(p.total, 8);
        for i in (0..8).rev() {
            assert_eq!(p.assignment(i), q.assignment(i));
        }
        // Samples repeat across the grid axis.
        assert_eq!(p.assignment(1).values[1], p.assignment(5).values[1]);
        assert_ne!(p.assignment(1).values[1], p.assignment(2).values[1]);
        let other = plan(&body.replace("seed = 42", "seed = 43")).unwrap();
        assert_ne!(p.assignment(1).values[1], other.assignment(1).values[1]);
        assert_ne!(p.spec_hash, other.spec_hash);
    }

    #[test]
    fn shard_ranges_partition_the_plan() {
        for total in [0u64, 1, 7, 10, 1000, 1001] {
            for n in 1..9 {
                let mut next = 0;
                for i in 0..n {
                    let r = shard_range(total, i, n);
                    assert_eq!(r.start, next);
                    next = r.end;
                    for g in r {
                        assert_eq!(shard_of(total, g, n), i);
                    }
                }
                assert_eq!(next, total);
            }
        }
    }

    #[test]
    fn resolve_gives_run_ids_independent_of_position() {
        let p = plan("[axes]\n\"planets.count\" = [3, 5]\n").unwrap();
        let q = plan("[axes]\n\"planets.count\" = [5, 3]\n").unwrap();
        assert_eq!(p.resolve(0).run_id, q.resolve(1).run_id);
        assert_ne!(p.resolve(0).run_id, p.resolve(1).run_id);
        assert!(p.resolve(0).system.is_ok());
    }
}
