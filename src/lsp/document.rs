//! An open document and everything the server knows about it, recomputed
//! on each change: the checker's analysis, declarations, used modules.

use std::path::PathBuf;

use super::symbols::{self, Module, Symbols};
use super::text::LineIndex;
use crate::check::query::{self, Analysis};
use crate::check::Options;

/// One open document.
#[derive(Clone, Debug)]
pub struct Document {
    /// Its text as the editor last sent it.
    pub text: String,
    /// Line starts of `text`.
    pub index: LineIndex,
    /// Its path, for a `file:` URI (modules `use NAME` are found beside it).
    pub path: Option<PathBuf>,
    /// The checker's diagnostics and expression kinds.
    pub analysis: Analysis,
    /// Its declarations.
    pub symbols: Symbols,
    /// The modules it uses.
    pub modules: Vec<Module>,
    /// The options it was checked with.
    pub options: Options,
}

impl Document {
    /// Analyses `text` (at `path`, if a file), read as the checker reads
    /// a file ([`crate::syntax::span::normalize`]): without a byte-order
    /// mark, a lone CR a line end (as LSP counts lines), so that the
    /// checker's offsets are the index's. (Editors send no mark; one that
    /// did would see columns of the first line one less.)
    pub fn new(text: String, path: Option<PathBuf>, options: &Options) -> Document {
        let text = match crate::syntax::span::normalize(&text) {
            std::borrow::Cow::Borrowed(t) if t.len() == text.len() => text,
            t => t.into_owned(),
        };
        let name = path
            .as_ref()
            .map_or_else(|| "<editor>".to_string(), |p| p.display().to_string());
        let analysis = query::analyze(&name, &text, options);
        let symbols = symbols::scan(&text);
        let modules = symbols::modules(&symbols, path.as_deref(), options);
        Document {
            index: LineIndex::new(&text),
            text,
            path,
            analysis,
            symbols,
            modules,
            options: options.clone(),
        }
    }
}
