//! The start of the fit (steps 1–4 of the [module doc](super)): the poles
//! of R(λ) = |W(jω)|², λ = ω², by relaxed vector fitting (\[GS99\],
//! \[Gus06\]) from several starts, in λ and in 1/λ; the zeros as the poles
//! of 1/R; and the s-plane roots of W from them by spectral factorization
//! (\[Youla61\]). Knows nothing of the refinement that follows.

use nalgebra::{DMatrix, DVector};

use super::{Complex64, MagnitudeFitError, Samples};

/// Relocation stops when the RMS relative error of the residue fit is below
/// this.
const RELOCATION_TOLERANCE: f64 = 1e-14;
/// A relocation that lowers that error by less than this fraction does not
/// count as progress.
const RELOCATION_IMPROVEMENT: f64 = 1e-3;
/// How many candidate pole sets (and zero sets) go on to the refinement.
const CANDIDATES_PER_ROLE: usize = 2;
/// Candidate root sets closer than this (relative) count as one.
const SAME_ROOTS_TOLERANCE: f64 = 1e-6;
/// Relocation stops after this many iterations without progress.
const RELOCATION_STALL_ITERATIONS: usize = 4;
/// Below this |d₀| (relative to the largest coefficient) the relaxed step is
/// replaced by the classical one with d₀ = 1 (\[Gus06\] §III).
const RELAXATION_FLOOR: f64 = 1e-8;
/// Real λ-poles are kept at or below −(this · ω_min)², so that a fit that
/// wants an integrator gets a stable pole far below the band.
const SLOWEST_POLE_FRACTION: f64 = 1e-6;
const NEWTON_MAX_STEPS: usize = 40;
const SVD_MAX_ITERATIONS: usize = 10_000;
/// Least squares switch from QR to the minimum-norm SVD solution below this
/// ratio of the smallest to the largest |R_ii|.
const LEAST_SQUARES_RCOND: f64 = 1e-11;

/// A set of λ-poles closed under conjugation: real poles and pairs
/// (stored by the member with positive imaginary part).
#[derive(Debug, Clone)]
struct Poles {
    real: Vec<f64>,
    pairs: Vec<Complex64>,
}

impl Poles {
    fn order(&self) -> usize {
        self.real.len() + 2 * self.pairs.len()
    }

    /// All poles, pairs as both members.
    fn roots(&self) -> Vec<Complex64> {
        let mut out: Vec<Complex64> = self.real.iter().map(|&r| Complex64::new(r, 0.0)).collect();
        for p in &self.pairs {
            out.push(*p);
            out.push(p.conj());
        }
        out
    }

    /// The real basis at λ: 1/(λ − ρ) for a real pole; for a pair
    /// ρ = a + jb, 2(λ − a)/|λ − ρ|² and −2b/|λ − ρ|², which are
    /// 1/(λ−ρ) + 1/(λ−ρ̄) and j/(λ−ρ) − j/(λ−ρ̄) (\[GS99\] Appendix).
    fn basis(&self, lambda: f64, out: &mut [f64]) {
        let mut k = 0;
        for &r in &self.real {
            out[k] = 1.0 / (lambda - r);
            k += 1;
        }
        for p in &self.pairs {
            let (dx, b) = (lambda - p.re, p.im);
            let denominator = dx * dx + b * b;
            out[k] = 2.0 * dx / denominator;
            out[k + 1] = -2.0 * b / denominator;
            k += 2;
        }
    }

    /// The real realization (A, B) with C (λI − A)⁻¹ B = Σ c_j φ_j(λ):
    /// A = diag(ρ) for real poles and [[a, b], [−b, a]] for pairs,
    /// B = 1 and (2, 0) respectively.
    fn realization(&self) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.order();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DVector::zeros(n);
        let mut k = 0;
        for &r in &self.real {
            a[(k, k)] = r;
            b[k] = 1.0;
            k += 1;
        }
        for p in &self.pairs {
            a[(k, k)] = p.re;
            a[(k, k + 1)] = p.im;
            a[(k + 1, k)] = -p.im;
            a[(k + 1, k + 1)] = p.re;
            b[k] = 2.0;
            k += 2;
        }
        (a, b)
    }

    /// The poles in the variable 1/λ (or back): ρ ↦ 1/ρ.
    fn inverted(&self) -> Self {
        Poles {
            real: self.real.iter().map(|r| 1.0 / r).collect(),
            // 1/ρ has the opposite sign of Im ρ: keep the upper member.
            pairs: self
                .pairs
                .iter()
                .map(|p| (Complex64::new(1.0, 0.0) / p).conj())
                .collect(),
        }
    }

    /// The sizes of the diagonal blocks of [`Poles::realization`].
    fn block_sizes(&self) -> impl Iterator<Item = usize> {
        std::iter::repeat_n(1, self.real.len()).chain(std::iter::repeat_n(2, self.pairs.len()))
    }
}

/// σ(λ) = d₀ + Σ d_j φ_j(λ) over a pole set.
struct PartialFractions<'a> {
    poles: &'a Poles,
    constant: f64,
    coefficients: Vec<f64>,
}

impl PartialFractions<'_> {
    /// The complex residues r_j of Σ r_j/(λ − ρ_j), over all poles.
    fn residues(&self) -> Vec<(Complex64, Complex64)> {
        let mut out = Vec::with_capacity(self.poles.order());
        let mut k = 0;
        for &r in &self.poles.real {
            out.push((
                Complex64::new(r, 0.0),
                Complex64::new(self.coefficients[k], 0.0),
            ));
            k += 1;
        }
        for p in &self.poles.pairs {
            let residue = Complex64::new(self.coefficients[k], self.coefficients[k + 1]);
            out.push((*p, residue));
            out.push((p.conj(), residue.conj()));
            k += 2;
        }
        out
    }

    /// The zeros: eigenvalues of A − B C/d₀ after balancing, polished by
    /// Newton's method on the partial fractions.
    fn zeros(&self, stage: &'static str) -> Result<Vec<Complex64>, MagnitudeFitError> {
        let (a, b) = self.poles.realization();
        let n = a.nrows();
        // Diagonal similarity S⁻¹(A − BC/d₀)S that equalizes |B_i| and
        // |C_i/d₀| block by block (the pair blocks stay rotations).
        let c: Vec<f64> = self
            .coefficients
            .iter()
            .map(|c| c / self.constant)
            .collect();
        let mut scale = vec![1.0; n];
        let mut k = 0;
        for size in self.poles.block_sizes() {
            let bn = (k..k + size).map(|i| b[i] * b[i]).sum::<f64>().sqrt();
            let cn = (k..k + size).map(|i| c[i] * c[i]).sum::<f64>().sqrt();
            let s = if bn > 0.0 && cn > 0.0 {
                (bn / cn).sqrt()
            } else {
                1.0
            };
            for entry in scale.iter_mut().skip(k).take(size) {
                *entry = s;
            }
            k += size;
        }
        let m = DMatrix::from_fn(n, n, |i, j| a[(i, j)] - b[i] / scale[i] * c[j] * scale[j]);
        if m.iter().any(|v| !v.is_finite()) {
            return Err(MagnitudeFitError::NotFinite { stage });
        }
        let estimates = crate::linalg::eigenvalues(&m)
            .map_err(|source| MagnitudeFitError::Eigenvalues { stage, source })?;
        let residues = self.residues();
        // Absolute accuracy of the eigenvalues of a backward-stable method.
        let accuracy = 1e3 * f64::EPSILON * m.norm();
        let mut roots = Vec::with_capacity(n);
        for estimate in estimates {
            if estimate.im < 0.0 {
                continue;
            }
            let root = polish_root(self.constant, &residues, estimate, accuracy);
            roots.push(root);
            if root.im != 0.0 {
                roots.push(root.conj());
            }
        }
        Ok(roots)
    }
}

/// The value and derivative of c₀ + Σ r_j/(λ − ρ_j).
fn value_and_derivative(
    constant: f64,
    residues: &[(Complex64, Complex64)],
    lambda: Complex64,
) -> (Complex64, Complex64) {
    let mut value = Complex64::new(constant, 0.0);
    let mut derivative = Complex64::new(0.0, 0.0);
    for &(pole, residue) in residues {
        let inv = Complex64::new(1.0, 0.0) / (lambda - pole);
        value += residue * inv;
        derivative -= residue * inv * inv;
    }
    (value, derivative)
}

/// Newton's method from an eigenvalue estimate; a real estimate stays real
/// (the function is real on the real axis). The polished root is kept only
/// if the function is smaller there and it stayed within the estimate's
/// uncertainty (half its size, or the eigenvalue accuracy), so that it
/// cannot wander to a neighbouring root.
fn polish_root(
    constant: f64,
    residues: &[(Complex64, Complex64)],
    estimate: Complex64,
    accuracy: f64,
) -> Complex64 {
    let real = estimate.im == 0.0;
    let start_value = value_and_derivative(constant, residues, estimate).0.norm();
    let mut lambda = estimate;
    for _ in 0..NEWTON_MAX_STEPS {
        let (value, derivative) = value_and_derivative(constant, residues, lambda);
        let mut step = value / derivative;
        if real {
            step.im = 0.0;
        }
        if !(step.re.is_finite() && step.im.is_finite()) {
            break;
        }
        lambda -= step;
        if step.norm() <= 4.0 * f64::EPSILON * lambda.norm() {
            break;
        }
    }
    let end_value = value_and_derivative(constant, residues, lambda).0.norm();
    let moved = (lambda - estimate).norm();
    let finite = lambda.re.is_finite() && lambda.im.is_finite();
    if finite && end_value <= start_value && moved <= 0.5 * estimate.norm() + accuracy {
        lambda
    } else {
        estimate
    }
}

/// Least squares min ‖M x − rhs‖ (M has at least as many rows as columns)
/// with the columns of M scaled to unit norm: Householder QR, or the SVD's
/// minimum-norm solution when R is nearly singular (more poles than the
/// data need).
fn least_squares(
    mut m: DMatrix<f64>,
    rhs: DVector<f64>,
    stage: &'static str,
) -> Result<DVector<f64>, MagnitudeFitError> {
    let scales: Vec<f64> = (0..m.ncols())
        .map(|j| {
            let norm = m.column(j).norm();
            if norm > 0.0 { norm } else { 1.0 }
        })
        .collect();
    for (j, s) in scales.iter().enumerate() {
        m.column_mut(j).unscale_mut(*s);
    }
    if m.iter().chain(rhs.iter()).any(|v| !v.is_finite()) {
        return Err(MagnitudeFitError::NotFinite { stage });
    }
    let p = m.ncols();
    let qr = m.clone().qr();
    let r = qr.r();
    let diagonal = r.diagonal().map(f64::abs);
    let well_conditioned = diagonal.min() > LEAST_SQUARES_RCOND * diagonal.max();
    let mut x = if well_conditioned {
        let mut qtb = rhs.clone();
        qr.q_tr_mul(&mut qtb);
        r.solve_upper_triangular(&qtb.rows(0, p).into_owned())
            .ok_or(MagnitudeFitError::LeastSquares { stage })?
    } else {
        let svd = nalgebra::SVD::try_new(m, true, true, f64::EPSILON, SVD_MAX_ITERATIONS)
            .ok_or(MagnitudeFitError::LeastSquares { stage })?;
        let tolerance = f64::EPSILON * svd.singular_values.max() * svd.singular_values.len() as f64;
        svd.solve(&rhs, tolerance)
            .map_err(|_| MagnitudeFitError::LeastSquares { stage })?
    };
    for (j, s) in scales.iter().enumerate() {
        x[j] /= s;
    }
    Ok(x)
}

/// The candidate poles of a type-(n, n) rational fit to the samples, as
/// s-plane spectral factors: vector fitting from real and from complex
/// starting poles, in λ and in 1/λ, and the [`CANDIDATES_PER_ROLE`] best by
/// their residue-fit error. The variable matters: partial fractions in λ
/// represent a function that is much smaller at low frequency than at
/// λ → ∞ only through cancellation of large residues, and those in 1/λ
/// the mirror case.
pub(super) fn candidate_roots(
    samples: &Samples,
    order: usize,
    max_iterations: usize,
) -> Result<(Vec<Vec<Complex64>>, usize), MagnitudeFitError> {
    let inverted = samples.in_inverse_variable();
    let mut found = Vec::with_capacity(4);
    let mut iterations = 0;
    for inverse in [false, true] {
        for complex_start in [false, true] {
            let data = if inverse { &inverted } else { samples };
            let (poles, error, used) = relocate_poles(data, order, max_iterations, complex_start)?;
            iterations += used;
            found.push((error, if inverse { poles.inverted() } else { poles }));
        }
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Starts often converge to the same poles; a repeat would only be
    // refined to the same result, so the next distinct set takes its place.
    let mut roots: Vec<Vec<Complex64>> = Vec::with_capacity(CANDIDATES_PER_ROLE);
    for (_, poles) in &found {
        let candidate = spectral_factor(poles);
        if roots.len() < CANDIDATES_PER_ROLE && !roots.iter().any(|r| same_roots(r, &candidate)) {
            roots.push(candidate);
        }
    }
    Ok((roots, iterations))
}

/// Whether two root sets agree to [`SAME_ROOTS_TOLERANCE`] relative to
/// each root's size (as multisets; they are small).
fn same_roots(a: &[Complex64], b: &[Complex64]) -> bool {
    let mut unused: Vec<Complex64> = b.to_vec();
    a.len() == b.len()
        && a.iter().all(|r| {
            let nearest = unused
                .iter()
                .position(|u| (u - r).norm() <= SAME_ROOTS_TOLERANCE * r.norm().max(u.norm()));
            nearest.map(|i| unused.swap_remove(i)).is_some()
        })
}

/// Relaxed vector fitting of the n poles of a type-(n, n) rational function
/// of λ to the samples (\[GS99\], \[Gus06\]). Returns the best poles met, judged
/// by the RMS relative error of the residue fit they allow
/// ([`residue_fit_error`]), that error and the relocations done; stops when that error
/// reaches the rounding level or has not improved for
/// [`RELOCATION_STALL_ITERATIONS`] relocations.
fn relocate_poles(
    samples: &Samples,
    order: usize,
    max_iterations: usize,
    complex_start: bool,
) -> Result<(Poles, f64, usize), MagnitudeFitError> {
    let k_count = samples.len();
    let (lo, hi) = (samples.omega[0], samples.omega[k_count - 1]);
    let slowest = -(SLOWEST_POLE_FRACTION * lo).powi(2);
    let mut poles = starting_poles(order, lo, hi, complex_start);
    let mut phi = vec![0.0; order];
    let mut iterations = 0;
    let mut best: Option<(f64, Poles)> = None;
    let mut stalled = 0;
    loop {
        let error = residue_fit_error(samples, &poles)?;
        match &best {
            Some((best_error, _)) if error >= *best_error * (1.0 - RELOCATION_IMPROVEMENT) => {
                stalled += 1;
            }
            _ => stalled = 0,
        }
        if best
            .as_ref()
            .is_none_or(|(best_error, _)| error < *best_error)
        {
            best = Some((error, poles.clone()));
        }
        if error <= RELOCATION_TOLERANCE
            || stalled >= RELOCATION_STALL_ITERATIONS
            || iterations >= max_iterations
        {
            break;
        }
        iterations += 1;

        // Unknowns [c₀, c_1..c_n, d₀, d_1..d_n]; rows divided by f_k.
        let mut m = DMatrix::zeros(k_count + 1, 2 * order + 2);
        let mut rhs = DVector::zeros(k_count + 1);
        let mut constraint = vec![0.0; order + 1];
        let total_row_weight: f64 = samples.row_weight.iter().sum();
        for k in 0..k_count {
            poles.basis(samples.lambda[k], &mut phi);
            let w = samples.row_weight[k];
            residue_columns(&mut m, k, w, samples.target[k], &phi);
            m[(k, order + 1)] = -w;
            for j in 0..order {
                m[(k, order + 2 + j)] = -w * phi[j];
            }
            constraint[0] += w;
            for j in 0..order {
                constraint[1 + j] += w * phi[j];
            }
        }
        // [Gus06] eq. (8): the mean of σ over the samples is 1, with a weight
        // comparable to all other rows together.
        let emphasis = samples.weight.iter().sum::<f64>().sqrt() / total_row_weight;
        for (j, value) in constraint.iter().enumerate() {
            m[(k_count, order + 1 + j)] = emphasis * value;
        }
        rhs[k_count] = emphasis * total_row_weight;
        let x = least_squares(m, rhs, "pole relocation")?;
        let mut d0 = x[order + 1];
        let mut d: Vec<f64> = (0..order).map(|j| x[order + 2 + j]).collect();
        let largest = d.iter().fold(d0.abs(), |acc, v| acc.max(v.abs()));
        if d0.abs() <= RELAXATION_FLOOR * largest || !d0.is_finite() {
            // Classical step: σ = 1 + Σ d_j φ_j.
            let mut m = DMatrix::zeros(k_count, 2 * order + 1);
            let mut rhs = DVector::zeros(k_count);
            for k in 0..k_count {
                poles.basis(samples.lambda[k], &mut phi);
                let w = samples.row_weight[k];
                residue_columns(&mut m, k, w, samples.target[k], &phi);
                for j in 0..order {
                    m[(k, order + 1 + j)] = -w * phi[j];
                }
                rhs[k] = w;
            }
            let x = least_squares(m, rhs, "pole relocation (classical)")?;
            d0 = 1.0;
            d = (0..order).map(|j| x[order + 1 + j]).collect();
        }
        // The zeros of σ are the next poles.
        let sigma = PartialFractions {
            poles: &poles,
            constant: d0,
            coefficients: d,
        };
        let next = sigma.zeros("pole relocation")?;
        poles = admissible_poles(&next, slowest);
    }
    match best {
        Some((error, poles)) => Ok((poles, error, iterations)),
        None => Err(MagnitudeFitError::NotFinite {
            stage: "pole relocation",
        }),
    }
}

/// Starting poles log-spaced over the band: real (λ = −ω_j²), or pairs of
/// s-poles with damping ½ (λ = ω_j² e^{±jπ/3}) and one real pole if n is odd.
fn starting_poles(order: usize, lo: f64, hi: f64, complex: bool) -> Poles {
    let corner = |j: usize, count: usize| {
        let t = (j as f64 + 0.5) / count as f64;
        (lo * (hi / lo).powf(t)).powi(2)
    };
    if !complex {
        return Poles {
            real: (0..order).map(|j| -corner(j, order)).collect(),
            pairs: Vec::new(),
        };
    }
    let pairs = order / 2;
    Poles {
        real: if order % 2 == 1 {
            vec![-(lo * hi)]
        } else {
            Vec::new()
        },
        pairs: (0..pairs)
            .map(|j| Complex64::from_polar(corner(j, pairs), std::f64::consts::FRAC_PI_3))
            .collect(),
    }
}

/// Sorts the roots of σ into real ones and pairs (a pair by its member with
/// positive imaginary part), reflects real ones on the positive λ axis
/// (they would be poles of W on the imaginary axis) and keeps them at or
/// below `slowest`.
fn admissible_poles(roots: &[Complex64], slowest: f64) -> Poles {
    let mut real = Vec::new();
    let mut pairs = Vec::new();
    for &r in roots {
        if r.im == 0.0 {
            real.push((-r.re.abs()).min(slowest));
        } else if r.im > 0.0 {
            pairs.push(r);
        }
    }
    Poles { real, pairs }
}

/// With the poles fixed, the RMS relative error
/// Row `k` of R(λ_k)/f_k in the unknowns [c₀, c_1..c_n] of R = c₀ + Σ c_j φ_j,
/// weighted by `w`: the first n + 1 columns of every least-squares system
/// here (\[Gus06\]).
fn residue_columns(m: &mut DMatrix<f64>, k: usize, w: f64, f: f64, phi: &[f64]) {
    m[(k, 0)] = w / f;
    for (j, p) in phi.iter().enumerate() {
        m[(k, 1 + j)] = w * p / f;
    }
}

/// √(Σ w_k (R(λ_k)/f_k − 1)² / Σ w_k) of the best R = c₀ + Σ c_j φ_j.
fn residue_fit_error(samples: &Samples, poles: &Poles) -> Result<f64, MagnitudeFitError> {
    let order = poles.order();
    let k_count = samples.len();
    let mut phi = vec![0.0; order];
    let mut m = DMatrix::zeros(k_count, order + 1);
    let mut rhs = DVector::zeros(k_count);
    for k in 0..k_count {
        poles.basis(samples.lambda[k], &mut phi);
        let w = samples.row_weight[k];
        residue_columns(&mut m, k, w, samples.target[k], &phi);
        rhs[k] = w;
    }
    let x = least_squares(m.clone(), rhs.clone(), "residues")?;
    let residual = (m * x - rhs).norm_squared();
    Ok((residual / samples.weight.iter().sum::<f64>()).sqrt())
}

/// \[Youla61\]: the s-plane roots of W from the λ-roots of R = |W|², λ = −s².
fn spectral_factor(poles: &Poles) -> Vec<Complex64> {
    poles
        .roots()
        .into_iter()
        .map(left_half_plane_root)
        .collect()
}

/// The root of s² = −λ with negative real part (λ off the positive real
/// axis, which [`admissible_poles`] guarantees).
fn left_half_plane_root(lambda: Complex64) -> Complex64 {
    -(-lambda).sqrt() // principal branch: Re √ ≥ 0
}
