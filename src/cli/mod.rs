//! The `muplc` command line: the clap arguments of every subcommand, the
//! [`Failure`] a subcommand ends in and its exit code, and the dispatch to
//! one file per subcommand (`config`, which only prints the effective
//! config, is answered here). The shared helpers are in [`common`], the
//! model and controller files in [`files`].
//!
//! Exit codes: 0 success; 1 a stage could not finish or a check failed
//! (diagnostics in an ST file, verification of generated code); 2 bad input
//! (arguments, config, data files).

mod check;
mod common;
mod files;
mod generate;
mod identify;
mod robustness;
mod run;
mod simulate;
mod synth;
mod verify;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use check::check;
use common::load_config;
use generate::generate;
use identify::identify;
use robustness::robustness;
use run::run;
use simulate::simulate;
use synth::synth;
use verify::verify;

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

pub(crate) fn main() -> ExitCode {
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

#[cfg(test)]
mod tests {
    use super::describe;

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
