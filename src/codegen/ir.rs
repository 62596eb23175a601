//! The controller code as data: which products are summed, in which order,
//! with which stored coefficient values.
//!
//! The generated ST, the Rust [`reference`](super::reference) and the cost
//! count all read this one description, so the operation order is defined
//! once. A [`Sum`] `t₀ + t₁ + … + t_m` of products `tₖ = cₖ · vₖ` is
//! evaluated left to right, `((t₀ + t₁) + t₂) + …`, each product and each
//! partial sum rounded to the element type: that is the order IEC 61131-3
//! prescribes for operators of equal precedence (\[IEC13\] §7.3.2) and the
//! order of the `acc := acc + …` loops.
//!
//! Per call with an update pending (`x` holds x[k−1], `e_prev` holds e[k−1],
//! the input `u_sat` holds u_sat[k−1]), for the controller
//! x[k+1] = A x\[k\] + B_e e\[k\] + B_s u_sat\[k\], u\[k\] = C x\[k\] + D e\[k\]:
//!
//! ```text
//! r_f          := r      if a prefilter is on and the call starts it
//! e            := r − y                      (r_f − y with a prefilter)
//! x_next[i]    := Σ_{j ∈ cols(i)} A[i,j]·x[j] + B_e[i]·e_prev + B_s[i]·u_sat   (i = 1..n)
//! x[i]         := x_next[i]                                                  (i = 1..n)
//! u            := Σ_j C[j]·x[j] + D·e
//! u_limited    := LIMIT(u_min, u, u_max)
//! u_valve      := comp(u_limited)                 (u_limited when comp is off)
//! r_f_next     := r_f + g·(r − r_f)              (with a prefilter, then
//! r_f          := r if r_f_next = r_f, else r_f_next)
//! ```
//!
//! The prefilter (\[`super::prefilter`\]) starts at r (r_f := r) on the
//! first call after power-up, a disable or an initialize (no update
//! pending), on a reset and while disabled; its gain g is stored rounded
//! like every other coefficient.
//!
//! With a dead-band compensation (\[`super::PlantInterface`\]) the input
//! u_sat is the valve command, and every use of u_sat above reads
//! u_sat_lin := comp⁻¹(u_sat), computed first; comp and comp⁻¹ are the
//! branch statements of [`CompensationConstants`] with their seven
//! constants stored rounded like every other coefficient. With a nonzero
//! operating point u_sat_lin := comp⁻¹(u_sat) − u₀ and
//! u_valve := comp(u_limited + u₀), u₀ stored rounded (y₀ cancels in
//! e = r − y and is not stored).
//!
//! The temporary `x_next` is what avoids the aliasing error of updating `x`
//! in place (row i would read the new x\[j\] of the rows before it). For a
//! dense A, cols(i) = 1..n; for a block-diagonal (real modal) A, cols(i) is
//! the block of row i, so the structural zeros are never multiplied. The
//! states of a modal controller are permuted so that the 1×1 blocks (real
//! modes) come first and the 2×2 blocks (complex pairs) after them; a
//! permutation similarity P A Pᵀ, P B, C Pᵀ only renames the states and
//! does no arithmetic, so the controller is exactly the same.
//!
//! Bumpless reset: v := u_sat − D·e, x\[i\] := C⁺\[i\]·v with C⁺ = Cᵀ/(C Cᵀ),
//! the minimum-norm solution of C x = u_sat − D e (\[GVL13\] §5.5.1, a
//! one-row system), computed in f64 from the controller's C and stored
//! rounded like every other coefficient.
//!
//! # References
//! - \[IEC13\] IEC 61131-3:2013, §7.3.2 evaluation of expressions.
//! - \[GVL13\] G. H. Golub, C. F. Van Loan, Matrix Computations, 4th ed., 2013,
//!   §5.5.1 (minimum-norm least-squares solutions).

use nalgebra::DMatrix;
use serde::Serialize;

use super::literals::round_to_element;
use super::options::{CodegenOptions, ElementType, ResetMode};
use super::plant_interface::PlantInterface;
use super::prefilter::DiscretePrefilter;
use super::{CodegenError, CostPerCall};
use crate::actuator::{CompensationConstants, DeadbandCompensation};
use crate::antiwindup::{DiscreteController, StateStructure};

/// A stored coefficient, indexed in the code's state order (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Coefficient {
    A {
        row: usize,
        col: usize,
    },
    BError(usize),
    BSaturated(usize),
    C(usize),
    D,
    /// The bumpless-reset gain C⁺\[i\].
    CPinv(usize),
}

/// A signal multiplied by a coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Operand {
    /// x\[i\], the state before this call's update is written back.
    State(usize),
    /// e_prev = e[k−1].
    ErrorPrevious,
    /// e = e\[k\] = r − y of this call.
    Error,
    /// The input u_sat = u_sat[k−1].
    USat,
}

/// One product c·v.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Product {
    pub coefficient: Coefficient,
    pub operand: Operand,
}

/// A non-empty sum of products, accumulated left to right.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Sum {
    pub terms: Vec<Product>,
}

/// How the states are laid out, which decides the loop form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StateLayout {
    /// One dense n×n block.
    Dense,
    /// `real_modes` 1×1 blocks (states 0..real_modes) followed by `pairs`
    /// 2×2 blocks.
    Modal { real_modes: usize, pairs: usize },
}

/// The reference prefilter as the code stores it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StoredPrefilter {
    /// The f64 design: τ, Ts, the pole a and the gain g = 1 − a.
    pub design: DiscretePrefilter,
    /// g rounded to the element type (the constant `PF_GAIN`).
    pub gain: f64,
}

/// The controller code as data (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerIr {
    pub element_type: ElementType,
    pub reset: ResetMode,
    /// Sample time in seconds.
    pub ts: f64,
    pub layout: StateLayout,
    /// `permutation[i]` is the controller state (0-based) that code state
    /// i holds.
    pub permutation: Vec<usize>,
    /// Row i computes x_next\[i\].
    pub state_update: Vec<Sum>,
    /// Computes u.
    pub output: Sum,
    /// Stored values: every entry already rounded to the element type.
    a: DMatrix<f64>,
    b_error: Vec<f64>,
    b_saturated: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    c_pinv: Vec<f64>,
    u_min: f64,
    u_max: f64,
    /// The compensation as configured (f64), identity when off.
    plant: PlantInterface,
    /// Its constants rounded to the element type; `None` when it is off.
    compensation: Option<CompensationConstants<f64>>,
    /// u₀ rounded to the element type; `None` without an operating point.
    u_offset: Option<f64>,
    /// The reference prefilter; `None` when it is off.
    prefilter: Option<StoredPrefilter>,
}

impl ControllerIr {
    /// Builds the IR of `controller` for the options (which are validated).
    pub fn build(
        controller: &DiscreteController,
        plant: &PlantInterface,
        options: &CodegenOptions,
    ) -> Result<Self, CodegenError> {
        controller.validate()?;
        options.validate()?;
        plant.validate()?;
        let n = controller.order();
        if n == 0 {
            return Err(CodegenError::EmptyController);
        }
        let ty = options.element_type;
        let (layout, permutation) = layout_and_permutation(&controller.structure, n);
        // Values in code order, rounded to the element type; an error names
        // the entry in the controller's own (1-based) indices.
        let round = |what: String, value: f64| {
            round_to_element(value, ty)
                .map_err(|error| CodegenError::Coefficient { name: what, error })
        };
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                let (pi, pj) = (permutation[i], permutation[j]);
                a[(i, j)] = round(format!("A[{}, {}]", pi + 1, pj + 1), controller.a[(pi, pj)])?;
            }
        }
        let vector = |name: &str, values: &[f64]| -> Result<Vec<f64>, CodegenError> {
            permutation
                .iter()
                .map(|&p| round(format!("{name}[{}]", p + 1), values[p]))
                .collect()
        };
        let b_error = vector("B_e", controller.b_error.as_slice())?;
        let b_saturated = vector("B_s", controller.b_saturated.as_slice())?;
        let c = vector("C", controller.c.as_slice())?;
        let d = round("D".to_string(), controller.d)?;
        let u_min = round("u_min".to_string(), controller.u_min)?;
        let u_max = round("u_max".to_string(), controller.u_max)?;
        let c_pinv = match options.reset {
            ResetMode::Zero => Vec::new(),
            ResetMode::Bumpless => {
                let c_norm_squared: f64 = controller.c.iter().map(|c| c * c).sum();
                if !(c_norm_squared > 0.0 && c_norm_squared.is_finite()) {
                    return Err(CodegenError::BumplessWithoutOutput { c_norm_squared });
                }
                let pinv: Vec<f64> = controller.c.iter().map(|c| c / c_norm_squared).collect();
                vector("C_pinv", &pinv)?
            }
        };

        let compensation = match plant.active_compensation() {
            None => None,
            Some(map) => Some(compensation_constants(&map, &round)?),
        };
        let u_offset = if plant.has_operating_point() {
            Some(round("u0".to_string(), plant.operating_point.u)?)
        } else {
            None
        };

        let prefilter = match options.prefilter.discretize(controller.ts)? {
            Some(design) => Some(StoredPrefilter {
                design,
                gain: round("prefilter gain".to_string(), design.gain)?,
            }),
            None => None,
        };

        let columns = |row: usize| -> std::ops::Range<usize> {
            match layout {
                StateLayout::Dense => 0..n,
                StateLayout::Modal { real_modes, .. } if row < real_modes => row..row + 1,
                StateLayout::Modal { real_modes, .. } => {
                    let start = real_modes + 2 * ((row - real_modes) / 2);
                    start..start + 2
                }
            }
        };
        let state_update = (0..n)
            .map(|i| {
                let mut terms: Vec<Product> = columns(i)
                    .map(|j| Product {
                        coefficient: Coefficient::A { row: i, col: j },
                        operand: Operand::State(j),
                    })
                    .collect();
                terms.push(Product {
                    coefficient: Coefficient::BError(i),
                    operand: Operand::ErrorPrevious,
                });
                terms.push(Product {
                    coefficient: Coefficient::BSaturated(i),
                    operand: Operand::USat,
                });
                Sum { terms }
            })
            .collect();
        let mut output_terms: Vec<Product> = (0..n)
            .map(|j| Product {
                coefficient: Coefficient::C(j),
                operand: Operand::State(j),
            })
            .collect();
        output_terms.push(Product {
            coefficient: Coefficient::D,
            operand: Operand::Error,
        });

        Ok(ControllerIr {
            element_type: ty,
            reset: options.reset,
            ts: controller.ts,
            layout,
            permutation,
            state_update,
            output: Sum {
                terms: output_terms,
            },
            a,
            b_error,
            b_saturated,
            c,
            d,
            c_pinv,
            u_min,
            u_max,
            plant: *plant,
            compensation,
            u_offset,
            prefilter,
        })
    }

    /// Order n.
    pub fn order(&self) -> usize {
        self.state_update.len()
    }

    /// The stored value of a coefficient (exactly representable in the
    /// element type). Indices out of range give NaN, which no generated
    /// coefficient is.
    pub fn value(&self, coefficient: Coefficient) -> f64 {
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        match coefficient {
            Coefficient::A { row, col } => self.a.get((row, col)).copied().unwrap_or(f64::NAN),
            Coefficient::BError(i) => at(&self.b_error, i),
            Coefficient::BSaturated(i) => at(&self.b_saturated, i),
            Coefficient::C(i) => at(&self.c, i),
            Coefficient::D => self.d,
            Coefficient::CPinv(i) => at(&self.c_pinv, i),
        }
    }

    /// Stored lower control limit.
    pub fn u_min(&self) -> f64 {
        self.u_min
    }

    /// Stored upper control limit.
    pub fn u_max(&self) -> f64 {
        self.u_max
    }

    /// The plant interface the code was built for (f64 values as
    /// configured).
    pub fn plant_interface(&self) -> &PlantInterface {
        &self.plant
    }

    /// The stored constants of the dead-band compensation (values of the
    /// element type), `None` when it is off.
    pub fn compensation(&self) -> Option<&CompensationConstants<f64>> {
        self.compensation.as_ref()
    }

    /// The stored u₀ (a value of the element type), `None` without an
    /// operating point.
    pub fn u_offset(&self) -> Option<f64> {
        self.u_offset
    }

    /// The reference prefilter, `None` when it is off.
    pub fn prefilter(&self) -> Option<&StoredPrefilter> {
        self.prefilter.as_ref()
    }

    /// The bumpless-reset gains C⁺ (code order); empty for a zero reset.
    pub fn bumpless_gains(&self) -> &[f64] {
        &self.c_pinv
    }

    /// The A entries that the state update multiplies, row by row.
    pub fn used_a_entries(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.state_update.iter().flat_map(|row| {
            row.terms.iter().filter_map(|t| match t.coefficient {
                Coefficient::A { row, col } => Some((row, col)),
                _ => None,
            })
        })
    }

    /// Arithmetic of one step call with a pending update (the steady-state
    /// call): counted from the statement list.
    pub fn cost(&self) -> CostPerCall {
        let sums = self
            .state_update
            .iter()
            .chain(std::iter::once(&self.output));
        let (multiplies, adds) = sums.fold((0, 0), |(m, a), sum| {
            (m + sum.terms.len(), a + sum.terms.len().saturating_sub(1))
        });
        let n = self.order();
        // comp and comp⁻¹ outside their ramps (the costlier branch): one
        // product, one sum and two comparisons each; seven constants.
        let (comp_ops, comp_comparisons, comp_constants) = match self.compensation {
            Some(_) => (2, 4, 7),
            None => (0, 0, 0),
        };
        // u_sat − u₀ and u_limited + u₀.
        let (offset_adds, offset_constants) = match self.u_offset {
            Some(_) => (2, 1),
            None => (0, 0),
        };
        // r − r_f, g·(…), r_f + …, the settle test; the gain.
        let (filter_multiplies, filter_adds, filter_comparisons, filter_constants) =
            match self.prefilter {
                Some(_) => (1, 2, 1, 1),
                None => (0, 0, 0, 0),
            };
        CostPerCall {
            multiplies: multiplies + comp_ops + filter_multiplies,
            // + 1 for e := r − y.
            adds: adds + 1 + comp_ops + offset_adds + filter_adds,
            state_copies: n,
            comparisons: 2 + comp_comparisons + filter_comparisons,
            // A entries, B_e, B_s, C, D, u_min, u_max, C⁺.
            coefficients: self.used_a_entries().count()
                + 3 * n
                + 3
                + self.c_pinv.len()
                + comp_constants
                + offset_constants
                + filter_constants,
        }
    }
}

/// The constants of `map` as the code stores them: each f64 constant of
/// [`DeadbandCompensation::constants_f64`] rounded once to the element type
/// (for REAL exactly [`DeadbandCompensation::constants_f32`]).
fn compensation_constants(
    map: &DeadbandCompensation,
    round: &dyn Fn(String, f64) -> Result<f64, CodegenError>,
) -> Result<CompensationConstants<f64>, CodegenError> {
    let c = map.constants_f64();
    let r = |name: &str, value: f64| round(format!("compensation {name}"), value);
    Ok(CompensationConstants {
        deadband: r("d", c.deadband)?,
        gain: r("1 - d", c.gain)?,
        ramp: r("w", c.ramp)?,
        ramp_slope: r("ramp slope", c.ramp_slope)?,
        inverse_gain: r("1/(1 - d)", c.inverse_gain)?,
        inverse_ramp_slope: r("1/ramp slope", c.inverse_ramp_slope)?,
        ramp_end_command: r("ramp end", c.ramp_end_command)?,
    })
}

/// The layout of the code's states and the permutation that puts the real
/// modes of a modal controller first.
fn layout_and_permutation(structure: &StateStructure, n: usize) -> (StateLayout, Vec<usize>) {
    match structure {
        StateStructure::Dense => (StateLayout::Dense, (0..n).collect()),
        StateStructure::BlockDiagonal { block_sizes } => {
            let mut reals = Vec::new();
            let mut pairs = Vec::new();
            let mut start = 0;
            for &size in block_sizes {
                if size == 1 {
                    reals.push(start);
                } else {
                    pairs.extend([start, start + 1]);
                }
                start += size;
            }
            let layout = StateLayout::Modal {
                real_modes: reals.len(),
                pairs: pairs.len() / 2,
            };
            reals.extend(pairs);
            (layout, reals)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::fixtures;

    #[test]
    fn dense_cost_matches_the_closed_form() {
        for n in [1, 8, 28] {
            let k = fixtures::dense_stable(n, 7);
            let ir =
                ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
                    .expect("valid");
            let cost = ir.cost();
            // n rows of n + 2 products, the output n + 1.
            assert_eq!(cost.multiplies, n * (n + 2) + n + 1);
            assert_eq!(cost.adds, n * (n + 1) + n + 1);
            assert_eq!(cost.coefficients, n * n + 3 * n + 3);
        }
    }

    #[test]
    fn modal_cost_skips_the_structural_zeros() {
        let k = fixtures::modal(&[1, 2, 2, 1, 2], 3);
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
            .expect("valid");
        // Two 1×1 blocks (3 products per row), six rows in 2×2 blocks
        // (4 products per row), the output n + 1 = 9.
        assert_eq!(ir.cost().multiplies, 2 * 3 + 6 * 4 + 9);
        assert_eq!(
            ir.layout,
            StateLayout::Modal {
                real_modes: 2,
                pairs: 3
            }
        );
        assert_eq!(ir.permutation, vec![0, 5, 1, 2, 3, 4, 6, 7]);
    }

    #[test]
    fn permutation_preserves_the_controller() {
        // Rebuild A, B, C in the controller's order from the IR's code order.
        let k = fixtures::modal(&[2, 1, 2, 1], 11);
        let options = CodegenOptions {
            element_type: ElementType::Lreal,
            ..CodegenOptions::default()
        };
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &options).expect("valid");
        let p = &ir.permutation;
        for i in 0..k.order() {
            for j in 0..k.order() {
                let v = ir.value(Coefficient::A { row: i, col: j });
                assert_eq!(v, k.a[(p[i], p[j])]);
            }
            assert_eq!(ir.value(Coefficient::BError(i)), k.b_error[p[i]]);
            assert_eq!(ir.value(Coefficient::BSaturated(i)), k.b_saturated[p[i]]);
            assert_eq!(ir.value(Coefficient::C(i)), k.c[p[i]]);
        }
        // Every nonzero entry of A is used; every used entry lies in a block.
        let used: Vec<(usize, usize)> = ir.used_a_entries().collect();
        for i in 0..k.order() {
            for j in 0..k.order() {
                if ir.value(Coefficient::A { row: i, col: j }) != 0.0 {
                    assert!(used.contains(&(i, j)), "({i}, {j}) nonzero but unused");
                }
            }
        }
    }

    #[test]
    fn real_coefficients_are_stored_as_binary32() {
        let k = fixtures::dense_stable(4, 1);
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
            .expect("valid");
        for (i, j) in ir.used_a_entries() {
            let v = ir.value(Coefficient::A { row: i, col: j });
            assert_eq!(v, f64::from(k.a[(i, j)] as f32));
        }
    }

    #[test]
    fn bumpless_gains_solve_the_output_equation() {
        let k = fixtures::dense_stable(8, 2);
        let options = CodegenOptions {
            element_type: ElementType::Lreal,
            reset: ResetMode::Bumpless,
            ..CodegenOptions::default()
        };
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &options).expect("valid");
        // C C⁺ = 1 (the one-row system is solved), and C⁺ ∥ Cᵀ (minimum norm).
        let c_cplus: f64 = (0..8).map(|i| k.c[i] * ir.bumpless_gains()[i]).sum();
        assert!((c_cplus - 1.0).abs() < 8.0 * f64::EPSILON, "{c_cplus}");
        let ratio = ir.bumpless_gains()[0] / k.c[0];
        for i in 0..8 {
            let expected = ratio * k.c[i];
            assert!(
                (ir.bumpless_gains()[i] - expected).abs() <= 4.0 * f64::EPSILON * expected.abs()
            );
        }
    }

    #[test]
    fn bad_inputs_give_typed_errors() {
        let mut k = fixtures::dense_stable(3, 1);
        k.c.fill(0.0);
        let options = CodegenOptions {
            reset: ResetMode::Bumpless,
            ..CodegenOptions::default()
        };
        assert!(matches!(
            ControllerIr::build(&k, &PlantInterface::default(), &options),
            Err(CodegenError::BumplessWithoutOutput { .. })
        ));
        let mut k = fixtures::dense_stable(3, 1);
        k.a[(1, 2)] = 1e39;
        let err = ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default())
            .expect_err("range");
        assert!(err.to_string().contains("A[2, 3]"), "{err}");
        let mut k = fixtures::dense_stable(3, 1);
        k.d = f64::NAN;
        assert!(matches!(
            ControllerIr::build(&k, &PlantInterface::default(), &CodegenOptions::default()),
            Err(CodegenError::Controller(_))
        ));
    }
}
