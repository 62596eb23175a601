//! `muplc verify`: a generated .st file run in the embedded interpreter
//! against the Rust reference and in closed loop with the plant, after
//! checking that it, the .xml beside it, its controller file and the
//! directory's manifest come from one run. Reads those files; writes
//! nothing.

use std::path::Path;

use anyhow::Context;
use serde_json::json;

use muplc::pipeline::{self, ControllerFile};

use super::common::read_json;
use super::{Failure, Global, input};

pub(super) fn verify(
    global: Global,
    st_file: &Path,
    controller: Option<&Path>,
) -> Result<(), Failure> {
    let source = std::fs::read_to_string(st_file)
        .with_context(|| format!("reading {}", st_file.display()))
        .map_err(input)?;
    let sidecar = controller
        .map(Path::to_path_buf)
        .unwrap_or_else(|| st_file.with_extension("json"));
    let file: ControllerFile = read_json(&sidecar)?;
    let sidecar_name = sidecar.display().to_string();
    file.validate(&sidecar_name)
        .map_err(|e| Failure::Input(e.into()))?;
    let provenance = provenance(st_file, &source, &sidecar, &file)?;
    if !global.quiet && !global.json {
        println!("{provenance}");
    }
    let verification = match pipeline::verify_source(&source, &st_file.display().to_string(), &file)
    {
        Ok(result) => result,
        Err(e) => {
            return Err(Failure::Failed(
                anyhow::Error::from(e)
                    .context(format!("{}: verification failed", st_file.display())),
            ));
        }
    };
    let passed = verification.passed();
    let (report, sil) = (&verification.equivalence, &verification.sil);
    if global.json {
        println!(
            "{}",
            json!({
                "file": st_file.display().to_string(),
                "one_run": provenance,
                "passed": passed,
                "verification": report,
                "software_in_the_loop": sil,
            })
        );
    } else if !global.quiet {
        println!(
            "{}: {} calls against the reference: {}; deviation from the ideal f64 controller {:.3e}; software in the loop: {}",
            st_file.display(),
            report.samples,
            if report.bit_identical {
                "bit-identical".to_string()
            } else {
                format!(
                    "max relative deviation {:.3e}",
                    report.max_relative_deviation
                )
            },
            report.ideal_max_abs_deviation,
            if sil.bit_identical {
                "bit-identical"
            } else {
                "differs"
            }
        );
    }
    if passed {
        Ok(())
    } else {
        Err(Failure::Failed(anyhow::anyhow!(
            "{}: the block does not match its controller",
            st_file.display()
        )))
    }
}

/// The config hash a generated .st or .xml states in its header
/// (`Config hash : <64 hex digits>`).
fn stated_config_hash(text: &str) -> Option<String> {
    text.lines().take(200).find_map(|line| {
        let rest = line.trim().strip_prefix("Config hash")?;
        let hash = rest.trim_start().strip_prefix(':')?.trim();
        (hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_hexdigit())).then(|| hash.to_string())
    })
}

/// Whether the .st, the .xml beside it, the controller file and the
/// directory's manifest come from one run (one config hash), said before
/// anything is verified: a set mixed from two runs is a failure (exit 1)
/// that names each file's hash.
fn provenance(
    st_file: &Path,
    st_source: &str,
    sidecar: &Path,
    file: &ControllerFile,
) -> Result<String, Failure> {
    let short = |h: &str| h.get(..12).unwrap_or(h).to_string();
    let mut claims: Vec<(String, Option<String>)> =
        vec![(st_file.display().to_string(), stated_config_hash(st_source))];
    let xml = st_file.with_extension("xml");
    if let Ok(text) = std::fs::read_to_string(&xml) {
        claims.push((xml.display().to_string(), stated_config_hash(&text)));
    }
    claims.push((
        sidecar.display().to_string(),
        Some(file.config_hash.clone()),
    ));
    let dir = st_file.parent().unwrap_or(Path::new(""));
    let mut notes = Vec::new();
    if let Ok(Some((manifest, _))) = muplc::output::Manifest::read(dir) {
        let mut listed = false;
        for path in [st_file, &xml, sidecar] {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            let entry = manifest
                .files
                .iter()
                .find(|e| Some(&e.path) == name.as_ref());
            if let (Some(entry), Ok(bytes)) = (entry, std::fs::read(path)) {
                listed = true;
                if muplc::output::manifest::sha256_hex(&bytes) != entry.sha256 {
                    notes.push(format!(
                        "{} was changed since muplc wrote it",
                        path.display()
                    ));
                }
            }
        }
        if listed {
            claims.push((
                dir.join(muplc::output::MANIFEST).display().to_string(),
                Some(manifest.run.clone()),
            ));
        }
    }
    let mut hashes: Vec<&String> = claims.iter().filter_map(|(_, h)| h.as_ref()).collect();
    hashes.sort();
    hashes.dedup();
    if hashes.len() > 1 {
        return Err(Failure::Failed(anyhow::anyhow!(
            "the files come from different runs: {}; regenerate them together (muplc run or muplc generate)",
            claims
                .iter()
                .map(|(name, hash)| format!(
                    "{name} has config hash {}",
                    hash.as_deref().map_or("(none)".to_string(), short)
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let names: Vec<&str> = claims.iter().map(|(n, _)| n.as_str()).collect();
    let mut statement = match claims.first().and_then(|(_, h)| h.as_ref()) {
        Some(hash) => format!(
            "{} belong to one run (config hash {})",
            names.join(", "),
            short(hash)
        ),
        None => format!(
            "{} states no config hash (not written by muplc?); it is checked against {}",
            st_file.display(),
            sidecar.display()
        ),
    };
    for note in notes {
        statement.push_str("; ");
        statement.push_str(&note);
    }
    Ok(statement)
}
