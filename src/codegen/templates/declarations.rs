//! The declarations of the block, built from the IR through the
//! [`Printer`]: the `VAR_INPUT`, `VAR_OUTPUT` and `VAR` sections of the
//! signals, states and loop counters, and the `VAR CONSTANT` section of
//! the coefficients (arrays for the loop form, scalars in the order of
//! first use for the unrolled one), the limits, the prefilter's gain, the
//! operating point and the compensation's constants.

use super::printer::Printer;
use super::statements::{Loops, modal_blocks};
use crate::codegen::CodegenError;
use crate::codegen::ir::{Coefficient, StateLayout};
use crate::codegen::options::{CodegenOptions, CoefficientStorage, Interface, LoopStyle};
use crate::dataset::Units;

/// Literals per line of a vector initializer.
const VALUES_PER_LINE: usize = 6;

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

/// The units appended to the comments of the signals and limits.
pub(super) fn annotate_units(blocks: &mut [VarBlock], units: &Units) {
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
pub(super) fn var_blocks(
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
