//! Declarations: the compilation unit, `TYPE` blocks (enumerations,
//! structures, subranges, aliases), POUs (`PROGRAM`, `FUNCTION`,
//! `FUNCTION_BLOCK`), `VAR` sections and their declarations, type
//! references and initializers (\[IEC13\] §6.4 data types, §6.5 variables,
//! §6.6 POUs). Produces the declaration nodes of the AST; the bodies go to
//! [`statements`](super::stmt).
//!
//! [IEC13]: super#references

use super::{Parser, is_block_keyword, is_pou_start, starts_statement};
use crate::st::ast::*;
use crate::st::diagnostics::{Diagnostic, codes};
use crate::st::lexer::TokenKind as T;

impl<'s> Parser<'s> {
    pub(super) fn compilation_unit(&mut self) -> CompilationUnit {
        let mut unit = CompilationUnit::default();
        if self.at(T::Eof) {
            // An error, not a warning: `check` passing an empty file, or
            // `verify` compiling one, would tell the user nothing is wrong
            // with what is most likely the wrong file.
            self.error(Diagnostic::error(
                codes::EMPTY_UNIT,
                self.peek().span,
                "the file declares nothing (no FUNCTION_BLOCK, FUNCTION, PROGRAM or TYPE)",
            ));
        }
        loop {
            match self.kind() {
                T::Eof => break,
                T::Type => self.type_block(&mut unit.types),
                T::Program | T::Function | T::FunctionBlock => {
                    if let Some(pou) = self.pou() {
                        unit.pous.push(pou);
                    }
                }
                T::VarGlobal => {
                    self.error(Diagnostic::error(
                        codes::UNSUPPORTED,
                        self.peek().span,
                        "global variables (`VAR_GLOBAL`) are not supported",
                    ));
                    self.skip_to_top_level();
                }
                _ => {
                    self.unexpected("`FUNCTION_BLOCK`, `FUNCTION`, `PROGRAM` or `TYPE`");
                    self.skip_to_top_level();
                }
            }
            self.recovering = false;
        }
        unit
    }

    pub(super) fn skip_to_top_level(&mut self) {
        self.bump();
        while !is_pou_start(self.kind()) && !self.at(T::Eof) {
            self.bump();
        }
    }

    pub(super) fn ident(&mut self, what: &str) -> Option<Ident> {
        if self.at(T::Ident) {
            let token = self.bump();
            Some(Ident {
                name: self.text(token).to_string(),
                span: token.span,
            })
        } else {
            self.unexpected(what);
            None
        }
    }

    pub(super) fn type_block(&mut self, types: &mut Vec<TypeDecl>) {
        let open = self.bump();
        while self.at(T::Ident) {
            let Some(name) = self.ident("a type name") else {
                break;
            };
            if self.expect(T::Colon).is_none() {
                self.synchronize();
                continue;
            }
            if self.at(T::Struct) || self.at(T::LParen) {
                self.error(Diagnostic::error(
                    codes::UNSUPPORTED,
                    self.peek().span,
                    if self.at(T::Struct) {
                        "structures (`STRUCT`) are not supported"
                    } else {
                        "enumerated types are not supported"
                    },
                ));
                while !matches!(self.kind(), T::EndStruct | T::EndType | T::Eof)
                    && !is_pou_start(self.kind())
                {
                    if self.bump().kind == T::Semicolon && !self.tokens_inside_struct() {
                        break;
                    }
                }
                self.eat(T::EndStruct);
                self.eat(T::Semicolon);
                self.recovering = false;
                continue;
            }
            let Some(ty) = self.type_ref() else {
                self.synchronize();
                continue;
            };
            let init = if self.eat(T::Assign).is_some() {
                self.initializer()
            } else {
                None
            };
            let span = name.span.to(self.prev_span());
            types.push(TypeDecl {
                name,
                ty,
                init,
                span,
            });
            self.expect_semicolon(false);
            self.synchronize();
        }
        if self.eat(T::EndType).is_none() {
            self.missing_end(T::EndType, "`TYPE`", open.span);
        }
    }

    /// While skipping an unsupported STRUCT, `;` inside it does not end it.
    pub(super) fn tokens_inside_struct(&self) -> bool {
        self.tokens
            .get(..self.pos)
            .and_then(|before| {
                before
                    .iter()
                    .rev()
                    .find(|t| matches!(t.kind, T::Struct | T::EndStruct | T::Colon))
            })
            .is_some_and(|t| t.kind == T::Struct)
    }

    pub(super) fn pou(&mut self) -> Option<Pou> {
        let open = self.bump();
        let (kind, end) = match open.kind {
            T::Function => (PouKind::Function, T::EndFunction),
            T::FunctionBlock => (PouKind::FunctionBlock, T::EndFunctionBlock),
            _ => (PouKind::Program, T::EndProgram),
        };
        let name = self.ident("a name after the POU keyword");
        let return_type = if kind == PouKind::Function {
            if self.eat(T::Colon).is_some() {
                self.type_ref()
            } else {
                self.unexpected("`:` and the result type of the function");
                None
            }
        } else {
            None
        };
        self.recovering = false;
        let mut var_blocks = Vec::new();
        while let Some(section) = self.var_section() {
            if let Some(block) = self.var_block(section) {
                var_blocks.push(block);
            }
        }
        let body = self.statements(|p| p.at(end));
        let span = open.span.to(self.peek().span);
        if self.eat(end).is_none() {
            self.recovering = false;
            self.missing_end(end, &format!("`{}`", kind.keyword()), open.span);
            // Skip what cannot belong to this POU.
            while !is_pou_start(self.kind()) && !self.at(T::Eof) {
                if self.bump().kind == end {
                    break;
                }
            }
        }
        Some(Pou {
            kind,
            name: name?,
            return_type,
            var_blocks,
            body,
            span,
        })
    }

    /// The section keyword at the cursor, if any (VAR_GLOBAL and
    /// VAR_EXTERNAL are reported and skipped as Local).
    pub(super) fn var_section(&mut self) -> Option<VarSection> {
        match self.kind() {
            T::Var => Some(VarSection::Local),
            T::VarInput => Some(VarSection::Input),
            T::VarOutput => Some(VarSection::Output),
            T::VarInOut => Some(VarSection::InOut),
            T::VarTemp => Some(VarSection::Temp),
            T::VarGlobal | T::VarExternal => {
                self.error(Diagnostic::error(
                    codes::UNSUPPORTED,
                    self.peek().span,
                    format!("{} is not supported", self.kind().describe()),
                ));
                Some(VarSection::Local)
            }
            _ => None,
        }
    }

    pub(super) fn var_block(&mut self, section: VarSection) -> Option<VarBlock> {
        let open = self.bump();
        let unsupported = matches!(open.kind, T::VarGlobal | T::VarExternal);
        let mut constant = false;
        loop {
            match self.kind() {
                T::Constant => {
                    let t = self.bump();
                    if section != VarSection::Local {
                        self.error(
                            Diagnostic::error(
                                codes::MISPLACED,
                                t.span,
                                format!("`CONSTANT` is not allowed in `{}`", section.keyword()),
                            )
                            .with_note("IEC 61131-3:2013 Table 13 allows `VAR CONSTANT` (and `VAR_GLOBAL CONSTANT`)"),
                        );
                        self.recovering = false;
                    }
                    constant = true;
                }
                T::Retain | T::NonRetain => {
                    self.bump();
                }
                _ => break,
            }
        }
        let mut decls = Vec::new();
        while self.at(T::Ident) {
            if let Some(decl) = self.var_decl() {
                decls.push(decl);
            }
            self.synchronize();
        }
        if self.eat(T::EndVar).is_none() {
            self.missing_end(T::EndVar, &format!("`{}`", section.keyword()), open.span);
            while !is_block_keyword(self.kind()) && !starts_statement(self.kind()) {
                self.bump();
            }
            self.eat(T::EndVar);
            self.recovering = false;
        }
        if unsupported {
            return None;
        }
        Some(VarBlock {
            section,
            constant,
            decls,
            span: open.span,
        })
    }

    pub(super) fn var_decl(&mut self) -> Option<VarDecl> {
        let mut names = vec![self.ident("a variable name")?];
        while self.eat(T::Comma).is_some() {
            names.push(self.ident("a variable name")?);
        }
        self.expect(T::Colon)?;
        let ty = self.type_ref()?;
        let init = if self.eat(T::Assign).is_some() {
            Some(self.initializer()?)
        } else {
            None
        };
        self.expect_semicolon(false);
        Some(VarDecl { names, ty, init })
    }

    pub(super) fn type_ref(&mut self) -> Option<TypeRef> {
        if !self.enter() {
            return None;
        }
        let result = self.type_ref_inner();
        self.leave();
        result
    }

    pub(super) fn type_ref_inner(&mut self) -> Option<TypeRef> {
        if let Some(array) = self.eat(T::Array) {
            self.expect(T::LBracket)?;
            let mut dims = Vec::new();
            loop {
                let lo = self.expr()?;
                self.expect(T::DotDot)?;
                let hi = self.expr()?;
                dims.push(Subrange { lo, hi });
                if self.eat(T::Comma).is_none() {
                    break;
                }
            }
            self.expect(T::RBracket)?;
            self.expect(T::Of)?;
            let element = self.type_ref()?;
            let span = array.span.to(element.span());
            return Some(TypeRef::Array {
                dims,
                element: Box::new(element),
                span,
            });
        }
        if self.at(T::Struct) {
            self.error(Diagnostic::error(
                codes::UNSUPPORTED,
                self.peek().span,
                "structures (`STRUCT`) are not supported",
            ));
            return None;
        }
        let name = self.ident("a type")?;
        if self.at(T::LParen) || self.at(T::LBracket) {
            self.error(Diagnostic::error(
                codes::UNSUPPORTED,
                self.peek().span,
                "subrange types and STRING lengths are not supported",
            ));
            return None;
        }
        Some(TypeRef::Named(name))
    }

    pub(super) fn initializer(&mut self) -> Option<Initializer> {
        let Some(open) = self.eat(T::LBracket) else {
            return self.expr().map(Initializer::Expr);
        };
        let mut items = Vec::new();
        if !self.at(T::RBracket) {
            loop {
                if (self.at(T::Integer) || self.at(T::Ident)) && self.peek_at(1).kind == T::LParen {
                    let count_tok = self.peek();
                    let count = self.primary()?.0;
                    self.expect(T::LParen)?;
                    let value = self.expr()?;
                    let close = self.expect(T::RParen)?;
                    items.push(ArrayInitItem::Repeat {
                        count,
                        value,
                        span: count_tok.span.to(close.span),
                    });
                } else {
                    items.push(ArrayInitItem::Value(self.expr()?));
                }
                if self.eat(T::Comma).is_none() {
                    break;
                }
            }
        }
        let close = self.expect(T::RBracket)?;
        Some(Initializer::Array {
            items,
            span: open.span.to(close.span),
        })
    }
}
