//! Nonlinear closed-loop evaluation ([KMS21] §3, Figs. 12–13; §4,
//! Figs. 14–15) and the f32 check of the realizations.
//!
//! Both controllers (the plain μ-controller and the anti-windup one) run as
//! [`DiscreteController`]s through a [`ControllerRunner`] and
//! `plant::run_closed_loop` against the embedded spool valve: each run
//! starts from rest with the same sensor-noise seed, so the two
//! controllers see the same plant and the same noise.
//!
//! - Steps of each amplitude in `step_amplitudes_mm` at `step_time`:
//!   `plant::step_metrics` (overshoot in % of the step, 10–90 % rise time,
//!   2 % settling time, steady-state error and peak-to-peak ripple over the
//!   final window), plus the fraction of samples and the time where u
//!   saturated and the peak |u| before the limits.
//! - A band-limited random reference (`plant::band_limited_random_reference`,
//!   seeded): RMS and largest tracking error over the run, the saturated
//!   fraction.
//!
//! Every run's trace (t, r, y, u, u_sat) is kept for plots.
//!
//! With a reference prefilter (the generated block's, `[codegen.prefilter]`)
//! both controllers see the filtered reference through a
//! [`ReferenceFilter`], restarted with every run; the traces, the step
//! figures and the tracking errors stay those of the commanded r.
//!
//! # Realizations in f32
//! [`compare_realizations`] puts a controller in each realization and
//! replays the recorded (`r[k]`, `y[k]`, `u_sat[k−1]`) of the traces through
//! an f64 and an f32 runner (open loop: the f32 controller sees exactly the
//! signals the f64 one saw), reporting the largest |u_f32 − u_f64| and the
//! largest deviation of the f64 realization from the controller it came
//! from (an equivalence check, at rounding level).
//!
//! # References
//! - [KMS21] §3 (Figs. 12–13: overshoot growing from ≈ 0 % at 0.5 mm to
//!   ≈ 20 % at 2.5 mm without anti-windup), §4 (Figs. 14–15).
//!
//! [KMS21]: #references

use serde::{Deserialize, Serialize};

use super::model_evaluation::{ModelPlant, ModelTestPlan};
use super::realization::{multiply_accumulates, realize};
use super::{AntiWindupError, ControllerRunner, DiscreteController, Realization};
use crate::lti::{Domain, TransferFunction};
use crate::plant::Plant as _;
use crate::plant::{
    ClosedLoopLog, Controller, SimulationOptions, SpoolValve, SpoolValveParams,
    band_limited_random_reference, run_closed_loop, step_metrics, step_reference,
};

pub use super::model_evaluation::MIN_RESPONSE_SAMPLES;

/// The band-limited random reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomReferenceOptions {
    /// Largest |r| (mm). Default 2.0.
    pub amplitude_mm: f64,
    /// Low-pass corner (Hz). Default 1.0.
    pub bandwidth_hz: f64,
    /// Length (s). Default 10.
    pub duration: f64,
    /// Seed of the white noise. Default 7.
    pub seed: u64,
}

impl Default for RandomReferenceOptions {
    fn default() -> Self {
        RandomReferenceOptions {
            amplitude_mm: 2.0,
            bandwidth_hz: 1.0,
            duration: 10.0,
            seed: 7,
        }
    }
}

/// Which plant the closed-loop tests, the software-in-the-loop run and
/// their figures use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EvaluationPlant {
    /// The embedded valve when the data came from it (no `data`), the
    /// identified model for measured data.
    #[default]
    Auto,
    /// The embedded nonlinear spool valve (for measured data: only when
    /// the data were recorded on this valve).
    EmbeddedValve,
    /// The identified model G with the actuator limits, and members of its
    /// uncertainty set G(1 + W_M δ) ([`super::model_evaluation`]).
    IdentifiedModel,
}

impl EvaluationPlant {
    /// `Auto` resolved for data that are measured or simulated.
    pub fn resolve(self, measured: bool) -> EvaluationPlant {
        match self {
            EvaluationPlant::Auto if measured => EvaluationPlant::IdentifiedModel,
            EvaluationPlant::Auto => EvaluationPlant::EmbeddedValve,
            other => other,
        }
    }
}

/// What the closed-loop evaluation runs (config section `evaluation`).
/// The step and random-reference keys in mm and seconds are the embedded
/// valve's; `model` holds those of the tests on the identified model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationOptions {
    /// The plant the tests run on. Default `auto`.
    pub plant: EvaluationPlant,
    /// Step amplitudes (mm). Default 0.5, 1.0, 1.5, 2.0, 2.5 (the paper's
    /// Fig. 12).
    pub step_amplitudes_mm: Vec<f64>,
    /// Time of the step (s). Default 0.1.
    pub step_time: f64,
    /// Length of each step run (s). Default 2.0.
    pub duration: f64,
    pub random_reference: RandomReferenceOptions,
    /// The tests on the identified model.
    pub model: super::model_evaluation::ModelEvaluationOptions,
}

impl Default for EvaluationOptions {
    fn default() -> Self {
        EvaluationOptions {
            plant: EvaluationPlant::Auto,
            step_amplitudes_mm: vec![0.5, 1.0, 1.5, 2.0, 2.5],
            step_time: 0.1,
            duration: 2.0,
            random_reference: RandomReferenceOptions::default(),
            model: Default::default(),
        }
    }
}

impl EvaluationOptions {
    /// The checks of the valve's test keys that need the sample time `ts`:
    /// the random reference's band below the Nyquist frequency, every run
    /// long enough to hold the step and a response. The error is the full
    /// key path and the reason.
    pub fn check_sample_time(&self, ts: f64) -> Result<(), (String, String)> {
        let random = &self.random_reference;
        let nyquist = 0.5 / ts;
        if !(random.bandwidth_hz.is_finite()
            && random.bandwidth_hz > 0.0
            && random.bandwidth_hz < nyquist)
        {
            return Err((
                "evaluation.random_reference.bandwidth_hz".to_string(),
                format!(
                    "{} Hz must be positive and below the Nyquist frequency 1/(2·Ts) = {nyquist} \
                     Hz (simulation.ts = {ts} s)",
                    random.bandwidth_hz
                ),
            ));
        }
        if !random.amplitude_mm.is_finite() {
            return Err((
                "evaluation.random_reference.amplitude_mm".to_string(),
                format!("{} must be finite", random.amplitude_mm),
            ));
        }
        let response = MIN_RESPONSE_SAMPLES as f64 * ts;
        if !(random.duration.is_finite() && random.duration >= response) {
            return Err((
                "evaluation.random_reference.duration".to_string(),
                format!(
                    "{} s is shorter than {MIN_RESPONSE_SAMPLES} samples ({response} s at \
                     simulation.ts = {ts} s)",
                    random.duration
                ),
            ));
        }
        if self.duration - self.step_time < response {
            return Err((
                "evaluation.duration".to_string(),
                format!(
                    "{} s leaves {} s after the step at step_time = {} s; a step run needs at \
                     least {MIN_RESPONSE_SAMPLES} samples after its step ({response} s at \
                     simulation.ts = {ts} s)",
                    self.duration,
                    self.duration - self.step_time,
                    self.step_time
                ),
            ));
        }
        Ok(())
    }

    pub fn validate(&self) -> Result<(), AntiWindupError> {
        let bad = |field, value, reason| {
            Err(AntiWindupError::InvalidOption {
                field,
                value,
                reason,
            })
        };
        if self.step_amplitudes_mm.is_empty() {
            return bad("step_amplitudes_mm", 0.0, "needs at least one amplitude");
        }
        if self.step_amplitudes_mm.len() > 50 {
            return bad(
                "step_amplitudes_mm",
                self.step_amplitudes_mm.len() as f64,
                "holds at most 50 amplitudes (each is two closed-loop runs and a figure)",
            );
        }
        if let Some(&a) = self
            .step_amplitudes_mm
            .iter()
            .find(|a| !(a.is_finite() && **a != 0.0))
        {
            return bad("step_amplitudes_mm", a, "must be finite and nonzero");
        }
        if !(self.step_time.is_finite() && self.step_time >= 0.0) {
            return bad("step_time", self.step_time, "must be finite, ≥ 0");
        }
        if !(self.duration.is_finite() && self.duration > self.step_time) {
            return bad(
                "duration",
                self.duration,
                "must be finite and exceed step_time",
            );
        }
        Ok(())
    }
}

/// One closed-loop run's signals, one entry per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// E.g. "plain, step 2.5 mm".
    pub label: String,
    pub t: Vec<f64>,
    pub r: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub u_sat: Vec<f64>,
}

impl Trace {
    fn new(label: String, log: ClosedLoopLog) -> Self {
        Trace {
            label,
            t: log.t,
            r: log.r,
            y: log.y,
            u: log.u,
            u_sat: log.u_sat,
        }
    }

    /// Fraction of samples where the control was limited.
    pub fn saturated_fraction(&self) -> f64 {
        let limited = self
            .u
            .iter()
            .zip(&self.u_sat)
            .filter(|(u, s)| u != s)
            .count();
        limited as f64 / self.u.len().max(1) as f64
    }

    /// Time the control spent beyond its limits (s): the limited samples
    /// times the sample spacing.
    pub fn saturated_time(&self) -> f64 {
        let spacing = match self.t.as_slice() {
            [first, second, ..] => second - first,
            _ => 0.0,
        };
        self.saturated_fraction() * self.u.len() as f64 * spacing
    }

    /// max |u| of the unsaturated controller output.
    pub fn peak_abs_u(&self) -> f64 {
        self.u.iter().fold(0.0f64, |m, u| m.max(u.abs()))
    }
}

/// Step-response figures ([`crate::plant::StepMetrics`] without its window
/// bookkeeping).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepFigures {
    pub overshoot_percent: f64,
    pub rise_time: Option<f64>,
    pub settling_time: Option<f64>,
    pub steady_state_error: f64,
    pub ripple_amplitude: f64,
}

/// One controller on one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRun {
    pub figures: StepFigures,
    /// Fraction of samples with u beyond its limits (u ≠ u_sat).
    pub saturated_fraction: f64,
    /// Time with u beyond its limits (s).
    pub saturated_time: f64,
    /// max |u| before the limits.
    pub peak_abs_u: f64,
    pub trace: Trace,
}

/// Both controllers on one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepComparison {
    /// The step (mm on the embedded valve; the output's units, as a
    /// deviation from the operating point, on the identified model).
    pub amplitude_mm: f64,
    pub plain: StepRun,
    pub anti_windup: StepRun,
}

/// One controller on the random reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomRun {
    /// √(mean (r − y)²) over the run (mm).
    pub rms_error: f64,
    /// max |r − y| over the run (mm).
    pub max_abs_error: f64,
    pub saturated_fraction: f64,
    pub trace: Trace,
}

/// The plant a set of closed-loop tests ran on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum TestPlant {
    /// The embedded nonlinear spool valve (amplitudes in mm).
    #[default]
    EmbeddedValve,
    /// The identified model G with the controller's limits
    /// ([`super::model_evaluation`]; amplitudes in the output's units,
    /// deviations from the operating point).
    IdentifiedModel {
        /// G(z), the plant of the nominal runs.
        g: TransferFunction,
        /// W_M(z), whose set the perturbed runs sample.
        w_m: TransferFunction,
        plan: Box<ModelTestPlan>,
    },
}

impl TestPlant {
    /// Whether this is the embedded valve.
    pub fn is_embedded_valve(&self) -> bool {
        matches!(self, TestPlant::EmbeddedValve)
    }

    /// A label for the report and the figures.
    pub fn label(&self) -> &'static str {
        match self {
            TestPlant::EmbeddedValve => "the embedded nonlinear spool valve",
            TestPlant::IdentifiedModel { .. } => {
                "the identified model G (linear, with the actuator limits)"
            }
        }
    }
}

/// Both controllers' step figures on one member of the uncertainty set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerturbedStep {
    pub amplitude: f64,
    pub plain: StepFigures,
    pub anti_windup: StepFigures,
    /// Fraction of the plain run's samples with u beyond its limits.
    pub plain_saturated_fraction: f64,
}

/// The step tests on G(1 + δ W_M) for one real δ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerturbedRun {
    /// E.g. "G(1 + W_M), δ = +1".
    pub label: String,
    pub delta: f64,
    pub steps: Vec<PerturbedStep>,
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluationReport {
    /// The plant the runs below used.
    #[serde(default)]
    pub plant: TestPlant,
    pub steps: Vec<StepComparison>,
    pub random_plain: RandomRun,
    pub random_anti_windup: RandomRun,
    /// The steps on members of the uncertainty set (tests on the model
    /// only).
    #[serde(default)]
    pub perturbed: Vec<PerturbedRun>,
}

impl EvaluationReport {
    /// Every trace, steps first.
    pub fn traces(&self) -> Vec<&Trace> {
        self.steps
            .iter()
            .flat_map(|s| [&s.plain.trace, &s.anti_windup.trace])
            .chain([&self.random_plain.trace, &self.random_anti_windup.trace])
            .collect()
    }

    /// The anti-windup controller's traces (the signals its PLC code sees).
    pub fn anti_windup_traces(&self) -> Vec<&Trace> {
        self.steps
            .iter()
            .map(|s| &s.anti_windup.trace)
            .chain([&self.random_anti_windup.trace])
            .collect()
    }
}

/// A filter on the reference in front of the controller (a two-degree-of-
/// freedom loop): the generated block's prefilter in f64
/// (`codegen::IdealPrefilter`). It sees r only, never y or u.
pub trait ReferenceFilter {
    /// The power-up state: the next call is the first of a run.
    fn reset(&mut self);
    /// The reference the controller sees at this call, from r\[k\].
    fn filter(&mut self, r: f64) -> f64;
}

/// A controller behind a reference filter.
struct Prefiltered<'a> {
    filter: &'a mut dyn ReferenceFilter,
    runner: ControllerRunner<f64>,
}

impl Controller for Prefiltered<'_> {
    fn reset(&mut self) {
        self.filter.reset();
        self.runner.reset();
    }

    fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64 {
        let r_f = self.filter.filter(r);
        self.runner.step(r_f, y, u_applied_previous)
    }
}

fn closed_loop(
    valve: &mut dyn crate::plant::Plant,
    controller: &DiscreteController,
    reference: &[f64],
    prefilter: Option<&mut (dyn ReferenceFilter + 'static)>,
) -> Result<ClosedLoopLog, AntiWindupError> {
    let mut runner = ControllerRunner::<f64>::new(controller)?;
    let (u_min, u_max) = (controller.u_min, controller.u_max);
    Ok(match prefilter {
        None => run_closed_loop(valve, &mut runner, reference, u_min, u_max)?,
        Some(filter) => {
            let mut block = Prefiltered { filter, runner };
            run_closed_loop(valve, &mut block, reference, u_min, u_max)?
        }
    })
}

/// Both controllers must run at the plant's sample time.
fn check_controllers(
    plain: &DiscreteController,
    modified: &DiscreteController,
    ts: f64,
) -> Result<(), AntiWindupError> {
    for k in [plain, modified] {
        k.validate()?;
        let (controller, plant) = (Domain::Discrete { ts: k.ts }, Domain::Discrete { ts });
        if !controller.agrees_with(&plant) {
            return Err(AntiWindupError::SampleTimeMismatch {
                controller: k.ts,
                plant: ts,
            });
        }
    }
    Ok(())
}

/// The steps of `amplitudes` on `plant`, both controllers; `unit` ends the
/// traces' labels ("mm" or empty).
fn step_tests(
    plant: &mut dyn crate::plant::Plant,
    controllers: [(&str, &DiscreteController); 2],
    amplitudes: &[f64],
    step_time: f64,
    duration: f64,
    unit: &str,
    mut prefilter: Option<&mut (dyn ReferenceFilter + 'static)>,
) -> Result<Vec<StepComparison>, AntiWindupError> {
    let ts = plant.sample_time();
    let mut steps = Vec::with_capacity(amplitudes.len());
    for &amplitude in amplitudes {
        let reference = step_reference(amplitude, step_time, duration, ts)?;
        let mut runs = Vec::with_capacity(2);
        for (name, k) in controllers {
            let log = closed_loop(plant, k, &reference, prefilter.as_deref_mut())?;
            let metrics = step_metrics(&log, amplitude, step_time)?;
            let trace = Trace::new(format!("{name}, step {amplitude}{unit}"), log);
            runs.push(StepRun {
                figures: StepFigures {
                    overshoot_percent: metrics.overshoot_percent,
                    rise_time: metrics.rise_time,
                    settling_time: metrics.settling_time,
                    steady_state_error: metrics.steady_state_error,
                    ripple_amplitude: metrics.ripple_amplitude,
                },
                saturated_fraction: trace.saturated_fraction(),
                saturated_time: trace.saturated_time(),
                peak_abs_u: trace.peak_abs_u(),
                trace,
            });
        }
        let anti_windup = runs.pop().ok_or(AntiWindupError::NoStates)?;
        let plain = runs.pop().ok_or(AntiWindupError::NoStates)?;
        steps.push(StepComparison {
            amplitude_mm: amplitude,
            plain,
            anti_windup,
        });
    }
    Ok(steps)
}

/// Both controllers on `reference`.
fn random_tests(
    plant: &mut dyn crate::plant::Plant,
    controllers: [(&str, &DiscreteController); 2],
    reference: &[f64],
    mut prefilter: Option<&mut (dyn ReferenceFilter + 'static)>,
) -> Result<(RandomRun, RandomRun), AntiWindupError> {
    let mut random_runs = Vec::with_capacity(2);
    for (name, k) in controllers {
        let log = closed_loop(plant, k, reference, prefilter.as_deref_mut())?;
        let trace = Trace::new(format!("{name}, random reference"), log);
        let errors: Vec<f64> = trace.r.iter().zip(&trace.y).map(|(r, y)| r - y).collect();
        let rms_error = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        let max_abs_error = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        random_runs.push(RandomRun {
            rms_error,
            max_abs_error,
            saturated_fraction: trace.saturated_fraction(),
            trace,
        });
    }
    let random_anti_windup = random_runs.pop().ok_or(AntiWindupError::NoStates)?;
    let random_plain = random_runs.pop().ok_or(AntiWindupError::NoStates)?;
    Ok((random_plain, random_anti_windup))
}

/// Runs the plain and the anti-windup controller on the embedded plant
/// (module docs).
pub fn evaluate(
    plant: &SpoolValveParams,
    sim: &SimulationOptions,
    plain: &DiscreteController,
    modified: &DiscreteController,
    options: &EvaluationOptions,
    compensation: &crate::actuator::DeadbandCompensation,
) -> Result<EvaluationReport, AntiWindupError> {
    evaluate_prefiltered(plant, sim, plain, modified, options, compensation, None)
}

/// [`evaluate`] with both controllers behind `prefilter` (module docs).
pub fn evaluate_prefiltered(
    plant: &SpoolValveParams,
    sim: &SimulationOptions,
    plain: &DiscreteController,
    modified: &DiscreteController,
    options: &EvaluationOptions,
    compensation: &crate::actuator::DeadbandCompensation,
    mut prefilter: Option<&mut (dyn ReferenceFilter + 'static)>,
) -> Result<EvaluationReport, AntiWindupError> {
    options.validate()?;
    check_controllers(plain, modified, sim.ts)?;
    let mut raw_valve = SpoolValve::new(plant.clone(), sim.closed_loop())?;
    let mut valve = crate::plant::CompensatedPlant::new(&mut raw_valve, *compensation);
    let controllers = [("plain", plain), ("anti-windup", modified)];
    let steps = step_tests(
        &mut valve,
        controllers,
        &options.step_amplitudes_mm,
        options.step_time,
        options.duration,
        " mm",
        prefilter.as_deref_mut(),
    )?;
    let random = &options.random_reference;
    let reference = band_limited_random_reference(
        random.amplitude_mm,
        random.bandwidth_hz,
        random.duration,
        sim.ts,
        random.seed,
    )?;
    let (random_plain, random_anti_windup) =
        random_tests(&mut valve, controllers, &reference, prefilter)?;
    Ok(EvaluationReport {
        plant: TestPlant::EmbeddedValve,
        steps,
        random_plain,
        random_anti_windup,
        perturbed: Vec::new(),
    })
}

/// Runs the plain and the anti-windup controller on the identified model
/// G and, if `perturbed`, on G(1 ∓ W_M) ([`super::model_evaluation`]).
pub fn evaluate_on_model(
    g: &TransferFunction,
    w_m: &TransferFunction,
    plain: &DiscreteController,
    modified: &DiscreteController,
    plan: &ModelTestPlan,
    perturbed: bool,
) -> Result<EvaluationReport, AntiWindupError> {
    evaluate_on_model_prefiltered(g, w_m, plain, modified, plan, perturbed, None)
}

/// [`evaluate_on_model`] with both controllers behind `prefilter`.
pub fn evaluate_on_model_prefiltered(
    g: &TransferFunction,
    w_m: &TransferFunction,
    plain: &DiscreteController,
    modified: &DiscreteController,
    plan: &ModelTestPlan,
    perturbed: bool,
    mut prefilter: Option<&mut (dyn ReferenceFilter + 'static)>,
) -> Result<EvaluationReport, AntiWindupError> {
    let mut nominal = ModelPlant::new(g)?;
    check_controllers(plain, modified, nominal.sample_time())?;
    let controllers = [("plain", plain), ("anti-windup", modified)];
    let steps = step_tests(
        &mut nominal,
        controllers,
        &plan.amplitudes,
        plan.step_time,
        plan.duration,
        "",
        prefilter.as_deref_mut(),
    )?;
    let reference = band_limited_random_reference(
        plan.random_amplitude,
        plan.random_bandwidth_hz,
        plan.random_duration,
        nominal.sample_time(),
        plan.random_seed,
    )?;
    let (random_plain, random_anti_windup) = random_tests(
        &mut nominal,
        controllers,
        &reference,
        prefilter.as_deref_mut(),
    )?;
    let mut runs = Vec::new();
    if perturbed {
        for (delta, label) in [(-1.0, "G(1 − W_M), δ = −1"), (1.0, "G(1 + W_M), δ = +1")] {
            let mut plant = ModelPlant::perturbed(g, w_m, delta)?;
            let steps = step_tests(
                &mut plant,
                controllers,
                &plan.amplitudes,
                plan.step_time,
                plan.duration,
                "",
                prefilter.as_deref_mut(),
            )?
            .into_iter()
            .map(|s| PerturbedStep {
                amplitude: s.amplitude_mm,
                plain_saturated_fraction: s.plain.saturated_fraction,
                plain: s.plain.figures,
                anti_windup: s.anti_windup.figures,
            })
            .collect();
            runs.push(PerturbedRun {
                label: label.to_string(),
                delta,
                steps,
            });
        }
    }
    Ok(EvaluationReport {
        plant: TestPlant::IdentifiedModel {
            g: g.clone(),
            w_m: w_m.clone(),
            plan: Box::new(plan.clone()),
        },
        steps,
        random_plain,
        random_anti_windup,
        perturbed: runs,
    })
}

/// One realization's cost and f32 accuracy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RealizationFigures {
    pub realization: Realization,
    /// Per sample (see `realization::multiply_accumulates`).
    pub multiply_accumulates: usize,
    /// κ₂ of the transformation that produced the realization
    /// (`realization::Realized`).
    pub transform_condition: f64,
    /// max |u_f32 − u_f64| over the replayed traces.
    pub max_f32_deviation: f64,
    /// The same relative to max |u_f64|.
    pub max_f32_relative_deviation: f64,
    /// max |u_f64 − u of the given controller| (equivalence, rounding
    /// level).
    pub max_f64_deviation: f64,
}

/// Replays `traces` through `controller` in both realizations, in f64 and
/// f32 (module docs).
pub fn compare_realizations(
    controller: &DiscreteController,
    traces: &[&Trace],
) -> Result<Vec<RealizationFigures>, AntiWindupError> {
    [Realization::Balanced, Realization::Modal]
        .into_iter()
        .map(|realization| {
            let realized = realize(controller, realization)?;
            let k = &realized.controller;
            let mut original = ControllerRunner::<f64>::new(controller)?;
            let mut wide = ControllerRunner::<f64>::new(k)?;
            let mut narrow = ControllerRunner::<f32>::new(k)?;
            let (mut f32_worst, mut f64_worst, mut largest) = (0.0f64, 0.0f64, 0.0f64);
            for trace in traces {
                for runner in [&mut original as &mut dyn Controller, &mut wide, &mut narrow] {
                    runner.reset();
                }
                let mut u_sat_previous = 0.0;
                for k in 0..trace.r.len() {
                    let (r, y) = (trace.r[k], trace.y[k]);
                    let u0 = original.step(r, y, u_sat_previous);
                    let u64_ = wide.step(r, y, u_sat_previous);
                    let u32_ = narrow.step(r, y, u_sat_previous);
                    f32_worst = f32_worst.max((u32_ - u64_).abs());
                    f64_worst = f64_worst.max((u64_ - u0).abs());
                    largest = largest.max(u64_.abs());
                    u_sat_previous = trace.u_sat[k];
                }
            }
            Ok(RealizationFigures {
                realization,
                multiply_accumulates: multiply_accumulates(k),
                transform_condition: realized.transform_condition,
                max_f32_deviation: f32_worst,
                max_f32_relative_deviation: if largest > 0.0 {
                    f32_worst / largest
                } else {
                    0.0
                },
                max_f64_deviation: f64_worst,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests;
