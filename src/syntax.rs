//! Syntax: the pest grammar (`grammar/fprog.pest`), the typed AST with spans,
//! and parse errors as diagnostics. Pest types do not leave this module.

pub mod ast;
pub mod parser;
pub mod span;

pub use parser::parse;
