//! The `[codegen]` section of the config: what the generated code looks like.
//!
//! # References
//! - \[BRZ\] Beremiz, `plcopen/plcopen.py`: the project parser is generated
//!   from `tc6_xml_v201.xsd`, and `LoadProjectXML` rewrites only the TC6 v1
//!   namespace (`http://www.plcopen.org/xml/tc6.xsd`) to `tc6_0201` before
//!   parsing.

use serde::{Deserialize, Serialize};

use super::CodegenError;
use super::identifiers;
use super::prefilter::PrefilterOptions;

/// The IEC elementary type of every signal, state and coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ElementType {
    /// `REAL`: IEEE 754 binary32, what a 32-bit PLC computes fastest.
    #[default]
    #[serde(rename = "REAL", alias = "real")]
    Real,
    /// `LREAL`: IEEE 754 binary64.
    #[serde(rename = "LREAL", alias = "lreal")]
    Lreal,
}

impl ElementType {
    /// The IEC type name, `REAL` or `LREAL`.
    pub fn iec_name(self) -> &'static str {
        match self {
            ElementType::Real => "REAL",
            ElementType::Lreal => "LREAL",
        }
    }
}

impl std::fmt::Display for ElementType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.iec_name())
    }
}

/// How the matrix–vector products are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopStyle {
    /// FOR loops over state and coefficient arrays: compact code.
    #[default]
    Loops,
    /// One statement per state with scalar variables and no loops: no index
    /// arithmetic, and the only form that can carry coefficients as literals.
    Unrolled,
}

/// The calling interface of the function block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interface {
    /// Inputs r, y, u_sat, reset, enable; every call is a step.
    #[default]
    Standard,
    /// As Simulink PLC Coder: an extra first input `ssMethodType : SINT`,
    /// 0 = initialize, 1 = step (\[PLCC\]), so the block can replace a PLC
    /// Coder block in an existing project.
    PlcCoder,
}

/// Where the coefficient values live.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoefficientStorage {
    /// Named, typed `VAR CONSTANT` declarations.
    #[default]
    VarConstant,
    /// Typed literals (`REAL#…`) inside the statements; needs
    /// [`LoopStyle::Unrolled`], since a loop can only index an array.
    Literals,
}

/// The state the block takes on reset (and holds while disabled).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResetMode {
    /// x = 0.
    #[default]
    Zero,
    /// The minimum-norm state that reproduces the applied control:
    /// x = C⁺ (u_sat − D e) with C⁺ = Cᵀ / (C Cᵀ), so that the first output
    /// after the reset equals u_sat (up to rounding).
    Bumpless,
}

/// The XML namespace of the PLCopen file, which decides which IDEs import
/// it. The elements are those of TC6 v2.01 either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PlcopenNamespace {
    /// `http://www.plcopen.org/xml/tc6_0201`, the target namespace of the
    /// TC6 v2.01 schema (`tc6_xml_v201.xsd`): the file validates against
    /// it. Beremiz and the OpenPLC Editor built on it read only this
    /// namespace (and TC6 v1's `tc6.xsd`, which they map to it) (\[BRZ\]).
    #[default]
    #[serde(rename = "tc6_0201")]
    Tc6_0201,
    /// `http://www.plcopen.org/xml/tc6_0200`, the namespace that CODESYS
    /// V3.5 and TwinCAT 3 (a CODESYS-based IDE) write in their PLCopenXML
    /// exports and so read back (neither documents whether it also reads
    /// `tc6_0201`); the schema validation fails at the root element with
    /// it, nothing else changes.
    #[serde(rename = "tc6_0200")]
    Tc6_0200,
}

impl PlcopenNamespace {
    /// The namespace URI written on the `project` element.
    pub fn uri(self) -> &'static str {
        match self {
            PlcopenNamespace::Tc6_0201 => "http://www.plcopen.org/xml/tc6_0201",
            PlcopenNamespace::Tc6_0200 => "http://www.plcopen.org/xml/tc6_0200",
        }
    }
}

/// Options of the generated code (the `[codegen]` config section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CodegenOptions {
    pub element_type: ElementType,
    pub loops: LoopStyle,
    pub interface: Interface,
    pub coefficients: CoefficientStorage,
    pub reset: ResetMode,
    /// Name of the FUNCTION_BLOCK; an IEC identifier.
    pub fb_name: String,
    /// File name without extension of the `.st` and `.xml` files.
    pub file_stem: String,
    /// Namespace of the PLCopen XML file: `"tc6_0201"` (Beremiz, OpenPLC)
    /// or `"tc6_0200"` (CODESYS, TwinCAT).
    pub plcopen_namespace: PlcopenNamespace,
    /// The reference prefilter inside the block (`[codegen.prefilter]`,
    /// off by default; left out of the canonical config when off).
    #[serde(skip_serializing_if = "PrefilterOptions::is_off")]
    pub prefilter: PrefilterOptions,
}

impl Default for CodegenOptions {
    fn default() -> Self {
        CodegenOptions {
            element_type: ElementType::default(),
            loops: LoopStyle::default(),
            interface: Interface::default(),
            coefficients: CoefficientStorage::default(),
            reset: ResetMode::default(),
            fb_name: "FB_MuController".to_string(),
            file_stem: "mu_controller".to_string(),
            plcopen_namespace: PlcopenNamespace::default(),
            prefilter: PrefilterOptions::default(),
        }
    }
}

impl CodegenOptions {
    /// Checks the names against the IEC identifier rules, the keywords and
    /// the names of the generated code, the file stem against portable file
    /// name rules, and the combination of options. Errors name the key.
    pub fn validate(&self) -> Result<(), CodegenError> {
        identifiers::check_user_identifier("codegen.fb_name", &self.fb_name)?;
        identifiers::check_file_stem("codegen.file_stem", &self.file_stem)?;
        self.prefilter.validate()?;
        if self.coefficients == CoefficientStorage::Literals && self.loops == LoopStyle::Loops {
            return Err(CodegenError::IncompatibleOptions {
                key: "codegen.coefficients",
                reason: "coefficients = \"literals\" needs loops = \"unrolled\": a FOR loop \
                         indexes coefficient arrays, which must be declared",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_as_documented() {
        let options = CodegenOptions::default();
        assert!(options.validate().is_ok());
        assert_eq!(options.element_type, ElementType::Real);
        assert_eq!(options.fb_name, "FB_MuController");
        assert_eq!(options.file_stem, "mu_controller");
        assert_eq!(options.plcopen_namespace, PlcopenNamespace::Tc6_0201);
    }

    #[test]
    fn plcopen_namespace_parses_both_names_and_rejects_others() {
        let codesys: CodegenOptions =
            toml::from_str("plcopen_namespace = \"tc6_0200\"").expect("valid");
        assert_eq!(codesys.plcopen_namespace, PlcopenNamespace::Tc6_0200);
        assert_eq!(
            codesys.plcopen_namespace.uri(),
            "http://www.plcopen.org/xml/tc6_0200"
        );
        let beremiz: CodegenOptions =
            toml::from_str("plcopen_namespace = \"tc6_0201\"").expect("valid");
        assert_eq!(
            beremiz.plcopen_namespace.uri(),
            "http://www.plcopen.org/xml/tc6_0201"
        );
        let err = toml::from_str::<CodegenOptions>("plcopen_namespace = \"tc6_0100\"")
            .expect_err("unknown namespace");
        assert!(err.to_string().contains("tc6_0201"), "{err}");
    }

    #[test]
    fn config_section_parses_with_defaults_and_rejects_unknown_keys() {
        let options: CodegenOptions = toml::from_str(
            "element_type = \"LREAL\"\nloops = \"unrolled\"\ninterface = \"plc_coder\"\n\
             coefficients = \"literals\"\nreset = \"bumpless\"\nfb_name = \"FB_Valve\"",
        )
        .expect("valid section");
        assert_eq!(options.element_type, ElementType::Lreal);
        assert_eq!(options.loops, LoopStyle::Unrolled);
        assert_eq!(options.interface, Interface::PlcCoder);
        assert_eq!(options.coefficients, CoefficientStorage::Literals);
        assert_eq!(options.reset, ResetMode::Bumpless);
        assert_eq!(options.fb_name, "FB_Valve");
        assert_eq!(options.file_stem, "mu_controller");
        assert!(options.validate().is_ok());
        let lower: CodegenOptions = toml::from_str("element_type = \"lreal\"").expect("alias");
        assert_eq!(lower.element_type, ElementType::Lreal);
        assert!(toml::from_str::<CodegenOptions>("fb_nme = \"X\"").is_err());
    }

    #[test]
    fn literals_with_loops_are_rejected_naming_the_key() {
        let options = CodegenOptions {
            coefficients: CoefficientStorage::Literals,
            ..CodegenOptions::default()
        };
        let err = options.validate().expect_err("incompatible");
        assert!(err.to_string().contains("codegen.coefficients"), "{err}");
    }

    #[test]
    fn bad_names_are_rejected_naming_the_key() {
        let options = CodegenOptions {
            fb_name: "END_IF".to_string(),
            ..CodegenOptions::default()
        };
        let err = options.validate().expect_err("keyword");
        assert!(err.to_string().contains("codegen.fb_name"), "{err}");
        let options = CodegenOptions {
            file_stem: "../etc".to_string(),
            ..CodegenOptions::default()
        };
        let err = options.validate().expect_err("path");
        assert!(err.to_string().contains("codegen.file_stem"), "{err}");
    }
}
