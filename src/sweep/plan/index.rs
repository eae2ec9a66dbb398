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
    /// Content hash of the physics ([`identity::run_id`]).
    pub run_id: String,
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
        let mut rest = index;
        for d in self.dims.iter().rev() {
            let n = d.len();
            let digit = rest % n;
            rest /= n;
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
        Resolved {
            assignment,
            run_id,
            system,
        }
    }
}
