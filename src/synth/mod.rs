//! Robust synthesis (\[paper\] §3): μ analysis and D-scale fitting; the
//! generalized plant, H∞ synthesis, D-K iteration and controller reduction.
//!
//! - [`mu`]: bounds of the structured singular value for complex full
//!   blocks (square or not) at one matrix and over a frequency grid.
//! - [`dscale`]: stable, minimum-phase, biproper rational fits of the
//!   D-scalings that [`mu::mu_sweep`] returns, for D-K iteration.
//! - [`generalized_plant`](mod@generalized_plant): continuous G and W_M by the inverse Tustin map,
//!   the generalized plant of the paper's Fig. 8 / eq. (9) with the weights
//!   of [`options::WeightsConfig`] ([`weights`] checks them), the H∞
//!   assumption checks A1–A6, D-scaling of the uncertainty channels.
//! - [`hinf`]: H∞ synthesis by γ-iteration ([`hinf::hinf_synthesis`]):
//!   state scaling, loop shifting of D22, SVD normalization, the two
//!   Riccati equations of Glover–Doyle with general D11, and every accepted
//!   γ verified on the closed loop by an independent H∞ norm; the controller
//!   comes with its observer form ([`hinf::ObserverForm`], paper eqs.
//!   (16)–(21)) for anti-windup.
//! - [`dk`]: D-K iteration ([`dk::dk_iteration`], or
//!   [`dk::dk_iteration_with`] and any [`dk::DScaleFitter`]): H∞ on the D-scaled plant, μ of the unscaled
//!   closed loop on the grid up to π/Ts, D-scale fits, the paper's Table 1
//!   with every iteration (failed ones with their cause), the DC floor of
//!   μ, the stopping rule and the rule that picks the shipped iterate,
//!   robust stability, nominal performance and why μ < 1 is or is not
//!   reached.
//! - [`reduction`]: balanced truncation of the μ-controller to the smallest
//!   order that keeps the loop stable and peak μ within a tolerance.
//! - [`error`]: [`SynthError`], the error of everything below.
//!
//! # References
//! - \[paper\] Kralev, Mitov, Slavov 2021 (`shared/paper-mu-spool-valve.md`), §3.

pub mod dscale;
pub mod mu;

pub(crate) mod dense;
pub mod dk;
pub mod error;
pub mod generalized_plant;
pub mod hinf;
pub mod models;
pub mod options;
pub mod reduction;
pub mod weights;

pub use dk::{
    BlockScaling, ConstantDScale, DScaleFitter, DkIteration, DkResult, DkStage, GAMMA_BLOW_UP,
    IterationMu, IterationOutcome, RationalDScale, dk_iteration, dk_iteration_with, frequency_grid,
};
pub use error::{Assumption, SynthError, WeightDefect};
pub use generalized_plant::{
    AssumptionReport, DcFloor, DcFloorOutcome, GeneralizedPlant, LowFrequencyLimit,
    check_hinf_assumptions, continuous_models, generalized_plant, generalized_plant_from_models,
};
pub use hinf::{
    CONTROL_TERM_NAMES, ControlTerm, GammaTry, GammaVerdict, HinfController, ObserverForm,
    hinf_synthesis,
};
pub use models::{discrete_models_from_json, spool_reference_models};
pub use options::{RationalWeight, ReductionOptions, SynthesisOptions, WeightsConfig};
pub use reduction::{ReducedController, ReductionStep, reduce_controller};
