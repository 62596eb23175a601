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
//!
//! # Files
//! - `printer.rs`: the IR's numbers as typed literals, its coefficients
//!   and operands as names, its sums as lines.
//! - `declarations.rs`: the VAR sections and the constants.
//! - `statements.rs`: the loops and the statement list.
//! - `header.rs`: the header comment.
//! - here: the function block around them ([`render_pou`]).

mod declarations;
mod header;
mod printer;
mod statements;

use askama::Template;

pub(crate) use declarations::VarBlock;
use declarations::{annotate_units, var_blocks};
use header::render_header;
use printer::Printer;
use statements::render_body;

use super::ir::ControllerIr;
use super::options::{CodegenOptions, CoefficientStorage};
use super::{CodegenError, GenerationMeta};
use crate::dataset::Units;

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

pub(super) fn render_error(template: &'static str) -> impl Fn(askama::Error) -> CodegenError {
    move |error| CodegenError::Render {
        template,
        message: error.to_string(),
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
    let body = render_body(&printer, options)?;
    let header = render_header(&printer, options, meta, units)?;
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
