//! The inputs of a sweep frozen into its dataset (`OUT/inputs/`), so that the dataset is
//! self-contained: `report` run from another folder or on another machine, and every later
//! `run` into the folder, re-plan the sweep from the dataset alone.
//!
//! Owns: which keys name files ([`FILE_KEYS`]), the layout of `inputs/` (a mirror of the
//! relative paths the sweep file and its systems use), writing it when a dataset is opened
//! ([`freeze_inputs`]: every file written durably, the index `inputs/frozen.json` last) and
//! the folder a frozen sweep is re-planned from ([`frozen_sweep_dir`], [`replan_frozen`]).
//!
//! Layout: the frozen sweep's folder is `inputs/s/_/…/_` with as many `_` levels as the
//! deepest leading `..` of the paths it uses, so every relative path of the sweep (the base
//! system file) and of the systems (modal tables, mesh tables: relative to the system file)
//! resolves, as written, to a copy under `inputs/s/`. The names inside the systems are part of
//! each run's identity (`run_id`), so they are never rewritten: the copies are laid out where
//! the names point. A file named by an absolute path is not copied (it is read where it is), and
//! a sweep whose base system is named by an absolute path is not frozen at all.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Value;

use super::{Layout, StoreError, commit_file, io_err};
use crate::sweep::keypath;
use crate::sweep::plan::{Dim, Plan, Values, read_fs};

/// System key paths whose values name files, relative to the system file.
pub const FILE_KEYS: [&str; 3] = ["ring.modes_file", "mesh.sun_table", "mesh.ring_table"];

/// Folder of the frozen inputs inside a dataset.
pub const INPUTS_DIR: &str = "inputs";

/// `inputs/frozen.json`: where the frozen sweep's folder is and which files were copied.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrozenIndex {
    /// Folder the frozen `sweep.toml` is re-planned from, relative to `inputs/`.
    pub sweep_dir: String,
    /// The copied files, relative to `inputs/`.
    pub files: Vec<String>,
}

/// A relative path as components after lexical normalisation: leading `..` kept, inner `..`
/// cancelled with the component before it, `.` dropped.
fn normalise(p: &Path) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(l) if l != ".." => {
                    out.pop();
                }
                _ => out.push("..".into()),
            },
            Component::Normal(s) => out.push(s.to_string_lossy().into_owned()),
            Component::RootDir | Component::Prefix(_) => {}
        }
    }
    out
}

fn ups(p: &[String]) -> usize {
    p.iter().take_while(|c| *c == "..").count()
}

/// The `system` path of the sweep text (`None` for an inline system).
fn system_path(plan: &Plan) -> Option<String> {
    let t: toml::Table = plan.text().parse().ok()?;
    t.get("system")?.as_str().map(str::to_string)
}

/// Every file name the plan's systems use: the base system's values at [`FILE_KEYS`] and the
/// listed values of axes on those keys.
fn file_names(plan: &Plan) -> Vec<String> {
    let mut names = Vec::new();
    for key in FILE_KEYS {
        if let Ok(Some(Value::String(s))) = keypath::get(plan.base(), key) {
            names.push(s.clone());
        }
    }
    for d in plan.dims() {
        let Dim::Grid { columns, values } = d else {
            continue;
        };
        for (c, v) in columns.iter().zip(values) {
            if !FILE_KEYS.contains(&plan.columns()[*c].key.as_str()) {
                continue;
            }
            if let Values::List(vs) = v {
                names.extend(vs.iter().filter_map(|v| v.as_str().map(str::to_string)));
            }
        }
    }
    names.sort();
    names.dedup();
    names
}

/// What to copy: (path relative to the sweep's folder as written, source path) pairs, and the
/// depth of `_` levels the mirror needs; `None` when the sweep names its base system by an
/// absolute path (a re-plan resolves that path as written, so it cannot point into the copy).
fn sources(plan: &Plan) -> Option<(Vec<(PathBuf, PathBuf)>, usize)> {
    let mut out = Vec::new();
    let sys_dir: PathBuf = match system_path(plan) {
        Some(p) if Path::new(&p).is_absolute() => return None,
        Some(p) => {
            let p = PathBuf::from(p);
            let name = p.file_name().map(PathBuf::from).unwrap_or_default();
            out.push((p.clone(), plan.files_dir().join(name)));
            p.parent().map(Path::to_path_buf).unwrap_or_default()
        }
        None => PathBuf::new(),
    };
    for n in file_names(plan) {
        let n = PathBuf::from(n);
        if n.is_absolute() {
            continue;
        }
        out.push((sys_dir.join(&n), plan.files_dir().join(&n)));
    }
    let depth = out
        .iter()
        .map(|(rel, _)| ups(&normalise(rel)))
        .max()
        .unwrap_or(0);
    Some((out, depth))
}

/// The files a dataset of `plan` freezes ([`freeze_inputs`]): the base system file and every
/// file its systems name at [`FILE_KEYS`], as paths to read them at (empty when the base
/// system is named by an absolute path, which is not frozen).
pub fn input_sources(plan: &Plan) -> Vec<PathBuf> {
    sources(plan)
        .map(|(files, _)| files.into_iter().map(|(_, src)| src).collect())
        .unwrap_or_default()
}

/// Create the folders `raw` (relative to `base`, unnormalised) passes through, so that the
/// operating system resolves its `..` components as [`normalise`] does.
fn create_dirs_along(base: &Path, raw: &Path) -> Result<(), StoreError> {
    let mut cur = base.to_path_buf();
    let comps: Vec<Component> = raw.components().collect();
    for (i, c) in comps.iter().enumerate() {
        match c {
            Component::ParentDir => {
                cur.pop();
            }
            Component::Normal(s) if i + 1 < comps.len() => {
                cur.push(s);
                fs::create_dir_all(&cur).map_err(io_err(&cur))?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// Copy the plan's inputs into `OUT/inputs/` (see the module doc). A copy that exists already
/// must have the same bytes: a dataset was computed from its frozen inputs, and an input that
/// changed since is refused ([`StoreError::NotADataset`], "use another --out"), like a changed
/// sweep. The index `inputs/frozen.json` is written last. A sweep whose base system is named by
/// an absolute path is not frozen (no `inputs/`; its files are read where they are).
pub fn freeze_inputs(layout: &Layout, plan: &Plan) -> Result<(), StoreError> {
    let root = layout.root.join(INPUTS_DIR);
    let Some((files, depth)) = sources(plan) else {
        return Ok(());
    };
    let mut sweep_dir = PathBuf::from("s");
    (0..depth).for_each(|_| sweep_dir.push("_"));
    let abs_sweep = root.join(&sweep_dir);
    fs::create_dir_all(&abs_sweep).map_err(io_err(&abs_sweep))?;
    let mut copied = BTreeMap::new();
    for (rel, src) in &files {
        let text = read_fs(src).map_err(io_err(src))?;
        create_dirs_along(&abs_sweep, rel)?;
        let stored = normalise(&sweep_dir.join(rel)).join("/");
        let dest = root.join(&stored);
        match fs::read(&dest) {
            Ok(old) if old == text.as_bytes() => {}
            Ok(_) => {
                return Err(StoreError::NotADataset(format!(
                    "{} differs from its copy {} frozen into the dataset when it was created; \
                     use another --out",
                    src.display(),
                    dest.display()
                )));
            }
            Err(_) => commit_file(layout, &dest, text.as_bytes())?,
        }
        copied.insert(stored, ());
    }
    let index = FrozenIndex {
        sweep_dir: sweep_dir
            .components()
            .map(|c| c.as_os_str().to_string_lossy())
            .collect::<Vec<_>>()
            .join("/"),
        files: copied.into_keys().collect(),
    };
    let json = serde_json::to_string_pretty(&index).expect("the index serialises");
    let dest = root.join("frozen.json");
    if fs::read(&dest).ok().as_deref() != Some(json.as_bytes()) {
        commit_file(layout, &dest, json.as_bytes())?;
    }
    Ok(())
}

/// `plan` re-planned from the dataset's frozen inputs (its systems then read the copies in
/// `inputs/`), checked to have the same spec hash; `plan` itself when the dataset has none.
pub fn replan_frozen(layout: &Layout, plan: &Plan) -> Result<Plan, StoreError> {
    let Some(dir) = frozen_sweep_dir(&layout.root) else {
        return Ok(plan.clone());
    };
    let bad = |why: String| {
        StoreError::NotADataset(format!(
            "{}: the sweep re-planned from its frozen inputs {why}",
            layout.root.display()
        ))
    };
    let frozen = Plan::from_text(plan.file(), plan.text(), &dir, true, &read_fs)
        .map_err(|e| bad(format!("is invalid: {e}")))?;
    if frozen.spec_hash() != plan.spec_hash() {
        return Err(bad(format!(
            "has spec hash {}, the sweep file {}",
            frozen.spec_hash(),
            plan.spec_hash()
        )));
    }
    Ok(frozen)
}

/// The folder to re-plan a dataset's frozen `sweep.toml` from (`OUT/inputs/<sweep_dir>`), or
/// `None` when the dataset has no frozen inputs (`inputs/frozen.json` absent or unreadable).
pub fn frozen_sweep_dir(root: &Path) -> Option<PathBuf> {
    let text = fs::read_to_string(root.join(INPUTS_DIR).join("frozen.json")).ok()?;
    let index: FrozenIndex = serde_json::from_str(&text).ok()?;
    let dir = root.join(INPUTS_DIR).join(index.sweep_dir);
    dir.is_dir().then_some(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalise_keeps_leading_parents_and_cancels_inner_ones() {
        let n = |s: &str| normalise(Path::new(s)).join("/");
        assert_eq!(
            n("../../sweeps/systems/a.toml"),
            "../../sweeps/systems/a.toml"
        );
        assert_eq!(n("./x/../y.csv"), "y.csv");
        assert_eq!(n("x/../../y.csv"), "../y.csv");
        assert_eq!(ups(&normalise(Path::new("../../a/../b"))), 2);
    }
}
