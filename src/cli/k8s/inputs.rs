//! The sweep's input files as a ConfigMap: the sweep file, its base system file and the files
//! the base system names (ring modal table, mesh tables) — exactly the files planning the
//! sweep reads — laid out under their deepest common folder, so every relative path between
//! them (`system = "../systems/x.toml"`, `modes_file = "modes.csv"`) means in the pod what it
//! means here. Files named only by an axis value are read by the runs, not by the plan: they
//! are not collected (use `--inputs volume` and put them on the volume).

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use crate::cli::Failure;
use crate::sweep::plan::{Plan, read_fs};

use super::manifest::KeyToPath;

/// A ConfigMap holds at most 1 MiB (the API server's object limit); leave room for metadata.
pub(crate) const MAX_BYTES: usize = 1_000_000;

/// The files, each as (path under the common folder, text), the sweep file first.
#[derive(Debug, Clone)]
pub(crate) struct InputFiles {
    pub files: Vec<(String, String)>,
}

/// Every file planning `sweep` reads, with its text.
fn read_by_plan(sweep: &Path) -> Result<Vec<(PathBuf, String)>, Failure> {
    let text = crate::cli::read_text(sweep)?;
    let seen: RefCell<Vec<(PathBuf, String)>> =
        RefCell::new(vec![(sweep.to_path_buf(), text.clone())]);
    let record = |p: &Path| -> std::io::Result<String> {
        let t = read_fs(p)?;
        seen.borrow_mut().push((p.to_path_buf(), t.clone()));
        Ok(t)
    };
    let dir = sweep.parent().unwrap_or(Path::new("."));
    let plan = Plan::from_text(&sweep.display().to_string(), &text, dir, true, &record)?;
    // The files the runs read and the dataset freezes, also those planning did not need
    // (a modes table of a ring that only an axis switches to modal).
    let mut seen = seen.into_inner();
    for p in crate::sweep::store::input_sources(&plan) {
        if !seen.iter().any(|(q, _)| *q == p) {
            let t = read_fs(&p).map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?;
            seen.push((p, t));
        }
    }
    Ok(seen)
}

impl InputFiles {
    /// Collect the inputs of `sweep` (already validated by the caller).
    pub(crate) fn collect(sweep: &Path) -> Result<Self, Failure> {
        let mut abs: Vec<(PathBuf, String)> = Vec::new();
        for (p, t) in read_by_plan(sweep)? {
            let c = std::fs::canonicalize(&p)
                .map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?;
            if !abs.iter().any(|(q, _)| *q == c) {
                abs.push((c, t));
            }
        }
        let mut root = abs[0].0.parent().map(Path::to_path_buf).unwrap_or_default();
        while !abs.iter().all(|(p, _)| p.starts_with(&root)) {
            if !root.pop() {
                break;
            }
        }
        let mut files = Vec::new();
        let mut bytes = 0;
        for (p, t) in abs {
            let rel = p.strip_prefix(&root).unwrap_or(&p);
            let rel = rel
                .to_str()
                .ok_or_else(|| Failure::Input(format!("{}: not a UTF-8 path", p.display())))?;
            bytes += t.len() + rel.len();
            files.push((rel.to_string(), t));
        }
        if bytes > MAX_BYTES {
            return Err(Failure::Input(format!(
                "the sweep's input files hold {bytes} bytes, more than a ConfigMap takes ({MAX_BYTES}); use --inputs volume and copy them onto the volume"
            )));
        }
        Ok(Self { files })
    }

    /// ConfigMap keys (`f0-sweep.toml`, …: unique, of the allowed characters) with the path
    /// each file takes in the mounted folder.
    pub(crate) fn items(&self) -> Vec<KeyToPath> {
        self.files
            .iter()
            .enumerate()
            .map(|(i, (rel, _))| {
                let base = rel.rsplit('/').next().unwrap_or(rel);
                let clean: String = base
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || "-._".contains(c) {
                            c
                        } else {
                            '_'
                        }
                    })
                    .take(200)
                    .collect();
                KeyToPath {
                    key: format!("f{i}-{clean}"),
                    path: rel.clone(),
                }
            })
            .collect()
    }
}
