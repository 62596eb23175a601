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

use super::VerifyError;
use crate::antiwindup::DiscreteController;
use crate::codegen::ir::ControllerIr;
use crate::codegen::reference::{
    BlockInputs, BlockOutputs, Element, IdealController, ReferenceController,
};
use crate::codegen::{CodegenError, CodegenOptions, ElementType, Interface, PlantInterface};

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
    fn call(&mut self, method: Option<i8>, inputs: &BlockInputs<f64>) -> Result<(), VerifyError>;
    /// A value after the call, widened exactly to f64.
    fn read(&self, what: Observed) -> Result<f64, VerifyError>;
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
) -> Result<VerifyReport, VerifyError> {
    if scenario.samples < MIN_SAMPLES {
        return Err(VerifyError::ScenarioTooShort {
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
) -> Result<VerifyReport, VerifyError> {
    if calls.len() < MIN_SAMPLES {
        return Err(VerifyError::ScenarioTooShort {
            samples: calls.len(),
            minimum: MIN_SAMPLES,
        });
    }
    let mut reference = ReferenceController::<T>::new(ir)?;
    let plant = *ir.plant_interface();
    let prefilter = ir.prefilter().map(|p| p.design);
    let fresh_ideal = IdealController::new(controller, ir.reset, &plant)
        .map_err(CodegenError::from)?
        .with_prefilter(prefilter);
    let mut ideal = fresh_ideal.clone();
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
                ideal = fresh_ideal.clone();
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
pub(super) struct InterpretedBlock<'p> {
    pub(super) instance: crate::st::Instance<'p>,
    limits: crate::st::Limits,
    element_type: ElementType,
    loops: bool,
    plc_coder: bool,
    pub(super) source: &'p str,
    /// The source's file name in diagnostics.
    pub(super) source_name: String,
}

impl<'p> InterpretedBlock<'p> {
    /// A fresh (power-up) instance of `options.fb_name` in `program`,
    /// compiled from `source`.
    pub(super) fn new(
        program: &'p crate::st::Program,
        source: &'p str,
        options: &CodegenOptions,
    ) -> Result<Self, VerifyError> {
        let instance =
            program
                .instantiate(&options.fb_name)
                .map_err(|e| VerifyError::Interpreter {
                    message: e.render(source, &default_source_name(options)),
                })?;
        Ok(InterpretedBlock {
            instance,
            limits: crate::st::Limits::default(),
            element_type: options.element_type,
            loops: options.loops == crate::codegen::LoopStyle::Loops,
            plc_coder: options.interface == Interface::PlcCoder,
            source,
            source_name: default_source_name(options),
        })
    }

    fn runtime_error(&self, error: &crate::st::RuntimeError) -> VerifyError {
        VerifyError::Interpreter {
            message: error.render(self.source, &self.source_name),
        }
    }

    fn number(&self, value: crate::st::Value, what: &str) -> Result<f64, VerifyError> {
        match value {
            crate::st::Value::Real(v) => Ok(f64::from(v)),
            crate::st::Value::Lreal(v) => Ok(v),
            other => Err(VerifyError::Interpreter {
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
    fn call(&mut self, method: Option<i8>, inputs: &BlockInputs<f64>) -> Result<(), VerifyError> {
        use crate::st::Value;
        let (r, y, u_sat) = (
            self.real(inputs.r),
            self.real(inputs.y),
            self.real(inputs.u_sat),
        );
        let mut set = |name: &str, value: Value| -> Result<(), VerifyError> {
            self.instance
                .set_input(name, value)
                .map_err(|e| VerifyError::Interpreter {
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

    fn read(&self, what: Observed) -> Result<f64, VerifyError> {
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
/// [`LREAL_TOLERANCE`] for LREAL) and [`VerifyError::NotEquivalent`] with
/// the report, first mismatch included, if it is not.
pub fn verify(
    st_source: &str,
    controller: &DiscreteController,
    plant: &PlantInterface,
    options: &CodegenOptions,
    scenario: &VerifyScenario,
) -> Result<VerifyReport, VerifyError> {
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
) -> Result<VerifyReport, VerifyError> {
    let ir = ControllerIr::build(controller, plant, options)?;
    let program =
        crate::st::Program::compile(st_source).map_err(|diagnostics| VerifyError::Interpreter {
            message: crate::st::diagnostics::render_list(
                &diagnostics,
                st_source,
                source_name,
                crate::st::diagnostics::MAX_LISTED,
            ),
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
        Err(VerifyError::NotEquivalent(Box::new(report)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::fixtures;
    use crate::codegen::{LoopStyle, ResetMode};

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
        ) -> Result<(), VerifyError> {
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

        fn read(&self, what: Observed) -> Result<f64, VerifyError> {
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
    ) -> Result<VerifyReport, VerifyError> {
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
            Err(VerifyError::ScenarioTooShort { .. })
        ));
    }
}

#[cfg(test)]
mod interpreter_tests {
    use super::*;
    use crate::codegen::tests::{
        controller_cases, low_order_cases, meta, option_matrix, option_tag,
    };
    use crate::codegen::{PlantInterface, fixtures, generate};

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
            Err(VerifyError::NotEquivalent(report)) => {
                let mismatch = report.first_mismatch.as_ref().expect("located");
                assert_eq!(mismatch.variable, "r_f", "{mismatch:?}");
            }
            other => panic!("corrupted PF_GAIN passed: {other:?}"),
        }
        let unfiltered = generate(k, plant, &CodegenOptions::default(), &meta()).expect("plain");
        assert!(matches!(
            verify(&unfiltered.st_source, k, plant, &options, &scenario),
            Err(VerifyError::Interpreter { .. } | VerifyError::NotEquivalent(_))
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
            Err(VerifyError::Interpreter { .. } | VerifyError::NotEquivalent(_))
        ));
        let code = generate(&k, &plant, &options, &meta()).expect("compensated");
        for marker in ["COMP_D : REAL := ", "COMP_INV_SLOPE : REAL := "] {
            let corrupted = corrupt_after(&code.st_source, marker, 4);
            match verify(&corrupted, &k, &plant, &options, &scenario) {
                Err(VerifyError::NotEquivalent(report)) => {
                    assert!(report.first_mismatch.is_some(), "{marker}");
                }
                other => panic!("{marker}: corrupted file passed: {other:?}"),
            }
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
                    loops: crate::codegen::LoopStyle::Unrolled,
                    coefficients: crate::codegen::CoefficientStorage::Literals,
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
                Err(VerifyError::NotEquivalent(report)) => {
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
            Err(VerifyError::Interpreter { .. })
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
            Err(VerifyError::Interpreter { .. })
        ));
    }
}
