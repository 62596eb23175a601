//! The `muplc` command line. This is the only place, besides `report`, that
//! does file IO.
//!
//! Exit codes: 0 success; 1 a stage could not finish or a check failed
//! (diagnostics in an ST file, verification of generated code); 2 bad input
//! (arguments, config, data files).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use muplc::config::Config;
use muplc::dataset::Dataset;
use muplc::output::{Claim, FileSet, Protected};
use muplc::pipeline::{self, ControllerFile, ExperimentData, Identification, Progress};
use muplc::synth::DkIteration;

#[derive(Parser)]
#[command(
    name = "muplc",
    version,
    about = "Robust μ-controller synthesis for spool valves, emitted as IEC 61131-3 Structured Text",
    after_help = "Exit codes: 0 success, 1 a stage failed or a check did not pass, 2 bad input."
)]
struct Cli {
    #[command(flatten)]
    global: Global,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone, Copy)]
struct Global {
    /// Print nothing but errors; no progress bars.
    #[arg(long, global = true)]
    quiet: bool,
    /// Print a machine-readable JSON summary on stdout.
    #[arg(long, global = true)]
    json: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole chain: data → identification → W_M → D-K iteration →
    /// reduction → anti-windup → discretization → ST and PLCopen XML →
    /// verification → closed-loop tests; writes the PLC files and the report.
    Run {
        /// The TOML config (without one: the embedded default spool valve).
        config: Option<PathBuf>,
    },
    /// Simulate the identification experiment on the embedded plant and
    /// write the estimation and validation data as CSV (columns t,u,y).
    Simulate {
        /// The TOML config (without one: the defaults).
        config: Option<PathBuf>,
        /// Directory for identification.csv and validation.csv.
        #[arg(short, long, default_value = ".")]
        output: PathBuf,
    },
    /// Identify the plant and its uncertainty weight; writes a model file.
    Identify {
        /// The TOML config (without one: the defaults).
        config: Option<PathBuf>,
        /// Identification data (CSV t,u,y); overrides the config's `data` (with its
        /// records for the uncertainty bound, if it is a list).
        #[arg(long)]
        data: Option<PathBuf>,
        /// Validation data (CSV t,u,y); overrides `validation_data`.
        #[arg(long)]
        validation: Option<PathBuf>,
        /// The model file to write.
        #[arg(short, long, default_value = "model.json")]
        output: PathBuf,
    },
    /// Synthesize the μ-controller, reduce it and add anti-windup, from a
    /// model file; writes a controller file.
    Synth {
        /// The TOML config (without one: the defaults).
        config: Option<PathBuf>,
        /// The model file written by `identify`.
        #[arg(long, default_value = "model.json")]
        model: PathBuf,
        /// The controller file to write.
        #[arg(short, long, default_value = "controller.json")]
        output: PathBuf,
    },
    /// Generate and verify the ST function block and PLCopen XML from a
    /// controller file.
    Generate {
        /// The TOML config (without one: the defaults).
        config: Option<PathBuf>,
        /// The controller file written by `synth`.
        #[arg(long, default_value = "controller.json")]
        controller: PathBuf,
        /// Output directory (default: the config's output.plc_dir).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Run a generated ST file in the embedded interpreter, step by step
    /// against the Rust reference and in closed loop with the plant.
    Verify {
        /// The .st file.
        file: PathBuf,
        /// The controller file written beside it (default: FILE with the
        /// extension .json).
        #[arg(long)]
        controller: Option<PathBuf>,
    },
    /// Print the effective config with every default filled in (TOML).
    Config {
        /// The TOML config (without one: the defaults).
        config: Option<PathBuf>,
    },
    /// Parse and type-check an IEC 61131-3 Structured Text file.
    Check {
        /// The .st file.
        file: PathBuf,
    },
    /// Run the generated ST in closed loop with many valves drawn from the
    /// spread of `[robustness.parameters]` (Monte Carlo) and write the
    /// campaign's report (`[robustness] report_dir`).
    Robustness(RobustnessArgs),
}

#[derive(Args)]
struct RobustnessArgs {
    /// The TOML config (without one: the defaults).
    config: Option<PathBuf>,
    /// Worker threads (default: the available cores). Results do not
    /// depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard I of N (1-based, e.g. 2/8: valves k with k mod N =
    /// I − 1) and write its results file for --merge.
    #[arg(long, conflicts_with_all = ["merge", "valve"])]
    shard: Option<String>,
    /// The shard's results file (default robustness-shard-I-of-N.json).
    #[arg(short, long, requires = "shard")]
    output: Option<PathBuf>,
    /// Combine the shard files of one campaign into its report (no
    /// simulation; the config must be the campaign's).
    #[arg(long, num_args = 1.., conflicts_with = "valve")]
    merge: Vec<PathBuf>,
    /// Re-run valve K alone (as the report's worst-valve table lists it)
    /// and print its parameters and figures; writes nothing.
    #[arg(long)]
    valve: Option<usize>,
}

/// A failure with the exit code it maps to.
enum Failure {
    /// Bad input: exit code 2.
    Input(anyhow::Error),
    /// A stage failed or a check did not pass: exit code 1.
    Failed(anyhow::Error),
}

impl From<muplc::Error> for Failure {
    fn from(e: muplc::Error) -> Self {
        if e.is_input_error() {
            Failure::Input(e.into())
        } else {
            Failure::Failed(e.into())
        }
    }
}

impl From<muplc::config::ConfigError> for Failure {
    fn from(e: muplc::config::ConfigError) -> Self {
        Failure::Input(e.into())
    }
}

/// File-system and parse problems of the user's input files.
fn input(e: anyhow::Error) -> Failure {
    Failure::Input(e)
}

/// Problems writing outputs or a stage that failed.
fn failed(e: anyhow::Error) -> Failure {
    Failure::Failed(e)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let global = cli.global;
    let outcome = match cli.command {
        Command::Run { config } => run(global, config.as_deref()),
        Command::Simulate { config, output } => simulate(global, config.as_deref(), &output),
        Command::Identify {
            config,
            data,
            validation,
            output,
        } => identify(
            global,
            config.as_deref(),
            data.as_deref(),
            validation.as_deref(),
            &output,
        ),
        Command::Synth {
            config,
            model,
            output,
        } => synth(global, config.as_deref(), &model, &output),
        Command::Generate {
            config,
            controller,
            output,
        } => generate(global, config.as_deref(), &controller, output.as_deref()),
        Command::Verify { file, controller } => verify(global, &file, controller.as_deref()),
        Command::Config { config } => load_config(config.as_deref()).map(|(config, _)| {
            print!("{}", config.canonical_toml());
        }),
        Command::Check { file } => check(global, &file),
        Command::Robustness(args) => robustness(global, &args),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Failed(e)) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::from(1)
        }
        Err(Failure::Input(e)) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes joined by ": ", leaving out a cause whose text
/// its parent's message already contains (the stage errors quote their
/// source, as thiserror's `{0}` does).
fn describe(error: &anyhow::Error) -> String {
    let mut message = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if message.is_empty() {
            message = text;
        } else if !message.contains(&text) {
            message = format!("{message}: {text}");
        }
    }
    message
}

/// The config and the directory its relative data paths are taken from.
fn load_config(path: Option<&Path>) -> Result<(Config, PathBuf), Failure> {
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
fn experiment(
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
struct Bar {
    bar: ProgressBar,
    started: Instant,
    /// Each stage's name and start, for the time summary.
    stages: Vec<(String, Instant)>,
    /// When the identification's first Box–Jenkins minimization began, for
    /// the estimate of the time left.
    first_fit: Option<Instant>,
}

impl Bar {
    fn new(global: Global) -> Self {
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

    fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// Seconds spent in each stage, in order (a stage lasts until the next
    /// one starts; the last until now).
    fn stage_seconds(&self) -> Vec<(String, f64)> {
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
fn output_failure(e: muplc::output::OutputError) -> Failure {
    if e.is_input_error() {
        Failure::Input(e.into())
    } else {
        Failure::Failed(e.into())
    }
}

/// Writes one output file whole (see [`muplc::output::write_file`]).
fn write_output_file(path: &Path, contents: &[u8]) -> Result<(), Failure> {
    muplc::output::write_file(path, contents).map_err(output_failure)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {}", path.display()))
        .map_err(input)?;
    serde_json::from_str(&text)
        .with_context(|| format!("{}: not a muplc file of the expected kind", path.display()))
        .map_err(input)
}

fn to_json<T: serde::Serialize>(value: &T) -> Result<Vec<u8>, Failure> {
    serde_json::to_vec_pretty(value)
        .context("serializing")
        .map_err(failed)
}

/// The PLC files of a generated controller: .st, .xml and the controller
/// file for `muplc verify`, as the output set of `dir`.
fn plc_set(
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
fn set_paths(set: &FileSet) -> Vec<PathBuf> {
    set.files
        .iter()
        .map(|(name, _)| set.dir.join(name))
        .collect()
}

/// Claims the output directories of a run before any work: the path
/// rules, the lock and the ownership check of [`muplc::output`]. The
/// config and the data files it names are protected.
fn claim_outputs(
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
fn commit_run(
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

fn run(global: Global, config_path: Option<&Path>) -> Result<(), Failure> {
    let (config, base) = load_config(config_path)?;
    let plc_dir = config.resolve_dir(&config.output.plc_dir);
    let report_dir = config.resolve_dir(&config.output.report_dir);
    // Measured data are read and checked before the outputs are claimed, as
    // the config is: a record that cannot serve the run is bad input found
    // before any work. The simulated experiment is work, done under the
    // claim.
    let measured = if config.is_measured() {
        Some(experiment(&config, &base, None, None)?)
    } else {
        None
    };
    let claim = claim_outputs(&[&plc_dir, &report_dir], &config, config_path, &base)?;
    let mut bar = Bar::new(global);
    let data = match measured {
        Some(data) => Ok(data),
        None => {
            bar.stage("simulating the identification experiment");
            experiment(&config, &base, None, None)
        }
    };
    let outcome = data.and_then(|data| Ok(pipeline::run(&config, data, &mut bar)?));
    // `[robustness] in_run`: the campaign on the shipped controller, after
    // the design check; reported, not a gate for the PLC files.
    let campaign = match &outcome {
        Ok(run) if config.robustness.in_run => {
            bar.stage("robustness campaign");
            let mut input = muplc::robustness::input_from_run(&config, run)?;
            input.controllers.retain(|c| c.shipped);
            let campaign = muplc::robustness::Campaign::new(input)?;
            let threads = std::thread::available_parallelism().map_or(1, usize::from);
            let results = campaign_results(global, &campaign, None, threads);
            let limits = muplc::robustness::effective_limits(
                &config.robustness.limits,
                &config.design_check,
            );
            let summary =
                muplc::robustness::summarize(&results, &limits, config.robustness.worst_listed);
            Some((summary, results))
        }
        _ => None,
    };
    bar.stage("writing the outputs");
    bar.finish();
    let run = outcome?;
    let reproduce = format!(
        "muplc robustness {} --valve",
        config_path.map_or_else(String::new, |p| p.display().to_string())
    );
    // Every byte is computed before anything is written; the transaction
    // then replaces both directories or neither.
    let report_files = muplc::report::build_with_campaign(
        &config,
        &run,
        campaign
            .as_ref()
            .map(|(summary, results)| muplc::report::RunCampaign {
                summary,
                results,
                reproduce: &reproduce,
            }),
    )
    .context("building the report")
    .map_err(failed)?;
    let report = muplc::report::file_set(&report_dir, &config.hash(), report_files);
    let plc = plc_set(&plc_dir, &config, &run.code, &run.antiwindup.discrete)?;
    let plc_verdict = plc_gate(&config, &run.code, &run.design);
    let committed = commit_run(claim, report, plc, plc_verdict);
    let written = committed.as_ref().map_or_else(|_| Vec::new(), Clone::clone);
    // Wall-clock times go to stdout only: reports stay byte-identical.
    let seconds = bar.started.elapsed().as_secs_f64();
    let stage_seconds = bar.stage_seconds();
    let dk = &run.synthesis.dk;
    let reduced = &run.synthesis.reduced;
    if global.json {
        println!(
            "{}",
            json!({
                "name": config.name,
                "config_hash": config.hash(),
                "peak_mu": dk.peak_mu,
                "robust_performance": dk.robust_performance,
                "controller_order": dk.controller.k.order(),
                "reduced_order": reduced.order,
                "reduced_peak_mu": reduced.peak_mu,
                "anti_windup": run.antiwindup.reduced.choice,
                "paper_claims_hold": run.antiwindup.verdict.paper_claims_hold(),
                "verdict": run.antiwindup.verdict.statement(),
                "verification_passed": run.code.verification.passed(),
                "software_in_the_loop_bit_identical": run.code.sil.bit_identical,
                "design_check_passed": run.design.passed,
                "design_check": run.design.summary,
                "plc_files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "report": report_dir.join("index.html").display().to_string(),
                "seconds": seconds,
                "stage_seconds": stage_seconds
                    .iter()
                    .map(|(stage, t)| json!({"stage": stage, "seconds": t}))
                    .collect::<Vec<_>>(),
            })
        );
    } else if !global.quiet {
        let id = &run.identification.model;
        println!("muplc {} — {}", env!("CARGO_PKG_VERSION"), config.name);
        println!(
            "identification: ARX best na={} nb={} nk={} of {} structures; BJ{:?} nk={}, fit {:.1} % (validation; {:.1} % with its own means removed, as MATLAB's compare), residuals {}",
            id.arx_ranking.first().map_or(0, |a| a.na),
            id.arx_ranking.first().map_or(0, |a| a.nb),
            id.arx_ranking.first().map_or(0, |a| a.nk),
            id.arx_structures,
            id.bj.orders(),
            id.bj.nk,
            id.validation.fit_validation_nrmse,
            id.validation.fit_validation_nrmse_own_mean,
            if id.validation.residuals.residuals_white
                && id.validation.residuals.residuals_independent_of_input
            {
                "white and independent of u (99 %)"
            } else {
                "FAIL a test (see the report)"
            }
        );
        let uncertain = &run.identification.uncertain;
        if !run.data.compensation.is_identity() {
            println!(
                "actuator: dead-band compensation d = {:.4} (ramp ±{}) between the controller and the valve",
                run.data.compensation.deadband, run.data.compensation.ramp
            );
        }
        if let Some(band) = uncertain.excited_band {
            println!(
                "model supported by the data from {:.2} to {:.1} rad/s (the excited band)",
                band.low, band.high
            );
        }
        if let Some(artefacts) = &uncertain.artefacts {
            for a in &artefacts.artefacts {
                println!("  artefact: {}", a.describe());
            }
            if artefacts.artefacts.iter().any(|a| a.removed) {
                println!(
                    "  (G changed by at most {:.1} % by the removal; the change is part of the uncertainty bound)",
                    100.0 * artefacts.max_relative_change
                );
            }
        }
        for c in &uncertain.coverage {
            println!(
                "uncertainty: {} deviates from G by up to {:.1} % in its band; |W_M| covers {:.0} % of its {} grid points",
                c.label,
                100.0 * c.peak_deviation,
                100.0 * c.fraction_covered,
                c.points_in_band
            );
        }
        println!("D-K iteration (paper Table 1):");
        println!("  iteration  order  D-order        γ   peak μ  peak |S|  peak |T|");
        let count = |v: Option<usize>| v.map_or_else(|| "—".to_string(), |v| v.to_string());
        let number = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |v| format!("{v:.4}"));
        for row in &dk.iterations {
            let head = format!(
                "  {:>9} {:>6} {:>8} {:>8}",
                row.index,
                count(row.controller_order),
                count(row.dscale_order),
                number(row.gamma)
            );
            match (row.completed(), row.failure()) {
                (Some(mu), _) => println!(
                    "{head} {:>8.4} {:>9.3} {:>9.3}{}{}",
                    mu.peak_mu,
                    mu.peak_sensitivity,
                    mu.peak_complementary_sensitivity,
                    if mu.on_floor { "  on the DC floor" } else { "" },
                    if row.index == dk.best + 1 {
                        "  ← shipped"
                    } else {
                        ""
                    }
                ),
                (None, Some((stage, cause))) => {
                    println!("{head}   failed at the {stage}: {cause}")
                }
                (None, None) => println!("{head}"),
            }
        }
        if let Some(floor) = dk.dc_floor.floor() {
            println!("  DC floor of μ (integral action): {:.4}", floor.value);
        }
        println!("  stopped: {}", dk.stop_reason);
        println!("  {}", dk.choice_reason);
        println!("  {}", dk.verdict);
        println!(
            "reduction: order {} → {} (peak μ {:.4}); anti-windup M = {}",
            dk.controller.k.order(),
            reduced.order,
            reduced.peak_mu,
            run.antiwindup.reduced.choice
        );
        let evaluation = &run.antiwindup.evaluation;
        println!(
            "step tests on {} (overshoot %, plain → anti-windup; plain: saturated share of samples, peak |u|):",
            evaluation.plant.label()
        );
        let unit = pipeline::unit_suffix(&pipeline::output_unit(&config, &evaluation.plant));
        for s in &evaluation.steps {
            println!(
                "  {:>7.4}{unit}: {:>6.1} → {:>6.1}   {:>5.1} %  {:>5.2}",
                s.amplitude_mm,
                s.plain.figures.overshoot_percent,
                s.anti_windup.figures.overshoot_percent,
                100.0 * s.plain.saturated_fraction,
                s.plain.peak_abs_u
            );
        }
        let design = &run.antiwindup.design_loop;
        println!(
            "linear design loop K·G (unit step, no limits): overshoot {:.1} % full order, {:.1} % reduced, {:.1} % discrete; its u saturates above {:.2}{unit}",
            design.full_order.overshoot_percent,
            design.reduced.overshoot_percent,
            design.discrete.overshoot_percent,
            design.saturation_onset_step
        );
        println!("verdict: {}", run.antiwindup.verdict.statement());
        print_design_check(&run.design);
        if let Some((summary, _)) = &campaign {
            for c in &summary.controllers {
                println!(
                    "robustness campaign ({}): {} of {} valves pass every step ({:.1} %); interpreted ST = Rust reference on {} of {} checked valves",
                    c.name,
                    c.valves_passed,
                    summary.valves,
                    100.0 * c.pass_rate,
                    summary.reference.bit_identical,
                    summary.reference.valves_checked
                );
            }
        }
        println!(
            "code: {} multiplications per call; interpreter vs reference {} over {} calls; software in the loop {}",
            run.code.generated.cost.multiplies,
            if run.code.verification.bit_identical {
                "bit-identical"
            } else {
                "within tolerance"
            },
            run.code.verification.samples,
            if run.code.sil.bit_identical {
                "bit-identical"
            } else {
                "differs"
            }
        );
        for path in &written {
            println!("wrote {}", path.display());
        }
        println!("wrote {}", report_dir.join("index.html").display());
        println!("time: {seconds:.2} s in all");
        for (stage, t) in &stage_seconds {
            println!("  {t:>6.2} s  {stage}");
        }
    }
    committed.map(|_| ())
}

/// The gate for the PLC files: the generated code matches its reference
/// (generate_code already fails a block that does not) and the controller
/// passes its design check, unless `[design_check] ship_failing_design`
/// ships it with the warning line in its header.
fn plc_gate(
    config: &Config,
    code: &pipeline::Code,
    design: &muplc::design_check::DesignCheckReport,
) -> Result<(), String> {
    if !(code.verification.passed() && code.sil.bit_identical) {
        return Err("the generated code did not pass its verification".to_string());
    }
    if design.passed || config.design_check.ship_failing_design {
        Ok(())
    } else {
        Err(format!(
            "the controller failed its design check ({}); change the design (weights, \
             [identification]) or set [design_check] ship_failing_design = true to ship it \
             with a warning in its header",
            design
                .failed_checks()
                .map(|c| c.describe())
                .collect::<Vec<_>>()
                .join("; ")
        ))
    }
}

/// The design check's lines of the run summary.
fn print_design_check(design: &muplc::design_check::DesignCheckReport) {
    let n = &design.nominal;
    let number = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "none".to_string(), |v| format!("{v:.1}{unit}"))
    };
    println!(
        "design check ({}): PM {}, GM {}, disk margin {:.3}, peak |S| {:.2}, |T| {:.2}, min damping {}, robust stability ‖W_M T‖∞ {:.3}, {} sampled loops {}",
        if design.passed { "passed" } else { "FAILED" },
        number(n.margins.phase_margin_deg, "°"),
        number(n.margins.gain_margin_db, " dB"),
        n.disk.alpha,
        n.peaks.sensitivity.value,
        n.peaks.complementary_sensitivity.value,
        n.poles
            .min_damping
            .map_or_else(|| "none".to_string(), |z| format!("{z:.3}")),
        design.robust.stability_peak.value,
        design.samples.len(),
        if design.samples.iter().all(|s| s.figures.poles.stable) {
            "all stable"
        } else {
            "NOT all stable"
        }
    );
    for c in &design.checks {
        if !c.passed {
            println!("  FAIL {}", c.describe());
        } else if let Some(note) = &c.note {
            println!("  note on {}: {note}", c.name);
        }
    }
}

fn simulate(global: Global, config_path: Option<&Path>, output: &Path) -> Result<(), Failure> {
    let (config, _) = load_config(config_path)?;
    let data = pipeline::simulated_experiment(&config)?;
    let mut written = Vec::new();
    for (name, set) in [
        ("identification.csv", &data.estimation),
        ("validation.csv", &data.validation),
    ] {
        let mut bytes = Vec::new();
        set.write_csv(&mut bytes)
            .map_err(|e| Failure::Failed(e.into()))?;
        let path = output.join(name);
        write_output_file(&path, &bytes)?;
        written.push(path);
    }
    if global.json {
        println!(
            "{}",
            json!({
                "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "samples": data.estimation.len(),
                "ts": data.estimation.ts,
            })
        );
    } else if !global.quiet {
        for path in &written {
            println!(
                "wrote {} ({} samples at Ts = {} s)",
                path.display(),
                data.estimation.len(),
                data.estimation.ts
            );
        }
    }
    Ok(())
}

/// The model file of `identify`: the data and the identified model.
#[derive(serde::Serialize, serde::Deserialize)]
struct ModelFile {
    muplc_version: String,
    config_hash: String,
    data: ExperimentData,
    identification: Identification,
}

/// The controller file of `synth`.
#[derive(serde::Serialize, serde::Deserialize)]
struct SynthFile {
    muplc_version: String,
    config_hash: String,
    model: ModelFile,
    synthesis: pipeline::Synthesis,
    antiwindup: pipeline::AntiWindup,
}

/// Checks a model file read from disk beyond its JSON shape, as the
/// identification that writes it guarantees: its data sets (lengths,
/// finite values in range, the record limit) and its transfer functions
/// (finite, a nonzero denominator, no higher order than identification
/// fits). Errors name the file and the key.
fn check_model_file(path: &Path, model: &ModelFile) -> Result<(), Failure> {
    use muplc::lti::TransferFunction;
    let bad = |key: &str, message: String| {
        Failure::Input(anyhow::anyhow!(
            "{}: key `{key}`: {message}",
            path.display()
        ))
    };
    for (key, set) in [
        ("data.estimation", &model.data.estimation),
        ("data.validation", &model.data.validation),
    ] {
        set.validate().map_err(|e| bad(key, e.to_string()))?;
    }
    let uncertain = &model.identification.uncertain;
    // G = q^-nk B/F: its order is at most nk + nb - 1 or nf; W_M is fitted
    // by the magnitude-fit kernel.
    let g_order = 10 * muplc::ident::options::MAX_ORDER + muplc::ident::options::MAX_ORDER;
    let w_order = muplc::lti::magnitude_fit::MAX_MAGNITUDE_FIT_ORDER;
    for (key, tf, max) in [
        ("identification.uncertain.g", &uncertain.g, g_order),
        ("identification.uncertain.w_m", &uncertain.w_m, w_order),
    ] {
        TransferFunction::new(tf.num.clone(), tf.den.clone(), tf.domain)
            .map_err(|e| bad(key, e.to_string()))?;
        let order = tf.num.len().max(tf.den.len()).saturating_sub(1);
        if order > max {
            return Err(bad(
                key,
                format!("order {order} is above {max}, the highest identification fits"),
            ));
        }
    }
    Ok(())
}

fn identify(
    global: Global,
    config_path: Option<&Path>,
    data: Option<&Path>,
    validation: Option<&Path>,
    output: &Path,
) -> Result<(), Failure> {
    let (config, base) = load_config(config_path)?;
    let data = experiment(&config, &base, data, validation)?;
    let mut bar = Bar::new(global);
    let outcome = pipeline::identify(&config, &data, &mut bar);
    bar.finish();
    let identification = outcome?;
    let file = ModelFile {
        muplc_version: env!("CARGO_PKG_VERSION").to_string(),
        config_hash: config.hash(),
        data,
        identification,
    };
    write_output_file(output, &to_json(&file)?)?;
    let m = &file.identification.model;
    if global.json {
        println!(
            "{}",
            json!({
                "file": output.display().to_string(),
                "fit_validation": m.validation.fit_validation_nrmse,
                "lambda": m.lambda,
                "residuals_white": m.validation.residuals.residuals_white,
                "residuals_independent_of_input": m.validation.residuals.residuals_independent_of_input,
            })
        );
    } else if !global.quiet {
        println!(
            "BJ{:?} nk={}: fit {:.1} % on validation data, λ̂ = {:.4e}; {}",
            m.bj.orders(),
            m.bj.nk,
            m.validation.fit_validation_nrmse,
            m.lambda,
            m.validation.verdict
        );
        println!("wrote {}", output.display());
    }
    Ok(())
}

fn synth(
    global: Global,
    config_path: Option<&Path>,
    model: &Path,
    output: &Path,
) -> Result<(), Failure> {
    let (config, _) = load_config(config_path)?;
    let model_path = model;
    let model: ModelFile = read_json(model_path)?;
    check_model_file(model_path, &model)?;
    let mut bar = Bar::new(global);
    let outcome = pipeline::synthesize(&config, &model.identification.uncertain, &mut bar)
        .and_then(|synthesis| {
            pipeline::anti_windup(
                &config,
                &model.identification,
                &synthesis,
                &model.data,
                &mut bar,
            )
            .map(|aw| (synthesis, aw))
        });
    bar.finish();
    let (synthesis, antiwindup) = outcome?;
    let file = SynthFile {
        muplc_version: env!("CARGO_PKG_VERSION").to_string(),
        config_hash: config.hash(),
        model,
        synthesis,
        antiwindup,
    };
    write_output_file(output, &to_json(&file)?)?;
    let dk = &file.synthesis.dk;
    if global.json {
        println!(
            "{}",
            json!({
                "file": output.display().to_string(),
                "peak_mu": dk.peak_mu,
                "reduced_order": file.synthesis.reduced.order,
                "anti_windup": file.antiwindup.reduced.choice,
            })
        );
    } else if !global.quiet {
        println!(
            "peak μ {:.4} (order {}), reduced to order {}; anti-windup M = {}",
            dk.peak_mu,
            dk.controller.k.order(),
            file.synthesis.reduced.order,
            file.antiwindup.reduced.choice
        );
        println!("wrote {}", output.display());
    }
    Ok(())
}

fn generate(
    global: Global,
    config_path: Option<&Path>,
    controller: &Path,
    output: Option<&Path>,
) -> Result<(), Failure> {
    let (config, _) = load_config(config_path)?;
    let file: SynthFile = read_json(controller)?;
    file.antiwindup
        .discrete
        .validate()
        .with_context(|| format!("{}: antiwindup.discrete", controller.display()))
        .map_err(input)?;
    let dir = output
        .map(Path::to_path_buf)
        .unwrap_or_else(|| config.resolve_dir(&config.output.plc_dir));
    let inputs = config_path
        .map(Path::to_path_buf)
        .into_iter()
        .chain([controller.to_path_buf()])
        .collect();
    let claim = Claim::new(&[&dir], &Protected { inputs }).map_err(output_failure)?;
    let description = format!(
        "{}: mu-controller of order {} reduced to {}, anti-windup M = {}",
        config.name,
        file.synthesis.dk.controller.k.order(),
        file.synthesis.reduced.order,
        file.antiwindup.reduced.choice
    );
    let mut bar = Bar::new(global);
    let plant_interface = pipeline::plant_interface(&file.model.data, &file.model.identification);
    let outcome = pipeline::design_check(
        &config,
        &file.model.identification.uncertain,
        &file.synthesis,
        &file.antiwindup,
        &mut bar,
    )
    .and_then(|design| {
        let code = pipeline::generate_code(
            &config,
            &file.antiwindup.discrete,
            &plant_interface,
            &description,
            design.header_warning(),
            &file.antiwindup.evaluation.plant,
            &mut bar,
        )?;
        Ok((design, code))
    });
    bar.finish();
    let (design, code) = outcome?;
    if !global.quiet && !global.json {
        print_design_check(&design);
    }
    plc_gate(&config, &code, &design).map_err(|reason| {
        Failure::Failed(anyhow::anyhow!(
            "{reason}; {} is left as it was",
            dir.display()
        ))
    })?;
    let set = plc_set(&dir, &config, &code, &file.antiwindup.discrete)?;
    let written = set_paths(&set);
    claim.commit(&[set]).map_err(output_failure)?;
    if global.json {
        println!(
            "{}",
            json!({
                "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "verification_passed": code.verification.passed(),
                "software_in_the_loop_bit_identical": code.sil.bit_identical,
                "design_check_passed": design.passed,
                "design_check": design.summary,
            })
        );
    } else if !global.quiet {
        for path in &written {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

fn verify(global: Global, st_file: &Path, controller: Option<&Path>) -> Result<(), Failure> {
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
    let (report, sil) =
        match pipeline::verify_source(&source, &st_file.display().to_string(), &file) {
            Ok(result) => result,
            Err(e) => {
                return Err(Failure::Failed(
                    anyhow::Error::from(e)
                        .context(format!("{}: verification failed", st_file.display())),
                ));
            }
        };
    let passed = report.passed() && sil.bit_identical;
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

fn check(global: Global, file: &Path) -> Result<(), Failure> {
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

impl From<muplc::robustness::RobustnessError> for Failure {
    fn from(e: muplc::robustness::RobustnessError) -> Self {
        if e.is_input_error() {
            Failure::Input(e.into())
        } else {
            Failure::Failed(e.into())
        }
    }
}

/// `muplc robustness`: the campaign, one shard of it, the merge of its
/// shards, or one valve again.
fn robustness(global: Global, args: &RobustnessArgs) -> Result<(), Failure> {
    use muplc::robustness::{self as rb, Campaign, CampaignResults, Shard};
    let (config, base) = load_config(args.config.as_deref())?;
    let options = &config.robustness;
    let threads = match args.threads {
        Some(0) => {
            return Err(input(anyhow::anyhow!(
                "--threads 0: needs at least one thread"
            )));
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    if let Some(k) = args.valve
        && k >= options.valves
    {
        return Err(input(anyhow::anyhow!(
            "--valve {k}: the campaign has valves 0..{} (robustness.valves = {})",
            options.valves.saturating_sub(1),
            options.valves
        )));
    }
    let limits = rb::effective_limits(&options.limits, &config.design_check);
    let report_dir = config.resolve_dir(&options.report_dir);
    let reproduce = format!(
        "muplc robustness {} --valve",
        args.config
            .as_deref()
            .map_or_else(String::new, |p| p.display().to_string())
    );
    let title = format!("muplc robustness campaign: {}", config.name);

    // The report of a whole campaign, written as one output set.
    let write_report = |claim: muplc::output::Claim,
                        results: &CampaignResults|
     -> Result<rb::RobustnessSummary, Failure> {
        let summary = rb::summarize(results, &limits, options.worst_listed);
        let files = muplc::report::robustness::build(&summary, results, &title, &reproduce)
            .context("building the robustness report")
            .map_err(failed)?;
        let set = muplc::report::file_set(&report_dir, &config.hash(), files);
        claim.commit(&[set]).map_err(output_failure)?;
        Ok(summary)
    };

    let summary = if !args.merge.is_empty() {
        let claim = claim_outputs(&[&report_dir], &config, args.config.as_deref(), &base)?;
        let shards = args
            .merge
            .iter()
            .map(|p| read_json::<CampaignResults>(p))
            .collect::<Result<Vec<_>, _>>()?;
        let names: Vec<String> = args.merge.iter().map(|p| p.display().to_string()).collect();
        let results = rb::merge(shards, &names)?;
        if results.header.config_hash != config.hash() {
            return Err(input(anyhow::anyhow!(
                "the shards were run with config hash {}, this config has {}",
                results.header.config_hash,
                config.hash()
            )));
        }
        write_report(claim, &results)?
    } else {
        let claim = match (args.valve, shard) {
            (None, None) => Some(claim_outputs(
                &[&report_dir],
                &config,
                args.config.as_deref(),
                &base,
            )?),
            _ => None,
        };
        let mut bar = Bar::new(global);
        bar.stage(if config.data.is_some() {
            "reading the measured data"
        } else {
            "simulating the identification experiment"
        });
        let data = experiment(&config, &base, None, None);
        let outcome = data.and_then(|data| Ok(pipeline::run(&config, data, &mut bar)?));
        bar.finish();
        let run = outcome?;
        let campaign = Campaign::new(rb::input_from_run(&config, &run)?)?;
        if let Some(k) = args.valve {
            print_valve(&campaign, k);
            return Ok(());
        }
        let results = campaign_results(global, &campaign, shard, threads);
        match (shard, claim) {
            (Some(s), _) => {
                let path = args.output.clone().unwrap_or_else(|| {
                    PathBuf::from(format!("robustness-shard-{}-of-{}.json", s.index, s.count))
                });
                write_output_file(&path, &to_json(&results)?)?;
                if !global.quiet {
                    println!(
                        "shard {}/{}: {} valves, wrote {}",
                        s.index,
                        s.count,
                        results.valves.len(),
                        path.display()
                    );
                }
                return Ok(());
            }
            (None, Some(claim)) => write_report(claim, &results)?,
            (None, None) => return Err(failed(anyhow::anyhow!("no output claimed"))),
        }
    };
    if global.json {
        println!(
            "{}",
            serde_json::to_string(&summary)
                .context("serializing")
                .map_err(failed)?
        );
    } else if !global.quiet {
        for c in &summary.controllers {
            println!(
                "{}{}: {} of {} valves pass every step ({:.1} %)",
                c.name,
                if c.shipped { " (shipped)" } else { "" },
                c.valves_passed,
                summary.valves,
                100.0 * c.pass_rate
            );
        }
        println!(
            "reference check: {} of {} valves bit-identical",
            summary.reference.bit_identical, summary.reference.valves_checked
        );
        println!("wrote {}", report_dir.join("index.html").display());
    }
    if summary.verified() {
        Ok(())
    } else {
        Err(failed(anyhow::anyhow!(
            "the campaign did not verify: {}",
            summary
                .reference
                .first_difference
                .clone()
                .unwrap_or_else(|| "a valve or a run failed (see valves.csv)".to_string())
        )))
    }
}

/// The campaign (or one shard) on `threads` threads, with a progress bar
/// and ETA on stderr unless quiet.
fn campaign_results(
    global: Global,
    campaign: &muplc::robustness::Campaign,
    shard: Option<muplc::robustness::Shard>,
    threads: usize,
) -> muplc::robustness::CampaignResults {
    let valves = campaign.input().options.valves;
    let total = shard.map_or(valves, |s| s.valves(valves).len());
    let progress = if global.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
    };
    progress.set_style(
        ProgressStyle::with_template("[{elapsed}] {bar:40} {pos}/{len} valves, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results = campaign.results(shard, threads, &|done| progress.set_position(done as u64));
    progress.finish_and_clear();
    results
}

/// Valve `k` of the campaign: its parameters and the figures of each step.
fn print_valve(campaign: &muplc::robustness::Campaign, k: usize) {
    let result = campaign.run_valve(k);
    println!("valve {k} (seed {})", result.seed);
    for p in &result.parameters {
        println!("  {} = {:e}", p.name, p.value);
    }
    if let Some(failure) = &result.failure {
        println!("  not built: {failure}");
    }
    let names = &campaign.header().controllers;
    for s in &result.steps {
        let name = &names[s.controller].name;
        match &s.figures {
            Some(f) => println!(
                "  {name}, {} mm: overshoot {:.2} %, rise {}, settling {}, steady-state error {:.4} mm, limit cycle {:.4} mm, saturated {:.1} %, peak |u| {:.3}",
                s.amplitude_mm,
                f.overshoot_percent,
                f.rise_time.map_or("—".to_string(), |t| format!("{t:.3} s")),
                f.settling_time
                    .map_or("not settled".to_string(), |t| format!("{t:.3} s")),
                f.steady_state_error,
                f.ripple_amplitude,
                100.0 * s.saturated_fraction,
                s.peak_abs_u
            ),
            None => println!(
                "  {name}, {} mm: failed: {}",
                s.amplitude_mm,
                s.failure.as_deref().unwrap_or("?")
            ),
        }
    }
    if let Some(check) = &result.reference_check {
        println!(
            "  Rust reference: {}",
            if check.bit_identical {
                "bit-identical".to_string()
            } else {
                check.first_difference.clone().unwrap_or_default()
            }
        );
    }
}

#[cfg(test)]
mod tests {
    use super::{Claim, Failure, FileSet, Protected, commit_run, describe};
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

    #[derive(Debug, thiserror::Error)]
    #[error("the inner fact")]
    struct Inner;

    #[derive(Debug, thiserror::Error)]
    #[error("stage: {0}")]
    struct Quoting(#[from] Inner);

    #[test]
    fn a_cause_quoted_by_its_parent_is_said_once() {
        let quoted = anyhow::Error::from(Quoting(Inner)).context("file.toml");
        assert_eq!(describe(&quoted), "file.toml: stage: the inner fact");
        let plain = anyhow::Error::from(Inner).context("reading x");
        assert_eq!(describe(&plain), "reading x: the inner fact");
    }
}
