//! `muplc check`: parse and type-check an IEC 61131-3 Structured Text
//! file; prints its diagnostics. Reads the file; writes nothing.

use std::path::Path;

use anyhow::Context;
use serde_json::json;

use super::{Failure, Global, input};

pub(super) fn check(global: Global, file: &Path) -> Result<(), Failure> {
    let source = std::fs::read_to_string(file)
        .with_context(|| format!("reading {}", file.display()))
        .map_err(input)?;
    let diagnostics = muplc::st::check(&source);
    let name = file.display().to_string();
    let errors = diagnostics
        .iter()
        .filter(|d| d.severity == muplc::st::Severity::Error)
        .count();
    if global.json {
        // As on the terminal, a bounded list: the count says how many more.
        let list: Vec<_> = diagnostics
            .iter()
            .take(20 * muplc::st::diagnostics::MAX_LISTED)
            .map(|d| {
                json!({
                    "code": d.code,
                    "severity": match d.severity {
                        muplc::st::Severity::Error => "error",
                        muplc::st::Severity::Warning => "warning",
                    },
                    "message": muplc::st::diagnostics::clip(
                        &d.message,
                        muplc::st::diagnostics::MAX_MESSAGE_CHARS
                    ),
                    "line": d.span.line,
                    "column": d.span.column,
                })
            })
            .collect();
        println!(
            "{}",
            json!({
                "file": name,
                "errors": errors,
                "diagnostics_total": diagnostics.len(),
                "diagnostics": list,
            })
        );
    } else if !global.quiet {
        eprint!(
            "{}",
            muplc::st::diagnostics::render_list(
                &diagnostics,
                &source,
                &name,
                muplc::st::diagnostics::MAX_LISTED
            )
        );
        println!(
            "{name}: {errors} error(s), {} warning(s)",
            diagnostics.len() - errors
        );
    }
    if errors > 0 {
        return Err(Failure::Failed(anyhow::anyhow!(
            "{name}: {errors} error(s)"
        )));
    }
    Ok(())
}
