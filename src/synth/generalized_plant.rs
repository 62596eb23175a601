//! The generalized plant of the paper's Fig. 8 and eq. (9), the continuous
//! models it is built from, the H∞ assumption checks, D-scaling of its
//! uncertainty channels, and the DC floor of μ under integral action
//! ([`DcFloor`]).
//!
//! # Continuous models (\[paper\] §3)
//! The identified G and W_M are discrete; synthesis is continuous. Both are
//! mapped by the inverse Tustin transform z ↦ (1 + sTs/2)/(1 − sTs/2)
//! (`lti::StateSpace::d2c_tustin`). A discrete model with a delay z⁻ᵏ maps
//! to a biproper G (D ≠ 0) with k zeros at s = 2/Ts in the right half
//! plane: hence D22 ≠ 0 below, which the synthesis handles by loop shifting.
//!
//! # The interconnection (input multiplicative uncertainty)
//! With the plant input u_p = u + W_M y_Δ, the plant output y = G u_p, the
//! measurement e = r − y and
//!
//! ```text
//! u_Δ = u,    z_e = W_e e,    z_u = W_u u,
//! ```
//!
//! the generalized plant maps (y_Δ, r, u) to (u_Δ, z_e, z_u, e):
//!
//! ```text
//!        [ 0         0     1     ]
//! P(s) = [ −W_e G W_M   W_e   −W_e G ]
//!        [ 0         0     W_u   ]
//!        [ −G W_M     1     −G    ]
//! ```
//!
//! and closing u = K e gives F_l(P, K) = [−KS W_M G, KS; −W_e S W_M G, W_e S;
//! −W_u KS W_M G, W_u KS] with S = (1 + GK)⁻¹: the paper's eq. (9) up to the
//! sign of the y_Δ column in the first and third rows (the printed signs of
//! (9) are not those of any single interconnection; the sign of a Δ channel
//! does not change μ, since −Δ is in the same set as Δ). The states are
//! x = (x_G, x_{W_M}, x_{W_e}, x_{W_u}) and the realization is
//!
//! ```text
//! A = [ A_G        B_G C_M       0     0   ]     B = [ B_G D_M      0     B_G     ]
//!     [ 0          A_M           0     0   ]         [ B_M          0     0       ]
//!     [ −B_e C_G   −B_e D_G C_M  A_e   0   ]         [ −B_e D_G D_M B_e   −B_e D_G ]
//!     [ 0          0             0     A_u ]         [ 0            0     B_u     ]
//! ```
//!
//! (C and D follow from the output equations). The μ block structure is
//! [Δ: 1×1, Δ_p: 2×1] (the performance block maps (z_e, z_u) to r).
//!
//! # H∞ assumptions (\[GD88\], \[ZDG96\] ch. 17)
//! A1 (A, B2) stabilizable and A2 (C2, A) detectable by the PBH test at
//! every eigenvalue with Re λ ≥ −tol; A3 D12 full column rank and A4 D21
//! full row rank by their singular values; A5 P12 = (A, B2, C1, D12) and A6
//! P21 = (A, B1, C2, D21) without invariant zeros on the imaginary axis
//! (their rank conditions for all ω).
//!
//! # D-scaling
//! For scalings d_i(s) (stable, minimum phase, biproper; one per block but
//! the last, whose scaling is 1) the scaled plant is
//! diag(D_L, I) P diag(D_R⁻¹, I) with D_L = diag(d_i I_{n_i}) on the error
//! channels and D_R = diag(d_i I_{m_i}) on the disturbance channels: the
//! state-space form of the upper bound μ ≤ ‖D_L M D_R⁻¹‖∞ (\[paper\] eq. (12)).
//!
//! # References
//! - \[paper\] Kralev, Mitov, Slavov 2021, §3, Fig. 8, eqs. (9)–(12).
//! - \[GD88\] K. Glover, J. C. Doyle, "State-space formulae for all
//!   stabilizing controllers that satisfy an H∞-norm bound and relations to
//!   risk sensitivity", Systems & Control Letters 11, 1988.
//! - \[ZDG96\] K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*,
//!   1996, ch. 3 (PBH tests, system matrix and zeros), ch. 17 (assumptions).
//! - \[PD93\] A. Packard, J. Doyle, "The complex structured singular value",
//!   Automatica 29(1):71–109, 1993.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::dense::{self, hcat, vcat};
use super::error::{self, Assumption, SynthError};
use super::mu::{BlockStructure, FullBlock};
use super::options::WeightsConfig;
use super::weights::weight_state_space;
use crate::lti::{Domain, StateSpace, TransferFunction};

/// A generalized plant P = [P11 P12; P21 P22] with inputs (w, u) and
/// outputs (z, y), the μ block structure of its (z, w) channels, and the
/// channel names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneralizedPlant {
    /// The continuous state-space model; inputs (w, u), outputs (z, y).
    pub p: StateSpace,
    /// Number of exogenous inputs w (for the spool valve w = (y_Δ, r)).
    pub n_disturbance: usize,
    /// Number of controls u.
    pub n_control: usize,
    /// Number of errors z (for the spool valve z = (u_Δ, z_e, z_u)).
    pub n_error: usize,
    /// Number of measurements y (for the spool valve e = r − y).
    pub n_measurement: usize,
    /// The structure of Δ from z to w: the uncertainty blocks first, the
    /// performance block last.
    pub block_structure: BlockStructure,
    /// Names of the inputs (w then u).
    pub input_names: Vec<String>,
    /// Names of the outputs (z then y).
    pub output_names: Vec<String>,
    /// The sample time of the discrete models the plant came from, if any:
    /// the μ grid then ends at the Nyquist frequency π/Ts.
    pub sample_time: Option<f64>,
    /// The low-frequency limit on performance, for plants built by
    /// [`generalized_plant`].
    pub low_frequency_limit: Option<LowFrequencyLimit>,
}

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
    fn new(plant_dc_gain: f64, a: f64, b: f64, c: f64) -> Self {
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
/// The floor is the μ upper bound of [`super::mu::mu_upper_bound`] at M(0)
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
        let (u, v_t) = (svd.u.as_ref(), svd.v_t.as_ref());
        let (Some(u), Some(v_t)) = (u, v_t) else {
            return Err(SynthError::DkFailed {
                reason: "the SVD of the Rosenbrock matrix returned no vectors".to_string(),
            });
        };
        let mut projected = u.transpose() * &rhs;
        for (i, s) in sigma.iter().enumerate() {
            projected.row_mut(i).scale_mut(1.0 / s);
        }
        let state_and_control = -(v_t.transpose() * projected);
        let limit = self.d11() + hcat(&[&self.c1(), &self.d12()]) * state_and_control;
        let complex = limit.map(|x| Complex64::new(x, 0.0));
        let value = super::mu::mu_upper_bound(&complex, &self.block_structure)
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

impl GeneralizedPlant {
    /// A generalized plant from its parts, after checking that the channel
    /// counts add up to P's inputs and outputs, that the block structure
    /// covers (z, w), and that P is continuous. Names default to w1…, u1…,
    /// z1…, y1… when empty.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        p: StateSpace,
        n_disturbance: usize,
        n_control: usize,
        n_error: usize,
        n_measurement: usize,
        block_structure: BlockStructure,
        input_names: Vec<String>,
        output_names: Vec<String>,
    ) -> Result<Self, SynthError> {
        p.validate().map_err(error::lti("generalized plant"))?;
        if p.domain != Domain::Continuous {
            return Err(SynthError::WrongDomain {
                what: "the generalized plant",
                expected: "continuous",
                got: p.domain.to_string(),
            });
        }
        let check = |what, expected, got| {
            if expected == got {
                Ok(())
            } else {
                Err(SynthError::ChannelMismatch {
                    what,
                    expected,
                    got,
                })
            }
        };
        check(
            "n_disturbance + n_control",
            p.ninputs(),
            n_disturbance + n_control,
        )?;
        check(
            "n_error + n_measurement",
            p.noutputs(),
            n_error + n_measurement,
        )?;
        block_structure
            .validate()
            .map_err(error::mu("block structure"))?;
        check(
            "the block structure's rows (errors z)",
            n_error,
            block_structure.total_rows(),
        )?;
        check(
            "the block structure's columns (disturbances w)",
            n_disturbance,
            block_structure.total_cols(),
        )?;
        let names = |given: Vec<String>, first: (&str, usize), second: (&str, usize)| {
            if given.is_empty() {
                (1..=first.1)
                    .map(|i| format!("{}{i}", first.0))
                    .chain((1..=second.1).map(|i| format!("{}{i}", second.0)))
                    .collect()
            } else {
                given
            }
        };
        let input_names = names(input_names, ("w", n_disturbance), ("u", n_control));
        let output_names = names(output_names, ("z", n_error), ("y", n_measurement));
        check("input names", p.ninputs(), input_names.len())?;
        check("output names", p.noutputs(), output_names.len())?;
        Ok(GeneralizedPlant {
            p,
            n_disturbance,
            n_control,
            n_error,
            n_measurement,
            block_structure,
            input_names,
            output_names,
            sample_time: None,
            low_frequency_limit: None,
        })
    }

    /// The order of P.
    pub fn order(&self) -> usize {
        self.p.order()
    }

    /// B1 (n × m1), the disturbance input matrix.
    pub fn b1(&self) -> DMatrix<f64> {
        self.p.b.columns(0, self.n_disturbance).into_owned()
    }
    /// B2 (n × m2), the control input matrix.
    pub fn b2(&self) -> DMatrix<f64> {
        self.p
            .b
            .columns(self.n_disturbance, self.n_control)
            .into_owned()
    }
    /// C1 (p1 × n), the error output matrix.
    pub fn c1(&self) -> DMatrix<f64> {
        self.p.c.rows(0, self.n_error).into_owned()
    }
    /// C2 (p2 × n), the measurement output matrix.
    pub fn c2(&self) -> DMatrix<f64> {
        self.p.c.rows(self.n_error, self.n_measurement).into_owned()
    }
    /// D11 (p1 × m1).
    pub fn d11(&self) -> DMatrix<f64> {
        self.p
            .d
            .view((0, 0), (self.n_error, self.n_disturbance))
            .into_owned()
    }
    /// D12 (p1 × m2).
    pub fn d12(&self) -> DMatrix<f64> {
        self.p
            .d
            .view((0, self.n_disturbance), (self.n_error, self.n_control))
            .into_owned()
    }
    /// D21 (p2 × m1).
    pub fn d21(&self) -> DMatrix<f64> {
        self.p
            .d
            .view((self.n_error, 0), (self.n_measurement, self.n_disturbance))
            .into_owned()
    }
    /// D22 (p2 × m2).
    pub fn d22(&self) -> DMatrix<f64> {
        self.p
            .d
            .view(
                (self.n_error, self.n_disturbance),
                (self.n_measurement, self.n_control),
            )
            .into_owned()
    }

    /// The closed loop F_l(P, K) from w to z.
    pub fn close_loop(&self, k: &StateSpace) -> Result<StateSpace, SynthError> {
        if k.ninputs() != self.n_measurement || k.noutputs() != self.n_control {
            return Err(SynthError::ChannelMismatch {
                what: "controller inputs × outputs (measurements × controls)",
                expected: self.n_measurement * self.n_control,
                got: k.ninputs() * k.noutputs(),
            });
        }
        self.p.lft_lower(k).map_err(error::lti("closing the loop"))
    }

    /// The plant with the same channels and a new model (e.g. after a
    /// similarity transform of the state).
    pub(crate) fn with_model(&self, p: StateSpace) -> GeneralizedPlant {
        GeneralizedPlant { p, ..self.clone() }
    }

    /// The D-scaled plant diag(D_L, I) P diag(D_R⁻¹, I) (module docs):
    /// `scalings[i]` is d_i(s) for block i of the structure, one for every
    /// block but the last. Each must be SISO, continuous and biproper with
    /// a stable inverse (minimum phase).
    pub fn scaled(&self, scalings: &[StateSpace]) -> Result<GeneralizedPlant, SynthError> {
        let blocks = &self.block_structure.blocks;
        if scalings.len() + 1 != blocks.len() {
            return Err(SynthError::ChannelMismatch {
                what: "number of D-scalings (one per block but the last)",
                expected: blocks.len() - 1,
                got: scalings.len(),
            });
        }
        let domain = Domain::Continuous;
        let identity = |n: usize| {
            StateSpace::static_gain(DMatrix::identity(n, n), domain)
                .map_err(error::lti("D-scaling"))
        };
        let mut left = StateSpace::static_gain(DMatrix::zeros(0, 0), domain)
            .map_err(error::lti("D-scaling"))?;
        let mut right_inverse = left.clone();
        for (block, d) in blocks.iter().zip(scalings) {
            if d.ninputs() != 1 || d.noutputs() != 1 {
                return Err(SynthError::NotSiso {
                    what: "a D-scaling",
                    inputs: d.ninputs(),
                    outputs: d.noutputs(),
                });
            }
            let d_inverse = siso_inverse(d)?;
            for _ in 0..block.rows {
                left = left.append(d).map_err(error::lti("D-scaling"))?;
            }
            for _ in 0..block.cols {
                right_inverse = right_inverse
                    .append(&d_inverse)
                    .map_err(error::lti("D-scaling"))?;
            }
        }
        let last = blocks[blocks.len() - 1];
        let left = left
            .append(&identity(last.rows + self.n_measurement)?)
            .map_err(error::lti("D-scaling"))?;
        let right_inverse = right_inverse
            .append(&identity(last.cols + self.n_control)?)
            .map_err(error::lti("D-scaling"))?;
        let p = right_inverse
            .series(&self.p)
            .and_then(|p| p.series(&left))
            .map_err(error::lti("D-scaling"))?;
        Ok(self.with_model(p))
    }
}

/// d⁻¹ = (A − B D⁻¹ C, B D⁻¹, −D⁻¹ C, D⁻¹) for a biproper SISO d whose
/// inverse is stable.
fn siso_inverse(d: &StateSpace) -> Result<StateSpace, SynthError> {
    let d0 = d.d[(0, 0)];
    if !(d0.is_finite() && d0.abs() > f64::EPSILON * (1.0 + d.c.norm() + d.b.norm())) {
        return Err(SynthError::InvalidOption {
            key: "D-scaling feedthrough",
            value: d0,
            requirement: "nonzero (a D-scaling must be biproper)",
        });
    }
    let inverse = StateSpace::new(
        &d.a - &d.b * (&d.c / d0),
        &d.b / d0,
        -&d.c / d0,
        DMatrix::from_element(1, 1, 1.0 / d0),
        d.domain,
    )
    .map_err(error::lti("D-scaling inverse"))?;
    if let Some(pole) = inverse
        .poles()
        .map_err(error::lti("D-scaling inverse"))?
        .into_iter()
        .find(|p| p.re >= 0.0)
    {
        return Err(SynthError::InvalidWeight {
            key: "D-scaling",
            defect: super::error::WeightDefect::Unstable { pole },
        });
    }
    Ok(inverse)
}

/// G and W_M in continuous time (module docs): both discrete with one
/// sample time, mapped by the inverse Tustin transform (prewarped at
/// `prewarp` rad/s if given); both continuous, returned as realizations.
pub fn continuous_models(
    g: &TransferFunction,
    w_m: &TransferFunction,
    prewarp: Option<f64>,
) -> Result<(StateSpace, StateSpace), SynthError> {
    match (g.domain, w_m.domain) {
        (Domain::Discrete { ts: tg }, Domain::Discrete { ts: tm }) => {
            if !g.domain.agrees_with(&w_m.domain) {
                return Err(SynthError::SampleTimeMismatch { g: tg, w_m: tm });
            }
        }
        (Domain::Continuous, Domain::Continuous) => {}
        (dg, dm) => {
            return Err(SynthError::WrongDomain {
                what: "W_M",
                expected: if dg.is_discrete() {
                    "discrete"
                } else {
                    "continuous"
                },
                got: dm.to_string(),
            });
        }
    }
    let convert = |tf: &TransferFunction, what: &'static str| -> Result<StateSpace, SynthError> {
        let ss = StateSpace::from_transfer_function(tf).map_err(error::lti(what))?;
        if ss.domain.is_discrete() {
            ss.d2c_tustin(prewarp).map_err(error::lti(what))
        } else {
            Ok(ss)
        }
    };
    Ok((
        convert(g, "G (inverse Tustin)")?,
        convert(w_m, "W_M (inverse Tustin)")?,
    ))
}

/// The generalized plant of the paper's Fig. 8 / eq. (9) (module docs) for
/// continuous SISO G and W_M and the weights of the configuration.
pub fn generalized_plant(
    g: &StateSpace,
    w_m: &StateSpace,
    weights: &WeightsConfig,
) -> Result<GeneralizedPlant, SynthError> {
    for (what, sys) in [("G", g), ("W_M", w_m)] {
        sys.validate().map_err(error::lti(what))?;
        if sys.ninputs() != 1 || sys.noutputs() != 1 {
            return Err(SynthError::NotSiso {
                what,
                inputs: sys.ninputs(),
                outputs: sys.noutputs(),
            });
        }
        if sys.domain != Domain::Continuous {
            return Err(SynthError::WrongDomain {
                what,
                expected: "continuous (map it with continuous_models)",
                got: sys.domain.to_string(),
            });
        }
    }
    let w_e = weight_state_space("weights.performance", &weights.performance)?;
    let w_u = weight_state_space("weights.control", &weights.control)?;
    let p = interconnect(g, w_m, &w_e, &w_u)?;
    let structure = BlockStructure::new(vec![
        FullBlock { rows: 1, cols: 1 },
        FullBlock { rows: 2, cols: 1 },
    ])
    .map_err(error::mu("block structure"))?;
    let to_strings = |names: &[&str]| names.iter().map(|s| s.to_string()).collect();
    let mut plant = GeneralizedPlant::new(
        p,
        2,
        1,
        3,
        1,
        structure,
        to_strings(&["y_delta", "r", "u"]),
        to_strings(&["u_delta", "z_e", "z_u", "e"]),
    )?;
    let plant_dc_gain = match g.dc_gain() {
        Ok(gain) => gain[(0, 0)].abs(),
        Err(crate::lti::LtiError::InfiniteDcGain { .. }) => f64::INFINITY,
        Err(e) => return Err(error::lti("DC gain of G")(e)),
    };
    let dc = |sys: &StateSpace, what| -> Result<f64, SynthError> {
        Ok(sys.dc_gain().map_err(error::lti(what))?[(0, 0)].abs())
    };
    plant.low_frequency_limit = Some(LowFrequencyLimit::new(
        plant_dc_gain,
        dc(&w_e, "DC gain of W_e")?,
        dc(&w_u, "DC gain of W_u")?,
        dc(w_m, "DC gain of W_M")?,
    ));
    Ok(plant)
}

/// The pipeline's entry: discrete (or continuous) G and W_M, mapped by
/// [`continuous_models`], then [`generalized_plant`]; a discrete origin's
/// sample time is kept in [`GeneralizedPlant::sample_time`] so that the μ
/// grid ends at π/Ts.
pub fn generalized_plant_from_models(
    g: &TransferFunction,
    w_m: &TransferFunction,
    weights: &WeightsConfig,
    prewarp: Option<f64>,
) -> Result<GeneralizedPlant, SynthError> {
    let (g_c, w_m_c) = continuous_models(g, w_m, prewarp)?;
    let mut plant = generalized_plant(&g_c, &w_m_c, weights)?;
    plant.sample_time = g.domain.sample_time();
    Ok(plant)
}

/// The realization of the module docs.
fn interconnect(
    g: &StateSpace,
    w_m: &StateSpace,
    w_e: &StateSpace,
    w_u: &StateSpace,
) -> Result<StateSpace, SynthError> {
    let (ng, nm, ne, nu) = (g.order(), w_m.order(), w_e.order(), w_u.order());
    let n = ng + nm + ne + nu;
    let (og, om, oe, ou) = (0, ng, ng + nm, ng + nm + ne);
    let (dg, dm, de, du) = (g.d[(0, 0)], w_m.d[(0, 0)], w_e.d[(0, 0)], w_u.d[(0, 0)]);
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((og, og), (ng, ng)).copy_from(&g.a);
    a.view_mut((og, om), (ng, nm)).copy_from(&(&g.b * &w_m.c));
    a.view_mut((om, om), (nm, nm)).copy_from(&w_m.a);
    a.view_mut((oe, og), (ne, ng)).copy_from(&(-&w_e.b * &g.c));
    a.view_mut((oe, om), (ne, nm))
        .copy_from(&(-&w_e.b * &w_m.c * dg));
    a.view_mut((oe, oe), (ne, ne)).copy_from(&w_e.a);
    a.view_mut((ou, ou), (nu, nu)).copy_from(&w_u.a);

    // Inputs (y_Δ, r, u).
    let mut b = DMatrix::zeros(n, 3);
    b.view_mut((og, 0), (ng, 1)).copy_from(&(&g.b * dm));
    b.view_mut((og, 2), (ng, 1)).copy_from(&g.b);
    b.view_mut((om, 0), (nm, 1)).copy_from(&w_m.b);
    b.view_mut((oe, 0), (ne, 1))
        .copy_from(&(&w_e.b * (-dg * dm)));
    b.view_mut((oe, 1), (ne, 1)).copy_from(&w_e.b);
    b.view_mut((oe, 2), (ne, 1)).copy_from(&(&w_e.b * (-dg)));
    b.view_mut((ou, 2), (nu, 1)).copy_from(&w_u.b);

    // e = r − y = −C_G x_G − D_G C_M x_M − D_G D_M y_Δ + r − D_G u.
    let mut e_row = DMatrix::zeros(1, n);
    e_row.view_mut((0, og), (1, ng)).copy_from(&(-&g.c));
    e_row
        .view_mut((0, om), (1, nm))
        .copy_from(&(&w_m.c * (-dg)));
    let e_d = DMatrix::from_row_slice(1, 3, &[-dg * dm, 1.0, -dg]);
    // z_e = C_e x_e + D_e e.
    let mut ze_row = &e_row * de;
    ze_row.view_mut((0, oe), (1, ne)).copy_from(&w_e.c);
    let ze_d = &e_d * de;
    let mut zu_row = DMatrix::zeros(1, n);
    zu_row.view_mut((0, ou), (1, nu)).copy_from(&w_u.c);
    let zu_d = DMatrix::from_row_slice(1, 3, &[0.0, 0.0, du]);
    let ud_row = DMatrix::zeros(1, n);
    let ud_d = DMatrix::from_row_slice(1, 3, &[0.0, 0.0, 1.0]);

    let c = vcat(&[&ud_row, &ze_row, &zu_row, &e_row]);
    let d = vcat(&[&ud_d, &ze_d, &zu_d, &e_d]);
    StateSpace::new(a, b, c, d, Domain::Continuous).map_err(error::lti("generalized plant"))
}

/// The facts behind each assumption of [`check_hinf_assumptions`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AssumptionReport {
    /// Eigenvalues of A with Re λ ≥ −tol that were PBH-tested, with
    /// σ_min[A − λI, B2] (relative to ‖[A B2]‖) for A1.
    pub a1_tested_modes: Vec<(Complex64, f64)>,
    /// The same for (C2, A), A2: σ_min[A − λI; C2] relative to ‖[A; C2]‖.
    pub a2_tested_modes: Vec<(Complex64, f64)>,
    /// Singular values of D12 (A3).
    pub d12_singular_values: Vec<f64>,
    /// Singular values of D21 (A4).
    pub d21_singular_values: Vec<f64>,
    /// Invariant zeros of P12 = (A, B2, C1, D12) (A5).
    pub p12_zeros: Vec<Complex64>,
    /// Invariant zeros of P21 = (A, B1, C2, D21) (A6).
    pub p21_zeros: Vec<Complex64>,
    /// The smallest |Re z|/max(1, |z|) over the zeros of P12 and P21: how
    /// close the problem is to violating A5/A6 (∞ without zeros).
    pub min_zero_axis_distance: f64,
}

/// Relative tolerance of the rank decisions of the assumption checks: a
/// rank is deficient when σ_min ≤ this·‖·‖. √ε: eigenvalues of a defective
/// mode are computed to about ε^{1/2} for a 2×2 Jordan block.
pub const ASSUMPTION_TOLERANCE: f64 = 1.490_116_119_384_765_6e-8;

/// Checks A1–A6 of \[GD88\]/\[ZDG96\] ch. 17 (module docs); the error names the
/// assumption that fails with the offending mode, zero or singular values.
pub fn check_hinf_assumptions(plant: &GeneralizedPlant) -> Result<AssumptionReport, SynthError> {
    let tol = ASSUMPTION_TOLERANCE;
    // The rank tests are relative to ‖A‖, which is meaningless for a plant
    // whose time constants span 40 s to 1 ms unless its states are balanced
    // first (TB01ID-like, exact powers of two: the tests are unchanged in
    // exact arithmetic).
    let scaled = GeneralizedPlant {
        p: plant.p.state_scaling().0,
        ..plant.clone()
    };
    let plant = &scaled;
    let a = &plant.p.a;
    let n = a.nrows();
    let (b1, b2, c1, c2) = (plant.b1(), plant.b2(), plant.c1(), plant.c2());
    let (d12, d21) = (plant.d12(), plant.d21());
    let fail = |assumption, detail: String| SynthError::AssumptionViolated { assumption, detail };

    let d12_singular_values = dense::singular_values("D12", &d12)?;
    let d12_norm = d12_singular_values.first().copied().unwrap_or(0.0);
    if d12.ncols() > d12.nrows()
        || d12_singular_values
            .last()
            .is_none_or(|&s| s <= tol * d12_norm.max(f64::MIN_POSITIVE))
    {
        return Err(fail(
            Assumption::A3D12FullColumnRank,
            format!(
                "D12 is {}×{} with singular values {:?}",
                d12.nrows(),
                d12.ncols(),
                d12_singular_values
            ),
        ));
    }
    let d21_singular_values = dense::singular_values("D21", &d21)?;
    let d21_norm = d21_singular_values.first().copied().unwrap_or(0.0);
    if d21.nrows() > d21.ncols()
        || d21_singular_values
            .last()
            .is_none_or(|&s| s <= tol * d21_norm.max(f64::MIN_POSITIVE))
    {
        return Err(fail(
            Assumption::A4D21FullRowRank,
            format!(
                "D21 is {}×{} with singular values {:?}",
                d21.nrows(),
                d21.ncols(),
                d21_singular_values
            ),
        ));
    }

    let eigenvalues = crate::linalg::eigenvalues(a).map_err(error::linalg("eigenvalues of A"))?;
    let candidates: Vec<Complex64> = eigenvalues
        .iter()
        .copied()
        // Only modes on or right of the imaginary axis (to rounding, relative
        // to the mode's own size) need controllability from u; a slow stable
        // weight pole such as W_e's −0.025 must not be mistaken for one.
        .filter(|l| l.re >= -tol * l.norm().max(1.0) && l.im >= 0.0)
        .collect();
    let to_complex = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
    let ab_norm = hcat(&[a, &b2]).norm().max(f64::MIN_POSITIVE);
    let ac_norm = vcat(&[a, &c2]).norm().max(f64::MIN_POSITIVE);
    let mut a1_tested_modes = Vec::new();
    let mut a2_tested_modes = Vec::new();
    for &lambda in &candidates {
        let shifted = to_complex(a) - DMatrix::<Complex64>::identity(n, n) * lambda;
        let mut controllability = DMatrix::zeros(n, n + b2.ncols());
        controllability.view_mut((0, 0), (n, n)).copy_from(&shifted);
        controllability
            .view_mut((0, n), (n, b2.ncols()))
            .copy_from(&to_complex(&b2));
        let sigma = dense::min_singular_value_complex("[A − λI, B2]", &controllability)? / ab_norm;
        a1_tested_modes.push((lambda, sigma));
        if sigma <= tol {
            return Err(fail(
                Assumption::A1Stabilizable,
                format!(
                    "the mode λ = {lambda} (Re λ ≥ 0) is uncontrollable from u: σ_min[A − λI, B2]/‖[A B2]‖ = {sigma:e}"
                ),
            ));
        }
        let mut observability = DMatrix::zeros(n + c2.nrows(), n);
        observability.view_mut((0, 0), (n, n)).copy_from(&shifted);
        observability
            .view_mut((n, 0), (c2.nrows(), n))
            .copy_from(&to_complex(&c2));
        let sigma = dense::min_singular_value_complex("[A − λI; C2]", &observability)? / ac_norm;
        a2_tested_modes.push((lambda, sigma));
        if sigma <= tol {
            return Err(fail(
                Assumption::A2Detectable,
                format!(
                    "the mode λ = {lambda} (Re λ ≥ 0) is unobservable from y: σ_min[A − λI; C2]/‖[A; C2]‖ = {sigma:e}"
                ),
            ));
        }
    }

    let zeros_of = |b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>, what| {
        StateSpace::new(
            a.clone(),
            b.clone(),
            c.clone(),
            d.clone(),
            Domain::Continuous,
        )
        .and_then(|s| s.zeros())
        .map_err(error::lti(what))
    };
    let p12_zeros = zeros_of(&b2, &c1, &d12, "zeros of P12")?;
    let p21_zeros = zeros_of(&b1, &c2, &d21, "zeros of P21")?;
    let axis_distance = |z: &Complex64| z.re.abs() / z.norm().max(1.0);
    let mut min_zero_axis_distance = f64::INFINITY;
    for (zeros, assumption, what) in [
        (&p12_zeros, Assumption::A5NoImaginaryAxisZerosP12, "P12"),
        (&p21_zeros, Assumption::A6NoImaginaryAxisZerosP21, "P21"),
    ] {
        for z in zeros {
            let distance = axis_distance(z);
            min_zero_axis_distance = min_zero_axis_distance.min(distance);
            if distance <= tol {
                return Err(fail(
                    assumption,
                    format!(
                        "{what} has the invariant zero {z} on the imaginary axis (|Re z|/max(1, |z|) = {distance:e}); a weight with a pole on the axis (an integrator) causes this"
                    ),
                ));
            }
        }
    }
    Ok(AssumptionReport {
        a1_tested_modes,
        a2_tested_modes,
        d12_singular_values,
        d21_singular_values,
        p12_zeros,
        p21_zeros,
        min_zero_axis_distance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(num: &[f64], den: &[f64]) -> TransferFunction {
        TransferFunction::new(num.to_vec(), den.to_vec(), Domain::Continuous).unwrap()
    }

    fn ss(num: &[f64], den: &[f64]) -> StateSpace {
        StateSpace::from_transfer_function(&tf(num, den)).unwrap()
    }

    fn at(t: &TransferFunction, s: Complex64) -> Complex64 {
        t.eval(s)
    }

    /// A biproper plant with right-half-plane zeros (as the inverse Tustin
    /// map of a delayed model gives), G = 100(1 − s/200)²/((s + 1)(1 + s/200)),
    /// and a W_M of order 2.
    fn example() -> (TransferFunction, TransferFunction) {
        (
            tf(&[0.5, -200.0, 20000.0], &[1.0, 201.0, 200.0]),
            tf(&[0.5, 0.3, 0.1], &[0.02, 0.3, 1.0]),
        )
    }

    /// Regression: a plant realization with a large coupling entry made
    /// ‖A‖ ≈ 1e7, and the A1/A2 candidate test Re λ ≥ −tol·‖A‖ then took
    /// W_e's stable pole at −0.025 for a marginal mode and failed A1.
    #[test]
    fn regression_slow_stable_weight_pole_is_not_taken_for_marginal() {
        let g = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1000.0, 1e7, 0.0, -500.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[2e-4, 0.0]),
            DMatrix::from_element(1, 1, 0.0),
            Domain::Continuous,
        )
        .unwrap();
        let w_m = ss(&[0.2], &[1.0]);
        let plant = generalized_plant(&g, &w_m, &WeightsConfig::paper()).unwrap();
        assert!(plant.p.a.norm() > 1e6, "the regression needs a large ‖A‖");
        let report = check_hinf_assumptions(&plant).unwrap();
        assert!(
            report
                .a1_tested_modes
                .iter()
                .all(|(lambda, _)| lambda.re > -1e-3),
            "stable modes were PBH-tested: {:?}",
            report.a1_tested_modes
        );
    }

    #[test]
    fn plant_matches_the_transfer_matrix_of_eq_9() {
        let (g_tf, wm_tf) = example();
        let weights = WeightsConfig::paper();
        let we_tf = tf(&weights.performance.num, &weights.performance.den);
        let wu_tf = tf(&weights.control.num, &weights.control.den);
        let plant = generalized_plant(
            &StateSpace::from_transfer_function(&g_tf).unwrap(),
            &StateSpace::from_transfer_function(&wm_tf).unwrap(),
            &weights,
        )
        .unwrap();
        assert_eq!(plant.order(), 2 + 2 + 2 + 1);
        for omega in [0.0, 0.01, 0.3, 2.0, 40.0, 900.0] {
            let s = Complex64::new(0.0, omega);
            let (g, wm, we, wu) = (at(&g_tf, s), at(&wm_tf, s), at(&we_tf, s), at(&wu_tf, s));
            let one = Complex64::new(1.0, 0.0);
            let zero = Complex64::new(0.0, 0.0);
            let expected = [
                [zero, zero, one],
                [-we * g * wm, we, -we * g],
                [zero, zero, wu],
                [-g * wm, one, -g],
            ];
            let got = plant.p.eval(s).unwrap();
            for (i, row) in expected.iter().enumerate() {
                for (j, want) in row.iter().enumerate() {
                    let err = (got[(i, j)] - want).norm();
                    assert!(
                        err <= 1e-10 * (1.0 + want.norm()),
                        "ω = {omega}: P[{i},{j}] = {} vs {want}",
                        got[(i, j)]
                    );
                }
            }
        }
        // With u = K e: F_l(P, K) is eq. (9) with S = 1/(1 + GK).
        let k_tf = tf(&[2.0, 1.0], &[1.0, 0.0]);
        let closed = plant
            .close_loop(&StateSpace::from_transfer_function(&k_tf).unwrap())
            .unwrap();
        for omega in [0.05, 1.0, 30.0] {
            let s = Complex64::new(0.0, omega);
            let (g, wm, we, wu, k) = (
                at(&g_tf, s),
                at(&wm_tf, s),
                at(&we_tf, s),
                at(&wu_tf, s),
                at(&k_tf, s),
            );
            let sens = Complex64::new(1.0, 0.0) / (g * k + 1.0);
            let ks = k * sens;
            let expected = [
                [-ks * wm * g, ks],
                [-we * sens * wm * g, we * sens],
                [-wu * ks * wm * g, wu * ks],
            ];
            let got = closed.eval(s).unwrap();
            for (i, row) in expected.iter().enumerate() {
                for (j, want) in row.iter().enumerate() {
                    assert!((got[(i, j)] - want).norm() <= 1e-9 * (1.0 + want.norm()));
                }
            }
        }
    }

    #[test]
    fn low_frequency_limit_is_the_minimum_over_constant_gains() {
        let (g_tf, wm_tf) = example();
        let plant = generalized_plant(
            &StateSpace::from_transfer_function(&g_tf).unwrap(),
            &StateSpace::from_transfer_function(&wm_tf).unwrap(),
            &WeightsConfig::paper(),
        )
        .unwrap();
        let limit = plant.low_frequency_limit.unwrap();
        assert!((limit.plant_dc_gain - 100.0).abs() < 1e-9);
        assert!((limit.performance_weight_dc - 1000.0).abs() < 1e-9);
        assert!((limit.control_weight_dc - 1.1).abs() < 1e-12);
        // Brute force over real and complex k = K(0) on a fine polar grid.
        let (a, b, g) = (1000.0, 1.1, 100.0);
        let mut best = f64::INFINITY;
        for i in 0..4000 {
            // The optimal real k is g·a²/b² ≈ 8e7.
            let magnitude = 10f64.powf(-4.0 + 14.0 * i as f64 / 4000.0);
            for j in 0..64 {
                let k = Complex64::from_polar(magnitude, std::f64::consts::TAU * j as f64 / 64.0);
                let den = (k * g + 1.0).norm();
                let value = ((a * a + b * b * k.norm_sqr()).sqrt()) / den;
                best = best.min(value);
            }
        }
        assert!(limit.performance_lower_bound <= best * (1.0 + 1e-12));
        assert!(
            best <= limit.performance_lower_bound * (1.0 + 1e-3),
            "{best}"
        );
    }

    /// M(0) of the paper's structure under integral action (module docs of
    /// [`DcFloor`]): rows (u_Δ, z_e, z_u), columns (y_Δ, r).
    fn rank_one_limit(g: f64, w_m: f64, w_u: f64) -> [[f64; 2]; 3] {
        [[-w_m, 1.0 / g], [0.0, 0.0], [-w_u * w_m, w_u / g]]
    }

    #[test]
    fn dc_floor_is_the_rank_one_closed_form() {
        let weights = WeightsConfig::paper();
        let w_u_dc = weights.control.num[1] / weights.control.den[1];
        // The example, a plant with a negative DC gain, and the reference
        // spool valve.
        let (g_tf, wm_tf) = example();
        let negative = tf(&[-3.0, -6.0], &[1.0, 3.0, 2.0]);
        let (g_ref, wm_ref) = crate::synth::models::spool_reference_models().unwrap();
        let (g_ref, wm_ref) = continuous_models(&g_ref, &wm_ref, None).unwrap();
        let cases = [
            (
                StateSpace::from_transfer_function(&g_tf).unwrap(),
                StateSpace::from_transfer_function(&wm_tf).unwrap(),
            ),
            (
                StateSpace::from_transfer_function(&negative).unwrap(),
                StateSpace::from_transfer_function(&wm_tf).unwrap(),
            ),
            (g_ref, wm_ref),
        ];
        for (g, w_m) in &cases {
            let plant = generalized_plant(g, w_m, &weights).unwrap();
            let floor = plant.dc_floor().unwrap();
            let floor = floor.floor().expect("a finite DC gain gives a floor");
            assert!(!floor.pole_at_dc);
            let (g0, wm0) = (g.dc_gain().unwrap()[(0, 0)], w_m.dc_gain().unwrap()[(0, 0)]);
            let expected = rank_one_limit(g0, wm0, w_u_dc);
            for (i, row) in expected.iter().enumerate() {
                for (j, want) in row.iter().enumerate() {
                    let got = floor.limit[i][j];
                    assert!(
                        (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                        "M(0)[{i},{j}] = {got} vs {want}"
                    );
                }
            }
            // μ of the rank-one M(0) = Σ‖a_i‖‖b_i‖ = |W_M(0)| + |W_u(0)|/|G(0)|,
            // against the crate's upper bound.
            let closed_form = wm0.abs() + w_u_dc / g0.abs();
            assert!(
                (floor.value - closed_form).abs() <= 1e-6 * closed_form,
                "floor {} vs closed form {closed_form}",
                floor.value
            );
        }
    }

    #[test]
    fn dc_floor_limit_is_the_closed_loop_of_an_integrating_controller() {
        // Independent of the DC equations: F_l(P, K) for a PI controller
        // K = 0.002(s + 1)/s at ω → 0.
        let (g_tf, wm_tf) = example();
        let plant = generalized_plant(
            &StateSpace::from_transfer_function(&g_tf).unwrap(),
            &StateSpace::from_transfer_function(&wm_tf).unwrap(),
            &WeightsConfig::paper(),
        )
        .unwrap();
        let k = ss(&[0.002, 0.002], &[1.0, 0.0]);
        let closed = plant.close_loop(&k).unwrap();
        assert!(closed.is_stable().unwrap(), "the PI loop must be stable");
        let floor = plant.dc_floor().unwrap();
        let limit = &floor.floor().unwrap().limit;
        let m = closed.eval(Complex64::new(0.0, 1e-10)).unwrap();
        for (i, row) in limit.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                assert!(
                    (m[(i, j)] - want).norm() <= 1e-5 * (1.0 + want.abs()),
                    "F_l(P, K)(j·1e-10)[{i},{j}] = {} vs M(0) = {want}",
                    m[(i, j)]
                );
            }
        }
    }

    #[test]
    fn dc_floor_of_an_integrating_plant_is_the_uncertainty_alone() {
        // G = 5/(s(0.1s + 1)) has no P(0); 1/G(0) = 0, so the control term
        // of the floor vanishes and M(0) = [−W_M 0; 0 0; −W_u W_M 0].
        let g = ss(&[5.0], &[0.1, 1.0, 0.0]);
        let w_m = ss(&[0.2, 0.3], &[0.01, 1.0]);
        let weights = WeightsConfig::paper();
        let plant = generalized_plant(&g, &w_m, &weights).unwrap();
        let floor = plant.dc_floor().unwrap();
        let floor = floor.floor().expect("the DC equations are regular");
        assert!(floor.pole_at_dc);
        let w_u_dc = weights.control.num[1] / weights.control.den[1];
        let expected = [[-0.3, 0.0], [0.0, 0.0], [-w_u_dc * 0.3, 0.0]];
        for (i, row) in expected.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                let got = floor.limit[i][j];
                assert!(
                    (got - want).abs() <= 1e-9,
                    "M(0)[{i},{j}] = {got} vs {want}"
                );
            }
        }
        assert!((floor.value - 0.3).abs() <= 1e-6, "{}", floor.value);
    }

    #[test]
    fn no_dc_floor_when_the_plant_blocks_dc() {
        // G = s/(s + 1)² has a zero at s = 0: integral action cannot make
        // the error vanish, R(0) is singular and no floor is claimed.
        let g = ss(&[1.0, 0.0], &[1.0, 2.0, 1.0]);
        let w_m = ss(&[0.2], &[1.0]);
        let plant = generalized_plant(&g, &w_m, &WeightsConfig::paper()).unwrap();
        match plant.dc_floor().unwrap() {
            DcFloorOutcome::Unavailable { reason } => {
                assert!(reason.contains("singular"), "{reason}")
            }
            other => panic!("expected no floor, got {other:?}"),
        }
    }

    #[test]
    fn continuous_models_invert_tustin() {
        let ts = 0.01;
        let g_c = ss(&[-0.5, 100.0], &[0.01, 1.1, 1.0]);
        let wm_c = ss(&[0.5, 0.3, 0.1], &[0.02, 0.3, 1.0]);
        let g_d = g_c
            .c2d_tustin(ts, None)
            .unwrap()
            .to_transfer_function()
            .unwrap();
        let wm_d = wm_c
            .c2d_tustin(ts, None)
            .unwrap()
            .to_transfer_function()
            .unwrap();
        let (g, wm) = continuous_models(&g_d, &wm_d, None).unwrap();
        for omega in [0.1, 10.0, 250.0] {
            let s = Complex64::new(0.0, omega);
            for (got, want) in [(&g, &g_c), (&wm, &wm_c)] {
                let (x, y) = (got.eval(s).unwrap()[(0, 0)], want.eval(s).unwrap()[(0, 0)]);
                assert!((x - y).norm() <= 1e-8 * y.norm());
            }
        }
        // A delay z⁻¹ maps to (1 − sTs/2)/(1 + sTs/2): biproper with a zero at 2/Ts.
        let delay = TransferFunction::from_z_inverse(&[0.0, 1.0], &[1.0], ts).unwrap();
        let (d, _) = continuous_models(&delay, &wm_d, None).unwrap();
        assert!((d.d[(0, 0)] + 1.0).abs() < 1e-12);
        let zeros = d.zeros().unwrap();
        assert_eq!(zeros.len(), 1);
        assert!((zeros[0].re - 2.0 / ts).abs() < 1e-9 && zeros[0].im.abs() < 1e-9);
        // Mismatched sample times are an error.
        let other = TransferFunction::from_z_inverse(&[1.0], &[1.0, -0.5], 0.02).unwrap();
        assert!(matches!(
            continuous_models(&g_d, &other, None),
            Err(SynthError::SampleTimeMismatch { .. })
        ));
        assert!(matches!(
            continuous_models(&g_d, &tf(&[1.0], &[1.0, 1.0]), None),
            Err(SynthError::WrongDomain { .. })
        ));
    }

    #[test]
    fn default_plant_satisfies_the_assumptions() {
        let (g_tf, wm_tf) = example();
        let plant = generalized_plant(
            &StateSpace::from_transfer_function(&g_tf).unwrap(),
            &StateSpace::from_transfer_function(&wm_tf).unwrap(),
            &WeightsConfig::paper(),
        )
        .unwrap();
        let report = check_hinf_assumptions(&plant).unwrap();
        // D12 = [1; 0; 0.11]: σ = √(1 + 0.0121). D21 = [−G(∞)W_M(∞), 1].
        assert!((report.d12_singular_values[0] - (1.0f64 + 0.0121).sqrt()).abs() < 1e-12);
        let gm: f64 = 0.5 * (0.5 / 0.02);
        assert!((report.d21_singular_values[0] - (1.0 + gm * gm).sqrt()).abs() < 1e-9);
        // The zeros of P21 include the pole of W_u (its state is not driven by w).
        assert!(report.p21_zeros.iter().any(|z| (z.re + 5.0).abs() < 1e-8));
        assert!(report.min_zero_axis_distance > 1e-3);
    }

    /// A one-disturbance, one-control plant with one error and one
    /// measurement from its blocks (row-major).
    #[allow(clippy::too_many_arguments)]
    fn small_plant(
        n: usize,
        a: &[f64],
        b1: &[f64],
        b2: &[f64],
        c1: &[f64],
        c2: &[f64],
        d12: f64,
        d21: f64,
    ) -> GeneralizedPlant {
        let b = hcat(&[
            &DMatrix::from_column_slice(n, 1, b1),
            &DMatrix::from_column_slice(n, 1, b2),
        ]);
        let c = vcat(&[
            &DMatrix::from_row_slice(1, n, c1),
            &DMatrix::from_row_slice(1, n, c2),
        ]);
        let d = DMatrix::from_row_slice(2, 2, &[0.0, d12, d21, 0.0]);
        let p = StateSpace::new(
            DMatrix::from_row_slice(n, n, a),
            b,
            c,
            d,
            Domain::Continuous,
        )
        .unwrap();
        let structure = BlockStructure::new(vec![FullBlock { rows: 1, cols: 1 }]).unwrap();
        GeneralizedPlant::new(p, 1, 1, 1, 1, structure, vec![], vec![]).unwrap()
    }

    fn failed(plant: &GeneralizedPlant) -> Assumption {
        match check_hinf_assumptions(plant) {
            Err(SynthError::AssumptionViolated { assumption, .. }) => assumption,
            other => panic!("expected an assumption violation, got {other:?}"),
        }
    }

    #[test]
    fn each_violated_assumption_is_named() {
        let a = [1.0, 0.0, 0.0, -1.0];
        // The unstable mode λ = 1 is not reached by u.
        let p = small_plant(
            2,
            &a,
            &[1.0, 1.0],
            &[0.0, 1.0],
            &[1.0, 1.0],
            &[1.0, 1.0],
            1.0,
            1.0,
        );
        assert_eq!(failed(&p), Assumption::A1Stabilizable);
        // … or not seen by y.
        let p = small_plant(
            2,
            &a,
            &[1.0, 1.0],
            &[1.0, 1.0],
            &[1.0, 1.0],
            &[0.0, 1.0],
            1.0,
            1.0,
        );
        assert_eq!(failed(&p), Assumption::A2Detectable);
        let p = small_plant(
            2,
            &a,
            &[1.0, 1.0],
            &[1.0, 1.0],
            &[1.0, 1.0],
            &[1.0, 1.0],
            0.0,
            1.0,
        );
        assert_eq!(failed(&p), Assumption::A3D12FullColumnRank);
        let p = small_plant(
            2,
            &a,
            &[1.0, 1.0],
            &[1.0, 1.0],
            &[1.0, 1.0],
            &[1.0, 1.0],
            1.0,
            0.0,
        );
        assert_eq!(failed(&p), Assumption::A4D21FullRowRank);
        // P12 = 1 − 1/(s + 1) = s/(s + 1): a zero at s = 0.
        let p = small_plant(1, &[-1.0], &[1.0], &[1.0], &[-1.0], &[1.0], 1.0, 1.0);
        assert_eq!(failed(&p), Assumption::A5NoImaginaryAxisZerosP12);
        // P21 likewise.
        let p = small_plant(1, &[-1.0], &[1.0], &[1.0], &[1.0], &[-1.0], 1.0, 1.0);
        assert_eq!(failed(&p), Assumption::A6NoImaginaryAxisZerosP21);
        // A well-posed one passes.
        let p = small_plant(1, &[-1.0], &[1.0], &[1.0], &[1.0], &[1.0], 1.0, 1.0);
        let report = check_hinf_assumptions(&p).unwrap();
        assert!((report.p12_zeros[0].re + 2.0).abs() < 1e-12);
    }

    #[test]
    fn d_scaling_scales_the_uncertainty_channel() {
        let (g_tf, wm_tf) = example();
        let plant = generalized_plant(
            &StateSpace::from_transfer_function(&g_tf).unwrap(),
            &StateSpace::from_transfer_function(&wm_tf).unwrap(),
            &WeightsConfig::paper(),
        )
        .unwrap();
        let d_tf = tf(&[2.0, 3.0], &[1.0, 5.0]);
        let scaled = plant
            .scaled(&[StateSpace::from_transfer_function(&d_tf).unwrap()])
            .unwrap();
        assert_eq!(scaled.order(), plant.order() + 2);
        for omega in [0.0, 0.7, 20.0] {
            let s = Complex64::new(0.0, omega);
            let d = at(&d_tf, s);
            let (p, q) = (plant.p.eval(s).unwrap(), scaled.p.eval(s).unwrap());
            for i in 0..4 {
                for j in 0..3 {
                    let left = if i == 0 { d } else { Complex64::new(1.0, 0.0) };
                    let right = if j == 0 { d } else { Complex64::new(1.0, 0.0) };
                    let want = left * p[(i, j)] / right;
                    assert!((q[(i, j)] - want).norm() <= 1e-10 * (1.0 + want.norm()));
                }
            }
        }
        // A non-minimum-phase scaling has no stable inverse.
        let bad = StateSpace::from_transfer_function(&tf(&[1.0, -3.0], &[1.0, 5.0])).unwrap();
        assert!(plant.scaled(&[bad]).is_err());
        assert!(plant.scaled(&[]).is_err());
    }
}
