//! SISO transfer functions G = num/den as real polynomials in descending
//! powers of s or z (MATLAB's `tf([1 2],[1 3 2])` is (s + 2)/(s² + 3s + 2)).
//!
//! Identification writes discrete models in z⁻¹ (B(z⁻¹)/F(z⁻¹) with
//! B = b₀ + b₁z⁻¹ + …); [`TransferFunction::from_z_inverse`] multiplies both by
//! z^max(deg B, deg F) to get descending powers of z.
//!
//! Evaluation uses Horner's rule, in 1/λ when |λ| > 1 so that high degrees at
//! high frequencies neither overflow nor lose the leading terms. Poles and
//! zeros are companion-matrix eigenvalues after exact balancing.
//!
//! # Conversions to and from state space
//! - Transfer function → state space: the controllable companion form
//!   (\[ZDG96\] ch. 3)
//!
//!   ```text
//!   A = [−a₁ −a₂ … −aₙ]   B = e₁   C = [b₁ − d a₁, …, bₙ − d aₙ]   D = d
//!       [ 1   0  …  0 ]
//!       [      ⋱      ]
//!   ```
//!
//!   (monic denominator, d = b₀ the direct term), followed by the exact
//!   power-of-two balancing of [`scaling`](super::scaling). The companion form
//!   maps the coefficients with no rounding beyond the normalisation by the
//!   leading denominator coefficient, and the balancing (also exact) brings
//!   the entries of A, B and C to comparable magnitudes, which is what later
//!   Schur, Lyapunov and frequency-response computations need for accuracy
//!   when time constants span 40 s to 1 ms.
//! - State space → transfer function (SISO): the poles are the eigenvalues of
//!   A and the zeros are the invariant zeros (see [`zeros`](super::zeros)), so
//!   that num(λ)/den(λ) = det[λI − A, −B; C, D] / det(λI − A) exactly; the
//!   gain is fixed by one evaluation of G at a point away from poles and
//!   zeros. No characteristic-polynomial recursion (Faddeev–LeVerrier) is
//!   used: it is numerically unstable beyond a few states.
//!
//! # References
//! - \[ZDG96\] ch. 3 (realizations, poles and zeros); \[GVL13\] §7.5.7
//!   (balancing before eigenvalues).
//! - \[EV82\] (invariant zeros).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::{Complex64, Domain, FrequencyEvaluator, LtiError, StateSpace, polynomial};

/// A SISO transfer function num(λ)/den(λ), coefficients in descending powers
/// of λ = s (continuous) or z (discrete).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    pub domain: Domain,
}

fn check_finite(what: &'static str, p: &[f64]) -> Result<(), LtiError> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(LtiError::NotFinite { what })
    }
}

impl TransferFunction {
    /// Builds num/den after stripping exact leading zeros; rejects a zero
    /// denominator, non-finite coefficients and bad sample times. An empty
    /// or all-zero numerator is the zero transfer function. Improper
    /// functions are allowed here (see [`is_proper`](Self::is_proper)).
    pub fn new(num: Vec<f64>, den: Vec<f64>, domain: Domain) -> Result<Self, LtiError> {
        check_finite("numerator", &num)?;
        check_finite("denominator", &den)?;
        domain.validate()?;
        let den = polynomial::strip_leading_zeros(&den);
        if polynomial::is_zero(&den) {
            return Err(LtiError::ZeroDenominator);
        }
        Ok(TransferFunction {
            num: polynomial::strip_leading_zeros(&num),
            den,
            domain,
        })
    }

    /// A discrete transfer function from z⁻¹ coefficients,
    /// (b₀ + b₁z⁻¹ + … + b_m z⁻ᵐ)/(f₀ + f₁z⁻¹ + … + f_n z⁻ⁿ), as
    /// identification writes B/F. Common trailing zeros (factors z⁻¹ in both)
    /// are cancelled; a leading b₀ = 0 is a delay and leaves the function
    /// strictly proper.
    pub fn from_z_inverse(num_zinv: &[f64], den_zinv: &[f64], ts: f64) -> Result<Self, LtiError> {
        check_finite("numerator", num_zinv)?;
        check_finite("denominator", den_zinv)?;
        let len = num_zinv.len().max(den_zinv.len());
        let mut num = num_zinv.to_vec();
        num.resize(len, 0.0);
        let mut den = den_zinv.to_vec();
        den.resize(len, 0.0);
        // Multiplying by z^{len−1} turns the z⁻¹ coefficient lists, padded to
        // equal length, into descending powers of z; a common factor z that
        // the padding or the data created is cancelled.
        while num.len() > 1 && num.last() == Some(&0.0) && den.last() == Some(&0.0) {
            num.pop();
            den.pop();
        }
        Self::new(num, den, Domain::Discrete { ts })
    }

    /// The z⁻¹ coefficients (B, F) of a proper discrete transfer function, so
    /// that G = (b₀ + b₁z⁻¹ + …)/(f₀ + f₁z⁻¹ + …) with f₀ ≠ 0.
    pub fn z_inverse_coefficients(&self) -> Result<(Vec<f64>, Vec<f64>), LtiError> {
        if !self.domain.is_discrete() {
            return Err(LtiError::WrongDomain {
                operation: "z_inverse_coefficients",
                expected: "discrete",
                got: self.domain,
            });
        }
        let tf = self.stripped();
        if !tf.is_proper() {
            return Err(LtiError::Improper {
                num_degree: polynomial::degree(&tf.num),
                den_degree: polynomial::degree(&tf.den),
            });
        }
        let mut num = vec![0.0; tf.den.len() - tf.num.len()];
        num.extend_from_slice(&tf.num);
        Ok((num, tf.den))
    }

    fn stripped(&self) -> TransferFunction {
        TransferFunction {
            num: polynomial::strip_leading_zeros(&self.num),
            den: polynomial::strip_leading_zeros(&self.den),
            domain: self.domain,
        }
    }

    /// Degree of the (stripped) numerator.
    pub fn num_degree(&self) -> usize {
        polynomial::degree(&polynomial::strip_leading_zeros(&self.num))
    }

    /// Degree of the (stripped) denominator: the order of a realization.
    pub fn den_degree(&self) -> usize {
        polynomial::degree(&polynomial::strip_leading_zeros(&self.den))
    }

    /// deg num ≤ deg den (the zero function is proper).
    pub fn is_proper(&self) -> bool {
        let tf = self.stripped();
        polynomial::is_zero(&tf.num) || tf.num.len() <= tf.den.len()
    }

    /// G(x) at a complex point (NaN or ∞ at a pole).
    pub fn eval(&self, x: Complex64) -> Complex64 {
        polynomial::eval_ratio(&self.num, &self.den, x)
    }

    /// G(jω), or G(e^{jωTs}) for discrete systems, at each ω in rad/s.
    pub fn freq_response(&self, omegas: &[f64]) -> Vec<Complex64> {
        omegas
            .iter()
            .map(|&w| self.eval(self.domain.frequency_point(w)))
            .collect()
    }

    /// Roots of the denominator.
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        polynomial::roots(&self.den)
    }

    /// Roots of the numerator (none for the zero function).
    pub fn zeros(&self) -> Result<Vec<Complex64>, LtiError> {
        polynomial::roots(&self.num)
    }

    /// G(0) (continuous) or G(1) (discrete). Exact common factors s (or z − 1)
    /// of numerator and denominator are cancelled first; if the denominator
    /// still vanishes there (an integrator), the result is ±∞ with the sign of
    /// the limit from the right (λ → 0⁺ or z → 1⁺ on the real axis). For the
    /// zero function it is 0.
    pub fn dc_gain(&self) -> f64 {
        let tf = self.stripped();
        if polynomial::is_zero(&tf.num) {
            return 0.0;
        }
        if polynomial::is_zero(&tf.den) {
            // Only reachable through edited public fields.
            return f64::NAN;
        }
        // Coefficients in ascending powers of the local variable w: λ = w
        // (continuous) or z = 1 + w (discrete, a Taylor shift).
        let (num, den) = match self.domain {
            Domain::Continuous => (
                tf.num.iter().rev().copied().collect::<Vec<f64>>(),
                tf.den.iter().rev().copied().collect::<Vec<f64>>(),
            ),
            Domain::Discrete { .. } => (taylor_shift_at_one(&tf.num), taylor_shift_at_one(&tf.den)),
        };
        // The order of the zero at w = 0: exact zeros (continuous), or
        // coefficients at the rounding level of the shift's sums (discrete).
        let order = |coeffs: &[f64], original: &[f64]| {
            let scale: f64 = original.iter().map(|c| c.abs()).sum();
            let tol = match self.domain {
                Domain::Continuous => 0.0,
                Domain::Discrete { .. } => 4.0 * coeffs.len() as f64 * f64::EPSILON * scale,
            };
            coeffs.iter().position(|c| c.abs() > tol)
        };
        let (Some(num_order), Some(den_order)) = (order(&num, &tf.num), order(&den, &tf.den))
        else {
            // A numerator at rounding level everywhere is zero; a denominator
            // cannot be (it is not the zero polynomial and its leading
            // coefficient survives the shift).
            return 0.0;
        };
        match num_order.cmp(&den_order) {
            std::cmp::Ordering::Equal => num[num_order] / den[den_order],
            std::cmp::Ordering::Greater => 0.0,
            std::cmp::Ordering::Less => (num[num_order] / den[den_order]).signum() * f64::INFINITY,
        }
    }

    /// The cascade `after · self` (y = after(self(u))).
    pub fn series(&self, after: &TransferFunction) -> Result<TransferFunction, LtiError> {
        self.domain.require_same(&after.domain, "series")?;
        TransferFunction::new(
            polynomial::mul(&self.num, &after.num),
            polynomial::mul(&self.den, &after.den),
            self.domain,
        )
    }

    /// The sum `self + other`.
    pub fn parallel(&self, other: &TransferFunction) -> Result<TransferFunction, LtiError> {
        self.domain.require_same(&other.domain, "parallel")?;
        TransferFunction::new(
            polynomial::add(
                &polynomial::mul(&self.num, &other.den),
                &polynomial::mul(&other.num, &self.den),
            ),
            polynomial::mul(&self.den, &other.den),
            self.domain,
        )
    }

    /// The closed loop with `self` forward and `feedback` in the return
    /// path, the fed-back signal added to the input with `sign` (−1 for
    /// negative feedback, as MATLAB's `feedback(G, H)`):
    /// G / (1 − sign·G·H). An error if the loop is ill-posed (the closed-loop
    /// denominator vanishes identically).
    pub fn feedback(
        &self,
        feedback: &TransferFunction,
        sign: f64,
    ) -> Result<TransferFunction, LtiError> {
        self.domain.require_same(&feedback.domain, "feedback")?;
        if !sign.is_finite() {
            return Err(LtiError::InvalidArgument {
                what: "feedback sign",
                requirement: "finite",
                value: sign,
            });
        }
        let num = polynomial::mul(&self.num, &feedback.den);
        let den = polynomial::add(
            &polynomial::mul(&self.den, &feedback.den),
            &polynomial::scale(&polynomial::mul(&self.num, &feedback.num), -sign),
        );
        if polynomial::is_zero(&den) {
            return Err(LtiError::IllPosed {
                operation: "feedback",
                matrix: "1 − sign·G·H",
                smallest_singular_value: 0.0,
            });
        }
        TransferFunction::new(num, den, self.domain)
    }

    /// The same function with a monic denominator.
    pub fn normalized(&self) -> TransferFunction {
        let tf = self.stripped();
        let lead = tf.den[0];
        TransferFunction {
            num: polynomial::scale(&tf.num, 1.0 / lead),
            den: polynomial::scale(&tf.den, 1.0 / lead),
            domain: tf.domain,
        }
    }
}

/// Coefficients of p(1 + w) in ascending powers of w (repeated synthetic
/// division by z − 1, Horner's scheme).
fn taylor_shift_at_one(p: &[f64]) -> Vec<f64> {
    let mut work = p.to_vec();
    let n = work.len();
    let mut out = Vec::with_capacity(n);
    for len in (1..=n).rev() {
        for i in 1..len {
            work[i] += work[i - 1];
        }
        out.push(work[len - 1]);
    }
    out
}

/// The realizations between the two forms (module docs).
impl StateSpace {
    /// A controllable-companion realization of a proper SISO transfer
    /// function, balanced exactly by powers of two (module docs).
    pub fn from_transfer_function(tf: &TransferFunction) -> Result<Self, LtiError> {
        let tf = TransferFunction::new(tf.num.clone(), tf.den.clone(), tf.domain)?;
        if !tf.is_proper() {
            return Err(LtiError::Improper {
                num_degree: polynomial::degree(&tf.num),
                den_degree: polynomial::degree(&tf.den),
            });
        }
        let n = polynomial::degree(&tf.den);
        let lead = tf.den[0];
        let den: Vec<f64> = tf.den.iter().map(|&c| c / lead).collect();
        let mut num = vec![0.0; n + 1 - tf.num.len()];
        num.extend(tf.num.iter().map(|&c| c / lead));
        let direct = num[0];
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        for j in 0..n {
            a[(0, j)] = -den[j + 1];
            c[(0, j)] = num[j + 1] - direct * den[j + 1];
        }
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        if n > 0 {
            b[(0, 0)] = 1.0;
        }
        let companion = StateSpace::new(a, b, c, DMatrix::from_element(1, 1, direct), tf.domain)?;
        Ok(companion.state_scaling().0)
    }

    /// The SISO transfer function from poles (eigenvalues of A), invariant
    /// zeros and one gain evaluation (module docs). The result is not
    /// cancelled: uncontrollable or unobservable modes appear as equal pole
    /// and zero pairs; call [`minimal_realization`](Self::minimal_realization)
    /// first to remove them.
    pub fn to_transfer_function(&self) -> Result<TransferFunction, LtiError> {
        self.require_siso("to_transfer_function")?;
        self.validate()?;
        let poles = self.poles()?;
        let den = polynomial::from_roots(&poles);
        let zeros = match self.invariant_zeros_siso()? {
            Some(zeros) => zeros,
            // G ≡ 0: every Markov parameter and D vanish.
            None => return TransferFunction::new(vec![0.0], den, self.domain),
        };
        let monic_num = polynomial::from_roots(&zeros);
        // Gain from G(x₀) = k · num(x₀)/den(x₀) at a point far from poles and
        // zeros, on a circle of radius beyond all of them (or 1 if there are
        // none), at the angle that maximises the distance to the nearest
        // root.
        let radius = poles
            .iter()
            .chain(&zeros)
            .map(|r| r.norm())
            .fold(1.0, f64::max)
            * 1.5;
        let candidate = (0..16)
            .map(|k| Complex64::from_polar(radius, 0.3 + k as f64 * std::f64::consts::PI / 16.0))
            .max_by(|x, y| {
                let dist = |p: &Complex64| {
                    poles
                        .iter()
                        .chain(&zeros)
                        .map(|r| (r - p).norm())
                        .fold(f64::INFINITY, f64::min)
                };
                dist(x).total_cmp(&dist(y))
            })
            .unwrap_or(Complex64::new(radius, 0.0));
        let evaluator = FrequencyEvaluator::new(self)?;
        let g = evaluator.eval(candidate)?[(0, 0)];
        let k = g / polynomial::eval_ratio(&monic_num, &den, candidate);
        let num = polynomial::scale(&monic_num, k.re);
        TransferFunction::new(num, den, self.domain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::test_support::assert_close;
    use crate::lti::test_support::c;

    fn ct(num: &[f64], den: &[f64]) -> TransferFunction {
        TransferFunction::new(num.to_vec(), den.to_vec(), Domain::Continuous).unwrap()
    }

    #[test]
    fn new_strips_and_validates() {
        let g = ct(&[0.0, 0.0, 1.0, 2.0], &[0.0, 1.0, 3.0, 2.0]);
        assert_eq!(g.num, vec![1.0, 2.0]);
        assert_eq!(g.den, vec![1.0, 3.0, 2.0]);
        assert!(matches!(
            TransferFunction::new(vec![1.0], vec![0.0, 0.0], Domain::Continuous),
            Err(LtiError::ZeroDenominator)
        ));
        assert!(matches!(
            TransferFunction::new(vec![f64::NAN], vec![1.0], Domain::Continuous),
            Err(LtiError::NotFinite { what: "numerator" })
        ));
        assert!(matches!(
            TransferFunction::new(vec![1.0], vec![1.0], Domain::Discrete { ts: 0.0 }),
            Err(LtiError::InvalidSampleTime { .. })
        ));
        assert_eq!(ct(&[], &[1.0]).num, vec![0.0]);
    }

    #[test]
    fn z_inverse_form_round_trip() {
        // (0.5 z⁻¹ + 0.2 z⁻²)/(1 − 1.2 z⁻¹ + 0.35 z⁻²) = (0.5 z + 0.2)/(z² − 1.2 z + 0.35)
        let g =
            TransferFunction::from_z_inverse(&[0.0, 0.5, 0.2], &[1.0, -1.2, 0.35], 0.01).unwrap();
        assert_eq!(g.num, vec![0.5, 0.2]);
        assert_eq!(g.den, vec![1.0, -1.2, 0.35]);
        let (b, f) = g.z_inverse_coefficients().unwrap();
        assert_eq!(b, vec![0.0, 0.5, 0.2]);
        assert_eq!(f, vec![1.0, -1.2, 0.35]);
        // Numerator longer than the denominator: a pole at z = 0 appears.
        let g = TransferFunction::from_z_inverse(&[1.0, 0.0, 0.3], &[1.0, -0.5], 0.01).unwrap();
        assert_eq!(g.num, vec![1.0, 0.0, 0.3]);
        assert_eq!(g.den, vec![1.0, -0.5, 0.0]);
        // Both evaluate as the z⁻¹ form does.
        let z = Complex64::from_polar(1.0, 0.7);
        let zi = z.inv();
        let want = (1.0 + 0.3 * zi * zi) / (1.0 - 0.5 * zi);
        assert!((g.eval(z) - want).norm() < 1e-15);
        // Common factors z⁻¹ cancel.
        let g = TransferFunction::from_z_inverse(&[1.0, 0.0], &[2.0, 0.0], 0.1).unwrap();
        assert_eq!((g.num.clone(), g.den.clone()), (vec![1.0], vec![2.0]));
    }

    #[test]
    fn evaluation_closed_forms() {
        // 1/(s + 1) at s = j: (1 − j)/2
        let g = ct(&[1.0], &[1.0, 1.0]);
        assert!((g.eval(c(0.0, 1.0)) - c(0.5, -0.5)).norm() < 1e-16);
        let r = g.freq_response(&[0.0, 1.0, 1e6]);
        assert_eq!(r[0], c(1.0, 0.0));
        assert!((r[2].norm() - 1e-6).abs() < 1e-18);
        // Discrete 1/(z − 0.5) at ω = π/(2 Ts): z = j, 1/(j − 0.5)
        let gd = TransferFunction::new(vec![1.0], vec![1.0, -0.5], Domain::Discrete { ts: 0.1 })
            .unwrap();
        let x = gd.freq_response(&[std::f64::consts::PI / 0.2])[0];
        assert!((x - c(-0.5, 1.0).inv()).norm() < 1e-15);
    }

    #[test]
    fn poles_zeros_and_properness() {
        let g = ct(&[1.0, 3.0], &[1.0, 3.0, 2.0]);
        let mut p = g.poles().unwrap();
        p.sort_by(|a, b| a.re.total_cmp(&b.re));
        assert_close(p[0].re, -2.0, 1e-14);
        assert_close(p[1].re, -1.0, 1e-14);
        let z = g.zeros().unwrap();
        assert_eq!(z.len(), 1);
        assert_close(z[0].re, -3.0, 1e-15);
        assert!(g.is_proper());
        assert!(!ct(&[1.0, 0.0, 0.0], &[1.0, 1.0]).is_proper());
        assert!(ct(&[0.0], &[1.0, 1.0]).zeros().unwrap().is_empty());
    }

    #[test]
    fn dc_gain_cases() {
        assert_close(ct(&[1.0, 3.0], &[1.0, 3.0, 2.0]).dc_gain(), 1.5, 1e-15);
        // s/(s² + s) = 1/(s + 1) after cancelling s.
        assert_close(ct(&[1.0, 0.0], &[1.0, 1.0, 0.0]).dc_gain(), 1.0, 1e-15);
        // −2/(s(s + 1)) → −∞ as s → 0⁺.
        assert_eq!(ct(&[-2.0], &[1.0, 1.0, 0.0]).dc_gain(), f64::NEG_INFINITY);
        // s/(s + 1) → 0.
        assert_eq!(ct(&[1.0, 0.0], &[1.0, 1.0]).dc_gain(), 0.0);
        // Discrete: 0.2/(z − 0.8) → 1; 0.1 z/(z − 1) → +∞; (z − 1)/(z − 1)(z − 0.5) → 2.
        let d = |num: &[f64], den: &[f64]| {
            TransferFunction::new(num.to_vec(), den.to_vec(), Domain::Discrete { ts: 1.0 }).unwrap()
        };
        assert_close(d(&[0.2], &[1.0, -0.8]).dc_gain(), 1.0, 1e-14);
        assert_eq!(d(&[0.1, 0.0], &[1.0, -1.0]).dc_gain(), f64::INFINITY);
        assert_close(
            d(&[1.0, -1.0], &polynomial::mul(&[1.0, -1.0], &[1.0, -0.5])).dc_gain(),
            2.0,
            1e-14,
        );
    }

    #[test]
    fn taylor_shift_matches_binomial_expansion() {
        // z² − 3z + 2 at z = 1 + w: w² − w, ascending [0, −1, 1]
        assert_eq!(taylor_shift_at_one(&[1.0, -3.0, 2.0]), vec![0.0, -1.0, 1.0]);
    }

    /// Series, parallel and feedback against pointwise complex arithmetic.
    #[test]
    fn interconnections_match_pointwise_arithmetic() {
        let g = ct(&[2.0, 1.0], &[1.0, 3.0, 2.0]);
        let h = ct(&[1.0], &[0.5, 1.0]);
        let series = g.series(&h).unwrap();
        let parallel = g.parallel(&h).unwrap();
        let negative = g.feedback(&h, -1.0).unwrap();
        let positive = g.feedback(&h, 1.0).unwrap();
        for w in [0.0, 0.3, 2.0, 50.0] {
            let x = c(0.0, w);
            let (gx, hx) = (g.eval(x), h.eval(x));
            assert!((series.eval(x) - gx * hx).norm() < 1e-14);
            assert!((parallel.eval(x) - (gx + hx)).norm() < 1e-14);
            assert!((negative.eval(x) - gx / (1.0 + gx * hx)).norm() < 1e-14);
            assert!((positive.eval(x) - gx / (1.0 - gx * hx)).norm() < 1e-14);
        }
        let gd =
            TransferFunction::new(vec![1.0], vec![1.0, 0.5], Domain::Discrete { ts: 0.1 }).unwrap();
        assert!(matches!(
            g.series(&gd),
            Err(LtiError::DomainMismatch { .. })
        ));
        // 1/(1 − 1·1) is no system.
        let one = ct(&[1.0], &[1.0]);
        assert!(matches!(
            one.feedback(&one, 1.0),
            Err(LtiError::IllPosed { .. })
        ));
    }
}
