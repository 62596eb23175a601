//! The state-space model (A, B, C, D) and its basic operations: checks,
//! poles and stability, similarity transforms. What takes a `StateSpace` to
//! something else lives with that concept and extends it from there: the
//! conversions to and from transfer functions in
//! [`transfer_function`](super::transfer_function), evaluation and the DC gain
//! in [`frequency`](super::frequency), minimal realization in
//! [`minimal`](super::minimal), balancing in [`scaling`](super::scaling).
//!
//! # References
//! - \[ZDG96\] ch. 3 (realizations, poles and stability).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::dense::{self, all_finite, singular_values};
use super::{Complex64, Domain, LtiError};

/// A linear time-invariant system in state-space form, continuous or
/// discrete, with n ≥ 0 states, m inputs and p outputs: A is n×n, B n×m, C p×n,
/// D p×m. Order 0 is a static gain D.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub domain: Domain,
}

fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    expected_rows: usize,
    expected_cols: usize,
) -> Result<(), LtiError> {
    // A deserialized matrix whose row and column counts multiply past
    // usize (wrapping to its data length) claims entries it does not hold.
    if m.nrows().checked_mul(m.ncols()) != Some(m.as_slice().len())
        || m.shape() != (expected_rows, expected_cols)
    {
        return Err(LtiError::MatrixShape {
            what,
            rows: m.nrows(),
            cols: m.ncols(),
            expected_rows,
            expected_cols,
        });
    }
    if !all_finite(m) {
        return Err(LtiError::NotFinite { what });
    }
    Ok(())
}

impl StateSpace {
    /// Builds a system after checking dimensions (A square, B with n rows, C
    /// with n columns, D p×m), finiteness and the sample time.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        domain: Domain,
    ) -> Result<Self, LtiError> {
        let n = a.nrows();
        check_shape("A", &a, n, n)?;
        check_shape("B", &b, n, b.ncols())?;
        check_shape("C", &c, c.nrows(), n)?;
        check_shape("D", &d, c.nrows(), b.ncols())?;
        domain.validate()?;
        Ok(StateSpace { a, b, c, d, domain })
    }

    /// The static gain y = D u (order 0).
    pub fn static_gain(d: DMatrix<f64>, domain: Domain) -> Result<Self, LtiError> {
        let (p, m) = d.shape();
        Self::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, m),
            DMatrix::zeros(p, 0),
            d,
            domain,
        )
    }

    /// Re-checks a system whose public fields may have been edited.
    pub fn validate(&self) -> Result<(), LtiError> {
        let n = self.a.nrows();
        check_shape("A", &self.a, n, n)?;
        check_shape("B", &self.b, n, self.b.ncols())?;
        check_shape("C", &self.c, self.c.nrows(), n)?;
        check_shape("D", &self.d, self.c.nrows(), self.b.ncols())?;
        self.domain.validate()
    }

    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    pub fn noutputs(&self) -> usize {
        self.c.nrows()
    }

    pub(crate) fn require_siso(&self, operation: &'static str) -> Result<(), LtiError> {
        if self.ninputs() == 1 && self.noutputs() == 1 {
            Ok(())
        } else {
            Err(LtiError::NotSiso {
                operation,
                inputs: self.ninputs(),
                outputs: self.noutputs(),
            })
        }
    }

    pub(crate) fn require_continuous(&self, operation: &'static str) -> Result<(), LtiError> {
        match self.domain {
            Domain::Continuous => Ok(()),
            got => Err(LtiError::WrongDomain {
                operation,
                expected: "continuous",
                got,
            }),
        }
    }

    /// Poles: the eigenvalues of A.
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        if !all_finite(&self.a) {
            return Err(LtiError::NotFinite { what: "A" });
        }
        super::eigenvalues(&self.a)
    }

    /// Strict stability: every pole has Re λ < 0 (continuous) or |λ| < 1
    /// (discrete). Poles computed on the boundary count as unstable.
    pub fn is_stable(&self) -> Result<bool, LtiError> {
        Ok(self.poles()?.iter().all(|&p| self.domain.is_stable_pole(p)))
    }

    /// Returns the first unstable pole, if any (for error messages).
    pub(crate) fn require_stable(&self, operation: &'static str) -> Result<(), LtiError> {
        match self
            .poles()?
            .into_iter()
            .find(|&p| !self.domain.is_stable_pole(p))
        {
            Some(pole) => Err(LtiError::Unstable { operation, pole }),
            None => Ok(()),
        }
    }

    /// The system in the state x̃ = T x: (T A T⁻¹, T B, C T⁻¹, D). T must be
    /// n×n and safely invertible (σ_min > n ε σ_max).
    pub fn similarity_transform(&self, t: &DMatrix<f64>) -> Result<StateSpace, LtiError> {
        self.validate()?;
        let n = self.order();
        check_shape("T", t, n, n)?;
        if n == 0 {
            return Ok(self.clone());
        }
        let sv = singular_values(t)?;
        let largest = sv.first().copied().unwrap_or(0.0);
        let smallest = sv.last().copied().unwrap_or(0.0);
        if !dense::safely_invertible(smallest, largest, n) {
            return Err(LtiError::SingularTransform { smallest, largest });
        }
        let lu = t.clone().lu();
        let t_inv = lu
            .try_inverse()
            .ok_or(LtiError::SingularTransform { smallest, largest })?;
        StateSpace::new(
            t * &self.a * &t_inv,
            t * &self.b,
            &self.c * &t_inv,
            self.d.clone(),
            self.domain,
        )
    }

    /// The diagonal similarity x̃ = diag(s)⁻¹ x (as returned by
    /// [`state_scaling`](Self::state_scaling)) applied without inversion
    /// error when s holds powers of two.
    pub fn diagonal_scaling(&self, s: &DVector<f64>) -> Result<StateSpace, LtiError> {
        self.validate()?;
        let n = self.order();
        if s.len() != n {
            return Err(LtiError::DimensionMismatch {
                operation: "diagonal_scaling",
                what: "length of the scaling vector",
                expected: n,
                got: s.len(),
            });
        }
        if s.iter().any(|v| !v.is_finite() || *v == 0.0) {
            return Err(LtiError::InvalidArgument {
                what: "scaling entries",
                requirement: "finite and nonzero",
                value: s
                    .iter()
                    .copied()
                    .find(|v| !v.is_finite() || *v == 0.0)
                    .unwrap_or(0.0),
            });
        }
        let mut out = self.clone();
        for i in 0..n {
            out.a.row_mut(i).unscale_mut(s[i]);
            out.a.column_mut(i).scale_mut(s[i]);
            out.b.row_mut(i).unscale_mut(s[i]);
            out.c.column_mut(i).scale_mut(s[i]);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::test_support::{
        assert_close, c, random_stable, rng, scalar, undamped_oscillator,
    };
    use crate::lti::{TransferFunction, polynomial};

    #[test]
    fn new_rejects_bad_dimensions_and_values() {
        let ok = || {
            (
                DMatrix::<f64>::zeros(2, 2),
                DMatrix::<f64>::zeros(2, 1),
                DMatrix::<f64>::zeros(1, 2),
                DMatrix::<f64>::zeros(1, 1),
            )
        };
        let (a, b, c, d) = ok();
        assert!(StateSpace::new(a, b, c, d, Domain::Continuous).is_ok());
        let (_, b, c, d) = ok();
        assert!(matches!(
            StateSpace::new(DMatrix::zeros(2, 3), b, c, d, Domain::Continuous),
            Err(LtiError::MatrixShape { what: "A", .. })
        ));
        let (a, _, c, d) = ok();
        assert!(matches!(
            StateSpace::new(a, DMatrix::zeros(3, 1), c, d, Domain::Continuous),
            Err(LtiError::MatrixShape { what: "B", .. })
        ));
        let (a, b, _, d) = ok();
        assert!(matches!(
            StateSpace::new(a, b, DMatrix::zeros(1, 3), d, Domain::Continuous),
            Err(LtiError::MatrixShape { what: "C", .. })
        ));
        let (a, b, c, _) = ok();
        assert!(matches!(
            StateSpace::new(a, b, c, DMatrix::zeros(2, 1), Domain::Continuous),
            Err(LtiError::MatrixShape { what: "D", .. })
        ));
        let (mut a, b, c, d) = ok();
        a[(1, 0)] = f64::NAN;
        assert!(matches!(
            StateSpace::new(a, b, c, d, Domain::Continuous),
            Err(LtiError::NotFinite { what: "A" })
        ));
        let (a, b, c, d) = ok();
        assert!(matches!(
            StateSpace::new(a, b, c, d, Domain::Discrete { ts: -1.0 }),
            Err(LtiError::InvalidSampleTime { .. })
        ));
    }

    #[test]
    fn static_gain_has_order_zero_and_evaluates_to_d() {
        let d = DMatrix::from_row_slice(2, 1, &[3.0, -1.0]);
        let g = StateSpace::static_gain(d.clone(), Domain::Continuous).unwrap();
        assert_eq!((g.order(), g.ninputs(), g.noutputs()), (0, 1, 2));
        assert_eq!(g.dc_gain().unwrap(), d);
        let v = g.eval(c(0.0, 5.0)).unwrap();
        assert_eq!(v[(0, 0)], c(3.0, 0.0));
        assert!(g.poles().unwrap().is_empty());
        assert!(g.is_stable().unwrap());
    }

    /// G(s) = (s + 3)/(s² + 3s + 2): poles −1, −2; zero −3; DC gain 3/2.
    #[test]
    fn second_order_companion_realization() {
        let tf =
            TransferFunction::new(vec![1.0, 3.0], vec![1.0, 3.0, 2.0], Domain::Continuous).unwrap();
        let ss = StateSpace::from_transfer_function(&tf).unwrap();
        assert_eq!(ss.order(), 2);
        let mut p = ss.poles().unwrap();
        p.sort_by(|x, y| x.re.total_cmp(&y.re));
        assert_close(p[0].re, -2.0, 1e-14);
        assert_close(p[1].re, -1.0, 1e-14);
        assert_close(ss.dc_gain().unwrap()[(0, 0)], 1.5, 1e-14);
        for w in [0.1, 1.0, 10.0, 1e3] {
            let x = c(0.0, w);
            let want = (x + 3.0) / (x * x + 3.0 * x + 2.0);
            let got = ss.eval(x).unwrap()[(0, 0)];
            assert!((got - want).norm() <= 1e-14 * want.norm());
        }
    }

    #[test]
    fn biproper_and_static_transfer_functions() {
        // (2s + 1)/(s + 4) = 2 − 7/(s + 4)
        let tf = TransferFunction::new(vec![2.0, 1.0], vec![1.0, 4.0], Domain::Continuous).unwrap();
        let ss = StateSpace::from_transfer_function(&tf).unwrap();
        assert_eq!(ss.d[(0, 0)], 2.0);
        let x = c(0.0, 3.0);
        let want = (2.0 * x + 1.0) / (x + 4.0);
        assert!((ss.eval(x).unwrap()[(0, 0)] - want).norm() < 1e-15);
        // A constant 5/2 has order 0.
        let k = TransferFunction::new(vec![5.0], vec![2.0], Domain::Continuous).unwrap();
        let ss = StateSpace::from_transfer_function(&k).unwrap();
        assert_eq!(ss.order(), 0);
        assert_eq!(ss.d[(0, 0)], 2.5);
        // Improper is rejected with the degrees.
        let bad =
            TransferFunction::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0], Domain::Continuous).unwrap();
        assert!(matches!(
            StateSpace::from_transfer_function(&bad),
            Err(LtiError::Improper {
                num_degree: 2,
                den_degree: 1
            })
        ));
    }

    /// TF → SS → TF returns the same coefficients (normalised to a monic
    /// denominator), for a spread of time constants like the synthesis plant
    /// (40 s to 1 ms).
    #[test]
    fn transfer_function_round_trip() {
        // W_e(s) = 1000 / ((40 s + 1)(0.1 s + 1)) from the paper, times a
        // fast pole at 1 ms and a zero.
        let den = polynomial::mul(&polynomial::mul(&[40.0, 1.0], &[0.1, 1.0]), &[1e-3, 1.0]);
        let num = vec![1000.0 * 0.5, 1000.0];
        let tf = TransferFunction::new(num, den, Domain::Continuous).unwrap();
        let back = StateSpace::from_transfer_function(&tf)
            .unwrap()
            .to_transfer_function()
            .unwrap();
        let lead = tf.den[0];
        assert_eq!(back.den.len(), tf.den.len());
        for (g, w) in back.den.iter().zip(&tf.den) {
            assert_close(*g, w / lead, 1e-10 * (w / lead).abs().max(1.0));
        }
        assert_eq!(back.num.len(), tf.num.len());
        for (g, w) in back.num.iter().zip(&tf.num) {
            assert_close(*g, w / lead, 1e-10 * (w / lead).abs());
        }
        // And the frequency responses agree.
        for w in [1e-3, 0.025, 1.0, 10.0, 1e3, 1e5] {
            let x = c(0.0, w);
            let a = tf.eval(x);
            let b = back.eval(x);
            assert!((a - b).norm() <= 1e-10 * a.norm(), "ω = {w}");
        }
    }

    /// SS → TF → SS: equal frequency responses for random stable SISO
    /// systems (the realizations differ by a similarity).
    #[test]
    fn state_space_round_trip_random() {
        let mut rng = rng(11);
        for n in [1, 2, 3, 5, 8] {
            let sys = random_stable(&mut rng, n, 1, 1, Domain::Continuous);
            let tf = sys.to_transfer_function().unwrap();
            let back = StateSpace::from_transfer_function(&tf).unwrap();
            assert_eq!(back.order(), n);
            for w in [0.01, 0.3, 1.0, 3.0, 100.0] {
                let x = c(0.0, w);
                let g0 = sys.eval(x).unwrap()[(0, 0)];
                let g1 = back.eval(x).unwrap()[(0, 0)];
                assert!(
                    (g0 - g1).norm() <= 1e-9 * g0.norm().max(1e-3),
                    "n = {n}, ω = {w}: {g0} vs {g1}"
                );
            }
        }
    }

    #[test]
    fn to_transfer_function_of_zero_system_and_mimo_error() {
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]),
            DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
            DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
        )
        .unwrap();
        let tf = sys.to_transfer_function().unwrap();
        assert_eq!(tf.num, vec![0.0]);
        assert_eq!(tf.den.len(), 3);
        let mimo = random_stable(&mut rng(1), 2, 2, 1, Domain::Continuous);
        assert!(matches!(
            mimo.to_transfer_function(),
            Err(LtiError::NotSiso {
                inputs: 2,
                outputs: 1,
                ..
            })
        ));
    }

    #[test]
    fn dc_gain_closed_forms_and_integrators() {
        // 2/(s + 4): G(0) = 0.5
        let g = scalar(-4.0, 2.0, 1.0, 0.0, Domain::Continuous);
        assert_close(g.dc_gain().unwrap()[(0, 0)], 0.5, 1e-15);
        // Discrete 0.3/(z − 0.7): G(1) = 1.
        let gd = scalar(0.7, 0.3, 1.0, 0.0, Domain::Discrete { ts: 0.1 });
        assert_close(gd.dc_gain().unwrap()[(0, 0)], 1.0, 1e-15);
        // 1/s: infinite.
        let int = scalar(0.0, 1.0, 1.0, 0.0, Domain::Continuous);
        assert!(matches!(
            int.dc_gain(),
            Err(LtiError::InfiniteDcGain { .. })
        ));
        // An unobservable integrator beside 1/(s + 1): the gain is 1.
        let hidden = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]),
            DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
        )
        .unwrap();
        assert_close(hidden.dc_gain().unwrap()[(0, 0)], 1.0, 1e-14);
    }

    #[test]
    fn eval_at_a_pole_is_an_error() {
        let g = undamped_oscillator(2.0);
        assert!(matches!(
            g.eval(c(0.0, 2.0)),
            Err(LtiError::EvaluatedAtPole { .. })
        ));
    }

    #[test]
    fn similarity_transform_preserves_the_response_and_rejects_singular_t() {
        let mut r = rng(5);
        let sys = random_stable(&mut r, 4, 2, 3, Domain::Continuous);
        let t =
            crate::lti::test_support::random_matrix(&mut r, 4, 4) + DMatrix::identity(4, 4) * 3.0;
        let moved = sys.similarity_transform(&t).unwrap();
        for w in [0.1, 1.0, 10.0] {
            let g0 = sys.eval(c(0.0, w)).unwrap();
            let g1 = moved.eval(c(0.0, w)).unwrap();
            assert!((g0 - &g1).norm() <= 1e-12 * g1.norm());
        }
        let singular = DMatrix::from_row_slice(4, 4, &[1.0; 16]);
        assert!(matches!(
            sys.similarity_transform(&singular),
            Err(LtiError::SingularTransform { .. })
        ));
        assert!(matches!(
            sys.similarity_transform(&DMatrix::identity(3, 3)),
            Err(LtiError::MatrixShape { what: "T", .. })
        ));
    }

    #[test]
    fn diagonal_scaling_matches_similarity_transform() {
        let sys = random_stable(&mut rng(9), 3, 1, 1, Domain::Continuous);
        let s = DVector::from_vec(vec![4.0, 0.5, 1.0]);
        let direct = sys.diagonal_scaling(&s).unwrap();
        let t = DMatrix::from_diagonal(&s.map(|v| 1.0 / v));
        let via_t = sys.similarity_transform(&t).unwrap();
        assert!((direct.a - via_t.a).norm() < 1e-14);
        assert!((direct.b - via_t.b).norm() < 1e-14);
        assert!((direct.c - via_t.c).norm() < 1e-14);
    }

    /// Public fields edited into inconsistent shapes: every method reports
    /// an error (or, for `state_scaling`, returns the system unchanged);
    /// none panics.
    #[test]
    fn edited_fields_give_errors_not_panics() {
        let good = random_stable(&mut rng(99), 3, 2, 2, Domain::Continuous);
        let mut edits = Vec::new();
        for k in 0..5 {
            let mut bad = good.clone();
            match k {
                0 => bad.a = DMatrix::zeros(3, 2),
                1 => bad.b = DMatrix::zeros(4, 2),
                2 => bad.c = DMatrix::zeros(2, 5),
                3 => bad.d = DMatrix::zeros(1, 2),
                _ => bad.a[(0, 0)] = f64::INFINITY,
            }
            edits.push(bad);
        }
        let x = c(0.0, 1.0);
        for bad in &edits {
            assert!(bad.validate().is_err());
            assert!(bad.eval(x).is_err());
            assert!(bad.freq_response(&[1.0]).is_err());
            assert!(bad.dc_gain().is_err());
            assert!(bad.poles().is_err() || bad.a.is_square());
            assert!(bad.zeros().is_err());
            assert!(bad.series(&good).is_err() && good.series(bad).is_err());
            assert!(bad.parallel(&good).is_err());
            assert!(bad.append(&good).is_err());
            assert!(bad.stack_outputs(&good).is_err() && bad.stack_inputs(&good).is_err());
            assert!(bad.select(&[0], &[0]).is_err());
            assert!(bad.feedback(&good, -1.0).is_err());
            assert!(bad.lft_lower(&good).is_err() && good.lft_upper(bad).is_err());
            assert!(bad.similarity_transform(&DMatrix::identity(3, 3)).is_err());
            assert!(bad.hinf_norm().is_err() && bad.h2_norm().is_err());
            assert!(bad.c2d_tustin(0.1, None).is_err() && bad.c2d_zoh(0.1).is_err());
            assert!(bad.minimal_realization(1e-8).is_err());
            assert!(bad.hankel_singular_values().is_err());
            assert!(bad.balanced_truncation(1).is_err());
            assert!(bad.stable_antistable_split(0.0).is_err());
            assert_eq!(&bad.state_scaling().0, bad);
        }
        // Transfer functions with emptied coefficient lists.
        let tf = TransferFunction {
            num: vec![],
            den: vec![],
            domain: Domain::Continuous,
        };
        assert!(tf.eval(x).is_nan());
        assert!(tf.dc_gain() == 0.0 || tf.dc_gain().is_nan());
        assert!(tf.poles().unwrap().is_empty());
        assert!(StateSpace::from_transfer_function(&tf).is_err());
    }
}
