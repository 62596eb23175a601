//! Equivalence of a generated function block with the Rust reference.
//!
//! [`verify`] compiles the ST text with the embedded interpreter
//! ([`crate::st`]), runs the block call by call next to the
//! [`ReferenceController`] of the same IR, and compares after every call
//! the outputs `u`, `u_limited`, `u_valve`, every state and, with a
//! reference prefilter, its state `r_f`: bit for bit for REAL (the
//! reference computes in f32 in the same operation order, so any
//! difference is a defect of the code or of the interpreter), within
//! 1e-12 relative for LREAL. It also runs the [`IdealController`] (the
//! controller's equations in f64) on the same inputs and reports how far
//! the code's u is from it: the quantisation error of REAL arithmetic.
//!
//! The scenario is a deterministic sequence from a seeded ChaCha8 RNG:
//! reference steps and random references; a first-order measurement
//! y[k+1] = 0.95 y\[k\] + 0.05 u_sat\[k\] plus noise; u_sat\[k\] the reference's
//! u_valve\[k\] (the actuator command: u_limited, or comp(u_limited) with a
//! dead-band compensation), clipped to narrower limits during saturation
//! episodes (so that u_sat ≠ u); a manual u_sat while disabled; reset pulses and enable
//! toggles; for the PLC Coder interface also `ssMethodType` = 0 (initialize)
//! and unknown methods. Inputs are rounded to the element type before both
//! blocks see them, so the comparison is of the arithmetic alone.
//!
//! Relative deviation of two numbers a, b: |a − b| / max(|a|, |b|), 0 when
//! both are equal (this counts −0.0 = +0.0 for LREAL; REAL compares bits).
//!
//! # References
//! - \[IEEE754\] IEEE 754-2019, §4.3 rounding, §5.11 comparisons.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::CodegenError;
use super::PlantInterface;
use super::ir::ControllerIr;
use super::options::{CodegenOptions, ElementType, Interface};
use super::reference::{BlockInputs, BlockOutputs, Element, IdealController, ReferenceController};
use crate::antiwindup::DiscreteController;

/// Largest relative deviation accepted for LREAL code.
pub const LREAL_TOLERANCE: f64 = 1e-12;
/// Fewest samples a verification runs.
pub const MIN_SAMPLES: usize = 2000;

/// The input sequence of a verification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyScenario {
    /// Number of calls (≥ [`MIN_SAMPLES`]).
    pub samples: usize,
    /// Seed of the ChaCha8 RNG that draws the sequence.
    pub seed: u64,
}

impl Default for VerifyScenario {
    fn default() -> Self {
        VerifyScenario {
            samples: 2400,
            seed: 0x6d75_706c_6300,
        }
    }
}

/// The first difference between the block and the reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    /// Call number (0-based).
    pub sample: usize,
    /// `u`, `u_limited` or a state `x[i]` (1-based, code order).
    pub variable: String,
    pub interpreted: f64,
    pub reference: f64,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "call {}: {} = {:e} in the ST block, {:e} in the reference",
            self.sample, self.variable, self.interpreted, self.reference
        )
    }
}

/// The outcome of a verification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyReport {
    pub element_type: ElementType,
    pub samples: usize,
    /// Every compared value had the same bits.
    pub bit_identical: bool,
    /// Largest relative deviation block vs reference over all values.
    pub max_relative_deviation: f64,
    pub first_mismatch: Option<Mismatch>,
    /// Largest |u_code − u_ideal| against the f64 controller.
    pub ideal_max_abs_deviation: f64,
    /// `ideal_max_abs_deviation` over the range (max − min) of u_ideal.
    pub ideal_deviation_relative_to_range: f64,
    /// Coverage of the scenario: calls with reset, disabled calls, calls
    /// with u_sat ≠ u (enabled), initialize calls (PLC Coder), calls in
    /// which the dead-band compensation or its inverse took the ramp
    /// through zero (0 without compensation).
    pub reset_calls: usize,
    pub disabled_calls: usize,
    pub saturated_calls: usize,
    pub initialize_calls: usize,
    #[serde(default)]
    pub compensation_ramp_calls: usize,
}

impl VerifyReport {
    /// Bit-identical for REAL; within [`LREAL_TOLERANCE`] for LREAL.
    pub fn passed(&self) -> bool {
        match self.element_type {
            ElementType::Real => self.bit_identical,
            ElementType::Lreal => self.max_relative_deviation <= LREAL_TOLERANCE,
        }
    }
}

/// A value the comparison reads after each call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observed {
    U,
    ULimited,
    /// The actuator command.
    UValve,
    /// 0-based state index in the code's order.
    State(usize),
    /// The prefilter's state r_f (blocks with a prefilter only).
    FilteredReference,
}

impl Observed {
    fn name(self) -> String {
        match self {
            Observed::U => "u".to_string(),
            Observed::ULimited => "u_limited".to_string(),
            Observed::UValve => "u_valve".to_string(),
            Observed::State(i) => format!("x[{}]", i + 1),
            Observed::FilteredReference => "r_f".to_string(),
        }
    }
}

/// The block being verified: the interpreted FB, or any other
/// implementation of the generated code (a test model, a PLC in the loop).
pub trait BlockUnderTest {
    /// One call; `method` is `ssMethodType` for the PLC Coder interface.
    fn call(&mut self, method: Option<i8>, inputs: &BlockInputs<f64>) -> Result<(), CodegenError>;
    /// A value after the call, widened exactly to f64.
    fn read(&self, what: Observed) -> Result<f64, CodegenError>;
}

/// One call of a scenario: everything but the feedback through u_sat and
/// y, which [`run_calls_against_reference`] closes around the reference.
/// Public so that a test can drive the same comparison with a sequence of
/// its own (the external-compiler test in `tests/compilers.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioCall {
    /// `ssMethodType` for the PLC Coder interface, `None` for the standard
    /// one.
    pub method: Option<i8>,
    /// Reference r\[k\].
    pub r: f64,
    pub reset: bool,
    pub enable: bool,
    /// Measurement noise added to y\[k+1\].
    pub noise: f64,
    /// Narrower limit of the applied control during a saturation episode.
    pub episode_limit: Option<f64>,
    /// The applied control while disabled (manual mode).
    pub manual_u: f64,
}

/// The scenario's calls (everything but the feedback through u_sat and y).
fn scenario_calls(scenario: &VerifyScenario, plc_coder: bool) -> Vec<ScenarioCall> {
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    let mut calls = Vec::with_capacity(scenario.samples);
    let mut r = 0.0;
    let mut random_reference = false;
    let mut episode: Option<(usize, f64)> = None;
    let mut disabled_until = 0usize;
    let mut manual_u = 0.0;
    let mut reset_left = 0usize;
    for k in 0..scenario.samples {
        // Reference: a new step every 150–400 samples; every third
        // segment a random reference instead.
        if k % 250 == 0 {
            r = rng.random_range(-0.8..0.8);
            random_reference = rng.random_range(0..3) == 0;
        }
        let r_k = if random_reference {
            r + rng.random_range(-0.5..0.5)
        } else {
            r
        };
        // Saturation episodes of 50–200 samples.
        if episode.is_none_or(|(end, _)| k >= end) {
            episode = None;
            if rng.random_range(0..400) == 0 || k == 300 {
                let length = rng.random_range(50..200);
                episode = Some((k + length, rng.random_range(0.05..0.4)));
            }
        }
        // Disabled windows of 20–60 samples.
        if k >= disabled_until && (rng.random_range(0..600) == 0 || k == 900) {
            disabled_until = k + rng.random_range(20..60);
            manual_u = rng.random_range(-0.5..0.5);
        }
        let enable = k >= disabled_until;
        // Reset pulses of 1–3 samples.
        if reset_left == 0 && (rng.random_range(0..300) == 0 || k == 600) {
            reset_left = rng.random_range(1..4);
        }
        let reset = reset_left > 0;
        reset_left = reset_left.saturating_sub(1);
        let method = plc_coder.then(|| {
            if k == 0 || k == 1500 || rng.random_range(0..700) == 0 {
                0
            } else if rng.random_range(0..900) == 0 || k == 1700 {
                3
            } else {
                1
            }
        });
        calls.push(ScenarioCall {
            method,
            r: r_k,
            reset,
            enable,
            noise: rng.random_range(-0.01..0.01),
            episode_limit: episode.map(|(_, limit)| limit),
            manual_u,
        });
    }
    calls
}

fn relative_deviation(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Runs `block` against the reference of `ir` over the scenario and
/// reports the comparison (it does not fail on a mismatch: see
/// [`VerifyReport::passed`]).
pub fn run_against_reference<T: Element>(
    block: &mut dyn BlockUnderTest,
    ir: &ControllerIr,
    controller: &DiscreteController,
    options: &CodegenOptions,
    scenario: &VerifyScenario,
) -> Result<VerifyReport, CodegenError> {
    if scenario.samples < MIN_SAMPLES {
        return Err(CodegenError::ScenarioTooShort {
            samples: scenario.samples,
            minimum: MIN_SAMPLES,
        });
    }
    let plc_coder = options.interface == Interface::PlcCoder;
    run_calls_against_reference::<T>(block, ir, controller, &scenario_calls(scenario, plc_coder))
}

/// [`run_against_reference`] over a given call sequence (at least
/// [`MIN_SAMPLES`] calls; `method` must be set on every call for the PLC
/// Coder interface and on none for the standard one). The feedback is the
/// module documentation's: y[k+1] = 0.95 y\[k\] + 0.05 u_sat\[k\] + noise,
/// u_sat\[k\] the reference's u_limited\[k\] clipped to the episode limit, or
/// the manual u while disabled; so the inputs the block sees depend only on
/// the reference, never on the block.
pub fn run_calls_against_reference<T: Element>(
    block: &mut dyn BlockUnderTest,
    ir: &ControllerIr,
    controller: &DiscreteController,
    calls: &[ScenarioCall],
) -> Result<VerifyReport, CodegenError> {
    if calls.len() < MIN_SAMPLES {
        return Err(CodegenError::ScenarioTooShort {
            samples: calls.len(),
            minimum: MIN_SAMPLES,
        });
    }
    let mut reference = ReferenceController::<T>::new(ir)?;
    let plant = *ir.plant_interface();
    let prefilter = ir.prefilter().map(|p| p.design);
    let fresh_ideal =
        || IdealController::new(controller, ir.reset, &plant).with_prefilter(prefilter);
    let mut ideal = fresh_ideal();
    let round = |v: f64| T::from_f64(v).to_f64();
    let n = ir.order();
    let mut observed = vec![Observed::U, Observed::ULimited, Observed::UValve];
    observed.extend((0..n).map(Observed::State));
    if prefilter.is_some() {
        observed.push(Observed::FilteredReference);
    }

    let mut report = VerifyReport {
        element_type: T::TYPE,
        samples: calls.len(),
        bit_identical: true,
        max_relative_deviation: 0.0,
        first_mismatch: None,
        ideal_max_abs_deviation: 0.0,
        ideal_deviation_relative_to_range: 0.0,
        reset_calls: 0,
        disabled_calls: 0,
        saturated_calls: 0,
        initialize_calls: 0,
        compensation_ramp_calls: 0,
    };
    let (mut ideal_min, mut ideal_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = 0.0;
    let mut u_sat = 0.0;
    for (k, call) in calls.iter().enumerate() {
        let inputs = BlockInputs {
            r: round(call.r),
            y: round(y),
            u_sat: round(u_sat),
            reset: call.reset,
            enable: call.enable,
        };
        block.call(call.method, &inputs)?;
        let typed = inputs.to_element::<T>();
        let out: BlockOutputs<T> = match call.method {
            Some(method) => reference.call_plc_coder(method, &typed),
            None => reference.step(&typed),
        };
        let steps = call.method.is_none_or(|m| m == 1);
        let ideal_out = match call.method {
            Some(0) => {
                ideal = fresh_ideal();
                None
            }
            _ if steps => Some(ideal.step(&inputs)),
            _ => None,
        };
        report.reset_calls += usize::from(steps && call.enable && call.reset);
        report.disabled_calls += usize::from(steps && !call.enable);
        report.initialize_calls += usize::from(call.method == Some(0));

        for &what in &observed {
            let reference_value = match what {
                Observed::U => out.u.to_f64(),
                Observed::ULimited => out.u_limited.to_f64(),
                Observed::UValve => out.u_valve.to_f64(),
                Observed::State(i) => reference.states().get(i).map_or(f64::NAN, |x| x.to_f64()),
                Observed::FilteredReference => reference
                    .filtered_reference()
                    .map_or(f64::NAN, |r| r.to_f64()),
            };
            let value = block.read(what)?;
            let same_bits = match T::TYPE {
                ElementType::Real => (value as f32).to_bits() == (reference_value as f32).to_bits(),
                ElementType::Lreal => value.to_bits() == reference_value.to_bits(),
            };
            let deviation = if value.is_nan() || reference_value.is_nan() {
                if same_bits { 0.0 } else { f64::INFINITY }
            } else {
                relative_deviation(value, reference_value)
            };
            report.bit_identical &= same_bits;
            report.max_relative_deviation = report.max_relative_deviation.max(deviation);
            let fails = match T::TYPE {
                ElementType::Real => !same_bits,
                ElementType::Lreal => deviation > LREAL_TOLERANCE,
            };
            if fails && report.first_mismatch.is_none() {
                report.first_mismatch = Some(Mismatch {
                    sample: k,
                    variable: what.name(),
                    interpreted: value,
                    reference: reference_value,
                });
            }
        }
        if let Some(ideal_out) = ideal_out
            && call.enable
        {
            let dev = (out.u.to_f64() - ideal_out.u).abs();
            report.ideal_max_abs_deviation = report.ideal_max_abs_deviation.max(dev);
            ideal_min = ideal_min.min(ideal_out.u);
            ideal_max = ideal_max.max(ideal_out.u);
        }

        if let Some(c) = ir.compensation() {
            let in_ramp =
                out.u_limited.to_f64().abs() <= c.ramp || inputs.u_sat.abs() <= c.ramp_end_command;
            report.compensation_ramp_calls += usize::from(steps && in_ramp);
        }

        // The plant and the actuator for the next call.
        let command = out.u_valve.to_f64();
        u_sat = if !call.enable {
            call.manual_u
        } else if let Some(limit) = call.episode_limit {
            command.clamp(-limit, limit)
        } else {
            command
        };
        let limited = u_sat != command || out.u_limited != out.u;
        report.saturated_calls += usize::from(steps && call.enable && limited);
        y = 0.95 * y + 0.05 * u_sat + call.noise;
    }
    let range = ideal_max - ideal_min;
    report.ideal_deviation_relative_to_range = if range > 0.0 {
        report.ideal_max_abs_deviation / range
    } else {
        0.0
    };
    Ok(report)
}

/// The interpreted function block (an instance of the compiled `.st` text).
struct InterpretedBlock<'p> {
    instance: crate::st::Instance<'p>,
    limits: crate::st::Limits,
    element_type: ElementType,
    loops: bool,
    plc_coder: bool,
    source: &'p str,
    /// The source's file name in diagnostics.
    source_name: String,
}

impl<'p> InterpretedBlock<'p> {
    /// A fresh (power-up) instance of `options.fb_name` in `program`,
    /// compiled from `source`.
    fn new(
        program: &'p crate::st::Program,
        source: &'p str,
        options: &CodegenOptions,
    ) -> Result<Self, CodegenError> {
        let instance =
            program
                .instantiate(&options.fb_name)
                .map_err(|e| CodegenError::Interpreter {
                    message: e.render(source, &default_source_name(options)),
                })?;
        Ok(InterpretedBlock {
            instance,
            limits: crate::st::Limits::default(),
            element_type: options.element_type,
            loops: options.loops == super::options::LoopStyle::Loops,
            plc_coder: options.interface == Interface::PlcCoder,
            source,
            source_name: default_source_name(options),
        })
    }

    fn runtime_error(&self, error: &crate::st::RuntimeError) -> CodegenError {
        CodegenError::Interpreter {
            message: error.render(self.source, &self.source_name),
        }
    }

    fn number(&self, value: crate::st::Value, what: &str) -> Result<f64, CodegenError> {
        match value {
            crate::st::Value::Real(v) => Ok(f64::from(v)),
            crate::st::Value::Lreal(v) => Ok(v),
            other => Err(CodegenError::Interpreter {
                message: format!("{what} is {other:?}, not a real number"),
            }),
        }
    }

    fn real(&self, v: f64) -> crate::st::Value {
        match self.element_type {
            ElementType::Real => crate::st::Value::Real(v as f32),
            ElementType::Lreal => crate::st::Value::Lreal(v),
        }
    }
}

impl BlockUnderTest for InterpretedBlock<'_> {
    fn call(&mut self, method: Option<i8>, inputs: &BlockInputs<f64>) -> Result<(), CodegenError> {
        use crate::st::Value;
        let (r, y, u_sat) = (
            self.real(inputs.r),
            self.real(inputs.y),
            self.real(inputs.u_sat),
        );
        let mut set = |name: &str, value: Value| -> Result<(), CodegenError> {
            self.instance
                .set_input(name, value)
                .map_err(|e| CodegenError::Interpreter {
                    message: e.render(self.source, &self.source_name),
                })
        };
        if self.plc_coder {
            set("ssMethodType", Value::Sint(method.unwrap_or(1)))?;
        }
        set("r", r)?;
        set("y", y)?;
        set("u_sat", u_sat)?;
        set("reset", Value::Bool(inputs.reset))?;
        set("enable", Value::Bool(inputs.enable))?;
        let limits = self.limits;
        self.instance
            .call(&limits)
            .map_err(|e| self.runtime_error(&e))
    }

    fn read(&self, what: Observed) -> Result<f64, CodegenError> {
        let value = match what {
            Observed::U => self.instance.get("u"),
            Observed::ULimited => self.instance.get("u_limited"),
            Observed::UValve => self.instance.get("u_valve"),
            Observed::State(i) if self.loops => self.instance.get_element("x", &[i as i64 + 1]),
            Observed::State(i) => self.instance.get(&format!("x_{}", i + 1)),
            Observed::FilteredReference => self.instance.get("r_f"),
        }
        .map_err(|e| self.runtime_error(&e))?;
        self.number(value, &what.name())
    }
}

/// Compiles `st_source` with the embedded interpreter and runs its
/// function block call by call against the Rust reference of `controller`
/// through `plant` under `options` (see the module documentation). Returns the report if
/// the block is equivalent (bit-identical for REAL, within
/// [`LREAL_TOLERANCE`] for LREAL) and [`CodegenError::NotEquivalent`] with
/// the report, first mismatch included, if it is not.
pub fn verify(
    st_source: &str,
    controller: &DiscreteController,
    plant: &PlantInterface,
    options: &CodegenOptions,
    scenario: &VerifyScenario,
) -> Result<VerifyReport, CodegenError> {
    verify_named(
        st_source,
        &default_source_name(options),
        controller,
        plant,
        options,
        scenario,
    )
}

/// The file name diagnostics give a source that has none yet: the one
/// code generation writes it to.
fn default_source_name(options: &CodegenOptions) -> String {
    format!("{}.st", options.file_stem)
}

/// [`verify`] with the source's file name for diagnostics (the user's
/// file, e.g. `plc-out/x/mu_controller.st`).
pub fn verify_named(
    st_source: &str,
    source_name: &str,
    controller: &DiscreteController,
    plant: &PlantInterface,
    options: &CodegenOptions,
    scenario: &VerifyScenario,
) -> Result<VerifyReport, CodegenError> {
    let ir = ControllerIr::build(controller, plant, options)?;
    let program = crate::st::Program::compile(st_source).map_err(|diagnostics| {
        CodegenError::Interpreter {
            message: crate::st::diagnostics::render_list(
                &diagnostics,
                st_source,
                source_name,
                crate::st::diagnostics::MAX_LISTED,
            ),
        }
    })?;
    let mut block = InterpretedBlock::new(&program, st_source, options)?;
    block.source_name = source_name.to_string();
    let report = match options.element_type {
        ElementType::Real => {
            run_against_reference::<f32>(&mut block, &ir, controller, options, scenario)?
        }
        ElementType::Lreal => {
            run_against_reference::<f64>(&mut block, &ir, controller, options, scenario)?
        }
    };
    if report.passed() {
        Ok(report)
    } else {
        Err(CodegenError::NotEquivalent(Box::new(report)))
    }
}

/// The interpreted function block as a [`crate::plant::Controller`], for
/// software-in-the-loop runs: every call enabled without reset (and
/// `ssMethodType = 1`), returning `u_valve`, the command that drives the
/// actuator, and fed back the command applied; `reset` creates a fresh
/// instance (power-up state).
/// An interpreter error makes `step` return NaN, which the closed-loop
/// runner reports; the error is kept in [`InterpretedLoopController::error`].
pub struct InterpretedLoopController<'p> {
    program: &'p crate::st::Program,
    block: InterpretedBlock<'p>,
    fb_name: String,
    error: Option<String>,
}

impl<'p> InterpretedLoopController<'p> {
    /// An instance of `options.fb_name` from the compiled `program`, whose
    /// source text is `source` (for error messages).
    pub fn new(
        program: &'p crate::st::Program,
        source: &'p str,
        options: &CodegenOptions,
    ) -> Result<Self, CodegenError> {
        Ok(InterpretedLoopController {
            program,
            block: InterpretedBlock::new(program, source, options)?,
            fb_name: options.fb_name.clone(),
            error: None,
        })
    }

    /// Names the source in diagnostics (default: the generated file's name).
    pub fn named(mut self, source_name: &str) -> Self {
        self.block.source_name = source_name.to_string();
        self
    }

    /// The first interpreter error of the run, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

impl crate::plant::Controller for InterpretedLoopController<'_> {
    fn reset(&mut self) {
        match self.program.instantiate(&self.fb_name) {
            Ok(instance) => self.block.instance = instance,
            Err(e) => {
                self.error
                    .get_or_insert_with(|| e.render(self.block.source, &self.block.source_name));
            }
        }
    }

    fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64 {
        let inputs = BlockInputs {
            r,
            y,
            u_sat: u_applied_previous,
            reset: false,
            enable: true,
        };
        let result = self
            .block
            .call(Some(1), &inputs)
            .and_then(|()| self.block.read(Observed::UValve));
        match result {
            Ok(u) => u,
            Err(e) => {
                self.error.get_or_insert_with(|| e.to_string());
                f64::NAN
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::fixtures;
    use crate::codegen::options::{LoopStyle, ResetMode};

    /// A Rust model of the block: the reference itself, optionally with a
    /// defect from a given call on.
    struct Model<T: Element> {
        block: ReferenceController<T>,
        defect_from: Option<usize>,
        calls: usize,
    }

    impl<T: Element> BlockUnderTest for Model<T> {
        fn call(
            &mut self,
            method: Option<i8>,
            inputs: &BlockInputs<f64>,
        ) -> Result<(), CodegenError> {
            let typed = inputs.to_element::<T>();
            match method {
                Some(m) => {
                    self.block.call_plc_coder(m, &typed);
                }
                None => {
                    self.block.step(&typed);
                }
            }
            self.calls += 1;
            Ok(())
        }

        fn read(&self, what: Observed) -> Result<f64, CodegenError> {
            let out = self.block.outputs();
            let value = match what {
                Observed::U => out.u.to_f64(),
                Observed::ULimited => out.u_limited.to_f64(),
                Observed::UValve => out.u_valve.to_f64(),
                Observed::State(i) => self.block.states()[i].to_f64(),
                Observed::FilteredReference => self
                    .block
                    .filtered_reference()
                    .map_or(f64::NAN, |r| r.to_f64()),
            };
            let defective = self.defect_from.is_some_and(|k| self.calls > k) && what == Observed::U;
            // One unit in the last place of f32 (far above f64's).
            Ok(if defective {
                value + value.abs().max(1e-30) * 1.2e-7
            } else {
                value
            })
        }
    }

    fn model<T: Element>(ir: &ControllerIr, defect_from: Option<usize>) -> Model<T> {
        Model {
            block: ReferenceController::<T>::new(ir).expect("type"),
            defect_from,
            calls: 0,
        }
    }

    /// Runs the model (with an optional defect) against the reference.
    fn model_report(
        k: &DiscreteController,
        options: &CodegenOptions,
        defect_from: Option<usize>,
        scenario: &VerifyScenario,
    ) -> Result<VerifyReport, CodegenError> {
        let ir = ControllerIr::build(k, &PlantInterface::default(), options)?;
        match options.element_type {
            ElementType::Real => run_against_reference::<f32>(
                &mut model::<f32>(&ir, defect_from),
                &ir,
                k,
                options,
                scenario,
            ),
            ElementType::Lreal => run_against_reference::<f64>(
                &mut model::<f64>(&ir, defect_from),
                &ir,
                k,
                options,
                scenario,
            ),
        }
    }

    #[test]
    fn the_reference_agrees_with_itself_over_every_option() {
        let k = fixtures::modal(&[1, 2, 2, 1, 2], 51);
        for options in crate::codegen::tests::option_matrix() {
            let report =
                model_report(&k, &options, None, &VerifyScenario::default()).expect("runs");
            assert!(report.passed() && report.bit_identical, "{report:?}");
            // The scenario covers resets, disabling and saturation.
            assert!(report.reset_calls >= 1, "{report:?}");
            assert!(report.disabled_calls >= 20, "{report:?}");
            assert!(report.saturated_calls >= 50, "{report:?}");
            if options.interface == Interface::PlcCoder {
                assert!(report.initialize_calls >= 2, "{report:?}");
            }
        }
    }

    #[test]
    fn a_one_ulp_defect_is_found_at_its_sample() {
        let k = fixtures::dense_stable(8, 52);
        let options = CodegenOptions::default();
        let report =
            model_report(&k, &options, Some(700), &VerifyScenario::default()).expect("runs");
        assert!(!report.passed());
        let mismatch = report.first_mismatch.expect("found");
        assert_eq!(mismatch.variable, "u");
        assert!(mismatch.sample >= 700, "{mismatch:?}");
        assert!(mismatch.sample < 720, "{mismatch:?}");
    }

    #[test]
    fn real_code_stays_close_to_the_ideal_controller() {
        // Deviation of the REAL reference from the f64 controller: the
        // rounding of coefficients and arithmetic, eps_f32 = 1.2e-7 times
        // the amplification of the recursion; far below 1e-3 of the range.
        let k = fixtures::paper_order_dense(53);
        let options = CodegenOptions {
            loops: LoopStyle::Unrolled,
            reset: ResetMode::Bumpless,
            ..CodegenOptions::default()
        };
        let report = model_report(&k, &options, None, &VerifyScenario::default()).expect("runs");
        assert!(report.ideal_max_abs_deviation > 0.0);
        assert!(
            report.ideal_deviation_relative_to_range < 1e-3,
            "{report:?}"
        );
        let lreal = CodegenOptions {
            element_type: ElementType::Lreal,
            ..options
        };
        let report = model_report(&k, &lreal, None, &VerifyScenario::default()).expect("runs");
        assert!(
            report.ideal_deviation_relative_to_range < 1e-10,
            "{report:?}"
        );
    }

    #[test]
    fn short_scenarios_are_rejected() {
        let k = fixtures::dense_stable(2, 1);
        let options = CodegenOptions::default();
        let scenario = VerifyScenario {
            samples: 100,
            ..VerifyScenario::default()
        };
        assert!(matches!(
            model_report(&k, &options, None, &scenario),
            Err(CodegenError::ScenarioTooShort { .. })
        ));
    }
}

/// The reference block as a [`crate::plant::Controller`], for closed-loop
/// runs: every call enabled, no reset, returning `u_valve`; `reset` is the
/// power-up state.
#[derive(Debug, Clone)]
pub struct ReferenceLoopController<T: Element> {
    block: ReferenceController<T>,
}

impl<T: Element> ReferenceLoopController<T> {
    pub fn new(ir: &ControllerIr) -> Result<Self, CodegenError> {
        Ok(ReferenceLoopController {
            block: ReferenceController::new(ir)?,
        })
    }
}

impl<T: Element> crate::plant::Controller for ReferenceLoopController<T> {
    fn reset(&mut self) {
        self.block.initialize();
    }

    fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64 {
        let inputs = BlockInputs {
            r,
            y,
            u_sat: u_applied_previous,
            reset: false,
            enable: true,
        };
        self.block.step(&inputs.to_element::<T>()).u_valve.to_f64()
    }
}

/// A software-in-the-loop run: `block` (one of the loop controllers of
/// this module, which return the block's `u_valve`) closes the loop around
/// `valve`, the raw actuator and plant with no compensation in the model,
/// so the dead-band compensation that acts is the block's own. The
/// actuator's limits are the valve-side images comp(u₀ + u_min),
/// comp(u₀ + u_max) of the controller's limits; the command applied is fed
/// back as u_sat.
pub fn run_on_valve(
    valve: &mut dyn crate::plant::Plant,
    block: &mut dyn crate::plant::Controller,
    reference: &[f64],
    controller: &DiscreteController,
    plant: &PlantInterface,
) -> Result<crate::plant::ClosedLoopLog, crate::plant::PlantError> {
    let map = plant.compensation;
    let u0 = plant.operating_point.u;
    crate::plant::run_closed_loop(
        valve,
        block,
        reference,
        map.apply(controller.u_min + u0),
        map.apply(controller.u_max + u0),
    )
}

/// The ideal f64 controller as a [`crate::plant::Controller`], returning
/// its u_valve.
#[derive(Debug, Clone)]
pub struct IdealLoopController {
    controller: DiscreteController,
    reset: super::options::ResetMode,
    plant: PlantInterface,
    block: IdealController,
}

impl IdealLoopController {
    pub fn new(
        controller: &DiscreteController,
        reset: super::options::ResetMode,
        plant: &PlantInterface,
    ) -> Self {
        IdealLoopController {
            controller: controller.clone(),
            reset,
            plant: *plant,
            block: IdealController::new(controller, reset, plant),
        }
    }
}

impl crate::plant::Controller for IdealLoopController {
    fn reset(&mut self) {
        self.block = IdealController::new(&self.controller, self.reset, &self.plant);
    }

    fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64 {
        let inputs = BlockInputs {
            r,
            y,
            u_sat: u_applied_previous,
            reset: false,
            enable: true,
        };
        self.block.step(&inputs).u_valve
    }
}

#[cfg(test)]
mod closed_loop_tests {
    use super::*;
    use crate::codegen::fixtures;
    use crate::plant::{
        SimulationOptions, SpoolValve, SpoolValveParams, band_limited_random_reference,
        run_closed_loop, step_reference,
    };

    fn plant() -> SpoolValve {
        SpoolValve::new(SpoolValveParams::default(), SimulationOptions::default()).expect("plant")
    }

    #[test]
    fn real_code_in_the_loop_tracks_the_ideal_closed_loop() {
        let k = fixtures::spool_valve_pi();
        let options = CodegenOptions::default();
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &options).expect("valid");
        let reference = band_limited_random_reference(2.0, 0.5, 20.0, k.ts, 7).expect("reference");
        let real = run_closed_loop(
            &mut plant(),
            &mut ReferenceLoopController::<f32>::new(&ir).expect("REAL"),
            &reference,
            k.u_min,
            k.u_max,
        )
        .expect("runs");
        let ideal = run_closed_loop(
            &mut plant(),
            &mut IdealLoopController::new(&k, options.reset, &PlantInterface::default()),
            &reference,
            k.u_min,
            k.u_max,
        )
        .expect("runs");
        // The loop tracks (the controller is meaningful): RMS error well
        // below the RMS reference …
        let rms = |v: &mut dyn Iterator<Item = f64>| {
            let (sum, count) = v.fold((0.0, 0usize), |(s, c), x| (s + x * x, c + 1));
            (sum / count as f64).sqrt()
        };
        let error = rms(&mut ideal.r.iter().zip(&ideal.y).map(|(r, y)| r - y));
        let signal = rms(&mut ideal.r.iter().copied());
        assert!(
            error < 0.2 * signal,
            "RMS tracking error {error} mm of {signal} mm"
        );
        // … and REAL arithmetic changes the closed loop by far less than the
        // sensor noise (0.005 mm).
        let deviation = real
            .y
            .iter()
            .zip(&ideal.y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(deviation < 1e-3, "closed-loop deviation {deviation} mm");
        let step = step_reference(1.0, 0.1, 1.0, k.ts).expect("step");
        let log = run_closed_loop(
            &mut plant(),
            &mut ReferenceLoopController::<f32>::new(&ir).expect("REAL"),
            &step,
            k.u_min,
            k.u_max,
        )
        .expect("runs");
        let metrics = crate::plant::step_metrics(&log, 1.0, 0.1).expect("metrics");
        assert!(metrics.overshoot_percent < 25.0, "{metrics:?}");
        assert!(
            metrics.settling_time.is_some_and(|t| t < 0.5),
            "{metrics:?}"
        );
    }
}

#[cfg(test)]
mod interpreter_tests {
    use super::*;
    use crate::codegen::tests::{
        controller_cases, low_order_cases, meta, option_matrix, option_tag,
    };
    use crate::codegen::{PlantInterface, fixtures, generate};
    use crate::plant::{
        SimulationOptions, SpoolValve, SpoolValveParams, band_limited_random_reference,
        run_closed_loop,
    };

    #[test]
    fn every_option_combination_is_equivalent_to_the_reference() {
        let scenario = VerifyScenario::default();
        let cases = controller_cases()
            .into_iter()
            .take(6)
            .chain(low_order_cases());
        for (name, k) in cases {
            for options in option_matrix() {
                let code =
                    generate(&k, &PlantInterface::default(), &options, &meta()).expect("generates");
                match verify(
                    &code.st_source,
                    &k,
                    &PlantInterface::default(),
                    &options,
                    &scenario,
                ) {
                    Ok(report) => {
                        assert!(report.samples >= MIN_SAMPLES);
                        assert!(
                            report.passed(),
                            "{name} {}: {report:?}",
                            option_tag(&options)
                        );
                        if options.element_type == ElementType::Real {
                            assert!(report.bit_identical);
                        }
                    }
                    Err(e) => panic!("{name} {}: {e}", option_tag(&options)),
                }
            }
        }
    }

    #[test]
    fn paper_order_controllers_are_equivalent() {
        let scenario = VerifyScenario::default();
        for (name, k) in controller_cases().into_iter().skip(6) {
            for options in option_matrix().into_iter().step_by(5) {
                let code =
                    generate(&k, &PlantInterface::default(), &options, &meta()).expect("generates");
                let report = verify(
                    &code.st_source,
                    &k,
                    &PlantInterface::default(),
                    &options,
                    &scenario,
                )
                .unwrap_or_else(|e| panic!("{name} {}: {e}", option_tag(&options)));
                assert!(report.passed(), "{report:?}");
            }
        }
    }

    /// The compensated block (comp⁻¹ of u_sat, comp of u_limited), also
    /// with an operating point, is bit-identical to the reference in every
    /// option, and the scenario
    /// takes every branch: the ramps of both maps, saturation, reset and
    /// disabled calls.
    #[test]
    fn compensated_blocks_are_equivalent_to_the_reference() {
        let scenario = VerifyScenario::default();
        let cases = controller_cases()
            .into_iter()
            .take(3)
            .chain(low_order_cases().into_iter().skip(4).take(2));
        for ((name, k), plant) in cases.zip([
            fixtures::valve_compensation(),
            fixtures::operating_point(),
            fixtures::valve_compensation(),
            fixtures::operating_point(),
            fixtures::operating_point(),
        ]) {
            for options in option_matrix() {
                let code = generate(&k, &plant, &options, &meta()).expect("generates");
                let report = verify(&code.st_source, &k, &plant, &options, &scenario)
                    .unwrap_or_else(|e| panic!("{name} {}: {e}", option_tag(&options)));
                assert!(
                    report.passed(),
                    "{name} {}: {report:?}",
                    option_tag(&options)
                );
                if options.element_type == ElementType::Real {
                    assert!(report.bit_identical);
                }
                assert!(report.compensation_ramp_calls >= 20, "{report:?}");
                assert!(report.saturated_calls >= 50, "{report:?}");
            }
        }
    }

    /// With the reference prefilter on, the interpreted block is
    /// equivalent to the reference in every option (its state r_f
    /// compared after every call too), with and without a compensation;
    /// a digit changed in its gain, or the prefilter left out of the
    /// code, is found.
    #[test]
    fn prefiltered_blocks_are_equivalent_to_the_reference() {
        use crate::codegen::PrefilterOptions;
        let scenario = VerifyScenario::default();
        let cases = [
            (
                "dense8",
                fixtures::dense_stable(8, 81),
                PlantInterface::default(),
            ),
            (
                "modal1",
                fixtures::modal(&[1], 82),
                fixtures::valve_compensation(),
            ),
            (
                "real1_pair1",
                fixtures::modal(&[1, 2], 83),
                fixtures::operating_point(),
            ),
        ];
        for (name, k, plant) in &cases {
            for options in option_matrix() {
                let options = CodegenOptions {
                    prefilter: PrefilterOptions::first_order(3.0 * k.ts),
                    ..options
                };
                let code = generate(k, plant, &options, &meta()).expect("generates");
                let report = verify(&code.st_source, k, plant, &options, &scenario)
                    .unwrap_or_else(|e| panic!("{name} {}: {e}", option_tag(&options)));
                assert!(
                    report.passed(),
                    "{name} {}: {report:?}",
                    option_tag(&options)
                );
                if options.element_type == ElementType::Real {
                    assert!(report.bit_identical);
                }
            }
        }
        let (_, k, plant) = &cases[0];
        let options = CodegenOptions {
            prefilter: PrefilterOptions::first_order(3.0 * k.ts),
            ..CodegenOptions::default()
        };
        let code = generate(k, plant, &options, &meta()).expect("generates");
        let corrupted = corrupt_after(&code.st_source, "PF_GAIN : REAL := ", 5);
        match verify(&corrupted, k, plant, &options, &scenario) {
            Err(CodegenError::NotEquivalent(report)) => {
                let mismatch = report.first_mismatch.as_ref().expect("located");
                assert_eq!(mismatch.variable, "r_f", "{mismatch:?}");
            }
            other => panic!("corrupted PF_GAIN passed: {other:?}"),
        }
        let unfiltered = generate(k, plant, &CodegenOptions::default(), &meta()).expect("plain");
        assert!(matches!(
            verify(&unfiltered.st_source, k, plant, &options, &scenario),
            Err(CodegenError::Interpreter { .. } | CodegenError::NotEquivalent(_))
        ));
    }

    /// A block generated without the compensation fails against the
    /// compensated reference, and one digit changed in a compensation
    /// constant is found: the comparison sees the compensation.
    #[test]
    fn a_wrong_or_missing_compensation_fails_loudly() {
        let k = fixtures::dense_stable(4, 63);
        let plant = fixtures::valve_compensation();
        let options = CodegenOptions::default();
        let scenario = VerifyScenario::default();
        let plain = generate(&k, &PlantInterface::default(), &options, &meta()).expect("plain");
        assert!(matches!(
            verify(&plain.st_source, &k, &plant, &options, &scenario),
            Err(CodegenError::Interpreter { .. } | CodegenError::NotEquivalent(_))
        ));
        let code = generate(&k, &plant, &options, &meta()).expect("compensated");
        for marker in ["COMP_D : REAL := ", "COMP_INV_SLOPE : REAL := "] {
            let corrupted = corrupt_after(&code.st_source, marker, 4);
            match verify(&corrupted, &k, &plant, &options, &scenario) {
                Err(CodegenError::NotEquivalent(report)) => {
                    assert!(report.first_mismatch.is_some(), "{marker}");
                }
                other => panic!("{marker}: corrupted file passed: {other:?}"),
            }
        }
    }

    /// The deployed code in closed loop with the raw valve (the
    /// compensation done by the interpreted block itself, `run_on_valve`)
    /// gives the step responses that the nonlinear evaluation computes for
    /// the f64 controller on `CompensatedPlant`, to the REAL rounding of the
    /// block; the same block without its compensation does not.
    #[test]
    fn software_in_the_loop_on_the_raw_valve_matches_the_compensated_evaluation() {
        use crate::antiwindup::{EvaluationOptions, RandomReferenceOptions, evaluate};
        use crate::plant::step_reference;
        let k = fixtures::spool_valve_pi();
        let plant = fixtures::valve_compensation();
        let evaluation_options = EvaluationOptions {
            step_amplitudes_mm: vec![0.5, 2.5],
            random_reference: RandomReferenceOptions {
                duration: 0.5,
                ..RandomReferenceOptions::default()
            },
            ..EvaluationOptions::default()
        };
        let evaluation = evaluate(
            &SpoolValveParams::default(),
            &SimulationOptions::default(),
            &k,
            &k,
            &evaluation_options,
            &plant.compensation,
        )
        .expect("evaluation runs");
        let options = CodegenOptions::default();
        let sil = |plant: &PlantInterface, amplitude: f64| {
            let code = generate(&k, plant, &options, &meta()).expect("generates");
            let program = crate::st::Program::compile(&code.st_source).expect("compiles");
            let mut block = InterpretedLoopController::new(&program, &code.st_source, &options)
                .expect("instance");
            let reference = step_reference(
                amplitude,
                evaluation_options.step_time,
                evaluation_options.duration,
                k.ts,
            )
            .expect("step");
            let mut valve =
                SpoolValve::new(SpoolValveParams::default(), SimulationOptions::default())
                    .expect("plant");
            run_on_valve(&mut valve, &mut block, &reference, &k, plant).expect("runs")
        };
        let max_deviation = |a: &[f64], b: &[f64]| {
            assert_eq!(a.len(), b.len());
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        for step in &evaluation.steps {
            let expected = &step.plain.trace;
            let deployed = sil(&plant, step.amplitude_mm);
            // The valve command: comp of the applied controller output.
            let command: Vec<f64> = expected
                .u_sat
                .iter()
                .map(|&u| plant.compensation.apply(u))
                .collect();
            let dy = max_deviation(&deployed.y, &expected.y);
            let du = max_deviation(&deployed.u_sat, &command);
            // REAL rounding of the block (≈ 1e-7 relative) carried through
            // the loop: measured 1.6e-7 mm at 0.5 mm, 7.6e-7 mm at 2.5 mm
            // (saturated), against 0.34 and 0.43 mm without compensation.
            assert!(dy < 1e-5, "{} mm: max |dy| = {dy} mm", step.amplitude_mm);
            assert!(du < 1e-5, "{} mm: max |du| = {du}", step.amplitude_mm);
            let raw = sil(&PlantInterface::default(), step.amplitude_mm);
            let dy_raw = max_deviation(&raw.y, &expected.y);
            assert!(
                dy_raw > 100.0 * dy.max(1e-5),
                "{} mm: the uncompensated block is as close ({dy_raw} mm)",
                step.amplitude_mm
            );
        }
    }

    /// Changes the digit `place` places after the decimal point of the
    /// first real literal after `marker` (0 → 1, …, 9 → 8).
    fn corrupt_after(st: &str, marker: &str, place: usize) -> String {
        let start = st.find(marker).expect("marker") + marker.len();
        let point = start + st[start..].find('.').expect("a real literal");
        let digit = point + place;
        let mut bytes = st.as_bytes().to_vec();
        assert!(bytes[digit].is_ascii_digit(), "{}", &st[point..digit + 1]);
        bytes[digit] = if bytes[digit] == b'9' {
            b'8'
        } else {
            bytes[digit] + 1
        };
        String::from_utf8(bytes).expect("ASCII")
    }

    #[test]
    fn a_flipped_coefficient_digit_fails_loudly() {
        let k = fixtures::dense_stable(8, 61);
        let cases = [
            // The sixth decimal of A[1, 1] (REAL: well above one ulp).
            (
                CodegenOptions::default(),
                "A : ARRAY[1..8, 1..8] OF REAL := [",
                6,
            ),
            (
                CodegenOptions {
                    loops: super::super::options::LoopStyle::Unrolled,
                    coefficients: super::super::options::CoefficientStorage::Literals,
                    element_type: ElementType::Lreal,
                    ..CodegenOptions::default()
                },
                "x_next_3 := ",
                3,
            ),
        ];
        for (options, marker, place) in cases {
            let code =
                generate(&k, &PlantInterface::default(), &options, &meta()).expect("generates");
            let corrupted = corrupt_after(&code.st_source, marker, place);
            assert_ne!(corrupted, code.st_source);
            match verify(
                &corrupted,
                &k,
                &PlantInterface::default(),
                &options,
                &VerifyScenario::default(),
            ) {
                Err(CodegenError::NotEquivalent(report)) => {
                    let mismatch = report.first_mismatch.as_ref().expect("located");
                    // The state update is the first to use the coefficient:
                    // a state differs on the second call at the latest
                    // after an update.
                    assert!(
                        mismatch.variable.starts_with("x[") || mismatch.variable.starts_with('u')
                    );
                    assert!(mismatch.sample < 50, "{mismatch:?}");
                    assert!(!report.passed());
                }
                other => panic!("{marker}: corrupted file passed: {other:?}"),
            }
        }
    }

    #[test]
    fn files_that_do_not_compile_or_lack_the_block_are_errors() {
        let k = fixtures::dense_stable(2, 62);
        let options = CodegenOptions::default();
        let code = generate(&k, &PlantInterface::default(), &options, &meta()).expect("generates");
        let broken = code.st_source.replacen("END_IF;", "END_IF", 1).replacen(
            "e := r - y;",
            "e := r - ;",
            1,
        );
        assert!(matches!(
            verify(
                &broken,
                &k,
                &PlantInterface::default(),
                &options,
                &VerifyScenario::default()
            ),
            Err(CodegenError::Interpreter { .. })
        ));
        let renamed = CodegenOptions {
            fb_name: "FB_Other".to_string(),
            ..options
        };
        assert!(matches!(
            verify(
                &code.st_source,
                &k,
                &PlantInterface::default(),
                &renamed,
                &VerifyScenario::default()
            ),
            Err(CodegenError::Interpreter { .. })
        ));
    }

    #[test]
    fn software_in_the_loop_reproduces_the_rust_closed_loop() {
        let k = fixtures::spool_valve_pi();
        let reference = band_limited_random_reference(2.0, 0.5, 20.0, k.ts, 7).expect("reference");
        for options in [
            CodegenOptions::default(),
            CodegenOptions {
                element_type: ElementType::Lreal,
                loops: super::super::options::LoopStyle::Unrolled,
                interface: Interface::PlcCoder,
                ..CodegenOptions::default()
            },
        ] {
            let ir = ControllerIr::build(&k, &PlantInterface::default(), &options).expect("valid");
            let code =
                generate(&k, &PlantInterface::default(), &options, &meta()).expect("generates");
            let program = crate::st::Program::compile(&code.st_source).expect("compiles");
            let plant = || {
                SpoolValve::new(SpoolValveParams::default(), SimulationOptions::default())
                    .expect("plant")
            };
            let mut interpreted =
                InterpretedLoopController::new(&program, &code.st_source, &options)
                    .expect("instance");
            let sil = run_closed_loop(&mut plant(), &mut interpreted, &reference, k.u_min, k.u_max)
                .unwrap_or_else(|e| panic!("{e}: {:?}", interpreted.error()));
            let rust = match options.element_type {
                ElementType::Real => run_closed_loop(
                    &mut plant(),
                    &mut ReferenceLoopController::<f32>::new(&ir).expect("REAL"),
                    &reference,
                    k.u_min,
                    k.u_max,
                ),
                ElementType::Lreal => run_closed_loop(
                    &mut plant(),
                    &mut ReferenceLoopController::<f64>::new(&ir).expect("LREAL"),
                    &reference,
                    k.u_min,
                    k.u_max,
                ),
            }
            .expect("runs");
            assert_eq!(sil.u.len(), reference.len());
            // The plant is deterministic, so equal controller outputs give
            // equal trajectories: the SIL loop is the Rust loop, bit for bit.
            for (i, (a, b)) in sil.u.iter().zip(&rust.u).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "u at sample {i}");
            }
            for (i, (a, b)) in sil.y.iter().zip(&rust.y).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "y at sample {i}");
            }
        }
    }
}
