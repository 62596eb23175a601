//! Tests of the parser: precedence against \[IEC13\] Table 71, every
//! statement and declaration form, recovery (one diagnostic per mistake)
//! and the nesting limit.
//!
//! [IEC13]: super#references

use super::*;

fn body_of(src: &str) -> (Vec<Stmt>, Vec<Diagnostic>) {
    let wrapped = format!("PROGRAM p\n{src}\nEND_PROGRAM\n");
    let (unit, diags) = parse(&wrapped);
    let body = unit
        .pous
        .into_iter()
        .next()
        .map(|p| p.body)
        .unwrap_or_default();
    (body, diags)
}

/// Renders an expression fully parenthesized, to check grouping.
fn show(e: &Expr) -> String {
    match e {
        Expr::Integer { value, .. } => value.to_string(),
        Expr::Real { text, .. } => text.clone(),
        Expr::Bool { value, .. } => value.to_string(),
        Expr::Typed { prefix, body, .. } => format!("{}#{}", prefix.name, body),
        Expr::Name(id) => id.name.clone(),
        Expr::Member { base, member, .. } => format!("{}.{}", show(base), member.name),
        Expr::Index { base, indices, .. } => format!(
            "{}[{}]",
            show(base),
            indices.iter().map(show).collect::<Vec<_>>().join(",")
        ),
        Expr::Unary { op, operand, .. } => {
            let o = match op {
                UnaryOp::Neg => "-",
                UnaryOp::Plus => "+",
                UnaryOp::Not => "NOT ",
            };
            format!("({o}{})", show(operand))
        }
        Expr::Binary { op, lhs, rhs, .. } => {
            format!("({} {} {})", show(lhs), op.symbol(), show(rhs))
        }
        Expr::Call(call) => format!("{}(..)", show(&call.callee)),
        Expr::Paren { inner, .. } => show(inner),
        Expr::Error(_) => "<error>".to_string(),
    }
}

fn grouping(expr: &str) -> String {
    let (body, diags) = body_of(&format!("x := {expr};"));
    assert!(diags.is_empty(), "{diags:?}");
    match body.first() {
        Some(Stmt::Assign { value, .. }) => show(value),
        other => panic!("not an assignment: {other:?}"),
    }
}

#[test]
fn precedence_follows_iec_table_71() {
    assert_eq!(grouping("a + b * c"), "(a + (b * c))");
    assert_eq!(grouping("a - b - c"), "((a - b) - c)");
    assert_eq!(grouping("a ** b ** c"), "((a ** b) ** c)");
    assert_eq!(grouping("-a ** b"), "((-a) ** b)");
    assert_eq!(grouping("a * b ** c"), "(a * (b ** c))");
    assert_eq!(grouping("a MOD b + c"), "((a MOD b) + c)");
    assert_eq!(grouping("a < b = c > d"), "((a < b) = (c > d))");
    assert_eq!(
        grouping("a OR b XOR c AND d = e"),
        "(a OR (b XOR (c AND (d = e))))"
    );
    assert_eq!(grouping("NOT a & b"), "((NOT a) AND b)");
    assert_eq!(grouping("(a + b) * c"), "((a + b) * c)");
    assert_eq!(grouping("m[i, j + 1].q"), "m[i,(j + 1)].q");
}

#[test]
fn statements_of_every_kind_parse_without_diagnostics() {
    let (body, diags) = body_of(
        "IF a THEN x := 1; ELSIF b THEN x := 2; ELSE x := 3; END_IF;
         CASE k OF 1, 2..4: x := 1; -5: x := 2; c: x := 3; ELSE x := 4; END_CASE;
         FOR i := 10 TO 1 BY -1 DO EXIT; END_FOR;
         WHILE a DO CONTINUE; END_WHILE;
         REPEAT x := x + 1; UNTIL x > 3 END_REPEAT;
         fb(a := 1, q => y); f(1, 2); RETURN;",
    );
    assert!(diags.is_empty(), "{diags:?}");
    assert_eq!(body.len(), 8);
    match &body[1] {
        Stmt::Case {
            arms, else_body, ..
        } => {
            assert_eq!(arms.len(), 3);
            assert_eq!(arms[0].labels.len(), 2);
            assert!(else_body.is_some());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn declarations_with_arrays_and_initializers() {
    let src = "TYPE Vec : ARRAY[-2..2] OF REAL; END_TYPE
        FUNCTION_BLOCK fb
        VAR_INPUT a, b : REAL := 1.5; END_VAR
        VAR CONSTANT m : ARRAY[1..2, 0..1] OF INT := [1, 2, 2(0)]; END_VAR
        END_FUNCTION_BLOCK
        FUNCTION f : LREAL VAR_INPUT x : LREAL; END_VAR f := x; END_FUNCTION";
    let (unit, diags) = parse(src);
    assert!(diags.is_empty(), "{diags:?}");
    assert_eq!(unit.types.len(), 1);
    assert_eq!(unit.pous.len(), 2);
    let fb = &unit.pous[0];
    assert_eq!(fb.var_blocks[0].decls[0].names.len(), 2);
    assert!(fb.var_blocks[1].constant);
    match &fb.var_blocks[1].decls[0].init {
        Some(Initializer::Array { items, .. }) => {
            assert_eq!(items.len(), 3);
            assert!(matches!(items[2], ArrayInitItem::Repeat { .. }));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_semicolon_is_one_error_and_parsing_goes_on() {
    let (body, diags) = body_of("x := 1\ny := 2;");
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(diags[0].code, codes::MISSING_SEMICOLON);
    assert_eq!((diags[0].span.line, diags[0].span.column), (2, 7));
    assert_eq!(body.len(), 2);
}

#[test]
fn a_missing_end_if_is_reported_at_the_closing_keyword() {
    let (_, diags) = body_of("IF a THEN\n  x := 1;\n");
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(diags[0].code, codes::MISSING_END);
    assert!(diags[0].message.contains("END_IF"));
}

#[test]
fn deep_nesting_gives_one_diagnostic_not_a_stack_overflow() {
    let deep = "(".repeat(100_000);
    let (_, diags) = body_of(&format!("x := {deep}1;"));
    assert!(diags.iter().any(|d| d.code == codes::TOO_DEEP));
    assert!(diags.len() <= 3, "{diags:?}");
    let long = vec!["1"; 100_000].join(" + ");
    let (_, diags) = body_of(&format!("x := {long};"));
    assert!(diags.iter().any(|d| d.code == codes::TOO_DEEP));
    let nots = "NOT ".repeat(100_000);
    let (_, diags) = body_of(&format!("x := {nots} a;"));
    assert!(diags.iter().any(|d| d.code == codes::TOO_DEEP));
    let ifs = "IF a THEN ".repeat(50_000);
    let (_, diags) = body_of(&ifs);
    assert!(diags.iter().any(|d| d.code == codes::TOO_DEEP));
}

#[test]
fn based_literals_are_checked() {
    assert_eq!(parse_based("16#FF"), Ok(255));
    assert_eq!(parse_based("2#1010_1010"), Ok(170));
    assert_eq!(parse_based("8#17"), Ok(15));
    assert!(parse_based("3#1").is_err());
    assert!(parse_based("2#102").is_err());
    assert!(parse_based("16#1_0000_0000_0000_0000").is_err());
    assert_eq!(parse_decimal("1_000"), Some(1000));
    assert_eq!(parse_decimal("18446744073709551616"), None);
}
