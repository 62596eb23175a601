//! The verification stage: the generated ST run by the embedded
//! interpreter, step by step against the Rust reference of the controller
//! it implements ([`verify::verify_named`]), and in closed loop with the
//! plant of the closed-loop tests, the interpreted block and the reference
//! each closing the loop ([`software_in_the_loop`]). It comes after code
//! generation and judges what was written; `muplc verify` runs the same
//! checks on a file that exists ([`verify_source`]).

use serde::{Deserialize, Serialize};

use super::{Code, Progress, output_unit};
use crate::antiwindup::{self, DiscreteController, TestPlant};
use crate::codegen::{self, PlantInterface};
use crate::config::Config;
use crate::error::Error;
use crate::plant::{self, ClosedLoopLog, SpoolValve};
use crate::verify::{self, VerifyReport, VerifyScenario};

/// What the verification of one block found.
#[derive(Debug, Clone, PartialEq)]
pub struct CodeVerification {
    /// Interpreter against the reference, step by step.
    pub equivalence: VerifyReport,
    /// Interpreter and reference in closed loop with the plant.
    pub sil: SilReport,
}

impl CodeVerification {
    /// Both checks passed: what the PLC files are gated on.
    pub fn passed(&self) -> bool {
        self.equivalence.passed() && self.sil.bit_identical
    }
}

/// The stage after [`super::generate_code`]: verifies `code`, the rendering
/// of `controller`. A block whose closed loop diverges from its reference's
/// is an error (the files must not be written).
pub fn verify_code(
    config: &Config,
    controller: &DiscreteController,
    code: &Code,
    progress: &mut dyn Progress,
) -> Result<CodeVerification, Error> {
    let generated = &code.generated;
    let verification = both_checks(
        config,
        controller,
        &code.plant_interface,
        (&generated.st_source, &generated.st_file_name),
        &code.test_plant,
        progress,
    )?;
    let sil = &verification.sil;
    if !sil.bit_identical {
        let unit = output_unit(config, &code.test_plant);
        return Err(Error::Verification(format!(
            "the interpreted block and the Rust reference diverge in closed loop: \
             max |Δy| = {:e}{}, max |Δu| = {:e}",
            sil.max_output_deviation,
            crate::dataset::unit_suffix(&unit),
            sil.max_control_deviation
        )));
    }
    Ok(verification)
}

/// The checks of [`verify_code`] on an existing ST file, `file` the
/// controller it claims to implement; a closed loop that diverges is
/// reported, not an error.
pub fn verify_source(
    st_source: &str,
    source_name: &str,
    file: &super::ControllerFile,
) -> Result<CodeVerification, Error> {
    both_checks(
        &file.config,
        &file.controller,
        &file.plant_interface,
        (st_source, source_name),
        &file.test_plant,
        &mut super::Silent,
    )
}

/// The equivalence check and the software-in-the-loop run of the ST
/// `(source, name)` that renders `controller`.
fn both_checks(
    config: &Config,
    controller: &DiscreteController,
    plant: &PlantInterface,
    (st_source, source_name): (&str, &str),
    test_plant: &TestPlant,
    progress: &mut dyn Progress,
) -> Result<CodeVerification, Error> {
    progress.stage("verification: interpreter against the reference");
    let equivalence = equivalence(config, controller, plant, st_source, source_name)?;
    progress.stage("verification: software in the loop");
    let sil = software_in_the_loop(
        config,
        controller,
        plant,
        st_source,
        source_name,
        test_plant,
    )?;
    Ok(CodeVerification { equivalence, sil })
}

/// The interpreter against the reference on the `[verification]`
/// scenario.
fn equivalence(
    config: &Config,
    controller: &DiscreteController,
    plant: &PlantInterface,
    st_source: &str,
    source_name: &str,
) -> Result<VerifyReport, Error> {
    let scenario = VerifyScenario {
        samples: config.verification.samples,
        seed: config.verification.seed,
    };
    Ok(verify::verify_named(
        st_source,
        source_name,
        controller,
        plant,
        &config.codegen,
        &scenario,
    )?)
}

/// The software-in-the-loop comparison: the interpreted block and the Rust
/// reference of the same code, each closing the loop around the same
/// plant (the embedded valve or the identified model, as the closed-loop
/// tests) on the same step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SilReport {
    /// The plant of both loops.
    #[serde(default)]
    pub plant: String,
    /// The step (mm on the valve; the output's units on the model).
    pub step_mm: f64,
    pub samples: usize,
    /// u and y of both loops have the same bits at every sample.
    pub bit_identical: bool,
    /// Largest |y_interpreted − y_reference| (mm).
    pub max_output_deviation: f64,
    /// Largest |u_interpreted − u_reference|.
    pub max_control_deviation: f64,
}

/// Runs the interpreted FB and its Rust reference around `test_plant`: the
/// raw embedded valve (`plant::SpoolValve`, no compensation in the plant
/// model) by [`verify::run_on_valve`], each block driving it with
/// its `u_valve`, so the run covers the deployed code's own dead-band
/// compensation, on the `[verification]` step; or the identified model on
/// the largest step of its test plan, behind the inverse of the block's
/// plant interface (the model takes the controller's deviation u).
/// `source_name` names the ST source in diagnostics.
pub fn software_in_the_loop(
    config: &Config,
    controller: &DiscreteController,
    plant: &PlantInterface,
    st_source: &str,
    source_name: &str,
    test_plant: &TestPlant,
) -> Result<SilReport, Error> {
    let options = &config.codegen;
    let ts = config.simulation.ts;
    let (step, step_time, duration) = match test_plant {
        TestPlant::EmbeddedValve => (
            config.verification.sil_step_mm,
            verify::SIL_STEP_TIME,
            config.verification.sil_duration,
        ),
        TestPlant::IdentifiedModel { plan, .. } => {
            (plan.random_amplitude, plan.step_time, plan.duration)
        }
    };
    let reference = plant::step_reference(step, step_time, duration, ts)?;
    let program = crate::st::Program::compile(st_source).map_err(|diagnostics| {
        Error::Verification(crate::st::diagnostics::render_list(
            &diagnostics,
            st_source,
            source_name,
            crate::st::diagnostics::MAX_LISTED,
        ))
    })?;
    let mut interpreted =
        verify::InterpretedLoopController::new(&program, st_source, options)?.named(source_name);
    let ir = codegen::ir::ControllerIr::build(controller, plant, options)?;
    let interface = *plant;
    let run = |block: &mut dyn plant::Controller| -> Result<ClosedLoopLog, Error> {
        let mut valve;
        let mut model;
        let actuated: &mut dyn plant::Plant = match test_plant {
            TestPlant::EmbeddedValve => {
                valve = SpoolValve::new(config.plant.clone(), config.simulation.closed_loop())?;
                &mut valve
            }
            TestPlant::IdentifiedModel { g, .. } => {
                model = ModelBehindInterface {
                    model: antiwindup::ModelPlant::new(g)?,
                    interface,
                };
                &mut model
            }
        };
        Ok(verify::run_on_valve(
            actuated, block, &reference, controller, &interface,
        )?)
    };
    let interpreted_log = run(&mut interpreted)?;
    if let Some(error) = interpreted.error() {
        return Err(Error::Verification(format!(
            "the interpreter stopped in closed loop: {error}"
        )));
    }
    let reference_log = match options.element_type {
        codegen::ElementType::Real => run(&mut verify::ReferenceLoopController::<f32>::new(&ir)?)?,
        codegen::ElementType::Lreal => run(&mut verify::ReferenceLoopController::<f64>::new(&ir)?)?,
    };
    let deviation = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let same_bits = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    Ok(SilReport {
        plant: test_plant.label().to_string(),
        step_mm: step,
        samples: reference.len(),
        bit_identical: same_bits(&interpreted_log.u, &reference_log.u)
            && same_bits(&interpreted_log.y, &reference_log.y),
        max_output_deviation: deviation(&interpreted_log.y, &reference_log.y),
        max_control_deviation: deviation(&interpreted_log.u, &reference_log.u),
    })
}

/// The identified model as the plant a block drives: the block's u_valve
/// (valve side, absolute) mapped back to the model's input, the
/// controller's deviation comp⁻¹(u_valve) − u₀.
struct ModelBehindInterface {
    model: antiwindup::ModelPlant,
    interface: PlantInterface,
}

impl plant::Plant for ModelBehindInterface {
    fn reset(&mut self) {
        self.model.reset();
    }

    fn advance(&mut self, u_applied: f64) -> Result<(), plant::PlantError> {
        let u = self.interface.compensation.invert(u_applied) - self.interface.operating_point.u;
        self.model.advance(u)
    }

    fn measure(&mut self) -> f64 {
        self.model.measure()
    }

    fn sample_time(&self) -> f64 {
        self.model.sample_time()
    }
}
