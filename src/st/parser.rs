//! Recursive-descent parser with Pratt expressions and error recovery.
//!
//! This file holds the parser's state, token access, diagnostics and
//! recovery; the grammar is in `decl` (compilation unit, types, POUs,
//! variable declarations), `stmt` (statements) and `expr` (expressions
//! and literals), each an `impl Parser` over the same state.
//!
//! Grammar: the ST subset of \[IEC13\] §7.3 (expressions §7.3.2, statements
//! §7.3.3) and the declarations of §6.5 and §6.6. Operator precedence and
//! associativity follow \[IEC13\] Table 71, from lowest to highest:
//!
//! ```text
//! OR < XOR < AND, & < =, <> < <, >, <=, >= < +, - < *, /, MOD < ** < unary -, +, NOT
//! ```
//!
//! Operators of equal precedence group left to right, including `**`
//! (`2 ** 3 ** 2` is `(2 ** 3) ** 2`) and unary minus binds tighter than
//! `**` (`-2 ** 2` is `(-2) ** 2`), as in the 3rd edition. (The 2nd
//! edition, Table 52, ranked `**` above negation; CODESYS follows it.)
//!
//! # Recovery
//! After an error the parser skips to the next `;` or block keyword and goes
//! on, reporting nothing more until it has resynchronized, so one mistake
//! gives one diagnostic. A missing `;` after a simple statement is an error
//! and the parser continues as if it were there; a missing `;` after
//! `END_IF`, `END_FOR`, … is only a warning (CODESYS accepts it, a strict
//! compiler rejects it).
//!
//! # Limits
//! Nesting (parentheses, unary operators, blocks) deeper than
//! [`MAX_NESTING`] and expression trees higher than [`MAX_HEIGHT`] (a sum
//! of 500 terms is a tree of height 500) are rejected with ST0204, so
//! neither this parser nor the later passes, which recurse over the tree,
//! can overflow the stack. Measured at opt-level 1, the parser needs about
//! 2.3 KiB of stack per nesting level and the checker 1.1 KiB per level of
//! expression height: at the limits well under the 2 MiB of a test thread.
//!
//! # References
//! - \[IEC13\] IEC 61131-3:2013, 3rd ed.
//!
//! [IEC13]: #references

use super::ast::*;
use super::diagnostics::{Diagnostic, Span, codes};
use super::lexer::{Token, TokenKind as T, lex};

mod decl;
mod expr;
mod stmt;

pub(crate) use expr::{parse_based, parse_decimal};

/// The deepest nesting of blocks, parentheses and unary operators that the
/// parser accepts.
pub const MAX_NESTING: u32 = 128;

/// The highest expression tree that the parser accepts.
pub const MAX_HEIGHT: u32 = 512;

/// Parses a compilation unit, recovering from errors.
pub fn parse(source: &str) -> (CompilationUnit, Vec<Diagnostic>) {
    let (tokens, mut diagnostics) = lex(source);
    let lexical_errors = diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.span.start)
        .collect();
    let mut parser = Parser {
        source,
        tokens,
        lexical_errors,
        pos: 0,
        diagnostics: Vec::new(),
        depth: 0,
        recovering: false,
        too_deep_reported: false,
    };
    let unit = parser.compilation_unit();
    diagnostics.append(&mut parser.diagnostics);
    diagnostics.sort_by_key(|d| d.span.start);
    (unit, diagnostics)
}

struct Parser<'s> {
    source: &'s str,
    tokens: Vec<Token>,
    /// Where the lexer reported errors (sorted): a syntax error right after
    /// one is its consequence and is not reported again.
    lexical_errors: Vec<usize>,
    pos: usize,
    diagnostics: Vec<Diagnostic>,
    /// Current recursion depth.
    depth: u32,
    /// An error was reported and the parser has not resynchronized yet.
    recovering: bool,
    too_deep_reported: bool,
}

/// An expression and the height of its tree.
type WithHeight = (Expr, u32);

/// Tokens at which statement-level recovery stops.
fn is_block_keyword(kind: T) -> bool {
    matches!(
        kind,
        T::EndIf
            | T::Elsif
            | T::Else
            | T::EndCase
            | T::EndFor
            | T::EndWhile
            | T::Until
            | T::EndRepeat
            | T::EndProgram
            | T::EndFunction
            | T::EndFunctionBlock
            | T::Program
            | T::Function
            | T::FunctionBlock
            | T::Type
            | T::EndType
            | T::Var
            | T::VarInput
            | T::VarOutput
            | T::VarInOut
            | T::VarTemp
            | T::VarGlobal
            | T::VarExternal
            | T::EndVar
            | T::Eof
    )
}

fn starts_statement(kind: T) -> bool {
    matches!(
        kind,
        T::Ident
            | T::If
            | T::Case
            | T::For
            | T::While
            | T::Repeat
            | T::Exit
            | T::Continue
            | T::Return
    )
}

fn is_pou_start(kind: T) -> bool {
    matches!(kind, T::Program | T::Function | T::FunctionBlock | T::Type)
}

impl<'s> Parser<'s> {
    // ----- token access -------------------------------------------------

    fn peek(&self) -> Token {
        self.peek_at(0)
    }

    fn peek_at(&self, ahead: usize) -> Token {
        self.tokens
            .get(self.pos + ahead)
            .or_else(|| self.tokens.last())
            .copied()
            .unwrap_or(Token {
                kind: T::Eof,
                span: Span::default(),
            })
    }

    fn kind(&self) -> T {
        self.peek().kind
    }

    fn at(&self, kind: T) -> bool {
        self.kind() == kind
    }

    fn bump(&mut self) -> Token {
        let token = self.peek();
        if self.pos < self.tokens.len().saturating_sub(1) {
            self.pos += 1;
        }
        token
    }

    fn eat(&mut self, kind: T) -> Option<Token> {
        if self.at(kind) {
            Some(self.bump())
        } else {
            None
        }
    }

    fn text(&self, token: Token) -> &'s str {
        self.source
            .get(token.span.start..token.span.end)
            .unwrap_or("")
    }

    /// The span of the previous token (the current one at the start).
    fn prev_span(&self) -> Span {
        self.pos
            .checked_sub(1)
            .and_then(|p| self.tokens.get(p))
            .map_or(self.peek().span, |t| t.span)
    }

    /// A zero-width span just after the previous token.
    fn after_prev(&self) -> Span {
        let prev = self.prev_span();
        let width = self
            .source
            .get(prev.start..prev.end)
            .map_or(0, |s| s.chars().count());
        Span {
            start: prev.end,
            end: prev.end,
            line: prev.line,
            column: prev
                .column
                .saturating_add(u32::try_from(width).unwrap_or(0)),
        }
    }

    // ----- diagnostics --------------------------------------------------

    /// Reports an error unless the parser is already recovering from one
    /// or a lexical error between the previous and the current token
    /// explains it.
    fn error(&mut self, diagnostic: Diagnostic) {
        if !self.recovering && !self.lexical_error_before_cursor() {
            self.diagnostics.push(diagnostic);
        }
        self.recovering = true;
    }

    fn lexical_error_before_cursor(&self) -> bool {
        let from = if self.pos == 0 {
            0
        } else {
            self.prev_span().end
        };
        let to = self.peek().span.start;
        let first = self.lexical_errors.partition_point(|&e| e < from);
        self.lexical_errors.get(first).is_some_and(|&e| e <= to)
    }

    fn unexpected(&mut self, expected: &str) {
        let token = self.peek();
        let found = token.kind.describe();
        self.error(Diagnostic::error(
            codes::UNEXPECTED_TOKEN,
            token.span,
            format!("expected {expected}, found {found}"),
        ));
    }

    fn expect(&mut self, kind: T) -> Option<Token> {
        if let Some(t) = self.eat(kind) {
            return Some(t);
        }
        self.unexpected(kind.describe());
        None
    }

    /// Expects the `;` that ends a statement or declaration.
    fn expect_semicolon(&mut self, after_block: bool) {
        if self.eat(T::Semicolon).is_some() {
            return;
        }
        if self.recovering {
            return;
        }
        let span = self.after_prev();
        if after_block {
            self.diagnostics.push(
                Diagnostic::warning(
                    codes::MISSING_SEMICOLON,
                    span,
                    format!(
                        "expected `;` after {}",
                        self.prev_token_kind().describe()
                    ),
                )
                .with_note(
                    "IEC 61131-3 ends every statement with `;`; CODESYS accepts this, a strict compiler does not",
                ),
            );
        } else {
            self.error(Diagnostic::error(
                codes::MISSING_SEMICOLON,
                span,
                "expected `;` after the statement",
            ));
            // Go on as if the `;` were there when the next statement starts.
            if starts_statement(self.kind()) || is_block_keyword(self.kind()) {
                self.recovering = false;
            }
        }
    }

    fn prev_token_kind(&self) -> T {
        self.pos
            .checked_sub(1)
            .and_then(|p| self.tokens.get(p))
            .map_or(T::Eof, |t| t.kind)
    }

    /// Skips to just after the next `;`, or to a block keyword, and ends
    /// recovery.
    fn synchronize(&mut self) {
        if self.recovering {
            while !is_block_keyword(self.kind()) {
                if self.bump().kind == T::Semicolon {
                    break;
                }
            }
        }
        self.recovering = false;
    }

    /// Enters one level of nesting; false (and a diagnostic) past the limit.
    fn enter(&mut self) -> bool {
        if self.depth >= MAX_NESTING {
            self.report_too_deep(self.peek().span);
            return false;
        }
        self.depth += 1;
        true
    }

    fn leave(&mut self) {
        self.depth = self.depth.saturating_sub(1);
    }

    fn report_too_deep(&mut self, span: Span) {
        self.report_too_big(
            span,
            format!("nested deeper than {MAX_NESTING} levels"),
            "split the statement or expression into smaller ones",
        );
    }

    fn report_too_high(&mut self, span: Span) {
        self.report_too_big(
            span,
            format!("expression tree higher than {MAX_HEIGHT} operators"),
            "split the expression into partial sums in temporary variables",
        );
    }

    fn report_too_big(&mut self, span: Span, message: String, note: &str) {
        if !self.too_deep_reported {
            self.too_deep_reported = true;
            self.recovering = false;
            self.error(Diagnostic::error(codes::TOO_DEEP, span, message).with_note(note));
        }
        self.recovering = true;
    }

    /// Reports a missing end keyword at the cursor.
    fn missing_end(&mut self, end: T, opened: &str, at: Span) {
        self.error(
            Diagnostic::error(
                codes::MISSING_END,
                self.peek().span,
                format!(
                    "expected {}, found {}",
                    end.describe(),
                    self.kind().describe()
                ),
            )
            .with_note(format!("to close the {opened} at {at}")),
        );
    }
}

#[cfg(test)]
mod tests;
