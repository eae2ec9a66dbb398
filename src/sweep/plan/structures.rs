//! The distinct ring structures of a plan: how many modal analyses its runs need.
//!
//! Only the digits whose keys can change the ring body's analysis (`ring.*`, `material.*`,
//! `gears.*`) can change it, so the count enumerates the product of those digits (the other
//! digits held at their first value) and counts the distinct content keys of
//! [`ring_analysis_key`]; runs whose system is invalid are skipped. Above
//! [`MAX_ENUMERATED`] combinations the product is reported as an upper bound.

use std::collections::HashSet;

use serde::Serialize;

use super::Plan;
use super::axes::Dim;
use super::base::raw_from_table;
use crate::model::system::ring_analysis_key;
use crate::source::SourceMap;

/// Most combinations of the ring-relevant digits that are enumerated.
pub const MAX_ENUMERATED: u64 = 4096;

/// How many distinct ring structures a plan's runs analyse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct StructureCount {
    /// Distinct ring structures whose modes the runs couple (the modal analyses a sweep of
    /// the plan costs), or an upper bound when `exact` is false.
    pub distinct: u64,
    /// Whether `distinct` was counted (false: the product of the ring-relevant digits, too
    /// many to enumerate).
    pub exact: bool,
}

/// Whether `key` (a dotted system key) can change the ring body's analysis.
fn ring_relevant(key: &str) -> bool {
    ["ring.", "material.", "gears."]
        .iter()
        .any(|p| key.starts_with(p))
}

impl Plan {
    /// Indices into the plan's columns of the keys of digit `d`.
    fn dim_columns(d: &Dim) -> Vec<usize> {
        match d {
            Dim::Grid { columns, .. } => columns.clone(),
            Dim::Random { keys, .. } => keys.iter().map(|(c, _, _)| *c).collect(),
        }
    }

    /// The distinct ring structures of the plan's runs (module docs).
    pub fn ring_structures(&self) -> StructureCount {
        let n = self.dims.len();
        // Stride of each digit: the product of the lengths of the faster digits after it.
        let mut stride = vec![1u64; n];
        for i in (0..n.saturating_sub(1)).rev() {
            stride[i] = stride[i + 1].saturating_mul(self.dims[i + 1].len());
        }
        let relevant: Vec<usize> = (0..n)
            .filter(|&i| {
                Self::dim_columns(&self.dims[i])
                    .iter()
                    .any(|&c| ring_relevant(&self.columns[c].key))
            })
            .collect();
        let combos = relevant
            .iter()
            .fold(1u64, |a, &i| a.saturating_mul(self.dims[i].len()));
        if combos > MAX_ENUMERATED {
            return StructureCount {
                distinct: combos,
                exact: false,
            };
        }
        let map = SourceMap::new("plan", "");
        let mut keys = HashSet::new();
        for c in 0..combos {
            let (mut rest, mut index) = (c, 0u64);
            for &i in relevant.iter().rev() {
                let len = self.dims[i].len();
                index += (rest % len) * stride[i];
                rest /= len;
            }
            let table = self.table_of(&self.assignment(index));
            let Ok(raw) = raw_from_table(&table) else {
                continue;
            };
            if let Ok(Some(k)) = ring_analysis_key(&raw, &map) {
                keys.insert(k);
            }
        }
        StructureCount {
            distinct: keys.len() as u64,
            exact: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::StructureCount;
    use crate::sweep::plan::{Plan, read_fs};

    /// A ring-design sweep of 4 web thicknesses × 2 speeds (8 runs): the plan counts 4
    /// distinct ring structures, and resolving every run (what the sweep runner does per run)
    /// costs 4 modal analyses, one per structure: none twice, whatever the speed. The plan's
    /// validation of its base system is one more analysis, of the base structure (not among
    /// the 4 thicknesses here); a second pass over the runs and a clone of the plan analyse
    /// nothing. A rigid ring on the structures costs the same analyses.
    #[test]
    fn four_ring_designs_cost_four_modal_analyses() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps"));
        let text = "name = \"t\"\nsystem = \"systems/paper-l-ring-fitted.toml\"\n\
                    [set]\n\"ring.model\" = \"modal\"\n\
                    [axes]\n\"ring.structure.web.thickness_mm\" = [4.0, 5.0, 6.5, 8.0]\n\
                    \"operating.sun_speed_rpm\" = [1000.0, 1200.0]\n";
        let plan = Plan::from_text("t.toml", text, dir, false, &read_fs).unwrap();
        assert_eq!(
            plan.ring_cache().analyses(),
            1,
            "the base system's structure"
        );
        assert_eq!(
            plan.ring_structures(),
            StructureCount {
                distinct: 4,
                exact: true
            }
        );
        assert_eq!(plan.ring_cache().analyses(), 1, "counting analyses nothing");
        for g in 0..plan.total() {
            let sys = plan.resolve(g).system.unwrap();
            assert!(
                sys.ring_model()
                    .as_ref()
                    .is_some_and(|m| !m.modes.is_empty())
            );
        }
        assert_eq!(plan.ring_cache().analyses(), 1 + 4);
        let clone = plan.clone();
        for g in 0..plan.total() {
            clone.resolve(g).system.unwrap();
        }
        assert_eq!(plan.ring_cache().analyses(), 1 + 4);
        // A rigid ring on the same structures takes their modes' compliance at the meshes
        // into its supports: the same 4 analyses, none per run.
        let rigid = text.replace("\"ring.model\" = \"modal\"", "\"ring.model\" = \"rigid\"");
        let p = Plan::from_text("t.toml", &rigid, dir, false, &read_fs).unwrap();
        assert_eq!(p.ring_structures().distinct, 4);
        for g in 0..p.total() {
            assert!(p.resolve(g).system.unwrap().ring_model().is_none());
        }
        assert_eq!(p.ring_cache().analyses(), 1 + 4);
        // Modes from a table: the structure gives the static supports only, no analysis.
        let table = rigid.replace(
            "[axes]",
            "\"ring.source\" = \"table\"\n\"ring.modes_file\" = \"paper-l-ring-modes.csv\"\n[axes]",
        );
        let p = Plan::from_text("t.toml", &table, dir, false, &read_fs).unwrap();
        assert_eq!(p.ring_structures().distinct, 0);
    }
}
