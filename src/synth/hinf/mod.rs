//! H∞ output-feedback synthesis by γ-iteration (\[GD88\], \[DGKF89\],
//! \[ZDG96\] ch. 14, 16, 17), with every accepted γ verified on the closed
//! loop.
//!
//! # The pipeline
//! 1. The assumptions A1–A6 ([`check_hinf_assumptions`]).
//! 2. `normalize`: diagonal state scaling (as TB01ID), loop shifting of
//!    D22 (\[SLC89\]), SVD normalization of D12 and D21 (the paper's r12,
//!    r21).
//! 3. [`gamma`]: at a given γ the two Riccati equations of \[GD88\] (general
//!    D11), the tests X∞ ≥ 0, Y∞ ≥ 0, ρ(X∞Y∞) < γ², and the central
//!    controller in the observer form that anti-windup needs
//!    ([`ObserverForm`], \[paper\] eqs. (16)–(21)).
//! 4. **The independent test.** A γ is feasible only when, in addition,
//!    the controller it yields closes a loop F_l(P, K) (on the given,
//!    unscaled plant, by `lti::StateSpace::lft_lower`) that is stable and
//!    whose ‖T_zw‖∞ (by `lti::StateSpace::hinf_norm`, \[BS90\]) is at most
//!    γ(1 + `closed_loop_tolerance`). Near the optimum Z∞ = (I −
//!    γ⁻²Y∞X∞)⁻¹ becomes ill-conditioned and the Riccati tests can pass on
//!    rounding while the controller is wrong; tools that stop at the
//!    Riccati tests then return a γ far below what their own controller
//!    achieves, or a controller that destabilizes the loop.
//! 5. **Bracketing and bisection.** The lower end starts at the
//!    direct-feedthrough bound max(σ̄[D1111 D1112], σ̄[D1111; D1121]) (no
//!    controller does better, \[GD88\]); the upper end grows by a factor 4
//!    from twice that (or from 1, or from a hint) until a γ is feasible.
//!    The bracket then shrinks by bisection in log γ or, when the coupling
//!    condition decides at both ends, by the Illinois variant of regula
//!    falsi on h(γ) = √ρ(X∞Y∞) − γ (superlinear; a bisection step follows
//!    two interpolation steps that shrank the bracket by less than half),
//!    until (γ_feasible − γ_infeasible) ≤ `gamma_tolerance`·γ_feasible.
//!    The closed-loop norms guide it too: a controller that achieves
//!    ‖T_zw‖∞ = η proves γ_opt ≤ η, so γ = η(1 + tol/2) is expected
//!    feasible (a jump); while these jumps contract fast, the central
//!    controller's η lies within a fraction of a step of γ_opt, and one
//!    probe 0.9·tol below the upper end closes the bracket. Where a Riccati
//!    equation's solvability decides the optimum this needs three or four
//!    tries instead of about fourteen; a jump found infeasible or a probe
//!    found feasible ends the guidance.
//!    Every proposal gets every test; every try is reported ([`GammaTry`])
//!    with the test that decided it.
//!
//! The controller returned is the one of the smallest feasible γ: its
//! closed-loop norm is within γ(1 + tol) by construction and at least the
//! optimum, so |γ − ‖T_zw‖∞| ≤ max(tol_γ, tol_cl)·γ at convergence.
//!
//! # References
//! - \[GD88\] K. Glover, J. C. Doyle, "State-space formulae for all
//!   stabilizing controllers that satisfy an H∞-norm bound and relations to
//!   risk sensitivity", Systems & Control Letters 11:167–172, 1988.
//! - \[DGKF89\] J. C. Doyle, K. Glover, P. P. Khargonekar, B. A. Francis,
//!   "State-space solutions to standard H2 and H∞ control problems", IEEE
//!   TAC 34(8):831–847, 1989.
//! - \[ZDG96\] K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*,
//!   Prentice Hall, 1996, ch. 14, 16, 17.
//! - \[SLC89\] M. G. Safonov, D. J. N. Limebeer, R. Y. Chiang, Int. J.
//!   Control 50(6):2467–2488, 1989 (loop shifting).
//! - \[BS90\] N. A. Bruinsma, M. Steinbuch, Systems & Control Letters 14,
//!   1990 (the H∞ norm of the closed loop).
//! - SLICOT SB10AD, SB10FD, SB10PD, SB10QD, SB10RD (documentation).
//! - \[paper\] Kralev, Mitov, Slavov 2021, eqs. (14)–(21).

pub mod gamma;
pub(crate) mod normalize;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

pub use gamma::{CONTROL_TERM_NAMES, ControlTerm, GammaVerdict, ObserverForm};

use super::error::SynthError;
use super::generalized_plant::{AssumptionReport, GeneralizedPlant, check_hinf_assumptions};
use super::options::SynthesisOptions;
use crate::lti::StateSpace;
use gamma::{GammaOutcome, try_gamma};
use normalize::NormalizedPlant;

/// The factor between successive γ while the bracket is sought.
const GROWTH: f64 = 4.0;

/// The contraction of γ − ‖T_zw‖∞ per jump below which the norm-guided
/// fixed point counts as fast (see the bisection loop).
const FAST_CONTRACTION: f64 = 0.1;

/// A proposal of the bisection guided by an achieved closed-loop norm.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Guided {
    /// Just below the upper end, expected infeasible (closes the bracket).
    Probe(f64),
    /// Just above the smallest achieved norm, expected feasible.
    Jump(f64),
}

/// h(γ) = √ρ(X∞Y∞) − γ when the Riccati equations were solved and only the
/// coupling condition (or nothing) decided.
fn coupling_gap(gamma: f64, outcome: &GammaOutcome) -> Option<f64> {
    match outcome.verdict {
        GammaVerdict::Feasible | GammaVerdict::SpectralRadius { .. } => {
            outcome.rho_xy.map(|rho| rho.max(0.0).sqrt() - gamma)
        }
        _ => None,
    }
}

/// One γ of the iteration and what decided it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GammaTry {
    pub gamma: f64,
    pub feasible: bool,
    /// The test that decided (its [`GammaVerdict`] in words).
    pub reason: String,
    pub verdict: GammaVerdict,
    /// ρ(X∞Y∞) when both Riccati equations were solved.
    pub rho_xy: Option<f64>,
    /// Relative residuals of the X∞ and Y∞ equations.
    pub x_residual: Option<f64>,
    pub y_residual: Option<f64>,
    /// ‖T_zw‖∞ of the closed loop when a controller was built and the loop
    /// was stable.
    pub closed_loop_norm: Option<f64>,
}

impl GammaTry {
    fn from_outcome(gamma: f64, outcome: &GammaOutcome) -> Self {
        GammaTry {
            gamma,
            feasible: outcome.verdict.is_feasible(),
            reason: outcome.verdict.to_string(),
            verdict: outcome.verdict.clone(),
            rho_xy: outcome.rho_xy,
            x_residual: outcome.x_residual,
            y_residual: outcome.y_residual,
            closed_loop_norm: outcome.closed_loop_norm,
        }
    }
}

/// The result of [`hinf_synthesis`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HinfController {
    /// The controller from the measurement to the control (for the spool
    /// valve from e = r − y to u), continuous.
    pub k: StateSpace,
    /// The γ of the returned controller: the smallest feasible γ found
    /// times (1 + `gamma_backoff`), or that γ itself if the backed-off one
    /// failed a test.
    pub gamma: f64,
    /// The smallest feasible γ found (an upper bound on γ_opt).
    #[serde(default)]
    pub gamma_smallest_feasible: f64,
    /// The largest γ found infeasible (or the feedthrough bound): the
    /// optimum lies in (gamma_infeasible, gamma].
    pub gamma_infeasible: f64,
    /// ‖F_l(P, K)‖∞ computed independently, ≤ γ(1 + tol).
    pub closed_loop_norm: f64,
    /// Where that norm peaks (rad/s).
    pub closed_loop_peak_frequency: f64,
    /// The controller's observer form (\[paper\] eqs. (16)–(21)).
    pub observer: ObserverForm,
    /// Every γ tried, in order.
    pub tries: Vec<GammaTry>,
    /// Whether the bracket reached the tolerance within `max_gamma_tries`.
    pub converged: bool,
    /// The facts behind the assumption checks.
    pub assumptions: AssumptionReport,
}

/// H∞ synthesis by γ-iteration (module docs).
pub fn hinf_synthesis(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
) -> Result<HinfController, SynthError> {
    gamma_iteration(plant, options, None)
}

/// [`hinf_synthesis`] that first tries `hint` (a γ expected to be slightly
/// feasible, e.g. from the previous D-K iteration) to shorten the bracket.
pub(crate) fn gamma_iteration(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
    hint: Option<f64>,
) -> Result<HinfController, SynthError> {
    options.validate()?;
    let assumptions = check_hinf_assumptions(plant)?;
    let normalized = NormalizedPlant::new(plant)?;
    let bound = normalized.feedthrough_bound()?;
    let mut lower = bound.max(options.gamma_min);
    let mut tries: Vec<GammaTry> = Vec::new();
    let run = |gamma: f64, tries: &mut Vec<GammaTry>| -> GammaOutcome {
        let outcome = try_gamma(plant, &normalized, gamma, options);
        tries.push(GammaTry::from_outcome(gamma, &outcome));
        outcome
    };

    // The upper end: the hint, then growth by GROWTH.
    let mut gamma = match hint {
        Some(h) if h.is_finite() && h > lower => h,
        _ if lower > 0.0 => 2.0 * lower,
        _ => 1.0,
    };
    let mut lower_gap = None;
    let mut best = loop {
        if tries.len() >= options.max_gamma_tries || gamma > options.gamma_max {
            let last_reason = tries
                .last()
                .map_or_else(|| "no γ was tried".to_string(), |t| t.reason.clone());
            return Err(SynthError::GammaInfeasible {
                upper: gamma.min(options.gamma_max),
                tries: tries.len(),
                last_reason,
            });
        }
        let outcome = run(gamma, &mut tries);
        if outcome.verdict.is_feasible() {
            break (gamma, outcome);
        }
        if gamma > lower {
            lower = gamma;
            lower_gap = coupling_gap(gamma, &outcome);
        }
        gamma *= GROWTH;
    };
    let mut upper_gap = coupling_gap(best.0, &best.1);
    // The smallest closed-loop norm of a feasible try: a controller
    // achieves it, so γ_opt ≤ it.
    let mut achieved = best.1.closed_loop_norm.unwrap_or(f64::INFINITY);
    let mut guidance = true;
    let mut fast_fixed_point = false;
    let mut jumps = 0;

    // Shrinking the bracket: bisection in log γ, or the Illinois variant
    // of regula falsi on h(γ) = √ρ(X∞Y∞) − γ when the coupling condition
    // decides at both ends (h > 0 infeasible, h < 0 feasible), which
    // converges superlinearly; every proposal is still tried in full.
    let tol = options.gamma_tolerance;
    let mut retained: Option<bool> = None; // Some(true): the lower end was kept last time.
    let mut slow_steps = 0;
    let mut converged = false;
    while tries.len() < options.max_gamma_tries {
        let upper = best.0;
        let width = upper - lower;
        if width <= tol * upper {
            converged = true;
            break;
        }
        let interpolated = match (lower_gap, upper_gap) {
            (Some(hl), Some(hu)) if slow_steps < 2 && lower > 0.0 && hl > 0.0 && hu < 0.0 => {
                let secant = lower - hl * width / (hu - hl);
                let margin = 0.25 * tol * upper;
                Some(secant.clamp(lower + margin, upper - margin))
            }
            _ => None,
        };
        let usual = interpolated.unwrap_or(if lower > 0.0 {
            (lower * upper).sqrt()
        } else {
            upper / GROWTH
        });
        // A controller's closed-loop norm bounds γ_opt from above, so just
        // above the smallest achieved norm lies a γ expected feasible: the
        // jump γ ← ‖T_zw‖∞(1 + tol/2), a fixed-point iteration on the
        // central controller's norm. The first jump is taken when it lies
        // below the proposal above (which may be infeasible), later ones
        // only while the fixed point converges fast (the gap γ − ‖T_zw‖∞
        // shrinking at least tenfold a jump: then the norm is within a
        // tenth of a step of γ_opt, and one probe just below the upper end
        // usually closes the bracket).
        // Proposals only: every test still decides, and a jump found
        // infeasible or a probe found feasible ends the guidance.
        let probe = upper * (1.0 - 0.9 * tol);
        let jump = achieved * (1.0 + 0.5 * tol);
        let guided = if !guidance {
            None
        } else if fast_fixed_point && upper <= achieved * (1.0 + 2.0 * tol) && probe > lower {
            Some(Guided::Probe(probe))
        } else if jump > lower
            && jump < upper * (1.0 - tol)
            && ((jumps == 0 && jump < usual) || fast_fixed_point)
        {
            Some(Guided::Jump(jump))
        } else {
            None
        };
        let mid = match guided {
            Some(Guided::Probe(g) | Guided::Jump(g)) => g,
            None => usual,
        };
        let interpolated = interpolated.filter(|_| guided.is_none());
        let outcome = run(mid, &mut tries);
        let gap = coupling_gap(mid, &outcome);
        let feasible = outcome.verdict.is_feasible();
        let norm = outcome.closed_loop_norm.filter(|_| feasible);
        match (guided, norm) {
            (Some(Guided::Probe(_)), Some(_)) => guidance = false,
            (Some(Guided::Jump(_)), Some(norm)) => {
                jumps += 1;
                fast_fixed_point = mid - norm <= FAST_CONTRACTION * (upper - achieved);
            }
            (Some(Guided::Jump(_)), None) => guidance = false,
            _ => {}
        }
        if let Some(norm) = norm {
            achieved = achieved.min(norm);
        }
        if feasible {
            if retained == Some(true) {
                lower_gap = lower_gap.map(|h| 0.5 * h);
            }
            retained = Some(true);
            best = (mid, outcome);
            upper_gap = gap;
        } else {
            if retained == Some(false) {
                upper_gap = upper_gap.map(|h| 0.5 * h);
            }
            retained = Some(false);
            lower = mid;
            lower_gap = gap;
        }
        // A bisection step after interpolation steps that shrink the
        // bracket by less than half.
        let new_width = best.0 - lower;
        slow_steps = if interpolated.is_some() && new_width > 0.5 * width {
            slow_steps + 1
        } else {
            0
        };
    }
    converged = converged || best.0 - lower <= tol * best.0;

    // The back-off (SynthesisOptions::gamma_backoff): a γ above a feasible
    // one is feasible in exact arithmetic, but it still gets every test; if
    // it failed one, the controller at γ_min is kept.
    let gamma_smallest_feasible = best.0;
    if options.gamma_backoff > 0.0 {
        let backed_off = best.0 * (1.0 + options.gamma_backoff);
        let outcome = run(backed_off, &mut tries);
        if outcome.verdict.is_feasible() {
            best = (backed_off, outcome);
        }
    }

    let (gamma, outcome) = best;
    let closed_loop_norm = outcome.closed_loop_norm.unwrap_or(f64::NAN);
    let closed_loop_peak_frequency = outcome.closed_loop_peak_frequency.unwrap_or(f64::NAN);
    let (k, observer) = outcome
        .controller
        .ok_or_else(|| SynthError::GammaInfeasible {
            upper: gamma,
            tries: tries.len(),
            last_reason: "the feasible γ kept no controller".to_string(),
        })?;
    Ok(HinfController {
        k,
        gamma,
        gamma_smallest_feasible,
        gamma_infeasible: lower,
        closed_loop_norm,
        closed_loop_peak_frequency,
        observer,
        tries,
        converged,
        assumptions,
    })
}
