//! The `.gest` language: tokens, the lexer, the LALRPOP parser and the AST.
//!
//! Takes: `.gest` text, or tokens from any front end (the landmark pipeline gives
//! the same [`token::Token`]s).
//! Gives: [`ast::Program`] with spans on every node, or E00xx (lexer) / E01xx
//! (parser) diagnostics. The grammar itself is `grammar/gesture.lalrpop` (zero conflicts).
//! Must never: know about scenes, landmarks or robots.

pub mod ast;
pub mod lexer;
pub mod lines;
pub mod parser;
pub mod token;
