//! The muplc configuration: one TOML file whose sections follow the stages.
//!
//! Every key is optional and has the default that `examples/spool_valve.toml`
//! documents; unknown keys are rejected so that a misspelt key is an error,
//! not a silently ignored setting. Errors name the file, the key path and
//! the reason (and, for syntax errors, the line).
//!
//! Paths of measured data (`data`, `validation_data`) are relative to the
//! directory of the config file; output directories are relative to the
//! working directory.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::actuator::ActuatorOptions;
use crate::antiwindup::{
    AntiWindupError, AntiWindupOptions, EvaluationOptions, EvaluationPlant, MChoice,
};
use crate::codegen::CodegenOptions;
use crate::design_check::DesignCheckOptions;
use crate::ident::IdentOptions;
use crate::plant::{ExperimentConfig, SimulationOptions, SpoolValveParams};
use crate::robustness::RobustnessOptions;
use crate::synth::{ReductionOptions, SynthesisOptions, WeightsConfig};
use crate::verify::VerificationOptions;

pub mod limits;

/// Where a run writes its files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Directory for the generated PLC files; `{name}` is replaced by the
    /// run's name. Default `plc-out/{name}`.
    pub plc_dir: String,
    /// Directory for report.json, the figures and index.html. Default
    /// `muplc-out/{name}`.
    pub report_dir: String,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            plc_dir: "plc-out/{name}".to_string(),
            report_dir: "muplc-out/{name}".to_string(),
        }
    }
}

/// The measured records of `data`: `data = "a.csv"` or
/// `data = ["a.csv", "b.csv", …]`. The first is the estimation record (and,
/// without `validation_data`, its second half validates); every further
/// one is a record for the uncertainty bound: its relative deviation
/// |G_a/G − 1| from the identified G joins the paper's kσ band in the bound
/// that W_M covers ([`crate::ident::coverage`]). One file is written back
/// as a string, so both spellings of one file are one config (one hash).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DataFiles(Vec<PathBuf>);

impl DataFiles {
    /// The files as written, estimation record first.
    pub fn all(&self) -> &[PathBuf] {
        &self.0
    }

    /// The estimation record (`None` only for an empty list, which
    /// [`Config::validate`] refuses).
    pub fn estimation(&self) -> Option<&Path> {
        self.0.first().map(PathBuf::as_path)
    }

    /// The records for the uncertainty bound: every file after the first.
    pub fn uncertainty_records(&self) -> &[PathBuf] {
        self.0.get(1..).unwrap_or(&[])
    }
}

impl From<Vec<PathBuf>> for DataFiles {
    fn from(files: Vec<PathBuf>) -> Self {
        DataFiles(files)
    }
}

impl From<PathBuf> for DataFiles {
    fn from(file: PathBuf) -> Self {
        DataFiles(vec![file])
    }
}

impl From<&str> for DataFiles {
    fn from(file: &str) -> Self {
        DataFiles(vec![PathBuf::from(file)])
    }
}

impl Serialize for DataFiles {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self.0.as_slice() {
            [one] => one.serialize(serializer),
            many => many.serialize(serializer),
        }
    }
}

impl<'de> Deserialize<'de> for DataFiles {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Files;
        impl<'de> serde::de::Visitor<'de> for Files {
            type Value = DataFiles;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a CSV path or a list of CSV paths")
            }
            fn visit_str<E: serde::de::Error>(self, file: &str) -> Result<DataFiles, E> {
                Ok(DataFiles::from(file))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<DataFiles, A::Error> {
                let mut files = Vec::new();
                while let Some(file) = seq.next_element::<PathBuf>()? {
                    files.push(file);
                }
                Ok(DataFiles(files))
            }
        }
        deserializer.deserialize_any(Files)
    }
}

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Name of the run: used in output paths and titles. An IEC-safe
    /// identifier fragment: letters, digits and `_`.
    pub name: String,
    /// Measured identification data (CSV with columns t,u,y) that replaces
    /// the embedded plant's experiment: one file, or a list whose first
    /// file is the estimation record and whose further files are records
    /// for the uncertainty bound ([`DataFiles`]). Relative to the config
    /// file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub data: Option<DataFiles>,
    /// Measured validation data; without it the second half of `data` is
    /// used for validation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation_data: Option<PathBuf>,
    /// Unit of the measured u (e.g. "V"), for every label, message and the
    /// ST comments; a CSV header annotation `u[V]` must agree with it.
    /// Only with `data`: the embedded valve's u is the duty, "1".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u_unit: Option<String>,
    /// Unit of the measured y (e.g. "degC"); the embedded valve's is "mm".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_unit: Option<String>,
    pub output: OutputConfig,
    /// Physical parameters of the embedded spool valve.
    pub plant: SpoolValveParams,
    /// Sample time, integrator step and sensor noise of the simulation.
    pub simulation: SimulationOptions,
    /// The open-loop identification experiment on the embedded plant.
    pub experiment: ExperimentConfig,
    /// The map between the controller's output and the valve (dead-band
    /// compensation).
    pub actuator: ActuatorOptions,
    /// ARX search, Box–Jenkins PEM, validation and W_M.
    pub identification: IdentOptions,
    /// The performance weights W_e and W_u.
    pub weights: WeightsConfig,
    /// γ-iteration, μ grid and D-K iteration.
    pub synthesis: SynthesisOptions,
    /// Balanced reduction of the μ-controller.
    pub reduction: ReductionOptions,
    /// Anti-windup gain, discretization and realization.
    pub antiwindup: AntiWindupOptions,
    /// The nonlinear closed-loop tests.
    pub evaluation: EvaluationOptions,
    /// The generated code.
    pub codegen: CodegenOptions,
    /// Verification of the generated code by the ST interpreter.
    pub verification: VerificationOptions,
    /// Limits the shipped controller must meet before its PLC files are
    /// written.
    pub design_check: DesignCheckOptions,
    /// The Monte Carlo campaign of `muplc robustness` over the valve's
    /// spread.
    pub robustness: RobustnessOptions,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            name: "spool_valve".to_string(),
            data: None,
            validation_data: None,
            u_unit: None,
            y_unit: None,
            output: OutputConfig::default(),
            plant: SpoolValveParams::default(),
            simulation: SimulationOptions::default(),
            experiment: ExperimentConfig::default(),
            actuator: ActuatorOptions::default(),
            identification: IdentOptions::default(),
            weights: WeightsConfig::default(),
            synthesis: SynthesisOptions::default(),
            reduction: ReductionOptions::default(),
            antiwindup: AntiWindupOptions::default(),
            evaluation: EvaluationOptions::default(),
            codegen: CodegenOptions::default(),
            verification: VerificationOptions::default(),
            design_check: DesignCheckOptions::default(),
            robustness: RobustnessOptions::default(),
        }
    }
}

/// What is wrong with a config.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{file}: cannot read: {message}")]
    Read { file: String, message: String },
    #[error("{file}: {message}")]
    Syntax { file: String, message: String },
    #[error("{file}: key `{key}`: {message}")]
    Key {
        file: String,
        key: String,
        message: String,
    },
    #[error("{file}: [{section}] {message}")]
    Invalid {
        file: String,
        section: &'static str,
        message: String,
    },
    /// A measured data file that cannot serve the run as configured (too
    /// short for the identification, the same file twice).
    #[error("{file}: {message}")]
    Data { file: String, message: String },
}

/// Longest run name: it becomes a directory name and part of the
/// generated code's header line.
pub const MAX_NAME_LENGTH: usize = 64;

/// Keys that a config sets but a run of it does not read, with why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IgnoredKeys {
    /// Why these keys do not apply (e.g. "with measured data (`data`) no
    /// experiment runs on the embedded valve").
    pub reason: String,
    /// Full key paths as written in the file.
    pub keys: Vec<String>,
}

impl IgnoredKeys {
    /// The warning line for the user.
    pub fn warning(&self, file: &str) -> String {
        format!(
            "{file}: {}; these keys are ignored (and not checked): {}",
            self.reason,
            self.keys.join(", ")
        )
    }
}

impl Config {
    /// Parses a config from TOML text; `file` names the source in errors.
    /// The result is validated.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Config, ConfigError> {
        Config::parse_with_warnings(text, file).map(|(config, _)| config)
    }

    /// [`from_toml_str`](Self::from_toml_str), and the keys the file sets
    /// that the run will not read ([`Config::ignored_keys`]).
    pub fn parse_with_warnings(
        text: &str,
        file: &str,
    ) -> Result<(Config, Vec<IgnoredKeys>), ConfigError> {
        let syntax = |e: &dyn std::fmt::Display| ConfigError::Syntax {
            file: file.to_string(),
            message: e.to_string(),
        };
        let written: toml::Table = toml::from_str(text).map_err(|e| syntax(&e))?;
        let deserializer = toml::Deserializer::parse(text).map_err(|e| syntax(&e))?;
        let config: Config = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let key = e.path().to_string();
            let message = e.into_inner().to_string();
            ConfigError::Key {
                file: file.to_string(),
                key,
                message: message.trim_end().to_string(),
            }
        })?;
        config.check_array_lengths(&written, file)?;
        config.validate(file)?;
        let ignored = config.ignored_keys(&written);
        Ok((config, ignored))
    }

    /// serde reads a TOML array into a fixed-length field (a `[lo, hi]`
    /// range) by taking the elements it needs and dropping the rest, so
    /// `na = [1, 2, 3]` would silently be `[1, 2]`: every array written in
    /// the file must come back with its length from the parsed config.
    fn check_array_lengths(&self, written: &toml::Table, file: &str) -> Result<(), ConfigError> {
        let parsed = match toml::Value::try_from(self) {
            Ok(toml::Value::Table(table)) => table,
            _ => return Ok(()),
        };
        fn walk(
            written: &toml::Table,
            parsed: &toml::Table,
            prefix: &str,
        ) -> Option<(String, usize, usize)> {
            for (key, value) in written {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                match (value, parsed.get(key)) {
                    (toml::Value::Table(w), Some(toml::Value::Table(p))) => {
                        if let Some(found) = walk(w, p, &path) {
                            return Some(found);
                        }
                    }
                    (toml::Value::Array(w), Some(toml::Value::Array(p))) if w.len() != p.len() => {
                        return Some((path, w.len(), p.len()));
                    }
                    _ => {}
                }
            }
            None
        }
        match walk(written, &parsed, "") {
            None => Ok(()),
            Some((key, given, expected)) => Err(ConfigError::Key {
                file: file.to_string(),
                key,
                message: format!(
                    "an array of {given} elements where {expected} are expected ({})",
                    if expected == 2 {
                        "[smallest, largest]"
                    } else {
                        "a fixed number of elements"
                    }
                ),
            }),
        }
    }

    /// Whether the identification data are measured (`data` is set) rather
    /// than simulated on the embedded valve.
    pub fn is_measured(&self) -> bool {
        self.data.is_some()
    }

    /// Whether the closed-loop tests and the software-in-the-loop run use
    /// the embedded valve (`[evaluation] plant`): then `[plant]`,
    /// `[simulation]` and the valve's test keys apply.
    pub fn evaluates_on_valve(&self) -> bool {
        self.evaluation.plant.resolve(self.is_measured()) == EvaluationPlant::EmbeddedValve
    }

    /// The keys of `written` (the file as parsed) that this run does not
    /// read: with measured data the whole `[experiment]`; with the tests on
    /// the identified model the embedded valve's `[plant]`, `[simulation]`
    /// (but `ts`, the controller's sample time) and the valve's test keys;
    /// with the tests on the valve `[evaluation.model]`.
    pub fn ignored_keys(&self, written: &toml::Table) -> Vec<IgnoredKeys> {
        let mut out = Vec::new();
        // A key written with its default value changes nothing (the
        // documented examples spell every default out): no warning.
        let defaults = match toml::Value::try_from(Config::default()) {
            Ok(toml::Value::Table(table)) => table,
            _ => toml::Table::new(),
        };
        let lookup = |table: &toml::Table, path: &str| -> Option<toml::Value> {
            let mut parts = path.split('.');
            let mut value = table.get(parts.next()?)?;
            for part in parts {
                value = value.as_table()?.get(part)?;
            }
            Some(value.clone())
        };
        let mut collect = |reason: String, selected: &dyn Fn(&str) -> bool| {
            let mut keys = Vec::new();
            leaf_paths(written, "", &mut keys);
            keys.retain(|k| selected(k) && lookup(written, k) != lookup(&defaults, k));
            if !keys.is_empty() {
                out.push(IgnoredKeys { reason, keys });
            }
        };
        let under =
            |key: &str, section: &str| key == section || key.starts_with(&format!("{section}."));
        if self.is_measured() {
            collect(
                "with measured data (`data`) no identification experiment runs on the \
                 embedded valve"
                    .to_string(),
                &|k| under(k, "experiment"),
            );
        }
        if self.evaluates_on_valve() {
            collect(
                "the closed-loop tests run on the embedded valve (`evaluation.plant`)".to_string(),
                &|k| under(k, "evaluation.model"),
            );
        } else {
            collect(
                "the closed-loop tests and the software-in-the-loop run use the identified \
                 model, not the embedded valve (`evaluation.plant`)"
                    .to_string(),
                &|k| {
                    under(k, "plant")
                        || (under(k, "simulation") && k != "simulation.ts")
                        || VALVE_TEST_KEYS.iter().any(|v| under(k, v))
                },
            );
        }
        out
    }

    /// Reads and parses a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        Config::load_with_warnings(path).map(|(config, _)| config)
    }

    /// [`load`](Self::load), the data files checked against each other
    /// ([`check_data_files`]), and the keys the run will not read.
    pub fn load_with_warnings(path: &Path) -> Result<(Config, Vec<IgnoredKeys>), ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let (config, ignored) = Config::parse_with_warnings(&text, &file)?;
        let base = path.parent().unwrap_or(Path::new(""));
        if let Some(data) = &config.data {
            let files: Vec<PathBuf> = data.all().iter().map(|p| base.join(p)).collect();
            let validation = config.validation_data.as_ref().map(|p| base.join(p));
            check_record_files(&files, validation.as_deref(), &file)?;
        }
        Ok((config, ignored))
    }

    /// Checks every value whose validity does not depend on computed
    /// results, before any work; errors name the file and the key. Keys the
    /// run does not read ([`Config::ignored_keys`]) are not checked.
    pub fn validate(&self, file: &str) -> Result<(), ConfigError> {
        let invalid = |section: &'static str, message: String| ConfigError::Invalid {
            file: file.to_string(),
            section,
            message,
        };
        let key_error = |key: &str, message: String| ConfigError::Key {
            file: file.to_string(),
            key: key.to_string(),
            message,
        };
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(key_error(
                "name",
                format!(
                    "`{}` must be a non-empty name of ASCII letters, digits and `_`",
                    self.name
                ),
            ));
        }
        if self.name.len() > MAX_NAME_LENGTH {
            return Err(key_error(
                "name",
                format!(
                    "{} characters; a name has at most {MAX_NAME_LENGTH} (it names the output \
                     directories and the generated code's header)",
                    self.name.len()
                ),
            ));
        }
        if let Some(data) = &self.data {
            // As written; [`Config::load`] compares the files themselves.
            let validation = self.validation_data.as_deref();
            check_record_names(data.all(), validation, file, &|p: &Path| p.to_path_buf())?;
        }
        if self.validation_data.is_some() && self.data.is_none() {
            return Err(key_error(
                "validation_data",
                "is set but `data` is not: validation data belong to measured identification \
                 data; set `data`, or remove `validation_data` (the embedded valve's experiment \
                 simulates its own validation record)"
                    .to_string(),
            ));
        }
        for (key, unit) in [("u_unit", &self.u_unit), ("y_unit", &self.y_unit)] {
            let Some(unit) = unit else { continue };
            if self.data.is_none() {
                return Err(key_error(
                    key,
                    "is set but `data` is not: units belong to measured data; the embedded \
                     valve's u is the duty (1) and its y the spool position (mm)"
                        .to_string(),
                ));
            }
            crate::dataset::check_unit(unit).map_err(|message| key_error(key, message))?;
        }
        let measured = self.is_measured();
        let valve = self.evaluates_on_valve();
        let ts = self.simulation.ts;
        if !measured || valve {
            self.plant
                .validate()
                .map_err(|e| invalid("plant", e.to_string()))?;
            self.simulation
                .validate()
                .map_err(|e| invalid("simulation", e.to_string()))?;
        } else {
            // Only the sample time applies; the integrator settings are the
            // valve's.
            let defaults = SimulationOptions::default();
            SimulationOptions {
                ts,
                substep: defaults.substep.min(ts),
                ..defaults
            }
            .validate()
            .map_err(|e| invalid("simulation", e.to_string()))?;
        }
        if !measured {
            self.experiment
                .validate(ts)
                .map_err(|e| invalid("experiment", e.to_string()))?;
        }
        self.actuator
            .validate()
            .map_err(|e| invalid("actuator", e.to_string()))?;
        self.identification
            .validate()
            .map_err(|e| invalid("identification", e.to_string()))?;
        for (key, weight) in [
            ("weights.performance", &self.weights.performance),
            ("weights.control", &self.weights.control),
        ] {
            crate::synth::weights::weight_transfer_function(key, weight)
                .map_err(|e| invalid("weights", e.to_string()))?;
        }
        self.synthesis
            .validate()
            .map_err(|e| invalid("synthesis", e.to_string()))?;
        self.reduction
            .validate()
            .map_err(|e| invalid("reduction", e.to_string()))?;
        self.antiwindup
            .validate()
            .map_err(|e| invalid("antiwindup", e.to_string()))?;
        if let Some(omega) = self.antiwindup.prewarp {
            let nyquist = std::f64::consts::PI / ts;
            if omega >= nyquist {
                return Err(key_error(
                    "antiwindup.prewarp",
                    format!(
                        "{omega} rad/s is not below the Nyquist frequency π/Ts = {nyquist:.6} \
                         rad/s (simulation.ts = {ts} s)"
                    ),
                ));
            }
        }
        if let MChoice::Terms(terms) = &self.antiwindup.choice
            && let Some(unknown) = terms
                .iter()
                .find(|t| !crate::synth::CONTROL_TERM_NAMES.contains(&t.as_str()))
        {
            return Err(key_error(
                "antiwindup.choice.terms",
                format!(
                    "no control term is named `{unknown}`; the terms are {}",
                    crate::synth::CONTROL_TERM_NAMES
                        .map(|t| format!("\"{t}\""))
                        .join(", ")
                ),
            ));
        }
        if valve {
            self.evaluation.validate().map_err(|e| match e {
                AntiWindupError::InvalidOption {
                    field,
                    value,
                    reason,
                } => key_error(&format!("evaluation.{field}"), format!("{value}: {reason}")),
                other => invalid("evaluation", other.to_string()),
            })?;
            self.evaluation
                .check_sample_time(ts)
                .map_err(|(key, message)| key_error(&key, message))?;
        } else {
            self.evaluation
                .model
                .validate()
                .map_err(|(key, message)| key_error(&key, message))?;
        }
        self.codegen
            .validate()
            .and_then(|()| self.codegen.prefilter.check_sample_time(ts))
            .map_err(|e| invalid("codegen", e.to_string()))?;
        self.verification
            .validate(valve.then_some(ts))
            .map_err(|e| invalid("verification", e))?;
        self.design_check
            .validate()
            .map_err(|e| invalid("design_check", e.to_string()))?;
        // The campaign runs the embedded valve: its spreads are checked
        // against the plant only where the plant applies (the campaign
        // checks them again before it runs).
        if !measured || valve {
            self.robustness
                .validate(&self.plant, &self.simulation)
                .map_err(|e| invalid("robustness", e.to_string()))?;
        }
        crate::config::limits::check(self).map_err(|e| ConfigError::Key {
            file: file.to_string(),
            message: e.detail(),
            key: e.key,
        })?;
        Ok(())
    }

    /// The config with every default written out, in a stable order.
    pub fn canonical_toml(&self) -> String {
        // Serializing plain data structs with string keys cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// SHA-256 of the canonical form: two configs that mean the same run
    /// have the same hash, whatever their layout or omitted defaults.
    pub fn hash(&self) -> String {
        let digest = Sha256::digest(self.canonical_toml().as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// An output directory template with `{name}` filled in.
    pub fn resolve_dir(&self, template: &str) -> PathBuf {
        PathBuf::from(template.replace("{name}", &self.name))
    }
}

/// The keys of the embedded valve's closed-loop tests and software-in-the-
/// loop run (mm and seconds of the valve), unused when the tests run on the
/// identified model.
const VALVE_TEST_KEYS: [&str; 8] = [
    "evaluation.step_amplitudes_mm",
    "evaluation.step_time",
    "evaluation.duration",
    "evaluation.random_reference.amplitude_mm",
    "evaluation.random_reference.bandwidth_hz",
    "evaluation.random_reference.duration",
    "verification.sil_step_mm",
    "verification.sil_duration",
];

/// Every leaf key path of a TOML table (tables recursed, arrays as leaves).
fn leaf_paths(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(child) => leaf_paths(child, &path, out),
            _ => out.push(path),
        }
    }
}

/// The files of `data` (resolved against the config's directory) and
/// `validation_data`: the estimation record and the validation record are
/// two files ([`check_data_files`]), and every record for the uncertainty
/// bound is a file of its own, neither another record of `data` (it would
/// count twice) nor the validation record. Paths that exist are compared
/// after resolving links; others as written.
pub fn check_record_files(
    data: &[PathBuf],
    validation: Option<&Path>,
    file: &str,
) -> Result<(), ConfigError> {
    if let (Some(first), Some(validation)) = (data.first(), validation) {
        check_data_files(first, validation, file)?;
    }
    check_record_names(data, validation, file, &|p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
    })
}

/// The checks of [`check_record_files`] on the paths as `resolve` maps
/// them: the list is not empty, no file comes twice, and no record after
/// the first is the validation record. Errors name `data[k]`.
fn check_record_names(
    data: &[PathBuf],
    validation: Option<&Path>,
    file: &str,
    resolve: &dyn Fn(&Path) -> PathBuf,
) -> Result<(), ConfigError> {
    let key_error = |key: String, message: String| ConfigError::Key {
        file: file.to_string(),
        key,
        message,
    };
    if data.is_empty() {
        return Err(key_error(
            "data".to_string(),
            "is an empty list: give the estimation record first, then any records for the \
             uncertainty bound (`data = [\"estimation.csv\", \"other_amplitude.csv\"]`), or \
             remove `data` to run the embedded valve's experiment"
                .to_string(),
        ));
    }
    let resolved: Vec<PathBuf> = data.iter().map(|p| resolve(p)).collect();
    for (k, path) in resolved.iter().enumerate().skip(1) {
        if let Some(j) = resolved[..k].iter().position(|earlier| earlier == path) {
            return Err(key_error(
                format!("data[{k}]"),
                format!(
                    "names the same file as `data[{j}]` ({}): a record counts once; remove \
                     one of them",
                    data[k].display()
                ),
            ));
        }
        if validation.is_some_and(|v| resolve(v) == *path) {
            return Err(key_error(
                format!("data[{k}]"),
                format!(
                    "names the same file as `validation_data` ({}): the validation record \
                     judges the model and is no record for the uncertainty bound; give \
                     another file",
                    data[k].display()
                ),
            ));
        }
    }
    Ok(())
}

/// `data` and `validation_data` must be two files: a validation on the
/// estimation record would report a fit the model was fitted to. Paths
/// that exist are compared after resolving links; others as written.
pub fn check_data_files(data: &Path, validation: &Path, file: &str) -> Result<(), ConfigError> {
    let resolved = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    if resolved(data) == resolved(validation) {
        return Err(ConfigError::Key {
            file: file.to_string(),
            key: "validation_data".to_string(),
            message: format!(
                "names the same file as `data` ({}): a validation on the estimation record \
                 measures nothing; give a separate record, or remove `validation_data` to \
                 validate on the second half of `data`",
                data.display()
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Config, ConfigError> {
        Config::from_toml_str(text, "test.toml")
    }

    #[test]
    fn empty_config_is_the_default() {
        assert_eq!(parse("").unwrap(), Config::default());
    }

    #[test]
    fn canonical_form_round_trips() {
        let config = Config::default();
        let back = parse(&config.canonical_toml()).unwrap();
        assert_eq!(back, config);
    }

    #[test]
    fn hash_ignores_layout_and_omitted_defaults() {
        let explicit = format!("name = \"spool_valve\"\n{}", "");
        assert_eq!(parse(&explicit).unwrap().hash(), Config::default().hash());
        let changed = parse("name = \"other\"").unwrap();
        assert_ne!(changed.hash(), Config::default().hash());
        assert_eq!(Config::default().hash().len(), 64);
    }

    #[test]
    fn unknown_key_names_its_path() {
        let err = parse("[plant]\nmoving_mas = 0.1\n").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("moving_mas"), "{text}");
        assert!(text.contains("plant"), "{text}");
    }

    #[test]
    fn wrong_type_names_its_path() {
        let err = parse("[simulation]\nts = \"fast\"\n").unwrap_err();
        match &err {
            ConfigError::Key { key, .. } => assert_eq!(key, "simulation.ts"),
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn negative_sample_time_is_invalid() {
        let err = parse("[simulation]\nts = -0.01\n").unwrap_err();
        let text = err.to_string();
        assert!(
            matches!(
                err,
                ConfigError::Invalid {
                    section: "simulation",
                    ..
                }
            ),
            "{text}"
        );
        assert!(text.contains("ts"), "{text}");
    }

    #[test]
    fn syntax_error_gives_the_line() {
        let err = parse("name = \"a\"\n[plant\n").unwrap_err();
        assert!(matches!(err, ConfigError::Syntax { .. }), "{err}");
        assert!(err.to_string().contains("line 2"), "{err}");
    }

    #[test]
    fn bad_name_is_rejected() {
        assert!(parse("name = \"a/b\"").is_err());
        assert!(parse("name = \"\"").is_err());
    }

    #[test]
    fn output_templates_fill_in_the_name() {
        let c = parse("name = \"bench_1\"").unwrap();
        assert_eq!(
            c.resolve_dir(&c.output.plc_dir),
            PathBuf::from("plc-out/bench_1")
        );
    }

    #[test]
    fn a_design_check_limit_out_of_range_names_its_key() {
        let err = parse("[design_check]\nmin_gain_margin_db = -3.0\n").unwrap_err();
        assert!(
            matches!(
                err,
                ConfigError::Invalid {
                    section: "design_check",
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("min_gain_margin_db"), "{err}");
        let err = parse("[design_check]\nship_failing = true\n").unwrap_err();
        assert!(err.to_string().contains("ship_failing"), "{err}");
        let c = parse("[design_check]\nmax_overshoot_percent = 10.0\nship_failing_design = true\n")
            .unwrap();
        assert_eq!(c.design_check.max_overshoot_percent, Some(10.0));
        assert!(c.design_check.ship_failing_design);
    }

    /// serde would read `[1, 2, 3]` into a `[lo, hi]` range as `[1, 2]`.
    #[test]
    fn an_array_of_the_wrong_length_names_its_key() {
        match parse("[identification.arx]\nna = [1, 2, 3]\n") {
            Err(ConfigError::Key { key, message, .. }) => {
                assert_eq!(key, "identification.arx.na");
                assert!(
                    message.contains("3 elements where 2 are expected"),
                    "{message}"
                );
            }
            other => panic!("{other:?}"),
        }
        // Too short is serde's own error, with the key.
        match parse("[identification.arx]\nnb = [4]\n") {
            Err(ConfigError::Key { key, .. }) => assert_eq!(key, "identification.arx.nb"),
            other => panic!("{other:?}"),
        }
        // Lists of any length pass.
        assert!(parse("[evaluation]\nstep_amplitudes_mm = [1.0, 2.0, 3.0]\n").is_ok());
    }

    /// Keys that do not apply are reported unless they hold their default
    /// (the examples spell every default out).
    #[test]
    fn ignored_keys_are_those_set_to_other_values() {
        let text = "data = \"x.csv\"\n[experiment]\nduration = 60.0\nchirp_end_hz = 1e6\n\
                    [plant]\nmoving_mass = 0.2\n[simulation]\nts = 0.05\n";
        let (config, ignored) = Config::parse_with_warnings(text, "t.toml").unwrap();
        assert!(config.is_measured() && !config.evaluates_on_valve());
        let keys: Vec<&str> = ignored
            .iter()
            .flat_map(|i| i.keys.iter().map(String::as_str))
            .collect();
        assert_eq!(keys, ["experiment.chirp_end_hz", "plant.moving_mass"]);
        let (_, none) =
            Config::parse_with_warnings("[experiment]\nchirp_end_hz = 10.0\n", "t.toml").unwrap();
        assert!(
            none.iter()
                .all(|i| !i.keys.iter().any(|k| k.starts_with("experiment")))
        );
    }

    #[test]
    fn units_belong_to_measured_data_and_are_checked() {
        let c = parse("data = \"a.csv\"\nu_unit = \"V\"\ny_unit = \"degC\"\n").unwrap();
        assert_eq!(c.u_unit.as_deref(), Some("V"));
        assert_eq!(parse(&c.canonical_toml()).unwrap(), c);
        let key = |text: &str| match parse(text) {
            Err(ConfigError::Key { key, message, .. }) => (key, message),
            other => panic!("{text}: {other:?}"),
        };
        let (k, m) = key("y_unit = \"mm\"\n");
        assert_eq!(k, "y_unit");
        assert!(m.contains("`data` is not"), "{m}");
        let (k, m) = key("data = \"a.csv\"\nu_unit = \"°C\"\n");
        assert_eq!(k, "u_unit");
        assert!(m.contains("degC"), "{m}");
        let (k, _) = key("data = \"a.csv\"\nu_unit = \"\"\n");
        assert_eq!(k, "u_unit");
    }

    /// `data` is one path or a list; one file is one config whichever way
    /// it is written, and the list survives the canonical TOML and the
    /// JSON that the model and controller files embed.
    #[test]
    fn data_is_a_path_or_a_list_of_records() {
        let one = parse("data = \"a.csv\"\n").unwrap();
        let data = one.data.as_ref().unwrap();
        assert_eq!(data.estimation(), Some(Path::new("a.csv")));
        assert!(data.uncertainty_records().is_empty());
        let listed = parse("data = [\"a.csv\"]\n").unwrap();
        assert_eq!(listed, one);
        assert_eq!(listed.hash(), one.hash());
        assert!(one.canonical_toml().contains("data = \"a.csv\""));

        let many = parse("data = [\"a.csv\", \"b.csv\", \"sub/c.csv\"]\n").unwrap();
        let data = many.data.as_ref().unwrap();
        assert_eq!(data.estimation(), Some(Path::new("a.csv")));
        assert_eq!(
            data.uncertainty_records(),
            [PathBuf::from("b.csv"), PathBuf::from("sub/c.csv")]
        );
        assert_ne!(many.hash(), one.hash());
        assert_eq!(parse(&many.canonical_toml()).unwrap(), many);
        let json = serde_json::to_string(&many).unwrap();
        let back: Config = serde_json::from_str(&json).unwrap();
        assert_eq!(back, many);
        assert_eq!(back.hash(), many.hash());
        let json = serde_json::to_string(&one).unwrap();
        assert_eq!(serde_json::from_str::<Config>(&json).unwrap(), one);
    }

    #[test]
    fn a_bad_list_of_records_names_its_key() {
        let key = |text: &str| match parse(text) {
            Err(ConfigError::Key { key, message, .. }) => (key, message),
            other => panic!("{text}: {other:?}"),
        };
        let (k, m) = key("data = []\n");
        assert_eq!(k, "data");
        assert!(m.contains("empty list"), "{m}");
        let (k, m) = key("data = [\"a.csv\", \"b.csv\", \"b.csv\"]\n");
        assert_eq!(k, "data[2]");
        assert!(m.contains("same file as `data[1]`"), "{m}");
        let (k, m) = key("data = [\"a.csv\", \"v.csv\"]\nvalidation_data = \"v.csv\"\n");
        assert_eq!(k, "data[1]");
        assert!(m.contains("same file as `validation_data`"), "{m}");
        let (k, _) = key("data = [\"a.csv\", 3]\n");
        assert_eq!(k, "data[1]");
        let (k, _) = key("data = 3\n");
        assert_eq!(k, "data");
    }

    /// The files themselves are compared when the config is loaded: two
    /// spellings of one file are one file.
    #[test]
    fn the_same_record_under_two_names_is_refused_on_load() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["a.csv", "b.csv"] {
            std::fs::write(dir.path().join(name), "t,u,y\n").unwrap();
        }
        let config = dir.path().join("c.toml");
        std::fs::write(&config, "data = [\"a.csv\", \"b.csv\", \"./b.csv\"]\n").unwrap();
        match Config::load(&config) {
            Err(ConfigError::Key { key, .. }) => assert_eq!(key, "data[2]"),
            other => panic!("{other:?}"),
        }
        std::fs::write(&config, "data = [\"a.csv\", \"./a.csv\"]\n").unwrap();
        match Config::load(&config) {
            Err(ConfigError::Key { key, .. }) => assert_eq!(key, "data[1]"),
            other => panic!("{other:?}"),
        }
        std::fs::write(&config, "data = [\"a.csv\", \"b.csv\"]\n").unwrap();
        assert!(Config::load(&config).is_ok());
    }

    /// Every key path of a TOML document (tables recursed, arrays as leaves).
    fn key_paths(value: &toml::Value, prefix: &str, out: &mut Vec<String>) {
        if let toml::Value::Table(table) = value {
            for (key, child) in table {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                if child.is_table() {
                    key_paths(child, &path, out);
                } else {
                    out.push(path);
                }
            }
        }
    }

    /// `examples/spool_valve.toml` documents every default: it means the
    /// default config, and it names every key that the canonical form has.
    #[test]
    fn the_default_example_spells_out_every_default() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/spool_valve.toml");
        let text = std::fs::read_to_string(&path).expect("examples/spool_valve.toml");
        assert_eq!(parse(&text).unwrap(), Config::default());
        let mut documented = Vec::new();
        let table: toml::Table = toml::from_str(&text).unwrap();
        key_paths(&toml::Value::Table(table), "", &mut documented);
        let mut canonical = Vec::new();
        let table: toml::Table = toml::from_str(&Config::default().canonical_toml()).unwrap();
        key_paths(&toml::Value::Table(table), "", &mut canonical);
        documented.sort();
        canonical.sort();
        assert_eq!(documented, canonical);
        // Each key line follows a comment or another key of its group.
        let lines: Vec<&str> = text.lines().collect();
        for (k, line) in lines.iter().enumerate() {
            if line.contains(" = ") && !line.starts_with('#') && k > 0 {
                let before = lines[k - 1];
                assert!(
                    !before.trim().is_empty(),
                    "line {}: `{line}` has no comment above it",
                    k + 1
                );
            }
        }
    }
}
