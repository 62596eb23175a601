//! IEC 61131-3 identifier rules (\[IEC13\] §6.1.2) and the reserved words.
//!
//! An identifier is a letter or underscore followed by letters, digits and
//! underscores, where underscores are significant but two in a row and a
//! trailing one are not allowed; identifiers are case-insensitive, so every
//! comparison below is. An identifier may not be a keyword (\[IEC13\] Annex C),
//! and a name from the config may not be one that some tool treats as
//! reserved either: the elementary and generic data type names (§6.4), the
//! standard functions (§6.6.2.5) including the type conversions `*_TO_*`,
//! and the standard function blocks (§6.6.3.5). Nor may it coincide with a
//! name that the generated code declares.
//!
//! # References
//! - \[IEC13\] IEC 61131-3:2013, §6.1.2 identifiers, Annex C keywords, §6.4
//!   data types, §6.6.2.5 standard functions, §6.6.3.5 standard FBs.

use super::CodegenError;

/// What is wrong with an identifier.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IdentifierProblem {
    #[error("it is empty")]
    Empty,
    #[error("it starts with {0:?}; an identifier starts with a letter or an underscore")]
    BadFirstCharacter(char),
    #[error("it contains {0:?}; only ASCII letters, digits and underscores are allowed")]
    BadCharacter(char),
    #[error("it contains two underscores in a row, which IEC 61131-3 §6.1.2 forbids")]
    DoubleUnderscore,
    #[error("it ends with an underscore, which IEC 61131-3 §6.1.2 forbids")]
    TrailingUnderscore,
    #[error("{0} is a reserved word of IEC 61131-3 (identifiers are case-insensitive)")]
    Reserved(String),
    #[error("it clashes with the generated variable {0} (identifiers are case-insensitive)")]
    ClashesWithGenerated(String),
}

/// Keywords of IEC 61131-3 (3rd edition, Annex C; the 2nd edition's are a
/// subset).
const KEYWORDS: &[&str] = &[
    "ABSTRACT",
    "ACTION",
    "AND",
    "ARRAY",
    "AT",
    "BY",
    "CASE",
    "CLASS",
    "CONFIGURATION",
    "CONSTANT",
    "CONTINUE",
    "DO",
    "ELSE",
    "ELSIF",
    "EN",
    "END_ACTION",
    "END_CASE",
    "END_CLASS",
    "END_CONFIGURATION",
    "END_FOR",
    "END_FUNCTION",
    "END_FUNCTION_BLOCK",
    "END_IF",
    "END_INTERFACE",
    "END_METHOD",
    "END_NAMESPACE",
    "END_PROGRAM",
    "END_REPEAT",
    "END_RESOURCE",
    "END_STEP",
    "END_STRUCT",
    "END_TRANSITION",
    "END_TYPE",
    "END_VAR",
    "END_WHILE",
    "ENO",
    "EXIT",
    "EXTENDS",
    "F_EDGE",
    "FALSE",
    "FINAL",
    "FOR",
    "FROM",
    "FUNCTION",
    "FUNCTION_BLOCK",
    "IF",
    "IMPLEMENTS",
    "INITIAL_STEP",
    "INTERFACE",
    "INTERNAL",
    "INTERVAL",
    "METHOD",
    "MOD",
    "NAMESPACE",
    "NON_RETAIN",
    "NOT",
    "NULL",
    "OF",
    "ON",
    "OR",
    "OVERLAP",
    "OVERRIDE",
    "PRIORITY",
    "PRIVATE",
    "PROGRAM",
    "PROTECTED",
    "PUBLIC",
    "R_EDGE",
    "READ_ONLY",
    "READ_WRITE",
    "REF",
    "REF_TO",
    "REPEAT",
    "RESOURCE",
    "RETAIN",
    "RETURN",
    "SINGLE",
    "STEP",
    "STRUCT",
    "SUPER",
    "TASK",
    "THEN",
    "THIS",
    "TO",
    "TRANSITION",
    "TRUE",
    "TYPE",
    "UNTIL",
    "USING",
    "VAR",
    "VAR_ACCESS",
    "VAR_CONFIG",
    "VAR_EXTERNAL",
    "VAR_GLOBAL",
    "VAR_IN_OUT",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "VAR_TEMP",
    "WHILE",
    "WITH",
    "XOR",
];

/// Elementary and generic data type names (\[IEC13\] §6.4.2, Table 10, and
/// the generic types of Figure 5).
const TYPE_NAMES: &[&str] = &[
    "BOOL",
    "SINT",
    "INT",
    "DINT",
    "LINT",
    "USINT",
    "UINT",
    "UDINT",
    "ULINT",
    "REAL",
    "LREAL",
    "TIME",
    "LTIME",
    "DATE",
    "LDATE",
    "TIME_OF_DAY",
    "TOD",
    "LTIME_OF_DAY",
    "LTOD",
    "DATE_AND_TIME",
    "DT",
    "LDATE_AND_TIME",
    "LDT",
    "STRING",
    "WSTRING",
    "CHAR",
    "WCHAR",
    "BYTE",
    "WORD",
    "DWORD",
    "LWORD",
    "ANY",
    "ANY_DERIVED",
    "ANY_ELEMENTARY",
    "ANY_MAGNITUDE",
    "ANY_NUM",
    "ANY_REAL",
    "ANY_INT",
    "ANY_UNSIGNED",
    "ANY_SIGNED",
    "ANY_DURATION",
    "ANY_BIT",
    "ANY_CHARS",
    "ANY_STRING",
    "ANY_CHAR",
    "ANY_DATE",
];

/// Standard functions (\[IEC13\] §6.6.2.5, Tables 22–36) other than the
/// `*_TO_*` conversions, which [`is_conversion_name`] recognises.
const STANDARD_FUNCTIONS: &[&str] = &[
    "ABS", "SQRT", "LN", "LOG", "EXP", "SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "ATAN2", "ADD",
    "SUB", "MUL", "DIV", "EXPT", "MOVE", "SHL", "SHR", "ROR", "ROL", "SEL", "MAX", "MIN", "LIMIT",
    "MUX", "GT", "GE", "EQ", "LE", "LT", "NE", "LEN", "LEFT", "RIGHT", "MID", "CONCAT", "INSERT",
    "DELETE", "REPLACE", "FIND", "TRUNC",
];

/// Standard function blocks (\[IEC13\] §6.6.3.5, Tables 43–46).
const STANDARD_FUNCTION_BLOCKS: &[&str] = &[
    "SR",
    "RS",
    "R_TRIG",
    "F_TRIG",
    "CTU",
    "CTD",
    "CTUD",
    "CTU_INT",
    "CTU_DINT",
    "CTU_LINT",
    "CTU_UDINT",
    "CTU_ULINT",
    "CTD_INT",
    "CTD_DINT",
    "CTD_LINT",
    "CTD_UDINT",
    "CTD_ULINT",
    "CTUD_INT",
    "CTUD_DINT",
    "CTUD_LINT",
    "CTUD_UDINT",
    "CTUD_ULINT",
    "TP",
    "TON",
    "TOF",
    "LTP",
    "LTON",
    "LTOF",
];

/// Every fixed name the generated code declares (its interface, internal
/// variables, loop counters and coefficient names). The templates write
/// these names; a test checks that every identifier in every generated file
/// is one of them, an indexed name of [`GENERATED_FAMILIES`], a reserved
/// word, or the FB name.
pub(crate) const GENERATED_NAMES: &[&str] = &[
    "ssMethodType",
    "r",
    "y",
    "u_sat",
    "reset",
    "enable",
    "u",
    "u_limited",
    "u_valve",
    "u_sat_lin",
    "u_abs",
    "x",
    "x_next",
    "e",
    "e_prev",
    "r_f",
    "r_f_next",
    "acc",
    "v",
    "pending",
    "i",
    "j",
    "p",
    "A",
    "A_DIAG",
    "A_PAIR",
    "B_E",
    "B_S",
    "C",
    "C_PINV",
    "D",
    "U_MIN",
    "U_MAX",
    "U0",
    "COMP_D",
    "COMP_GAIN",
    "COMP_RAMP",
    "COMP_SLOPE",
    "COMP_INV_GAIN",
    "COMP_INV_SLOPE",
    "COMP_EDGE",
    "PF_GAIN",
];

/// Indexed scalar names of the unrolled code: `x_3`, `A_2_5`, … (the base
/// and the number of 1-based indices).
pub(crate) const GENERATED_FAMILIES: &[(&str, usize)] = &[
    ("x", 1),
    ("x_next", 1),
    ("A", 2),
    ("B_E", 1),
    ("B_S", 1),
    ("C", 1),
    ("C_PINV", 1),
];

/// The shape rules of \[IEC13\] §6.1.2 alone.
pub(crate) fn check_shape(name: &str) -> Result<(), IdentifierProblem> {
    let mut chars = name.chars();
    let first = chars.next().ok_or(IdentifierProblem::Empty)?;
    if !(first.is_ascii_alphabetic() || first == '_') {
        return Err(IdentifierProblem::BadFirstCharacter(first));
    }
    if let Some(bad) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Err(IdentifierProblem::BadCharacter(bad));
    }
    if name.contains("__") {
        return Err(IdentifierProblem::DoubleUnderscore);
    }
    if name.ends_with('_') {
        return Err(IdentifierProblem::TrailingUnderscore);
    }
    Ok(())
}

/// Whether `name` (any case) is a keyword, type name, standard function or
/// standard function block.
pub(crate) fn is_reserved(name: &str) -> bool {
    let upper = name.to_ascii_uppercase();
    [
        KEYWORDS,
        TYPE_NAMES,
        STANDARD_FUNCTIONS,
        STANDARD_FUNCTION_BLOCKS,
    ]
    .iter()
    .any(|list| list.contains(&upper.as_str()))
        || is_conversion_name(&upper)
}

/// `REAL_TO_INT`, `TO_LREAL`, `TRUNC_INT`, `LREAL_TRUNC_DINT`-style names of
/// the conversion functions (\[IEC13\] Tables 22–27), given in upper case.
fn is_conversion_name(upper: &str) -> bool {
    let is_type = |s: &str| TYPE_NAMES.contains(&s);
    if let Some(target) = upper.strip_prefix("TO_") {
        return is_type(target);
    }
    if let Some(target) = upper.strip_prefix("TRUNC_") {
        return is_type(target);
    }
    ["_TO_", "_TRUNC_", "_BCD_TO_", "_TO_BCD_"]
        .iter()
        .any(|separator| {
            upper
                .split_once(separator)
                .is_some_and(|(from, to)| is_type(from) && is_type(to))
        })
}

/// The generated name that `name` equals (ignoring case), if any.
pub(crate) fn generated_clash(name: &str) -> Option<String> {
    if let Some(fixed) = GENERATED_NAMES
        .iter()
        .find(|fixed| fixed.eq_ignore_ascii_case(name))
    {
        return Some((*fixed).to_string());
    }
    GENERATED_FAMILIES.iter().find_map(|&(base, indices)| {
        let rest = name
            .get(..base.len())
            .filter(|head| head.eq_ignore_ascii_case(base))
            .and_then(|_| name.get(base.len()..))?;
        let parts: Vec<&str> = rest.split('_').skip(1).collect();
        let is_index = |p: &&str| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit());
        (rest.starts_with('_') && parts.len() == indices && parts.iter().all(is_index))
            .then(|| format!("{base}{}", rest.to_ascii_lowercase()))
    })
}

/// Checks a name from the config (e.g. `codegen.fb_name`): IEC shape, not
/// reserved, no clash with the generated names.
pub(crate) fn check_user_identifier(key: &'static str, name: &str) -> Result<(), CodegenError> {
    let problem = check_shape(name).err().or_else(|| {
        if is_reserved(name) {
            Some(IdentifierProblem::Reserved(name.to_ascii_uppercase()))
        } else {
            generated_clash(name).map(IdentifierProblem::ClashesWithGenerated)
        }
    });
    match problem {
        None => Ok(()),
        Some(problem) => Err(CodegenError::Identifier {
            key,
            value: name.to_string(),
            problem,
        }),
    }
}

/// Checks a file stem: a portable file name (ASCII letters, digits, `_`
/// and `-`, starting with a letter, digit or underscore), no path, no
/// extension, at most 100 characters.
pub(crate) fn check_file_stem(key: &'static str, stem: &str) -> Result<(), CodegenError> {
    let reason = if stem.is_empty() {
        Some("it is empty")
    } else if stem.len() > 100 {
        Some("it is longer than 100 characters")
    } else if stem.starts_with('-') {
        Some("it starts with '-'")
    } else if !stem
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        Some("only ASCII letters, digits, '_' and '-' are allowed (no path, no extension)")
    } else {
        None
    };
    match reason {
        None => Ok(()),
        Some(reason) => Err(CodegenError::FileStem {
            key,
            value: stem.to_string(),
            reason,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn valid_identifiers_pass() {
        for name in ["FB_MuController", "_private", "a1", "Valve_2_Ctrl", "x1y"] {
            assert_eq!(check_shape(name), Ok(()), "{name}");
            assert!(
                check_user_identifier("codegen.fb_name", name).is_ok(),
                "{name}"
            );
        }
    }

    #[test]
    fn shape_violations_are_named() {
        use IdentifierProblem as P;
        let cases = [
            ("", P::Empty),
            ("1abc", P::BadFirstCharacter('1')),
            ("a-b", P::BadCharacter('-')),
            ("µctrl", P::BadFirstCharacter('µ')),
            ("ctrlä", P::BadCharacter('ä')),
            ("a__b", P::DoubleUnderscore),
            ("__a", P::DoubleUnderscore),
            ("ab_", P::TrailingUnderscore),
            ("a b", P::BadCharacter(' ')),
        ];
        for (name, problem) in cases {
            assert_eq!(check_shape(name), Err(problem), "{name:?}");
        }
    }

    #[test]
    fn reserved_words_are_rejected_in_any_case() {
        for name in [
            "end_if",
            "Function_Block",
            "REAL",
            "lreal",
            "LIMIT",
            "ton",
            "REAL_TO_INT",
            "to_lreal",
            "TRUNC",
            "dint_to_real",
            "VAR_TEMP",
            "TRUE",
        ] {
            assert!(is_reserved(name), "{name}");
            let err = check_user_identifier("codegen.fb_name", name).expect_err(name);
            assert!(err.to_string().contains("codegen.fb_name"), "{err}");
        }
        for name in ["REAL_TO", "MY_TO_INT", "TOTAL", "FORMAT", "Real_Valve"] {
            assert!(!is_reserved(name), "{name}");
        }
    }

    #[test]
    fn keyword_list_has_no_duplicates_and_is_upper_case() {
        for list in [
            KEYWORDS,
            TYPE_NAMES,
            STANDARD_FUNCTIONS,
            STANDARD_FUNCTION_BLOCKS,
        ] {
            let mut sorted: Vec<&str> = list.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), list.len());
            assert!(list.iter().all(|k| k.to_ascii_uppercase() == *k));
        }
    }

    #[test]
    fn generated_names_are_legal_and_not_reserved() {
        for name in GENERATED_NAMES {
            assert_eq!(check_shape(name), Ok(()), "{name}");
            assert!(!is_reserved(name), "{name}");
        }
    }

    #[test]
    fn clashes_with_generated_names_are_found_ignoring_case() {
        assert_eq!(generated_clash("U_SAT").as_deref(), Some("u_sat"));
        assert_eq!(generated_clash("x_12").as_deref(), Some("x_12"));
        assert_eq!(generated_clash("a_3_4").as_deref(), Some("A_3_4"));
        assert_eq!(generated_clash("X_NEXT_2").as_deref(), Some("x_next_2"));
        assert_eq!(generated_clash("A_3"), None);
        assert_eq!(generated_clash("x_1_2"), None);
        assert_eq!(generated_clash("x_a"), None);
        assert_eq!(generated_clash("FB_MuController"), None);
        let err = check_user_identifier("codegen.fb_name", "Enable").expect_err("clash");
        assert!(err.to_string().contains("enable"), "{err}");
    }

    #[test]
    fn file_stems_are_portable() {
        for stem in ["mu_controller", "valve-2", "K28"] {
            assert!(check_file_stem("codegen.file_stem", stem).is_ok(), "{stem}");
        }
        for stem in ["", "-x", "a/b", "a.st", "a b", "ä"] {
            assert!(
                check_file_stem("codegen.file_stem", stem).is_err(),
                "{stem}"
            );
        }
    }
}
