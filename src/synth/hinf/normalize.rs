//! The transformations that bring a generalized plant to the form the
//! two-Riccati formulas need (\[GD88\], \[ZDG96\] ch. 17, SLICOT SB10PD):
//!
//! 1. **State scaling** x = T x̃ with T = diag(t) powers of two
//!    (`lti::StateSpace::state_scaling`, as TB01ID): the Hamiltonians of a
//!    plant whose time constants range from 40 s to 1 ms are otherwise badly
//!    balanced and the X-Riccati loses digits.
//! 2. **Loop shifting of D22** (\[SLC89\], \[ZDG96\] ch. 17): the controller
//!    K₀ is designed for P with D22 = 0 (ỹ = y − D22 u) and the controller of
//!    P is K = K₀(I + D22 K₀)⁻¹.
//! 3. **Normalization of D12 and D21** by their SVDs: with
//!    D12 = U₁ Σ₁₂ V₁₂ᵀ (U₁ p1×m2) and D21 = U₂₁ Σ₂₁ V₁ᵀ (V₁ m1×p2), and
//!    orthogonal Q12 = [U⊥, U₁], Q21 = [V⊥, V₁],
//!
//!    ```text
//!    z̃ = Q12ᵀ z,  w = Q21 w̃,  u = T_u ũ (T_u = V₁₂ Σ₁₂⁻¹),  ỹ = T_y y (T_y = Σ₂₁⁻¹ U₂₁ᵀ)
//!    ```
//!
//!    give D̃12 = [0; I] and D̃21 = [0 I]; ‖T_z̃w̃‖∞ = ‖T_zw‖∞ because Q12 and
//!    Q21 are orthogonal, and K = T_u K̃ T_y. The singular values Σ₁₂ and Σ₂₁
//!    are the paper's r12 and r21 (eq. (16)).
//!
//! # References
//! - \[GD88\]; \[ZDG96\] ch. 17 (loop shifting, relaxing the assumptions).
//! - \[SLC89\] M. G. Safonov, D. J. N. Limebeer, R. Y. Chiang, "Simplifying
//!   the H∞ theory via loop-shifting, matrix-pencil and descriptor
//!   concepts", Int. J. Control 50(6), 1989.
//! - SLICOT SB10PD (normalization), TB01ID (balancing).

use nalgebra::{DMatrix, DVector};

use crate::synth::dense::{self, hcat};
use crate::synth::error::SynthError;
use crate::synth::generalized_plant::GeneralizedPlant;

/// The plant after the three transformations, with what is needed to undo
/// them.
#[derive(Debug, Clone)]
pub(crate) struct NormalizedPlant {
    /// Sizes: w, u, z, y.
    pub m1: usize,
    pub m2: usize,
    pub p1: usize,
    pub p2: usize,
    /// The state scaling t (x = diag(t) x̃).
    pub state_scaling: DVector<f64>,
    /// The state-scaled plant in its original channel coordinates.
    pub a: DMatrix<f64>,
    pub b2: DMatrix<f64>,
    pub c1: DMatrix<f64>,
    pub c2: DMatrix<f64>,
    pub d12: DMatrix<f64>,
    pub d22: DMatrix<f64>,
    /// Normalized: B̃1 = B1 Q21, B̃2 = B2 T_u, C̃1 = Q12ᵀ C1, C̃2 = T_y C2,
    /// D̃11 = Q12ᵀ D11 Q21 (D̃12 = [0; I], D̃21 = [0 I], D̃22 = 0).
    pub b1n: DMatrix<f64>,
    pub b2n: DMatrix<f64>,
    pub c1n: DMatrix<f64>,
    pub c2n: DMatrix<f64>,
    pub d11n: DMatrix<f64>,
    pub q12: DMatrix<f64>,
    pub q21: DMatrix<f64>,
    pub t_u: DMatrix<f64>,
    pub t_y: DMatrix<f64>,
    /// Singular values of D12 and D21, descending (r12, r21).
    pub r12: Vec<f64>,
    pub r21: Vec<f64>,
}

/// An orthogonal basis of the orthogonal complement of the columns of `u`
/// (which are orthonormal): the trailing columns of the full Householder Q
/// of [u I] (the leading ones span range(u)).
fn orthogonal_complement(u: &DMatrix<f64>) -> DMatrix<f64> {
    let (rows, cols) = u.shape();
    let q = hcat(&[u, &DMatrix::identity(rows, rows)]).qr().q();
    q.columns(cols, rows - cols).into_owned()
}

impl NormalizedPlant {
    /// Assumes A3 and A4 hold (checked before).
    pub fn new(plant: &GeneralizedPlant) -> Result<Self, SynthError> {
        let (m1, m2, p1, p2) = (
            plant.n_disturbance,
            plant.n_control,
            plant.n_error,
            plant.n_measurement,
        );
        let (scaled, state_scaling) = plant.p.state_scaling();
        let scaled = plant.with_model(scaled);
        let (b1, b2, c1, c2) = (scaled.b1(), scaled.b2(), scaled.c1(), scaled.c2());
        let (d11, d12, d21, d22) = (scaled.d11(), scaled.d12(), scaled.d21(), scaled.d22());

        let svd12 = dense::svd_full("D12", &d12)?;
        let (u1, v12t) = (svd12.u, svd12.v_t);
        let r12: Vec<f64> = svd12.singular_values.iter().copied().collect();
        let q12 = hcat(&[&orthogonal_complement(&u1), &u1]);
        let sigma12_inv =
            DMatrix::from_diagonal(&DVector::from_iterator(m2, r12.iter().map(|s| 1.0 / s)));
        let t_u = v12t.transpose() * sigma12_inv;

        let svd21 = dense::svd_full("D21", &d21)?;
        let u21 = svd21.u;
        let v1 = svd21.v_t.transpose();
        let r21: Vec<f64> = svd21.singular_values.iter().copied().collect();
        let q21 = hcat(&[&orthogonal_complement(&v1), &v1]);
        let sigma21_inv =
            DMatrix::from_diagonal(&DVector::from_iterator(p2, r21.iter().map(|s| 1.0 / s)));
        let t_y = sigma21_inv * u21.transpose();

        Ok(NormalizedPlant {
            m1,
            m2,
            p1,
            p2,
            state_scaling,
            a: scaled.p.a.clone(),
            b1n: &b1 * &q21,
            b2n: &b2 * &t_u,
            c1n: q12.transpose() * &c1,
            c2n: &t_y * &c2,
            d11n: q12.transpose() * &d11 * &q21,
            b2,
            c1,
            c2,
            d12,
            d22,
            q12,
            q21,
            t_u,
            t_y,
            r12,
            r21,
        })
    }

    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// The blocks of D̃11 = [D1111 D1112; D1121 D1122]: rows split after
    /// p1 − m2 (the errors that u cannot reach), columns after m1 − p2 (the
    /// disturbances that y does not see).
    pub fn d11_blocks(&self) -> [DMatrix<f64>; 4] {
        let (r, c) = (self.p1 - self.m2, self.m1 - self.p2);
        let d = &self.d11n;
        [
            d.view((0, 0), (r, c)).into_owned(),
            d.view((0, c), (r, self.p2)).into_owned(),
            d.view((r, 0), (self.m2, c)).into_owned(),
            d.view((r, c), (self.m2, self.p2)).into_owned(),
        ]
    }

    /// The lower bound on γ from the direct feedthrough (\[GD88\], Parrott's
    /// theorem): γ > max(σ̄[D1111 D1112], σ̄[D1111; D1121]) for every
    /// controller, since the closed loop's D = D11 + D12 D_K D21 cannot
    /// change those blocks.
    pub fn feedthrough_bound(&self) -> Result<f64, SynthError> {
        let [d1111, d1112, d1121, _] = self.d11_blocks();
        let rows = hcat(&[&d1111, &d1112]);
        let cols = dense::vcat(&[&d1111, &d1121]);
        Ok(dense::max_singular_value("[D1111 D1112]", &rows)?
            .max(dense::max_singular_value("[D1111; D1121]", &cols)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::{Domain, StateSpace};
    use crate::synth::mu::{BlockStructure, FullBlock};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn normalization_gives_the_standard_d12_d21() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n, m1, m2, p1, p2) = (4, 3, 2, 4, 1);
        let mut r = |rows, cols| DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0));
        let p = StateSpace::new(
            r(n, n) - DMatrix::identity(n, n) * 3.0,
            r(n, m1 + m2),
            r(p1 + p2, n),
            r(p1 + p2, m1 + m2),
            Domain::Continuous,
        )
        .unwrap();
        let structure = BlockStructure::new(vec![FullBlock { rows: p1, cols: m1 }]).unwrap();
        let plant = GeneralizedPlant::new(p, m1, m2, p1, p2, structure, vec![], vec![]).unwrap();
        let norm = NormalizedPlant::new(&plant).unwrap();
        let eye = |k| DMatrix::<f64>::identity(k, k);
        let d12n = norm.q12.transpose() * &norm.d12 * &norm.t_u;
        let mut want12 = DMatrix::zeros(p1, m2);
        want12.view_mut((p1 - m2, 0), (m2, m2)).copy_from(&eye(m2));
        assert!((d12n - want12).norm() < 1e-13);
        let d21n = &norm.t_y * plant.d21() * &norm.q21;
        let mut want21 = DMatrix::zeros(p2, m1);
        want21.view_mut((0, m1 - p2), (p2, p2)).copy_from(&eye(p2));
        assert!((d21n - want21).norm() < 1e-13);
        assert!((norm.q12.transpose() * &norm.q12 - eye(p1)).norm() < 1e-13);
        assert!((norm.q21.transpose() * &norm.q21 - eye(m1)).norm() < 1e-13);
        // The scaling is a similarity: the scaled A has A's spectrum and
        // diag(t)⁻¹ A diag(t) reproduces it entry by entry.
        let t = &norm.state_scaling;
        let back =
            DMatrix::from_diagonal(t) * &norm.a * DMatrix::from_diagonal(&t.map(|x| 1.0 / x));
        assert!((back - &plant.p.a).norm() < 1e-13 * plant.p.a.norm());
    }
}
