//! The generalized plant of the paper's Fig. 8 and eq. (9), the continuous
//! models it is built from and D-scaling of its uncertainty channels. What
//! is read off a built plant has a file of its own: the H∞ assumption
//! checks in `assumptions` ([`check_hinf_assumptions`]), and what no
//! controller can beat at ω = 0 in `low_frequency` ([`LowFrequencyLimit`]
//! from the DC gains, the DC floor of μ under integral action
//! [`DcFloor`]).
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
use serde::{Deserialize, Serialize};

use super::dense::vcat;
use super::error::{self, SynthError};
use super::mu::{BlockStructure, FullBlock};
use super::options::WeightsConfig;
use super::weights::weight_state_space;
use crate::lti::{Domain, StateSpace, TransferFunction};

mod assumptions;
mod low_frequency;

pub use assumptions::{ASSUMPTION_TOLERANCE, AssumptionReport, check_hinf_assumptions};
pub use low_frequency::{DcFloor, DcFloorOutcome, LowFrequencyLimit};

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

#[cfg(test)]
mod tests;
