//! Statements (\[IEC13\] §7.3.3): assignments and calls, `IF`, `CASE`,
//! `FOR`, `WHILE`, `REPEAT`, `EXIT`, `CONTINUE`, `RETURN`, with the block
//! ends checked against their openings and recovery at the next `;` or block
//! keyword (module docs of [`parser`](super)).
//!
//! [IEC13]: super#references

use super::{Parser, is_block_keyword};
use crate::st::ast::*;
use crate::st::diagnostics::{Diagnostic, codes};
use crate::st::lexer::{Token, TokenKind as T};

impl<'s> Parser<'s> {
    /// Statements up to (not including) a block keyword or a point where
    /// `stop` holds.
    pub(super) fn statements(&mut self, stop: impl Fn(&Self) -> bool) -> Vec<Stmt> {
        let mut out = Vec::new();
        if !self.enter() {
            // Too deep: skip the whole block.
            while !stop(self) && !self.at(T::Eof) {
                self.bump();
            }
            return out;
        }
        while !stop(self) && !is_block_keyword(self.kind()) {
            let before = self.pos;
            if let Some(stmt) = self.statement() {
                out.push(stmt);
            }
            self.synchronize();
            if self.pos == before {
                // Nothing consumed: skip one token so that the loop ends.
                self.unexpected("a statement");
                self.bump();
                self.recovering = false;
            }
        }
        self.leave();
        out
    }

    pub(super) fn statement(&mut self) -> Option<Stmt> {
        let token = self.peek();
        match token.kind {
            T::Semicolon => {
                self.bump();
                self.diagnostics.push(
                    Diagnostic::warning(codes::EMPTY_STATEMENT, token.span, "empty statement")
                        .with_note("`;;` is rejected by a strict compiler; remove the extra `;`"),
                );
                Some(Stmt::Empty(token.span))
            }
            T::If => self.if_statement(),
            T::Case => self.case_statement(),
            T::For => self.for_statement(),
            T::While => self.while_statement(),
            T::Repeat => self.repeat_statement(),
            T::Exit | T::Continue | T::Return => {
                self.bump();
                self.expect_semicolon(false);
                Some(match token.kind {
                    T::Exit => Stmt::Exit(token.span),
                    T::Continue => Stmt::Continue(token.span),
                    _ => Stmt::Return(token.span),
                })
            }
            T::Ident => self.assign_or_call(),
            _ => {
                self.unexpected("a statement");
                None
            }
        }
    }

    pub(super) fn assign_or_call(&mut self) -> Option<Stmt> {
        let (target, _) = self.postfix()?;
        if self.eat(T::Assign).is_some() {
            let value = self.expr()?;
            let span = target.span().to(value.span());
            self.expect_semicolon(false);
            return Some(Stmt::Assign {
                target,
                value,
                span,
            });
        }
        if let Expr::Call(call) = target {
            self.expect_semicolon(false);
            return Some(Stmt::Call(*call));
        }
        if self.at(T::Eq) {
            self.error(
                Diagnostic::error(
                    codes::UNEXPECTED_TOKEN,
                    self.peek().span,
                    "expected `:=`, found `=`",
                )
                .with_note("assignment is `:=`; `=` compares"),
            );
            return None;
        }
        self.unexpected("`:=` or `(`");
        None
    }

    pub(super) fn block_end(&mut self, end: T, open: Token) {
        if self.eat(end).is_some() {
            self.expect_semicolon(true);
            return;
        }
        self.recovering = false;
        self.missing_end(end, open.kind.describe(), open.span);
        // Do not skip: the token may close an enclosing block.
        self.recovering = false;
    }

    pub(super) fn if_statement(&mut self) -> Option<Stmt> {
        let open = self.bump();
        let mut branches = Vec::new();
        let mut else_body = None;
        let cond = self.expr();
        let then = self.expect(T::Then);
        if cond.is_none() || then.is_none() {
            // Skip the rest of the condition; the body is still parsed.
            while !matches!(self.kind(), T::Then | T::Semicolon) && !is_block_keyword(self.kind()) {
                self.bump();
            }
            self.eat(T::Then);
            self.recovering = false;
        }
        let body = self.statements(|p| matches!(p.kind(), T::Elsif | T::Else | T::EndIf));
        branches.push((cond.unwrap_or(Expr::Error(open.span)), body));
        loop {
            if let Some(elsif) = self.eat(T::Elsif) {
                let cond = self.expr().unwrap_or(Expr::Error(elsif.span));
                if self.expect(T::Then).is_none() {
                    self.synchronize();
                }
                let body = self.statements(|p| matches!(p.kind(), T::Elsif | T::Else | T::EndIf));
                branches.push((cond, body));
            } else if self.eat(T::Else).is_some() {
                else_body = Some(self.statements(|p| p.at(T::EndIf)));
                break;
            } else {
                break;
            }
        }
        let span = open.span.to(self.peek().span);
        self.block_end(T::EndIf, open);
        Some(Stmt::If {
            branches,
            else_body,
            span,
        })
    }

    /// Whether the cursor is at the start of a CASE label list (and not at a
    /// statement of the current arm).
    pub(super) fn at_case_label(&self) -> bool {
        match self.kind() {
            T::Integer | T::BasedInteger | T::TypedLiteral | T::Minus | T::Plus => true,
            T::Ident => matches!(self.peek_at(1).kind, T::Colon | T::Comma | T::DotDot),
            _ => false,
        }
    }

    pub(super) fn case_statement(&mut self) -> Option<Stmt> {
        let open = self.bump();
        let selector = self.expr().unwrap_or(Expr::Error(open.span));
        if self.expect(T::Of).is_none() {
            self.synchronize();
        }
        let mut arms = Vec::new();
        let mut else_body = None;
        loop {
            if self.eat(T::Else).is_some() {
                else_body = Some(self.statements(|p| p.at(T::EndCase)));
                break;
            }
            if !self.at_case_label() {
                break;
            }
            let mut labels = Vec::new();
            let ok = loop {
                let Some(lo) = self.expr() else {
                    break false;
                };
                if self.eat(T::DotDot).is_some() {
                    let Some(hi) = self.expr() else {
                        break false;
                    };
                    labels.push(CaseLabel::Range(lo, hi));
                } else {
                    labels.push(CaseLabel::Value(lo));
                }
                if self.eat(T::Comma).is_none() {
                    break true;
                }
            };
            if !ok || self.expect(T::Colon).is_none() {
                self.synchronize();
                continue;
            }
            let body = self.statements(Self::at_case_label);
            arms.push(CaseArm { labels, body });
        }
        if !self.at(T::EndCase) && !is_block_keyword(self.kind()) {
            self.unexpected("a CASE label, `ELSE` or `END_CASE`");
            while !is_block_keyword(self.kind()) {
                self.bump();
            }
        }
        let span = open.span.to(self.peek().span);
        self.block_end(T::EndCase, open);
        Some(Stmt::Case {
            selector,
            arms,
            else_body,
            span,
        })
    }

    pub(super) fn for_statement(&mut self) -> Option<Stmt> {
        let open = self.bump();
        let header = (|| {
            let var = self.ident("the FOR control variable")?;
            self.expect(T::Assign)?;
            let from = self.expr()?;
            self.expect(T::To)?;
            let to = self.expr()?;
            let by = if self.eat(T::By).is_some() {
                Some(self.expr()?)
            } else {
                None
            };
            self.expect(T::Do)?;
            Some((var, from, to, by))
        })();
        if header.is_none() {
            while !matches!(self.kind(), T::Do | T::Semicolon) && !is_block_keyword(self.kind()) {
                self.bump();
            }
            self.eat(T::Do);
            self.recovering = false;
        }
        let body = self.statements(|p| p.at(T::EndFor));
        let span = open.span.to(self.peek().span);
        self.block_end(T::EndFor, open);
        let (var, from, to, by) = header?;
        Some(Stmt::For {
            var,
            from,
            to,
            by,
            body,
            span,
        })
    }

    pub(super) fn while_statement(&mut self) -> Option<Stmt> {
        let open = self.bump();
        let cond = self.expr();
        if cond.is_none() || self.expect(T::Do).is_none() {
            while !matches!(self.kind(), T::Do | T::Semicolon) && !is_block_keyword(self.kind()) {
                self.bump();
            }
            self.eat(T::Do);
            self.recovering = false;
        }
        let body = self.statements(|p| p.at(T::EndWhile));
        let span = open.span.to(self.peek().span);
        self.block_end(T::EndWhile, open);
        Some(Stmt::While {
            cond: cond.unwrap_or(Expr::Error(open.span)),
            body,
            span,
        })
    }

    pub(super) fn repeat_statement(&mut self) -> Option<Stmt> {
        let open = self.bump();
        let body = self.statements(|p| p.at(T::Until));
        let until = if self.eat(T::Until).is_some() {
            self.expr()
        } else {
            self.unexpected("`UNTIL`");
            None
        };
        self.recovering = false;
        let span = open.span.to(self.peek().span);
        self.block_end(T::EndRepeat, open);
        Some(Stmt::Repeat {
            body,
            until: until.unwrap_or(Expr::Error(open.span)),
            span,
        })
    }
}
