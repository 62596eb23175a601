//! The statement list of the block, built from the IR through the
//! [`Printer`]: the loops of the loop form ([`CountedLoop`], [`Loops`]),
//! the rows of the zeroing, the bumpless start, the state update and the
//! output, and the views of the snippet templates (compensation, operating
//! point, prefilter, step, body) that [`render_body`] renders and nests.

use askama::Template;

use super::printer::{Assignment, CompensationTerms, Printer};
use super::render_error;
use crate::codegen::CodegenError;
use crate::codegen::ir::{Coefficient, StateLayout};
use crate::codegen::options::{CodegenOptions, Interface, LoopStyle};

/// A FOR loop `counter := first TO last BY step` of the loop form, laid
/// out by `templates/counted_loop.st`: as a FOR loop if it makes two passes
/// or more, as its body alone (the counter replaced by its value) if it
/// makes one, and not at all if none. That template states the
/// known-compiler rule behind this: no generated FOR loop makes exactly
/// one pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CountedLoop {
    pub(crate) counter: &'static str,
    pub(crate) first: usize,
    pub(crate) last: usize,
    pub(crate) step: usize,
}

impl CountedLoop {
    fn new(counter: &'static str, first: usize, last: usize, step: usize) -> Self {
        CountedLoop {
            counter,
            first,
            last,
            step: step.max(1),
        }
    }

    /// ⌊(last − first) / step⌋ + 1, or none if last < first (\[IEC13\]
    /// §7.3.3: the counter runs from first while it does not exceed last).
    pub(crate) fn passes(&self) -> usize {
        if self.last < self.first {
            0
        } else {
            (self.last - self.first) / self.step + 1
        }
    }

    /// Whether the text is a FOR loop rather than straight-line code.
    pub(crate) fn repeats(&self) -> bool {
        self.passes() > 1
    }

    /// The index counter + offset as the body writes it: `p + 1` inside
    /// the loop, the number itself in straight-line code.
    pub(crate) fn at(&self, offset: usize) -> String {
        match (self.repeats(), offset) {
            (true, 0) => self.counter.to_string(),
            (true, _) => format!("{} + {offset}", self.counter),
            (false, _) => (self.first + offset).to_string(),
        }
    }
}

/// The loops of the loop form for a layout of order n.
pub(super) struct Loops {
    /// i = 1..n: zero, bumpless and copy rows; the dense update's rows.
    states: CountedLoop,
    /// j = 2..n: the columns after the first of a dense row.
    columns: CountedLoop,
    /// i = 2..n: the output's products after the first.
    output_columns: CountedLoop,
    /// i = 1..real_modes: the 1x1 blocks.
    real_rows: CountedLoop,
    /// p = real_modes + 1, real_modes + 3, …, n − 1: the first rows of the
    /// 2x2 blocks.
    pair_rows: CountedLoop,
}

impl Loops {
    pub(super) fn new(n: usize, real_modes: usize, pairs: usize) -> Self {
        Loops {
            states: CountedLoop::new("i", 1, n, 1),
            columns: CountedLoop::new("j", 2, n, 1),
            output_columns: CountedLoop::new("i", 2, n, 1),
            real_rows: CountedLoop::new("i", 1, real_modes, 1),
            pair_rows: CountedLoop::new(
                "p",
                real_modes + 1,
                (real_modes + 2 * pairs).saturating_sub(1),
                2,
            ),
        }
    }

    /// Whether a FOR loop with this counter is written, so that it must be
    /// declared. `columns` only exist in the dense update, `real_rows` and
    /// `pair_rows` only in the modal one.
    pub(super) fn declares(&self, counter: &str, dense: bool) -> bool {
        let used = |l: &CountedLoop| l.counter == counter && l.repeats();
        let mut all = vec![&self.states, &self.output_columns];
        if dense {
            all.push(&self.columns);
        } else {
            all.extend([&self.real_rows, &self.pair_rows]);
        }
        all.into_iter().any(used)
    }
}

/// The statement data shared by the snippet templates.
struct Statements {
    loops: bool,
    dense: bool,
    n: usize,
    real_modes: usize,
    pairs: usize,
    states: CountedLoop,
    columns: CountedLoop,
    output_columns: CountedLoop,
    real_rows: CountedLoop,
    pair_rows: CountedLoop,
    zero: String,
    d: String,
    /// The applied control as the state update reads it: `u_sat`, or
    /// `u_sat_lin` = comp⁻¹(u_sat) with a dead-band compensation.
    u_sat: &'static str,
    zero_rows: Vec<Assignment>,
    bumpless_rows: Vec<Assignment>,
    update_rows: Vec<Assignment>,
    copy_rows: Vec<Assignment>,
    output: Assignment,
}

#[derive(Template)]
#[template(path = "states_zero.st")]
struct ZeroStates<'a> {
    v: &'a Statements,
}

#[derive(Template)]
#[template(path = "states_bumpless.st")]
struct BumplessStates<'a> {
    v: &'a Statements,
}

/// One row of the dense update in the loop form, for row index `i` (the
/// counter, or the row's number when the row loop makes one pass). A
/// template of its own because askama refuses a macro call nested in a
/// call of the same macro.
#[derive(Template)]
#[template(path = "dense_row.st")]
struct DenseRow<'a> {
    v: &'a Statements,
    i: String,
}

#[derive(Template)]
#[template(path = "states_update.st")]
struct UpdateStates<'a> {
    v: &'a Statements,
    /// The rendered [`DenseRow`] (empty for other forms).
    dense_row: &'a str,
}

#[derive(Template)]
#[template(path = "output.st")]
struct OutputStatement<'a> {
    v: &'a Statements,
}

#[derive(Template)]
#[template(path = "compensation.st")]
struct Compensation<'a> {
    /// comp⁻¹ of u_sat (nothing without compensation), else comp of
    /// `input`.
    inverse: bool,
    /// `None`: no compensation.
    c: Option<&'a CompensationTerms>,
    /// `u_limited`, or `u_abs` with an operating point.
    input: &'static str,
}

#[derive(Template)]
#[template(path = "operating_point.st")]
struct OperatingPointStatement<'a> {
    /// u_sat_lin := source − U0, else u_abs := u_limited + U0.
    inverse: bool,
    source: &'static str,
    u0: &'a str,
}

#[derive(Template)]
#[template(path = "prefilter.st")]
struct PrefilterStatement<'a> {
    /// r_f := r where the block starts, else the update for the next call.
    start: bool,
    /// `PF_GAIN`, or its typed literal.
    gain: &'a str,
}

#[derive(Template)]
#[template(path = "step.st")]
struct Step<'a> {
    /// `r`, or `r_f` with a prefilter.
    reference: &'a str,
    /// The prefilter's start and update (empty without one).
    prefilter_start: &'a str,
    prefilter_update: &'a str,
    /// comp⁻¹(u_sat) into u_sat_lin, empty without compensation.
    inverse: &'a str,
    /// u_valve := comp(u_limited) (or u_limited).
    valve: &'a str,
    reset_states: &'a str,
    update: &'a str,
    output: &'a str,
    zero: &'a str,
    u_min: &'a str,
    u_max: &'a str,
}

#[derive(Template)]
#[template(path = "body.st")]
struct Body<'a> {
    plc_coder: bool,
    /// Whether the initialize branch clears r_f.
    prefilter: bool,
    valve: &'a str,
    zero_states: &'a str,
    step: &'a str,
    zero: &'a str,
    u_min: &'a str,
    u_max: &'a str,
}

fn statements(printer: &Printer<'_>, options: &CodegenOptions) -> Result<Statements, CodegenError> {
    let ir = printer.ir;
    let n = ir.order();
    let zero = printer.typed(0.0)?;
    let (real_modes, pairs) = modal_blocks(ir.layout);
    let written = Loops::new(n, real_modes, pairs);
    let unrolled = options.loops == LoopStyle::Unrolled;
    let state = |i: usize| format!("x_{}", i + 1);
    let mut zero_rows = Vec::new();
    let mut bumpless_rows = Vec::new();
    let mut update_rows = Vec::new();
    let mut copy_rows = Vec::new();
    if unrolled {
        for i in 0..n {
            zero_rows.push(Printer::single(state(i), zero.clone()));
            copy_rows.push(Printer::single(state(i), format!("x_next_{}", i + 1)));
            update_rows.push(printer.sum(format!("x_next_{}", i + 1), &ir.state_update[i])?);
        }
        if !ir.bumpless_gains().is_empty() {
            for i in 0..n {
                let gain = printer.coefficient(Coefficient::CPinv(i))?;
                bumpless_rows.push(Printer::single(state(i), format!("{gain} * v")));
            }
        }
    }
    Ok(Statements {
        loops: !unrolled,
        dense: ir.layout == StateLayout::Dense,
        n,
        real_modes,
        pairs,
        states: written.states,
        columns: written.columns,
        output_columns: written.output_columns,
        real_rows: written.real_rows,
        pair_rows: written.pair_rows,
        d: printer.scalar("D", ir.value(Coefficient::D))?,
        u_sat: printer.u_sat,
        zero,
        zero_rows,
        bumpless_rows,
        update_rows,
        copy_rows,
        output: printer.sum("u".to_string(), &ir.output)?,
    })
}

/// (real modes, complex pairs) of a modal layout, (0, 0) for a dense one.
pub(super) fn modal_blocks(layout: StateLayout) -> (usize, usize) {
    match layout {
        StateLayout::Dense => (0, 0),
        StateLayout::Modal { real_modes, pairs } => (real_modes, pairs),
    }
}

/// The statement list between the declarations and END_FUNCTION_BLOCK.
pub(super) fn render_body(
    printer: &Printer<'_>,
    options: &CodegenOptions,
) -> Result<String, CodegenError> {
    let ir = printer.ir;
    let terms = printer.compensation_terms()?;
    let u0 = match ir.u_offset() {
        Some(value) => Some(printer.scalar("U0", value)?),
        None => None,
    };
    let compensation = |inverse: bool| {
        Compensation {
            inverse,
            c: terms.as_ref(),
            input: if u0.is_some() { "u_abs" } else { "u_limited" },
        }
        .render()
        .map_err(render_error("compensation.st"))
    };
    let offset = |inverse: bool, u0: &str| {
        OperatingPointStatement {
            inverse,
            source: if terms.is_some() {
                "u_sat_lin"
            } else {
                "u_sat"
            },
            u0,
        }
        .render()
        .map_err(render_error("operating_point.st"))
    };
    // comp⁻¹ then − u₀ on the way in; + u₀ then comp on the way out.
    let (inverse, valve) = match &u0 {
        None => (compensation(true)?, compensation(false)?),
        Some(u0) => {
            let inverse = [compensation(true)?, offset(true, u0)?];
            let valve = [offset(false, u0)?, compensation(false)?];
            let join = |parts: [String; 2]| {
                parts
                    .into_iter()
                    .filter(|p| !p.is_empty())
                    .collect::<Vec<_>>()
                    .join("\n")
            };
            (join(inverse), join(valve))
        }
    };
    let v = statements(printer, options)?;
    let zero_states = ZeroStates { v: &v }
        .render()
        .map_err(render_error("states_zero.st"))?;
    let reset_states = if ir.bumpless_gains().is_empty() {
        zero_states.clone()
    } else {
        BumplessStates { v: &v }
            .render()
            .map_err(render_error("states_bumpless.st"))?
    };
    let dense_row = if v.loops && v.dense {
        DenseRow {
            v: &v,
            i: v.states.at(0),
        }
        .render()
        .map_err(render_error("dense_row.st"))?
    } else {
        String::new()
    };
    let update = UpdateStates {
        v: &v,
        dense_row: &dense_row,
    }
    .render()
    .map_err(render_error("states_update.st"))?;
    let output = OutputStatement { v: &v }
        .render()
        .map_err(render_error("output.st"))?;
    let u_min = printer.scalar("U_MIN", ir.u_min())?;
    let u_max = printer.scalar("U_MAX", ir.u_max())?;
    let (prefilter_start, prefilter_update) = match ir.prefilter() {
        Some(p) => {
            let gain = printer.scalar("PF_GAIN", p.gain)?;
            let render = |start: bool| {
                PrefilterStatement { start, gain: &gain }
                    .render()
                    .map_err(render_error("prefilter.st"))
            };
            (render(true)?, render(false)?)
        }
        None => (String::new(), String::new()),
    };
    let step = Step {
        reference: if ir.prefilter().is_some() { "r_f" } else { "r" },
        prefilter_start: &prefilter_start,
        prefilter_update: &prefilter_update,
        inverse: &inverse,
        valve: &valve,
        reset_states: &reset_states,
        update: &update,
        output: &output,
        zero: &v.zero,
        u_min: &u_min,
        u_max: &u_max,
    }
    .render()
    .map_err(render_error("step.st"))?;
    Body {
        plc_coder: options.interface == Interface::PlcCoder,
        prefilter: ir.prefilter().is_some(),
        valve: &valve,
        zero_states: &zero_states,
        step: &step,
        zero: &v.zero,
        u_min: &u_min,
        u_max: &u_max,
    }
    .render()
    .map_err(render_error("body.st"))
}
