//! askama views of the [`ControllerIr`]: the data the templates in
//! `templates/` lay out. Rust decides what is written (names, literals,
//! which declarations exist, the order of the products); the templates
//! hold every piece of ST and XML text around it.
//!
//! Unrolled statements are sums of products `c * v` joined left to right
//! with ` + `, four products to a line; IEC 61131-3 evaluates operators of
//! equal precedence left to right (\[IEC13\] §7.3.2), so the written order is
//! the IR's order. Constants inside expressions are typed literals
//! (`REAL#…`) or typed `VAR CONSTANT`s, never untyped literals.
//!
//! # References
//! - \[IEC13\] IEC 61131-3:2013, §6.5.2 variable declarations (array
//!   initializers with repetition `n(x)`, rightmost subscript varying
//!   fastest), §7.3.2 evaluation of expressions.

use askama::Template;

use super::ir::{Coefficient, ControllerIr, Operand, Product, StateLayout, Sum};
use super::literals::{format_real_literal, typed_real_literal};
use super::options::{CodegenOptions, CoefficientStorage, ElementType, Interface, LoopStyle};
use super::{CodegenError, CostPerCall, GenerationMeta};
use crate::dataset::{Units, unit_suffix};

/// Products per line of an unrolled sum.
const PRODUCTS_PER_LINE: usize = 4;
/// Literals per line of a vector initializer.
const VALUES_PER_LINE: usize = 6;

/// `target := lines[0] + … (continued) …;`
pub(crate) struct Assignment {
    target: String,
    lines: Vec<String>,
}

/// An array dimension `lower..upper`.
pub(crate) struct Dim {
    pub(crate) lower: usize,
    pub(crate) upper: usize,
}

/// One variable declaration.
pub(crate) struct VarDecl {
    pub(crate) name: String,
    /// Elementary type name.
    pub(crate) base: &'static str,
    /// Empty for a scalar.
    pub(crate) dims: Vec<Dim>,
    pub(crate) init_scalar: Option<String>,
    /// `[count(repeat_value)]`.
    pub(crate) init_repeat: Option<usize>,
    pub(crate) repeat_value: String,
    /// Explicit array initializer, laid out as these lines.
    pub(crate) init_rows: Vec<Vec<String>>,
    pub(crate) comment: String,
}

/// A `VAR…END_VAR` section.
pub(crate) struct VarBlock {
    /// `VAR_INPUT`, `VAR_OUTPUT`, `VAR`, `VAR CONSTANT`.
    pub(crate) keyword: &'static str,
    /// The PLCopen element: `inputVars`, `outputVars`, `localVars`.
    pub(crate) xml_element: &'static str,
    pub(crate) constant: bool,
    pub(crate) vars: Vec<VarDecl>,
}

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
struct Loops {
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
    fn new(n: usize, real_modes: usize, pairs: usize) -> Self {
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
    fn declares(&self, counter: &str, dense: bool) -> bool {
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

/// The constants of the compensation as the statements write them (names
/// or typed literals).
struct CompensationTerms {
    d: String,
    neg_d: String,
    gain: String,
    ramp: String,
    neg_ramp: String,
    slope: String,
    inverse_gain: String,
    inverse_slope: String,
    edge: String,
    neg_edge: String,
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

#[derive(Template)]
#[template(path = "header.txt")]
struct Header<'a> {
    fb_name: &'a str,
    generator_version: &'a str,
    config_hash: &'a str,
    source_description: &'a str,
    design_warning: &'a str,
    ts: String,
    u_min: String,
    u_max: String,
    order: usize,
    realization: String,
    element_type: &'static str,
    element_bits: u32,
    code_form: &'static str,
    cost: CostPerCall,
    bumpless: bool,
    plc_coder: bool,
    /// The compensation's d and w (literals of the element type), if any.
    compensation: Option<(String, String)>,
    /// The operating point (u0, y0) and the absolute limits
    /// (u0 + u_min, u0 + u_max), if any.
    operating_point: Option<OperatingPointText>,
    /// The prefilter's τ, a and g (LREAL literals of the design), if any.
    prefilter: Option<PrefilterText>,
    /// The units of u and y (measured data that state them), if any.
    units: Option<&'a Units>,
}

/// The prefilter as the header states it.
struct PrefilterText {
    time_constant: String,
    samples: String,
    pole: String,
    gain: String,
}

/// The units appended to the comments of the signals and limits.
fn annotate_units(blocks: &mut [VarBlock], units: &Units) {
    for var in blocks.iter_mut().flat_map(|b| b.vars.iter_mut()) {
        let unit = match var.name.as_str() {
            "r" | "r_f" | "y" | "e" | "e_prev" => &units.y,
            "u" | "u_limited" | "u_sat" | "u_valve" | "u_sat_lin" | "u_abs" | "U_MIN" | "U_MAX"
            | "U0" => &units.u,
            _ => continue,
        };
        if !unit.is_empty() && !var.comment.is_empty() {
            var.comment = format!("{}; in {unit}", var.comment);
        }
    }
}

/// The operating point as the header states it.
struct OperatingPointText {
    u0: String,
    y0: String,
    u_min: String,
    u_max: String,
}

#[derive(Template)]
#[template(path = "fb.st")]
struct FunctionBlock<'a> {
    header: &'a str,
    fb_name: &'a str,
    var_blocks: &'a [VarBlock],
    body: &'a str,
}

/// The rendered pieces that the `.st` file and the XML share.
pub(crate) struct RenderedPou {
    /// The header text (without comment delimiters).
    pub(crate) header: String,
    pub(crate) var_blocks: Vec<VarBlock>,
    /// The statement list between the declarations and END_FUNCTION_BLOCK.
    pub(crate) body: String,
    /// The complete `.st` file.
    pub(crate) st_source: String,
}

fn render_error(template: &'static str) -> impl Fn(askama::Error) -> CodegenError {
    move |error| CodegenError::Render {
        template,
        message: error.to_string(),
    }
}

/// The printer of names and literals for one IR and option set.
struct Printer<'a> {
    ir: &'a ControllerIr,
    ty: ElementType,
    literals: bool,
    /// The name the products read the applied control from.
    u_sat: &'static str,
}

impl Printer<'_> {
    /// Untyped literal for declarations (the declared type types it).
    fn literal(&self, value: f64) -> Result<String, CodegenError> {
        format_real_literal(value, self.ty).map_err(|error| CodegenError::Coefficient {
            name: format!("{value:e}"),
            error,
        })
    }

    /// Typed literal for expressions.
    fn typed(&self, value: f64) -> Result<String, CodegenError> {
        typed_real_literal(value, self.ty).map_err(|error| CodegenError::Coefficient {
            name: format!("{value:e}"),
            error,
        })
    }

    fn coefficient_name(coefficient: Coefficient) -> String {
        match coefficient {
            Coefficient::A { row, col } => format!("A_{}_{}", row + 1, col + 1),
            Coefficient::BError(i) => format!("B_E_{}", i + 1),
            Coefficient::BSaturated(i) => format!("B_S_{}", i + 1),
            Coefficient::C(i) => format!("C_{}", i + 1),
            Coefficient::D => "D".to_string(),
            Coefficient::CPinv(i) => format!("C_PINV_{}", i + 1),
        }
    }

    /// The coefficient as the unrolled code writes it: its constant's
    /// name, or its typed literal.
    fn coefficient(&self, coefficient: Coefficient) -> Result<String, CodegenError> {
        if self.literals {
            self.typed(self.ir.value(coefficient))
        } else {
            Ok(Self::coefficient_name(coefficient))
        }
    }

    fn operand(&self, operand: Operand) -> String {
        match operand {
            Operand::State(j) => format!("x_{}", j + 1),
            Operand::ErrorPrevious => "e_prev".to_string(),
            Operand::Error => "e".to_string(),
            Operand::USat => self.u_sat.to_string(),
        }
    }

    fn product(&self, product: &Product) -> Result<String, CodegenError> {
        Ok(format!(
            "{} * {}",
            self.coefficient(product.coefficient)?,
            self.operand(product.operand)
        ))
    }

    /// A sum, left to right, four products to a line.
    fn sum(&self, target: String, sum: &Sum) -> Result<Assignment, CodegenError> {
        let products = sum
            .terms
            .iter()
            .map(|p| self.product(p))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Assignment {
            target,
            lines: products
                .chunks(PRODUCTS_PER_LINE)
                .map(|chunk| chunk.join(" + "))
                .collect(),
        })
    }

    fn single(target: String, expression: String) -> Assignment {
        Assignment {
            target,
            lines: vec![expression],
        }
    }

    /// A scalar in an expression that is not one of the coefficients of
    /// the sums (D, u_min, u_max).
    fn scalar(&self, name: &str, value: f64) -> Result<String, CodegenError> {
        if self.literals {
            self.typed(value)
        } else {
            Ok(name.to_string())
        }
    }

    /// −scalar: `-NAME`, or the literal of −value (negation is exact, so
    /// both are the same number).
    fn negated(&self, name: &str, value: f64) -> Result<String, CodegenError> {
        if self.literals {
            self.typed(-value)
        } else {
            Ok(format!("-{name}"))
        }
    }

    /// The compensation's constants as the statements write them.
    fn compensation_terms(&self) -> Result<Option<CompensationTerms>, CodegenError> {
        let Some(c) = self.ir.compensation() else {
            return Ok(None);
        };
        Ok(Some(CompensationTerms {
            d: self.scalar("COMP_D", c.deadband)?,
            neg_d: self.negated("COMP_D", c.deadband)?,
            gain: self.scalar("COMP_GAIN", c.gain)?,
            ramp: self.scalar("COMP_RAMP", c.ramp)?,
            neg_ramp: self.negated("COMP_RAMP", c.ramp)?,
            slope: self.scalar("COMP_SLOPE", c.ramp_slope)?,
            inverse_gain: self.scalar("COMP_INV_GAIN", c.inverse_gain)?,
            inverse_slope: self.scalar("COMP_INV_SLOPE", c.inverse_ramp_slope)?,
            edge: self.scalar("COMP_EDGE", c.ramp_end_command)?,
            neg_edge: self.negated("COMP_EDGE", c.ramp_end_command)?,
        }))
    }
}

fn scalar_decl(name: &str, base: &'static str, init: Option<String>, comment: &str) -> VarDecl {
    VarDecl {
        name: name.to_string(),
        base,
        dims: Vec::new(),
        init_scalar: init,
        init_repeat: None,
        repeat_value: String::new(),
        init_rows: Vec::new(),
        comment: comment.to_string(),
    }
}

fn array_decl(
    name: &str,
    base: &'static str,
    dims: Vec<Dim>,
    rows: Vec<Vec<String>>,
    comment: &str,
) -> VarDecl {
    VarDecl {
        name: name.to_string(),
        base,
        dims,
        init_scalar: None,
        init_repeat: None,
        repeat_value: String::new(),
        init_rows: rows,
        comment: comment.to_string(),
    }
}

fn zero_array(name: &str, base: &'static str, n: usize, comment: &str) -> VarDecl {
    VarDecl {
        name: name.to_string(),
        base,
        dims: vec![Dim { lower: 1, upper: n }],
        init_scalar: None,
        init_repeat: Some(n),
        repeat_value: "0.0".to_string(),
        init_rows: Vec::new(),
        comment: comment.to_string(),
    }
}

fn chunked(values: Vec<String>, per_line: usize) -> Vec<Vec<String>> {
    values.chunks(per_line).map(<[String]>::to_vec).collect()
}

/// The declarations of the block.
fn var_blocks(
    printer: &Printer<'_>,
    options: &CodegenOptions,
) -> Result<Vec<VarBlock>, CodegenError> {
    let ir = printer.ir;
    let ty = printer.ty.iec_name();
    let n = ir.order();
    let loops = options.loops == LoopStyle::Loops;
    let bumpless = !ir.bumpless_gains().is_empty();
    let compensated = ir.compensation().is_some();
    let offset = ir.u_offset().is_some();

    let mut inputs = Vec::new();
    if options.interface == Interface::PlcCoder {
        inputs.push(scalar_decl(
            "ssMethodType",
            "SINT",
            None,
            "Simulink PLC Coder method: 0 = initialize, 1 = step",
        ));
    }
    inputs.extend([
        scalar_decl("r", ty, None, "reference r[k]"),
        scalar_decl("y", ty, None, "measurement y[k]"),
        scalar_decl(
            "u_sat",
            ty,
            None,
            if compensated {
                "valve command applied since the previous call, u_sat[k-1]"
            } else {
                "control applied since the previous call, u_sat[k-1]"
            },
        ),
        scalar_decl("reset", "BOOL", None, "TRUE: set the reset state"),
        scalar_decl(
            "enable",
            "BOOL",
            None,
            "FALSE: output zero, hold the reset state",
        ),
    ]);
    let outputs = vec![
        scalar_decl("u", ty, None, "control u[k] = C x[k] + D e[k]"),
        scalar_decl("u_limited", ty, None, "LIMIT(u_min, u, u_max)"),
        scalar_decl(
            "u_valve",
            ty,
            None,
            if compensated {
                "actuator command comp(u_limited), dead band compensated"
            } else {
                "actuator command, = u_limited (no dead-band compensation)"
            },
        ),
    ];

    let zero = Some("0.0".to_string());
    let mut locals = Vec::new();
    if loops {
        locals.push(zero_array("x", ty, n, "states x[k]"));
        locals.push(zero_array(
            "x_next",
            ty,
            n,
            "next states: x is not overwritten while it is read",
        ));
    } else {
        for i in 1..=n {
            locals.push(scalar_decl(&format!("x_{i}"), ty, zero.clone(), ""));
        }
        for i in 1..=n {
            locals.push(scalar_decl(&format!("x_next_{i}"), ty, zero.clone(), ""));
        }
    }
    locals.push(scalar_decl(
        "e",
        ty,
        zero.clone(),
        "control error e[k] = r - y",
    ));
    locals.push(scalar_decl("e_prev", ty, zero.clone(), "e[k-1]"));
    if ir.prefilter().is_some() {
        locals.push(scalar_decl(
            "r_f",
            ty,
            zero.clone(),
            "prefiltered reference: e = r_f - y",
        ));
        locals.push(scalar_decl(
            "r_f_next",
            ty,
            zero.clone(),
            "r_f + PF_GAIN (r - r_f), r_f of the next call",
        ));
    }
    if compensated || offset {
        locals.push(scalar_decl(
            "u_sat_lin",
            ty,
            zero.clone(),
            match (compensated, offset) {
                (true, false) => "comp^-1(u_sat): the applied control in the controller's domain",
                (true, true) => {
                    "comp^-1(u_sat) - u0: the applied control as the controller's deviation"
                }
                _ => "u_sat - u0: the applied control as a deviation",
            },
        ));
    }
    if offset {
        locals.push(scalar_decl(
            "u_abs",
            ty,
            zero.clone(),
            "u_limited + u0: the limited control in absolute units",
        ));
    }
    if loops {
        locals.push(scalar_decl(
            "acc",
            ty,
            zero.clone(),
            "running sum of products",
        ));
    }
    if bumpless {
        locals.push(scalar_decl(
            "v",
            ty,
            zero.clone(),
            "u_sat - D e, for the bumpless reset",
        ));
    }
    locals.push(scalar_decl(
        "pending",
        "BOOL",
        Some("FALSE".to_string()),
        "TRUE: the next call completes a state update",
    ));
    if loops {
        let dense = ir.layout == StateLayout::Dense;
        let (real_modes, pairs) = modal_blocks(ir.layout);
        let written = Loops::new(n, real_modes, pairs);
        for counter in ["i", "j", "p"] {
            if written.declares(counter, dense) {
                locals.push(scalar_decl(counter, "INT", None, ""));
            }
        }
    }

    let mut blocks = vec![
        VarBlock {
            keyword: "VAR_INPUT",
            xml_element: "inputVars",
            constant: false,
            vars: inputs,
        },
        VarBlock {
            keyword: "VAR_OUTPUT",
            xml_element: "outputVars",
            constant: false,
            vars: outputs,
        },
        VarBlock {
            keyword: "VAR",
            xml_element: "localVars",
            constant: false,
            vars: locals,
        },
    ];
    if options.coefficients == CoefficientStorage::VarConstant {
        let constants = if loops {
            array_constants(printer)?
        } else {
            scalar_constants(printer)?
        };
        blocks.push(VarBlock {
            keyword: "VAR CONSTANT",
            xml_element: "localVars",
            constant: true,
            vars: constants,
        });
    }
    Ok(blocks)
}

/// Coefficient arrays for the loop form.
fn array_constants(printer: &Printer<'_>) -> Result<Vec<VarDecl>, CodegenError> {
    let ir = printer.ir;
    let ty = printer.ty.iec_name();
    let n = ir.order();
    let value = |c| printer.literal(ir.value(c));
    let vector = |f: fn(usize) -> Coefficient| -> Result<Vec<String>, CodegenError> {
        (0..n).map(|i| value(f(i))).collect()
    };
    let mut constants = Vec::new();
    match ir.layout {
        StateLayout::Dense => {
            let rows = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| value(Coefficient::A { row: i, col: j }))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<Vec<_>, _>>()?;
            constants.push(array_decl(
                "A",
                ty,
                vec![Dim { lower: 1, upper: n }, Dim { lower: 1, upper: n }],
                rows,
                "state matrix, one row per line",
            ));
        }
        StateLayout::Modal { real_modes, pairs } => {
            if real_modes > 0 {
                let diagonal = (0..real_modes)
                    .map(|i| value(Coefficient::A { row: i, col: i }))
                    .collect::<Result<Vec<_>, _>>()?;
                constants.push(array_decl(
                    "A_DIAG",
                    ty,
                    vec![Dim {
                        lower: 1,
                        upper: real_modes,
                    }],
                    chunked(diagonal, VALUES_PER_LINE),
                    "real modes: the 1x1 blocks of A",
                ));
            }
            if pairs > 0 {
                let rows = (real_modes..n)
                    .map(|i| {
                        let start = real_modes + 2 * ((i - real_modes) / 2);
                        (start..start + 2)
                            .map(|j| value(Coefficient::A { row: i, col: j }))
                            .collect::<Result<Vec<_>, _>>()
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                constants.push(array_decl(
                    "A_PAIR",
                    ty,
                    vec![
                        Dim {
                            lower: real_modes + 1,
                            upper: n,
                        },
                        Dim { lower: 1, upper: 2 },
                    ],
                    rows,
                    "complex pairs: row p of A within its 2x2 block",
                ));
            }
        }
    }
    let dims = || vec![Dim { lower: 1, upper: n }];
    constants.push(array_decl(
        "B_E",
        ty,
        dims(),
        chunked(vector(Coefficient::BError)?, VALUES_PER_LINE),
        "input vector of the control error",
    ));
    constants.push(array_decl(
        "B_S",
        ty,
        dims(),
        chunked(vector(Coefficient::BSaturated)?, VALUES_PER_LINE),
        "input vector of the applied control u_sat",
    ));
    constants.push(array_decl(
        "C",
        ty,
        dims(),
        chunked(vector(Coefficient::C)?, VALUES_PER_LINE),
        "output row",
    ));
    constants.extend(limit_constants(printer)?);
    if !ir.bumpless_gains().is_empty() {
        constants.push(array_decl(
            "C_PINV",
            ty,
            dims(),
            chunked(vector(Coefficient::CPinv)?, VALUES_PER_LINE),
            "bumpless reset gain C' / (C C')",
        ));
    }
    Ok(constants)
}

/// D, U_MIN, U_MAX and the compensation's constants.
fn limit_constants(printer: &Printer<'_>) -> Result<Vec<VarDecl>, CodegenError> {
    let ir = printer.ir;
    let ty = printer.ty.iec_name();
    let mut constants = vec![
        scalar_decl(
            "D",
            ty,
            Some(printer.literal(ir.value(Coefficient::D))?),
            "feedthrough of the control error",
        ),
        scalar_decl(
            "U_MIN",
            ty,
            Some(printer.literal(ir.u_min())?),
            "lower control limit",
        ),
        scalar_decl(
            "U_MAX",
            ty,
            Some(printer.literal(ir.u_max())?),
            "upper control limit",
        ),
    ];
    if let Some(p) = ir.prefilter() {
        constants.push(scalar_decl(
            "PF_GAIN",
            ty,
            Some(printer.literal(p.gain)?),
            "prefilter gain 1 - exp(-Ts/tau)",
        ));
    }
    if let Some(u0) = ir.u_offset() {
        constants.push(scalar_decl(
            "U0",
            ty,
            Some(printer.literal(u0)?),
            "operating point u0 of the actuator command (absolute units)",
        ));
    }
    if let Some(c) = ir.compensation() {
        for (name, value, comment) in [
            ("COMP_D", c.deadband, "dead band d added outside the ramp"),
            ("COMP_GAIN", c.gain, "1 - d"),
            ("COMP_RAMP", c.ramp, "half-width w of the ramp through zero"),
            ("COMP_SLOPE", c.ramp_slope, "ramp slope (d + (1 - d) w) / w"),
            ("COMP_INV_GAIN", c.inverse_gain, "1 / (1 - d)"),
            (
                "COMP_INV_SLOPE",
                c.inverse_ramp_slope,
                "w / (d + (1 - d) w)",
            ),
            (
                "COMP_EDGE",
                c.ramp_end_command,
                "d + (1 - d) w: the valve command at the end of the ramp",
            ),
        ] {
            constants.push(scalar_decl(
                name,
                ty,
                Some(printer.literal(value)?),
                comment,
            ));
        }
    }
    Ok(constants)
}

/// Scalar constants for the unrolled form, in the order of first use.
fn scalar_constants(printer: &Printer<'_>) -> Result<Vec<VarDecl>, CodegenError> {
    let ir = printer.ir;
    let ty = printer.ty.iec_name();
    let n = ir.order();
    let mut constants = Vec::new();
    let mut push = |c: Coefficient| -> Result<(), CodegenError> {
        constants.push(scalar_decl(
            &Printer::coefficient_name(c),
            ty,
            Some(printer.literal(ir.value(c))?),
            "",
        ));
        Ok(())
    };
    for (row, col) in ir.used_a_entries() {
        push(Coefficient::A { row, col })?;
    }
    for f in [Coefficient::BError, Coefficient::BSaturated, Coefficient::C] {
        for i in 0..n {
            push(f(i))?;
        }
    }
    if !ir.bumpless_gains().is_empty() {
        for i in 0..n {
            push(Coefficient::CPinv(i))?;
        }
    }
    constants.extend(limit_constants(printer)?);
    Ok(constants)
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
fn modal_blocks(layout: StateLayout) -> (usize, usize) {
    match layout {
        StateLayout::Dense => (0, 0),
        StateLayout::Modal { real_modes, pairs } => (real_modes, pairs),
    }
}

fn realization(ir: &ControllerIr) -> String {
    match ir.layout {
        StateLayout::Dense => "dense state matrix A (full realization)".to_string(),
        StateLayout::Modal { real_modes, pairs } => format!(
            "block-diagonal (real modal) A: real modes (1x1 blocks): {real_modes}, \
             then complex pairs (2x2 blocks): {pairs}"
        ),
    }
}

fn code_form(options: &CodegenOptions) -> &'static str {
    match (options.loops, options.coefficients) {
        (LoopStyle::Loops, _) => "FOR loops over state and coefficient arrays (VAR CONSTANT)",
        (LoopStyle::Unrolled, CoefficientStorage::VarConstant) => {
            "unrolled scalar statements, coefficients as typed VAR CONSTANT"
        }
        (LoopStyle::Unrolled, CoefficientStorage::Literals) => {
            "unrolled scalar statements, coefficients as typed literals"
        }
    }
}

/// Renders the POU: header, declarations, body and the complete `.st` file.
pub(crate) fn render_pou(
    ir: &ControllerIr,
    options: &CodegenOptions,
    meta: &GenerationMeta,
    units: Option<&Units>,
) -> Result<RenderedPou, CodegenError> {
    let printer = Printer {
        ir,
        ty: options.element_type,
        literals: options.coefficients == CoefficientStorage::Literals,
        u_sat: if ir.compensation().is_some() || ir.u_offset().is_some() {
            "u_sat_lin"
        } else {
            "u_sat"
        },
    };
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
    let v = statements(&printer, options)?;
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
    let body = Body {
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
    .map_err(render_error("body.st"))?;
    let header = Header {
        fb_name: &options.fb_name,
        generator_version: &meta.generator_version,
        config_hash: &meta.config_hash,
        source_description: &meta.source_description,
        design_warning: &meta.design_warning,
        ts: format_real_literal(ir.ts, ElementType::Lreal).map_err(|error| {
            CodegenError::Coefficient {
                name: "Ts".to_string(),
                error,
            }
        })?,
        u_min: printer.literal(ir.u_min())?,
        u_max: printer.literal(ir.u_max())?,
        order: ir.order(),
        realization: realization(ir),
        element_type: options.element_type.iec_name(),
        element_bits: match options.element_type {
            ElementType::Real => 32,
            ElementType::Lreal => 64,
        },
        code_form: code_form(options),
        cost: ir.cost(),
        bumpless: !ir.bumpless_gains().is_empty(),
        plc_coder: options.interface == Interface::PlcCoder,
        // The identified values in f64, shortest round-trip decimals (the
        // stored constant U0 is in the declarations).
        operating_point: match ir.u_offset() {
            Some(_) => {
                let op = ir.plant_interface().operating_point;
                let (u, y) = units.map_or((String::new(), String::new()), |units| {
                    (unit_suffix(&units.u), unit_suffix(&units.y))
                });
                Some(OperatingPointText {
                    u0: format!("{}{u}", op.u),
                    y0: format!("{}{y}", op.y),
                    u_min: format!("{}{u}", op.u + ir.u_min()),
                    u_max: format!("{}{u}", op.u + ir.u_max()),
                })
            }
            None => None,
        },
        prefilter: match ir.prefilter() {
            Some(p) => {
                let text = |name: &str, value: f64| {
                    format_real_literal(value, ElementType::Lreal).map_err(|error| {
                        CodegenError::Coefficient {
                            name: name.to_string(),
                            error,
                        }
                    })
                };
                let d = &p.design;
                Some(PrefilterText {
                    time_constant: text("prefilter time constant", d.time_constant)?,
                    samples: format!("{:.1}", d.time_constant / d.ts),
                    pole: text("prefilter pole", d.pole)?,
                    gain: text("prefilter gain", d.gain)?,
                })
            }
            None => None,
        },
        // The configured values (the stored REAL constants are below).
        compensation: match ir.plant_interface().active_compensation() {
            Some(c) => {
                let text = |name: &str, value: f64| {
                    format_real_literal(value, ElementType::Lreal).map_err(|error| {
                        CodegenError::Coefficient {
                            name: name.to_string(),
                            error,
                        }
                    })
                };
                Some((text("deadband", c.deadband)?, text("ramp", c.ramp)?))
            }
            None => None,
        },
        units,
    }
    .render()
    .map_err(render_error("header.txt"))?;
    let mut var_blocks = var_blocks(&printer, options)?;
    if let Some(units) = units {
        annotate_units(&mut var_blocks, units);
    }
    let mut st_source = FunctionBlock {
        header: &header,
        fb_name: &options.fb_name,
        var_blocks: &var_blocks,
        body: &body,
    }
    .render()
    .map_err(render_error("fb.st"))?;
    st_source.push('\n');
    Ok(RenderedPou {
        header,
        var_blocks,
        body,
        st_source,
    })
}
