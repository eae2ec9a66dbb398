//! `gearsweep validate [-o FILE]`: compute every verification check and write the
//! validation document (docs/VALIDATION.md) with the published value beside ours
//! (`report::validation`). Exit status 0 when every row is within its tolerance, 3 when some
//! are not (the document is still written and names them), 1 when a check cannot be computed.

use std::path::PathBuf;

use super::Failure;
use crate::report::validation;

/// Arguments of `validate`.
#[derive(Debug, clap::Args)]
pub(super) struct ValidateArgs {
    /// Write the document here (atomically: a temporary file beside it, then renamed); without
    /// it the document goes to stdout.
    #[arg(short = 'o', long = "out", visible_alias = "output")]
    output: Option<PathBuf>,
}

/// Outcome of a completed validation.
#[derive(Debug)]
pub(super) enum Outcome {
    /// Every check passed.
    Ok,
    /// Some checks are outside their tolerance.
    SomeFailed,
}

pub(super) fn run(a: &ValidateArgs) -> Result<Outcome, Failure> {
    let doc = validation::render().map_err(|e| Failure::Engine(e.into()))?;
    match &a.output {
        None => outln!("{}", doc.text.trim_end()),
        Some(path) => {
            let tmp = path.with_extension("md.tmp");
            std::fs::write(&tmp, &doc.text)
                .and_then(|()| std::fs::rename(&tmp, path))
                .map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    Failure::Input(format!("{}: cannot write: {e}", path.display()))
                })?;
            eprintln!(
                "{}: {} checks, {} outside tolerance",
                path.display(),
                doc.checked,
                doc.failed
            );
        }
    }
    Ok(if doc.failed == 0 {
        Outcome::Ok
    } else {
        Outcome::SomeFailed
    })
}
