//! The discrete controller that the PLC runs: the last numerical artifact
//! before code generation.
//!
//! # Equations and calling convention
//!
//! With e = r − y the control error and u_sat the control actually applied,
//!
//! ```text
//! x[k+1] = A x[k] + B_e e[k] + B_s u_sat[k]
//! u[k]   = C x[k] + D e[k]
//! ```
//!
//! There is no feedthrough from u_sat to u, so the block has no algebraic
//! loop. `u_sat[k]` is the control applied over the sample period that starts
//! at sample k; it is known only after the block has produced `u[k]` and the
//! caller (or the actuator driver) has limited it. Hence the **calling
//! convention** used everywhere in muplc (Rust reference, generated ST,
//! closed-loop runner):
//!
//! > At call k the input `u_sat` carries `u_sat[k−1]`, the control that was
//! > applied since the previous call. The block first completes the pending
//! > state update `x[k] = A x[k−1] + B_e e[k−1] + B_s u_sat[k−1]` (skipped
//! > on the first call after a reset), then computes `e[k]` and `u[k]` from
//! > `x[k]`.
//!
//! The block is called exactly once per sample time `ts`.
//!
//! [`ControllerRunner`] steps a controller with this convention in f64 or
//! f32 (every product and partial sum rounded to the type, summed left to
//! right over the structural columns of each row, then B_e, then B_s: the
//! order of the generated code), and implements [`crate::plant::Controller`]
//! so that `plant::run_closed_loop` can drive it.

use std::ops::{Add, Mul, Sub};

use nalgebra::{DMatrix, DVector, RowDVector};
use serde::{Deserialize, Serialize};

use crate::plant::Controller;

/// How the state matrix is structured, so that code generation can skip the
/// structural zeros.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum StateStructure {
    /// A is a dense matrix (e.g. a balanced realization).
    Dense,
    /// A is block diagonal with the given block sizes (each 1 or 2, a real
    /// modal form); the sizes add up to the order.
    BlockDiagonal { block_sizes: Vec<usize> },
}

/// A discrete-time SISO controller with the anti-windup input u_sat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscreteController {
    /// Sample time in seconds.
    pub ts: f64,
    /// State matrix A (n×n).
    pub a: DMatrix<f64>,
    /// Input vector B_e for the control error e = r − y (n).
    pub b_error: DVector<f64>,
    /// Input vector B_s for the applied control u_sat (n).
    pub b_saturated: DVector<f64>,
    /// Output row C (1×n).
    pub c: RowDVector<f64>,
    /// Feedthrough D from e to u.
    pub d: f64,
    /// Lower limit of the control (the spool valve's duty: −1).
    pub u_min: f64,
    /// Upper limit of the control (the spool valve's duty: +1).
    pub u_max: f64,
    /// Structure of A.
    pub structure: StateStructure,
}

/// What is wrong with a discrete controller's data.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DiscreteControllerError {
    #[error("discrete controller: {what} has {got} entries, expected {expected} (the order)")]
    Dimension {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error(
        "discrete controller: {what} claims {rows} × {cols} entries but holds {stored} (a corrupt file)"
    )]
    Storage {
        what: &'static str,
        rows: usize,
        cols: usize,
        stored: usize,
    },
    #[error("discrete controller: {what} is not finite")]
    NotFinite { what: &'static str },
    #[error("discrete controller: sample time must be positive and finite, got {ts}")]
    BadSampleTime { ts: f64 },
    #[error("discrete controller: limits must satisfy u_min < u_max, got [{u_min}, {u_max}]")]
    BadLimits { u_min: f64, u_max: f64 },
    #[error(
        "discrete controller: block structure {block_sizes:?} does not describe A (order {order}): {reason}"
    )]
    BadStructure {
        block_sizes: Vec<usize>,
        order: usize,
        reason: &'static str,
    },
}

impl DiscreteController {
    /// Order n of the controller.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Checks dimensions, finiteness, limits and the declared structure.
    pub fn validate(&self) -> Result<(), DiscreteControllerError> {
        use DiscreteControllerError as E;
        // A deserialized matrix whose row and column counts multiply past
        // usize (wrapping to its data length) claims entries it does not
        // hold: its stored entries are what counts.
        for (what, rows, cols, stored) in [
            ("A", self.a.nrows(), self.a.ncols(), self.a.as_slice().len()),
            (
                "B_e",
                self.b_error.nrows(),
                1,
                self.b_error.as_slice().len(),
            ),
            (
                "B_s",
                self.b_saturated.nrows(),
                1,
                self.b_saturated.as_slice().len(),
            ),
            ("C", 1, self.c.ncols(), self.c.as_slice().len()),
        ] {
            if rows.checked_mul(cols) != Some(stored) {
                return Err(E::Storage {
                    what,
                    rows,
                    cols,
                    stored,
                });
            }
        }
        let n = self.a.nrows();
        if self.a.ncols() != n {
            return Err(E::Dimension {
                what: "A (columns)",
                got: self.a.ncols(),
                expected: n,
            });
        }
        for (what, got) in [
            ("B_e", self.b_error.len()),
            ("B_s", self.b_saturated.len()),
            ("C", self.c.len()),
        ] {
            if got != n {
                return Err(E::Dimension {
                    what,
                    got,
                    expected: n,
                });
            }
        }
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        for (what, ok) in [
            ("A", finite(self.a.as_slice())),
            ("B_e", finite(self.b_error.as_slice())),
            ("B_s", finite(self.b_saturated.as_slice())),
            ("C", finite(self.c.as_slice())),
            ("D", self.d.is_finite()),
        ] {
            if !ok {
                return Err(E::NotFinite { what });
            }
        }
        if !(self.ts.is_finite() && self.ts > 0.0) {
            return Err(E::BadSampleTime { ts: self.ts });
        }
        // Written so that NaN limits fail too.
        if self.u_min.partial_cmp(&self.u_max) != Some(std::cmp::Ordering::Less) {
            return Err(E::BadLimits {
                u_min: self.u_min,
                u_max: self.u_max,
            });
        }
        if let StateStructure::BlockDiagonal { block_sizes } = &self.structure {
            let bad = |reason| E::BadStructure {
                block_sizes: block_sizes.clone(),
                order: n,
                reason,
            };
            if block_sizes.iter().any(|&s| s != 1 && s != 2) {
                return Err(bad("block sizes must be 1 or 2"));
            }
            if block_sizes.iter().sum::<usize>() != n {
                return Err(bad("block sizes do not add up to the order"));
            }
            let mut start = 0;
            for &size in block_sizes {
                for i in start..start + size {
                    for j in 0..n {
                        if (j < start || j >= start + size) && self.a[(i, j)] != 0.0 {
                            return Err(bad("A has a nonzero entry outside the blocks"));
                        }
                    }
                }
                start += size;
            }
        }
        Ok(())
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// The arithmetic a [`ControllerRunner`] computes in: f64, or f32 (the
/// PLC's REAL).
pub trait RunnerArithmetic:
    sealed::Sealed
    + Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + 'static
{
    const ZERO: Self;
    /// Rounds to the type (exact for f64).
    fn from_f64(value: f64) -> Self;
    /// Exact widening.
    fn to_f64(self) -> f64;
}

impl RunnerArithmetic for f64 {
    const ZERO: Self = 0.0;
    fn from_f64(value: f64) -> Self {
        value
    }
    fn to_f64(self) -> f64 {
        self
    }
}

impl RunnerArithmetic for f32 {
    const ZERO: Self = 0.0;
    fn from_f64(value: f64) -> Self {
        value as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

/// One row of the state update: the first structural column and the
/// coefficients of the row's structural columns.
#[derive(Debug, Clone)]
struct Row<T> {
    first: usize,
    coefficients: Vec<T>,
}

/// A [`DiscreteController`] stepped with the calling convention of the
/// module docs, in the arithmetic T.
#[derive(Debug, Clone)]
pub struct ControllerRunner<T: RunnerArithmetic> {
    rows: Vec<Row<T>>,
    b_error: Vec<T>,
    b_saturated: Vec<T>,
    c: Vec<T>,
    d: T,
    x: Vec<T>,
    x_next: Vec<T>,
    e_previous: T,
    pending: bool,
}

impl<T: RunnerArithmetic> ControllerRunner<T> {
    /// The runner of a validated controller, at rest (x = 0, no update
    /// pending), its coefficients rounded to T.
    pub fn new(controller: &DiscreteController) -> Result<Self, DiscreteControllerError> {
        controller.validate()?;
        let n = controller.order();
        let columns: Vec<(usize, usize)> = match &controller.structure {
            StateStructure::Dense => vec![(0, n); n],
            StateStructure::BlockDiagonal { block_sizes } => block_sizes
                .iter()
                .scan(0, |start, &size| {
                    let block = (*start, size);
                    *start += size;
                    Some(vec![block; size])
                })
                .flatten()
                .collect(),
        };
        let convert = |values: &[f64]| values.iter().map(|&v| T::from_f64(v)).collect();
        let rows = columns
            .iter()
            .enumerate()
            .map(|(i, &(first, count))| Row {
                first,
                coefficients: (first..first + count)
                    .map(|j| T::from_f64(controller.a[(i, j)]))
                    .collect(),
            })
            .collect();
        Ok(ControllerRunner {
            rows,
            b_error: convert(controller.b_error.as_slice()),
            b_saturated: convert(controller.b_saturated.as_slice()),
            c: convert(controller.c.as_slice()),
            d: T::from_f64(controller.d),
            x: vec![T::ZERO; n],
            x_next: vec![T::ZERO; n],
            e_previous: T::ZERO,
            pending: false,
        })
    }

    /// Back to rest: the next call is the first.
    pub fn reset_state(&mut self) {
        self.x.fill(T::ZERO);
        self.e_previous = T::ZERO;
        self.pending = false;
    }

    /// Sets the state to `x` (in the controller's order, as long as the
    /// order) with no update pending: the next call outputs C·x + D·e and
    /// updates from there on, as after a reset to `x`.
    pub fn restart_from(&mut self, x: &[T]) {
        for (state, &value) in self.x.iter_mut().zip(x) {
            *state = value;
        }
        self.e_previous = T::ZERO;
        self.pending = false;
    }

    /// One call with the error `e[k]` and `u_sat[k−1]`; returns `u[k]`.
    pub fn step_error(&mut self, e: T, u_sat_previous: T) -> T {
        if self.pending {
            for (i, row) in self.rows.iter().enumerate() {
                let mut acc = T::ZERO;
                for (k, &a) in row.coefficients.iter().enumerate() {
                    let product = a * self.x[row.first + k];
                    acc = if k == 0 { product } else { acc + product };
                }
                acc = acc + self.b_error[i] * self.e_previous;
                self.x_next[i] = acc + self.b_saturated[i] * u_sat_previous;
            }
            std::mem::swap(&mut self.x, &mut self.x_next);
        }
        self.e_previous = e;
        self.pending = true;
        let mut u = T::ZERO;
        for (j, (&c, &x)) in self.c.iter().zip(&self.x).enumerate() {
            u = if j == 0 { c * x } else { u + c * x };
        }
        u + self.d * e
    }

    /// One call with `r[k]`, `y[k]` (e = r − y in T) and `u_sat[k−1]`.
    pub fn step_signals(&mut self, r: T, y: T, u_sat_previous: T) -> T {
        self.step_error(r - y, u_sat_previous)
    }

    /// The state `x[k]` after the last call.
    pub fn states(&self) -> &[T] {
        &self.x
    }

    /// An update is pending: the last call was not a restart (the next
    /// call updates the state before its output).
    pub fn pending(&self) -> bool {
        self.pending
    }
}

impl<T: RunnerArithmetic> Controller for ControllerRunner<T> {
    fn reset(&mut self) {
        self.reset_state();
    }

    fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64 {
        self.step_signals(
            T::from_f64(r),
            T::from_f64(y),
            T::from_f64(u_applied_previous),
        )
        .to_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> DiscreteController {
        DiscreteController {
            ts: 0.01,
            a: DMatrix::from_row_slice(3, 3, &[0.9, 0.0, 0.0, 0.0, 0.5, 0.2, 0.0, -0.2, 0.5]),
            b_error: DVector::from_vec(vec![1.0, 0.0, 1.0]),
            b_saturated: DVector::from_vec(vec![0.1, 0.2, 0.3]),
            c: RowDVector::from_vec(vec![1.0, 2.0, 3.0]),
            d: 0.5,
            u_min: -1.0,
            u_max: 1.0,
            structure: StateStructure::BlockDiagonal {
                block_sizes: vec![1, 2],
            },
        }
    }

    #[test]
    fn a_consistent_controller_validates() {
        assert_eq!(example().validate(), Ok(()));
    }

    #[test]
    fn an_entry_outside_the_blocks_is_rejected() {
        let mut k = example();
        k.a[(0, 2)] = 1e-3;
        assert!(matches!(
            k.validate(),
            Err(DiscreteControllerError::BadStructure { .. })
        ));
    }

    #[test]
    fn wrong_lengths_and_limits_are_rejected() {
        let mut k = example();
        k.c = RowDVector::from_vec(vec![1.0]);
        assert!(matches!(
            k.validate(),
            Err(DiscreteControllerError::Dimension { what: "C", .. })
        ));
        let mut k = example();
        k.u_min = 1.0;
        assert!(matches!(
            k.validate(),
            Err(DiscreteControllerError::BadLimits { .. })
        ));
    }

    /// A file whose dimensions multiply past usize to its data length (0)
    /// deserializes; validation refuses it before anything indexes it.
    #[test]
    fn dimensions_that_wrap_around_are_rejected() {
        let mut json = serde_json::to_value(example()).unwrap();
        let huge = 1u64 << 32;
        json["a"] = serde_json::json!([[], huge, huge]);
        let k: DiscreteController = serde_json::from_value(json).expect("nalgebra accepts it");
        assert!(matches!(
            k.validate(),
            Err(DiscreteControllerError::Storage {
                what: "A",
                stored: 0,
                ..
            })
        ));
    }

    /// The convention by hand on the block-diagonal example: the first call
    /// only outputs D e; the second updates with `e[0]` and `u_sat[0]`.
    #[test]
    fn the_runner_follows_the_calling_convention() {
        let k = example();
        let mut runner = ControllerRunner::<f64>::new(&k).expect("valid");
        let u0 = runner.step_signals(1.0, 0.25, 0.7);
        assert_eq!(u0, 0.5 * 0.75);
        assert!(runner.states().iter().all(|&x| x == 0.0));
        // x[1] = B_e e[0] + B_s u_sat[0] with u_sat[0] = 0.3.
        let u1 = runner.step_signals(0.0, 0.5, 0.3);
        let x1 = [0.75 + 0.03, 0.06, 0.75 + 0.09];
        for (x, want) in runner.states().iter().zip(x1) {
            assert!((x - want).abs() < 1e-15);
        }
        let want = x1[0] + 2.0 * x1[1] + 3.0 * x1[2] + 0.5 * -0.5;
        assert!((u1 - want).abs() < 1e-15);
        // x[2] = A x[1] + B_e e[1] + B_s u_sat[1]: the blocks by hand.
        runner.step_signals(0.0, 0.0, -1.0);
        let x2 = [
            0.9 * x1[0] - 0.5 - 0.1,
            0.5 * x1[1] + 0.2 * x1[2] - 0.2,
            -0.2 * x1[1] + 0.5 * x1[2] - 0.5 - 0.3,
        ];
        for (x, want) in runner.states().iter().zip(x2) {
            assert!((x - want).abs() < 1e-15);
        }
        Controller::reset(&mut runner);
        assert_eq!(runner.step_signals(1.0, 0.25, 0.7), u0);
    }

    /// The f32 runner stays within the f32 rounding of the f64 one over a
    /// stable recursion (bound: a few ε_f32 per step times the gain of the
    /// recursion and the size of the terms).
    #[test]
    fn the_f32_runner_tracks_the_f64_one() {
        let k = example();
        let mut wide = ControllerRunner::<f64>::new(&k).expect("valid");
        let mut narrow = ControllerRunner::<f32>::new(&k).expect("valid");
        let mut worst: f64 = 0.0;
        for i in 0..500 {
            let t = i as f64 * 0.01;
            let (r, y, u) = ((3.0 * t).sin(), 0.2 * (7.0 * t).cos(), (5.0 * t).sin());
            let a = Controller::step(&mut wide, r, y, u);
            let b = Controller::step(&mut narrow, r, y, u);
            worst = worst.max((a - b).abs());
        }
        // ‖u‖ ≤ ~20 here; Σ‖Aᵏ‖ ≤ 10 for spectral radius 0.9; 8 terms.
        assert!(worst > 0.0 && worst < 20.0 * 10.0 * 8.0 * f64::from(f32::EPSILON));
    }
}
