//! What more than one subcommand uses: the config and the identification
//! data they read (measured CSV files or the embedded plant's experiment),
//! the progress shown on stderr, and the output helpers (JSON files, the
//! PLC file set, the claim of a run's output directories and its commit)
//! through which every output goes to [`muplc::output`].

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use muplc::config::Config;
use muplc::dataset::Dataset;
use muplc::output::{Claim, FileSet, Protected};
use muplc::pipeline::{self, ControllerFile, ExperimentData, Progress};
use muplc::synth::DkIteration;

use super::{Failure, Global, failed, input};

/// The config and the directory its relative data paths are taken from.
pub(super) fn load_config(path: Option<&Path>) -> Result<(Config, PathBuf), Failure> {
    Ok(match path {
        Some(path) => {
            let (config, ignored) = Config::load_with_warnings(path)?;
            for keys in ignored {
                eprintln!("warning: {}", keys.warning(&path.display().to_string()));
            }
            (
                config,
                path.parent().map(Path::to_path_buf).unwrap_or_default(),
            )
        }
        None => (Config::default(), PathBuf::new()),
    })
}

/// The identification data: measured files if given (arguments first, then
/// the config), else the embedded plant's experiment.
pub(super) fn experiment(
    config: &Config,
    base: &Path,
    data: Option<&Path>,
    validation: Option<&Path>,
) -> Result<ExperimentData, Failure> {
    // `--data` replaces the whole `data` key, its records for the
    // uncertainty bound too: they belong to the config's estimation record.
    let records: Vec<(PathBuf, String)> = match (data, &config.data) {
        (None, Some(files)) => files
            .uncertainty_records()
            .iter()
            .map(|p| (base.join(p), p.display().to_string()))
            .collect(),
        _ => Vec::new(),
    };
    let data = data.map(Path::to_path_buf).or_else(|| {
        config
            .data
            .as_ref()
            .and_then(|files| files.estimation())
            .map(|p| base.join(p))
    });
    let validation = validation
        .map(Path::to_path_buf)
        .or_else(|| config.validation_data.as_ref().map(|p| base.join(p)));
    if let (Some(data), Some(validation)) = (&data, &validation) {
        muplc::config::check_data_files(data, validation, &validation.display().to_string())?;
    }
    match data {
        None => Ok(pipeline::simulated_experiment(config)?),
        Some(file) => {
            let read =
                |path: &Path| Dataset::read_csv_file(path).map_err(|e| Failure::Input(e.into()));
            let estimation = read(&file)?;
            let validation_set = validation.as_deref().map(read).transpose()?;
            let record_sets = records
                .iter()
                .map(|(path, _)| read(path))
                .collect::<Result<Vec<_>, _>>()?;
            // The controller, its code and the closed-loop tests all run at
            // simulation.ts; data sampled otherwise would give a controller
            // for the wrong sample time.
            for (path, set) in std::iter::once((&file, &estimation))
                .chain(validation.as_ref().zip(validation_set.as_ref()))
                .chain(records.iter().map(|(path, _)| path).zip(&record_sets))
            {
                let ts = config.simulation.ts;
                if (set.ts - ts).abs() > 1e-6 * ts {
                    return Err(Failure::Input(anyhow::anyhow!(
                        "{}: the data are sampled at Ts = {} s but the config's simulation.ts is {} s; set [simulation] ts = {} (the controller is designed and generated for simulation.ts)",
                        path.display(),
                        set.ts,
                        ts,
                        set.ts
                    )));
                }
            }
            let names = (
                file.display().to_string(),
                validation.as_ref().map(|p| p.display().to_string()),
            );
            Ok(pipeline::measured_experiment(
                config,
                estimation,
                validation_set,
                &names.0,
                names.1.as_deref(),
                records
                    .into_iter()
                    .zip(record_sets)
                    .map(|((path, label), data)| pipeline::MeasuredRecord {
                        file: path.display().to_string(),
                        label,
                        data,
                    })
                    .collect(),
            )?)
        }
    }
}

/// Progress on stderr: a spinner with the stage, and the D-K rows as they
/// come. Hidden with --quiet and when stderr is not a terminal.
pub(super) struct Bar {
    bar: ProgressBar,
    pub(super) started: Instant,
    /// Each stage's name and start, for the time summary.
    stages: Vec<(String, Instant)>,
    /// When the identification's first Box–Jenkins minimization began, for
    /// the estimate of the time left.
    first_fit: Option<Instant>,
}

impl Bar {
    pub(super) fn new(global: Global) -> Self {
        let bar = if global.quiet {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
        } else {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
        };
        bar.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed}] {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.enable_steady_tick(Duration::from_millis(120));
        Bar {
            bar,
            started: Instant::now(),
            stages: Vec::new(),
            first_fit: None,
        }
    }

    pub(super) fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// Seconds spent in each stage, in order (a stage lasts until the next
    /// one starts; the last until now).
    pub(super) fn stage_seconds(&self) -> Vec<(String, f64)> {
        let now = Instant::now();
        self.stages
            .iter()
            .enumerate()
            .map(|(k, (name, start))| {
                let end = self.stages.get(k + 1).map_or(now, |(_, next)| *next);
                (name.clone(), end.duration_since(*start).as_secs_f64())
            })
            .collect()
    }
}

impl Progress for Bar {
    fn stage(&mut self, name: &str) {
        self.bar.set_message(name.to_string());
        self.stages.push((name.to_string(), Instant::now()));
    }

    fn dk_iteration(&mut self, row: &DkIteration, max_iterations: usize) {
        let line = match (row.completed(), row.failure()) {
            (Some(mu), _) => format!(
                "controller order {}, D-scale order {}, γ = {:.4}, peak μ = {:.4}",
                row.controller_order.unwrap_or(0),
                row.dscale_order.unwrap_or(0),
                row.gamma.unwrap_or(f64::NAN),
                mu.peak_mu
            ),
            (None, Some((stage, cause))) => format!("failed at the {stage}: {cause}"),
            (None, None) => String::new(),
        };
        self.bar.println(format!(
            "  D-K iteration {}/{}: {line}",
            row.index, max_iterations
        ));
    }

    fn fit(&mut self, progress: muplc::ident::FitProgress) {
        let now = Instant::now();
        let first = *self.first_fit.get_or_insert(now);
        if progress.done >= progress.total {
            self.first_fit = None;
            return;
        }
        // The candidates cost about the same each (same record, same
        // orders), so the time left is the mean so far times those left.
        let left = match progress.done {
            0 => String::new(),
            done => {
                let each = now.duration_since(first).as_secs_f64() / done as f64;
                format!(
                    ", about {:.0} s left",
                    each * (progress.total - done) as f64
                )
            }
        };
        self.bar.set_message(format!(
            "identification: Box–Jenkins PEM, {} of {} candidate delays done{left}",
            progress.done, progress.total
        ));
    }
}

/// An output error as an exit code: a refused or busy output location is
/// bad input (2), a write that failed is a failure (1).
pub(super) fn output_failure(e: muplc::output::OutputError) -> Failure {
    if e.is_input_error() {
        Failure::Input(e.into())
    } else {
        Failure::Failed(e.into())
    }
}

/// Writes one output file whole (see [`muplc::output::write_file`]).
pub(super) fn write_output_file(path: &Path, contents: &[u8]) -> Result<(), Failure> {
    muplc::output::write_file(path, contents).map_err(output_failure)
}

pub(super) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {}", path.display()))
        .map_err(input)?;
    serde_json::from_str(&text)
        .with_context(|| format!("{}: not a muplc file of the expected kind", path.display()))
        .map_err(input)
}

pub(super) fn to_json<T: serde::Serialize>(value: &T) -> Result<Vec<u8>, Failure> {
    serde_json::to_vec_pretty(value)
        .context("serializing")
        .map_err(failed)
}

/// The PLC files of a generated controller: .st, .xml and the controller
/// file for `muplc verify`, as the output set of `dir`.
pub(super) fn plc_set(
    dir: &Path,
    config: &Config,
    code: &pipeline::Code,
    controller: &muplc::antiwindup::DiscreteController,
) -> Result<FileSet, Failure> {
    let sidecar = format!("{}.json", config.codegen.file_stem);
    Ok(FileSet::new(
        dir,
        &config.hash(),
        vec![
            (
                PathBuf::from(&code.generated.st_file_name),
                code.generated.st_source.clone().into_bytes(),
            ),
            (
                PathBuf::from(&code.generated.xml_file_name),
                code.generated.plcopen_xml.clone().into_bytes(),
            ),
            (
                PathBuf::from(sidecar),
                to_json(
                    &ControllerFile::new(config, controller, &code.plant_interface)
                        .tested_on(&code.test_plant),
                )?,
            ),
        ],
    ))
}

/// The paths of a set's files, for the "wrote" lines.
pub(super) fn set_paths(set: &FileSet) -> Vec<PathBuf> {
    set.files
        .iter()
        .map(|(name, _)| set.dir.join(name))
        .collect()
}

/// Claims the output directories of a run before any work: the path
/// rules, the lock and the ownership check of [`muplc::output`]. The
/// config and the data files it names are protected.
pub(super) fn claim_outputs(
    dirs: &[&Path],
    config: &Config,
    config_path: Option<&Path>,
    base: &Path,
) -> Result<Claim, Failure> {
    let inputs = config_path
        .map(Path::to_path_buf)
        .into_iter()
        .chain(
            config
                .data
                .iter()
                .flat_map(|d| d.all())
                .map(|p| base.join(p)),
        )
        .chain(config.validation_data.iter().map(|p| base.join(p)))
        .collect();
    Claim::new(dirs, &Protected { inputs }).map_err(output_failure)
}

/// Commits a finished run: its report always, its PLC set only if
/// `plc_verdict` accepts the controller. A held-back PLC set leaves the
/// PLC directory as it was and makes the run fail (exit code 1) after the
/// report is written. Returns the PLC files written.
pub(super) fn commit_run(
    claim: Claim,
    report: FileSet,
    plc: FileSet,
    plc_verdict: Result<(), String>,
) -> Result<Vec<PathBuf>, Failure> {
    let plc_files = set_paths(&plc);
    let plc_dir = plc.dir.clone();
    let mut sets = vec![report];
    if plc_verdict.is_ok() {
        sets.push(plc);
    }
    claim.commit(&sets).map_err(output_failure)?;
    match plc_verdict {
        Ok(()) => Ok(plc_files),
        Err(reason) => Err(Failure::Failed(anyhow::anyhow!(
            "{reason}; the report is written, {} is left as it was",
            plc_dir.display()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::{Claim, FileSet, Protected, commit_run};
    use crate::cli::{Failure, describe};
    use std::path::{Path, PathBuf};

    /// The gate of a finished run, with a stand-in verdict: a controller
    /// that fails writes the report, leaves the PLC directory byte for byte
    /// as it was, and fails the run (exit code 1).
    #[test]
    fn a_rejected_controller_writes_the_report_and_leaves_the_plc_files() {
        let root = tempfile::tempdir().expect("temporary directory");
        let plc = root.path().join("plc-out/x");
        let report = root.path().join("muplc-out/x");
        let sets = |run: &str| {
            (
                FileSet::new(
                    &report,
                    run,
                    vec![(PathBuf::from("report.json"), run.into())],
                ),
                FileSet::new(&plc, run, vec![(PathBuf::from("c.st"), run.into())]),
            )
        };
        let claim = || Claim::new(&[&plc, &report], &Protected::default()).expect("claim");
        let (r, p) = sets("first");
        commit_run(claim(), r, p, Ok(())).unwrap_or_else(|_| panic!("first run"));
        let plc_before = std::fs::read(plc.join("c.st")).expect("read");
        let (r, p) = sets("second");
        let stand_in = Err("the controller fails the design check".to_string());
        match commit_run(claim(), r, p, stand_in) {
            Err(Failure::Failed(e)) => {
                let text = describe(&e);
                assert!(text.contains("design check"), "{text}");
                assert!(text.contains(&plc.display().to_string()), "{text}");
            }
            Err(Failure::Input(e)) => panic!("not an input error: {e}"),
            Ok(_) => panic!("a rejected controller must fail the run"),
        }
        assert_eq!(std::fs::read(plc.join("c.st")).expect("read"), plc_before);
        assert_eq!(
            std::fs::read(report.join("report.json")).expect("read"),
            b"second"
        );
        assert!(Path::new(&plc).join(muplc::output::MANIFEST).exists());
    }
}
