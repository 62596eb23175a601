//! The Rust reference of the generated function block.
//!
//! [`ReferenceController`] executes the statement list of the
//! [`ControllerIr`] — the same products, summed in the same order, with the
//! same stored coefficients — in f32 for REAL and f64 for LREAL, with the
//! block's calling convention, reset and enable behaviour (see the module
//! documentation of [`codegen`](super)). Rust's f32 arithmetic rounds every
//! operation to binary32 (round to nearest, ties to even; no fused
//! multiply–add, no extended precision), which is what an IEC REAL
//! operation does, so a correct ST implementation agrees with it bit for
//! bit. The dead-band compensation (comp⁻¹ of u_sat first, comp of
//! u_limited last) is [`CompensationConstants`]' own arithmetic on the IR's
//! stored constants, the one implementation the code follows.
//!
//! The reference prefilter, when on, is the statement list's increment
//! r_f + g·(r − r_f) with its settle test (\[`super::prefilter`\]).
//!
//! [`IdealController`] is the independent truth: the controller's equations
//! in f64 with nalgebra's matrix products, in the controller's own state
//! order, the compensation's f64 map ([`DeadbandCompensation::apply`]) and
//! the prefilter's f64 recursion a·r_f + (1 − a)·r ([`IdealPrefilter`]),
//! never looking at the IR.
//!
//! # References
//! - \[IEC13\] IEC 61131-3:2013, Table 32 (LIMIT), §7.3.2 (evaluation order).
//! - \[IEEE754\] IEEE 754-2019, §4.3 (rounding of each operation).

use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};

use nalgebra::DVector;

use super::CodegenError;
use super::PlantInterface;
use super::ir::{Coefficient, ControllerIr, Operand, Sum};
use super::options::{ElementType, ResetMode};
use super::prefilter::{DiscretePrefilter, IdealPrefilter};
use crate::actuator::{CompensationArithmetic, CompensationConstants, DeadbandCompensation};
use crate::antiwindup::{ControllerRunner, DiscreteController, DiscreteControllerError};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// f32 (REAL) or f64 (LREAL).
pub trait Element:
    sealed::Sealed
    + Copy
    + PartialEq
    + PartialOrd
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + CompensationArithmetic
    + 'static
{
    /// The IEC type this Rust type implements.
    const TYPE: ElementType;
    const ZERO: Self;
    /// Conversion of a stored coefficient (exact for values of the type).
    fn from_f64(value: f64) -> Self;
    /// Exact widening.
    fn to_f64(self) -> f64;
}

impl Element for f32 {
    const TYPE: ElementType = ElementType::Real;
    const ZERO: Self = 0.0;
    fn from_f64(value: f64) -> Self {
        value as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Element for f64 {
    const TYPE: ElementType = ElementType::Lreal;
    const ZERO: Self = 0.0;
    fn from_f64(value: f64) -> Self {
        value
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// LIMIT(MN, IN, MX) = MIN(MAX(IN, MN), MX) (\[IEC13\] Table 32).
fn limit<T: Element>(low: T, value: T, high: T) -> T {
    let raised = if value < low { low } else { value };
    if raised > high { high } else { raised }
}

/// The inputs of one call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockInputs<T> {
    /// Reference r\[k\].
    pub r: T,
    /// Measurement y\[k\].
    pub y: T,
    /// The control applied since the previous call, u_sat[k−1] (the valve
    /// command when the block compensates a dead band).
    pub u_sat: T,
    pub reset: bool,
    pub enable: bool,
}

impl BlockInputs<f64> {
    /// The inputs rounded to the element type T (exact when they already
    /// are values of T).
    pub fn to_element<T: Element>(&self) -> BlockInputs<T> {
        BlockInputs {
            r: T::from_f64(self.r),
            y: T::from_f64(self.y),
            u_sat: T::from_f64(self.u_sat),
            reset: self.reset,
            enable: self.enable,
        }
    }
}

/// The outputs after one call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockOutputs<T> {
    pub u: T,
    pub u_limited: T,
    /// The actuator command comp(u_limited) (u_limited without
    /// compensation).
    pub u_valve: T,
}

/// A product with its coefficient converted to T.
#[derive(Debug, Clone, Copy)]
struct Term<T> {
    coefficient: T,
    operand: Operand,
}

/// The generated block's statement list executed in T (see the module
/// documentation).
#[derive(Debug, Clone)]
pub struct ReferenceController<T: Element> {
    update: Vec<Vec<Term<T>>>,
    output: Vec<Term<T>>,
    d: T,
    bumpless: Option<Vec<T>>,
    u_min: T,
    u_max: T,
    compensation: Option<CompensationConstants<T>>,
    u_offset: Option<T>,
    /// The prefilter's stored gain g, `None` when it is off.
    prefilter_gain: Option<T>,
    x: Vec<T>,
    x_next: Vec<T>,
    e_prev: T,
    pending: bool,
    /// The filtered reference r_f (0 at power-up; unused without a
    /// prefilter).
    r_f: T,
    u: T,
    u_limited: T,
    u_valve: T,
}

impl<T: Element> ReferenceController<T> {
    /// The block in its power-up state (x = 0, no update pending, outputs 0).
    pub fn new(ir: &ControllerIr) -> Result<Self, CodegenError> {
        if ir.element_type != T::TYPE {
            return Err(CodegenError::ElementTypeMismatch {
                code: ir.element_type,
                reference: T::TYPE,
            });
        }
        let convert = |sum: &Sum| -> Vec<Term<T>> {
            sum.terms
                .iter()
                .map(|t| Term {
                    coefficient: T::from_f64(ir.value(t.coefficient)),
                    operand: t.operand,
                })
                .collect()
        };
        let n = ir.order();
        let mut block = ReferenceController {
            update: ir.state_update.iter().map(convert).collect(),
            output: convert(&ir.output),
            d: T::from_f64(ir.value(Coefficient::D)),
            bumpless: match ir.reset {
                ResetMode::Zero => None,
                ResetMode::Bumpless => Some(
                    ir.bumpless_gains()
                        .iter()
                        .map(|&g| T::from_f64(g))
                        .collect(),
                ),
            },
            u_min: T::from_f64(ir.u_min()),
            u_max: T::from_f64(ir.u_max()),
            compensation: ir.compensation().map(|c| CompensationConstants {
                deadband: T::from_f64(c.deadband),
                gain: T::from_f64(c.gain),
                ramp: T::from_f64(c.ramp),
                ramp_slope: T::from_f64(c.ramp_slope),
                inverse_gain: T::from_f64(c.inverse_gain),
                inverse_ramp_slope: T::from_f64(c.inverse_ramp_slope),
                ramp_end_command: T::from_f64(c.ramp_end_command),
            }),
            u_offset: ir.u_offset().map(T::from_f64),
            prefilter_gain: ir.prefilter().map(|p| T::from_f64(p.gain)),
            x: vec![T::ZERO; n],
            x_next: vec![T::ZERO; n],
            e_prev: T::ZERO,
            pending: false,
            r_f: T::ZERO,
            u: T::ZERO,
            u_limited: T::ZERO,
            u_valve: T::ZERO,
        };
        block.initialize();
        Ok(block)
    }

    /// Σ terms, left to right, each product and partial sum rounded to T.
    fn sum(&self, terms: &[Term<T>], e: T, u_sat: T) -> T {
        let value = |t: &Term<T>| {
            let operand = match t.operand {
                Operand::State(j) => self.x.get(j).copied().unwrap_or(T::ZERO),
                Operand::ErrorPrevious => self.e_prev,
                Operand::Error => e,
                Operand::USat => u_sat,
            };
            t.coefficient * operand
        };
        let mut iter = terms.iter();
        let first = iter.next().map(value).unwrap_or(T::ZERO);
        iter.fold(first, |acc, t| acc + value(t))
    }

    /// The reset state: zero, or x = C⁺ (u_sat − D e).
    fn reset_states(&mut self, e: T, u_sat: T) {
        match &self.bumpless {
            None => self.x.fill(T::ZERO),
            Some(gains) => {
                let v = u_sat - self.d * e;
                for (x, &g) in self.x.iter_mut().zip(gains) {
                    *x = g * v;
                }
            }
        }
    }

    /// One call of the block (the standard interface, or `ssMethodType = 1`).
    pub fn step(&mut self, inputs: &BlockInputs<T>) -> BlockOutputs<T> {
        // The prefilter starts at r where the controller starts (no
        // update pending, a reset) and while disabled.
        let reference = match self.prefilter_gain {
            Some(_) => {
                if inputs.reset || !self.pending || !inputs.enable {
                    self.r_f = inputs.r;
                }
                self.r_f
            }
            None => inputs.r,
        };
        let e = reference - inputs.y;
        // The applied valve command in the controller's domain, as a
        // deviation from the operating point.
        let u_sat = match &self.compensation {
            Some(c) => c.invert(inputs.u_sat),
            None => inputs.u_sat,
        };
        let u_sat = match self.u_offset {
            Some(u0) => u_sat - u0,
            None => u_sat,
        };
        if inputs.enable {
            if inputs.reset {
                self.reset_states(e, u_sat);
            } else if self.pending {
                for i in 0..self.update.len() {
                    self.x_next[i] = self.sum(&self.update[i], e, u_sat);
                }
                self.x.copy_from_slice(&self.x_next);
            }
            self.u = self.sum(&self.output, e, u_sat);
            self.e_prev = e;
            self.pending = true;
        } else {
            self.reset_states(e, u_sat);
            self.pending = false;
            self.u = T::ZERO;
        }
        self.limit_and_compensate();
        if let Some(g) = self.prefilter_gain {
            // r_f[k+1]; where the step rounds to nothing the filter has
            // settled and takes r exactly.
            let next = self.r_f + g * (inputs.r - self.r_f);
            self.r_f = if next == self.r_f { inputs.r } else { next };
        }
        self.outputs()
    }

    /// u_limited = LIMIT(u_min, u, u_max), u_valve = comp(u_limited + u₀).
    fn limit_and_compensate(&mut self) {
        self.u_limited = limit(self.u_min, self.u, self.u_max);
        let absolute = match self.u_offset {
            Some(u0) => self.u_limited + u0,
            None => self.u_limited,
        };
        self.u_valve = match &self.compensation {
            Some(c) => c.apply(absolute),
            None => absolute,
        };
    }

    /// `ssMethodType = 0` (PLC Coder's initialize): the power-up state.
    pub fn initialize(&mut self) {
        self.x.fill(T::ZERO);
        self.e_prev = T::ZERO;
        self.pending = false;
        self.r_f = T::ZERO;
        self.u = T::ZERO;
        self.limit_and_compensate();
    }

    /// A call of the PLC Coder interface: 0 initializes, 1 steps, any other
    /// value leaves the block untouched.
    pub fn call_plc_coder(&mut self, method: i8, inputs: &BlockInputs<T>) -> BlockOutputs<T> {
        match method {
            0 => self.initialize(),
            1 => {
                self.step(inputs);
            }
            _ => {}
        }
        self.outputs()
    }

    /// The current outputs.
    pub fn outputs(&self) -> BlockOutputs<T> {
        BlockOutputs {
            u: self.u,
            u_limited: self.u_limited,
            u_valve: self.u_valve,
        }
    }

    /// The states x in the code's order.
    pub fn states(&self) -> &[T] {
        &self.x
    }

    /// e_prev, the error of the previous call.
    pub fn previous_error(&self) -> T {
        self.e_prev
    }

    /// Whether the next call completes a state update.
    pub fn pending(&self) -> bool {
        self.pending
    }

    /// The prefilter's state r_f (the filtered reference of the next
    /// call, before its start rule), `None` without a prefilter.
    pub fn filtered_reference(&self) -> Option<T> {
        self.prefilter_gain.map(|_| self.r_f)
    }
}

/// The controller's equations in f64, in the controller's own state order,
/// with the same calling convention, reset and enable behaviour as the
/// block: the equations are those the closed-loop tests run
/// ([`ControllerRunner`] in f64, not the IR's order), the block's reset,
/// enable, compensation and prefilter around them.
#[derive(Debug, Clone)]
pub struct IdealController {
    controller: DiscreteController,
    runner: ControllerRunner<f64>,
    reset: ResetMode,
    compensation: DeadbandCompensation,
    /// u₀ (0 without an operating point).
    u_offset: f64,
    prefilter: Option<IdealPrefilter>,
}

impl IdealController {
    /// The error is the controller's own check ([`DiscreteController::validate`]).
    pub fn new(
        controller: &DiscreteController,
        reset: ResetMode,
        plant: &PlantInterface,
    ) -> Result<Self, DiscreteControllerError> {
        Ok(IdealController {
            controller: controller.clone(),
            runner: ControllerRunner::new(controller)?,
            reset,
            compensation: plant.compensation,
            u_offset: plant.operating_point.u,
            prefilter: None,
        })
    }

    /// The same block with the reference prefilter `filter` (none when
    /// `None`).
    pub fn with_prefilter(mut self, filter: Option<DiscretePrefilter>) -> Self {
        self.prefilter = filter.map(IdealPrefilter::new);
        self
    }

    fn reset_states(&mut self, e: f64, u_sat: f64) {
        let k = &self.controller;
        let x = match self.reset {
            ResetMode::Zero => DVector::zeros(k.order()),
            // Minimum-norm solution of C x = u_sat − D e.
            ResetMode::Bumpless => {
                let ct = k.c.transpose();
                let c_norm_squared = ct.norm_squared();
                ct * ((u_sat - k.d * e) / c_norm_squared)
            }
        };
        self.runner.restart_from(x.as_slice());
    }

    /// One call.
    pub fn step(&mut self, inputs: &BlockInputs<f64>) -> BlockOutputs<f64> {
        let start = inputs.reset || !self.runner.pending() || !inputs.enable;
        let reference = match &mut self.prefilter {
            Some(filter) => filter.step(inputs.r, start),
            None => inputs.r,
        };
        let e = reference - inputs.y;
        let u_sat = self.compensation.invert(inputs.u_sat) - self.u_offset;
        let u = if inputs.enable {
            if inputs.reset {
                self.reset_states(e, u_sat);
            }
            self.runner.step_error(e, u_sat)
        } else {
            self.reset_states(e, u_sat);
            0.0
        };
        let u_limited = u.clamp(self.controller.u_min, self.controller.u_max);
        BlockOutputs {
            u,
            u_limited,
            u_valve: self.compensation.apply(u_limited + self.u_offset),
        }
    }

    /// The states in the controller's order.
    pub fn states(&self) -> &[f64] {
        self.runner.states()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::PlantInterface;
    use crate::codegen::fixtures;
    use crate::codegen::options::CodegenOptions;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn inputs(rng: &mut ChaCha8Rng, k: usize) -> BlockInputs<f64> {
        BlockInputs {
            r: rng.random_range(-1.0..1.0),
            y: rng.random_range(-1.0..1.0),
            u_sat: rng.random_range(-1.0..1.0),
            reset: k % 97 == 50,
            enable: k % 211 < 200,
        }
    }

    /// The reference in f64 agrees with the ideal controller to rounding:
    /// both implement x⁺ = A x + B_e e + B_s u_sat, u = C x + D e, one
    /// through the IR (permuted, in its summation order), one through
    /// nalgebra. Each step errs by a few eps · (n + 2) · the size of the
    /// terms, and the recursion accumulates such errors with the gain
    /// Σ‖Aᵏ‖ ≤ 1 / (1 − ρ) = 200 for these normal matrices with spectral
    /// radius ρ < 0.995.
    ///
    /// Through a compensation, u_sat enters through comp⁻¹, whose slope is
    /// at most 1/(1 − d) < 1.3 outside the ramp and w/(d + (1 − d)w) < 1
    /// inside: the same bound holds with a few more roundings; u_valve is
    /// comp(u_limited) with slope ≤ (d + (1 − d)w)/w < 10.
    fn largest_magnitude(x: &[f64]) -> f64 {
        x.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    fn check_against_ideal(k: &DiscreteController, reset: ResetMode, plant: &PlantInterface) {
        let options = CodegenOptions {
            element_type: ElementType::Lreal,
            reset,
            ..CodegenOptions::default()
        };
        let ir = ControllerIr::build(k, plant, &options).expect("valid");
        let mut reference = ReferenceController::<f64>::new(&ir).expect("LREAL");
        let mut ideal = IdealController::new(k, reset, plant).expect("valid");
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let n = k.order() as f64;
        for step in 0..3000 {
            let input = inputs(&mut rng, step);
            let a = reference.step(&input);
            let b = ideal.step(&input);
            let scale = 1.0 + largest_magnitude(ideal.states()) * k.c.amax() * n;
            let tolerance = 4.0 * 200.0 * f64::EPSILON * (n + 2.0) * scale;
            assert!(
                (a.u - b.u).abs() <= tolerance,
                "step {step}: {} vs {}",
                a.u,
                b.u
            );
            assert!(
                (a.u_valve - b.u_valve).abs() <= 10.0 * tolerance,
                "step {step}: u_valve {} vs {}",
                a.u_valve,
                b.u_valve
            );
            for (i, &p) in ir.permutation.iter().enumerate() {
                let xs = ideal.states()[p];
                let tol = 4.0
                    * 200.0
                    * f64::EPSILON
                    * (n + 2.0)
                    * (1.0 + largest_magnitude(ideal.states()));
                assert!(
                    (reference.states()[i] - xs).abs() <= tol,
                    "step {step} x[{i}]"
                );
            }
        }
    }

    #[test]
    fn lreal_reference_matches_the_ideal_controller() {
        for k in [
            fixtures::dense_stable(8, 3),
            fixtures::modal(&[1, 2, 2, 1, 2], 4),
            fixtures::dense_stable(1, 5),
            fixtures::paper_order_dense(6),
        ] {
            for plant in [
                PlantInterface::default(),
                fixtures::valve_compensation(),
                fixtures::operating_point(),
            ] {
                check_against_ideal(&k, ResetMode::Zero, &plant);
                check_against_ideal(&k, ResetMode::Bumpless, &plant);
            }
        }
    }

    #[test]
    fn calling_convention_first_call_after_reset_skips_the_update() {
        // Order 1: x⁺ = a x + b_e e + b_s u_sat, u = c x + d e, by hand.
        let k = fixtures::dense_stable(1, 9);
        let (a, be, bs, c, d) = (k.a[(0, 0)], k.b_error[0], k.b_saturated[0], k.c[0], k.d);
        let options = CodegenOptions {
            element_type: ElementType::Lreal,
            ..CodegenOptions::default()
        };
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &options).expect("valid");
        let mut block = ReferenceController::<f64>::new(&ir).expect("LREAL");
        let call = |block: &mut ReferenceController<f64>, r, y, u_sat, reset| {
            block
                .step(&BlockInputs {
                    r,
                    y,
                    u_sat,
                    reset,
                    enable: true,
                })
                .u
        };
        // First call: x = 0, no update, u = d e.
        assert_eq!(call(&mut block, 1.0, 0.25, 0.9, false), d * 0.75);
        // Second call: x = b_e·0.75 + b_s·0.3 (u_sat of the first period).
        let x1 = a * 0.0 + be * 0.75 + bs * 0.3;
        assert_eq!(call(&mut block, 0.5, 0.0, 0.3, false), c * x1 + d * 0.5);
        let x2 = a * x1 + be * 0.5 + bs * -0.2;
        assert_eq!(call(&mut block, 0.0, 0.0, -0.2, false), c * x2 + d * 0.0);
        // Reset: state zero, no update, u = d e.
        assert_eq!(call(&mut block, 0.1, 0.0, 0.5, true), d * 0.1);
        assert_eq!(block.states(), &[0.0]);
        // The next call updates from the reset state.
        let x3 = be * 0.1 + bs * 0.4;
        assert_eq!(call(&mut block, 0.0, 0.0, 0.4, false), c * x3);
    }

    #[test]
    fn disabled_block_outputs_zero_and_restarts_like_after_a_reset() {
        let k = fixtures::dense_stable(4, 10);
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
            .expect("valid");
        let mut block = ReferenceController::<f32>::new(&ir).expect("REAL");
        let mut fresh = block.clone();
        let on = |r: f32| BlockInputs {
            r,
            y: 0.0,
            u_sat: 0.5,
            reset: false,
            enable: true,
        };
        for _ in 0..10 {
            block.step(&on(0.7));
        }
        let off = BlockInputs {
            enable: false,
            ..on(0.7)
        };
        let out = block.step(&off);
        assert_eq!(out.u, 0.0);
        assert_eq!(out.u_limited, 0.0);
        assert!(block.states().iter().all(|&x| x == 0.0));
        assert!(!block.pending());
        // Re-enabled, the block behaves exactly as a fresh one.
        for step in 0..5 {
            assert_eq!(block.step(&on(0.3)), fresh.step(&on(0.3)), "step {step}");
        }
    }

    #[test]
    fn bumpless_reset_reproduces_the_applied_control() {
        let k = fixtures::dense_stable(8, 12);
        let options = CodegenOptions {
            reset: ResetMode::Bumpless,
            ..CodegenOptions::default()
        };
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &options).expect("valid");
        let mut block = ReferenceController::<f32>::new(&ir).expect("REAL");
        let out = block.step(&BlockInputs {
            r: 0.4,
            y: 0.1,
            u_sat: 0.6,
            reset: true,
            enable: true,
        });
        // u = C C⁺ (u_sat − D e) + D e = u_sat up to REAL rounding: each
        // of the n + 4 operations and stored gains errs by eps/2 relative to
        // terms whose magnitudes add up to at most |u_sat| + 2 |D e|.
        let bound = f32::EPSILON * (8.0 + 4.0) * (0.6 + 2.0 * (k.d * 0.3).abs()) as f32;
        assert!((out.u - 0.6).abs() <= bound, "{}", out.u);
    }

    #[test]
    fn plc_coder_methods() {
        let k = fixtures::modal(&[2, 1], 13);
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
            .expect("valid");
        let mut plc = ReferenceController::<f32>::new(&ir).expect("REAL");
        let mut standard = plc.clone();
        let input = BlockInputs {
            r: 0.5,
            y: 0.0,
            u_sat: 0.2,
            reset: false,
            enable: true,
        };
        for _ in 0..3 {
            assert_eq!(plc.call_plc_coder(1, &input), standard.step(&input));
        }
        let held = plc.outputs();
        assert_eq!(plc.call_plc_coder(7, &input), held);
        plc.call_plc_coder(0, &input);
        assert!(plc.states().iter().all(|&x| x == 0.0));
        assert_eq!(plc.outputs().u, 0.0);
        assert!(!plc.pending());
    }

    #[test]
    fn element_type_must_match() {
        let k = fixtures::dense_stable(2, 1);
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
            .expect("valid");
        assert!(ReferenceController::<f64>::new(&ir).is_err());
    }
}
