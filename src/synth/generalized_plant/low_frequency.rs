//! What no controller can beat at ω = 0, read off the generalized plant:
//! [`LowFrequencyLimit`], the bounds on nominal performance and μ that the
//! DC gains of G and the weights set (\[paper\] §3 with eq. (10)), and
//! [`DcFloor`], the μ of the limit closed loop M(0) that every controller
//! with integral action shares (the Rosenbrock system matrix, \[ZDG96\]
//! ch. 3; μ bounds, \[PD93\] §7, §9).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::GeneralizedPlant;
use crate::synth::dense::{self, hcat, vcat};
use crate::synth::error::{self, SynthError};

/// How much performance the DC gains allow (\[paper\] §3 with eq. (10)).
///
/// At ω = 0 the performance channel is [W_e S; W_u KS] with S = 1/(1 + gk),
/// g = G(0), k = K(0). For a = |W_e(0)|, b = |W_u(0)|, minimizing
/// (a² + b²|k|²)/|1 + gk|² over k gives a²b²/(b² + a²|g|²), so every
/// controller has
///
/// ```text
/// ‖[W_e S; W_u KS]‖∞ ≥ a·b / √(b² + a²|g|²)  (→ b/|g| when a|g| ≫ b),
/// ```
///
/// and peak μ ≥ that (μ is at least the σ̄ of the performance block). With
/// the default weights b/|g| = 1.1/|G(0)|: μ < 1 needs |G(0)| > 1.1 roughly.
///
/// The uncertainty block at ω = 0 is M11 = −W_M T with T = 1 − S, so with
/// c = |W_M(0)|, |M11| ≥ c(1 − |S|) while the performance block has
/// σ̄ ≥ a|S|; the larger of the two is smallest at |S| = c/(a + c):
///
/// ```text
/// μ(M(0)) ≥ a·c/(a + c)   (→ c when a ≫ c),
/// ```
///
/// so an uncertainty weight above 1 at DC, where tracking makes |T| ≈ 1,
/// rules out μ < 1 whatever the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LowFrequencyLimit {
    /// |G(0)| (∞ for an integrating plant).
    pub plant_dc_gain: f64,
    /// |W_e(0)|.
    pub performance_weight_dc: f64,
    /// |W_u(0)|.
    pub control_weight_dc: f64,
    /// The lower bound on nominal performance (and peak μ) above.
    pub performance_lower_bound: f64,
    /// |W_M(0)|.
    pub uncertainty_weight_dc: f64,
    /// a·c/(a + c): the lower bound on μ at ω = 0 from the uncertainty block.
    pub robust_stability_lower_bound: f64,
    /// The larger of the two bounds: no controller has peak μ below it.
    pub mu_lower_bound: f64,
}

impl LowFrequencyLimit {
    pub(super) fn new(plant_dc_gain: f64, a: f64, b: f64, c: f64) -> Self {
        let performance_lower_bound = if plant_dc_gain.is_infinite() {
            0.0
        } else {
            let denominator = (b * b + a * a * plant_dc_gain * plant_dc_gain).sqrt();
            if denominator > 0.0 {
                a * b / denominator
            } else {
                // g = 0 and b = 0: S = 1 whatever K is.
                a
            }
        };
        let robust_stability_lower_bound = if a + c > 0.0 { a * c / (a + c) } else { 0.0 };
        LowFrequencyLimit {
            plant_dc_gain,
            performance_weight_dc: a,
            control_weight_dc: b,
            performance_lower_bound,
            uncertainty_weight_dc: c,
            robust_stability_lower_bound,
            mu_lower_bound: performance_lower_bound.max(robust_stability_lower_bound),
        }
    }
}

/// The floor that integral action puts under μ: the closed loop at ω = 0
/// of every controller with integral action, and its μ for the whole block
/// structure ([`GeneralizedPlant::dc_floor`]).
///
/// # The limit M(0)
/// A controller with integral action (K(0) = ∞ on every measurement) holds
/// its input at zero in steady state: y(0) = 0. The DC equations of P are
/// then, for a constant w,
///
/// ```text
/// 0 = A x + B1 w + B2 u,    0 = C2 x + D21 w + D22 u,    z = C1 x + D11 w + D12 u,
/// ```
///
/// so with the Rosenbrock system matrix R(0) = [A B2; C2 D22] (square when
/// there are as many controls as measurements) the limit closed loop is
///
/// ```text
/// M(0) = D11 − [C1 D12] R(0)⁻¹ [B1; D21],
/// ```
///
/// the same for every such controller, whatever the rest of K (R(s) is the
/// system matrix of P22 whose rank drops at its invariant zeros, \[ZDG96\]
/// ch. 3; det R(0) = det A · det P22(0) when A is invertible). When P has a
/// finite DC gain this is the Schur complement
/// M(0) = P11(0) − P12(0) P22(0)⁻¹ P21(0), the K → ∞ limit of
/// F_l(P(0), K). When P has a pole at s = 0 (an integrating plant) P(0)
/// does not exist but R(0) is still invertible (the integrator's input must
/// vanish in steady state), and the formula still gives the limit.
/// R(0) is singular when P22 has a zero at s = 0 (integral action cannot
/// make y(0) = 0 then) or a weight has an integrator: no floor is reported.
///
/// The floor is the μ upper bound of [`crate::synth::mu::mu_upper_bound`] at M(0)
/// (exact for up to three full blocks, \[PD93\] §9). A controller's μ on the
/// grid tends to it at the lowest frequencies, so no controller with
/// integral action has a lower peak μ: once a D-K iterate's peak sits on
/// it, further iterations cannot lower the peak.
///
/// # The paper's structure
/// With S(0) = 0, T(0) = 1 and KS(0) = 1/G(0), eq. (9) at ω = 0 is rank one,
///
/// ```text
///        [ −W_M        1/G ]   [ 1   ]
/// M(0) = [ 0           0   ] = [ 0   ] [ −W_M   1/G ],
///        [ −W_u W_M    W_u/G ]  [ W_u ]
/// ```
///
/// and for a rank-one M = a bᴴ and full blocks μ = Σ_i ‖a_i‖‖b_i‖: ρ(a bᴴΔ)
/// = |bᴴΔa| = |Σ_i b_iᴴ Δ_i a_i| ≤ Σ_i ‖b_i‖‖a_i‖, with equality for
/// Δ_i = b_i a_iᴴ/(‖b_i‖‖a_i‖) (\[PD93\] §7: μ = max ρ(MΔ)). Hence
///
/// ```text
/// floor = |W_M(0)| + |W_u(0)|/|G(0)|,
/// ```
///
/// the uncertainty the loop must tolerate at DC plus the control effort
/// that holding the output costs. The performance weight W_e(0) does not
/// appear (S(0) = 0). For an integrating G, 1/G(0) = 0: the plant needs
/// no steady-state control, the second term vanishes and the floor is
/// |W_M(0)|, set by the uncertainty alone.
///
/// A controller without integral action has S(0) ≠ 0 and a rank-two M(0);
/// with a large W_e(0) (1000 by default) that costs far more in the
/// performance block than T(0) < 1 saves, so the floor holds for it too in
/// practice, but it is proved only for integral action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DcFloor {
    /// μ upper bound of M(0) for the whole block structure.
    pub value: f64,
    /// M(0), row by row (real: every matrix at ω = 0 is).
    pub limit: Vec<Vec<f64>>,
    /// Whether P has a pole at s = 0 (an integrating plant: no P(0), the
    /// limit comes from the DC equations alone).
    pub pole_at_dc: bool,
    /// How the value was computed, in words.
    pub method: String,
}

/// The DC floor, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum DcFloorOutcome {
    Computed(DcFloor),
    Unavailable { reason: String },
}

impl DcFloorOutcome {
    /// The floor, if there is one.
    pub fn floor(&self) -> Option<&DcFloor> {
        match self {
            DcFloorOutcome::Computed(floor) => Some(floor),
            DcFloorOutcome::Unavailable { .. } => None,
        }
    }
}

/// R(0) counts as singular when σ_min ≤ this·(its dimension)·ε·σ_max.
const ROSENBROCK_SINGULARITY_FACTOR: f64 = 1e3;

impl GeneralizedPlant {
    /// The DC floor of μ under integral action ([`DcFloor`]): the μ upper
    /// bound of M(0) = D11 − [C1 D12] R(0)⁻¹ [B1; D21], or why it does not
    /// exist (more controls than measurements or fewer, or R(0) singular).
    pub fn dc_floor(&self) -> Result<DcFloorOutcome, SynthError> {
        let (n, m2, p2) = (self.order(), self.n_control, self.n_measurement);
        if m2 != p2 {
            return Ok(DcFloorOutcome::Unavailable {
                reason: format!(
                    "{m2} controls and {p2} measurements: integral action on every measurement needs as many controls"
                ),
            });
        }
        let pole_at_dc = match self.p.dc_gain() {
            Ok(_) => false,
            Err(crate::lti::LtiError::InfiniteDcGain { .. }) => true,
            Err(e) => return Err(error::lti("DC gain of the generalized plant")(e)),
        };
        let p = &self.p;
        let rosenbrock = vcat(&[
            &hcat(&[&p.a, &self.b2()]),
            &hcat(&[&self.c2(), &self.d22()]),
        ]);
        let rhs = vcat(&[&self.b1(), &self.d21()]);
        let svd = dense::svd_full("the Rosenbrock matrix at s = 0", &rosenbrock)?;
        let sigma = &svd.singular_values;
        let largest = sigma.iter().copied().fold(0.0, f64::max);
        let smallest = sigma.iter().copied().fold(f64::INFINITY, f64::min);
        let size = (n + m2) as f64;
        // NaN singular values count as singular.
        let regular = smallest
            .partial_cmp(&(ROSENBROCK_SINGULARITY_FACTOR * size * f64::EPSILON * largest))
            == Some(std::cmp::Ordering::Greater);
        if !regular {
            return Ok(DcFloorOutcome::Unavailable {
                reason: format!(
                    "the DC system matrix [A B2; C2 D22] is singular (σ_min/σ_max = {:.2e}): P22 has a zero at s = 0 or a weight an integrator, so integral action does not fix the loop at ω = 0",
                    smallest / largest
                ),
            });
        }
        // [x; u] = −R(0)⁻¹ [B1; D21] w by the SVD (R = U Σ Vᵀ).
        let (u, v_t) = (&svd.u, &svd.v_t);
        let mut projected = u.transpose() * &rhs;
        for (i, s) in sigma.iter().enumerate() {
            projected.row_mut(i).scale_mut(1.0 / s);
        }
        let state_and_control = -(v_t.transpose() * projected);
        let limit = self.d11() + hcat(&[&self.c1(), &self.d12()]) * state_and_control;
        let complex = limit.map(|x| Complex64::new(x, 0.0));
        let value = crate::synth::mu::mu_upper_bound(&complex, &self.block_structure)
            .map_err(error::mu("μ of the DC limit"))?
            .value;
        let method = if pole_at_dc {
            "P has a pole at s = 0 (an integrating plant), so P(0) does not exist; M(0) = D11 − [C1 D12][A B2; C2 D22]⁻¹[B1; D21] from the DC equations with y(0) = 0 (integral action), μ upper bound of M(0)"
        } else {
            "P has a finite DC gain; M(0) = D11 − [C1 D12][A B2; C2 D22]⁻¹[B1; D21] = P11(0) − P12(0)P22(0)⁻¹P21(0), the loop of every controller with integral action at ω = 0, μ upper bound of M(0)"
        };
        Ok(DcFloorOutcome::Computed(DcFloor {
            value,
            limit: (0..limit.nrows())
                .map(|i| limit.row(i).iter().copied().collect())
                .collect(),
            pole_at_dc,
            method: method.to_string(),
        }))
    }
}
