//! One γ of the iteration: the two Riccati equations, the tests that decide
//! feasibility, and the central controller in observer form.
//!
//! # The Riccati equations (\[GD88\], general D11; \[ZDG96\] ch. 16 for
//! D11 = 0, ch. 17 in general; SLICOT SB10QD)
//! On the normalized plant (D̃12 = [0; I], D̃21 = [0 I], D̃22 = 0) with
//! D1• = [D11 D12], D•1 = [D11; D21], B = [B1 B2], C = [C1; C2]:
//!
//! ```text
//! R  = D1•ᵀD1• − diag(γ²I_m1, 0)         R̃ = D•1D•1ᵀ − diag(γ²I_p1, 0)
//! X∞ = Ric [ A − B R⁻¹ D1•ᵀC1        −B R⁻¹ Bᵀ                     ]
//!          [ −C1ᵀ(I − D1• R⁻¹ D1•ᵀ)C1   −(A − B R⁻¹ D1•ᵀC1)ᵀ       ]
//! Y∞ = Ric [ (A − B1 D•1ᵀ R̃⁻¹ C)ᵀ      −Cᵀ R̃⁻¹ C                   ]
//!          [ −B1(I − D•1ᵀ R̃⁻¹ D•1)B1ᵀ   −(A − B1 D•1ᵀ R̃⁻¹ C)       ]
//! F  = −R⁻¹(D1•ᵀC1 + BᵀX∞) = [F11; F12; F2]
//! L  = −(B1 D•1ᵀ + Y∞Cᵀ) R̃⁻¹ = [L11 L12 L2]
//! ```
//!
//! (each as `linalg::care`: AᵀX + XA − XRX + Q = 0 with R indefinite). A γ
//! admits a controller with ‖T_zw‖∞ < γ iff γ > max(σ̄[D1111 D1112],
//! σ̄[D1111; D1121]), both Hamiltonians are in dom(Ric) (no imaginary-axis
//! eigenvalues, a stabilizing solution), X∞ ≥ 0, Y∞ ≥ 0 and
//! ρ(X∞Y∞) < γ² (\[GD88\]; \[ZDG96\] ch. 16–17). muplc adds the independent test of
//! [`super`]: the closed loop with the controller below is stable and its
//! ‖T_zw‖∞ is ≤ γ(1 + tol).
//!
//! # The central controller in observer form
//! \[GD88\] gives the central controller (Φ = 0) with
//! Z∞ = (I − γ⁻²Y∞X∞)⁻¹ on the input side:
//!
//! ```text
//! D̂11 = −D1121 D1111ᵀ(γ²I − D1111 D1111ᵀ)⁻¹ D1112 − D1122
//! Â = A + BF + B̂1 D̂21⁻¹ Ĉ2,  B̂1 = −Z∞L2 + Z∞(B2 + L12) D̂11,
//! Ĉ1 = F2 − D̂11(C2 + F12),  D̂21⁻¹Ĉ2 = −(C2 + F12).
//! ```
//!
//! In the state p with x̂ = Z∞ p this controller is (the identity follows
//! from the two Riccati equations and holds for any D11; see the tests)
//!
//! ```text
//! p' = (A + L1 C1 + L2 C2) p + (B2 + L12) u − L2 y,   u = Ĉ1 Z∞ p + D̂11 y,
//! ```
//!
//! an output estimator that injects the predicted errors C1 p + D12 u and
//! the innovation C2 p − y: the form the paper's eqs. (16)–(19) write as
//! A_K = A + HC + (B2 + H12)F2 Z∞ (for D11 = 0, where Ĉ1 = F2). Undoing
//! the normalization (H1 = L1 Q12ᵀ, H2 = L2 T_y, so L12 T_u⁻¹ = H1 D12) and
//! the loop shift of D22 (\[SLC89\]: the plant's y contains D22 u, which the
//! estimator predicts with gain H2) gives, in the plant's own channels,
//!
//! ```text
//! p' = (A + H1 C1 + H2 C2) p + (B2 + H1 D12 + H2 D22) u − H2 y
//! u  = C_K p + D_K y,   C_K = (I + D_K₀ D22)⁻¹ T_u Ĉ1 Z∞,
//!                       D_K = (I + D_K₀ D22)⁻¹ D_K₀,  D_K₀ = T_u D̂11 T_y,
//! ```
//!
//! i.e. A_K = Ā_K + (B2 + H1 D12 + H2 D22) C_K and
//! B_K = −H2 + (B2 + H1 D12 + H2 D22) D_K with Ā_K = A + HC: the three
//! control terms are the paper's B2, H12 and −m r21 H2 (\[paper\] eq. (19),
//! Table 2).
//!
//! # References
//! - \[GD88\] (general D11); \[DGKF89\] (the D11 = 0 case); \[ZDG96\] ch. 16
//!   (observer structure of the central controller), ch. 17 (general case,
//!   loop shifting).
//! - \[SLC89\] (loop shifting); SLICOT SB10QD/SB10RD.
//! - \[paper\] eqs. (16)–(21), Table 2.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::normalize::NormalizedPlant;
use crate::linalg::{CareOptions, care_with_options};
use crate::lti::{Domain, LtiError, StateSpace};
use crate::synth::dense::{self, hcat, vcat};
use crate::synth::generalized_plant::GeneralizedPlant;
use crate::synth::options::SynthesisOptions;

/// Why a γ was accepted or rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum GammaVerdict {
    /// Every test passed.
    Feasible,
    /// γ ≤ the direct-feedthrough bound max(σ̄[D1111 D1112], σ̄[D1111; D1121]).
    BelowFeedthroughBound { bound: f64 },
    /// The X∞ Riccati equation has no (trustworthy) stabilizing solution:
    /// the Hamiltonian has imaginary-axis eigenvalues, its stable subspace
    /// is not a graph, or the refined solution's residual is too large.
    XRiccati { reason: String },
    /// The same for Y∞.
    YRiccati { reason: String },
    /// X∞ is not positive semidefinite.
    XIndefinite { min_eigenvalue: f64, norm: f64 },
    /// Y∞ is not positive semidefinite.
    YIndefinite { min_eigenvalue: f64, norm: f64 },
    /// ρ(X∞Y∞) ≥ γ².
    SpectralRadius { rho_xy: f64, gamma_squared: f64 },
    /// The controller formulas broke down (I − γ⁻²Y∞X∞ or I + D_K D22
    /// singular to working precision).
    ControllerBreakdown { reason: String },
    /// The closed loop F_l(P, K) has a pole with Re λ ≥ 0.
    ClosedLoopUnstable { pole_re: f64, pole_im: f64 },
    /// The closed loop's ‖T_zw‖∞ exceeds γ(1 + tolerance).
    ClosedLoopNormTooLarge { norm: f64, limit: f64 },
    /// A numerical kernel failed (eigenvalues, SVD, norm iteration).
    NumericalFailure { reason: String },
}

impl GammaVerdict {
    pub fn is_feasible(&self) -> bool {
        matches!(self, GammaVerdict::Feasible)
    }
}

impl std::fmt::Display for GammaVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GammaVerdict::Feasible => write!(f, "feasible"),
            GammaVerdict::BelowFeedthroughBound { bound } => write!(
                f,
                "γ is not above the direct-feedthrough bound {bound:e} (no controller changes that part of D11)"
            ),
            GammaVerdict::XRiccati { reason } => {
                write!(f, "X∞ Riccati equation: {reason}")
            }
            GammaVerdict::YRiccati { reason } => {
                write!(f, "Y∞ Riccati equation: {reason}")
            }
            GammaVerdict::XIndefinite {
                min_eigenvalue,
                norm,
            } => write!(
                f,
                "X∞ is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e}, ‖X∞‖₂ = {norm:e})"
            ),
            GammaVerdict::YIndefinite {
                min_eigenvalue,
                norm,
            } => write!(
                f,
                "Y∞ is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e}, ‖Y∞‖₂ = {norm:e})"
            ),
            GammaVerdict::SpectralRadius {
                rho_xy,
                gamma_squared,
            } => write!(f, "ρ(X∞Y∞) = {rho_xy:e} ≥ γ² = {gamma_squared:e}"),
            GammaVerdict::ControllerBreakdown { reason } => {
                write!(f, "controller formulas broke down: {reason}")
            }
            GammaVerdict::ClosedLoopUnstable { pole_re, pole_im } => write!(
                f,
                "the closed loop is unstable (pole {pole_re:e} {:+e}j) although the Riccati tests passed",
                pole_im
            ),
            GammaVerdict::ClosedLoopNormTooLarge { norm, limit } => write!(
                f,
                "the closed loop's ‖T_zw‖∞ = {norm:e} exceeds γ(1 + tol) = {limit:e} although the Riccati tests passed"
            ),
            GammaVerdict::NumericalFailure { reason } => write!(f, "numerical failure: {reason}"),
        }
    }
}

/// The names of the control terms, in the order the observer form lists
/// them: B2, H12 = H1·D12 and H2D22 = H2·D22 (the paper's −m r21 H2). A
/// config naming M by its terms is checked against them when it is loaded.
pub const CONTROL_TERM_NAMES: [&str; 3] = ["B2", "H12", "H2D22"];

/// A named coefficient of the control u in the controller's state equation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlTerm {
    /// "B2", "H12" (= H1·D12) or "H2D22" (= H2·D22, the paper's −m r21 H2):
    /// ASCII, since the chosen subset is named in the generated code.
    pub name: String,
    /// n_K × n_u.
    pub matrix: DMatrix<f64>,
}

/// The controller as an observer with state feedback (\[paper\] eqs.
/// (16)–(21); module docs):
///
/// ```text
/// p' = A_K p + B_K e,   u = C_K p + D_K e,
/// A_K = Ā_K + (Σ_i term_i) C_K,   B_K = B̄_K + (Σ_i term_i) D_K,
/// Ā_K = A + H C,   B̄_K = −H2,
/// ```
///
/// where e is the plant's measurement (for the spool valve e = r − y), A, C
/// are the generalized plant's matrices in the scaled state (x =
/// diag(`state_scaling`) p at the estimator's fixed point), H = [H1 H2] the
/// observer gain on (z, y), and the control terms are B2, H1·D12 and H2·D22.
/// Replacing u = C_K p + D_K e in the terms by the saturated control is the
/// anti-windup modification of \[paper\] §4 (Theorem 2 with M = a subset of
/// the terms).
///
/// Correspondence with the paper's symbols (SISO u and e, eqs. (16)–(21)):
/// the paper's normalized quantities carry the factors r12 and r21 that are
/// undone here, so its B2 + H12 − m r21 H2 (which multiplies F2 Z∞ = ũ)
/// equals r12·(B2 + H1D12 + H2D22) here when its r12 is the gain from u to
/// ũ; `m` is reported as the paper defines it, m = −D22·r12 (eq. (21) with
/// M = (I + D̃22 D̃)⁻¹).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObserverForm {
    pub a_k: DMatrix<f64>,
    pub b_k: DMatrix<f64>,
    pub c_k: DMatrix<f64>,
    pub d_k: DMatrix<f64>,
    /// Ā_K = A + H C: A_K without its dependence on the control.
    pub a_bar: DMatrix<f64>,
    /// B̄_K = −H2: B_K without its dependence on the control.
    pub b_bar: DMatrix<f64>,
    /// B2, H12 = H1·D12, H2·D22 (those that are identically zero too).
    pub control_terms: Vec<ControlTerm>,
    /// F = [F1; F2] in the plant's channels (rows w then u): the worst-case
    /// disturbance F1 x̂ and the state feedback u = F2 x̂ (x̂ = Z∞ p).
    pub state_feedback: DMatrix<f64>,
    /// H = [H1 H2] (columns z then y): the observer gain.
    pub observer_gain: DMatrix<f64>,
    /// Z∞ = (I − γ⁻²Y∞X∞)⁻¹.
    pub z_inf: DMatrix<f64>,
    /// X∞ and Y∞ in the scaled state.
    pub x_inf: DMatrix<f64>,
    pub y_inf: DMatrix<f64>,
    /// The state scaling of the plant the controller was built on:
    /// A = diag(t)⁻¹ A_P diag(t).
    pub state_scaling: DVector<f64>,
    /// Singular values of D12 and D21 (the paper's r12 and r21).
    pub r12: Vec<f64>,
    pub r21: Vec<f64>,
    /// The paper's m = −D22·r12 (SISO u and y), None otherwise.
    pub m: Option<f64>,
}

/// What one γ produced.
#[derive(Debug, Clone)]
pub(crate) struct GammaOutcome {
    pub verdict: GammaVerdict,
    pub rho_xy: Option<f64>,
    pub x_residual: Option<f64>,
    pub y_residual: Option<f64>,
    pub closed_loop_norm: Option<f64>,
    pub closed_loop_peak_frequency: Option<f64>,
    pub controller: Option<(StateSpace, ObserverForm)>,
}

impl GammaOutcome {
    fn rejected(verdict: GammaVerdict) -> Self {
        GammaOutcome {
            verdict,
            rho_xy: None,
            x_residual: None,
            y_residual: None,
            closed_loop_norm: None,
            closed_loop_peak_frequency: None,
            controller: None,
        }
    }
}

/// The Riccati solutions and gains at one γ, normalized coordinates.
#[derive(Debug, Clone)]
pub(crate) struct RiccatiSolution {
    pub x: DMatrix<f64>,
    pub y: DMatrix<f64>,
    pub x_residual: f64,
    pub y_residual: f64,
    pub rho_xy: f64,
    /// (m1 + m2) × n.
    pub f: DMatrix<f64>,
    /// n × (p1 + p2).
    pub l: DMatrix<f64>,
}

fn solve(m: &DMatrix<f64>, rhs: &DMatrix<f64>, what: &str) -> Result<DMatrix<f64>, GammaVerdict> {
    let breakdown = || GammaVerdict::ControllerBreakdown {
        reason: format!("{what} is singular"),
    };
    let lu = m.clone().lu();
    let x = lu.solve(rhs).ok_or_else(breakdown)?;
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(breakdown())
    }
}

fn numerical(e: impl std::fmt::Display) -> GammaVerdict {
    GammaVerdict::NumericalFailure {
        reason: e.to_string(),
    }
}

fn symmetric(m: DMatrix<f64>) -> DMatrix<f64> {
    (&m + m.transpose()) * 0.5
}

/// The smallest eigenvalue and the 2-norm of a symmetric matrix.
fn extreme_eigenvalues(what: &'static str, m: &DMatrix<f64>) -> Result<(f64, f64), GammaVerdict> {
    let eig = dense::symmetric_eigenvalues(what, m).map_err(numerical)?;
    let min = eig.first().copied().unwrap_or(0.0);
    let max_abs = eig.iter().map(|v| v.abs()).fold(0.0, f64::max);
    Ok((min, max_abs))
}

/// ρ(XY) for symmetric positive semidefinite X and Y: the largest
/// eigenvalue of X^{1/2} Y X^{1/2} (negative rounding in X is clipped).
fn spectral_radius_xy(x: &DMatrix<f64>, y: &DMatrix<f64>) -> Result<f64, GammaVerdict> {
    let n = x.nrows();
    if n == 0 {
        return Ok(0.0);
    }
    let eig = nalgebra::SymmetricEigen::try_new(symmetric(x.clone()), f64::EPSILON, 100 * (n + 10))
        .ok_or_else(|| numerical("the eigenvalues of X∞ did not converge"))?;
    let root = eig.eigenvalues.map(|v| v.max(0.0).sqrt());
    let x_half = &eig.eigenvectors * DMatrix::from_diagonal(&root) * eig.eigenvectors.transpose();
    let m = &x_half * y * &x_half;
    let (_, rho) = extreme_eigenvalues("X∞^½ Y∞ X∞^½", &m)?;
    Ok(rho)
}

/// A γ the Riccati tests rejected, with what was computed before.
#[derive(Debug, Clone)]
pub(crate) struct Rejection {
    pub verdict: GammaVerdict,
    pub x_residual: Option<f64>,
    pub y_residual: Option<f64>,
    pub rho_xy: Option<f64>,
}

impl From<GammaVerdict> for Rejection {
    fn from(verdict: GammaVerdict) -> Self {
        Rejection {
            verdict,
            x_residual: None,
            y_residual: None,
            rho_xy: None,
        }
    }
}

/// The Riccati part of one γ (module docs).
pub(crate) fn riccati(
    plant: &NormalizedPlant,
    gamma: f64,
    options: &SynthesisOptions,
) -> Result<RiccatiSolution, Rejection> {
    let (m1, m2, p1, p2) = (plant.m1, plant.m2, plant.p1, plant.p2);
    let bound = plant.feedthrough_bound().map_err(numerical)?;
    if gamma <= bound {
        return Err(GammaVerdict::BelowFeedthroughBound { bound }.into());
    }
    let g2 = gamma * gamma;
    let a = &plant.a;
    let (b1, b2, c1, c2) = (&plant.b1n, &plant.b2n, &plant.c1n, &plant.c2n);
    let d11 = &plant.d11n;
    let mut d12 = DMatrix::zeros(p1, m2);
    d12.view_mut((p1 - m2, 0), (m2, m2))
        .copy_from(&DMatrix::identity(m2, m2));
    let mut d21 = DMatrix::zeros(p2, m1);
    d21.view_mut((0, m1 - p2), (p2, p2))
        .copy_from(&DMatrix::identity(p2, p2));
    let b = hcat(&[b1, b2]);
    let c = vcat(&[c1, c2]);
    let care_options = CareOptions {
        imaginary_axis_tolerance: options.imaginary_axis_tolerance,
        ..CareOptions::default()
    };

    // X∞: the H∞ Hamiltonian with R ([GD88]).
    let d1_dot = hcat(&[d11, &d12]);
    let mut r = d1_dot.transpose() * &d1_dot;
    for i in 0..m1 {
        r[(i, i)] -= g2;
    }
    let r_inv_d1t_c1 = solve(&r, &(d1_dot.transpose() * c1), "R")?;
    let r_inv_bt = solve(&r, &b.transpose(), "R")?;
    let a_x = a - &b * &r_inv_d1t_c1;
    let q_x = symmetric(c1.transpose() * c1 - c1.transpose() * &d1_dot * &r_inv_d1t_c1);
    let r_x = symmetric(&b * &r_inv_bt);
    let x_solution =
        care_with_options(&a_x, &q_x, &r_x, &care_options).map_err(|e| GammaVerdict::XRiccati {
            reason: e.to_string(),
        })?;
    let x = x_solution.x;

    // Y∞, the dual.
    let d_dot1 = vcat(&[d11, &d21]);
    let mut r_tilde = &d_dot1 * d_dot1.transpose();
    for i in 0..p1 {
        r_tilde[(i, i)] -= g2;
    }
    let rt_inv_c = solve(&r_tilde, &c, "R̃")?;
    let rt_inv_d1_b1t = solve(&r_tilde, &(&d_dot1 * b1.transpose()), "R̃")?;
    let a_y = (a - b1 * d_dot1.transpose() * &rt_inv_c).transpose();
    let q_y = symmetric(b1 * b1.transpose() - b1 * d_dot1.transpose() * &rt_inv_d1_b1t);
    let r_y = symmetric(c.transpose() * &rt_inv_c);
    let y_solution =
        care_with_options(&a_y, &q_y, &r_y, &care_options).map_err(|e| GammaVerdict::YRiccati {
            reason: e.to_string(),
        })?;
    let y = y_solution.x;
    let reject = |verdict, rho_xy| Rejection {
        verdict,
        x_residual: Some(x_solution.residual),
        y_residual: Some(y_solution.residual),
        rho_xy,
    };

    let tol = options.semidefinite_tolerance;
    let (x_min, x_norm) = extreme_eigenvalues("X∞", &x).map_err(|v| reject(v, None))?;
    if x_min < -tol * x_norm {
        return Err(reject(
            GammaVerdict::XIndefinite {
                min_eigenvalue: x_min,
                norm: x_norm,
            },
            None,
        ));
    }
    let (y_min, y_norm) = extreme_eigenvalues("Y∞", &y).map_err(|v| reject(v, None))?;
    if y_min < -tol * y_norm {
        return Err(reject(
            GammaVerdict::YIndefinite {
                min_eigenvalue: y_min,
                norm: y_norm,
            },
            None,
        ));
    }
    let rho_xy = spectral_radius_xy(&x, &y).map_err(|v| reject(v, None))?;
    if rho_xy >= g2 {
        return Err(reject(
            GammaVerdict::SpectralRadius {
                rho_xy,
                gamma_squared: g2,
            },
            Some(rho_xy),
        ));
    }
    // F = −R⁻¹(D1•ᵀC1 + BᵀX), L = −(B1 D•1ᵀ + Y Cᵀ) R̃⁻¹ (R̃ symmetric).
    let f = -(r_inv_d1t_c1 + r_inv_bt * &x);
    let l = -(rt_inv_d1_b1t.transpose() + (rt_inv_c * &y).transpose());
    Ok(RiccatiSolution {
        x,
        y,
        x_residual: x_solution.residual,
        y_residual: y_solution.residual,
        rho_xy,
        f,
        l,
    })
}

/// The central controller of module docs from the Riccati solution.
pub(crate) fn central_controller(
    plant: &NormalizedPlant,
    solution: &RiccatiSolution,
    gamma: f64,
) -> Result<(StateSpace, ObserverForm), GammaVerdict> {
    let (m1, m2, p1, p2) = (plant.m1, plant.m2, plant.p1, plant.p2);
    let n = plant.order();
    let g2 = gamma * gamma;
    let (f, l) = (&solution.f, &solution.l);
    let f12 = f.rows(m1 - p2, p2).into_owned();
    let f2 = f.rows(m1, m2).into_owned();
    let l1 = l.columns(0, p1).into_owned();
    let l2 = l.columns(p1, p2).into_owned();

    // D̂11 = −D1121 D1111ᵀ(γ²I − D1111 D1111ᵀ)⁻¹ D1112 − D1122 ([GD88] §5).
    let [d1111, d1112, d1121, d1122] = plant.d11_blocks();
    let mut d_hat11 = -d1122;
    if d1111.nrows() > 0 && d1111.ncols() > 0 {
        let mut gram = -(&d1111 * d1111.transpose());
        for i in 0..gram.nrows() {
            gram[(i, i)] += g2;
        }
        let middle = solve(&gram, &d1112, "γ²I − D1111 D1111ᵀ")?;
        d_hat11 -= &d1121 * d1111.transpose() * middle;
    }
    // C_K̃ = (F2 − D̂11(C̃2 + F12)) Z∞ with Z∞⁻¹ = I − γ⁻² Y X.
    let c_hat = &f2 - &d_hat11 * (&plant.c2n + &f12);
    let z_inv = DMatrix::identity(n, n) - &solution.y * &solution.x / g2;
    let c_k_normalized = solve(&z_inv.transpose(), &c_hat.transpose(), "I − γ⁻²Y∞X∞")?.transpose();
    let z_inf = solve(&z_inv, &DMatrix::identity(n, n), "I − γ⁻²Y∞X∞")?;

    // Back to the plant's channels (normalize.rs): H1 = L1 Q12ᵀ, H2 = L2 T_y.
    let h1 = &l1 * plant.q12.transpose();
    let h2 = &l2 * &plant.t_y;
    let c_k0 = &plant.t_u * c_k_normalized;
    let d_k0 = &plant.t_u * &d_hat11 * &plant.t_y;
    // Loop shift of D22 ([SLC89]): K = K₀(I + D22 K₀)⁻¹.
    let shift = DMatrix::identity(m2, m2) + &d_k0 * &plant.d22;
    let c_k = solve(&shift, &c_k0, "I + D_K D22")?;
    let d_k = solve(&shift, &d_k0, "I + D_K D22")?;

    let [b2, h12, h2d22] = CONTROL_TERM_NAMES;
    let terms = vec![
        ControlTerm {
            name: b2.to_string(),
            matrix: plant.b2.clone(),
        },
        ControlTerm {
            name: h12.to_string(),
            matrix: &h1 * &plant.d12,
        },
        ControlTerm {
            name: h2d22.to_string(),
            matrix: &h2 * &plant.d22,
        },
    ];
    let control: DMatrix<f64> = terms
        .iter()
        .fold(DMatrix::zeros(n, m2), |acc, t| acc + &t.matrix);
    let a_bar = &plant.a + &h1 * &plant.c1 + &h2 * &plant.c2;
    let b_bar = -&h2;
    let a_k = &a_bar + &control * &c_k;
    let b_k = &b_bar + &control * &d_k;
    let k = StateSpace::new(
        a_k.clone(),
        b_k.clone(),
        c_k.clone(),
        d_k.clone(),
        Domain::Continuous,
    )
    .map_err(numerical)?;

    let state_feedback = vcat(&[&(&plant.q21 * f.rows(0, m1)), &(&plant.t_u * &f2)]);
    let m = if m2 == 1 && p2 == 1 {
        plant.r12.first().map(|r12| -plant.d22[(0, 0)] * r12)
    } else {
        None
    };
    let observer = ObserverForm {
        a_k,
        b_k,
        c_k,
        d_k,
        a_bar,
        b_bar,
        control_terms: terms,
        state_feedback,
        observer_gain: hcat(&[&h1, &h2]),
        z_inf,
        x_inf: solution.x.clone(),
        y_inf: solution.y.clone(),
        state_scaling: plant.state_scaling.clone(),
        r12: plant.r12.clone(),
        r21: plant.r21.clone(),
        m,
    };
    Ok((k, observer))
}

/// The closed-loop test of one γ: F_l(P, K) on the unscaled plant must be
/// stable with ‖T_zw‖∞ ≤ γ(1 + tol), by `lti::hinf_norm`.
pub(crate) fn closed_loop_test(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    gamma: f64,
    tolerance: f64,
) -> (Result<(), GammaVerdict>, Option<(f64, f64)>) {
    let closed = match plant.p.lft_lower(k) {
        Ok(closed) => closed,
        Err(e) => {
            return (
                Err(GammaVerdict::ControllerBreakdown {
                    reason: e.to_string(),
                }),
                None,
            );
        }
    };
    match closed.hinf_norm() {
        Ok(norm) => {
            let limit = gamma * (1.0 + tolerance);
            let found = Some((norm.value, norm.peak_frequency));
            if norm.value <= limit {
                (Ok(()), found)
            } else {
                (
                    Err(GammaVerdict::ClosedLoopNormTooLarge {
                        norm: norm.value,
                        limit,
                    }),
                    found,
                )
            }
        }
        Err(LtiError::Unstable { pole, .. }) => (
            Err(GammaVerdict::ClosedLoopUnstable {
                pole_re: pole.re,
                pole_im: pole.im,
            }),
            None,
        ),
        Err(e) => (Err(numerical(e)), None),
    }
}

/// Every test of one γ (module docs and [`super`]).
pub(crate) fn try_gamma(
    plant: &GeneralizedPlant,
    normalized: &NormalizedPlant,
    gamma: f64,
    options: &SynthesisOptions,
) -> GammaOutcome {
    let solution = match riccati(normalized, gamma, options) {
        Ok(s) => s,
        Err(rejection) => {
            return GammaOutcome {
                rho_xy: rejection.rho_xy,
                x_residual: rejection.x_residual,
                y_residual: rejection.y_residual,
                ..GammaOutcome::rejected(rejection.verdict)
            };
        }
    };
    let mut outcome = GammaOutcome {
        verdict: GammaVerdict::Feasible,
        rho_xy: Some(solution.rho_xy),
        x_residual: Some(solution.x_residual),
        y_residual: Some(solution.y_residual),
        closed_loop_norm: None,
        closed_loop_peak_frequency: None,
        controller: None,
    };
    let (k, observer) = match central_controller(normalized, &solution, gamma) {
        Ok(c) => c,
        Err(verdict) => {
            outcome.verdict = verdict;
            return outcome;
        }
    };
    let (test, norm) = closed_loop_test(plant, &k, gamma, options.closed_loop_tolerance);
    outcome.closed_loop_norm = norm.map(|n| n.0);
    outcome.closed_loop_peak_frequency = norm.map(|n| n.1);
    match test {
        Ok(()) => outcome.controller = Some((k, observer)),
        Err(verdict) => outcome.verdict = verdict,
    }
    outcome
}
