//! Two blocks for the verification's comparison
//! (`muplc::verify::run_calls_against_reference`): one that records
//! the inputs the scenario feeds a block, and one that replays what a
//! compiled program printed for them.
//!
//! The comparison closes its feedback (u_sat, y) around its own Rust
//! reference, never around the block under test, so the inputs of call k
//! are the same in every run over the same calls: a first run records them
//! for the C harness, a second run compares the harness's outputs with the
//! reference call by call.

use muplc::codegen::reference::{BlockInputs, Element, ReferenceController};
use muplc::verify::{BlockUnderTest, Observed, VerifyError};

use crate::harness::Call;

/// The index of an observed value in a line of the harness (and in
/// [`Recorder::values`]) of a block of order `order`: u, u_limited,
/// u_valve, x[1..n], then r_f with a prefilter.
pub fn column(what: Observed, order: usize) -> usize {
    match what {
        Observed::U => 0,
        Observed::ULimited => 1,
        Observed::UValve => 2,
        Observed::State(i) => 3 + i,
        Observed::FilteredReference => 3 + order,
    }
}

/// The reference itself as the block under test, recording every call's
/// inputs and the values after it.
pub struct Recorder<T: Element> {
    block: ReferenceController<T>,
    pub calls: Vec<Call>,
    /// Per call: u, u_limited, u_valve, x[1..n], widened to f64.
    pub values: Vec<Vec<f64>>,
}

impl<T: Element> Recorder<T> {
    pub fn new(block: ReferenceController<T>) -> Self {
        Recorder {
            block,
            calls: Vec::new(),
            values: Vec::new(),
        }
    }
}

impl<T: Element> BlockUnderTest for Recorder<T> {
    fn call(&mut self, method: Option<i8>, inputs: &BlockInputs<f64>) -> Result<(), VerifyError> {
        let typed = inputs.to_element::<T>();
        match method {
            Some(m) => {
                self.block.call_plc_coder(m, &typed);
            }
            None => {
                self.block.step(&typed);
            }
        }
        let out = self.block.outputs();
        let mut values = vec![out.u.to_f64(), out.u_limited.to_f64(), out.u_valve.to_f64()];
        values.extend(self.block.states().iter().map(|x| x.to_f64()));
        values.extend(self.block.filtered_reference().map(|r| r.to_f64()));
        self.calls.push((method, *inputs));
        self.values.push(values);
        Ok(())
    }

    fn read(&self, what: Observed) -> Result<f64, VerifyError> {
        let last = self.values.last().map(Vec::as_slice).unwrap_or(&[]);
        let order = self.block.states().len();
        Ok(last.get(column(what, order)).copied().unwrap_or(f64::NAN))
    }
}

/// A compiled program's outputs, played back call by call. It also checks
/// that the comparison feeds it the inputs the program was given.
pub struct Replay<'a> {
    calls: &'a [Call],
    values: &'a [Vec<f64>],
    order: usize,
    next: usize,
    /// The first call whose inputs differ from the recorded ones.
    pub input_mismatch: Option<usize>,
}

impl<'a> Replay<'a> {
    /// The program's values for a block of order `order`.
    pub fn new(calls: &'a [Call], values: &'a [Vec<f64>], order: usize) -> Self {
        Replay {
            calls,
            values,
            order,
            next: 0,
            input_mismatch: None,
        }
    }
}

fn same_inputs(a: &Call, b: &Call) -> bool {
    let bits = |i: &BlockInputs<f64>| {
        (
            i.r.to_bits(),
            i.y.to_bits(),
            i.u_sat.to_bits(),
            i.reset,
            i.enable,
        )
    };
    a.0 == b.0 && bits(&a.1) == bits(&b.1)
}

impl BlockUnderTest for Replay<'_> {
    fn call(&mut self, method: Option<i8>, inputs: &BlockInputs<f64>) -> Result<(), VerifyError> {
        let k = self.next;
        let recorded = self.calls.get(k);
        if recorded.is_none_or(|r| !same_inputs(r, &(method, *inputs))) {
            self.input_mismatch.get_or_insert(k);
        }
        self.next += 1;
        Ok(())
    }

    fn read(&self, what: Observed) -> Result<f64, VerifyError> {
        let line = self
            .next
            .checked_sub(1)
            .and_then(|k| self.values.get(k))
            .map(Vec::as_slice)
            .unwrap_or(&[]);
        Ok(line
            .get(column(what, self.order))
            .copied()
            .unwrap_or(f64::NAN))
    }
}
