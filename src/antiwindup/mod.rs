//! Anti-windup μ-controller ([KMS21] §4) and its discrete PLC form.
//!
//! The stage takes the controller of `synth` in observer form and returns
//! the [`DiscreteController`] that code generation consumes:
//!
//! ```text
//! ObserverForm ──anti_windup──► AntiWindupController ──reduce──► (reduced)
//!              ──discretize──► DiscreteController (balanced or modal) ──evaluate──► report
//! ```
//!
//! # The decomposition ([KMS21] eqs. (16)–(19), Theorem 2)
//! The controller from the error e = r − y to the control u is
//!
//! ```text
//! p' = A_K p + B_K e,   u = C_K p + D_K e,
//! A_K = Ā₀ + T C_K,   B_K = B̄₀ + T D_K,   T = Σᵢ tᵢ
//! ```
//!
//! where the tᵢ are the coefficients of u in the observer's state equation
//! (the paper's B2, H12 and −m r21 H2; `synth` names them "B2", "H12",
//! "H2D22" = H2·D22, ASCII because the chosen subset is named in the
//! generated code). For any sub-sum M of the terms, A_K = Ā_K + M C_K with
//! Ā_K = A_K − M C_K, and the anti-windup controller K_mod replaces the u
//! that M multiplies by the control actually applied (the substitution
//! C_K p ↦ u_sat of Theorem 2, extended to D_K ≠ 0 by substituting the whole
//! u = C_K p + D_K e):
//!
//! ```text
//! K_mod:  p' = Ā_K p + M u_sat + (B_K − M D_K) e,   u = C_K p + D_K e.
//! ```
//!
//! With u_sat = u this is K again, exactly; while u saturates the state
//! follows Ā_K, which must therefore be stable. [`decomposition`] builds the
//! paper's Table 2 for every subset (the eigenvalues of Ā_K = A_K − M C_K,
//! the matrix that governs K_mod; the paper's heading writes A_K − C_K M)
//! and both readings of the Theorem 2 quantity, and chooses M by the rule
//! stated there, judging stability by [`stability`] (each eigenvalue against
//! its own error bound on the balanced matrix). [`modified`] holds K_mod,
//! [`reduction`] carries M through a projection (balanced truncation),
//! [`selection`] makes the choice on the controller that ships (reduced,
//! then confirmed discrete), [`discretize`](mod@discretize) gives the loop-free
//! discrete form, [`realization`] the balanced and block-diagonal modal
//! realizations for 32-bit targets, [`evaluation`] the nonlinear closed-loop
//! tests of [KMS21] §3–§4 (Figs. 12–15), [`design_loop`](mod@design_loop) the linear design
//! loop's step figures and the verdict on the paper's claims.
//!
//! # The calling convention
//! Stated once, in [`DiscreteController`]'s documentation (and in
//! `ARCHITECTURE.md`): at call k the block receives `u_sat[k−1]`, the
//! control applied since the previous call, completes the pending state
//! update with it, then computes `u[k]` from the new state and `e[k]`.
//! [`ControllerRunner`], the generated ST and `plant::run_closed_loop` all
//! follow it.
//!
//! # References
//! - [KMS21] J. Kralev, A. Mitov, T. Slavov, "Robust μ-controller for spool
//!   valve position, pilot operated with switching micro valves", 2021
//!   (`shared/paper-mu-spool-valve.md`): §3 (Figs. 12–13), §4 (eqs.
//!   (13)–(21), Theorem 2, Table 2), Appendix A.
//! - \[ZDG96\] K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*,
//!   1996, §16–§17 (observer form of the central H∞ controller).
//! - \[AW97\] K. J. Åström, B. Wittenmark, *Computer-Controlled Systems*, 3rd
//!   ed., 1997: §8.2 (Tustin, prewarping), ch. 9 (anti-windup by an observer
//!   driven by the applied control).
//! - [KC94] M. V. Kothare, P. J. Campo, M. Morari, C. N. Nett, "A unified
//!   framework for the study of anti-windup designs", Automatica 30(12),
//!   1994.
//! - [Franklin98] G. F. Franklin, J. D. Powell, M. Workman, *Digital Control
//!   of Dynamic Systems*, 3rd ed., 1998, §6.3 (Tustin with prewarp, ZOH).
//! - \[GVL13\] G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed.,
//!   2013, §7.6.3 (block diagonalization by Sylvester equations).
//! - [MATLAB] `canon(sys, 'modal')` documentation (real modal form with
//!   [σ ω; −ω σ] blocks).
//!
//! [KMS21]: #references
//! [ZDG96]: #references
//! [AW97]: #references
//! [KC94]: #references
//! [Franklin98]: #references
//! [GVL13]: #references
//! [MATLAB]: #references

pub mod decomposition;
pub mod design_loop;
mod discrete;
pub mod discretize;
pub mod evaluation;
#[cfg(test)]
mod fixtures;
pub mod model_evaluation;
pub mod modified;
pub mod realization;
pub mod reduction;
pub mod selection;
pub mod stability;

pub use decomposition::{
    CandidateM, ControlTerm, NoAdmissibleGain, ObserverDecomposition, Refusal, candidate_table,
    preference_order,
};
pub use design_loop::{
    DesignLoopReport, LinearStep, SIGNIFICANT_OVERSHOOT_PERCENT, Verdict, design_loop, verdict,
    verdict_behind_prefilter,
};
pub use discrete::{
    ControllerRunner, DiscreteController, DiscreteControllerError, RunnerArithmetic, StateStructure,
};
pub use discretize::{discretize, discretize_plain};
pub use evaluation::{
    EvaluationOptions, EvaluationPlant, EvaluationReport, PerturbedRun, PerturbedStep,
    RandomReferenceOptions, RandomRun, RealizationFigures, StepComparison, StepFigures, StepRun,
    TestPlant, Trace, compare_realizations, evaluate, evaluate_on_model,
};
pub use model_evaluation::{ModelEvaluationOptions, ModelPlant, ModelTestPlan};
pub use modified::{AntiWindupController, anti_windup, anti_windup_decomposed};
pub use realization::{Realized, multiply_accumulates, realize};
pub use reduction::reduce;
pub use selection::{Selection, Shipped, ship, ship_decomposed};
pub use stability::Stability;

use serde::{Deserialize, Serialize};

use crate::linalg::LinalgError;
use crate::lti::LtiError;
use crate::plant::PlantError;

/// Which anti-windup gain M to use (judged on the controller that ships,
/// [`selection`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MChoice {
    /// The rule of [`decomposition`] on the reduced controller's table:
    /// among the non-empty subsets with a positive Theorem 2 quantity and a
    /// stable Ā_K, the one whose Ā_K has the most negative max Re λ (ties:
    /// the first in table order) whose discrete controller is stable while
    /// saturated. With none, M = 0 (the plain controller) ships and the
    /// reason is reported ([`Selection::fallback`]).
    #[default]
    Auto,
    /// M = 0: the plain controller (no anti-windup; B_s = 0).
    None,
    /// The sum of the named control terms (e.g. `["B2", "H12"]`), in any
    /// order; an error if it leaves the reduced or the discrete controller
    /// unstable while saturated.
    Terms(Vec<String>),
}

/// How the continuous controller becomes a discrete one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Discretization {
    /// Tustin (bilinear), optionally prewarped; the default (the paper uses
    /// the bilinear map throughout).
    #[default]
    Tustin,
    /// Zero-order hold on both inputs (exact for held signals).
    Zoh,
}

/// The state coordinates of the discrete controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Realization {
    /// Square-root balanced (dense A); the default.
    #[default]
    Balanced,
    /// Real block-diagonal modal form (1×1 and 2×2 blocks).
    Modal,
}

/// Options of the anti-windup stage (config section `antiwindup`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AntiWindupOptions {
    /// The anti-windup gain M. Default `auto`.
    pub choice: MChoice,
    /// Tustin (default) or ZOH.
    pub discretization: Discretization,
    /// Tustin prewarp frequency (rad/s, in (0, π/Ts)); none by default.
    pub prewarp: Option<f64>,
    /// Balanced (default) or modal.
    pub realization: Realization,
    /// Lower control limit; default −1 (the spool valve's duty).
    pub u_min: f64,
    /// Upper control limit; default +1.
    pub u_max: f64,
}

impl Default for AntiWindupOptions {
    fn default() -> Self {
        AntiWindupOptions {
            choice: MChoice::Auto,
            discretization: Discretization::Tustin,
            prewarp: None,
            realization: Realization::Balanced,
            u_min: -1.0,
            u_max: 1.0,
        }
    }
}

impl AntiWindupOptions {
    /// Checks the limits and the prewarp frequency on their own (the prewarp
    /// against π/Ts is checked where Ts is known).
    pub fn validate(&self) -> Result<(), AntiWindupError> {
        if !(self.u_min.is_finite() && self.u_max.is_finite() && self.u_min < self.u_max) {
            return Err(AntiWindupError::BadLimits {
                u_min: self.u_min,
                u_max: self.u_max,
            });
        }
        if let Some(omega) = self.prewarp {
            if self.discretization == Discretization::Zoh {
                return Err(AntiWindupError::InvalidOption {
                    field: "prewarp",
                    value: omega,
                    reason: "applies to the Tustin discretization only",
                });
            }
            if !(omega.is_finite() && omega > 0.0) {
                return Err(AntiWindupError::InvalidOption {
                    field: "prewarp",
                    value: omega,
                    reason: "must be finite and positive",
                });
            }
        }
        Ok(())
    }
}

/// What went wrong in the anti-windup stage.
#[derive(Debug, thiserror::Error)]
pub enum AntiWindupError {
    #[error("anti-windup: {what} is {got}, expected {expected}")]
    Dimension {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("anti-windup needs a SISO controller, got {inputs} inputs and {outputs} outputs")]
    NotSiso { inputs: usize, outputs: usize },
    #[error("anti-windup: {what} has a non-finite entry")]
    NotFinite { what: &'static str },
    #[error("anti-windup: the controller has no states")]
    NoStates,
    #[error(
        "anti-windup: the observer form is inconsistent, ‖{what}‖_F = {residual:e} exceeds {tolerance:e}"
    )]
    InconsistentDecomposition {
        what: &'static str,
        residual: f64,
        tolerance: f64,
    },
    #[error("anti-windup: {count} control terms give 2^{count} candidates; at most {limit} terms")]
    TooManyTerms { count: usize, limit: usize },
    #[error("anti-windup: control term `{name}` appears twice")]
    DuplicateTerm { name: String },
    #[error("anti-windup: B_K = 0, so the Theorem 2 quantity is undefined")]
    ZeroInputVector,
    #[error("anti-windup: no control term is named `{name}` (the terms are {available:?})")]
    UnknownTerm {
        name: String,
        available: Vec<String>,
    },
    #[error(
        "anti-windup: control term name `{name}` must be ASCII letters, digits or `_` (the chosen subset is named in the generated code's header)"
    )]
    BadTermName { name: String },
    #[error(
        "anti-windup: M = {choice} (`[antiwindup] choice`) leaves the controller of order {order} unstable while u saturates: {reason}; force another subset, or use \"auto\" (the rule) or \"none\" (the plain controller)"
    )]
    UnstableChoice {
        choice: String,
        /// Order of the controller that was judged.
        order: usize,
        reason: String,
    },
    #[error(
        "anti-windup: left·right is not the identity (‖left·right − I‖_F = {residual:e} > {tolerance:e})"
    )]
    NotAProjection { residual: f64, tolerance: f64 },
    #[error(
        "anti-windup: the Tustin form has no loop-free solution, 1 − C(cI − Ā_K)⁻¹M = {denominator:e} (A_K has an eigenvalue at the Tustin singularity s = {c})"
    )]
    TustinLoopSingular { denominator: f64, c: f64 },
    #[error(
        "anti-windup: the modal transformation is ill-conditioned (condition {condition:e} > {limit:e}): eigenvalues too close to decouple; use the balanced realization"
    )]
    ModalIllConditioned { condition: f64, limit: f64 },
    #[error(
        "anti-windup: no balanced realization, the controller is numerically non-minimal (Hankel singular value {index} is {value:e}, the largest {largest:e}); reduce it first or use the modal realization"
    )]
    NotMinimal {
        index: usize,
        value: f64,
        largest: f64,
    },
    #[error("anti-windup: control limits must satisfy u_min < u_max, got [{u_min}, {u_max}]")]
    BadLimits { u_min: f64, u_max: f64 },
    #[error("anti-windup: option `{field}` = {value}: {reason}")]
    InvalidOption {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(
        "anti-windup: the controllers' sample time {controller} s differs from the plant's {plant} s"
    )]
    SampleTimeMismatch { controller: f64, plant: f64 },
    #[error(transparent)]
    Lti(#[from] LtiError),
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error(transparent)]
    Discrete(#[from] DiscreteControllerError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_round_trip_through_toml_and_reject_unknown_keys() {
        let text = r#"
            choice = { terms = ["B2", "H12"] }
            discretization = "zoh"
            realization = "modal"
            u_min = -0.5
        "#;
        let options: AntiWindupOptions = toml::from_str(text).expect("valid");
        assert_eq!(
            options.choice,
            MChoice::Terms(vec!["B2".to_string(), "H12".to_string()])
        );
        assert_eq!(options.discretization, Discretization::Zoh);
        assert_eq!(options.realization, Realization::Modal);
        assert_eq!(options.u_min, -0.5);
        assert_eq!(options.u_max, 1.0);
        let back: AntiWindupOptions =
            toml::from_str(&toml::to_string(&options).expect("serializable")).expect("valid");
        assert_eq!(back, options);
        let none: AntiWindupOptions = toml::from_str("choice = \"none\"").expect("valid");
        assert_eq!(none.choice, MChoice::None);
        assert!(toml::from_str::<AntiWindupOptions>("choise = \"auto\"").is_err());
        assert_eq!(
            toml::from_str::<AntiWindupOptions>("").expect("valid"),
            AntiWindupOptions::default()
        );
    }

    #[test]
    fn bad_options_are_rejected() {
        let bad_limits = AntiWindupOptions {
            u_min: 1.0,
            u_max: 1.0,
            ..Default::default()
        };
        assert!(matches!(
            bad_limits.validate(),
            Err(AntiWindupError::BadLimits { .. })
        ));
        let zoh_prewarp = AntiWindupOptions {
            discretization: Discretization::Zoh,
            prewarp: Some(10.0),
            ..Default::default()
        };
        assert!(matches!(
            zoh_prewarp.validate(),
            Err(AntiWindupError::InvalidOption {
                field: "prewarp",
                ..
            })
        ));
        let negative = AntiWindupOptions {
            prewarp: Some(-1.0),
            ..Default::default()
        };
        assert!(negative.validate().is_err());
    }
}
