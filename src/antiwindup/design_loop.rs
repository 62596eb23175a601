//! The linear design loop's step response, and the verdict on the paper's
//! anti-windup claims computed from it and the nonlinear tests.
//!
//! # The design loop
//! With the design model G and a controller K from e = r − y to u, the
//! one-degree-of-freedom loop of [KMS21] Fig. 8 has
//!
//! ```text
//! y = T r,  T = G K (1 + G K)⁻¹,      u = K S r,  K S = K (1 + G K)⁻¹,
//! ```
//!
//! both built with `StateSpace::series` and negative `feedback`. Their unit
//! step responses are sampled exactly: the ZOH map of a continuous system
//! is exact at the sample instants for a held (here constant) input
//! [Franklin98] §6.3, so x[k+1] = Φ x\[k\] + Γ gives y(kh) without
//! integration error. The figures are those of the nonlinear tests
//! (`plant::step_metrics`: overshoot in % of the step, 10–90 % rise time,
//! 2 % settling time) plus the peak time and the peak |u| per unit step,
//! whose inverse (times the limit) is the smallest step that saturates the
//! discrete loop.
//! Three loops are evaluated: the full-order and the reduced continuous
//! controllers on the continuous G, and the discrete controller that the
//! PLC runs (unsaturated, u_sat = u, so x[k+1] = (A + B_s C) x + (B_e +
//! B_s D) e) on the Tustin image of G at its sample time — the identified
//! discrete model itself when G came from it by the inverse Tustin map.
//!
//! # The verdict
//! [KMS21] §3–§4 claim that without anti-windup the overshoot grows with
//! the step (≈ 0 % at 0.5 mm, ≈ 20 % at 2.5 mm) because u saturates, and
//! that the anti-windup controller removes it. [`verdict`] tests that
//! (plain overshoot non-decreasing in |step| and the anti-windup overshoot
//! at the largest step at most half the plain one) and otherwise names the
//! cause the numbers show: if the smallest step overshoots by at least
//! [`SIGNIFICANT_OVERSHOOT_PERCENT`] without any saturation, the overshoot
//! is not windup; it is the linear design when the reduced design loop
//! (the controller that runs) overshoots by at least that much too, and the
//! plant's departure from the design model otherwise.
//!
//! # References
//! - [KMS21] §3 (Figs. 8, 12), §4 (Fig. 15).
//! - [Franklin98] G. F. Franklin, J. D. Powell, M. Workman, *Digital
//!   Control of Dynamic Systems*, 3rd ed., 1998, §6.3 (ZOH equivalent).
//!
//! [KMS21]: #references
//! [Franklin98]: #references

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::evaluation::EvaluationReport;
use super::{AntiWindupError, DiscreteController};
use crate::lti::{Domain, StateSpace};
use crate::plant::{ClosedLoopLog, step_metrics};

/// An overshoot at least this large (in % of the step) is one the paper
/// would not call ≈ 0 %; [`verdict`] uses it to decide whether the
/// smallest step shows the paper's behaviour.
pub const SIGNIFICANT_OVERSHOOT_PERCENT: f64 = 10.0;

/// Sub-samples per controller sample of the continuous step responses.
const SUBSAMPLES: usize = 20;

/// Unit-step figures of a linear loop (no limits).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearStep {
    /// Largest excursion beyond 1, in % (0 if none).
    pub overshoot_percent: f64,
    /// 10–90 % rise time (s).
    pub rise_time: Option<f64>,
    /// 2 % settling time (s); `None` if the record never settles.
    pub settling_time: Option<f64>,
    /// Time of the largest output (s).
    pub peak_time: f64,
    /// max |u| over the step (per unit of the step): a step of amplitude
    /// a saturates the linear loop's control when a·this > the limit.
    pub peak_abs_control: f64,
}

/// The design loop's unit-step figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignLoopReport {
    /// Full-order continuous controller on the continuous G.
    pub full_order: LinearStep,
    /// Reduced continuous controller on the continuous G.
    pub reduced: LinearStep,
    /// The discrete controller (unsaturated) on the Tustin image of G.
    pub discrete: LinearStep,
    /// Length of each response after the step (s).
    pub duration: f64,
    /// The smallest step at which the discrete loop's u reaches a limit,
    /// min(u_max, −u_min) / peak |u| per unit step (∞ if u stays 0).
    pub saturation_onset_step: f64,
}

fn siso(sys: &StateSpace) -> Result<(), AntiWindupError> {
    if sys.ninputs() != 1 || sys.noutputs() != 1 {
        return Err(AntiWindupError::NotSiso {
            inputs: sys.ninputs(),
            outputs: sys.noutputs(),
        });
    }
    Ok(())
}

/// Unit-step response of a discrete SISO system at its samples k·h,
/// k = 0..samples, as a log `plant::step_metrics` reads (the step at t = 0).
fn discrete_step(sys: &StateSpace, h: f64, samples: usize) -> ClosedLoopLog {
    let mut x = nalgebra::DVector::zeros(sys.order());
    let mut log = ClosedLoopLog::default();
    for k in 0..=samples {
        let y = (&sys.c * &x)[0] + sys.d[(0, 0)];
        log.t.push(k as f64 * h);
        log.r.push(1.0);
        log.y.push(y);
        x = &sys.a * &x + sys.b.column(0);
    }
    log
}

/// The figures of the loop K·G (module docs); `g` and `k` in the same
/// domain, sampled every `h` (continuous) or at the sample time.
fn loop_step(
    k: &StateSpace,
    g: &StateSpace,
    h: f64,
    duration: f64,
) -> Result<LinearStep, AntiWindupError> {
    siso(k)?;
    siso(g)?;
    let one = StateSpace::static_gain(DMatrix::identity(1, 1), k.domain)?;
    let t = k.series(g)?.feedback(&one, -1.0)?;
    let ks = k.feedback(g, -1.0)?;
    let (t, ks, h) = match k.domain {
        Domain::Continuous => (t.c2d_zoh(h)?, ks.c2d_zoh(h)?, h),
        Domain::Discrete { ts } => (t, ks, ts),
    };
    let samples = (duration / h).round().max(1.0) as usize;
    let output = discrete_step(&t, h, samples);
    let control = discrete_step(&ks, h, samples);
    let metrics = step_metrics(&output, 1.0, 0.0)?;
    let (peak_index, _) =
        output
            .y
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |best, (i, &y)| {
                if y > best.1 { (i, y) } else { best }
            });
    Ok(LinearStep {
        overshoot_percent: metrics.overshoot_percent,
        rise_time: metrics.rise_time,
        settling_time: metrics.settling_time,
        peak_time: output.t.get(peak_index).copied().unwrap_or(0.0),
        peak_abs_control: control.y.iter().fold(0.0f64, |m, u| m.max(u.abs())),
    })
}

/// The discrete controller while unsaturated (u_sat = u) as a system from
/// e to u.
fn unsaturated(controller: &DiscreteController) -> Result<StateSpace, AntiWindupError> {
    controller.validate()?;
    let n = controller.order();
    let bs = &controller.b_saturated;
    let a = &controller.a + bs * &controller.c;
    let b = &controller.b_error + bs * controller.d;
    Ok(StateSpace::new(
        a,
        DMatrix::from_column_slice(n, 1, b.as_slice()),
        DMatrix::from_row_slice(1, n, controller.c.as_slice()),
        DMatrix::from_element(1, 1, controller.d),
        Domain::Discrete { ts: controller.ts },
    )?)
}

/// The design loop's figures (module docs) for the continuous design model
/// `g`, the full-order and reduced continuous controllers, and the
/// discrete controller the PLC runs; each response lasts `duration` s.
pub fn design_loop(
    g: &StateSpace,
    full_order: &StateSpace,
    reduced: &StateSpace,
    discrete: &DiscreteController,
    duration: f64,
) -> Result<DesignLoopReport, AntiWindupError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(AntiWindupError::InvalidOption {
            field: "design loop duration",
            value: duration,
            reason: "must be finite and positive",
        });
    }
    for sys in [g, full_order, reduced] {
        if sys.domain != Domain::Continuous {
            return Err(AntiWindupError::InvalidOption {
                field: "design loop domain",
                value: sys.domain.sample_time().unwrap_or(f64::NAN),
                reason: "G and the controllers must be continuous",
            });
        }
    }
    let ts = discrete.ts;
    let h = ts / SUBSAMPLES as f64;
    let discrete_step = loop_step(
        &unsaturated(discrete)?,
        &g.c2d_tustin(ts, None)?,
        ts,
        duration,
    )?;
    let limit = discrete.u_max.min(-discrete.u_min);
    Ok(DesignLoopReport {
        full_order: loop_step(full_order, g, h, duration)?,
        reduced: loop_step(reduced, g, h, duration)?,
        saturation_onset_step: if discrete_step.peak_abs_control > 0.0 {
            limit / discrete_step.peak_abs_control
        } else {
            f64::INFINITY
        },
        discrete: discrete_step,
        duration,
    })
}

/// What the nonlinear tests and the design loop say about the paper's
/// claims (module docs). Every number is one the run computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// The plain overshoot grows with the step and the anti-windup
    /// controller at least halves it at the largest step.
    PaperClaimsHold {
        smallest_step_mm: f64,
        smallest_plain_overshoot_percent: f64,
        largest_step_mm: f64,
        largest_plain_overshoot_percent: f64,
        largest_anti_windup_overshoot_percent: f64,
    },
    /// The smallest step overshoots without saturation and the linear
    /// design loop overshoots too: not windup.
    LinearDesign {
        smallest_step_mm: f64,
        smallest_plain_overshoot_percent: f64,
        smallest_peak_abs_u: f64,
        design_overshoot_reduced_percent: f64,
        design_overshoot_full_percent: f64,
        design_overshoot_discrete_percent: f64,
        largest_step_mm: f64,
        largest_plain_overshoot_percent: f64,
        largest_anti_windup_overshoot_percent: f64,
        largest_plain_saturated_fraction: f64,
        /// [`DesignLoopReport::saturation_onset_step`].
        design_saturation_onset_mm: f64,
    },
    /// The smallest step overshoots without saturation although the design
    /// loop does not: the plant departs from the design model.
    PlantNonlinearity {
        smallest_step_mm: f64,
        smallest_plain_overshoot_percent: f64,
        smallest_peak_abs_u: f64,
        design_overshoot_reduced_percent: f64,
    },
    /// The tests ran on the identified model of a plant other than the
    /// paper's valve: the paper's claims are about that valve, so none is
    /// judged; the figures say what anti-windup did on this plant's model.
    NotThePapersPlant {
        smallest_step: f64,
        smallest_plain_overshoot_percent: f64,
        largest_step: f64,
        largest_plain_overshoot_percent: f64,
        largest_anti_windup_overshoot_percent: f64,
        largest_plain_saturated_fraction: f64,
    },
    /// The tests ran behind the block's reference prefilter, which the
    /// paper's windup experiment (an unfiltered step) does not have.
    ReferenceFiltered {
        /// τ of the prefilter (s).
        time_constant: f64,
        smallest_step_mm: f64,
        smallest_plain_overshoot_percent: f64,
        largest_step_mm: f64,
        largest_plain_overshoot_percent: f64,
        largest_anti_windup_overshoot_percent: f64,
        largest_plain_saturated_fraction: f64,
    },
    /// Neither the paper's claims nor an unsaturated overshoot at the
    /// smallest step.
    Unexplained {
        plain_overshoot_grows: bool,
        largest_step_mm: f64,
        largest_plain_overshoot_percent: f64,
        largest_anti_windup_overshoot_percent: f64,
    },
}

impl Verdict {
    /// Whether the paper's claims hold on this run.
    pub fn paper_claims_hold(&self) -> bool {
        matches!(self, Verdict::PaperClaimsHold { .. })
    }

    /// Whether the paper's claims were judged at all (only on the embedded
    /// valve).
    pub fn judges_the_paper(&self) -> bool {
        !matches!(
            self,
            Verdict::NotThePapersPlant { .. } | Verdict::ReferenceFiltered { .. }
        )
    }

    /// One paragraph with the numbers filled in.
    pub fn statement(&self) -> String {
        match *self {
            Verdict::PaperClaimsHold {
                smallest_step_mm,
                smallest_plain_overshoot_percent,
                largest_step_mm,
                largest_plain_overshoot_percent,
                largest_anti_windup_overshoot_percent,
            } => format!(
                "The paper's claims hold: without anti-windup the overshoot grows from {smallest_plain_overshoot_percent:.1} % at {smallest_step_mm} mm to {largest_plain_overshoot_percent:.1} % at {largest_step_mm} mm, and the anti-windup controller reduces it to {largest_anti_windup_overshoot_percent:.1} % (at most half)."
            ),
            Verdict::LinearDesign {
                smallest_step_mm,
                smallest_plain_overshoot_percent,
                smallest_peak_abs_u,
                design_overshoot_reduced_percent,
                design_overshoot_full_percent,
                design_overshoot_discrete_percent,
                largest_step_mm,
                largest_plain_overshoot_percent,
                largest_anti_windup_overshoot_percent,
                largest_plain_saturated_fraction,
                design_saturation_onset_mm,
            } => {
                let half = 0.5 * largest_plain_overshoot_percent;
                let floor = if half < smallest_plain_overshoot_percent {
                    format!(
                        " Half of the plain overshoot ({half:.1} %) lies below the {smallest_plain_overshoot_percent:.1} % that the loop overshoots without saturation, so no anti-windup scheme can reach it here."
                    )
                } else {
                    String::new()
                };
                format!(
                    "The overshoot at {smallest_step_mm} mm ({smallest_plain_overshoot_percent:.1} %) occurs with no saturation (peak |u| {smallest_peak_abs_u:.2}) and the linear design loop K·G already overshoots {design_overshoot_reduced_percent:.1} % (reduced controller; {design_overshoot_full_percent:.1} % full order, {design_overshoot_discrete_percent:.1} % discrete): it is the linear design, not windup; anti-windup cannot remove it. The linear loop's u reaches its limit only for steps above {design_saturation_onset_mm:.2} mm. At {largest_step_mm} mm, where u saturates in {:.1} % of the samples, anti-windup changes the overshoot from {largest_plain_overshoot_percent:.1} % to {largest_anti_windup_overshoot_percent:.1} %.{floor}",
                    100.0 * largest_plain_saturated_fraction
                )
            }
            Verdict::PlantNonlinearity {
                smallest_step_mm,
                smallest_plain_overshoot_percent,
                smallest_peak_abs_u,
                design_overshoot_reduced_percent,
            } => format!(
                "The overshoot at {smallest_step_mm} mm ({smallest_plain_overshoot_percent:.1} %) occurs with no saturation (peak |u| {smallest_peak_abs_u:.2}) although the linear design loop K·G overshoots only {design_overshoot_reduced_percent:.1} %: the plant departs from the design model at this amplitude; it is not windup, and anti-windup cannot remove it."
            ),
            Verdict::NotThePapersPlant {
                smallest_step,
                smallest_plain_overshoot_percent,
                largest_step,
                largest_plain_overshoot_percent,
                largest_anti_windup_overshoot_percent,
                largest_plain_saturated_fraction,
            } => format!(
                "No paper claims are judged: the paper's anti-windup claims concern its spool valve, and these tests ran on the identified model of this plant (with the actuator limits). On the model the plain controller overshoots {smallest_plain_overshoot_percent:.1} % at the smallest step ({smallest_step:.4}) and {largest_plain_overshoot_percent:.1} % at the largest ({largest_step:.4}, u saturated in {:.1} % of the samples); with anti-windup {largest_anti_windup_overshoot_percent:.1} %.",
                100.0 * largest_plain_saturated_fraction
            ),
            Verdict::ReferenceFiltered {
                time_constant,
                smallest_step_mm,
                smallest_plain_overshoot_percent,
                largest_step_mm,
                largest_plain_overshoot_percent,
                largest_anti_windup_overshoot_percent,
                largest_plain_saturated_fraction,
            } => format!(
                "No paper claims are judged: the block filters the reference (first-order prefilter, τ = {time_constant} s), and the paper's windup experiment steps an unfiltered reference. Behind the prefilter the plain controller overshoots {smallest_plain_overshoot_percent:.1} % at {smallest_step_mm} mm and {largest_plain_overshoot_percent:.1} % at {largest_step_mm} mm (u saturated in {:.1} % of the samples); with anti-windup {largest_anti_windup_overshoot_percent:.1} %. Set `codegen.prefilter.kind = \"none\"` to judge the paper's claims.",
                100.0 * largest_plain_saturated_fraction
            ),
            Verdict::Unexplained {
                plain_overshoot_grows,
                largest_step_mm,
                largest_plain_overshoot_percent,
                largest_anti_windup_overshoot_percent,
            } => format!(
                "The paper's claims do not hold ({}; at {largest_step_mm} mm anti-windup changes the overshoot from {largest_plain_overshoot_percent:.1} % to {largest_anti_windup_overshoot_percent:.1} %, {}), and the smallest step does not show an unsaturated overshoot that would explain it.",
                if plain_overshoot_grows {
                    "the plain overshoot grows with the step"
                } else {
                    "the plain overshoot does not grow with the step"
                },
                // The same test as `verdict`'s second claim.
                if largest_anti_windup_overshoot_percent <= 0.5 * largest_plain_overshoot_percent {
                    "half or less"
                } else {
                    "not to half or less"
                }
            ),
        }
    }
}

/// The verdict of the module docs from the nonlinear tests and the design
/// loop.
pub fn verdict(
    evaluation: &EvaluationReport,
    design: &DesignLoopReport,
) -> Result<Verdict, AntiWindupError> {
    verdict_behind_prefilter(evaluation, design, None)
}

/// [`verdict`] for tests that ran behind a reference prefilter of time
/// constant `prefilter` (s): the paper's claims are then not judged.
pub fn verdict_behind_prefilter(
    evaluation: &EvaluationReport,
    design: &DesignLoopReport,
    prefilter: Option<f64>,
) -> Result<Verdict, AntiWindupError> {
    let mut steps: Vec<_> = evaluation.steps.iter().collect();
    steps.sort_by(|a, b| a.amplitude_mm.abs().total_cmp(&b.amplitude_mm.abs()));
    let (Some(smallest), Some(largest)) = (steps.first(), steps.last()) else {
        return Err(AntiWindupError::InvalidOption {
            field: "step_amplitudes_mm",
            value: 0.0,
            reason: "needs at least one amplitude",
        });
    };
    let plain = |s: &super::StepComparison| s.plain.figures.overshoot_percent;
    if let (Some(time_constant), true) = (prefilter, evaluation.plant.is_embedded_valve()) {
        return Ok(Verdict::ReferenceFiltered {
            time_constant,
            smallest_step_mm: smallest.amplitude_mm,
            smallest_plain_overshoot_percent: plain(smallest),
            largest_step_mm: largest.amplitude_mm,
            largest_plain_overshoot_percent: plain(largest),
            largest_anti_windup_overshoot_percent: largest.anti_windup.figures.overshoot_percent,
            largest_plain_saturated_fraction: largest.plain.saturated_fraction,
        });
    }
    if !evaluation.plant.is_embedded_valve() {
        return Ok(Verdict::NotThePapersPlant {
            smallest_step: smallest.amplitude_mm,
            smallest_plain_overshoot_percent: plain(smallest),
            largest_step: largest.amplitude_mm,
            largest_plain_overshoot_percent: plain(largest),
            largest_anti_windup_overshoot_percent: largest.anti_windup.figures.overshoot_percent,
            largest_plain_saturated_fraction: largest.plain.saturated_fraction,
        });
    }
    let grows = steps.windows(2).all(|w| plain(w[1]) >= plain(w[0]));
    let largest_plain = plain(largest);
    let largest_aw = largest.anti_windup.figures.overshoot_percent;
    if grows && largest_aw <= 0.5 * largest_plain {
        return Ok(Verdict::PaperClaimsHold {
            smallest_step_mm: smallest.amplitude_mm,
            smallest_plain_overshoot_percent: plain(smallest),
            largest_step_mm: largest.amplitude_mm,
            largest_plain_overshoot_percent: largest_plain,
            largest_anti_windup_overshoot_percent: largest_aw,
        });
    }
    let unsaturated_overshoot = smallest.plain.saturated_fraction == 0.0
        && plain(smallest) >= SIGNIFICANT_OVERSHOOT_PERCENT;
    if !unsaturated_overshoot {
        return Ok(Verdict::Unexplained {
            plain_overshoot_grows: grows,
            largest_step_mm: largest.amplitude_mm,
            largest_plain_overshoot_percent: largest_plain,
            largest_anti_windup_overshoot_percent: largest_aw,
        });
    }
    if design.reduced.overshoot_percent >= SIGNIFICANT_OVERSHOOT_PERCENT {
        Ok(Verdict::LinearDesign {
            smallest_step_mm: smallest.amplitude_mm,
            smallest_plain_overshoot_percent: plain(smallest),
            smallest_peak_abs_u: smallest.plain.peak_abs_u,
            design_overshoot_reduced_percent: design.reduced.overshoot_percent,
            design_overshoot_full_percent: design.full_order.overshoot_percent,
            design_overshoot_discrete_percent: design.discrete.overshoot_percent,
            largest_step_mm: largest.amplitude_mm,
            largest_plain_overshoot_percent: largest_plain,
            largest_anti_windup_overshoot_percent: largest_aw,
            largest_plain_saturated_fraction: largest.plain.saturated_fraction,
            design_saturation_onset_mm: design.saturation_onset_step,
        })
    } else {
        Ok(Verdict::PlantNonlinearity {
            smallest_step_mm: smallest.amplitude_mm,
            smallest_plain_overshoot_percent: plain(smallest),
            smallest_peak_abs_u: smallest.plain.peak_abs_u,
            design_overshoot_reduced_percent: design.reduced.overshoot_percent,
        })
    }
}

#[cfg(test)]
mod tests;
