//! The parser: pest pairs into the typed AST, pest errors into diagnostics.

use super::ast::Program;
use super::span::FileId;
use crate::diag::Diag;

/// Parses one source file. On failure, every syntax error found, as
/// diagnostics pointing into the file.
pub fn parse(file: FileId, text: &str) -> Result<Program, Vec<Diag>> {
    let _ = (file, text);
    todo!("parser")
}
