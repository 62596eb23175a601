//! The uncertain model of the paper's eq. (7) that identification hands to
//! synthesis: the nominal G after the artefact screening, the bound ℓ (the
//! delta-method σ_|G| of eq. (7) joined with the deviations of further
//! records and the screening's change) and the W_M fitted to cover it
//! (Theorem 1: input multiplicative uncertainty G(1 + W_MΔ), |Δ| ≤ 1).
//!
//! # References
//! - The paper (Kralev, Mitov, Slavov 2021), eqs. (7)–(8) and Theorem 1.

use serde::{Deserialize, Serialize};

use super::{EnvelopeStep, MagnitudeFitter, SharedMagnitudeFit, fit_weight, frequency_uncertainty};
use crate::ident::options::WeightFitMethod;
use crate::ident::{
    ArtefactReport, Coverage, CoverageRecord, ExcitedBand, IdentError, IdentOptions,
    IdentifiedModel, RecordDeviation, UncertaintySource, artefacts, coverage, spectral,
};
use crate::lti::TransferFunction;
use crate::lti::magnitude_fit::EnvelopeStart;

/// The uncertain model of the paper's eq. (7): G with the bound ℓ and a
/// rational W_M that covers it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UncertainModel {
    /// The nominal plant G (discrete): the identified B/F, without the
    /// artefacts the rule removed ([`crate::ident::artefacts`]).
    pub g: TransferFunction,
    /// W_M(z), discrete, stable and minimum phase, |W_M| ≥ ℓ on the grid.
    pub w_m: TransferFunction,
    /// Grid frequencies in rad/s, up to π/Ts.
    pub omegas: Vec<f64>,
    /// |G(e^{jωTs})|.
    pub g_magnitude: Vec<f64>,
    /// arg G (rad).
    pub g_phase: Vec<f64>,
    /// σ of |G| by the delta method (of the identified B/F).
    pub sigma_g_magnitude: Vec<f64>,
    /// σ of arg G (rad) by the delta method.
    pub sigma_g_phase: Vec<f64>,
    /// k in ℓ_σ = k·σ_|G|/|G|.
    pub sigma_multiple: f64,
    /// The band the estimation record excites: where the model is
    /// supported by data.
    #[serde(default)]
    pub excited_band: Option<ExcitedBand>,
    /// The screening of G for artefacts and what the rule did.
    #[serde(default)]
    pub artefacts: Option<ArtefactReport>,
    /// What the bound covers.
    #[serde(default)]
    pub source: UncertaintySource,
    /// ℓ_σ(ω) = k·σ_|G|/|G|, the paper's bound.
    #[serde(default)]
    pub noise_bound: Vec<f64>,
    /// |Ĝ_a/G − 1| of each further record ([`crate::ident::coverage`]).
    #[serde(default)]
    pub deviations: Vec<RecordDeviation>,
    /// ℓ(ω): the bound W_M covers (ℓ_σ, or its union with the deviations
    /// and the artefact change).
    pub bound: Vec<f64>,
    /// |W_M(e^{jωTs})|.
    pub w_m_magnitude: Vec<f64>,
    /// How |W_M| covers each record's deviation in its band.
    #[serde(default)]
    pub coverage: Vec<Coverage>,
    /// min |W|/ℓ of the raw fit (before scaling).
    pub worst_under_bound: f64,
    /// Frequency (rad/s) of that minimum.
    pub worst_under_omega: f64,
    /// max |W_M|/ℓ of the final weight.
    pub worst_over_bound: f64,
    /// Frequency (rad/s) of that maximum.
    pub worst_over_omega: f64,
    /// The exact cover scale the raw fit was multiplied by.
    pub scale_applied: f64,
    /// Median excess of |W_M| over ℓ on the grid (dB).
    pub median_over_bound_db: f64,
    /// Mean excess of |W_M| over ℓ on the grid (dB).
    pub mean_over_bound_db: f64,
    /// How W_M was fitted.
    pub weight_fit_method: WeightFitMethod,
    /// Every fit of the W_M search with its cover; the first is the plain
    /// least-squares fit.
    pub weight_fit_steps: Vec<EnvelopeStep>,
    /// The starts of the envelope search and what each reached.
    pub weight_fit_starts: Vec<EnvelopeStart>,
}

/// The data behind the uncertainty model besides the fitted model: the
/// estimation record (whose input sets the excited band) and the further
/// records whose deviation from G the bound covers.
#[derive(Debug, Clone, Copy)]
pub struct ModelEvidence<'a> {
    pub estimation: &'a crate::dataset::Dataset,
    pub records: &'a [CoverageRecord],
}

/// The uncertain model of `model`: the excited band of the estimation
/// record, the artefact screening of G ([`crate::ident::artefacts`]), the bound
/// ℓ_σ of the paper's eq. (7), its union with the records' deviations
/// ([`crate::ident::coverage`]) and with the change the screening made (by
/// `options.uncertainty.source`), and W_M fitted to it by the shared kernel
/// ([`SharedMagnitudeFit`]).
pub fn uncertainty_model(
    model: &IdentifiedModel,
    evidence: &ModelEvidence<'_>,
    options: &IdentOptions,
) -> Result<UncertainModel, IdentError> {
    uncertainty_model_with(model, evidence, options, &SharedMagnitudeFit)
}

/// [`uncertainty_model`] with the W_M fit by `fitter`.
pub fn uncertainty_model_with(
    model: &IdentifiedModel,
    evidence: &ModelEvidence<'_>,
    options: &IdentOptions,
    fitter: &dyn MagnitudeFitter,
) -> Result<UncertainModel, IdentError> {
    let uncertainty_options = &options.uncertainty;
    let uncertainty = frequency_uncertainty(model, uncertainty_options)?;
    let omegas = &uncertainty.response.omegas;
    let estimate = spectral::smoothed_etfe(evidence.estimation, omegas)?;
    let excited_band = spectral::excited_band(&estimate);
    let (g, artefacts) = artefacts::screen(
        &uncertainty.g,
        excited_band.as_ref(),
        options.artefacts,
        omegas,
    )?;
    let g_response = g.freq_response(omegas);
    let noise_bound = uncertainty.bound.clone();
    let deviations = match uncertainty_options.source {
        UncertaintySource::Covariance => Vec::new(),
        UncertaintySource::CovarianceAndRecords => evidence
            .records
            .iter()
            .map(|r| coverage::record_deviation(omegas, &g_response, r))
            .collect::<Result<Vec<_>, _>>()?,
    };
    let mut bound = coverage::union_bound(&noise_bound, &deviations);
    for (b, change) in bound.iter_mut().zip(&artefacts.relative_change) {
        *b = b.max(*change);
    }
    let weight = fit_weight(
        omegas,
        &bound,
        model.ts,
        uncertainty_options.weight_orders,
        uncertainty_options.weight_fit,
        fitter,
    )?;
    let coverage = deviations
        .iter()
        .map(|d| coverage::coverage(omegas, &weight.magnitude, d))
        .collect();
    Ok(UncertainModel {
        g_magnitude: g_response.iter().map(|v| v.norm()).collect(),
        // The unwrapped phase of the identified G plus the (small,
        // continuous) phase change of the artefact removal.
        g_phase: uncertainty
            .response
            .phase
            .iter()
            .zip(g_response.iter().zip(uncertainty.g.freq_response(omegas)))
            .map(|(phase, (new, old))| phase + (new / old).arg())
            .collect(),
        g,
        w_m: weight.w_m,
        omegas: uncertainty.response.omegas.clone(),
        sigma_g_magnitude: uncertainty.response.sigma_magnitude,
        sigma_g_phase: uncertainty.response.sigma_phase,
        sigma_multiple: uncertainty.sigma_multiple,
        excited_band,
        artefacts: Some(artefacts),
        source: uncertainty_options.source,
        noise_bound,
        deviations,
        bound,
        w_m_magnitude: weight.magnitude,
        coverage,
        worst_under_bound: weight.cover.worst_under_bound,
        worst_under_omega: weight.cover.worst_under_omega,
        worst_over_bound: weight.cover.worst_over_bound,
        worst_over_omega: weight.cover.worst_over_omega,
        scale_applied: weight.cover.scale_applied,
        median_over_bound_db: weight.cover.median_over_bound_db,
        mean_over_bound_db: weight.cover.mean_over_bound_db,
        weight_fit_method: uncertainty_options.weight_fit,
        weight_fit_steps: weight.steps,
        weight_fit_starts: weight.envelope_starts,
    })
}
