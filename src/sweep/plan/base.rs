//! The base system of a sweep: the `system` path (read through the caller's [`ReadFile`]) or
//! the inline `[system]` table, the `[set]` overrides, and its validation as a
//! [`System`] with the files it names attached. Errors point at the base system's file, or at
//! the inline table of the sweep file.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::{Ctx, ReadFile, files_reader};
use crate::model::raw::RawSystem;
use crate::model::ring_fe::RingFeCache;
use crate::model::system::System;
use crate::source::{SourceMap, SpecError};
use crate::sweep::keypath;
use crate::sweep::spec::RawSweep;

/// The validated base system table (`[set]` applied) and the folder the files it names are
/// relative to.
pub(super) struct Base {
    /// System table.
    pub(super) table: Table,
    /// The base system file's folder, or the sweep file's for an inline system.
    pub(super) files_dir: PathBuf,
}

/// Where the base system came from (for locating its errors).
struct Source {
    table: Table,
    /// Source map of the system file (the sweep file's for an inline system).
    map: SourceMap,
    inline: bool,
    files_dir: PathBuf,
}

/// Build and validate the base system of `raw`; `dir` is the sweep file's folder.
pub(super) fn base_system(
    cx: &Ctx,
    raw: &RawSweep,
    dir: &Path,
    read: &ReadFile<'_>,
    ring_cache: &RingFeCache,
) -> Result<Base, SpecError> {
    let mut src = source(cx, raw, dir, read)?;
    check_finite(cx, "system", &Value::Table(src.table.clone()))?;
    apply_set(cx, raw, &mut src.table)?;
    let base_raw = raw_from_table(&src.table).map_err(|(k, r)| base_error(cx, &src, k, r))?;
    // The base system must be valid. Rule errors of an inline system point at the sweep
    // file; errors reading a file the system names point at that file.
    System::from_raw_cached(
        base_raw,
        &src.map,
        &files_reader(&src.files_dir, read),
        ring_cache,
    )
    .map_err(|e| {
        if src.inline && e.file == src.map.file() {
            base_error(cx, &src, e.key, e.rule)
        } else {
            e
        }
    })?;
    Ok(Base {
        table: src.table,
        files_dir: src.files_dir,
    })
}

/// The base system table: the file named by `system` (relative to `dir`), or the inline table.
fn source(cx: &Ctx, raw: &RawSweep, dir: &Path, read: &ReadFile<'_>) -> Result<Source, SpecError> {
    match &raw.system {
        None => Err(SpecError {
            file: cx.map.file().to_string(),
            line: Some(1),
            key: "system".into(),
            rule: "missing base system: give `system = \"path/to/system.toml\"` or an inline [system] table".into(),
        }),
        Some(Value::String(p)) => {
            let path = dir.join(p);
            let stext = read(&path).map_err(|e| {
                cx.err(
                    "system",
                    format!("base system file `{}` cannot be read: {e}", path.display()),
                )
            })?;
            let sfile = path.display().to_string();
            let (_, smap) = crate::source::parse_toml::<RawSystem>(&sfile, &stext)?;
            let table: Table = stext.parse().map_err(|e: toml::de::Error| SpecError {
                file: sfile.clone(),
                line: None,
                key: String::new(),
                rule: e.to_string(),
            })?;
            Ok(Source {
                table,
                map: smap,
                inline: false,
                files_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            })
        }
        Some(Value::Table(t)) => Ok(Source {
            table: t.clone(),
            map: cx.map.clone(),
            inline: true,
            files_dir: dir.to_path_buf(),
        }),
        Some(other) => Err(cx.err(
            "system",
            format!(
                "wrong value type: `system` is a path string or a table (got {})",
                other.type_str()
            ),
        )),
    }
}

/// An error at `key` of the base system: in its file, or under `system.` of the sweep file.
fn base_error(cx: &Ctx, src: &Source, key: String, rule: String) -> SpecError {
    if src.inline {
        let k = format!("system.{key}");
        SpecError {
            file: cx.map.file().to_string(),
            line: cx.map.line_of(&k),
            key: k,
            rule,
        }
    } else {
        src.map.error(key, rule)
    }
}

/// Apply the `[set]` overrides in file order; each must name a system parameter.
fn apply_set(cx: &Ctx, raw: &RawSweep, base: &mut Table) -> Result<(), SpecError> {
    for (k, v) in &raw.set.0 {
        let at = format!("set.{k}");
        check_finite(cx, &at, v)?;
        keypath::set(base, k, v.clone()).map_err(|e| cx.err(&at, e.to_string()))?;
        if let Err((key, rule)) = raw_from_table(base) {
            return Err(cx.err(
                &at,
                format!("`{k}` is not a system parameter: {rule} (at `{key}`)"),
            ));
        }
    }
    Ok(())
}

/// Deserialise a system table into a [`RawSystem`], naming the failing key.
pub fn raw_from_table(t: &Table) -> Result<RawSystem, (String, String)> {
    let v = Value::Table(t.clone());
    serde_path_to_error::deserialize::<_, RawSystem>(v).map_err(|e| {
        let key = e
            .path()
            .to_string()
            .trim_start_matches('.')
            .replace("?.", ".");
        let key = if key == "." { String::new() } else { key };
        (key, e.into_inner().message().trim().to_string())
    })
}

/// Every float in `v` (recursively) is finite.
fn check_finite(cx: &Ctx, at: &str, v: &Value) -> Result<(), SpecError> {
    match v {
        Value::Float(f) if !f.is_finite() => {
            Err(cx.err(at, format!("values must be finite numbers (got {f})")))
        }
        Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, e)| check_finite(cx, &format!("{at}[{i}]"), e)),
        Value::Table(t) => t
            .iter()
            .try_for_each(|(k, e)| check_finite(cx, &format!("{at}.{k}"), e)),
        _ => Ok(()),
    }
}
