//! The printer of one IR and option set: the IR's numbers as IEC real
//! literals of the element type (untyped for declarations, `REAL#…`/
//! `LREAL#…` in expressions), its coefficients and operands as the names
//! the block declares, and its sums as [`Assignment`]s of four products to
//! a line, in the IR's order (\[IEC13\] §7.3.2).

use crate::codegen::CodegenError;
use crate::codegen::ir::{Coefficient, ControllerIr, Operand, Product, Sum};
use crate::codegen::literals::{format_real_literal, typed_real_literal};
use crate::codegen::options::ElementType;

/// Products per line of an unrolled sum.
const PRODUCTS_PER_LINE: usize = 4;

/// `target := lines[0] + … (continued) …;`
pub(crate) struct Assignment {
    pub(super) target: String,
    pub(super) lines: Vec<String>,
}

/// The constants of the compensation as the statements write them (names
/// or typed literals).
pub(super) struct CompensationTerms {
    pub(super) d: String,
    pub(super) neg_d: String,
    pub(super) gain: String,
    pub(super) ramp: String,
    pub(super) neg_ramp: String,
    pub(super) slope: String,
    pub(super) inverse_gain: String,
    pub(super) inverse_slope: String,
    pub(super) edge: String,
    pub(super) neg_edge: String,
}

/// The printer of names and literals for one IR and option set.
pub(super) struct Printer<'a> {
    pub(super) ir: &'a ControllerIr,
    pub(super) ty: ElementType,
    pub(super) literals: bool,
    /// The name the products read the applied control from.
    pub(super) u_sat: &'static str,
}

impl Printer<'_> {
    /// Untyped literal for declarations (the declared type types it).
    pub(super) fn literal(&self, value: f64) -> Result<String, CodegenError> {
        format_real_literal(value, self.ty).map_err(|error| CodegenError::Coefficient {
            name: format!("{value:e}"),
            error,
        })
    }

    /// Typed literal for expressions.
    pub(super) fn typed(&self, value: f64) -> Result<String, CodegenError> {
        typed_real_literal(value, self.ty).map_err(|error| CodegenError::Coefficient {
            name: format!("{value:e}"),
            error,
        })
    }

    pub(super) fn coefficient_name(coefficient: Coefficient) -> String {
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
    pub(super) fn coefficient(&self, coefficient: Coefficient) -> Result<String, CodegenError> {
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
    pub(super) fn sum(&self, target: String, sum: &Sum) -> Result<Assignment, CodegenError> {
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

    pub(super) fn single(target: String, expression: String) -> Assignment {
        Assignment {
            target,
            lines: vec![expression],
        }
    }

    /// A scalar in an expression that is not one of the coefficients of
    /// the sums (D, u_min, u_max).
    pub(super) fn scalar(&self, name: &str, value: f64) -> Result<String, CodegenError> {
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
    pub(super) fn compensation_terms(&self) -> Result<Option<CompensationTerms>, CodegenError> {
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
