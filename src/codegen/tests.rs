//! Tests of the generated text: snapshots of every option, the strict IEC
//! subset on every file, the XML form, determinism and the errors.

use super::identifiers::{GENERATED_FAMILIES, GENERATED_NAMES, generated_clash, is_reserved};
use super::*;
use crate::antiwindup::DiscreteController;

pub(crate) fn meta() -> GenerationMeta {
    GenerationMeta {
        generator_version: "0.1.0".to_string(),
        config_hash: "0123456789abcdef".to_string(),
        source_description: "codegen test fixture".to_string(),
        design_warning: String::new(),
    }
}

/// Every valid combination of the options that change the code (literals
/// need the unrolled form).
pub(crate) fn option_matrix() -> Vec<CodegenOptions> {
    let mut all = Vec::new();
    for element_type in [ElementType::Real, ElementType::Lreal] {
        for loops in [LoopStyle::Loops, LoopStyle::Unrolled] {
            for interface in [Interface::Standard, Interface::PlcCoder] {
                for coefficients in [
                    CoefficientStorage::VarConstant,
                    CoefficientStorage::Literals,
                ] {
                    for reset in [ResetMode::Zero, ResetMode::Bumpless] {
                        let options = CodegenOptions {
                            element_type,
                            loops,
                            interface,
                            coefficients,
                            reset,
                            ..CodegenOptions::default()
                        };
                        if options.validate().is_ok() {
                            all.push(options);
                        }
                    }
                }
            }
        }
    }
    all
}

pub(crate) fn option_tag(o: &CodegenOptions) -> String {
    format!(
        "{}_{}_{}_{}_{}",
        o.element_type.iec_name().to_ascii_lowercase(),
        match o.loops {
            LoopStyle::Loops => "loops",
            LoopStyle::Unrolled => "unrolled",
        },
        match o.interface {
            Interface::Standard => "standard",
            Interface::PlcCoder => "plccoder",
        },
        match o.coefficients {
            CoefficientStorage::VarConstant => "varconstant",
            CoefficientStorage::Literals => "literals",
        },
        match o.reset {
            ResetMode::Zero => "zero",
            ResetMode::Bumpless => "bumpless",
        },
    )
}

/// Controllers of every shape: dense, modal with both block kinds, only
/// pairs, only real modes, order 1, and the paper's order 28.
pub(crate) fn controller_cases() -> Vec<(&'static str, DiscreteController)> {
    vec![
        ("dense8", fixtures::dense_stable(8, 21)),
        ("modal8", fixtures::modal(&[1, 2, 2, 1, 2], 22)),
        ("dense1", fixtures::dense_stable(1, 23)),
        ("modal1", fixtures::modal(&[1], 24)),
        ("pairs4", fixtures::modal(&[2, 2], 25)),
        ("reals3", fixtures::modal(&[1, 1, 1], 26)),
        ("dense28", fixtures::paper_order_dense(27)),
        ("modal28", fixtures::paper_order_modal(28)),
    ]
}

/// The low orders where loops shrink to one pass or none: dense orders 1
/// to 3; modal with exactly one real mode, exactly one complex pair, one
/// of each, and one block kind single beside two of the other.
pub(crate) fn low_order_cases() -> Vec<(&'static str, DiscreteController)> {
    vec![
        ("dense1", fixtures::dense_stable(1, 71)),
        ("dense2", fixtures::dense_stable(2, 72)),
        ("dense3", fixtures::dense_stable(3, 73)),
        ("real1", fixtures::modal(&[1], 74)),
        ("pair1", fixtures::modal(&[2], 75)),
        ("real1_pair1", fixtures::modal(&[1, 2], 76)),
        ("reals2_pair1", fixtures::modal(&[1, 2, 1], 77)),
        ("real1_pairs2", fixtures::modal(&[2, 1, 2], 78)),
    ]
}

fn generate_ok(k: &DiscreteController, o: &CodegenOptions) -> GeneratedCode {
    generate_through(k, &PlantInterface::default(), o)
}

fn generate_through(
    k: &DiscreteController,
    plant: &PlantInterface,
    o: &CodegenOptions,
) -> GeneratedCode {
    match generate(k, plant, o, &meta()) {
        Ok(code) => code,
        Err(e) => panic!("{}: {e}", option_tag(o)),
    }
}

/// The statement list of a `.st` file: after the last END_VAR, before
/// END_FUNCTION_BLOCK.
pub(crate) fn st_body(st: &str) -> &str {
    let start = st.rfind("END_VAR\n").map_or(0, |i| i + "END_VAR\n".len());
    let end = st.rfind("END_FUNCTION_BLOCK").unwrap_or(st.len());
    st.get(start..end).unwrap_or("").trim()
}

/// Text with every `(* … *)` comment replaced by a space; errors on
/// nested or unclosed comments.
fn strip_comments(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find("(*") {
        out.push_str(&rest[..open]);
        let inner = &rest[open + 2..];
        let close = inner.find("*)").ok_or("unclosed comment")?;
        if inner[..close].contains("(*") {
            return Err(format!("nested comment: {}", &inner[..close]));
        }
        out.push(' ');
        rest = &inner[close + 2..];
    }
    if rest.contains("*)") {
        return Err("comment close without open".to_string());
    }
    out.push_str(rest);
    Ok(out)
}

#[derive(Debug, PartialEq)]
enum Token<'a> {
    Ident(&'a str),
    /// `REAL#1.0` and the like: type and literal.
    Typed(&'a str, &'a str),
    Number(&'a str),
    Symbol(char),
}

fn tokens(text: &str) -> Vec<Token<'_>> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let number_end = |mut j: usize| {
        while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.') {
            // `1..8` is a range, not a number.
            if bytes[j] == b'.' && bytes.get(j + 1) == Some(&b'.') {
                break;
            }
            j += 1;
        }
        if j < bytes.len() && bytes[j] == b'E' {
            j += 1;
            if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                j += 1;
            }
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
        }
        j
    };
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            let word = &text[start..i];
            if bytes.get(i) == Some(&b'#') {
                let lit_start = i + 1;
                let mut j = lit_start;
                if bytes.get(j) == Some(&b'-') {
                    j += 1;
                }
                let end = number_end(j);
                out.push(Token::Typed(word, &text[lit_start..end]));
                i = end;
            } else {
                out.push(Token::Ident(word));
            }
        } else if c.is_ascii_digit() {
            let end = number_end(i);
            out.push(Token::Number(&text[i..end]));
            i = end;
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else {
            out.push(Token::Symbol(c as char));
            i += 1;
        }
    }
    out
}

/// IEC real literal shape: digits on both sides of the point, `E±d`.
fn is_real_literal(text: &str) -> bool {
    let unsigned = text.strip_prefix('-').unwrap_or(text);
    let (mantissa, exponent) = unsigned.split_once('E').unwrap_or((unsigned, ""));
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let mantissa_ok = mantissa
        .split_once('.')
        .is_some_and(|(a, b)| digits(a) && digits(b));
    let exponent_ok = exponent.is_empty() || exponent.strip_prefix(['+', '-']).is_some_and(digits);
    mantissa_ok && exponent_ok
}

/// The words of ST that the generated code may use besides its own names.
const ST_WORDS: &[&str] = &[
    "FUNCTION_BLOCK",
    "END_FUNCTION_BLOCK",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "VAR",
    "CONSTANT",
    "END_VAR",
    "ARRAY",
    "OF",
    "REAL",
    "LREAL",
    "BOOL",
    "INT",
    "SINT",
    "TRUE",
    "FALSE",
    "IF",
    "THEN",
    "ELSIF",
    "ELSE",
    "END_IF",
    "FOR",
    "TO",
    "BY",
    "DO",
    "END_FOR",
    "CASE",
    "END_CASE",
    "NOT",
    "LIMIT",
];

/// Checks the strict subset of IEC 61131-3 the generator promises.
pub(crate) fn check_strict_iec(st: &str, fb_name: &str) -> Result<(), String> {
    if !st.is_ascii() {
        return Err("non-ASCII character".into());
    }
    for forbidden in ["//", "**", "\t", "\r"] {
        if st.contains(forbidden) {
            return Err(format!("contains {forbidden:?}"));
        }
    }
    if st.lines().any(|l| l.ends_with(' ')) {
        return Err("trailing whitespace".into());
    }
    let code = strip_comments(st)?;
    let compact: String = code.chars().filter(|c| !c.is_whitespace()).collect();
    if compact.contains(";;") {
        return Err("empty statement ;;".into());
    }
    for end in ["END_IF", "END_FOR", "END_CASE", "END_WHILE", "END_REPEAT"] {
        for (i, _) in compact.match_indices(end) {
            if compact.as_bytes().get(i + end.len()) != Some(&b';') {
                return Err(format!("{end} without ;"));
            }
        }
    }
    // Identifiers: own names, their indexed families, ST words, FB name.
    for token in tokens(&code) {
        if let Token::Ident(word) = token {
            let known = GENERATED_NAMES.contains(&word)
                || generated_clash(word).is_some_and(|g| g == word)
                || ST_WORDS.contains(&word)
                || word == fb_name;
            if !known {
                return Err(format!("unknown identifier {word}"));
            }
        }
    }
    let _ = GENERATED_FAMILIES;
    let body = strip_comments(st_body(st))?;
    let lines: Vec<&str> = body
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let mut dead_counters: Vec<&str> = Vec::new();
    let mut open_loops: Vec<&str> = Vec::new();
    for (n, line) in lines.iter().enumerate() {
        // Statement terminators and control lines.
        let continued = lines.get(n + 1).is_some_and(|next| next.starts_with('+'));
        let control = ["THEN", "DO", "OF", "ELSE", ":"]
            .iter()
            .any(|e| line.ends_with(e));
        if !(line.ends_with(';') || control || continued) {
            return Err(format!("line without terminator: {line}"));
        }
        let toks = tokens(line);
        let is_for = toks.first() == Some(&Token::Ident("FOR"));
        let is_label = toks.len() == 2 && matches!(toks[0], Token::Number(_));
        // Real literals typed; integer literals only as indices, loop
        // bounds and CASE labels.
        let mut depth = 0i32;
        for t in &toks {
            match t {
                Token::Symbol('[') => depth += 1,
                Token::Symbol(']') => depth -= 1,
                Token::Number(text) if text.contains('.') => {
                    return Err(format!("untyped real literal {text} in: {line}"));
                }
                Token::Number(text) if depth == 0 && !is_for && !is_label => {
                    return Err(format!("integer literal {text} outside an index: {line}"));
                }
                Token::Typed(ty, text)
                    if !(["REAL", "LREAL"].contains(ty) && is_real_literal(text)) =>
                {
                    return Err(format!("bad typed literal {ty}#{text}"));
                }
                _ => {}
            }
        }
        // FOR counters are never read after their loop.
        if is_for {
            if let Some(Token::Ident(counter)) = toks.get(1) {
                dead_counters.retain(|c| c != counter);
                open_loops.push(counter);
            }
            for t in toks.iter().skip(2) {
                if let Token::Ident(w) = t
                    && dead_counters.contains(w)
                {
                    return Err(format!("counter {w} read after its loop: {line}"));
                }
            }
        } else if toks.first() == Some(&Token::Ident("END_FOR")) {
            if let Some(counter) = open_loops.pop() {
                dead_counters.push(counter);
            }
        } else {
            for t in &toks {
                if let Token::Ident(w) = t
                    && dead_counters.contains(w)
                {
                    return Err(format!("counter {w} read after its loop: {line}"));
                }
            }
        }
        // Arrays are copied element-wise.
        if let [
            Token::Ident(name),
            Token::Symbol(':'),
            Token::Symbol('='),
            ..,
        ] = toks.as_slice()
            && (*name == "x" || *name == "x_next")
        {
            return Err(format!("whole-array assignment: {line}"));
        }
    }
    // Declarations: every literal is a valid IEC real or integer literal.
    let declarations = &code[..code.rfind("END_VAR").unwrap_or(0)];
    for t in tokens(declarations) {
        if let Token::Number(text) = t
            && text.contains('.')
            && !is_real_literal(text)
        {
            return Err(format!("bad literal {text} in declarations"));
        }
    }
    Ok(())
}

/// The passes of a FOR line `FOR c := a TO b [BY s] DO` with integer
/// literal bounds: ⌊(b − a) / s⌋ + 1, or 0 if b < a (\[IEC13\] §7.3.3). Any
/// other FOR line is an error, so that a change of the loop form cannot
/// slip past the checks that use this.
pub(crate) fn for_loop_passes(line: &str) -> Result<usize, String> {
    let toks = tokens(line);
    let number = |t: Option<&Token<'_>>| match t {
        Some(Token::Number(text)) => text.parse::<usize>().ok(),
        _ => None,
    };
    let (first, last, step, tail) = match toks.as_slice() {
        [
            Token::Ident("FOR"),
            Token::Ident(_),
            Token::Symbol(':'),
            Token::Symbol('='),
            a,
            Token::Ident("TO"),
            b,
            rest @ ..,
        ] => match rest {
            [Token::Ident("BY"), s, tail @ ..] => {
                (number(Some(a)), number(Some(b)), number(Some(s)), tail)
            }
            tail => (number(Some(a)), number(Some(b)), Some(1), tail),
        },
        _ => return Err(format!("not a counted FOR line: {line}")),
    };
    match (first, last, step, tail) {
        (Some(a), Some(b), Some(s), [Token::Ident("DO")]) if s > 0 => {
            Ok(if b < a { 0 } else { (b - a) / s + 1 })
        }
        _ => Err(format!(
            "FOR bounds are not integer literals with a positive step: {line}"
        )),
    }
}

/// The known-compiler rule of `templates/counted_loop.st`: matiec runs a
/// one-pass FOR loop zero times, so no generated loop makes exactly one
/// pass (nor none). `tests/compilers/` shows the straight-line code
/// correct under matiec.
#[test]
fn no_generated_for_loop_makes_a_single_pass() {
    for (name, k) in controller_cases().into_iter().chain(low_order_cases()) {
        for o in option_matrix() {
            let code = generate_ok(&k, &o);
            let tag = format!("{name} {}", option_tag(&o));
            let mut loops = 0;
            let for_lines = code
                .st_source
                .lines()
                .map(str::trim)
                .filter(|l| l.starts_with("FOR"));
            for line in for_lines {
                let passes = for_loop_passes(line).unwrap_or_else(|e| panic!("{tag}: {e}"));
                assert!(passes >= 2, "{tag}: `{line}` makes {passes} pass(es)");
                loops += 1;
            }
            // From order 2 on, the loop form copies x_next to x in a loop:
            // the check above has something to look at.
            if o.loops == LoopStyle::Loops && k.order() >= 2 {
                assert!(loops >= 1, "{tag}: no FOR loop in the loop form");
            }
        }
    }
}

#[test]
fn the_pass_count_reads_every_loop_form() {
    assert_eq!(for_loop_passes("FOR i := 1 TO 1 DO"), Ok(1));
    assert_eq!(for_loop_passes("FOR p := 3 TO 3 BY 2 DO"), Ok(1));
    assert_eq!(for_loop_passes("FOR p := 2 TO 3 BY 2 DO"), Ok(1));
    assert_eq!(for_loop_passes("FOR p := 2 TO 5 BY 2 DO"), Ok(2));
    assert_eq!(for_loop_passes("FOR j := 2 TO 8 DO"), Ok(7));
    assert_eq!(for_loop_passes("FOR j := 3 TO 2 DO"), Ok(0));
    for bad in [
        "FOR i := 1 TO n DO",
        "FOR i := 1 TO 8 BY 0 DO",
        "FOR i := 1 TO 8",
        "FOR_EACH x",
    ] {
        assert!(for_loop_passes(bad).is_err(), "{bad}");
    }
}

/// The low orders in the loop form: a one-pass loop is its body with the
/// index written out, and a counter that no loop uses is not declared.
#[test]
fn one_pass_loops_are_straight_line_code() {
    let o = CodegenOptions::default();
    let dense1 = generate_ok(&fixtures::dense_stable(1, 71), &o).st_source;
    let body = st_body(&dense1);
    assert!(!body.contains("FOR "), "{body}");
    assert!(body.contains("acc := A[1, 1] * x[1];"), "{body}");
    assert!(body.contains("x_next[1] := acc + B_E[1] * e_prev + B_S[1] * u_sat;"));
    assert!(body.contains("x[1] := x_next[1];"));
    assert!(!dense1.contains(" i : INT;"), "unused counter declared");
    let dense2 = st_body(&generate_ok(&fixtures::dense_stable(2, 72), &o).st_source).to_string();
    assert!(dense2.contains("FOR i := 1 TO 2 DO"), "{dense2}");
    assert!(dense2.contains("acc := acc + A[i, 2] * x[2];"), "{dense2}");
    assert!(dense2.contains("acc := acc + C[2] * x[2];"), "{dense2}");
    let pair = generate_ok(&fixtures::modal(&[1, 2], 76), &o).st_source;
    assert!(pair.contains("x_next[1] := A_DIAG[1] * x[1] + "), "{pair}");
    assert!(
        pair.contains("x_next[2] := A_PAIR[2, 1] * x[2] + A_PAIR[2, 2] * x[3] + "),
        "{pair}"
    );
    assert!(
        pair.contains("x_next[3] := A_PAIR[3, 1] * x[2] + A_PAIR[3, 2] * x[3] + "),
        "{pair}"
    );
    assert!(!pair.contains(" p : INT;"), "unused counter declared");
}

#[test]
fn every_generated_file_is_strict_iec() {
    for plant in [
        PlantInterface::default(),
        fixtures::valve_compensation(),
        fixtures::operating_point(),
    ] {
        for (name, k) in controller_cases().into_iter().chain(low_order_cases()) {
            for o in option_matrix() {
                let code = generate_through(&k, &plant, &o);
                if let Err(problem) = check_strict_iec(&code.st_source, &o.fb_name) {
                    panic!("{name} {} {plant:?}: {problem}", option_tag(&o));
                }
            }
        }
    }
}

/// Without a dead band (d = 0, whatever the ramp) the block carries no
/// compensation code: no constants, no u_sat_lin, the state update reads
/// u_sat, and u_valve is a copy of u_limited. With one, the constants are
/// declared once each, the update reads u_sat_lin, and every path that
/// sets u_limited sets u_valve after it.
#[test]
fn compensation_code_exists_exactly_when_there_is_a_dead_band() {
    let k = fixtures::dense_stable(3, 5);
    let off = PlantInterface::with_compensation(crate::actuator::DeadbandCompensation {
        deadband: 0.0,
        ramp: 0.3,
    });
    for o in option_matrix() {
        let plain = generate_ok(&k, &o).st_source;
        assert_eq!(generate_through(&k, &off, &o).st_source, plain);
        assert!(!plain.contains("COMP_") && !plain.contains("u_sat_lin"));
        let body = st_body(&plain);
        assert_eq!(
            body.matches("u_valve := u_limited;").count(),
            body.matches("u_limited := LIMIT(").count(),
            "{}",
            option_tag(&o)
        );
        let on = generate_through(&k, &fixtures::valve_compensation(), &o).st_source;
        let body = st_body(&on);
        assert!(!body.contains("u_valve := u_limited;"));
        assert_eq!(
            body.matches("IF u_limited > ").count(),
            body.matches("u_limited := LIMIT(").count()
        );
        assert_eq!(body.matches("IF u_sat > ").count(), 1, "{}", option_tag(&o));
        // Every product with B_s reads the mapped value.
        assert!(!body.contains("* u_sat;") && !body.contains("* u_sat\n"));
        assert!(body.contains("u_sat_lin"));
        if o.coefficients == CoefficientStorage::VarConstant {
            for name in ["COMP_D", "COMP_GAIN", "COMP_RAMP", "COMP_SLOPE"] {
                assert_eq!(on.matches(&format!("    {name} : ")).count(), 1, "{name}");
            }
        } else {
            assert!(!on.contains("COMP_"));
        }
        assert!(on.contains("dead band d = 0.17421 and ramp"), "{on}");
    }
}

/// With an operating point the block converts between absolute and
/// deviation units: U0 is declared once (or written as a literal), u_sat
/// enters as comp⁻¹(u_sat) − U0 and u_valve is built from
/// u_limited + U0, and the header states u0, y0 and the absolute limits.
/// At the operating point (r = y, the applied command comp(u0)) a block
/// just reset gives u_valve = comp(u0), and u0 itself without compensation.
#[test]
fn an_operating_point_makes_the_interface_absolute() {
    let k = fixtures::dense_stable(3, 6);
    let with_map = fixtures::operating_point();
    let without_map = PlantInterface::new(
        crate::actuator::DeadbandCompensation::default(),
        with_map.operating_point,
    );
    for plant in [with_map, without_map] {
        for o in option_matrix() {
            let code = generate_through(&k, &plant, &o).st_source;
            let body = st_body(&code);
            assert_eq!(
                body.matches("u_abs := u_limited + ").count(),
                body.matches("u_limited := LIMIT(").count()
            );
            // comp⁻¹ first (if any), then the deviation, once per call.
            let deviation = if plant.compensation.is_identity() {
                "u_sat_lin := u_sat - "
            } else {
                "u_sat_lin := u_sat_lin - "
            };
            assert_eq!(body.matches(deviation).count(), 1, "{}", option_tag(&o));
            assert!(code.contains("u0 = 0.0371"), "{code}");
            assert!(code.contains("y0 = 4.843"), "{code}");
            let limits = format!("{} and {} absolute", 0.0371 - 1.0, 0.0371 + 1.0);
            assert!(code.contains(&limits), "{limits}: {code}");
            if o.coefficients == CoefficientStorage::VarConstant {
                assert_eq!(code.matches("    U0 : ").count(), 1);
            }
        }
        // The reference at the operating point.
        let ir = ir::ControllerIr::build(&k, &plant, &CodegenOptions::default()).expect("valid");
        let mut block = reference::ReferenceController::<f32>::new(&ir).expect("REAL");
        let y0 = plant.operating_point.y as f32;
        let u0 = plant.operating_point.u as f32;
        let command = plant.compensation.constants_f32().apply(u0);
        let out = block.step(&reference::BlockInputs {
            r: y0,
            y: y0,
            u_sat: command,
            reset: true,
            enable: true,
        });
        assert_eq!(out.u, 0.0);
        assert_eq!(out.u_valve.to_bits(), command.to_bits());
        if plant.compensation.is_identity() {
            assert_eq!(out.u_valve.to_bits(), u0.to_bits());
        }
    }
}

/// The constants of the compensated code are the f32 constants of the
/// actuator module, printed so that they read back bit for bit.
#[test]
fn compensation_constants_are_the_actuator_modules_f32_values() {
    let plant = fixtures::valve_compensation();
    let expected = plant.compensation.constants_f32();
    let k = fixtures::dense_stable(2, 5);
    let code = generate_through(&k, &plant, &CodegenOptions::default()).st_source;
    let declared = |name: &str| -> f32 {
        let pattern = format!("    {name} : REAL := ");
        let start = code.find(&pattern).expect(name) + pattern.len();
        let end = start + code[start..].find(';').expect("end");
        code[start..end].parse().expect("a real literal")
    };
    for (name, value) in [
        ("COMP_D", expected.deadband),
        ("COMP_GAIN", expected.gain),
        ("COMP_RAMP", expected.ramp),
        ("COMP_SLOPE", expected.ramp_slope),
        ("COMP_INV_GAIN", expected.inverse_gain),
        ("COMP_INV_SLOPE", expected.inverse_ramp_slope),
        ("COMP_EDGE", expected.ramp_end_command),
    ] {
        assert_eq!(declared(name).to_bits(), value.to_bits(), "{name}");
    }
}

#[test]
fn the_strictness_check_catches_each_violation() {
    let good = generate_ok(&fixtures::dense_stable(2, 1), &CodegenOptions::default()).st_source;
    assert_eq!(check_strict_iec(&good, "FB_MuController"), Ok(()));
    let violations = [
        ("u := acc + D * e;", "u := acc + D * e; // note"),
        ("u := acc + D * e;", "u := acc + D ** e;"),
        ("u := acc + D * e;", "u := acc + D * e;;"),
        ("u := acc + D * e;", "u := acc + D * e + 1.0E-3;"),
        ("u := acc + D * e;", "u := acc + D * e + 2;"),
        ("u := acc + D * e;", "u := acc + D * e (* a (* b *) *);"),
        ("u := acc + D * e;", "u := acc + D * i;"),
        ("u := acc + D * e;", "u := acc + D * e + unknown;"),
        ("u := acc + D * e;", "u := acc + D * e + REAL#1E-3;"),
        ("u := acc + D * e;", "u := acc + D * e\n    x := x_next;"),
    ];
    for (from, to) in violations {
        let bad = good.replacen(from, to, 1);
        assert_ne!(bad, good);
        assert!(check_strict_iec(&bad, "FB_MuController").is_err(), "{to}");
    }
    let missing = good.replacen("END_IF;", "END_IF", 1);
    assert!(check_strict_iec(&missing, "FB_MuController").is_err());
}

#[test]
fn snapshots_low_order_full_matrix() {
    let cases = [
        ("dense2", fixtures::dense_stable(2, 31)),
        ("modal3", fixtures::modal(&[1, 2], 32)),
    ];
    for (name, k) in &cases {
        for o in option_matrix() {
            let code = generate_ok(k, &o);
            insta::assert_snapshot!(format!("{name}_{}", option_tag(&o)), code.st_source);
        }
    }
}

#[test]
fn snapshots_representative_order_8() {
    let dense = fixtures::dense_stable(8, 41);
    let modal = fixtures::modal(&[1, 2, 2, 1, 2], 42);
    let cases = [
        ("dense8_default", &dense, CodegenOptions::default()),
        (
            "modal8_lreal_unrolled_plccoder_literals_bumpless",
            &modal,
            CodegenOptions {
                element_type: ElementType::Lreal,
                loops: LoopStyle::Unrolled,
                interface: Interface::PlcCoder,
                coefficients: CoefficientStorage::Literals,
                reset: ResetMode::Bumpless,
                fb_name: "FB_Valve_Position".to_string(),
                file_stem: "valve".to_string(),
                plcopen_namespace: PlcopenNamespace::default(),
                prefilter: Default::default(),
            },
        ),
        (
            "modal8_real_loops_standard_bumpless",
            &modal,
            CodegenOptions {
                reset: ResetMode::Bumpless,
                ..CodegenOptions::default()
            },
        ),
        (
            "dense8_lreal_unrolled_varconstant_plccoder",
            &dense,
            CodegenOptions {
                element_type: ElementType::Lreal,
                loops: LoopStyle::Unrolled,
                interface: Interface::PlcCoder,
                ..CodegenOptions::default()
            },
        ),
    ];
    for (name, k, o) in cases {
        let code = generate_ok(k, &o);
        insta::assert_snapshot!(format!("{name}_st"), code.st_source);
    }
    // Through the valve's dead-band compensation: constants and literals.
    let compensated = [
        (
            "dense8_default_compensated",
            &dense,
            CodegenOptions::default(),
        ),
        (
            "modal8_lreal_unrolled_plccoder_literals_bumpless_compensated",
            &modal,
            CodegenOptions {
                element_type: ElementType::Lreal,
                loops: LoopStyle::Unrolled,
                interface: Interface::PlcCoder,
                coefficients: CoefficientStorage::Literals,
                reset: ResetMode::Bumpless,
                ..CodegenOptions::default()
            },
        ),
    ];
    for (name, k, o) in compensated {
        let code = generate_through(k, &fixtures::valve_compensation(), &o);
        insta::assert_snapshot!(format!("{name}_st"), code.st_source);
    }
    let xml_cases = [
        (
            "modal3_default_xml",
            fixtures::modal(&[1, 2], 32),
            CodegenOptions::default(),
        ),
        (
            "modal3_codesys_namespace_xml",
            fixtures::modal(&[1, 2], 32),
            CodegenOptions {
                plcopen_namespace: PlcopenNamespace::Tc6_0200,
                ..CodegenOptions::default()
            },
        ),
        (
            "dense2_unrolled_literals_plccoder_bumpless_xml",
            fixtures::dense_stable(2, 31),
            CodegenOptions {
                loops: LoopStyle::Unrolled,
                coefficients: CoefficientStorage::Literals,
                interface: Interface::PlcCoder,
                reset: ResetMode::Bumpless,
                ..CodegenOptions::default()
            },
        ),
    ];
    for (name, k, o) in xml_cases {
        insta::assert_snapshot!(name, generate_ok(&k, &o).plcopen_xml);
    }
}

/// Text of the element `path` (a chain of element names) in the XML,
/// unescaped; also checks that the document is well-formed.
fn xml_texts(xml: &str, path: &[&str]) -> Result<Vec<String>, String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut stack: Vec<String> = Vec::new();
    let mut found = Vec::new();
    let mut current: Option<String> = None;
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Start(e) => {
                stack.push(e.name().as_ref().to_string());
                if stack.ends_with(&path.iter().map(|s| s.to_string()).collect::<Vec<_>>()) {
                    current = Some(String::new());
                }
            }
            Event::End(e) => {
                let name = e.name().as_ref().to_string();
                if stack.pop().as_deref() != Some(name.as_str()) {
                    return Err(format!("mismatched end tag {name}"));
                }
                if let Some(raw) = current.take_if(|_| stack.len() + 1 >= path.len())
                    && name == path[path.len() - 1]
                {
                    let text = quick_xml::escape::unescape(&raw).map_err(|e| e.to_string())?;
                    found.push(text.into_owned());
                }
            }
            Event::Text(t) => {
                if let Some(raw) = current.as_mut() {
                    raw.push_str(&t);
                }
            }
            Event::GeneralRef(r) => {
                if let Some(raw) = current.as_mut() {
                    raw.push('&');
                    raw.push_str(&r);
                    raw.push(';');
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !stack.is_empty() {
        return Err(format!("unclosed elements {stack:?}"));
    }
    Ok(found)
}

/// The `name` attributes of `variable` elements, in order.
fn xml_variable_names(xml: &str) -> Vec<String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut names = Vec::new();
    while let Ok(event) = reader.read_event() {
        match event {
            Event::Start(e) if e.name().as_ref() == "variable" => {
                for a in e.attributes().flatten() {
                    if a.key.as_ref() == "name" {
                        names.push(a.value.to_string());
                    }
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    names
}

/// The names declared in the `.st` file's VAR sections, in order.
fn st_declared_names(st: &str) -> Vec<String> {
    let code = strip_comments(st).expect("valid comments");
    let mut names = Vec::new();
    let mut in_var = false;
    for line in code.lines().map(str::trim) {
        if line.starts_with("VAR") {
            in_var = true;
        } else if line == "END_VAR" {
            in_var = false;
        } else if in_var && let Some((name, _)) = line.split_once(" : ") {
            names.push(name.to_string());
        }
    }
    names
}

#[test]
fn xml_is_well_formed_and_carries_the_same_pou() {
    for (name, k) in controller_cases().into_iter().take(5) {
        for o in option_matrix() {
            let code = generate_ok(&k, &o);
            let tag = format!("{name} {}", option_tag(&o));
            let bodies = xml_texts(&code.plcopen_xml, &["body", "ST", "xhtml"])
                .unwrap_or_else(|e| panic!("{tag}: {e}"));
            assert_eq!(bodies.len(), 1, "{tag}");
            assert_eq!(bodies[0].trim(), st_body(&code.st_source), "{tag}");
            assert_eq!(
                xml_variable_names(&code.plcopen_xml),
                st_declared_names(&code.st_source),
                "{tag}"
            );
            assert!(
                code.plcopen_xml
                    .contains("<project xmlns=\"http://www.plcopen.org/xml/tc6_0201\">"),
                "{tag}"
            );
            let codesys = CodegenOptions {
                plcopen_namespace: PlcopenNamespace::Tc6_0200,
                ..o.clone()
            };
            let other = generate_ok(&k, &codesys).plcopen_xml;
            assert_eq!(
                other,
                code.plcopen_xml
                    .replacen("/xml/tc6_0201\"", "/xml/tc6_0200\"", 1),
                "{tag}: the namespace is the only difference"
            );
        }
    }
}

#[test]
fn xml_checker_rejects_malformed_documents() {
    assert!(xml_texts("<a><b>x</a></b>", &["b"]).is_err());
    assert!(xml_texts("<a><b>x</b>", &["b"]).is_err());
    assert_eq!(
        xml_texts("<a><b>1 &lt; 2 &amp;</b></a>", &["a", "b"]),
        Ok(vec!["1 < 2 &".to_string()])
    );
}

#[test]
fn output_is_deterministic() {
    for (_, k) in controller_cases().into_iter().take(3) {
        for o in option_matrix() {
            let first = generate_ok(&k, &o);
            let second = generate_ok(&k.clone(), &o.clone());
            assert_eq!(first, second);
        }
    }
}

#[test]
fn file_names_and_cost_follow_the_options() {
    let k = fixtures::dense_stable(8, 1);
    let o = CodegenOptions {
        file_stem: "valve_ctrl".to_string(),
        ..CodegenOptions::default()
    };
    let code = generate_ok(&k, &o);
    assert_eq!(code.st_file_name, "valve_ctrl.st");
    assert_eq!(code.xml_file_name, "valve_ctrl.xml");
    assert_eq!(code.cost.multiplies, 8 * 10 + 9);
    assert!(code.st_source.contains("89 multiplications"));
}

#[test]
fn invalid_metadata_and_names_are_rejected() {
    let k = fixtures::dense_stable(2, 1);
    let o = CodegenOptions::default();
    for (field, bad) in [
        (
            "source_description",
            GenerationMeta {
                source_description: "a *) b".into(),
                ..meta()
            },
        ),
        (
            "source_description",
            GenerationMeta {
                source_description: "two\nlines".into(),
                ..meta()
            },
        ),
        (
            "generator_version",
            GenerationMeta {
                generator_version: String::new(),
                ..meta()
            },
        ),
        (
            "config_hash",
            GenerationMeta {
                config_hash: "xyz".into(),
                ..meta()
            },
        ),
    ] {
        let err = generate(&k, &PlantInterface::default(), &o, &bad).expect_err(field);
        assert!(err.to_string().contains(field), "{err}");
    }
    for fb_name in ["x_next", "LIMIT", "2fast", "a__b"] {
        let o = CodegenOptions {
            fb_name: fb_name.to_string(),
            ..CodegenOptions::default()
        };
        let err = generate(&k, &PlantInterface::default(), &o, &meta()).expect_err(fb_name);
        assert!(err.to_string().contains("codegen.fb_name"), "{err}");
    }
    assert!(is_reserved("END_FUNCTION_BLOCK"));
}
