//! Stable, minimum-phase, biproper rational fits of a magnitude response.
//!
//! Given ω_k > 0 (rad/s), m_k > 0 and weights w_k ≥ 0, find
//! W(s) = N(s)/D(s) with deg N = deg D = n, all poles and zeros in the open
//! left half plane and W(0) > 0, that minimizes
//!
//! ```text
//! Σ_k w_k (ln|W(jω_k)| − ln m_k)².
//! ```
//!
//! and, for an upper envelope ([`fit_minimum_phase_envelope`]), the W of
//! that form that minimizes
//!
//! ```text
//! Σ_k w_k (ln|W(jω_k)| − ln m_k)   subject to |W(jω_k)| ≥ m_k for every k with w_k > 0,
//! ```
//!
//! the least conservative cover of the data.
//!
//! The kernel knows nothing of μ or identification; D-scale fitting and the
//! uncertainty weight W_M both use it.
//!
//! # Method
//!
//! 1. **Magnitude squared as a rational function of λ = ω².** For real W,
//!    |W(jω)|² = W(jω)W(−jω) = R(λ) is a real rational function of type
//!    (n, n) in λ. Its poles ρ_j and zeros ζ_i give those of W by spectral
//!    factorization (\[Youla61\]): with λ = −s², W(s)W(−s) = c Π(s² + ζ_i) /
//!    Π(s² + ρ_j), and keeping from each pair ±√(−ρ), ±√(−ζ) the root in the
//!    left half plane gives the unique stable, minimum-phase factor.
//! 2. **Poles by relaxed vector fitting** (\[GS99\], \[Gus06\]) on f_k = m_k²:
//!    with trial poles ρ_j and the partial-fraction basis φ_j = 1/(λ − ρ_j)
//!    (real pairs for complex ρ), solve the linear least-squares problem
//!    (c₀ + Σ c_j φ_j(λ_k)) − f_k (d₀ + Σ d_j φ_j(λ_k)) ≈ 0 with each row
//!    divided by f_k (relative terms, ≈ twice the log error), under the
//!    relaxation Σ_k (d₀ + Σ d_j φ_j(λ_k)) = Σ_k 1; the zeros of
//!    σ = d₀ + Σ d_j φ_j are the next poles. This is the
//!    Sanathanan–Koerner iteration \[SK63\] on the linearized problem with
//!    the previous denominator divided out by the choice of basis. Partial
//!    fractions, not a polynomial basis: over 1e-3..1e4 rad/s λ spans 14
//!    decades, where any polynomial basis (monomial, or Chebyshev after a
//!    bilinear map) loses the relative accuracy of the small values of R.
//!    Poles on the positive real λ axis (poles of W on the imaginary axis)
//!    are reflected. Each run keeps the best poles it met, judged by the
//!    relative error of the residue fit they allow.
//! 3. **Zeros as the poles of the reciprocal**: the zeros of R are the poles
//!    of 1/R, found by the same vector fitting on 1/f_k. Computing them as
//!    roots of the fitted partial fractions instead fails for steep
//!    roll-offs, where R is a cancellation of residues many orders larger
//!    than itself; σ, in contrast, tends to 1, and its zeros are
//!    well-conditioned.
//! 4. **Several starts**: vector fitting on magnitude data may wander
//!    between configurations, and partial fractions in λ represent a
//!    function that is far smaller at low frequency than at λ → ∞ only by
//!    cancellation (those in 1/λ, the mirror case). So poles and zeros are
//!    each fitted from real and from complex starting poles, in λ and in
//!    1/λ, and the two best of each go on to step 5.
//! 5. **Refinement** on the criterion itself, for every pairing of candidate
//!    poles and zeros, the best result kept: Levenberg–Marquardt (\[Mar63\])
//!    on Σ_k w_k (ln|W(jω_k)| − ln m_k)², with W written as
//!    K Π(s + a)·Π(s² + b s + c) over the factors found, each a, b, c > 0
//!    held as its logarithm, so every iterate stays stable and
//!    minimum-phase (a quadratic factor may turn from a complex pair into
//!    two real roots). The errors reported are those of the final W.
//! 6. **Envelope** (only [`fit_minimum_phase_envelope`]): the constrained
//!    problem above over the same factored W by a log-barrier method with
//!    Newton steps on the exact Hessian (`envelope.rs`), from each refined
//!    candidate of step 5 and from the best one with a resonant section
//!    where it falls furthest below the data; the paths are compared
//!    after a few centerings and the best two followed to the end.
//!
//! Exact magnitudes of a rational W of order ≤ 7 spanning up to nine
//! decades are recovered to better than 1e-6 in log magnitude, typically
//! 1e-10 (the tests);
//! beyond that the result stays valid but loses accuracy (about 1e-2 at 16
//! decades), and `max_log_error` says so.
//!
//! Roots (the zeros of σ) are the eigenvalues of the real matrix A − B C/D
//! of the partial-fraction realization, computed by
//! [`crate::linalg::eigenvalues`] after a diagonal balancing, then polished
//! by Newton's method on the partial fractions, which keeps roots many
//! decades apart accurate relative to their own size.
//!
//! # Layout
//! - this file: the problems (options, results, errors, input checks, the
//!   samples in the variables of the fit) and the drivers that chain the
//!   steps;
//! - `model.rs`: the model, the factored W = K Π(s + a)·Π(s² + b s + c)
//!   over log-parameters: its log magnitude with gradient and curvature,
//!   its parameter bounds, its roots and polynomials;
//! - `vector_fitting.rs`: the start, steps 1–4 (poles and zeros of |W|² by
//!   relaxed vector fitting in λ = ω², spectral factorization);
//! - `refine.rs`: the least-squares solver, step 5 (Levenberg–Marquardt on
//!   the log-magnitude criterion);
//! - `envelope.rs`: the envelope solver and its search, step 6 (log-barrier
//!   method; the resonant start).
//!
//! # References
//! - \[GS99\] B. Gustavsen, A. Semlyen, "Rational approximation of frequency
//!   domain responses by vector fitting", IEEE Trans. Power Delivery 14(3),
//!   1999.
//! - \[Gus06\] B. Gustavsen, "Improving the pole relocating properties of
//!   vector fitting", IEEE Trans. Power Delivery 21(3), 2006.
//! - \[SK63\] C. K. Sanathanan, J. Koerner, "Transfer function synthesis as a
//!   ratio of two complex polynomials", IEEE TAC 8(1), 1963.
//! - \[Youla61\] D. C. Youla, "On the factorization of rational matrices",
//!   IRE Trans. Information Theory 7(3), 1961.
//! - \[Mar63\] D. W. Marquardt, "An algorithm for least-squares estimation of
//!   nonlinear parameters", J. SIAM 11(2), 1963.
//! - \[BV04\] S. Boyd, L. Vandenberghe, *Convex Optimization*, Cambridge
//!   University Press, 2004 (§11.3: the barrier method).
//! - \[BDGPS\] G. Balas, J. Doyle, K. Glover, A. Packard, R. Smith, *μ-Analysis
//!   and Synthesis Toolbox*, MathWorks (`fitmag`, `musynfit`): the same task
//!   by a different method.

mod envelope;
mod model;
mod refine;
mod vector_fitting;

use serde::{Deserialize, Serialize};

use super::{Complex64, Domain, LtiError, TransferFunction};
use model::{Factored, factored_magnitude, real_polynomial};
use vector_fitting::candidate_roots;

/// The highest order [`fit_minimum_phase_magnitude`] accepts.
pub const MAX_MAGNITUDE_FIT_ORDER: usize = 24;

/// Default number of pole-relocation iterations (for the poles, and again
/// for the zeros).
pub const DEFAULT_RELOCATION_ITERATIONS: usize = 40;

/// What to fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MagnitudeFitOptions {
    /// n: the degree of both numerator and denominator (0 fits a constant).
    pub order: usize,
    /// Non-negative weights of the squared log errors, one per sample (None:
    /// all 1). Samples with weight 0 are ignored.
    pub weights: Option<Vec<f64>>,
    /// Pole-relocation iterations at most (for the poles, and again for the
    /// zeros).
    pub relocation_iterations: usize,
    /// Smallest damping ratio ζ = −Re r/|r| of a complex pole or zero pair
    /// (0: no limit). A fit to a bound with a narrow peak otherwise drives a
    /// pair towards the imaginary axis; such a W is stable only nominally
    /// and makes any Riccati equation built on it ill-posed, so weights for
    /// synthesis set a floor here.
    #[serde(default)]
    pub min_damping: f64,
}

impl MagnitudeFitOptions {
    /// Order n, unit weights, [`DEFAULT_RELOCATION_ITERATIONS`].
    pub fn new(order: usize) -> Self {
        MagnitudeFitOptions {
            order,
            weights: None,
            relocation_iterations: DEFAULT_RELOCATION_ITERATIONS,
            min_damping: 0.0,
        }
    }

    /// The same options with a floor ζ_min on the damping ratio of complex
    /// poles and zeros.
    pub fn with_min_damping(mut self, min_damping: f64) -> Self {
        self.min_damping = min_damping;
        self
    }

    /// The same options with per-sample weights.
    pub fn with_weights(mut self, weights: Vec<f64>) -> Self {
        self.weights = Some(weights);
        self
    }
}

/// A fitted W(s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MagnitudeFit {
    /// W(s) = N(s)/D(s), continuous, D monic, deg N = deg D = order.
    pub tf: TransferFunction,
    /// The same W as gain · Π(s − z_i)/Π(s − p_j) (gain = W(∞) > 0); the
    /// factored form is the accurate one for building realizations.
    pub gain: f64,
    /// Zeros z_i, all with Re z < 0; complex ones in conjugate pairs.
    pub zeros: Vec<Complex64>,
    /// Poles p_j, all with Re p < 0; complex ones in conjugate pairs.
    pub poles: Vec<Complex64>,
    /// max_k |ln|W(jω_k)| − ln m_k| over the samples with positive weight.
    pub max_log_error: f64,
    /// √(Σ w_k e_k² / Σ w_k) for the log errors e_k.
    pub rms_log_error: f64,
    /// Pole-relocation iterations used (poles and zeros together).
    pub iterations: usize,
    /// Levenberg–Marquardt steps of the final refinement.
    pub refinement_steps: usize,
}

impl MagnitudeFit {
    /// |W(jω)| from the factored form.
    pub fn magnitude(&self, omega: f64) -> f64 {
        factored_magnitude(self.gain, &self.zeros, &self.poles, omega)
    }
}

/// What [`fit_minimum_phase_envelope`] returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeFit {
    /// The envelope: on or above every sample with positive weight and
    /// touching the data; its `refinement_steps` count the Newton steps of
    /// every path of the search.
    pub envelope: MagnitudeFit,
    /// The least-squares fit of the same data, as
    /// [`fit_minimum_phase_magnitude`] returns it (the search's first
    /// start).
    pub least_squares: MagnitudeFit,
    /// Each start of the search and what it reached.
    pub starts: Vec<EnvelopeStart>,
}

/// One start of the envelope search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeStart {
    pub origin: StartOrigin,
    /// The weighted mean of ln(|W(jω_k)|/m_k) it reached (lowered onto the
    /// data), in nepers: at the end of its path if `completed`, else where
    /// the screening stopped it.
    pub mean_log_excess: f64,
    /// Whether its path was followed to the end.
    pub completed: bool,
}

/// Where a start of the envelope search comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartOrigin {
    /// The least-squares candidate of this rank (0: the lowest cost, the
    /// least-squares fit itself).
    LeastSquares { rank: usize },
    /// The best candidate with a resonant section at this frequency (rad/s),
    /// where it falls furthest below the data.
    Peak { omega: f64 },
}

/// What is wrong with a magnitude-fit problem, or what failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum MagnitudeFitError {
    #[error("magnitude fit: the damping floor {min_damping} must lie in [0, 1)")]
    BadMinDamping { min_damping: f64 },
    #[error("magnitude fit: {omegas} frequencies but {magnitudes} magnitudes")]
    LengthMismatch { omegas: usize, magnitudes: usize },
    #[error("magnitude fit: {weights} weights for {samples} samples")]
    WeightsLength { weights: usize, samples: usize },
    #[error("magnitude fit: frequency {index} is {omega}; frequencies must be finite and positive")]
    BadFrequency { index: usize, omega: f64 },
    #[error(
        "magnitude fit: frequencies must increase: omega[{index}] = {omega} follows {previous}"
    )]
    FrequenciesNotIncreasing {
        index: usize,
        omega: f64,
        previous: f64,
    },
    #[error(
        "magnitude fit: magnitude {index} is {magnitude}; magnitudes must be finite and positive"
    )]
    BadMagnitude { index: usize, magnitude: f64 },
    #[error("magnitude fit: weight {index} is {weight}; weights must be finite and non-negative")]
    BadWeight { index: usize, weight: f64 },
    #[error(
        "magnitude fit: order {order} needs at least {required} samples with positive weight, got {points}"
    )]
    TooFewPoints {
        order: usize,
        points: usize,
        required: usize,
    },
    #[error("magnitude fit: order {order} exceeds the maximum {max}")]
    OrderTooHigh { order: usize, max: usize },
    #[error("magnitude fit: {stage}: the least-squares solve did not converge")]
    LeastSquares { stage: &'static str },
    #[error("magnitude fit: {stage}: eigenvalues: {source}")]
    Eigenvalues {
        stage: &'static str,
        source: crate::linalg::LinalgError,
    },
    #[error("magnitude fit: {stage}: the fitted function is not finite")]
    NotFinite { stage: &'static str },
    #[error("magnitude fit: {0}")]
    Lti(#[from] LtiError),
}

/// Fits a stable, minimum-phase, biproper W(s) of the given order to the
/// magnitudes `magnitudes[k]` at `omegas[k]` (rad/s, strictly increasing,
/// positive). See the module documentation for the method.
///
/// Order n needs at least 2n + 1 samples with positive weight.
pub fn fit_minimum_phase_magnitude(
    omegas: &[f64],
    magnitudes: &[f64],
    options: &MagnitudeFitOptions,
) -> Result<MagnitudeFit, MagnitudeFitError> {
    let weights = validate(omegas, magnitudes, options)?;
    let samples = Samples::new(omegas, magnitudes, &weights);
    let (candidates, iterations) = refined_candidates(&samples, options)?;
    let best = &candidates[0];
    finish(&samples, &best.factored, iterations, best.steps)
}

/// The least conservative W of the given order on or above the data: the
/// W that minimizes the weighted mean log excess Σ_k w_k (ln|W(jω_k)| −
/// ln m_k)/Σ w subject to |W(jω_k)| ≥ m_k at every sample with positive
/// weight, stable, minimum phase and biproper, its complex roots damped at
/// least `options.min_damping`. It touches the data (its smallest excess
/// is 0).
///
/// This is the criterion an upper-envelope fit is judged by (any fit times
/// its exact cover scale has such an excess), solved for directly by the
/// log-barrier method of `envelope.rs` from several starts, the best kept
/// (step 6 of the module doc): each least-squares candidate of
/// [`fit_minimum_phase_magnitude`] (steps 1–5), and the best of them with
/// a resonant section where it falls furthest below the data (a narrow
/// peak that least squares averages away; from the least-squares roots
/// alone the solver covers such a peak with real roots, a poorer local
/// optimum). The problem is not convex: the result is the best local
/// optimum found, and never worse than the least-squares fit scaled onto
/// the data.
pub fn fit_minimum_phase_envelope(
    omegas: &[f64],
    magnitudes: &[f64],
    options: &MagnitudeFitOptions,
) -> Result<EnvelopeFit, MagnitudeFitError> {
    let weights = validate(omegas, magnitudes, options)?;
    let samples = Samples::new(omegas, magnitudes, &weights);
    let (candidates, iterations) = refined_candidates(&samples, options)?;
    let least_squares = finish(
        &samples,
        &candidates[0].factored,
        iterations,
        candidates[0].steps,
    )?;
    let starts: Vec<&Factored> = candidates.iter().map(|c| &c.factored).collect();
    let (solution, steps, starts) = envelope::search(&starts, &samples, options.min_damping)
        .ok_or(MagnitudeFitError::NotFinite { stage: "envelope" })?;
    let envelope = finish(&samples, &solution, iterations, steps)?;
    Ok(EnvelopeFit {
        envelope,
        least_squares,
        starts,
    })
}

/// A least-squares candidate after refinement.
struct Candidate {
    factored: Factored,
    cost: f64,
    steps: usize,
}

/// Steps 1–5 of the module doc: candidate poles (vector fitting on f) and
/// zeros (on 1/f), each from several starts, every pairing refined; the
/// refined candidates by increasing cost (at least one), and the
/// relocation iterations used. Vector fitting may wander between
/// configurations on magnitude data, and the refinement's basin from a
/// fair start is wide.
fn refined_candidates(
    samples: &Samples,
    options: &MagnitudeFitOptions,
) -> Result<(Vec<Candidate>, usize), MagnitudeFitError> {
    let n = options.order;
    let (pole_sets, zero_sets, iterations) = if n == 0 {
        (vec![Vec::new()], vec![Vec::new()], 0)
    } else {
        let (poles, pole_iterations) = candidate_roots(samples, n, options.relocation_iterations)?;
        let (zeros, zero_iterations) =
            candidate_roots(&samples.reciprocal(), n, options.relocation_iterations)?;
        (poles, zeros, pole_iterations + zero_iterations)
    };
    let mut candidates = Vec::with_capacity(pole_sets.len() * zero_sets.len());
    for poles in &pole_sets {
        for zeros in &zero_sets {
            // The gain that minimizes Σ w (ln|W| − ln m)² for these roots.
            let log_gain = samples.weighted_mean(|k| {
                samples.log_magnitude[k]
                    - factored_magnitude(1.0, zeros, poles, samples.omega[k]).ln()
            });
            let (factored, steps, cost) =
                Factored::from_roots(log_gain, zeros, poles).refine(samples, options.min_damping);
            if cost.is_finite() {
                candidates.push(Candidate {
                    factored,
                    cost,
                    steps,
                });
            }
        }
    }
    // A stable sort: equal costs keep the pairing order, the first wins.
    candidates.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    if candidates.is_empty() {
        return Err(MagnitudeFitError::NotFinite {
            stage: "refinement",
        });
    }
    Ok((candidates, iterations))
}

/// The [`MagnitudeFit`] of refined factors: roots, errors on the samples
/// and the transfer function.
fn finish(
    samples: &Samples,
    refined: &Factored,
    iterations: usize,
    refinement_steps: usize,
) -> Result<MagnitudeFit, MagnitudeFitError> {
    let (gain, zeros, poles) = refined.roots();
    let errors: Vec<f64> = (0..samples.len())
        .map(|k| {
            factored_magnitude(gain, &zeros, &poles, samples.omega[k]).ln()
                - samples.log_magnitude[k]
        })
        .collect();
    if errors.iter().any(|e| !e.is_finite()) || !(gain.is_finite() && gain > 0.0) {
        return Err(MagnitudeFitError::NotFinite { stage: "final fit" });
    }
    let max_log_error = (0..samples.len())
        .filter(|&k| samples.weight[k] > 0.0)
        .map(|k| errors[k].abs())
        .fold(0.0, f64::max);
    let rms_log_error = samples.weighted_mean(|k| errors[k] * errors[k]).sqrt();

    let num: Vec<f64> = real_polynomial(&zeros).iter().map(|c| c * gain).collect();
    let den = real_polynomial(&poles);
    let tf = TransferFunction::new(num, den, Domain::Continuous)?;
    Ok(MagnitudeFit {
        tf,
        gain,
        zeros,
        poles,
        max_log_error,
        rms_log_error,
        iterations,
        refinement_steps,
    })
}

/// Checks the input; returns the weights (all 1 if none were given).
fn validate(
    omegas: &[f64],
    magnitudes: &[f64],
    options: &MagnitudeFitOptions,
) -> Result<Vec<f64>, MagnitudeFitError> {
    if omegas.len() != magnitudes.len() {
        return Err(MagnitudeFitError::LengthMismatch {
            omegas: omegas.len(),
            magnitudes: magnitudes.len(),
        });
    }
    if !(0.0..1.0).contains(&options.min_damping) {
        return Err(MagnitudeFitError::BadMinDamping {
            min_damping: options.min_damping,
        });
    }
    if options.order > MAX_MAGNITUDE_FIT_ORDER {
        return Err(MagnitudeFitError::OrderTooHigh {
            order: options.order,
            max: MAX_MAGNITUDE_FIT_ORDER,
        });
    }
    for (index, &omega) in omegas.iter().enumerate() {
        if !(omega.is_finite() && omega > 0.0) {
            return Err(MagnitudeFitError::BadFrequency { index, omega });
        }
        if index > 0 && omega <= omegas[index - 1] {
            return Err(MagnitudeFitError::FrequenciesNotIncreasing {
                index,
                omega,
                previous: omegas[index - 1],
            });
        }
    }
    for (index, &magnitude) in magnitudes.iter().enumerate() {
        if !(magnitude.is_finite() && magnitude > 0.0) {
            return Err(MagnitudeFitError::BadMagnitude { index, magnitude });
        }
    }
    let weights = match &options.weights {
        None => vec![1.0; omegas.len()],
        Some(w) if w.len() != omegas.len() => {
            return Err(MagnitudeFitError::WeightsLength {
                weights: w.len(),
                samples: omegas.len(),
            });
        }
        Some(w) => {
            for (index, &weight) in w.iter().enumerate() {
                if !(weight.is_finite() && weight >= 0.0) {
                    return Err(MagnitudeFitError::BadWeight { index, weight });
                }
            }
            w.clone()
        }
    };
    let points = weights.iter().filter(|&&w| w > 0.0).count();
    let required = 2 * options.order + 1;
    if points < required {
        return Err(MagnitudeFitError::TooFewPoints {
            order: options.order,
            points,
            required,
        });
    }
    Ok(weights)
}

/// The data in the variables of the fit.
struct Samples {
    omega: Vec<f64>,
    /// λ_k = ω_k².
    lambda: Vec<f64>,
    /// f_k = m_k².
    target: Vec<f64>,
    log_magnitude: Vec<f64>,
    weight: Vec<f64>,
    /// √w_k: the row scaling of the least-squares problems.
    row_weight: Vec<f64>,
}

impl Samples {
    fn new(omegas: &[f64], magnitudes: &[f64], weights: &[f64]) -> Self {
        Samples {
            omega: omegas.to_vec(),
            lambda: omegas.iter().map(|w| w * w).collect(),
            target: magnitudes.iter().map(|m| m * m).collect(),
            log_magnitude: magnitudes.iter().map(|m| m.ln()).collect(),
            weight: weights.to_vec(),
            row_weight: weights.iter().map(|w| w.sqrt()).collect(),
        }
    }

    /// The samples of 1/m.
    fn reciprocal(&self) -> Self {
        Samples {
            omega: self.omega.clone(),
            lambda: self.lambda.clone(),
            target: self.target.iter().map(|f| 1.0 / f).collect(),
            log_magnitude: self.log_magnitude.iter().map(|l| -l).collect(),
            weight: self.weight.clone(),
            row_weight: self.row_weight.clone(),
        }
    }

    /// The same samples in the variable 1/λ (frequencies 1/ω, increasing).
    fn in_inverse_variable(&self) -> Self {
        let reversed = |v: &[f64]| v.iter().rev().copied().collect::<Vec<f64>>();
        Samples {
            omega: self.omega.iter().rev().map(|w| 1.0 / w).collect(),
            lambda: self.lambda.iter().rev().map(|l| 1.0 / l).collect(),
            target: reversed(&self.target),
            log_magnitude: reversed(&self.log_magnitude),
            weight: reversed(&self.weight),
            row_weight: reversed(&self.row_weight),
        }
    }

    fn len(&self) -> usize {
        self.omega.len()
    }

    /// Σ w_k value(k) / Σ w_k over the samples with positive weight.
    fn weighted_mean(&self, mut value: impl FnMut(usize) -> f64) -> f64 {
        let total: f64 = self.weight.iter().sum();
        (0..self.len())
            .filter(|&k| self.weight[k] > 0.0)
            .map(|k| self.weight[k] * value(k))
            .sum::<f64>()
            / total
    }
}

#[cfg(test)]
mod tests;
