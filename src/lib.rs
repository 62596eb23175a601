//! # muplc: from spool-valve data to a robust μ-controller in IEC 61131-3 ST
//!
//! The pipeline is a chain of typed artifacts that flow one way:
//!
//! ```text
//! Dataset → IdentifiedModel → UncertainModel → GeneralizedPlant → Controller
//!   → ReducedController → AntiWindupController → DiscreteController → ST source
//! ```
//!
//! Where to start reading:
//! - [`linalg`]: dense kernels (Schur with reordering, Riccati, Lyapunov,
//!   Sylvester). Knows nothing of control.
//! - [`lti`]: state-space and transfer-function models, interconnection,
//!   frequency response, norms, discretization, balanced truncation. Knows
//!   nothing of hydraulics, identification or PLCs.
//! - [`actuator`]: the static map between controller and valve (dead-band
//!   compensation) that the identification, the closed-loop tests and the
//!   generated code share.
//! - [`plant`]: the physical nonlinear spool-valve model, its simulation,
//!   excitation signals and the closed-loop runner.
//! - [`dataset`]: sampled input/output records and their CSV form.
//! - [`ident`]: ARX/AIC, Box–Jenkins PEM, covariance, validation, W_M.
//! - [`synth`]: generalized plant, H∞ γ-iteration, μ bounds, D-K iteration,
//!   reduction.
//! - [`antiwindup`]: observer-form decomposition, the u_sat substitution,
//!   discretization to the PLC controller.
//! - [`design_check`]: margins, disk margin, peaks, closed-loop damping,
//!   linear steps and robust figures of the shipped discrete controller on
//!   the identified model and its uncertainty set, against the
//!   `[design_check]` limits.
//! - [`codegen`]: the controller IR and askama templates for ST and PLCopen XML.
//! - [`st`]: lexer, parser and evaluator for a subset of IEC 61131-3 ST.
//! - [`verify`]: the generated ST against its Rust reference in the
//!   interpreter, call by call, and in closed loop with the plant (software
//!   in the loop).
//! - [`report`]: report.json, SVG plots and index.html.
//! - [`output`]: the output transaction (ownership, locks, all-or-nothing
//!   replacement of output directories). Knows nothing of control.
//!
//! `ARCHITECTURE.md` at the repository root states the invariants.

pub mod actuator;
pub mod antiwindup;
pub mod codegen;
pub mod config;
pub mod dataset;
pub mod design_check;
pub mod error;
pub mod ident;
pub mod linalg;
pub mod lti;
pub mod output;
pub mod pipeline;
pub mod plant;
pub mod report;
pub mod robustness;
pub mod st;
pub mod synth;
pub mod verify;

pub use error::Error;
