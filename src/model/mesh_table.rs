//! Tabulated mesh cycle from an external loaded tooth contact analysis (LTCA).
//!
//! Owns: the `mesh-table.v1` CSV format (columns in [`COLUMNS`], documented by
//! `schemas/mesh-table.v1.json` and `docs/MESH_STIFFNESS.md`), its parser and its resampling to
//! a uniform [`MeshCycle`]. No file I/O: the caller reads the file and passes its text and a
//! label for messages. Errors are [`SpecError`]s naming the file, the 1-based line and the
//! column (as `key`).
//!
//! Format: CSV (`model::csv::records`: quoted fields, a UTF-8 byte order mark as spreadsheet
//! programs write it, CRLF line ends); lines starting with `#` (after leading blanks) and blank
//! lines are ignored; the first other line is the header of comma-separated column names (any
//! order); every following line is one row of numbers. `tau` is the mesh-cycle fraction, strictly increasing in [0, 1);
//! the table is periodic (the last row connects to the first at τ + 1).

use crate::model::stiffness::MeshCycle;
use crate::source::SpecError;

/// One column of the mesh-table format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// Unit (`1` for dimensionless).
    pub unit: &'static str,
    /// Whether the column must be present.
    pub required: bool,
}

/// Header name of the mesh-cycle fraction column.
pub const TAU: &str = "tau";
/// Header name of the stiffness column.
pub const STIFFNESS: &str = "stiffness_n_per_m";
/// Header name of the optional loaded transmission error column.
pub const LTE: &str = "lte_um";

/// The columns of `mesh-table.v1`, in the order of `schemas/mesh-table.v1.json`.
pub const COLUMNS: [Column; 3] = [
    Column {
        name: TAU,
        unit: "1",
        required: true,
    },
    Column {
        name: STIFFNESS,
        unit: "N/m",
        required: true,
    },
    Column {
        name: LTE,
        unit: "um",
        required: false,
    },
];

/// Fewest data rows accepted.
pub const MIN_ROWS: usize = 4;

/// A parsed mesh table (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshTable {
    /// Mesh-cycle fractions, strictly increasing in [0, 1).
    pub tau: Vec<f64>,
    /// Mesh stiffness (N/m), > 0.
    pub stiffness: Vec<f64>,
    /// Loaded transmission error (m), when the table has `lte_um`.
    pub lte: Option<Vec<f64>>,
}

use crate::model::csv::{Row, err};

/// Parse a `mesh-table.v1` CSV text; `file` labels the messages.
pub fn parse_mesh_table(file: &str, text: &str) -> Result<MeshTable, SpecError> {
    let mut lines = crate::model::csv::records(file, text)?.into_iter();
    let header = lines.next().ok_or_else(|| {
        err(
            file,
            None,
            "",
            "no header line (expected `tau,stiffness_n_per_m`)",
        )
    })?;
    let header_line = header.line;
    let names = &header.fields;
    let cols: Vec<(&str, bool)> = COLUMNS.iter().map(|c| (c.name, c.required)).collect();
    let index = crate::model::csv::header_index(file, header_line, names, &cols)?;
    let column_names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    let mut tau = Vec::new();
    let mut stiffness = Vec::new();
    let mut lte = index[2].map(|_| Vec::new());
    let mut last_line = header_line;
    for rec in lines {
        let (line, fields) = (rec.line, rec.fields);
        last_line = line;
        let row = Row {
            file,
            line,
            fields: &fields,
            index: &index,
            names: &column_names,
        };
        let (t, k) = tau_and_stiffness(&row, names.len(), tau.last().copied())?;
        if let Some(v) = lte.as_mut() {
            v.push(row.number(2)? * 1e-6);
        }
        tau.push(t);
        stiffness.push(k);
    }
    if tau.len() < MIN_ROWS {
        return Err(err(
            file,
            Some(last_line),
            TAU,
            format!("needs at least {MIN_ROWS} data rows (got {})", tau.len()),
        ));
    }
    Ok(MeshTable {
        tau,
        stiffness,
        lte,
    })
}

/// The τ (mesh-cycle fraction, after `prev`, the previous row's) and stiffness (N/m) of
/// the data row `row`, checked, with the row no wider than the header's `columns`.
fn tau_and_stiffness(
    row: &Row,
    columns: usize,
    prev: Option<f64>,
) -> Result<(f64, f64), SpecError> {
    if row.fields.len() > columns {
        return Err(err(
            row.file,
            Some(row.line),
            "",
            format!(
                "row has {} values but the header names {columns} columns",
                row.fields.len()
            ),
        ));
    }
    let t = row.number(0)?;
    if !(0.0..1.0).contains(&t) {
        return Err(row.err(0, format!("must lie in [0, 1) (got {t})")));
    }
    if let Some(prev) = prev
        && t <= prev
    {
        return Err(row.err(
            0,
            format!("must be strictly increasing (got {t} after {prev})"),
        ));
    }
    let k = row.number(1)?;
    if k <= 0.0 {
        return Err(row.err(1, format!("must be positive (got {k})")));
    }
    Ok((t, k))
}

/// Periodic linear interpolation of (xs, ys), xs strictly increasing in [0, 1), at x.
fn periodic_lerp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    let x = x.rem_euclid(1.0);
    // Index of the first sample strictly above x.
    let j = xs.partition_point(|&v| v <= x);
    let (x0, y0, x1, y1) = if j == 0 {
        (xs[n - 1] - 1.0, ys[n - 1], xs[0], ys[0])
    } else if j == n {
        (xs[n - 1], ys[n - 1], xs[0] + 1.0, ys[0])
    } else {
        (xs[j - 1], ys[j - 1], xs[j], ys[j])
    };
    y0 + (x - x0) / (x1 - x0) * (y1 - y0)
}

impl MeshTable {
    /// Resample to `n` (≥ 1) uniform samples τ_i = i/n by periodic linear interpolation.
    pub fn resample(&self, n: usize) -> MeshCycle {
        let n = n.max(1);
        let at = |i: usize| i as f64 / n as f64;
        let stiffness = (0..n)
            .map(|i| periodic_lerp(&self.tau, &self.stiffness, at(i)))
            .collect();
        let lte = match &self.lte {
            Some(v) => (0..n).map(|i| periodic_lerp(&self.tau, v, at(i))).collect(),
            None => vec![0.0; n],
        };
        MeshCycle {
            stiffness,
            lte,
            pairs: Vec::new(),
        }
    }

    /// The table as `mesh-table.v1` CSV text (round trip of [`parse_mesh_table`]).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("# gearsweep mesh-table.v1\n");
        match &self.lte {
            Some(lte) => {
                s.push_str("tau,stiffness_n_per_m,lte_um\n");
                for ((t, k), e) in self.tau.iter().zip(&self.stiffness).zip(lte) {
                    s.push_str(&format!("{t:?},{k:?},{:?}\n", e * 1e6));
                }
            }
            None => {
                s.push_str("tau,stiffness_n_per_m\n");
                for (t, k) in self.tau.iter().zip(&self.stiffness) {
                    s.push_str(&format!("{t:?},{k:?}\n"));
                }
            }
        }
        s
    }
}

/// Parse a `mesh-table.v1` CSV text and resample it to `n` uniform samples.
pub fn mesh_cycle_from_csv(file: &str, text: &str, n: usize) -> Result<MeshCycle, SpecError> {
    Ok(parse_mesh_table(file, text)?.resample(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "\
# LTCA export, one mesh cycle
tau, stiffness_n_per_m, lte_um
0.0,  2.4e9, 1.0
0.25, 2.4e9, 1.0
0.5,  1.5e9, 2.0
# a comment between rows
0.75, 1.5e9, 2.0
";

    fn fails(text: &str) -> SpecError {
        parse_mesh_table("t.csv", text).expect_err("must fail")
    }

    #[test]
    fn parses_and_resamples() {
        let t = parse_mesh_table("t.csv", GOOD).unwrap();
        assert_eq!(t.tau, vec![0.0, 0.25, 0.5, 0.75]);
        assert_eq!(t.lte.as_ref().unwrap()[2], 2.0e-6);
        let c = t.resample(8);
        assert_eq!(c.len(), 8);
        // τ = 0.125 is between the first two rows; τ = 0.875 wraps to the first row.
        assert_eq!(c.eval(0.125).0, 2.4e9);
        assert!((c.stiffness[7] - 1.95e9).abs() < 1.0);
        assert!((c.lte[7] - 1.5e-6).abs() < 1e-18);
        // Periodic up to the rounding of τ + 1 (1.3 − 1 ≠ 0.3 in binary).
        let (a, b) = (c.eval(0.3), c.eval(1.3));
        assert!((a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-18);
        assert_eq!(c.eval(0.25), c.eval(1.25));
        // Two-level curve: half the cycle is in the high (double contact) zone.
        assert_eq!(c.double_contact_fraction(), 3.0 / 8.0);
    }

    #[test]
    fn round_trip() {
        let t = parse_mesh_table("t.csv", GOOD).unwrap();
        let back = parse_mesh_table("t.csv", &t.to_csv()).unwrap();
        assert_eq!(back.tau, t.tau);
        assert_eq!(back.stiffness, t.stiffness);
        for (a, b) in back.lte.unwrap().iter().zip(t.lte.as_ref().unwrap()) {
            assert!((a - b).abs() < 1e-20);
        }
        // Without lte: zero transmission error, and a PEM cycle survives the trip.
        let k: Vec<f64> = (0..16).map(|i| 2e9 + 1e7 * f64::from(i)).collect();
        let t2 = MeshTable {
            tau: (0..16).map(|i| f64::from(i) / 16.0).collect(),
            stiffness: k.clone(),
            lte: None,
        };
        let c = mesh_cycle_from_csv("t.csv", &t2.to_csv(), 16).unwrap();
        assert_eq!(c.stiffness, k);
        assert!(c.lte.iter().all(|&e| e == 0.0));
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = fails("");
        assert_eq!(e.file, "t.csv");
        assert!(e.rule.contains("header"));

        let e = fails("# c\ntau,lte_um\n0,1\n");
        assert_eq!((e.line, e.key.as_str()), (Some(2), STIFFNESS));
        assert!(e.rule.contains("missing"), "{e}");

        let e = fails("tau,stifness\n");
        assert_eq!((e.line, e.key.as_str()), (Some(1), "stifness"));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.1,abc\n");
        assert_eq!((e.line, e.key.as_str()), (Some(3), STIFFNESS));
        assert!(e.rule.contains("number"));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.1\n");
        assert_eq!((e.line, e.key.as_str()), (Some(3), STIFFNESS));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n1.0,1e9\n");
        assert_eq!((e.line, e.key.as_str()), (Some(3), TAU));
        assert!(e.rule.contains("[0, 1)"));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n-0.1,1e9\n");
        assert_eq!((e.line, e.key.as_str()), (Some(3), TAU));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.5,1e9\n0.5,1e9\n");
        assert_eq!((e.line, e.key.as_str()), (Some(4), TAU));
        assert!(e.rule.contains("increasing"));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.5,0\n");
        assert_eq!((e.line, e.key.as_str()), (Some(3), STIFFNESS));
        assert!(e.rule.contains("positive"));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.5,-2e9\n");
        assert_eq!(e.key, STIFFNESS);

        let e = fails("tau,stiffness_n_per_m,lte_um\n0,1e9,x\n");
        assert_eq!((e.line, e.key.as_str()), (Some(2), LTE));

        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.2,1e9\n0.4,1e9\n");
        assert_eq!((e.line, e.key.as_str()), (Some(4), TAU));
        assert!(e.rule.contains("at least 4"));

        let e = fails("tau,stiffness_n_per_m\n0,NaN\n");
        assert!(e.rule.contains("finite"));

        let e = fails("tau,tau,stiffness_n_per_m\n");
        assert_eq!(e.key, TAU);

        let e = fails("tau,stiffness_n_per_m\n0,1e9,3\n");
        assert_eq!(e.line, Some(2));

        // Display: FILE:LINE: key `KEY`: RULE.
        let e = fails("tau,stiffness_n_per_m\n0,1e9\n0.5,0\n");
        assert_eq!(
            e.to_string(),
            "t.csv:3: key `stiffness_n_per_m`: must be positive (got 0)"
        );
    }

    /// The parser's column list equals `schemas/mesh-table.v1.json`.
    #[test]
    fn columns_match_schema() {
        let schema: serde_json::Value =
            serde_json::from_str(include_str!("../../schemas/mesh-table.v1.json")).unwrap();
        assert_eq!(schema["version"], 1);
        assert_eq!(schema["min_rows"], MIN_ROWS as u64);
        assert_eq!(schema["comment_prefix"], "#");
        let cols = schema["columns"].as_array().unwrap();
        assert_eq!(cols.len(), COLUMNS.len());
        for (s, c) in cols.iter().zip(COLUMNS.iter()) {
            assert_eq!(s["name"], c.name);
            assert_eq!(s["unit"], c.unit);
            assert_eq!(s["required"], c.required);
            assert_eq!(s["type"], "number");
            assert!(s["meaning"].as_str().is_some_and(|m| !m.is_empty()));
        }
    }
}
