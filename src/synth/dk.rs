//! D-K iteration (\[paper\] §3, eq. (12); \[ZDG96\] §11.? / \[BDGPS\] `dkit`):
//! alternate H∞ synthesis on the D-scaled plant with μ analysis of the
//! unscaled closed loop, stop by a stated rule, and ship the iterate that
//! serves the design.
//!
//! # The iteration
//! With P the generalized plant and Δ_P = diag(Δ, Δ_p) its block structure,
//! iteration i is one row of the paper's Table 1 and has up to three steps:
//!
//! 1. **D step** (i ≥ 2). Each d(ω) of iteration i − 1's μ sweep (every
//!    block but the last, whose scaling is 1) is fitted by a stable,
//!    minimum-phase, biproper d(s) ([`super::dscale::fit_dscale`]); the
//!    plant of iteration i is P_i = diag(D_L, I) P diag(D_R⁻¹, I)
//!    ([`GeneralizedPlant::scaled`]; P_1 = P). Since the d's act only on the
//!    (z, w) channels, the new controller also closes the loop around P.
//! 2. **K step.** K_i = the H∞ controller of P_i by the γ-iteration of
//!    [`super::hinf`] (every γ verified on the closed loop); γ_i ≥
//!    ‖D_L F_l(P, K_i) D_R⁻¹‖∞ ≥ sup_ω μ.
//! 3. **μ step.** M = F_l(P, K_i) on the frequency grid (default 200
//!    log-spaced points up to the Nyquist frequency π/Ts of the discrete
//!    models), μ bounds by [`super::mu::mu_sweep`] (its optimal scalings
//!    d(ω_k) feed the next D step). Robust stability is the μ of the Δ
//!    block alone (|M11|), nominal performance the σ̄ of the performance
//!    block (‖[W_e S; W_u KS]‖∞ on the grid). On the same grid the loop that
//!    K closes is measured: S = (I − P22 K)⁻¹ at the measurement and
//!    T = I − S (for the spool valve P22 = −G, so S = 1/(1 + GK)); their
//!    peaks are the classical damping figures M_S and M_T.
//!
//! # The DC floor
//! Every controller with integral action gives the same closed loop at
//! ω = 0 ([`super::generalized_plant::DcFloor`]); its μ for the whole block
//! structure is a floor under the peak. For the paper's structure it is
//! |W_M(0)| + |W_u(0)|/|G(0)| (the uncertainty to tolerate at DC plus the
//! control that holding the output costs), 0.113 + 0.219 = 0.332 on the
//! default run. An iterate's peak *sits on the floor* when it is within
//! `dk_floor_tolerance` (relative) of it and is attained at the lowest grid
//! frequency.
//!
//! # When the iteration stops
//! After each completed iterate, in this order:
//! - its peak sits on the DC floor: no later iterate can lower the peak,
//!   so further iterations could only flatten μ below the floor elsewhere,
//!   which the peak does not reward (and which, on the default run, the H∞
//!   step buys with a resonant loop);
//! - its peak μ rose, or fell by less than `dk_tolerance` (relative), from
//!   the previous iterate's;
//! - it was iteration `dk_max_iterations`.
//!
//! An iteration whose D step, K step or μ step fails is a row with its
//! stage and cause ([`IterationOutcome::Failed`]) and ends the iteration;
//! so does a γ that explodes: above [`GAMMA_BLOW_UP`] times the first
//! iteration's (the D-scaled problem is then numerically broken: a D-scale
//! fitted within `dscale_tolerance` makes the previous controller give the
//! new plant a norm near the previous peak μ, so the optimal γ cannot grow
//! much), or a γ-iteration that hits its cap of `max_gamma_tries` before
//! the bracket closes. The stop reason names the row. If iteration 1 fails
//! there is nothing to ship and the run fails with that error.
//!
//! # Which iterate is shipped
//! μ < 1 is the specification: robust performance for every plant in the
//! W_M set. Iterates that meet it all meet it; a lower peak μ below 1 is
//! margin against uncertainty beyond W_M, but what the weights do not
//! price — the damping of the nominal loop, which sets overshoot and the
//! margins against everything W_M does not model (the valve's
//! nonlinearity, saturation, discretization) — is free to get worse as D-K
//! reshapes the loop to use the slack in μ. On the default run (paper
//! weights) iteration 1, plain H∞, has μ = 0.574, PM 73°, M_T 1.07 and 8 %
//! linear step overshoot (3.7 % at 0.5 mm on the nonlinear valve), while
//! iteration 2 reaches the floor 0.332 with PM 38°, M_T 1.55 and 39 %
//! (39 % on the valve): a number bought with the loop. With weights that
//! price damping (W_u = 1.65 flat, identification amplitude 0.6) the later
//! iterate costs nothing (M_S 1.155 → 1.166 for μ 0.978 → 0.918) and its
//! margin in μ is worth keeping. Hence, among the completed iterates:
//!
//! 1. those with peak μ < 1 whose loop is *well damped*: peak |S| ≤
//!    `dk_sensitivity_peak_limit` (default 2) and peak |T| ≤
//!    `dk_complementary_peak_limit` (default 1.25), the usual limits of
//!    \[SP05\] §2.4.3 (they guarantee GM ≥ 2 and PM ≥ 29°, and PM ≥ 47°
//!    from M_T); of those the lowest peak μ;
//! 2. if none is well damped, of those with μ < 1 the best damped, the
//!    smallest max(M_S/limit, M_T/limit);
//! 3. if none has μ < 1, the lowest peak μ (closest to the specification).
//!
//! In 1 and 3 an earlier iterate within `dk_tolerance` of the lowest peak μ
//! is preferred: it is of lower or equal order and the later gain is below
//! the iteration's own resolution. [`DkResult::choice_reason`] says which
//! rule chose and what the others had. The peaks of |S| and |T| are read
//! on the μ grid, enough to rank iterates; the design check of the shipped
//! controller measures margins on a dense grid.
//!
//! # Why μ < 1 may be out of reach
//! At ω → 0 every controller has ‖[W_e S; W_u KS]‖ ≥ a·b/√(b² + a²|G(0)|²)
//! ([`super::generalized_plant::LowFrequencyLimit`]); with the default
//! weights that is ≈ 1.1/|G(0)|, so a plant whose DC gain is below about
//! 1.1 cannot reach robust performance whatever the iteration does, and a
//! DC floor ≥ 1 rules it out for every controller with integral action.
//! The result's [`DkResult::verdict`] says which limit is active.
//!
//! # References
//! - \[paper\] Kralev, Mitov, Slavov 2021, §3, eqs. (11)–(12), Table 1.
//! - \[ZDG96\] ch. 11 (μ, D-scalings), §11.? (D-K iteration).
//! - \[BDGPS\] G. Balas, J. Doyle, K. Glover, A. Packard, R. Smith,
//!   *μ-Analysis and Synthesis Toolbox*, MathWorks (`dkit`).
//! - \[SP05\] S. Skogestad, I. Postlethwaite, *Multivariable Feedback
//!   Control*, 2nd ed., §2.4.3 (peaks of S and T and the margins they
//!   guarantee), §8.12 (DK-iteration).

use std::fmt;

use serde::{Deserialize, Serialize};

use num_complex::Complex64;

use super::dense;
pub use super::dscale::{ConstantDScale, DScaleFitter, RationalDScale};
use super::error::{self, SynthError};
use super::generalized_plant::{DcFloorOutcome, GeneralizedPlant, LowFrequencyLimit};
use super::hinf::{HinfController, gamma_iteration};
use super::mu::{MuSweep, log_spaced_grid, mu_sweep};
use super::options::SynthesisOptions;
use nalgebra::DMatrix;

use crate::lti::{Domain, StateSpace};

/// A γ above this multiple of the first iteration's is a failed H∞ step
/// (module docs).
pub const GAMMA_BLOW_UP: f64 = 10.0;

/// The step of a D-K iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DkStage {
    /// Fitting the previous iteration's D-scalings and scaling the plant.
    DScaleFit,
    /// The γ-iteration on the scaled plant.
    HinfStep,
    /// μ and the loop's |S|, |T| on the grid.
    MuStep,
}

impl fmt::Display for DkStage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DkStage::DScaleFit => "D-scale fit",
            DkStage::HinfStep => "H∞ step",
            DkStage::MuStep => "μ step",
        })
    }
}

/// The μ analysis of a completed iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationMu {
    /// Peak over the grid of the μ upper bound of F_l(P, K).
    pub peak_mu: f64,
    /// Peak of the certified lower bound.
    pub peak_mu_lower: f64,
    /// Where the upper bound peaks (rad/s).
    pub peak_frequency: f64,
    /// max_ω |M11|: μ of the uncertainty block alone (robust stability).
    pub robust_stability_peak: f64,
    /// max_ω σ̄ of the performance block (nominal performance,
    /// ‖[W_e S; W_u KS]‖∞ on the grid).
    pub nominal_performance_peak: f64,
    /// max_ω σ̄(S), S = (I − P22 K)⁻¹: the loop's M_S on the grid.
    pub peak_sensitivity: f64,
    /// max_ω σ̄(T), T = I − S: the loop's M_T on the grid.
    pub peak_complementary_sensitivity: f64,
    /// Whether the peak sits on the DC floor (module docs).
    pub on_floor: bool,
    /// The μ sweep.
    pub mu: MuSweep,
}

/// How an iteration ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum IterationOutcome {
    /// All three steps ran; the controller is a candidate.
    Completed(Box<IterationMu>),
    /// A step failed (or γ exploded): no candidate, and the iteration
    /// stopped here.
    Failed { stage: DkStage, cause: String },
}

/// One row of the paper's Table 1: every iteration, completed or not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkIteration {
    /// 1, 2, …
    pub index: usize,
    /// Total order of the D-scalings in the plant this controller was
    /// designed for (0 in the first iteration; None if their fit failed).
    pub dscale_order: Option<usize>,
    /// Order of the H∞ controller (= the scaled plant's; None if the H∞
    /// step gave none).
    pub controller_order: Option<usize>,
    /// The γ the H∞ step achieved on the scaled plant (None if none).
    pub gamma: Option<f64>,
    /// The μ analysis, or the stage that failed and why.
    pub outcome: IterationOutcome,
}

impl DkIteration {
    /// The μ analysis of a completed iteration.
    pub fn completed(&self) -> Option<&IterationMu> {
        match &self.outcome {
            IterationOutcome::Completed(mu) => Some(mu),
            IterationOutcome::Failed { .. } => None,
        }
    }

    /// The failed stage and its cause.
    pub fn failure(&self) -> Option<(DkStage, &str)> {
        match &self.outcome {
            IterationOutcome::Completed(_) => None,
            IterationOutcome::Failed { stage, cause } => Some((*stage, cause)),
        }
    }
}

/// A fitted D-scaling of one block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockScaling {
    /// Index of the block in the structure.
    pub block: usize,
    /// d(s), stable, minimum phase, biproper.
    pub d: StateSpace,
    /// Its order.
    pub order: usize,
}

/// The result of [`dk_iteration`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkResult {
    /// Table 1: every iteration in order, failed ones included.
    pub iterations: Vec<DkIteration>,
    /// Index into `iterations` of the shipped iterate (always a completed
    /// row; module docs for the rule).
    pub best: usize,
    /// Which rule chose `best`, with the figures of the other candidates.
    pub choice_reason: String,
    /// The controller of the best iteration (H∞ for its scaled plant).
    pub controller: HinfController,
    /// The D-scalings of the best iteration's plant (empty in iteration 1).
    pub dscales: Vec<BlockScaling>,
    /// The plant the best controller was synthesized for.
    pub scaled_plant: GeneralizedPlant,
    /// The frequency grid (rad/s).
    pub omegas: Vec<f64>,
    /// Peak μ of the best iteration.
    pub peak_mu: f64,
    /// ‖D_L F_l(P, K) D_R⁻¹‖∞ of the best iteration (its H∞ step's
    /// closed-loop norm): an upper bound of μ at every frequency, not only
    /// on the grid (for each ω, σ̄ of the scaled matrix bounds μ; only |d|
    /// matters).
    pub certified_mu_bound: f64,
    /// Robust stability and nominal performance of the best iteration.
    pub robust_stability_peak: f64,
    pub nominal_performance_peak: f64,
    /// The DC-gain limit on performance, if the plant carries it.
    pub low_frequency_limit: Option<LowFrequencyLimit>,
    /// The DC floor of μ for the whole block structure under integral
    /// action, or why there is none.
    pub dc_floor: DcFloorOutcome,
    /// Whether the best iteration's peak sits on the DC floor.
    pub chosen_on_floor: bool,
    /// Why the iteration stopped.
    pub stop_reason: String,
    /// Whether peak μ < 1 (robust performance on the grid) and, if not,
    /// which limit is active.
    pub robust_performance: bool,
    pub verdict: String,
}

/// The μ grid: `frequency_points` log-spaced from `frequency_min` to π/Ts
/// (or `frequency_max` without a sample time).
pub fn frequency_grid(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
) -> Result<Vec<f64>, SynthError> {
    let top = plant
        .sample_time
        .map_or(options.frequency_max, |ts| std::f64::consts::PI / ts);
    log_spaced_grid(options.frequency_min, top, options.frequency_points)
        .map_err(error::mu("frequency grid"))
}

/// μ of F_l(P, K) on the grid, with the robust stability and nominal
/// performance peaks.
pub(crate) struct Analysis {
    pub sweep: MuSweep,
    pub robust_stability_peak: f64,
    pub nominal_performance_peak: f64,
}

pub(crate) fn analyse(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    omegas: &[f64],
    seed: u64,
) -> Result<Analysis, SynthError> {
    let closed = plant.close_loop(k)?;
    let responses = closed
        .freq_response(omegas)
        .map_err(error::lti("closed-loop frequency response"))?;
    let structure = &plant.block_structure;
    let sweep = mu_sweep(omegas, &responses, structure, seed).map_err(error::mu("μ sweep"))?;
    let last = structure.len() - 1;
    let mut robust_stability_peak: f64 = 0.0;
    let mut nominal_performance_peak: f64 = 0.0;
    for m in &responses {
        let block_norm = |index: usize| -> Result<f64, SynthError> {
            let (sub, _) = structure
                .sub_problem(m, &[index])
                .map_err(error::mu("sub-problem"))?;
            dense::max_singular_value_complex("a block of M", &sub)
        };
        if last > 0 {
            let (sub, sub_structure) = structure
                .sub_problem(m, &(0..last).collect::<Vec<_>>())
                .map_err(error::mu("sub-problem"))?;
            let rs = if sub_structure.len() == 1 {
                dense::max_singular_value_complex("the uncertainty block of M", &sub)?
            } else {
                super::mu::mu_upper_bound(&sub, &sub_structure)
                    .map_err(error::mu("robust stability"))?
                    .value
            };
            robust_stability_peak = robust_stability_peak.max(rs);
        }
        nominal_performance_peak = nominal_performance_peak.max(block_norm(last)?);
    }
    Ok(Analysis {
        sweep,
        robust_stability_peak,
        nominal_performance_peak,
    })
}

/// D-K iteration (module docs) with the default D-scale fits
/// ([`RationalDScale`] with `options.dscale_tolerance`); `progress` is
/// called after every iteration with its Table 1 row.
pub fn dk_iteration(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
    progress: &mut dyn FnMut(&DkIteration),
) -> Result<DkResult, SynthError> {
    dk_iteration_with(
        plant,
        options,
        progress,
        &RationalDScale {
            tolerance: options.dscale_tolerance,
        },
    )
}

/// What a completed iteration leaves for the choice at the end.
struct Candidate {
    row: usize,
    controller: HinfController,
    scalings: Vec<BlockScaling>,
    plant: GeneralizedPlant,
}

/// max_ω σ̄(S) and max_ω σ̄(I − S) with S = (I − P22 K)⁻¹ (module docs),
/// from P22's responses on the grid.
fn loop_peaks(
    p22: &[DMatrix<Complex64>],
    k: &StateSpace,
    omegas: &[f64],
) -> Result<(f64, f64), SynthError> {
    let k_responses = k
        .freq_response(omegas)
        .map_err(error::lti("the controller's frequency response"))?;
    let mut peaks = (0.0f64, 0.0f64);
    for ((p, k), &omega) in p22.iter().zip(&k_responses).zip(omegas) {
        let identity = DMatrix::<Complex64>::identity(p.nrows(), p.nrows());
        let s = (&identity - p * k)
            .try_inverse()
            .ok_or_else(|| SynthError::DkFailed {
                reason: format!(
                    "I − P22 K is singular at ω = {omega} rad/s (a closed-loop pole on the grid)"
                ),
            })?;
        let t = &identity - &s;
        peaks.0 = peaks.0.max(dense::max_singular_value_complex("S", &s)?);
        peaks.1 = peaks.1.max(dense::max_singular_value_complex("T", &t)?);
    }
    Ok(peaks)
}

/// Whether a sweep's peak sits on the floor: within `tolerance` of it and
/// attained (within `tolerance`) at the lowest grid frequency.
fn sits_on_floor(sweep: &MuSweep, floor: f64, tolerance: f64) -> bool {
    let peak = sweep.peak_upper;
    let lowest = sweep.upper.first().copied().unwrap_or(0.0);
    (peak - floor).abs() <= tolerance * floor && lowest >= peak * (1.0 - tolerance)
}

/// The D step: fits of the scalings of the previous sweep and the plant
/// scaled by them, or the cause of the failure.
fn d_step(
    plant: &GeneralizedPlant,
    previous: &MuSweep,
    options: &SynthesisOptions,
    fitter: &dyn DScaleFitter,
) -> Result<(Vec<BlockScaling>, GeneralizedPlant), String> {
    let blocks = plant.block_structure.len() - 1;
    let mut next = Vec::with_capacity(blocks);
    for block in 0..blocks {
        let d: Vec<f64> = previous.scalings.iter().map(|s| s[block]).collect();
        let fitted = fitter
            .fit(&previous.omegas, &d, options.dscale_max_order)
            .map_err(|e| format!("block {block}: {e}"))?;
        next.push(BlockScaling {
            block,
            order: fitted.order(),
            d: fitted,
        });
    }
    let mut scaled = plant
        .scaled(&next.iter().map(|s| s.d.clone()).collect::<Vec<_>>())
        .map_err(|e| format!("scaling the plant: {e}"))?;
    scaled.sample_time = plant.sample_time;
    Ok((next, scaled))
}

/// D-K iteration (module docs) with the D-scale fits of `fitter`;
/// `progress` is called after every iteration with its Table 1 row.
pub fn dk_iteration_with(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
    progress: &mut dyn FnMut(&DkIteration),
    fitter: &dyn DScaleFitter,
) -> Result<DkResult, SynthError> {
    options.validate()?;
    let omegas = frequency_grid(plant, options)?;
    let dc_floor = plant.dc_floor()?;
    let floor = dc_floor.floor().map(|f| f.value);
    let p22 = StateSpace::new(
        plant.p.a.clone(),
        plant.b2(),
        plant.c2(),
        plant.d22(),
        Domain::Continuous,
    )
    .and_then(|p22| p22.freq_response(&omegas))
    .map_err(error::lti("P22 on the grid"))?;
    let mut scaled = plant.clone();
    let mut scalings: Vec<BlockScaling> = Vec::new();
    let mut iterations: Vec<DkIteration> = Vec::new();
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut first_gamma: Option<f64> = None;
    let mut stop_reason = format!("reached dk_max_iterations = {}", options.dk_max_iterations);
    for index in 1..=options.dk_max_iterations {
        let mut row = DkIteration {
            index,
            dscale_order: None,
            controller_order: None,
            gamma: None,
            outcome: IterationOutcome::Failed {
                stage: DkStage::DScaleFit,
                cause: String::new(),
            },
        };
        let outcome: Result<(HinfController, IterationMu), (DkStage, String)> = 'steps: {
            if let Some(previous) = candidates.last() {
                let sweep = &iterations[previous.row]
                    .completed()
                    .expect("candidates are completed rows")
                    .mu;
                match d_step(plant, sweep, options, fitter) {
                    Ok((next, next_plant)) => {
                        scalings = next;
                        scaled = next_plant;
                    }
                    Err(cause) => break 'steps Err((DkStage::DScaleFit, cause)),
                }
            }
            row.dscale_order = Some(scalings.iter().map(|s| s.order).sum());
            let hint = candidates.last().map(|c| {
                iterations[c.row]
                    .completed()
                    .expect("candidates are completed rows")
                    .peak_mu
            });
            let controller = match gamma_iteration(&scaled, options, hint) {
                Ok(c) => c,
                // Nothing to ship: the typed error says why.
                Err(e) if index == 1 => return Err(e),
                Err(e) => break 'steps Err((DkStage::HinfStep, e.to_string())),
            };
            row.controller_order = Some(controller.k.order());
            row.gamma = Some(controller.gamma);
            if !controller.converged {
                break 'steps Err((
                    DkStage::HinfStep,
                    format!(
                        "the γ-iteration hit its cap of max_gamma_tries = {} with γ in ({:.4e}, {:.4e}] (not within gamma_tolerance)",
                        options.max_gamma_tries, controller.gamma_infeasible, controller.gamma
                    ),
                ));
            }
            if let Some(first) = first_gamma
                && controller.gamma > GAMMA_BLOW_UP * first
            {
                break 'steps Err((
                    DkStage::HinfStep,
                    format!(
                        "γ = {:.4e} exploded: more than {GAMMA_BLOW_UP} times iteration 1's γ = {first:.4}; the D-scaled plant is numerically broken",
                        controller.gamma
                    ),
                ));
            }
            let measured = analyse(plant, &controller.k, &omegas, options.seed)
                .and_then(|a| loop_peaks(&p22, &controller.k, &omegas).map(|peaks| (a, peaks)));
            let (analysis, (peak_sensitivity, peak_complementary_sensitivity)) = match measured {
                Ok(m) => m,
                Err(e) if index == 1 => return Err(e),
                Err(e) => break 'steps Err((DkStage::MuStep, e.to_string())),
            };
            let on_floor = floor
                .is_some_and(|f| sits_on_floor(&analysis.sweep, f, options.dk_floor_tolerance));
            Ok((
                controller,
                IterationMu {
                    peak_mu: analysis.sweep.peak_upper,
                    peak_mu_lower: analysis.sweep.peak_lower,
                    peak_frequency: analysis.sweep.peak_frequency,
                    robust_stability_peak: analysis.robust_stability_peak,
                    nominal_performance_peak: analysis.nominal_performance_peak,
                    peak_sensitivity,
                    peak_complementary_sensitivity,
                    on_floor,
                    mu: analysis.sweep,
                },
            ))
        };
        match outcome {
            Err((stage, cause)) => {
                stop_reason = format!("iteration {index} failed at the {stage}: {cause}");
                row.outcome = IterationOutcome::Failed { stage, cause };
                progress(&row);
                iterations.push(row);
                break;
            }
            Ok((controller, mu)) => {
                first_gamma.get_or_insert(controller.gamma);
                let peak = mu.peak_mu;
                let lowest = (mu.mu.omegas[0], mu.mu.upper[0]);
                let on_floor = mu.on_floor;
                row.outcome = IterationOutcome::Completed(Box::new(mu));
                progress(&row);
                let previous = candidates.last().map(|c| {
                    let r = &iterations[c.row];
                    (r.index, r.completed().expect("completed").peak_mu)
                });
                iterations.push(row);
                candidates.push(Candidate {
                    row: iterations.len() - 1,
                    controller,
                    scalings: scalings.clone(),
                    plant: scaled.clone(),
                });
                if let (true, Some(f)) = (on_floor, floor) {
                    stop_reason = format!(
                        "iteration {index}: peak μ = {peak:.4} sits on the DC floor {f:.4} (within dk_floor_tolerance = {}; μ = {:.4} at the lowest grid frequency {} rad/s): no controller with integral action has a lower peak, so later iterations cannot lower it",
                        options.dk_floor_tolerance, lowest.1, lowest.0
                    );
                    break;
                }
                if let Some((previous_index, previous_peak)) = previous {
                    let change = if peak > previous_peak {
                        Some(format!(
                            "peak μ rose from {previous_peak:.6} (iteration {previous_index}) to {peak:.6} (iteration {index})"
                        ))
                    } else if peak == previous_peak {
                        Some(format!(
                            "peak μ stayed at {peak:.6} from iteration {previous_index} to {index}"
                        ))
                    } else if previous_peak - peak <= options.dk_tolerance * previous_peak {
                        Some(format!(
                            "peak μ fell from {previous_peak:.6} (iteration {previous_index}) to {peak:.6} (iteration {index}), by less than dk_tolerance = {} (relative)",
                            options.dk_tolerance
                        ))
                    } else {
                        None
                    };
                    if let Some(change) = change {
                        stop_reason = change;
                        break;
                    }
                }
            }
        }
    }
    let Some((chosen, choice_reason)) = choose(&iterations, options) else {
        return Err(SynthError::DkFailed {
            reason: format!("no iteration completed; {stop_reason}"),
        });
    };
    let candidate = candidates
        .into_iter()
        .find(|c| c.row == chosen)
        .expect("the choice is a completed row");
    let row = iterations[chosen]
        .completed()
        .expect("the choice is a completed row");
    let certified_mu_bound = candidate.controller.closed_loop_norm;
    let (mut verdict, robust_performance) =
        verdict(row, plant.low_frequency_limit.as_ref(), &dc_floor);
    if certified_mu_bound < 1.0 {
        verdict.push_str(&format!(
            "; at every frequency (not only the grid) μ ≤ ‖D_L F_l(P, K) D_R⁻¹‖∞ = {certified_mu_bound:.4} < 1"
        ));
    }
    Ok(DkResult {
        best: chosen,
        choice_reason,
        peak_mu: row.peak_mu,
        certified_mu_bound,
        robust_stability_peak: row.robust_stability_peak,
        nominal_performance_peak: row.nominal_performance_peak,
        chosen_on_floor: row.on_floor,
        controller: candidate.controller,
        dscales: candidate.scalings,
        scaled_plant: candidate.plant,
        omegas,
        low_frequency_limit: plant.low_frequency_limit,
        dc_floor,
        stop_reason,
        robust_performance,
        verdict,
        iterations,
    })
}

/// The shipped iterate by the rule of the module docs, and why; None when
/// no iteration completed.
fn choose(iterations: &[DkIteration], options: &SynthesisOptions) -> Option<(usize, String)> {
    let completed: Vec<(usize, &IterationMu)> = iterations
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.completed().map(|mu| (i, mu)))
        .collect();
    if completed.is_empty() {
        return None;
    }
    let (s_limit, t_limit) = (
        options.dk_sensitivity_peak_limit,
        options.dk_complementary_peak_limit,
    );
    let damping = |mu: &IterationMu| {
        (mu.peak_sensitivity / s_limit).max(mu.peak_complementary_sensitivity / t_limit)
    };
    let figures = |i: usize, mu: &IterationMu| {
        format!(
            "iteration {}: μ = {:.4}, peak |S| = {:.3}, peak |T| = {:.3}",
            i + 1,
            mu.peak_mu,
            mu.peak_sensitivity,
            mu.peak_complementary_sensitivity
        )
    };
    // The earliest of `pool` within dk_tolerance of its lowest peak μ.
    let lowest_mu = |pool: &[(usize, &IterationMu)]| -> (usize, bool) {
        let lowest = pool
            .iter()
            .map(|(_, mu)| mu.peak_mu)
            .fold(f64::INFINITY, f64::min);
        let (i, mu) = pool
            .iter()
            .find(|(_, mu)| mu.peak_mu <= lowest * (1.0 + options.dk_tolerance))
            .expect("a non-empty pool");
        (*i, mu.peak_mu > lowest)
    };
    let meets: Vec<(usize, &IterationMu)> = completed
        .iter()
        .copied()
        .filter(|(_, mu)| mu.peak_mu < 1.0)
        .collect();
    let damped: Vec<(usize, &IterationMu)> = meets
        .iter()
        .copied()
        .filter(|(_, mu)| damping(mu) <= 1.0)
        .collect();
    // Why each other completed iterate lost; `by_damping` for rule 2.
    let others = |chosen: usize, pool: &[(usize, &IterationMu)], by_damping: bool| -> String {
        let chosen_mu = completed
            .iter()
            .find(|(i, _)| *i == chosen)
            .map_or(f64::NAN, |(_, mu)| mu.peak_mu);
        let rest: Vec<String> = completed
            .iter()
            .filter(|(i, _)| *i != chosen)
            .map(|(i, mu)| {
                let why = if mu.peak_mu >= 1.0 && chosen_mu < 1.0 {
                    "μ ≥ 1"
                } else if !pool.iter().any(|(j, _)| j == i) {
                    "not well damped"
                } else if by_damping {
                    "less damped"
                } else if mu.peak_mu > chosen_mu {
                    "higher μ"
                } else {
                    "later, within dk_tolerance"
                };
                format!("{} ({why})", figures(*i, mu))
            })
            .collect();
        if rest.is_empty() {
            String::new()
        } else {
            format!("; the others: {}", rest.join("; "))
        }
    };
    let lowest_text = |within: bool| {
        if within {
            format!(
                "the earliest within dk_tolerance = {} of the lowest peak μ",
                options.dk_tolerance
            )
        } else {
            "the lowest peak μ".to_string()
        }
    };
    let (chosen, reason) = if !damped.is_empty() {
        let (i, within) = lowest_mu(&damped);
        (
            i,
            format!(
                "iteration {} is shipped: {} among the iterations with peak μ < 1 whose loop is well damped (peak |S| ≤ {s_limit}, peak |T| ≤ {t_limit}): {}{}",
                i + 1,
                lowest_text(within),
                figures(i, completed.iter().find(|(j, _)| *j == i)?.1),
                others(i, &damped, false)
            ),
        )
    } else if !meets.is_empty() {
        let (i, mu) = meets
            .iter()
            .copied()
            .min_by(|a, b| damping(a.1).total_cmp(&damping(b.1)))
            .expect("a non-empty pool");
        (
            i,
            format!(
                "iteration {} is shipped: no iteration with peak μ < 1 has peak |S| ≤ {s_limit} and peak |T| ≤ {t_limit}, and it is the best damped of them (max(|S|/{s_limit}, |T|/{t_limit}) = {:.3}): {}{}",
                i + 1,
                damping(mu),
                figures(i, mu),
                others(i, &meets, true)
            ),
        )
    } else {
        let (i, within) = lowest_mu(&completed);
        (
            i,
            format!(
                "iteration {} is shipped: no iteration reaches peak μ < 1, and it has {}: {}{}",
                i + 1,
                lowest_text(within),
                figures(i, completed.iter().find(|(j, _)| *j == i)?.1),
                others(i, &completed, false)
            ),
        )
    };
    Some((chosen, reason))
}

/// Why peak μ is or is not below 1 (module docs).
fn verdict(
    row: &IterationMu,
    limit: Option<&LowFrequencyLimit>,
    dc_floor: &DcFloorOutcome,
) -> (String, bool) {
    let peak = row.peak_mu;
    let floor = dc_floor.floor();
    let on_floor = match floor {
        Some(f) if row.on_floor => format!(
            "; the peak sits on the DC floor {:.4} that integral action and the weights set at ω = 0, not on anything the controller can change",
            f.value
        ),
        _ => String::new(),
    };
    if peak < 1.0 {
        return (
            format!(
                "peak μ = {peak:.4} < 1 at ω = {:.4} rad/s: robust performance holds on the grid (robust stability {:.4}, nominal performance {:.4}){on_floor}",
                row.peak_frequency, row.robust_stability_peak, row.nominal_performance_peak
            ),
            true,
        );
    }
    let mut reasons = vec![format!(
        "peak μ = {peak:.4} ≥ 1 at ω = {:.4} rad/s{on_floor}",
        row.peak_frequency
    )];
    if let Some(f) = floor
        && f.value >= 1.0
    {
        reasons.push(format!(
            "the DC floor forbids μ < 1: every controller with integral action has μ(M(0)) = {:.4} ≥ 1 for the whole block structure (for the paper's structure |W_M(0)| + |W_u(0)|/|G(0)|)",
            f.value
        ));
    }
    if let Some(limit) = limit {
        if limit.performance_lower_bound >= 1.0 {
            reasons.push(format!(
                "the DC gains forbid μ < 1: with |G(0)| = {:.4}, |W_e(0)| = {:.4}, |W_u(0)| = {:.4} every controller has nominal performance ≥ {:.4} at ω = 0",
                limit.plant_dc_gain,
                limit.performance_weight_dc,
                limit.control_weight_dc,
                limit.performance_lower_bound
            ));
        }
        if limit.robust_stability_lower_bound >= 1.0 {
            reasons.push(format!(
                "the uncertainty weight forbids μ < 1: |W_M(0)| = {:.4} with |W_e(0)| = {:.4} gives μ(M(0)) ≥ {:.4} for every controller (tracking needs |T(0)| ≈ 1, so the uncertainty exceeds 100 % where the loop must be tight; check W_M below the identification band)",
                limit.uncertainty_weight_dc,
                limit.performance_weight_dc,
                limit.robust_stability_lower_bound
            ));
        }
    }
    if row.robust_stability_peak >= 1.0 {
        reasons.push(format!(
            "robust stability alone fails (μ of the uncertainty block {:.4} ≥ 1): W_M is too large for this plant",
            row.robust_stability_peak
        ));
    }
    if row.nominal_performance_peak >= 1.0 {
        reasons.push(format!(
            "nominal performance alone fails (‖[W_e S; W_u KS]‖ = {:.4} ≥ 1): the weights ask for more than the nominal plant allows",
            row.nominal_performance_peak
        ));
    }
    if reasons.len() == 1 {
        reasons.push(format!(
            "robust stability ({:.4}) and nominal performance ({:.4}) hold separately; their combination does not",
            row.robust_stability_peak, row.nominal_performance_peak
        ));
    }
    (reasons.join("; "), false)
}

#[cfg(test)]
pub(crate) mod tests;
