//! The header comment of the block, built from the IR, the options and
//! the generation's metadata: generator and config hash, sample time,
//! limits, order and realization, element type, code form and cost per
//! call, and the plant interface (compensation, operating point,
//! prefilter, units) where there is one.

use askama::Template;

use super::printer::Printer;
use super::render_error;
use crate::codegen::ir::{ControllerIr, StateLayout};
use crate::codegen::literals::format_real_literal;
use crate::codegen::options::{
    CodegenOptions, CoefficientStorage, ElementType, Interface, LoopStyle,
};
use crate::codegen::{CodegenError, CostPerCall, GenerationMeta};
use crate::dataset::{Units, unit_suffix};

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

/// The operating point as the header states it.
struct OperatingPointText {
    u0: String,
    y0: String,
    u_min: String,
    u_max: String,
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

/// The header text (without comment delimiters).
pub(super) fn render_header(
    printer: &Printer<'_>,
    options: &CodegenOptions,
    meta: &GenerationMeta,
    units: Option<&Units>,
) -> Result<String, CodegenError> {
    let ir = printer.ir;
    Header {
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
    .map_err(render_error("header.txt"))
}
