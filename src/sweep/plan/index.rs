//! The lazy map global run index → run: the mixed-radix decode of the product into one value
//! per column ([`Plan::assignment`]), the system table of an assignment, and the resolved run
//! (run id and validated system, its named files read from the filesystem).

use toml::{Table, Value};

use super::axes::{Dim, draw};
use super::base::raw_from_table;
use super::{Plan, files_reader, read_fs};
use crate::model::system::System;
use crate::source::SourceMap;
use crate::sweep::identity;
use crate::sweep::keypath;

/// The parameters of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// Global run index.
    pub index: u64,
    /// One value per [`Plan::columns`] entry.
    pub values: Vec<Value>,
}

/// A run resolved into a system.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The assignment.
    pub assignment: Assignment,
    /// Content hash of the physics ([`identity::run_id`]); for a chained run with its
    /// direction, chain position and path ([`identity::chained_run_id`]).
    pub run_id: String,
    /// Where the run sits in its chain (`None` without continuation).
    pub chain: Option<crate::sweep::plan::ChainPos>,
    /// Run id of the chain predecessor (`None` for the first run of a chain, or without
    /// continuation).
    pub predecessor: Option<String>,
    /// The validated system, or why it is invalid (a failed run).
    pub system: Result<System, String>,
}

impl Plan {
    /// Runs per axis digit, with the column keys of each digit.
    pub fn dim_summary(&self) -> Vec<(Vec<String>, u64)> {
        self.dims
            .iter()
            .map(|d| {
                let keys = match d {
                    Dim::Grid { columns, .. } => columns
                        .iter()
                        .map(|c| self.columns[*c].key.clone())
                        .collect(),
                    Dim::Random { keys, .. } => keys
                        .iter()
                        .map(|(c, _, _)| self.columns[*c].key.clone())
                        .collect(),
                };
                (keys, d.len())
            })
            .collect()
    }

    /// The parameters of run `index` (mixed-radix decode, last digit fastest).
    pub fn assignment(&self, index: u64) -> Assignment {
        assert!(
            index < self.total,
            "run index {index} out of 0..{}",
            self.total
        );
        let mut values = vec![Value::Boolean(false); self.columns.len()];
        for (d, digit) in self.dims.iter().zip(self.digits(index)) {
            match d {
                Dim::Grid {
                    columns,
                    values: vals,
                } => {
                    for (c, v) in columns.iter().zip(vals) {
                        values[*c] = v.get(digit);
                    }
                }
                Dim::Random { keys, .. } => {
                    for (c, st, dist) in keys {
                        values[*c] = Value::Float(draw(dist, *st, digit));
                    }
                }
            }
        }
        Assignment { index, values }
    }

    /// The digit of each dimension of run `index`: the mixed-radix decode (last digit
    /// fastest), or for a chained plan the chain's line, direction and position
    /// (`plan/chain.rs`).
    fn digits(&self, index: u64) -> Vec<u64> {
        let mut digits = vec![0; self.dims.len()];
        let (mut rest, skip) = match (self.chain(), self.chain_of(index)) {
            (Some(c), Some(pos)) => {
                digits[c.dim] = c.digit(pos.direction, pos.position);
                (pos.chain / c.directions.len() as u64, Some(c.dim))
            }
            _ => (index, None),
        };
        for (i, d) in self.dims.iter().enumerate().rev() {
            if Some(i) == skip {
                continue;
            }
            let n = d.len();
            digits[i] = rest % n;
            rest /= n;
        }
        digits
    }

    /// The system table of an assignment.
    pub fn table_of(&self, a: &Assignment) -> Table {
        let mut t = self.base.clone();
        for (c, v) in self.columns.iter().zip(&a.values) {
            keypath::set(&mut t, &c.key, v.clone()).expect("key paths were checked at plan time");
        }
        t
    }

    /// Resolve run `index`: its parameters, run id and validated system (or why the system is
    /// invalid: a failed run, not a plan error).
    pub fn resolve(&self, index: u64) -> Resolved {
        let assignment = self.assignment(index);
        let table = self.table_of(&assignment);
        let map = SourceMap::new(&format!("run {index}"), "");
        let (run_id, system) = match raw_from_table(&table) {
            Ok(raw) => match identity::run_id(&raw) {
                Ok(id) => (
                    id,
                    System::from_raw_cached(
                        raw,
                        &map,
                        &files_reader(&self.files_dir, &read_fs),
                        &self.ring_cache,
                    )
                    .map_err(|e| e.to_string()),
                ),
                Err(e) => (
                    identity::hash_text("gearsweep-invalid", &index.to_string()),
                    Err(e.to_string()),
                ),
            },
            Err((k, r)) => {
                // Cannot happen for plans built by `from_raw` (types are checked); keep a stable id.
                let mut s = String::new();
                let _ = identity::write_canonical(&Value::Table(table), "", &mut s);
                (
                    identity::hash_text("gearsweep-invalid", &s),
                    Err(format!("{k}: {r}")),
                )
            }
        };
        let chain = self.chain_of(index);
        let predecessor = chain
            .and_then(|c| c.predecessor())
            .map(|g| self.run_id_of(g));
        Resolved {
            run_id: self.chained_id(index, run_id),
            assignment,
            chain,
            predecessor,
            system,
        }
    }

    /// The run id of run `index` without validating its system (a chain predecessor's).
    pub fn run_id_of(&self, index: u64) -> String {
        let table = self.table_of(&self.assignment(index));
        let id = match raw_from_table(&table).map(|raw| identity::run_id(&raw)) {
            Ok(Ok(id)) => id,
            _ => identity::hash_text("gearsweep-invalid", &index.to_string()),
        };
        self.chained_id(index, id)
    }

    /// `physics` with the chain position of run `index` folded in (unchanged without
    /// continuation).
    fn chained_id(&self, index: u64, physics: String) -> String {
        match (self.chain(), self.chain_of(index)) {
            (Some(c), Some(p)) => {
                identity::chained_run_id(&physics, p.direction.as_str(), p.position, &c.values_text)
            }
            _ => physics,
        }
    }
}
