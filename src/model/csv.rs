//! The CSV conventions shared by the tabular inputs (`mesh_table.rs`, `ring.rs`): reading
//! the records ([`records`], RFC 4180 through the `csv` crate: quoted fields, a UTF-8 byte
//! order mark as spreadsheet programs write it, CRLF line ends), errors as [`SpecError`] with
//! the column name as key, the header check (known columns, no duplicates, required
//! columns present) and a data row's fields by column ([`Row`]). Until the header has matched, an error quotes nothing of the file (it
//! may be another file named by mistake).

use crate::source::SpecError;

/// One CSV record: the 1-based line it starts on and its fields, trimmed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// 1-based line of the record's first character.
    pub line: usize,
    /// Fields, unquoted and trimmed of surrounding blanks.
    pub fields: Vec<String>,
}

/// The 1-based line of the first character at or after byte `at` that ends no line: the
/// reader reports a record's position before the line end of the previous record when that
/// end is CRLF, so the line end is skipped first.
fn start_line(text: &str, at: usize) -> usize {
    let b = text.as_bytes();
    let mut i = at.min(b.len());
    while i < b.len() && matches!(b[i], b'\r' | b'\n') {
        i += 1;
    }
    1 + b[..i].iter().filter(|&&c| c == b'\n').count()
}

/// The records of a CSV `text` (`file` labels errors): a leading UTF-8 byte order mark is
/// skipped; blank records (every field empty) and comment records (first field starting with
/// `#`, after blanks) are left out; rows may have any number of fields (the callers check the
/// count against the header, naming the line).
pub fn records(file: &str, text: &str) -> Result<Vec<Record>, SpecError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut out = Vec::new();
    for r in rd.records() {
        let r = r.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            err(file, line, "", format!("not a readable CSV record: {e}"))
        })?;
        let line = r
            .position()
            .map_or(0, |p| start_line(text, p.byte() as usize));
        let fields: Vec<String> = r.iter().map(str::to_string).collect();
        if fields.iter().all(String::is_empty) || fields[0].starts_with('#') {
            continue;
        }
        out.push(Record { line, fields });
    }
    Ok(out)
}

/// One data record of a table, with where each of its columns (`names`, in the order the
/// table's format lists them) sits: the field access both tabular inputs share, every error
/// naming the file, the line and the column.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    /// File label.
    pub file: &'a str,
    /// 1-based line of the record.
    pub line: usize,
    /// The record's fields, trimmed.
    pub fields: &'a [String],
    /// Field position of each column ([`header_index`]; `None`: column absent).
    pub index: &'a [Option<usize>],
    /// Column names, in the order of `index`.
    pub names: &'a [&'a str],
}

impl Row<'_> {
    /// An error at this line naming column `c`.
    pub fn err(&self, c: usize, rule: impl Into<String>) -> SpecError {
        err(self.file, Some(self.line), self.names[c], rule)
    }

    /// The field of column `c` ("" when absent or past the record's end).
    pub fn field(&self, c: usize) -> &str {
        self.index[c]
            .and_then(|pos| self.fields.get(pos))
            .map_or("", String::as_str)
    }

    /// The non-empty field of column `c`.
    pub fn text(&self, c: usize) -> Result<&str, SpecError> {
        let v = self.field(c);
        if v.is_empty() {
            Err(self.err(c, "value is missing"))
        } else {
            Ok(v)
        }
    }

    /// The finite number of column `c`.
    pub fn number(&self, c: usize) -> Result<f64, SpecError> {
        let v = self.text(c)?;
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(c, format!("must be a finite number (got `{v}`)"))),
        }
    }
}

/// A [`SpecError`] at `line` of `file`, `key` = the column.
pub fn err(file: &str, line: Option<usize>, key: &str, rule: impl Into<String>) -> SpecError {
    SpecError {
        file: file.to_string(),
        line,
        key: key.to_string(),
        rule: rule.into(),
    }
}

/// Whether a header field reads as a column name: 1 to 64 of `a-z`, `0-9`, `_`, starting with
/// a letter (every column of the tabular inputs has this form).
fn looks_like_column(s: &str) -> bool {
    (1..=64).contains(&s.len())
        && s.starts_with(|c: char| c.is_ascii_lowercase())
        && s.chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// Map each of `columns` (name, required) to its position in the `header` fields at
/// `header_line`. Unknown or repeated names and missing required columns are errors.
pub fn header_index(
    file: &str,
    header_line: usize,
    header: &[String],
    columns: &[(&str, bool)],
) -> Result<Vec<Option<usize>>, SpecError> {
    let mut index = vec![None::<usize>; columns.len()];
    for (pos, name) in header.iter().map(String::as_str).enumerate() {
        match columns.iter().position(|c| c.0 == name) {
            Some(c) if index[c].is_some() => {
                return Err(err(file, Some(header_line), name, "column appears twice"));
            }
            Some(c) => index[c] = Some(pos),
            None => {
                // A field that looks like a column name (a typo) is the key; anything else is
                // not quoted: the file may not be a table at all (a path mistyped onto another
                // file), and its first line is not ours to print.
                let key = if looks_like_column(name) {
                    name
                } else {
                    "header"
                };
                let known: Vec<&str> = columns.iter().map(|c| c.0).collect();
                return Err(err(
                    file,
                    Some(header_line),
                    key,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_skip_a_bom_comments_and_blanks_and_unquote_fields() {
        let text = "\u{feff}# comment, with a comma\r\nlabel, frequency_hz\r\n\r\n  ,  \n\"a, \"\"b\"\"\", 1.5\n  # indented comment\n";
        let r = records("t.csv", text).unwrap();
        assert_eq!(
            r,
            vec![
                Record {
                    line: 2,
                    fields: vec!["label".into(), "frequency_hz".into()]
                },
                Record {
                    line: 5,
                    fields: vec!["a, \"b\"".into(), "1.5".into()]
                },
            ]
        );
    }

    #[test]
    fn a_header_with_a_bom_names_its_first_column() {
        let r = records("t.csv", "\u{feff}tau,stiffness_n_per_m\n0,1\n").unwrap();
        let idx = header_index(
            "t.csv",
            r[0].line,
            &r[0].fields,
            &[("tau", true), ("stiffness_n_per_m", true)],
        )
        .unwrap();
        assert_eq!(idx, vec![Some(0), Some(1)]);
    }
}
