//! Closed-loop runs of the generated block: the interpreted function block,
//! its Rust reference and the ideal f64 controller, each as a
//! [`crate::plant::Controller`], and [`run_on_valve`], which closes the loop
//! around the raw valve with the block's own dead-band compensation (the
//! software-in-the-loop run of `muplc verify` and the robustness campaign).

use super::VerifyError;
use super::equivalence::{BlockUnderTest, InterpretedBlock, Observed};
use crate::antiwindup::DiscreteController;
use crate::codegen::ir::ControllerIr;
use crate::codegen::reference::{BlockInputs, Element, IdealController, ReferenceController};
use crate::codegen::{CodegenError, CodegenOptions, PlantInterface, ResetMode};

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
    ) -> Result<Self, VerifyError> {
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

/// The reference block as a [`crate::plant::Controller`], for closed-loop
/// runs: every call enabled, no reset, returning `u_valve`; `reset` is the
/// power-up state.
#[derive(Debug, Clone)]
pub struct ReferenceLoopController<T: Element> {
    block: ReferenceController<T>,
}

impl<T: Element> ReferenceLoopController<T> {
    pub fn new(ir: &ControllerIr) -> Result<Self, VerifyError> {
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
    /// The block at power-up, which a reset returns to.
    fresh: IdealController,
    block: IdealController,
}

impl IdealLoopController {
    pub fn new(
        controller: &DiscreteController,
        reset: ResetMode,
        plant: &PlantInterface,
    ) -> Result<Self, VerifyError> {
        let fresh = IdealController::new(controller, reset, plant).map_err(CodegenError::from)?;
        Ok(IdealLoopController {
            block: fresh.clone(),
            fresh,
        })
    }
}

impl crate::plant::Controller for IdealLoopController {
    fn reset(&mut self) {
        self.block = self.fresh.clone();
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
mod tests {
    use super::*;
    use crate::codegen::tests::meta;
    use crate::codegen::{ElementType, Interface, fixtures, generate};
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
            &mut IdealLoopController::new(&k, options.reset, &PlantInterface::default())
                .expect("valid"),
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
            // As the evaluation and the pipeline's SIL run: closed-loop
            // options.
            let mut valve = SpoolValve::new(
                SpoolValveParams::default(),
                SimulationOptions::default().closed_loop(),
            )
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

    #[test]
    fn software_in_the_loop_reproduces_the_rust_closed_loop() {
        let k = fixtures::spool_valve_pi();
        let reference = band_limited_random_reference(2.0, 0.5, 20.0, k.ts, 7).expect("reference");
        for options in [
            CodegenOptions::default(),
            CodegenOptions {
                element_type: ElementType::Lreal,
                loops: crate::codegen::LoopStyle::Unrolled,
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
