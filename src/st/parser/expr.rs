//! Expressions (\[IEC13\] §7.3.2): Pratt parsing with the binding powers
//! of Table 71 (module docs of [`parser`](super)), unary operators,
//! postfix indexing, member access and calls, primaries and literals, with
//! the height of every tree tracked against [`MAX_HEIGHT`](super::MAX_HEIGHT).
//! Also the values of integer literals (§6.3.2, Table 5), which the checker
//! reads again when it types a literal.
//!
//! [IEC13]: super#references

use super::{MAX_HEIGHT, Parser, WithHeight};
use crate::st::ast::*;
use crate::st::diagnostics::{Diagnostic, Span, codes};
use crate::st::lexer::TokenKind as T;

impl<'s> Parser<'s> {
    pub(super) fn expr(&mut self) -> Option<Expr> {
        self.expr_bp(0).map(|(e, _)| e)
    }

    pub(super) fn infix(kind: T) -> Option<(BinaryOp, u8)> {
        Some(match kind {
            T::Or => (BinaryOp::Or, 1),
            T::Xor => (BinaryOp::Xor, 2),
            T::And | T::Ampersand => (BinaryOp::And, 3),
            T::Eq => (BinaryOp::Eq, 4),
            T::Ne => (BinaryOp::Ne, 4),
            T::Lt => (BinaryOp::Lt, 5),
            T::Gt => (BinaryOp::Gt, 5),
            T::Le => (BinaryOp::Le, 5),
            T::Ge => (BinaryOp::Ge, 5),
            T::Plus => (BinaryOp::Add, 6),
            T::Minus => (BinaryOp::Sub, 6),
            T::Star => (BinaryOp::Mul, 7),
            T::Slash => (BinaryOp::Div, 7),
            T::Mod => (BinaryOp::Mod, 7),
            T::Power => (BinaryOp::Power, 8),
            _ => return None,
        })
    }

    /// Pratt loop: operators binding at least as tight as `min_bp`, all
    /// left-associative (\[IEC13\] §7.3.2: equal precedence left to right).
    pub(super) fn expr_bp(&mut self, min_bp: u8) -> Option<WithHeight> {
        if !self.enter() {
            return None;
        }
        let result = self.expr_bp_inner(min_bp);
        self.leave();
        result
    }

    pub(super) fn expr_bp_inner(&mut self, min_bp: u8) -> Option<WithHeight> {
        let (mut lhs, mut height) = self.unary()?;
        while let Some((op, bp)) = Self::infix(self.kind()) {
            if bp < min_bp {
                break;
            }
            self.bump();
            let (rhs, rh) = self.expr_bp(bp + 1)?;
            height = height.max(rh) + 1;
            if height > MAX_HEIGHT {
                self.report_too_high(rhs.span());
                return None;
            }
            let span = lhs.span().to(rhs.span());
            lhs = Expr::Binary {
                op,
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
                span,
            };
        }
        Some((lhs, height))
    }

    pub(super) fn unary(&mut self) -> Option<WithHeight> {
        let op = match self.kind() {
            T::Minus => UnaryOp::Neg,
            T::Plus => UnaryOp::Plus,
            T::Not => UnaryOp::Not,
            _ => return self.postfix(),
        };
        let token = self.bump();
        if !self.enter() {
            return None;
        }
        let operand = self.unary();
        self.leave();
        let (operand, height) = operand?;
        let span = token.span.to(operand.span());
        Some((
            Expr::Unary {
                op,
                operand: Box::new(operand),
                span,
            },
            height + 1,
        ))
    }

    /// A primary followed by `.member`, `[indices]` and `(arguments)`.
    pub(super) fn postfix(&mut self) -> Option<WithHeight> {
        let (mut expr, mut height) = self.primary()?;
        loop {
            match self.kind() {
                T::Dot => {
                    self.bump();
                    let member = self.ident("a member name after `.`")?;
                    let span = expr.span().to(member.span);
                    expr = Expr::Member {
                        base: Box::new(expr),
                        member,
                        span,
                    };
                }
                T::LBracket => {
                    self.bump();
                    if !self.enter() {
                        return None;
                    }
                    let indices = self.expr_list(T::RBracket);
                    self.leave();
                    let (indices, h) = indices?;
                    height = height.max(h);
                    let close = self.expect(T::RBracket)?;
                    let span = expr.span().to(close.span);
                    expr = Expr::Index {
                        base: Box::new(expr),
                        indices,
                        span,
                    };
                }
                T::LParen if matches!(expr, Expr::Name(_) | Expr::Member { .. }) => {
                    self.bump();
                    if !self.enter() {
                        return None;
                    }
                    let args = self.arguments();
                    self.leave();
                    let (args, h) = args?;
                    height = height.max(h);
                    let close = self.expect(T::RParen)?;
                    let span = expr.span().to(close.span);
                    expr = Expr::Call(Box::new(Call {
                        callee: expr,
                        args,
                        span,
                    }));
                }
                _ => break,
            }
            height += 1;
            if height > MAX_HEIGHT {
                self.report_too_high(expr.span());
                return None;
            }
        }
        Some((expr, height))
    }

    pub(super) fn expr_list(&mut self, close: T) -> Option<(Vec<Expr>, u32)> {
        let mut items = Vec::new();
        let mut height = 0;
        if self.at(close) {
            return Some((items, 0));
        }
        loop {
            let (e, h) = self.expr_bp(0)?;
            height = height.max(h);
            items.push(e);
            if self.eat(T::Comma).is_none() {
                break;
            }
        }
        Some((items, height))
    }

    pub(super) fn arguments(&mut self) -> Option<(Vec<Arg>, u32)> {
        let mut args = Vec::new();
        let mut height = 0;
        if self.at(T::RParen) {
            return Some((args, 0));
        }
        loop {
            let formal = self.at(T::Ident) && matches!(self.peek_at(1).kind, T::Assign | T::Arrow);
            let arg = if formal {
                let name = self.ident("a parameter name")?;
                let arrow = self.bump().kind == T::Arrow;
                let (value, h) = self.expr_bp(0)?;
                height = height.max(h);
                if arrow {
                    Arg::Output(name, value)
                } else {
                    Arg::Input(name, value)
                }
            } else {
                let (value, h) = self.expr_bp(0)?;
                height = height.max(h);
                Arg::Positional(value)
            };
            args.push(arg);
            if self.eat(T::Comma).is_none() {
                break;
            }
        }
        Some((args, height))
    }

    pub(super) fn primary(&mut self) -> Option<WithHeight> {
        let token = self.peek();
        let text = self.text(token);
        let expr = match token.kind {
            T::Integer => {
                self.bump();
                let value = match parse_decimal(text) {
                    Some(v) => v,
                    None => {
                        self.number_error(
                            token.span,
                            "integer literal is too large (over 64 bits)",
                        );
                        0
                    }
                };
                Expr::Integer {
                    value,
                    span: token.span,
                }
            }
            T::BasedInteger => {
                self.bump();
                let value = match parse_based(text) {
                    Ok(v) => v,
                    Err(message) => {
                        self.number_error(token.span, message);
                        0
                    }
                };
                Expr::Integer {
                    value,
                    span: token.span,
                }
            }
            T::Real => {
                self.bump();
                Expr::Real {
                    text: text.replace('_', ""),
                    span: token.span,
                }
            }
            T::TypedLiteral => {
                self.bump();
                let (prefix, body) = text.split_once('#').unwrap_or((text, ""));
                let prefix_len = prefix.len();
                Expr::Typed {
                    prefix: Ident {
                        name: prefix.to_string(),
                        span: Span {
                            end: token.span.start + prefix_len,
                            ..token.span
                        },
                    },
                    body: body.to_string(),
                    span: token.span,
                }
            }
            T::True | T::False => {
                self.bump();
                Expr::Bool {
                    value: token.kind == T::True,
                    span: token.span,
                }
            }
            T::Ident => {
                self.bump();
                Expr::Name(Ident {
                    name: text.to_string(),
                    span: token.span,
                })
            }
            // `MOD(a, b)`: the functional form of the operator.
            T::Mod if self.peek_at(1).kind == T::LParen => {
                self.bump();
                Expr::Name(Ident {
                    name: text.to_string(),
                    span: token.span,
                })
            }
            T::LParen => {
                self.bump();
                let (inner, height) = self.expr_bp(0)?;
                let close = self.expect(T::RParen)?;
                return Some((
                    Expr::Paren {
                        inner: Box::new(inner),
                        span: token.span.to(close.span),
                    },
                    height + 1,
                ));
            }
            _ => {
                self.unexpected("an expression");
                return None;
            }
        };
        Some((expr, 1))
    }

    pub(super) fn number_error(&mut self, span: Span, message: &str) {
        // Not a syntax error: report without entering recovery.
        self.diagnostics
            .push(Diagnostic::error(codes::BAD_NUMBER, span, message));
    }
}

/// `1_000` → 1000; `None` past `u64::MAX`.
pub(crate) fn parse_decimal(text: &str) -> Option<u64> {
    let mut value: u64 = 0;
    for c in text.chars().filter(|&c| c != '_') {
        let digit = c.to_digit(10)?;
        value = value.checked_mul(10)?.checked_add(u64::from(digit))?;
    }
    Some(value)
}

/// `16#FF`, `8#17`, `2#1010` (\[IEC13\] §6.3.2, Table 5).
pub(crate) fn parse_based(text: &str) -> Result<u64, &'static str> {
    let (base, digits) = text.split_once('#').ok_or("malformed based literal")?;
    let base = match base {
        "2" => 2,
        "8" => 8,
        "16" => 16,
        _ => return Err("the base of an integer literal must be 2, 8 or 16"),
    };
    let mut value: u64 = 0;
    let mut any = false;
    for c in digits.chars().filter(|&c| c != '_') {
        let digit = c.to_digit(base).ok_or(match base {
            2 => "binary literals have only the digits 0 and 1",
            8 => "octal literals have only the digits 0 to 7",
            _ => "hexadecimal literals have only the digits 0-9 and A-F",
        })?;
        value = value
            .checked_mul(u64::from(base))
            .and_then(|v| v.checked_add(u64::from(digit)))
            .ok_or("integer literal is too large (over 64 bits)")?;
        any = true;
    }
    if !any {
        return Err("based literal without digits");
    }
    Ok(value)
}
