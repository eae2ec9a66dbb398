//! The small CSV conventions shared by the tabular inputs (`mesh_table.rs`, `ring.rs`):
//! errors as [`SpecError`] with the column name as key, and the header check (known columns,
//! no duplicates, required columns present). Until the header has matched, an error quotes
//! nothing of the file (it may be another file named by mistake).

use crate::source::SpecError;

/// A [`SpecError`] at `line` of `file`, `key` = the column.
pub fn err(file: &str, line: Option<usize>, key: &str, rule: impl Into<String>) -> SpecError {
    SpecError {
        file: file.to_string(),
        line,
        key: key.to_string(),
        rule: rule.into(),
    }
}

/// Map each of `columns` (name, required) to its position in the comma-separated `header` at
/// `header_line`. Unknown or repeated names and missing required columns are errors.
pub fn header_index(
    file: &str,
    header_line: usize,
    header: &str,
    columns: &[(&str, bool)],
) -> Result<Vec<Option<usize>>, SpecError> {
    let mut index = vec![None::<usize>; columns.len()];
    for (pos, name) in header.split(',').map(str::trim).enumerate() {
        match columns.iter().position(|c| c.0 == name) {
            Some(c) if index[c].is_some() => {
                return Err(err(file, Some(header_line), name, "column appears twice"));
            }
            Some(c) => index[c] = Some(pos),
            None => {
                // The field is not quoted: the file may not be a table at all (a path
                // mistyped onto another file), and its first line is not ours to print.
                let known: Vec<&str> = columns.iter().map(|c| c.0).collect();
                return Err(err(
                    file,
                    Some(header_line),
                    "header",
                    format!(
                        "field {} of the header is not a known column (known: {})",
                        pos + 1,
                        known.join(", ")
                    ),
                ));
            }
        }
    }
    for (c, &(name, required)) in columns.iter().enumerate() {
        if required && index[c].is_none() {
            return Err(err(
                file,
                Some(header_line),
                name,
                "required column is missing from the header",
            ));
        }
    }
    Ok(index)
}
