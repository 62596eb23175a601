//! The multiplicative uncertainty bound of the paper's eq. (7) and the
//! checks that a rational weight W_M covers it. The fit of W_M to the bound
//! is in `fit` ([`fit_weight`]); the uncertain model that puts G, the bound
//! and W_M together for synthesis in `model` ([`uncertainty_model`]).
//!
//! Following the paper's Theorem 1 (input multiplicative uncertainty
//! G(1 + W_MΔ), |Δ| ≤ 1), the bound at each grid frequency is
//!
//! ```text
//! ℓ(ω) = k·σ_|G|(ω)/|G(e^{jωTs})|,     k = `sigma_multiple` (the paper: 3),
//! ```
//!
//! with σ_|G| from the delta method ([`super::frequency`]). A weight covers
//! the bound when |W_M(e^{jωTs})| ≥ ℓ(ω) at every grid frequency; a fit that
//! dips below is scaled up by s = max(1, max_ω ℓ/|W_M|), and the report
//! gives the raw fit's worst ratio below (min |W|/ℓ before scaling) and the
//! final weight's worst ratio above (max |W|/ℓ, the conservatism).
//!
//! A discrete W_M is fitted in continuous time on the Tustin-warped grid
//! ω_c = (2/Ts)·tan(ωTs/2) and mapped back by the Tustin transform, which
//! preserves magnitudes point for point: |W_c(jω_c)| = |W_d(e^{jωTs})|
//! (\[Oppenheim10\] §7.2.2). The Nyquist frequency maps to ω_c = ∞.
//!
//! # References
//! - The paper (Kralev, Mitov, Slavov 2021), eqs. (7)–(8) and Theorem 1.
//! - \[Oppenheim10\] A. V. Oppenheim, R. W. Schafer, *Discrete-Time Signal Processing*, 3rd ed., §7.2.2.
//! - \[NP87\] W. K. Newey, J. L. Powell, "Asymmetric least squares estimation
//!   and testing", Econometrica 55(4), 1987.

use serde::{Deserialize, Serialize};

use super::frequency::{self, Part, UncertainResponse};
use super::options::UncertaintyOptions;
use super::{IdentError, IdentifiedModel};
use crate::lti::TransferFunction;
use crate::lti::magnitude_fit::{self, EnvelopeFit, MagnitudeFit, MagnitudeFitOptions};

mod fit;
mod model;

pub use fit::{EnvelopeStep, WeightFit, WeightFitStage, fit_weight};
pub use model::{ModelEvidence, UncertainModel, uncertainty_model, uncertainty_model_with};

/// A fitter of a stable, minimum-phase, continuous-time rational function of
/// the given (numerator, denominator) orders to magnitude data |W(jω)| ≈ m(ω).
/// [`SharedMagnitudeFit`] is the shared kernel [`crate::lti::magnitude_fit`];
/// ident carries no fitter of its own. The trait lets a caller (or a test)
/// supply another.
pub trait MagnitudeFitter {
    /// Fits on `omegas` (rad/s, positive, finite, increasing) to `magnitudes`
    /// (positive), minimizing Σ_k w_k (ln|W(jω_k)| − ln m_k)² with the
    /// non-negative `weights` w_k.
    fn fit(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        weights: &[f64],
        orders: (usize, usize),
    ) -> Result<MagnitudeFit, String>;

    /// The least conservative fit on or above the data: it minimizes the
    /// weighted mean of ln(|W(jω_k)|/m_k) subject to |W(jω_k)| ≥ m_k. A
    /// fitter without such a solver returns its plain fit, which the
    /// caller's exact cover scale then lifts onto the data.
    fn fit_envelope(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        weights: &[f64],
        orders: (usize, usize),
    ) -> Result<EnvelopeFit, String> {
        let fit = self.fit(omegas, magnitudes, weights, orders)?;
        Ok(EnvelopeFit {
            envelope: fit.clone(),
            least_squares: fit,
            starts: Vec::new(),
        })
    }
}

/// The shared magnitude-fit kernel ([`crate::lti::magnitude_fit`]: a rational
/// fit of |W|² in ω², spectral factorization, refinement of the log error).
/// It is biproper, so it takes equal numerator and denominator orders.
#[derive(Debug, Clone, Copy, Default)]
pub struct SharedMagnitudeFit;

/// The damping-ratio floor of W_M's complex poles and zeros. A bound with a
/// narrow peak (an identified resonance whose σ is large) otherwise pulls a
/// pole pair of the fit onto the imaginary axis: with the default
/// experiment's chirp ending at 20 Hz the fit had ζ ≈ 1e-11, and the
/// generalized plant then failed the H∞ stabilizability test on that mode.
/// ζ ≥ 0.01 keeps the mode at Re λ ≤ −0.01|λ|, far from the axis in every
/// Riccati equation, while a peak of relative width 2ζ = 2 % is still
/// comparable to the grid spacing (400 points over three decades: 1.7 %).
const WEIGHT_MIN_DAMPING: f64 = 0.01;

impl SharedMagnitudeFit {
    fn options(weights: &[f64], orders: (usize, usize)) -> Result<MagnitudeFitOptions, String> {
        if orders.0 != orders.1 {
            return Err(format!(
                "the shared kernel fits biproper weights (equal orders); orders {orders:?} were asked for"
            ));
        }
        Ok(MagnitudeFitOptions::new(orders.1)
            .with_min_damping(WEIGHT_MIN_DAMPING)
            .with_weights(weights.to_vec()))
    }
}

impl MagnitudeFitter for SharedMagnitudeFit {
    fn fit(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        weights: &[f64],
        orders: (usize, usize),
    ) -> Result<MagnitudeFit, String> {
        let options = Self::options(weights, orders)?;
        magnitude_fit::fit_minimum_phase_magnitude(omegas, magnitudes, &options)
            .map_err(|e| e.to_string())
    }

    fn fit_envelope(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        weights: &[f64],
        orders: (usize, usize),
    ) -> Result<EnvelopeFit, String> {
        let options = Self::options(weights, orders)?;
        magnitude_fit::fit_minimum_phase_envelope(omegas, magnitudes, &options)
            .map_err(|e| e.to_string())
    }
}

/// ℓ(ω) = `sigma_multiple`·σ_|G|/|G| on the response's grid.
pub fn multiplicative_bound(
    response: &UncertainResponse,
    sigma_multiple: f64,
) -> Result<Vec<f64>, IdentError> {
    if !(sigma_multiple.is_finite() && sigma_multiple > 0.0) {
        return Err(IdentError::BadOption {
            name: "uncertainty.sigma_multiple",
            reason: format!("must be finite and positive, got {sigma_multiple}"),
        });
    }
    response
        .omegas
        .iter()
        .zip(response.magnitude.iter().zip(&response.sigma_magnitude))
        .map(|(&omega, (&m, &s))| {
            let bound = sigma_multiple * s / m;
            if bound.is_finite() {
                Ok(bound)
            } else {
                Err(IdentError::ZeroGain { omega })
            }
        })
        .collect()
}

/// How a weight's magnitude relates to the bound on the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cover {
    /// The exact cover scale s = max_ω ℓ/|W_raw| that the fitted weight was
    /// multiplied by: above 1 it lifts a fit that dips below the bound, below
    /// 1 it lowers one that lies above it everywhere, so that the final
    /// weight touches the bound at one grid point at least.
    pub scale_applied: f64,
    /// min_ω |W|/ℓ of the fit before scaling (< 1 where it dipped below).
    pub worst_under_bound: f64,
    /// Frequency (rad/s) of that worst dip.
    pub worst_under_omega: f64,
    /// max_ω |W|/ℓ of the final weight (≥ 1: how conservative it is).
    pub worst_over_bound: f64,
    /// Frequency (rad/s) of the largest excess.
    pub worst_over_omega: f64,
    /// Median over the grid of 20·log₁₀(|W|/ℓ) of the final weight (dB ≥ 0).
    pub median_over_bound_db: f64,
    /// Mean over the grid of 20·log₁₀(|W|/ℓ) of the final weight (dB ≥ 0);
    /// on the log-spaced grid, the area between the two curves of a Bode
    /// plot per decade.
    pub mean_over_bound_db: f64,
}

/// The exact scale that makes `fitted` (|W| on `omegas`) cover `bound` and
/// touch it, and the worst ratios before and after.
pub fn cover(omegas: &[f64], bound: &[f64], fitted: &[f64]) -> Result<Cover, IdentError> {
    let ratios = ratios(omegas, bound, fitted)?;
    let (worst_under_omega, worst_under_bound) = ratios.iter().copied().fold(
        (0.0, f64::INFINITY),
        |best, (w, r)| if r < best.1 { (w, r) } else { best },
    );
    let scale_applied = 1.0 / worst_under_bound;
    Ok(excess(
        &ratios,
        scale_applied,
        worst_under_bound,
        worst_under_omega,
    ))
}

/// (ω, |W|/ℓ) on the grid, checked finite and positive.
fn ratios(omegas: &[f64], bound: &[f64], fitted: &[f64]) -> Result<Vec<(f64, f64)>, IdentError> {
    let ratios: Vec<(f64, f64)> = omegas
        .iter()
        .zip(bound.iter().zip(fitted))
        .map(|(&w, (&l, &f))| (w, f / l))
        .collect();
    if ratios.is_empty() || ratios.iter().any(|(_, r)| !r.is_finite() || *r <= 0.0) {
        return Err(IdentError::WeightDoesNotCover {
            reason:
                "the fitted weight or the bound is zero, infinite or undefined at a grid frequency"
                    .to_string(),
        });
    }
    Ok(ratios)
}

/// The cover of the ratios times `scale` (≥ 1 everywhere), with the raw
/// fit's worst dip as given.
fn excess(
    ratios: &[(f64, f64)],
    scale_applied: f64,
    worst_under_bound: f64,
    worst_under_omega: f64,
) -> Cover {
    let (worst_over_omega, largest) =
        ratios.iter().copied().fold(
            (0.0, 0.0),
            |best, (w, r)| if r > best.1 { (w, r) } else { best },
        );
    // The final ratios are r·s ≥ 1; in dB, clamped at 0 against round-off.
    let mut over_db: Vec<f64> = ratios
        .iter()
        .map(|(_, r)| (20.0 * (r * scale_applied).log10()).max(0.0))
        .collect();
    let mean_over_bound_db = over_db.iter().sum::<f64>() / over_db.len() as f64;
    over_db.sort_by(f64::total_cmp);
    let middle = over_db.len() / 2;
    let median_over_bound_db = if over_db.len() % 2 == 1 {
        over_db[middle]
    } else {
        0.5 * (over_db[middle - 1] + over_db[middle])
    };
    Cover {
        scale_applied,
        worst_under_bound,
        worst_under_omega,
        worst_over_bound: largest * scale_applied,
        worst_over_omega,
        median_over_bound_db,
        mean_over_bound_db,
    }
}

/// The frequency-domain uncertainty of an identified plant on a grid up to
/// the Nyquist frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrequencyUncertainty {
    /// G = B/F as a discrete transfer function.
    pub g: TransferFunction,
    /// |G|, arg G and their delta-method standard deviations on the grid.
    pub response: UncertainResponse,
    /// The number of standard deviations k in the bound.
    pub sigma_multiple: f64,
    /// ℓ(ω) = k·σ_|G|/|G|.
    pub bound: Vec<f64>,
}

/// |G(e^{jωTs})|, σ_|G| and the bound ℓ = k·σ_|G|/|G| on the log grid of
/// `options` (from `lowest_fraction_of_nyquist`·π/Ts to π/Ts).
pub fn frequency_uncertainty(
    model: &IdentifiedModel,
    options: &UncertaintyOptions,
) -> Result<FrequencyUncertainty, IdentError> {
    if options.grid_points < 2 {
        return Err(IdentError::BadOption {
            name: "uncertainty.grid_points",
            reason: format!(
                "at least 2 grid points are needed, got {}",
                options.grid_points
            ),
        });
    }
    let lowest = options.lowest_fraction_of_nyquist;
    if !(lowest.is_finite() && lowest > 0.0 && lowest < 1.0) {
        return Err(IdentError::BadOption {
            name: "uncertainty.lowest_fraction_of_nyquist",
            reason: format!("must lie strictly between 0 and 1, got {lowest}"),
        });
    }
    let omegas = frequency::nyquist_grid(model.ts, options.grid_points, lowest);
    let response = frequency::uncertain_response(
        &model.bj,
        &model.covariance,
        Part::Plant,
        &omegas,
        model.ts,
    )?;
    let bound = multiplicative_bound(&response, options.sigma_multiple)?;
    Ok(FrequencyUncertainty {
        g: model.plant_tf()?,
        response,
        sigma_multiple: options.sigma_multiple,
        bound,
    })
}

/// The Tustin pre-warp ω_c = (2/Ts)·tan(ωTs/2) (∞ at the Nyquist frequency).
pub fn tustin_warp(omega: f64, ts: f64) -> f64 {
    2.0 / ts * (0.5 * omega * ts).tan()
}

#[cfg(test)]
mod tests;
