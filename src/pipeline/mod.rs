//! The whole chain, stage by stage, as pure functions from one artifact to
//! the next (no IO: `main.rs` reads the inputs and writes the outputs).
//!
//! ```text
//! ExperimentData ─identify→ Identification ─synthesize→ Synthesis
//!   ─anti_windup→ AntiWindup ─design_check→ DesignCheckReport
//!   ─generate_code→ Code ─verify_code→ CodeVerification
//! ```
//!
//! The last stage, in `pipeline/verification.rs`, runs what code generation wrote:
//! the interpreter against the Rust reference step by step, and both in
//! closed loop with the plant (software in the loop).
//!
//! [`run`] chains them; each stage can also be called on its own, which is
//! what the per-stage subcommands do.

use serde::{Deserialize, Serialize};

use crate::actuator::DeadbandCompensation;
use crate::antiwindup::{
    self, AntiWindupController, DesignLoopReport, DiscreteController, EvaluationReport,
    RealizationFigures, Selection, TestPlant, Verdict,
};
use crate::codegen::{self, GeneratedCode, GenerationMeta, PlantInterface};
use crate::config::Config;
use crate::dataset::Dataset;
use crate::design_check::{DesignCheckInput, DesignCheckReport, check_design};
use crate::error::Error;
use crate::ident::{self, IdentifiedModel, UncertainModel};
use crate::lti::StateSpace;
use crate::plant;
use crate::robustness;
use crate::synth::{
    self, AssumptionReport, DkIteration, DkResult, GeneralizedPlant, ReducedController,
};

mod verification;

pub use verification::{
    CodeVerification, SilReport, software_in_the_loop, verify_code, verify_source,
};

/// Where the identification data came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DataSource {
    /// The embedded spool-valve model's identification experiment.
    EmbeddedPlant,
    /// Measured data from CSV files.
    Measured {
        file: String,
        /// None: the validation data is the second half of `file`.
        validation_file: Option<String>,
    },
}

/// Estimation and validation records, the further records for the
/// uncertainty bound, and the actuator map they were recorded through.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentData {
    pub estimation: Dataset,
    pub validation: Dataset,
    /// Further records whose deviation from G the uncertainty bound covers
    /// (the embedded valve at other amplitudes).
    #[serde(default)]
    pub uncertainty_records: Vec<ident::CoverageRecord>,
    /// The map between the controller's output and the valve that the
    /// records' inputs are in front of (the controller's coordinates).
    #[serde(default)]
    pub compensation: DeadbandCompensation,
    pub source: DataSource,
}

/// Receives progress events from the long stages.
pub trait Progress {
    /// A stage begins.
    fn stage(&mut self, name: &str);
    /// One D-K iteration finished.
    fn dk_iteration(&mut self, row: &DkIteration, max_iterations: usize);
    /// The identification's Box–Jenkins estimates begin (`done == 0`) or
    /// one candidate delay's estimate ended.
    fn fit(&mut self, _progress: ident::FitProgress) {}
}

/// A [`Progress`] that ignores every event.
pub struct Silent;

impl Progress for Silent {
    fn stage(&mut self, _name: &str) {}
    fn dk_iteration(&mut self, _row: &DkIteration, _max_iterations: usize) {}
}

/// Simulates the configured identification experiment, and the records
/// for the uncertainty bound, on the embedded plant, through the actuator
/// map of `config.actuator` (its `"auto"` dead band measured on the
/// valve's static characteristic).
pub fn simulated_experiment(config: &Config) -> Result<ExperimentData, Error> {
    let compensation = config.actuator.resolve(true, || {
        plant::measured_deadband(&config.plant, &config.simulation)
    })?;
    // The records are simulated on fresh valves with their own seeds, so
    // the two experiments run side by side with the same results.
    let (identification, uncertainty) = std::thread::scope(|scope| {
        let uncertainty = scope.spawn(|| {
            plant::uncertainty_experiment(
                &config.plant,
                &config.simulation,
                &config.experiment,
                &compensation,
            )
        });
        let identification = plant::identification_experiment(
            &config.plant,
            &config.simulation,
            &config.experiment,
            &compensation,
        );
        let uncertainty = uncertainty
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (identification, uncertainty)
    });
    let (estimation, validation) = identification?;
    let uncertainty_records = uncertainty?
        .into_iter()
        .map(|record| ident::CoverageRecord {
            label: format!("amplitude × {}", record.relative_amplitude),
            data: record.data,
        })
        .collect();
    Ok(ExperimentData {
        estimation,
        validation,
        uncertainty_records,
        compensation,
        source: DataSource::EmbeddedPlant,
    })
}

/// A measured record for the uncertainty bound (`data[1]`, `data[2]`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredRecord {
    /// The file as read, for error messages.
    pub file: String,
    /// The name the report gives it: the path as the config writes it.
    pub label: String,
    pub data: Dataset,
}

/// Measured data; without a validation record the data set is split in
/// two halves (estimation first). A dead band set in `config.actuator`
/// (`"auto"` is off for measured data) means the records hold the valve's
/// command, which is mapped back to the controller's coordinates.
///
/// `records` are the further records of `data` for the uncertainty bound.
/// Each is checked as the estimation record is and goes through the same
/// map comp⁻¹, so that its input is in the coordinates G is identified
/// in. Its deviation |Ĝ_a/G − 1| is taken on its spectral estimate, which
/// removes the record's own means ([`ident::spectral`]): the response of
/// small deviations about the record's own operating point, as G is the
/// response of deviations about (u₀, y₀). At ω > 0 a constant offset does
/// not enter the ratio; removing (u₀, y₀) instead would leave the
/// difference of the operating points in the record, whose transform leaks
/// into the lowest frequencies. A record taken about another operating
/// point thus shows how the plant's dynamics change there, and the report
/// states each record's means next to (u₀, y₀).
pub fn measured_experiment(
    config: &Config,
    data: Dataset,
    validation: Option<Dataset>,
    file: &str,
    validation_file: Option<&str>,
    records: Vec<MeasuredRecord>,
) -> Result<ExperimentData, Error> {
    let compensation = config.actuator.resolve(false, || Ok::<f64, Error>(0.0))?;
    let to_controller = |mut d: Dataset| {
        d.u.iter_mut().for_each(|u| *u = compensation.invert(*u));
        d
    };
    let (estimation, validation) = match validation {
        Some(v) => (data, v),
        None => {
            let half = data.len() / 2;
            let first = Dataset {
                u: data.u[..half].to_vec(),
                y: data.y[..half].to_vec(),
                ..data.clone()
            };
            let second = Dataset {
                t0: data.time(half),
                u: data.u[half..].to_vec(),
                y: data.y[half..].to_vec(),
                ..data
            };
            (first, second)
        }
    };
    estimation.validate()?;
    validation.validate()?;
    check_records(config, &estimation, &validation, file, validation_file)?;
    for record in &records {
        record.data.validate()?;
        check_uncertainty_record(config, &estimation, record)?;
    }
    let files = std::iter::once((file, &estimation))
        .chain(validation_file.map(|v| (v, &validation)))
        .chain(records.iter().map(|r| (r.file.as_str(), &r.data)));
    let units = record_units(config, files)?;
    let to_controller = |d: Dataset| Dataset {
        u_unit: units.u.clone(),
        y_unit: units.y.clone(),
        header_units: Default::default(),
        ..to_controller(d)
    };
    Ok(ExperimentData {
        estimation: to_controller(estimation),
        validation: to_controller(validation),
        uncertainty_records: records
            .into_iter()
            .map(|r| ident::CoverageRecord {
                label: r.label,
                data: to_controller(r.data),
            })
            .collect(),
        compensation,
        source: DataSource::Measured {
            file: file.to_string(),
            validation_file: validation_file.map(str::to_string),
        },
    })
}

/// The units of the measured records: the config's `u_unit`/`y_unit`,
/// which every file's header annotation (`u[V]`) must agree with. A
/// header that annotates a unit the config does not state is refused
/// too: the config, which every output embeds and hashes, states the
/// units the outputs are labelled in. Empty where neither gives one.
fn record_units<'a>(
    config: &Config,
    files: impl Iterator<Item = (&'a str, &'a Dataset)>,
) -> Result<crate::dataset::Units, Error> {
    for (file, data) in files {
        for (signal, key, given, annotated) in [
            ("u", "u_unit", &config.u_unit, &data.header_units.u),
            ("y", "y_unit", &config.y_unit, &data.header_units.y),
        ] {
            let Some(annotated) = annotated else { continue };
            let message = match given {
                Some(given) if given == annotated => continue,
                Some(given) => format!(
                    "the header gives {signal} in `{annotated}` but the config's `{key}` is \
                     `{given}`: correct the one that is wrong"
                ),
                None => format!(
                    "the header gives {signal} in `{annotated}` but the config sets no \
                     `{key}`: set `{key} = \"{annotated}\"` (the config states the units \
                     every output is labelled in)"
                ),
            };
            return Err(Error::Config(crate::config::ConfigError::Data {
                file: file.to_string(),
                message,
            }));
        }
    }
    Ok(crate::dataset::Units {
        u: config.u_unit.clone().unwrap_or_default(),
        y: config.y_unit.clone().unwrap_or_default(),
    })
}

/// A record for the uncertainty bound can serve as the estimation record
/// could: the sample time of the estimation record (its ETFE is compared
/// with G on G's grid), as many samples as the identification needs of
/// an estimation record, and neither u nor y constant. Errors name the
/// file.
fn check_uncertainty_record(
    config: &Config,
    estimation: &Dataset,
    record: &MeasuredRecord,
) -> Result<(), Error> {
    let data_error = |message: String| {
        Error::Config(crate::config::ConfigError::Data {
            file: record.file.clone(),
            message,
        })
    };
    let data = &record.data;
    if (data.ts - estimation.ts).abs() > 1e-6 * estimation.ts {
        return Err(data_error(format!(
            "sampled at Ts = {} s, the estimation record at {} s: a record for the \
             uncertainty bound (`data` after the first file) is compared with G at G's sample \
             time; resample it",
            data.ts, estimation.ts
        )));
    }
    let (need, _) = crate::config::limits::record_samples_needed(config);
    if data.len() < need {
        return Err(data_error(format!(
            "{} samples; a record for the uncertainty bound needs as many as the estimation \
             record, at least {need} (identification.arx and identification.bj): give a \
             longer record",
            data.len()
        )));
    }
    for (signal, values) in [("u", &data.u), ("y", &data.y)] {
        let first = values.first().copied().unwrap_or(0.0);
        if values.iter().all(|v| *v == first) {
            return Err(data_error(format!(
                "{signal} is constant ({first}): a record for the uncertainty bound must \
                 excite the plant and show its response"
            )));
        }
    }
    Ok(())
}

/// The measured records can serve the identification as configured, checked
/// when they are read: long enough for the ARX grid, the Box–Jenkins orders
/// and the residual tests ([`crate::config::limits::record_samples_needed`]), and
/// neither u nor y constant (no model can be identified from them). Errors
/// name the file and the key to change.
fn check_records(
    config: &Config,
    estimation: &Dataset,
    validation: &Dataset,
    file: &str,
    validation_file: Option<&str>,
) -> Result<(), Error> {
    let (need_estimation, need_validation) = crate::config::limits::record_samples_needed(config);
    let split = validation_file.is_none();
    let data_error = |file: &str, message: String| {
        Error::Config(crate::config::ConfigError::Data {
            file: file.to_string(),
            message,
        })
    };
    let validation_name = validation_file.unwrap_or(file);
    let half = |what: &str| {
        let which = if what == "estimation" {
            "first"
        } else {
            "second"
        };
        if split {
            format!("{what} data (the {which} half of the file)")
        } else {
            format!("{what} data")
        }
    };
    if estimation.len() < need_estimation {
        return Err(data_error(
            file,
            format!(
                "{} samples of {}; the identification needs at least {need_estimation} \
                 (the largest ARX structure of identification.arx and the Box–Jenkins orders \
                 of identification.bj): give a longer record{}, or lower those orders",
                estimation.len(),
                half("estimation"),
                if split {
                    " or a separate validation_data file"
                } else {
                    ""
                }
            ),
        ));
    }
    if validation.len() < need_validation {
        return Err(data_error(
            validation_name,
            format!(
                "{} samples of {}; the residual tests need more than \
                 identification.residual_lags + 1 = {}: give a longer record or lower \
                 identification.residual_lags",
                validation.len(),
                half("validation"),
                config.identification.residual_lags + 1
            ),
        ));
    }
    for (name, set) in [(file, estimation), (validation_name, validation)] {
        for (signal, values) in [("u", &set.u), ("y", &set.y)] {
            let first = values.first().copied().unwrap_or(0.0);
            if values.iter().all(|v| *v == first) {
                return Err(data_error(
                    name,
                    format!(
                        "{signal} is constant ({first}) in {name}{}: no model can be identified \
                         from a record where {}",
                        if split {
                            " (in one half of the file)"
                        } else {
                            ""
                        },
                        if signal == "u" {
                            "the input does not move; record the plant's response to an exciting input"
                        } else {
                            "the output does not move; check the column order (t,u,y) and the sensor"
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The identified model and its uncertainty description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    pub model: IdentifiedModel,
    pub uncertain: UncertainModel,
}

/// Box–Jenkins identification, validation and the weight W_M (paper §2).
pub fn identify(
    config: &Config,
    data: &ExperimentData,
    progress: &mut dyn Progress,
) -> Result<Identification, Error> {
    progress.stage("identification: ARX search and Box–Jenkins PEM");
    let model = ident::identify_reporting(
        &data.estimation,
        &data.validation,
        &config.identification,
        &mut |fit| progress.fit(fit),
    )?;
    progress.stage("identification: frequency uncertainty and W_M");
    let evidence = ident::ModelEvidence {
        estimation: &data.estimation,
        records: &data.uncertainty_records,
    };
    let uncertain = ident::uncertainty_model(&model, &evidence, &config.identification)?;
    Ok(Identification { model, uncertain })
}

/// The robust controller and what it was made from (paper §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Synthesis {
    /// G by the inverse Tustin map.
    pub g: StateSpace,
    /// W_M by the inverse Tustin map.
    pub w_m: StateSpace,
    pub plant: GeneralizedPlant,
    pub assumptions: AssumptionReport,
    pub dk: DkResult,
    pub reduced: ReducedController,
}

/// Continuous models, generalized plant, D-K iteration and reduction.
pub fn synthesize(
    config: &Config,
    uncertain: &UncertainModel,
    progress: &mut dyn Progress,
) -> Result<Synthesis, Error> {
    progress.stage("synthesis: generalized plant");
    let (g, w_m) = synth::continuous_models(&uncertain.g, &uncertain.w_m, None)?;
    let mut plant = synth::generalized_plant(&g, &w_m, &config.weights)?;
    plant.sample_time = uncertain.g.domain.sample_time();
    let assumptions = synth::check_hinf_assumptions(&plant)?;
    progress.stage("synthesis: D-K iteration");
    let max_iterations = config.synthesis.dk_max_iterations;
    let dk = synth::dk_iteration(&plant, &config.synthesis, &mut |row| {
        progress.dk_iteration(row, max_iterations)
    })?;
    progress.stage("synthesis: balanced reduction");
    let reduced = synth::reduce_controller(&plant, &dk, &config.reduction)?;
    Ok(Synthesis {
        g,
        w_m,
        plant,
        assumptions,
        dk,
        reduced,
    })
}

/// The anti-windup controller, its PLC form and its nonlinear tests
/// (paper §4 and the simulation half of §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AntiWindup {
    /// K_mod of the full-order controller with the M that ships, with the
    /// full-order Table 2 analogue.
    pub full: AntiWindupController,
    /// K_mod carried through the reduction, with its Table 2 analogue (the
    /// table the choice of M was made on).
    pub reduced: AntiWindupController,
    /// The discrete anti-windup controller that code generation renders.
    pub discrete: DiscreteController,
    /// The discrete plain controller (no u_sat input), for comparison.
    pub plain: DiscreteController,
    /// Cost and f32 accuracy of the balanced and modal realizations.
    pub realizations: Vec<RealizationFigures>,
    pub evaluation: EvaluationReport,
    /// Unit-step figures of the linear loop K·G on the design model
    /// (full-order, reduced and discrete controller).
    pub design_loop: DesignLoopReport,
    /// What the nonlinear tests and the design loop say about the paper's
    /// claims.
    pub verdict: Verdict,
    /// How M was chosen, the discrete controller's saturated-state
    /// stability, and why the plain controller ships if `auto` found no
    /// admissible gain (`summary()` is the line to print).
    #[serde(default)]
    pub selection: Selection,
}

/// Decomposition, reduction of K_mod, the choice of M on the reduced and
/// discrete controller, and the closed-loop tests: on the embedded valve
/// (through the data's actuator map) or on the identified model
/// (`[evaluation] plant`, [`Config::evaluates_on_valve`]).
pub fn anti_windup(
    config: &Config,
    identification: &Identification,
    synthesis: &Synthesis,
    data: &ExperimentData,
    progress: &mut dyn Progress,
) -> Result<AntiWindup, Error> {
    progress.stage("anti-windup: decomposition and discretization");
    let options = &config.antiwindup;
    let ts = config.simulation.ts;
    // M is chosen on the controller that ships (reduced, then confirmed on
    // its discrete form); the full-order table is kept for the report.
    let antiwindup::Shipped {
        full,
        reduced,
        discrete,
        selection,
    } = antiwindup::ship(
        &synthesis.dk.controller.observer,
        &synthesis.reduced.left,
        &synthesis.reduced.right,
        ts,
        options,
    )?;
    let plain = antiwindup::discretize_plain(&reduced.plain()?, ts, options)?;
    // The block's reference prefilter, in f64, in front of both
    // controllers of the closed-loop tests.
    let mut prefilter = config
        .codegen
        .prefilter
        .discretize(ts)?
        .map(codegen::IdealPrefilter::new);
    let (evaluation, after_step) = if config.evaluates_on_valve() {
        progress.stage("anti-windup: closed-loop tests on the embedded valve");
        let evaluation = antiwindup::evaluation::evaluate_prefiltered(
            &config.plant,
            &config.simulation,
            &plain,
            &discrete,
            &config.evaluation,
            &data.compensation,
            prefilter
                .as_mut()
                .map(|p| p as &mut dyn antiwindup::evaluation::ReferenceFilter),
        )?;
        (
            evaluation,
            config.evaluation.duration - config.evaluation.step_time,
        )
    } else {
        progress.stage("anti-windup: closed-loop tests on the identified model");
        let uncertain = &identification.uncertain;
        let plan = antiwindup::model_evaluation::plan(
            &config.evaluation.model,
            &uncertain.g,
            &data.estimation.y,
            ts,
            config.evaluation.random_reference.seed,
        )?;
        let evaluation = antiwindup::evaluation::evaluate_on_model_prefiltered(
            &uncertain.g,
            &uncertain.w_m,
            &plain,
            &discrete,
            &plan,
            config.evaluation.model.uncertainty_samples,
            prefilter
                .as_mut()
                .map(|p| p as &mut dyn antiwindup::evaluation::ReferenceFilter),
        )?;
        (evaluation, plan.duration - plan.step_time)
    };
    let realizations =
        antiwindup::compare_realizations(&discrete, &evaluation.anti_windup_traces())?;
    let design_loop = antiwindup::design_loop(
        &synthesis.g,
        &synthesis.dk.controller.k,
        &synthesis.reduced.k,
        &plain,
        after_step,
    )?;
    let verdict = antiwindup::verdict_behind_prefilter(
        &evaluation,
        &design_loop,
        config
            .codegen
            .prefilter
            .time_constant
            .filter(|_| !config.codegen.prefilter.is_off()),
    )?;
    Ok(AntiWindup {
        full,
        reduced,
        discrete,
        plain,
        realizations,
        evaluation,
        design_loop,
        verdict,
        selection,
    })
}

/// The generated code, with what its verification needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct Code {
    pub generated: GeneratedCode,
    /// The actuator side the code drives (for the controller file).
    pub plant_interface: PlantInterface,
    /// The plant of the software-in-the-loop run (written into the
    /// controller file, so that `muplc verify` runs the same loop).
    pub test_plant: TestPlant,
}

/// Renders the discrete controller as ST and PLCopen XML, driving the
/// valve through `plant` (the dead-band compensation it was designed
/// with). [`verify_code`] is the stage that checks what it wrote.
pub fn generate_code(
    config: &Config,
    controller: &DiscreteController,
    plant: &PlantInterface,
    source_description: &str,
    design_warning: Option<String>,
    test_plant: &TestPlant,
    progress: &mut dyn Progress,
) -> Result<Code, Error> {
    progress.stage("code generation");
    let meta = GenerationMeta {
        generator_version: env!("CARGO_PKG_VERSION").to_string(),
        config_hash: config.hash(),
        source_description: source_description.to_string(),
        design_warning: design_warning.unwrap_or_default(),
    };
    // The units the config states for measured data (none on the
    // embedded valve, whose block says duty and mm in its own words).
    let units =
        (config.u_unit.is_some() || config.y_unit.is_some()).then(|| crate::dataset::Units {
            u: config.u_unit.clone().unwrap_or_default(),
            y: config.y_unit.clone().unwrap_or_default(),
        });
    let generated =
        codegen::generate_with_units(controller, plant, &config.codegen, &meta, units.as_ref())?;
    Ok(Code {
        generated,
        plant_interface: *plant,
        test_plant: test_plant.clone(),
    })
}

/// The plant side of the generated block: the compensation the data were
/// recorded through and, for measured data, the operating point that
/// identification removed (the block then takes absolute units). The
/// embedded valve's operating point is its rest position (0, 0): it is
/// symmetric, and the nonlinear tests run the controller around it; the
/// mean removed from its excitation record is a property of that record.
pub fn plant_interface(data: &ExperimentData, identification: &Identification) -> PlantInterface {
    match data.source {
        DataSource::EmbeddedPlant => PlantInterface::with_compensation(data.compensation),
        DataSource::Measured { .. } => {
            PlantInterface::new(data.compensation, identification.model.operating_point)
        }
    }
}

/// Every artifact of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub data: ExperimentData,
    pub identification: Identification,
    pub synthesis: Synthesis,
    pub antiwindup: AntiWindup,
    /// The shipped discrete controller checked on G and the W_M set.
    pub design: DesignCheckReport,
    pub code: Code,
    pub verification: CodeVerification,
}

/// The unit of the output y in the closed-loop tests on `test_plant`:
/// mm on the embedded valve, the config's `y_unit` on the identified
/// model (empty where the config states none).
pub fn output_unit(config: &Config, test_plant: &TestPlant) -> String {
    if test_plant.is_embedded_valve() {
        "mm".to_string()
    } else {
        config.y_unit.clone().unwrap_or_default()
    }
}

/// The whole chain on `data`.
pub fn run(
    config: &Config,
    data: ExperimentData,
    progress: &mut dyn Progress,
) -> Result<Run, Error> {
    let identification = identify(config, &data, progress)?;
    let synthesis = synthesize(config, &identification.uncertain, progress)?;
    let antiwindup = anti_windup(config, &identification, &synthesis, &data, progress)?;
    let design = design_check(
        config,
        &identification.uncertain,
        &synthesis,
        &antiwindup,
        progress,
    )?;
    let description = format!(
        "{}: mu-controller of order {} reduced to {}, anti-windup M = {}",
        config.name,
        synthesis.dk.controller.k.order(),
        synthesis.reduced.order,
        antiwindup.reduced.choice
    );
    let plant_interface = plant_interface(&data, &identification);
    let code = generate_code(
        config,
        &antiwindup.discrete,
        &plant_interface,
        &description,
        design.header_warning(),
        &antiwindup.evaluation.plant,
        progress,
    )?;
    let verification = verify_code(config, &antiwindup.discrete, &code, progress)?;
    Ok(Run {
        data,
        identification,
        synthesis,
        antiwindup,
        design,
        code,
        verification,
    })
}

/// The design check of the controller that code generation renders
/// (`antiwindup.discrete`, judged as the loop it forms while u is not
/// limited) on the identified G and the W_M set, with the reduced
/// controller's peak μ: the figures the PLC files are gated on.
pub fn design_check(
    config: &Config,
    uncertain: &UncertainModel,
    synthesis: &Synthesis,
    antiwindup: &AntiWindup,
    progress: &mut dyn Progress,
) -> Result<DesignCheckReport, Error> {
    progress.stage("design check: margins, peaks, poles and the W_M set");
    let input = DesignCheckInput {
        controller: &antiwindup.discrete,
        plant: &uncertain.g,
        weight: &uncertain.w_m,
        peak_mu: Some(synthesis.reduced.peak_mu),
    };
    Ok(check_design(&input, &config.design_check)?)
}

/// What `muplc generate` writes next to the ST file, so that
/// `muplc verify FILE.st` can rebuild the reference without the rest of
/// the run: the controller and the config it was generated with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerFile {
    pub muplc_version: String,
    pub config_hash: String,
    pub config: Config,
    pub controller: DiscreteController,
    /// The actuator side the code was generated for (the dead-band
    /// compensation as resolved at identification; `"auto"` in the config
    /// is a measurement, so the value itself is kept).
    #[serde(default)]
    pub plant_interface: PlantInterface,
    /// The plant of the software-in-the-loop run (the embedded valve when
    /// absent).
    #[serde(default, skip_serializing_if = "TestPlant::is_embedded_valve")]
    pub test_plant: TestPlant,
}

impl ControllerFile {
    pub fn new(
        config: &Config,
        controller: &DiscreteController,
        plant_interface: &PlantInterface,
    ) -> Self {
        ControllerFile {
            muplc_version: env!("CARGO_PKG_VERSION").to_string(),
            config_hash: config.hash(),
            config: config.clone(),
            controller: controller.clone(),
            plant_interface: *plant_interface,
            test_plant: TestPlant::EmbeddedValve,
        }
    }

    /// The same file naming the plant its software-in-the-loop run used.
    pub fn tested_on(mut self, plant: &TestPlant) -> Self {
        self.test_plant = plant.clone();
        self
    }
}

impl ControllerFile {
    /// Checks a controller file read from disk, beyond its JSON shape: the
    /// embedded config (as if it were a config file named `file`), that it
    /// still hashes to the `config_hash` the file states, the controller's
    /// dimensions, limits and sample time, and that every coefficient fits
    /// the element type the code is generated in. Errors name the key.
    pub fn validate(&self, file: &str) -> Result<(), Error> {
        self.config.validate(file)?;
        let invalid = |message: String| {
            Error::Config(crate::config::ConfigError::Key {
                file: file.to_string(),
                key: "controller".to_string(),
                message,
            })
        };
        let hash = self.config.hash();
        if hash != self.config_hash {
            return Err(Error::Config(crate::config::ConfigError::Key {
                file: file.to_string(),
                key: "config_hash".to_string(),
                message: format!(
                    "{} is not the hash of the embedded config ({hash}): the file was edited",
                    self.config_hash
                ),
            }));
        }
        self.controller
            .validate()
            .map_err(|e| invalid(e.to_string()))?;
        self.plant_interface.validate().map_err(|e| {
            Error::Config(crate::config::ConfigError::Key {
                file: file.to_string(),
                key: "plant_interface".to_string(),
                message: e.to_string(),
            })
        })?;
        if self.config.codegen.element_type == codegen::ElementType::Real {
            let k = &self.controller;
            let beyond = |values: &[f64]| values.iter().any(|v| v.abs() > f64::from(f32::MAX));
            for (what, values) in [
                ("a", k.a.as_slice()),
                ("b_error", k.b_error.as_slice()),
                ("b_saturated", k.b_saturated.as_slice()),
                ("c", k.c.as_slice()),
                ("d", std::slice::from_ref(&k.d)),
                ("u_min", std::slice::from_ref(&k.u_min)),
                ("u_max", std::slice::from_ref(&k.u_max)),
            ] {
                if beyond(values) {
                    return Err(invalid(format!(
                        "`controller.{what}` holds a value beyond the range of REAL (±{:e}), \
                         the element type of the generated code",
                        f32::MAX
                    )));
                }
            }
        }
        if (self.controller.ts - self.config.simulation.ts).abs() > 1e-9 * self.config.simulation.ts
        {
            return Err(invalid(format!(
                "`controller.ts` = {} s differs from the embedded config's simulation.ts = {} s",
                self.controller.ts, self.config.simulation.ts
            )));
        }
        Ok(())
    }
}

/// The campaign input for a finished run: the plain and the anti-windup
/// controller with their generated ST (the shipped one's is the run's own
/// file; the other is generated here with the same options), the run's
/// actuator map and the config's nominal plant. When the run ships the
/// plain controller (the anti-windup rule fell back), it runs once.
pub fn robustness_input(
    config: &Config,
    run: &Run,
) -> Result<robustness::CampaignInput, robustness::RobustnessError> {
    let shipped = &run.antiwindup.discrete;
    let plain = &run.antiwindup.plain;
    let mut controllers = vec![robustness::CampaignController {
        name: if plain == shipped {
            "plain".to_string()
        } else {
            "anti-windup".to_string()
        },
        shipped: true,
        controller: shipped.clone(),
        codegen: config.codegen.clone(),
        st_source: run.code.generated.st_source.clone(),
        st_file_name: run.code.generated.st_file_name.clone(),
    }];
    if plain != shipped {
        let meta = GenerationMeta {
            generator_version: env!("CARGO_PKG_VERSION").to_string(),
            config_hash: config.hash(),
            source_description: format!("{}: plain controller (robustness campaign)", config.name),
            design_warning: String::new(),
        };
        let code = codegen::generate(plain, &run.code.plant_interface, &config.codegen, &meta)?;
        controllers.insert(
            0,
            robustness::CampaignController {
                name: "plain".to_string(),
                shipped: false,
                controller: plain.clone(),
                codegen: config.codegen.clone(),
                st_source: code.st_source,
                st_file_name: format!("plain_{}", code.st_file_name),
            },
        );
    }
    Ok(robustness::CampaignInput {
        config_hash: config.hash(),
        plant: config.plant.clone(),
        simulation: config.simulation.clone(),
        interface: run.code.plant_interface,
        options: config.robustness.clone(),
        controllers,
    })
}
