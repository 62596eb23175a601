//! The fit of a rational W_M to the multiplicative bound ℓ: on the
//! Tustin-warped grid, mapped back by Tustin, checked stable and minimum
//! phase, and scaled exactly to cover ℓ (the paper's eq. (7) and
//! Theorem 1; warping, \[Oppenheim10\] §7.2.2).
//!
//! The default method (`envelope`) asks for what the cover figures
//! measure: among the W_M of the given orders with |W_M| ≥ ℓ on the grid,
//! the one with the least mean excess in dB (the area between the two
//! curves of a Bode plot, per decade), found by the shared kernel's
//! envelope search ([`crate::lti::magnitude_fit::fit_minimum_phase_envelope`]:
//! a log-barrier method on that constrained problem from the least-squares
//! fits and from a resonant start on the bound's sharpest peak). Earlier
//! rounds approximated it by asymmetric least squares (expectile
//! reweighting, \[NP87\]): 25 fits from scratch whose results jumped between
//! local optima, 1.3–3 s for the default 7/7 fit on 400 points against
//! tens of milliseconds now, and a larger excess on the default bound
//! (1.57 dB against 1.36 dB). `least_squares` is one plain fit of ln|W| to
//! ln ℓ and the cover scale, kept for comparison.
//!
//! # References
//! - The paper (Kralev, Mitov, Slavov 2021), eqs. (7)–(8) and Theorem 1.
//! - \[Oppenheim10\] A. V. Oppenheim, R. W. Schafer, *Discrete-Time Signal Processing*, 3rd ed., §7.2.2.
//! - \[NP87\] W. K. Newey, J. L. Powell, "Asymmetric least squares estimation
//!   and testing", Econometrica 55(4), 1987.

use serde::{Deserialize, Serialize};

use super::{Cover, MagnitudeFitter, cover, excess, ratios, tustin_warp};
use crate::ident::IdentError;
use crate::ident::options::WeightFitMethod;
use crate::lti::magnitude_fit::{EnvelopeStart, MagnitudeFit};
use crate::lti::{Domain, StateSpace, TransferFunction};

/// One fit of the W_M search and how it covers the bound after its exact
/// scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeStep {
    /// Which fit.
    pub fit: WeightFitStage,
    /// The cover of this fit.
    pub cover: Cover,
}

/// The fits of the W_M search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightFitStage {
    /// The plain least-squares fit of ln|W| to ln ℓ.
    LeastSquares,
    /// The envelope search's result.
    Envelope,
}

/// A discrete weight W_M(z) that covers a bound on a grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WeightFit {
    /// W_M(z), stable and minimum phase, scaled to cover the bound.
    pub w_m: TransferFunction,
    /// |W_M(e^{jωTs})| on the grid.
    pub magnitude: Vec<f64>,
    /// How W_M relates to the bound.
    pub cover: Cover,
    /// Every fit made, in order: the plain least-squares one, then (method
    /// `envelope`) the envelope.
    pub steps: Vec<EnvelopeStep>,
    /// The starts of the envelope search and what each reached (empty for
    /// `least_squares`, or a fitter without an envelope search).
    pub envelope_starts: Vec<EnvelopeStart>,
}

/// One raw (unscaled) fit mapped to discrete time.
struct RawWeight {
    tf: TransferFunction,
    cover: Cover,
}

/// The data of a weight fit on the Tustin-warped grid.
struct WarpedSamples {
    omegas: Vec<f64>,
    bound: Vec<f64>,
}

/// Fits W_M of `orders` to `bound` on `omegas` (rad/s, increasing, up to
/// π/Ts) with `fitter` on the Tustin-warped grid, maps it back by Tustin,
/// checks that it is stable and minimum phase, and multiplies it by the
/// exact cover scale so that it lies on or above the bound at every grid
/// point and touches it (module doc). The Nyquist point itself (ω_c = ∞)
/// enters the fit as a sample a decade above the highest warped frequency
/// (`NYQUIST_STAND_IN_FACTOR`, which states the accuracy that gives).
///
/// With [`WeightFitMethod::Envelope`] the envelope search's result is
/// kept unless the plain least-squares fit covers the bound with a smaller
/// mean excess after its exact scale (which only the Nyquist stand-in can
/// allow), so W_M is never more conservative than the plain fit.
pub fn fit_weight(
    omegas: &[f64],
    bound: &[f64],
    ts: f64,
    orders: (usize, usize),
    method: WeightFitMethod,
    fitter: &dyn MagnitudeFitter,
) -> Result<WeightFit, IdentError> {
    if orders.0 > orders.1 {
        return Err(IdentError::BadOption {
            name: "uncertainty.weight_orders",
            reason: format!(
                "numerator order {} above denominator order {}: W_M would be improper",
                orders.0, orders.1
            ),
        });
    }
    if omegas.len() != bound.len() {
        return Err(IdentError::WeightDoesNotCover {
            reason: format!(
                "{} grid frequencies but {} bound values",
                omegas.len(),
                bound.len()
            ),
        });
    }
    let samples = warped_samples(omegas, bound, ts);
    let unit = vec![1.0; samples.omegas.len()];
    let failed = |reason: String| IdentError::WeightDoesNotCover {
        reason: format!("the magnitude fit failed: {reason}"),
    };
    let (least_squares, envelope) = match method {
        WeightFitMethod::LeastSquares => (
            fitter
                .fit(&samples.omegas, &samples.bound, &unit, orders)
                .map_err(failed)?,
            None,
        ),
        WeightFitMethod::Envelope => {
            let fit = fitter
                .fit_envelope(&samples.omegas, &samples.bound, &unit, orders)
                .map_err(failed)?;
            (fit.least_squares, Some((fit.envelope, fit.starts)))
        }
    };
    let raw = |continuous: &MagnitudeFit| -> Result<RawWeight, IdentError> {
        let tf = discrete_weight(&continuous.tf, ts)?;
        let magnitude: Vec<f64> = tf.freq_response(omegas).iter().map(|g| g.norm()).collect();
        let cover = cover(omegas, bound, &magnitude)?;
        Ok(RawWeight { tf, cover })
    };
    let mut best = raw(&least_squares)?;
    let mut steps = vec![EnvelopeStep {
        fit: WeightFitStage::LeastSquares,
        cover: best.cover,
    }];
    let mut envelope_starts = Vec::new();
    if let Some((envelope, starts)) = envelope {
        let fit = raw(&envelope)?;
        steps.push(EnvelopeStep {
            fit: WeightFitStage::Envelope,
            cover: fit.cover,
        });
        if fit.cover.mean_over_bound_db < best.cover.mean_over_bound_db {
            best = fit;
        }
        envelope_starts = starts;
    }
    // W_M = s·W_raw, its magnitude evaluated from W_M itself, as every later
    // stage evaluates it. Scaling the numerator re-rounds its coefficients,
    // and where roots cluster near z = 1 the polynomial's cancellation turns
    // that into a relative change of up to 1e-7 at low frequency; an
    // envelope touches ℓ at many points, so where the evaluation dips below
    // ℓ, s rises by the shortfall.
    let mut scale = best.cover.scale_applied;
    for _ in 0..COVER_ROUNDS {
        let w_m = TransferFunction::new(
            best.tf.num.iter().map(|c| c * scale).collect(),
            best.tf.den.clone(),
            best.tf.domain,
        )?;
        let magnitude: Vec<f64> = w_m.freq_response(omegas).iter().map(|g| g.norm()).collect();
        let ratios = ratios(omegas, bound, &magnitude)?;
        let lowest = ratios.iter().map(|(_, r)| *r).fold(f64::INFINITY, f64::min);
        if lowest >= 1.0 {
            let cover = Cover {
                scale_applied: scale,
                ..excess(
                    &ratios,
                    1.0,
                    best.cover.worst_under_bound,
                    best.cover.worst_under_omega,
                )
            };
            return Ok(WeightFit {
                w_m,
                magnitude,
                cover,
                steps,
                envelope_starts,
            });
        }
        scale /= lowest;
    }
    Err(IdentError::WeightDoesNotCover {
        reason: format!(
            "rounding in the evaluation of W_M left it below the bound after {COVER_ROUNDS} corrections of its scale"
        ),
    })
}

/// Corrections of the cover scale for rounding ([`fit_weight`]); one is
/// the most seen.
const COVER_ROUNDS: usize = 4;

/// Where the Nyquist point (ω_c = ∞) enters the continuous fit: this factor
/// above the highest warped frequency below Nyquist.
///
/// The kernel takes finite frequencies only and has no constraint on the
/// high-frequency gain, so the Nyquist sample stands in at a finite ω_s. Its
/// target |W_c(∞)| then differs from what a rational W_c takes at ω_s by the
/// factor ρ = |W_c(∞)|/|W_c(jω_s)| = Π_j √(1 + p_j²/ω_s²)/Π_i √(1 + z_i²/ω_s²)
/// (poles p_j, zeros z_i by modulus), and the fit at Nyquist is exact only
/// to within ρ (ρ < 1 + ½Σ_j p_j²/ω_s²: 1 + 1.3e-3 for a pole at half the
/// highest warped frequency). The error cannot break the cover: the cover scale is taken from the true discrete magnitude at
/// Nyquist, so W_M covers ℓ there whatever the stand-in; at worst it is
/// conservative by ρ at that one point. A stand-in farther out shrinks ρ
/// quadratically but leaves the fit free over more decades above the data,
/// where it may put roots that Tustin maps next to z = −1: with 10³ the
/// default experiment's D–K γ rose from 0.47 to 1.27 (peak μ 0.40 to 0.44).
pub(super) const NYQUIST_STAND_IN_FACTOR: f64 = 10.0;

/// The grid below Nyquist warped by Tustin, with the Nyquist point (ω_c = ∞,
/// where W_c is its high-frequency gain) standing in at
/// [`NYQUIST_STAND_IN_FACTOR`] times the highest warped frequency, so that
/// |W_M(−1)| is fitted rather than left to the extrapolation.
fn warped_samples(omegas: &[f64], bound: &[f64], ts: f64) -> WarpedSamples {
    let nyquist = std::f64::consts::PI / ts;
    let below = |w: f64| w < nyquist * (1.0 - 1e-9);
    let mut samples = WarpedSamples {
        omegas: Vec::with_capacity(omegas.len()),
        bound: Vec::with_capacity(omegas.len()),
    };
    for (&w, &l) in omegas.iter().zip(bound) {
        if below(w) {
            samples.omegas.push(tustin_warp(w, ts));
            samples.bound.push(l);
        }
    }
    if let (Some(&last), Some(k)) = (
        samples.omegas.last(),
        omegas.iter().position(|&w| !below(w)),
    ) {
        samples.omegas.push(NYQUIST_STAND_IN_FACTOR * last);
        samples.bound.push(bound[k]);
    }
    samples
}

/// W_M(z) from the continuous fit by Tustin, checked stable and minimum phase.
fn discrete_weight(continuous: &TransferFunction, ts: f64) -> Result<TransferFunction, IdentError> {
    if continuous.domain != Domain::Continuous {
        return Err(IdentError::WeightDoesNotCover {
            reason: "the magnitude fit returned a discrete function".to_string(),
        });
    }
    let raw = StateSpace::from_transfer_function(continuous)?
        .c2d_tustin(ts, None)?
        .to_transfer_function()?;
    for (what, roots) in [("pole", raw.poles()?), ("zero", raw.zeros()?)] {
        if let Some(r) = roots.iter().find(|r| r.norm() >= 1.0) {
            return Err(IdentError::WeightDoesNotCover {
                reason: format!(
                    "W_M must be stable and minimum phase, but it has a {what} at {r} (|z| = {:.6})",
                    r.norm()
                ),
            });
        }
    }
    Ok(raw)
}
