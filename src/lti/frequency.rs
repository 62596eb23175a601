//! Frequency response G(λ) = D + C (λI − A)⁻¹ B on many points.
//!
//! The system is first balanced exactly by powers of two
//! ([`state_scaling`](super::StateSpace::state_scaling): the same transfer
//! matrix to the last bit, but the backward error of the reduction below is
//! then small relative to every state's own scale). Following \[Laub81\], A is
//! reduced once to upper Hessenberg form
//! A = Q H Qᵀ (orthogonal Q, O(n³)); then B̃ = QᵀB, C̃ = CQ and for every point
//!
//! ```text
//! G(λ) = D + C̃ (λI − H)⁻¹ B̃
//! ```
//!
//! where (λI − H) X = B̃ is solved by Gaussian elimination with partial
//! pivoting between adjacent rows (the only rows with a nonzero in the
//! pivot column), O(n²) for the elimination and O(n²m) for the back
//! substitution. A pivot at the rounding level of ‖λI − H‖₁ means λ is a pole
//! to working precision and is reported as an error rather than returned as
//! a meaningless huge number.
//!
//! # References
//! - \[Laub81\] A. J. Laub, "Efficient multivariable frequency response
//!   computations", IEEE TAC 26(2), 1981.
//! - \[GVL13\] §7.4.3 (Hessenberg reduction), §4.3 (banded systems).

use nalgebra::DMatrix;

use super::dense;
use super::{Complex64, Domain, LtiError, StateSpace};

/// A system prepared for repeated evaluation: its Hessenberg form and the
/// transformed input and output matrices.
#[derive(Debug, Clone)]
pub struct FrequencyEvaluator {
    /// H = QᵀAQ, stored row-major (n×n).
    h: Vec<f64>,
    /// B̃ = QᵀB, row-major (n×m).
    b: Vec<f64>,
    /// C̃ = CQ, row-major (p×n).
    c: Vec<f64>,
    /// Σ_{i≠j} |H_ij| for each column j: with |λ − H_jj| it gives ‖λI − H‖₁.
    off_diagonal_column_sums: Vec<f64>,
    d: DMatrix<f64>,
    n: usize,
    m: usize,
    domain: Domain,
}

impl FrequencyEvaluator {
    /// Reduces A to Hessenberg form (once).
    pub fn new(sys: &StateSpace) -> Result<Self, LtiError> {
        sys.validate()?;
        let (sys, _) = sys.state_scaling();
        let sys = &sys;
        let (n, m) = (sys.order(), sys.ninputs());
        let p = sys.noutputs();
        let (h, b, c) = if n == 0 {
            (Vec::new(), Vec::new(), Vec::new())
        } else {
            let (q, h) = sys.a.clone().hessenberg().unpack();
            let b = q.transpose() * &sys.b;
            let c = &sys.c * &q;
            let mut h_rows = Vec::with_capacity(n * n);
            for i in 0..n {
                for j in 0..n {
                    // Entries below the subdiagonal are zero by construction;
                    // store them as exact zeros.
                    h_rows.push(if i > j + 1 { 0.0 } else { h[(i, j)] });
                }
            }
            let mut b_rows = Vec::with_capacity(n * m);
            for i in 0..n {
                for j in 0..m {
                    b_rows.push(b[(i, j)]);
                }
            }
            let mut c_rows = Vec::with_capacity(p * n);
            for i in 0..p {
                for j in 0..n {
                    c_rows.push(c[(i, j)]);
                }
            }
            (h_rows, b_rows, c_rows)
        };
        let off_diagonal_column_sums = (0..n)
            .map(|j| (0..n).filter(|&i| i != j).map(|i| h[i * n + j].abs()).sum())
            .collect();
        Ok(FrequencyEvaluator {
            h,
            b,
            c,
            off_diagonal_column_sums,
            d: sys.d.clone(),
            n,
            m,
            domain: sys.domain,
        })
    }

    /// G at the complex point λ (s or z).
    pub fn eval(&self, x: Complex64) -> Result<DMatrix<Complex64>, LtiError> {
        let mut work = Workspace::new(self.n, self.m);
        self.eval_with(x, &mut work)
    }

    /// G(jω) or G(e^{jωTs}) at one frequency in rad/s.
    pub fn at_frequency(&self, omega: f64) -> Result<DMatrix<Complex64>, LtiError> {
        self.eval(self.domain.frequency_point(omega))
    }

    /// The response at every frequency (rad/s); frequencies must be finite.
    pub fn freq_response(&self, omegas: &[f64]) -> Result<Vec<DMatrix<Complex64>>, LtiError> {
        let mut work = Workspace::new(self.n, self.m);
        omegas
            .iter()
            .map(|&w| {
                if !w.is_finite() {
                    return Err(LtiError::InvalidArgument {
                        what: "frequency",
                        requirement: "finite",
                        value: w,
                    });
                }
                self.eval_with(self.domain.frequency_point(w), &mut work)
            })
            .collect()
    }

    fn eval_with(
        &self,
        x: Complex64,
        work: &mut Workspace,
    ) -> Result<DMatrix<Complex64>, LtiError> {
        let (n, m) = (self.n, self.m);
        let p = self.d.nrows();
        let mut g = self.d.map(|v| Complex64::new(v, 0.0));
        if n == 0 || m == 0 || p == 0 {
            return Ok(g);
        }
        if !(x.re.is_finite() && x.im.is_finite()) {
            return Err(LtiError::InvalidArgument {
                what: "evaluation point",
                requirement: "finite",
                value: if x.re.is_finite() { x.im } else { x.re },
            });
        }
        let mat = &mut work.mat;
        let rhs = &mut work.rhs;
        // M = λI − H (row-major, only the Hessenberg part is read), R = B̃.
        let mut scale: f64 = 0.0;
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                mat[i * n + j] = Complex64::new(-self.h[i * n + j], 0.0);
            }
            mat[i * n + i] += x;
            scale = scale.max(self.off_diagonal_column_sums[i] + mat[i * n + i].norm());
            for j in 0..m {
                rhs[i * m + j] = Complex64::new(self.b[i * m + j], 0.0);
            }
        }
        let tiny = n as f64 * f64::EPSILON * scale;
        // Elimination of the subdiagonal with adjacent-row pivoting.
        for k in 0..n {
            // |a| > |b| ⟺ |a|² > |b|²: the same pivots without two hypot calls
            // (a sixth of the H∞ γ-iteration's time went to hypot).
            if k + 1 < n && mat[(k + 1) * n + k].norm_sqr() > mat[k * n + k].norm_sqr() {
                for j in k..n {
                    mat.swap(k * n + j, (k + 1) * n + j);
                }
                for j in 0..m {
                    rhs.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let pivot = mat[k * n + k];
            let pivot_modulus = pivot.norm();
            if pivot_modulus <= tiny || pivot_modulus.is_nan() {
                return Err(LtiError::EvaluatedAtPole { point: x });
            }
            if k + 1 < n {
                let below = mat[(k + 1) * n + k];
                if below != Complex64::new(0.0, 0.0) {
                    let l = below / pivot;
                    for j in k + 1..n {
                        let v = mat[k * n + j];
                        mat[(k + 1) * n + j] -= l * v;
                    }
                    for j in 0..m {
                        let v = rhs[k * m + j];
                        rhs[(k + 1) * m + j] -= l * v;
                    }
                }
            }
        }
        // Back substitution, column block by column block.
        for i in (0..n).rev() {
            let inv_pivot = mat[i * n + i].inv();
            for j in 0..m {
                let mut acc = rhs[i * m + j];
                for l in i + 1..n {
                    acc -= mat[i * n + l] * rhs[l * m + j];
                }
                rhs[i * m + j] = acc * inv_pivot;
            }
        }
        for r in 0..p {
            for j in 0..m {
                let mut acc = Complex64::new(0.0, 0.0);
                for l in 0..n {
                    acc += self.c[r * n + l] * rhs[l * m + j];
                }
                g[(r, j)] += acc;
            }
        }
        Ok(g)
    }
}

/// Scratch space reused across frequencies.
struct Workspace {
    mat: Vec<Complex64>,
    rhs: Vec<Complex64>,
}

impl Workspace {
    fn new(n: usize, m: usize) -> Self {
        Workspace {
            mat: vec![Complex64::new(0.0, 0.0); n * n],
            rhs: vec![Complex64::new(0.0, 0.0); n * m],
        }
    }
}

/// Evaluation of G from the state space: at one point, on a frequency
/// grid, at DC.
impl StateSpace {
    /// G at λ = 0 (continuous) or z = 1 (discrete):
    /// D − C A⁻¹ B, or D + C (I − A)⁻¹ B. If that matrix is singular the gain
    /// is evaluated on a minimal realization (an uncontrollable or
    /// unobservable integrator does not make the gain infinite); if the pole
    /// persists there, the gain is infinite and an error says so.
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, LtiError> {
        self.validate()?;
        if let Some(gain) = self.dc_gain_direct() {
            return Ok(gain);
        }
        let minimal = self.minimal_realization(super::minimal::DEFAULT_TOLERANCE)?;
        minimal.dc_gain_direct().ok_or(match self.domain {
            Domain::Continuous => LtiError::InfiniteDcGain {
                matrix: "A",
                pole: "s = 0",
            },
            Domain::Discrete { .. } => LtiError::InfiniteDcGain {
                matrix: "I − A",
                pole: "z = 1",
            },
        })
    }

    fn dc_gain_direct(&self) -> Option<DMatrix<f64>> {
        let n = self.order();
        let (m, sign) = match self.domain {
            // G(0) = D + C (0 − A)⁻¹ B
            Domain::Continuous => (-&self.a, 1.0),
            // G(1) = D + C (I − A)⁻¹ B
            Domain::Discrete { .. } => (DMatrix::identity(n, n) - &self.a, 1.0),
        };
        let x = dense::solve_well_conditioned(&m, &self.b).ok()?;
        Some(&self.d + sign * &self.c * x)
    }

    /// G(λ) = D + C (λI − A)⁻¹ B at one complex point; an error if λ is a
    /// pole (λI − A singular to working precision).
    pub fn eval(&self, x: Complex64) -> Result<DMatrix<Complex64>, LtiError> {
        FrequencyEvaluator::new(self)?.eval(x)
    }

    /// Frequency response at the frequencies `omegas` (rad/s): G(jω) or
    /// G(e^{jωTs}). One Hessenberg reduction, then one Hessenberg solve per
    /// frequency \[Laub81\].
    pub fn freq_response(&self, omegas: &[f64]) -> Result<Vec<DMatrix<Complex64>>, LtiError> {
        FrequencyEvaluator::new(self)?.freq_response(omegas)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::test_support::{c, random_stable, rng, scalar, undamped_oscillator};

    /// Dense complex LU of (λI − A) as the reference.
    fn dense_reference(sys: &StateSpace, x: Complex64) -> DMatrix<Complex64> {
        let n = sys.order();
        let a = sys.a.map(|v| c(v, 0.0));
        let m = DMatrix::<Complex64>::identity(n, n) * x - a;
        let sol = m.lu().solve(&sys.b.map(|v| c(v, 0.0))).unwrap();
        sys.d.map(|v| c(v, 0.0)) + sys.c.map(|v| c(v, 0.0)) * sol
    }

    #[test]
    fn hessenberg_solve_matches_dense_lu_on_random_systems() {
        let mut r = rng(4);
        for (n, m, p) in [(1, 1, 1), (2, 1, 2), (7, 3, 2), (30, 2, 3)] {
            let sys = random_stable(&mut r, n, m, p, Domain::Continuous);
            let ev = FrequencyEvaluator::new(&sys).unwrap();
            for x in [c(0.0, 0.0), c(0.0, 0.7), c(0.0, 13.0), c(2.0, -1.0)] {
                let want = dense_reference(&sys, x);
                let got = ev.eval(x).unwrap();
                assert!(
                    (&got - &want).norm() <= 1e-11 * want.norm().max(1.0),
                    "n = {n}: {got} vs {want}"
                );
            }
        }
    }

    /// First order: 1/(s + a) at jω is (a − jω)/(a² + ω²); second order:
    /// ω_n²/(s² + 2ζω_n s + ω_n²) has |G(jω_n)| = 1/(2ζ).
    #[test]
    fn closed_forms() {
        let a = 3.0;
        let first = scalar(-a, 1.0, 1.0, 0.0, Domain::Continuous);
        let omegas = [0.0, 0.5, 3.0, 1e4];
        for (w, g) in omegas.iter().zip(first.freq_response(&omegas).unwrap()) {
            let want = c(a, -w) / (a * a + w * w);
            assert!((g[(0, 0)] - want).norm() <= 1e-15 * want.norm());
        }
        let (zeta, wn) = (0.05, 40.0);
        let second = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
            DMatrix::from_row_slice(2, 1, &[0.0, wn * wn]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
        )
        .unwrap();
        let g = second.freq_response(&[wn]).unwrap()[0][(0, 0)];
        assert!((g.norm() - 1.0 / (2.0 * zeta)).abs() < 1e-12);
        assert!((g.arg() + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    /// Discrete: 0.5/(z − 0.5) on the unit circle at z = e^{jωTs}.
    #[test]
    fn discrete_points_are_on_the_unit_circle() {
        let ts = 0.01;
        let sys = scalar(0.5, 1.0, 0.5, 0.0, Domain::Discrete { ts });
        for w in [0.0, 10.0, 100.0, std::f64::consts::PI / ts] {
            let z = Complex64::from_polar(1.0, w * ts);
            let want = 0.5 / (z - 0.5);
            let got = sys.freq_response(&[w]).unwrap()[0][(0, 0)];
            assert!((got - want).norm() < 1e-15);
        }
    }

    #[test]
    fn poles_and_bad_frequencies_are_errors() {
        // Undamped oscillator s² + 4: a pole at ω = 2.
        let sys = undamped_oscillator(2.0);
        assert!(matches!(
            sys.freq_response(&[1.0, 2.0]),
            Err(LtiError::EvaluatedAtPole { .. })
        ));
        assert!(matches!(
            sys.freq_response(&[f64::NAN]),
            Err(LtiError::InvalidArgument { .. })
        ));
        assert!(sys.freq_response(&[1.0, 3.0]).is_ok());
    }

    /// States in wildly different units (diagonal similarity 10⁻⁶ … 10⁶)
    /// leave the response unchanged to rounding: the evaluator balances
    /// first.
    #[test]
    fn badly_scaled_states_give_the_same_response() {
        let sys = random_stable(&mut rng(6), 12, 2, 2, Domain::Continuous);
        let s = nalgebra::DVector::from_fn(12, |i, _| 10f64.powi(2 * (i as i32 % 7) - 6));
        let bad = sys.diagonal_scaling(&s).unwrap();
        let omegas = [0.0, 0.01, 1.0, 100.0, 1e4];
        for (a, b) in sys
            .freq_response(&omegas)
            .unwrap()
            .iter()
            .zip(bad.freq_response(&omegas).unwrap())
        {
            assert!((a - &b).norm() <= 1e-12 * a.norm());
        }
    }
}
