//! # Verification: the generated code against what it claims to implement
//!
//! This stage sits above what it checks: it takes the ST text that
//! [`crate::codegen`] wrote, runs it in the embedded interpreter
//! ([`crate::st`]) and closes loops with the plant ([`crate::plant`]);
//! codegen itself knows neither.
//!
//! - [`equivalence`](mod@equivalence): the interpreter-vs-reference
//!   equivalence. [`verify`] runs the block call by call next to the Rust
//!   [`ReferenceController`](crate::codegen::reference::ReferenceController)
//!   of the same IR and compares every output and state after every call
//!   (bit for bit for REAL, within [`LREAL_TOLERANCE`] for LREAL);
//!   [`run_calls_against_reference`] drives the same comparison for any
//!   [`BlockUnderTest`] (the external-compiler test runs real PLC
//!   compilers through it).
//! - [`closed_loop`](mod@closed_loop): software in the loop. The
//!   interpreted block, its reference and the ideal f64 controller as
//!   [`crate::plant::Controller`]s, and [`run_on_valve`], the closed loop
//!   around the raw valve with the block's own dead-band compensation
//!   (used by the pipeline's SIL run and the robustness campaign).

pub mod closed_loop;
pub mod equivalence;
mod options;

pub use closed_loop::{
    IdealLoopController, InterpretedLoopController, ReferenceLoopController, run_on_valve,
};
pub use equivalence::{
    BlockUnderTest, LREAL_TOLERANCE, MIN_SAMPLES, Mismatch, Observed, ScenarioCall, VerifyReport,
    VerifyScenario, run_against_reference, run_calls_against_reference, verify, verify_named,
};
pub use options::{MAX_VERIFICATION_SAMPLES, SIL_STEP_TIME, VerificationOptions};

use crate::codegen::CodegenError;

/// What went wrong in a verification.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The controller or options do not make a block (the IR or the
    /// reference could not be built).
    #[error(transparent)]
    Codegen(#[from] CodegenError),
    #[error("a verification needs at least {minimum} samples, the scenario has {samples}")]
    ScenarioTooShort { samples: usize, minimum: usize },
    #[error("ST interpreter: {message}")]
    Interpreter { message: String },
    #[error(
        "the ST block is not equivalent to the reference: first mismatch at {} \
         ({} samples, largest relative deviation {:e})",
        .0.first_mismatch.as_ref().map_or_else(|| "no sample".to_string(), ToString::to_string),
        .0.samples, .0.max_relative_deviation
    )]
    NotEquivalent(Box<VerifyReport>),
}
