//! # Code generation: the discrete controller as IEC 61131-3 Structured Text
//!
//! Input: a [`DiscreteController`] x[k+1] = A x\[k\] + B_e e\[k\] + B_s u_sat\[k\],
//! u\[k\] = C x\[k\] + D e\[k\] with e = r − y. Output: one `FUNCTION_BLOCK` as a
//! `.st` file and as PLCopen TC6 XML, plus the figures of its cost.
//!
//! Phases (each a file):
//! 1. `options`: the `[codegen]` config section and its validation;
//!    `identifiers` holds the IEC identifier and keyword rules.
//! 2. [`ir`]: the statement list as data — which products are summed in which
//!    order with which stored (rounded) coefficients. The ST text, the Rust
//!    [`reference`](mod@reference) and the cost all come from it.
//! 3. `templates`: askama views of the IR; all ST and XML text lives in
//!    `templates/` (`literals` writes the IEC real literals).
//! 4. `plcopen`: the same POU in PLCopen TC6 XML.
//! 5. [`plc_out`]: the committed files of `plc-out/`, regenerated and
//!    compared by a test.
//!
//! ## Behaviour of the generated block
//!
//! The block is called exactly once per sample time Ts. At call k the input
//! `u_sat` carries u_sat[k−1], the control applied since the previous call;
//! the block first completes the pending state update
//! x\[k\] = A x[k−1] + B_e e[k−1] + B_s u_sat[k−1] (skipped on the first call
//! after a reset, a disable or power-up), then computes e\[k\] = r − y and
//! u\[k\] = C x\[k\] + D e\[k\], and `u_limited` = LIMIT(u_min, u, u_max).
//! The output `u_valve` is the command that drives the actuator:
//! comp(u_limited) through the dead-band compensation the controller was
//! designed with, u_limited itself when there is none; with a compensation
//! the input `u_sat` is in the valve's domain too and is mapped back by
//! comp⁻¹ before the block uses it ([`PlantInterface`]).
//!
//! - `reset = TRUE` (with `enable = TRUE`) puts the states to the reset
//!   state, skips the update and computes u from that state: for
//!   [`ResetMode::Zero`] x = 0 (so u = D e); for [`ResetMode::Bumpless`]
//!   x = C⁺ (u_sat − D e), C⁺ = Cᵀ / (C Cᵀ), the minimum-norm state with
//!   C x + D e = u_sat, so u continues from the applied control.
//! - `enable = FALSE` outputs u = 0, u_limited = LIMIT(u_min, 0, u_max)
//!   and u_valve = comp(u_limited),
//!   holds the states at the reset state (zero, or tracking the applied
//!   u_sat for a bumpless reset) and clears the pending update, so the first
//!   enabled call behaves like the first call after a reset.
//! - At power-up the states are zero and no update is pending. With the PLC
//!   Coder interface, `ssMethodType = 0` restores exactly that state (and
//!   zero outputs), `ssMethodType = 1` is a call as above, and other values
//!   do nothing (\[PLCC\]).
//!
//! The text follows the strict subset that every ST compiler accepts: only
//! `(* *)` comments, `;` after every statement and `END_*`, no `**`, REAL
//! values never as integer literals, typed constants inside REAL
//! expressions, element-wise array copies, FOR counters never read after
//! their loop (\[IEC13\] §6.1.5, §6.3.2, §7.3), and no FOR loop that makes
//! exactly one pass, which matiec runs zero times (written out as
//! straight-line code instead: `templates/counted_loop.st`).
//!
//! # References
//! - \[IEC13\] IEC 61131-3:2013, Programmable controllers – Part 3: Programming
//!   languages: §6.1.2 identifiers, §6.3.2 numeric literals, §6.5.2 variable
//!   declarations, §7.3.2 expression evaluation.
//! - \[TC6\] PLCopen TC6, XML Formats for IEC 61131-3, version 2.01 (2009),
//!   schema `tc6_xml_v201.xsd`, namespace `http://www.plcopen.org/xml/tc6_0201`
//!   (or `tc6_0200` as CODESYS writes it: [`PlcopenNamespace`]).
//! - \[PLCC\] MathWorks, Simulink PLC Coder User's Guide, "Generated Code
//!   Structures": the `ssMethodType` input (0 = SS_INITIALIZE, 1 = SS_STEP).
//! - \[IEEE754\] IEEE 754-2019, Standard for Floating-Point Arithmetic.

pub mod fixtures;
mod identifiers;
pub mod ir;
mod literals;
mod options;
mod plant_interface;
pub mod plc_out;
mod plcopen;
pub mod prefilter;
pub mod reference;
mod templates;

pub use identifiers::IdentifierProblem;
pub use literals::{LiteralError, format_real_literal, typed_real_literal};
pub use options::{
    CodegenOptions, CoefficientStorage, ElementType, Interface, LoopStyle, PlcopenNamespace,
    ResetMode,
};
pub use plant_interface::PlantInterface;
pub use prefilter::{DiscretePrefilter, IdealPrefilter, PrefilterKind, PrefilterOptions};

use serde::Serialize;

use crate::antiwindup::{DiscreteController, DiscreteControllerError};

/// Arithmetic of one step call with a pending update (every call in steady
/// operation), counted from the statement list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct CostPerCall {
    /// Multiplications (each one multiply–accumulate of the products).
    pub multiplies: usize,
    /// Additions and subtractions.
    pub adds: usize,
    /// State copies x := x_next.
    pub state_copies: usize,
    /// Comparisons (the two of LIMIT).
    pub comparisons: usize,
    /// Stored coefficients (constants or literals).
    pub coefficients: usize,
}

/// What went wrong in code generation.
#[derive(Debug, thiserror::Error)]
pub enum CodegenError {
    #[error(transparent)]
    Controller(#[from] DiscreteControllerError),
    #[error(transparent)]
    Compensation(#[from] crate::actuator::CompensationError),
    #[error("`{key}` = {value} must be finite")]
    OperatingPoint { key: &'static str, value: f64 },
    #[error("the controller has order 0; the generated block needs at least one state")]
    EmptyController,
    #[error("`{key}` = {value:?} is not a valid IEC 61131-3 identifier: {problem}")]
    Identifier {
        key: &'static str,
        value: String,
        problem: IdentifierProblem,
    },
    #[error("`{key}` = {value:?} is not a usable file name: {reason}")]
    FileStem {
        key: &'static str,
        value: String,
        reason: &'static str,
    },
    #[error("`{key}` {message}")]
    Prefilter { key: &'static str, message: String },
    #[error("`{key}`: {reason}")]
    IncompatibleOptions {
        key: &'static str,
        reason: &'static str,
    },
    #[error("coefficient {name}: {error}")]
    Coefficient { name: String, error: LiteralError },
    #[error("reset = \"bumpless\" needs a nonzero output row C (C Cᵀ = {c_norm_squared:e})")]
    BumplessWithoutOutput { c_norm_squared: f64 },
    #[error("generation metadata `{field}` {reason}")]
    Meta {
        field: &'static str,
        reason: &'static str,
    },
    #[error("template {template} failed to render: {message}")]
    Render {
        template: &'static str,
        message: String,
    },
    #[error("{}: {message}", path.display())]
    Io {
        path: std::path::PathBuf,
        message: String,
    },
    #[error("the code is {code} but the reference computes in {reference}")]
    ElementTypeMismatch {
        code: ElementType,
        reference: ElementType,
    },
}

/// Where the code comes from, for its header comment.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct GenerationMeta {
    /// The muplc version (e.g. `env!("CARGO_PKG_VERSION")`).
    pub generator_version: String,
    /// Hex digest of the config, computed by the caller.
    pub config_hash: String,
    /// One line saying what the controller was made from.
    pub source_description: String,
    /// Empty, or one line naming the design-check limits the controller
    /// fails (it ships only under `[design_check] ship_failing_design`):
    /// the header then opens with it.
    pub design_warning: String,
}

impl GenerationMeta {
    /// The fields go into a `(* *)` comment and an XML text: printable
    /// ASCII only, no comment delimiters; the hash is hex.
    pub fn validate(&self) -> Result<(), CodegenError> {
        let text_problem = |text: &str| {
            if text.is_empty() {
                Some("is empty")
            } else if !text.bytes().all(|b| (0x20..0x7f).contains(&b)) {
                Some("must be printable ASCII on one line")
            } else if text.contains("(*") || text.contains("*)") {
                Some("must not contain the comment delimiters (* or *)")
            } else {
                None
            }
        };
        let warning = (!self.design_warning.is_empty()).then_some(&self.design_warning);
        for (field, text) in [
            ("generator_version", Some(&self.generator_version)),
            ("source_description", Some(&self.source_description)),
            ("design_warning", warning),
        ]
        .into_iter()
        .filter_map(|(field, text)| text.map(|t| (field, t)))
        {
            if let Some(reason) = text_problem(text) {
                return Err(CodegenError::Meta { field, reason });
            }
        }
        if self.config_hash.is_empty() || !self.config_hash.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(CodegenError::Meta {
                field: "config_hash",
                reason: "must be a non-empty string of hex digits",
            });
        }
        Ok(())
    }
}

/// The generated files and the cost figures.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GeneratedCode {
    /// The `.st` file: one FUNCTION_BLOCK.
    pub st_source: String,
    /// The same POU as PLCopen TC6 XML.
    pub plcopen_xml: String,
    /// `file_stem.st`.
    pub st_file_name: String,
    /// `file_stem.xml`.
    pub xml_file_name: String,
    pub cost: CostPerCall,
}

/// Generates the function block for `controller`, driving the plant
/// through `plant` (the dead-band compensation).
pub fn generate(
    controller: &DiscreteController,
    plant: &PlantInterface,
    options: &CodegenOptions,
    meta: &GenerationMeta,
) -> Result<GeneratedCode, CodegenError> {
    generate_with_units(controller, plant, options, meta, None)
}

/// [`generate`], with the units of u and y (measured data that state
/// them: the config's `u_unit`, `y_unit`) in the header and the comments
/// of the signals, the limits and the operating point. Without units the
/// text is [`generate`]'s (the embedded valve's block is unchanged).
pub fn generate_with_units(
    controller: &DiscreteController,
    plant: &PlantInterface,
    options: &CodegenOptions,
    meta: &GenerationMeta,
    units: Option<&crate::dataset::Units>,
) -> Result<GeneratedCode, CodegenError> {
    meta.validate()?;
    if let Some(units) = units {
        for (field, unit) in [("u_unit", &units.u), ("y_unit", &units.y)] {
            if !unit.is_empty() && crate::dataset::check_unit(unit).is_err() {
                return Err(CodegenError::Meta {
                    field,
                    reason: "must be a unit of ASCII letters, digits and / ^ . % _ -",
                });
            }
        }
    }
    let ir = ir::ControllerIr::build(controller, plant, options)?;
    let pou = templates::render_pou(&ir, options, meta, units)?;
    let plcopen_xml = plcopen::render_xml(&pou, options, meta)?;
    Ok(GeneratedCode {
        st_source: pou.st_source,
        plcopen_xml,
        st_file_name: format!("{}.st", options.file_stem),
        xml_file_name: format!("{}.xml", options.file_stem),
        cost: ir.cost(),
    })
}

#[cfg(test)]
pub(crate) mod tests;
