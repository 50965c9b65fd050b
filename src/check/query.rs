//! What the checker learned about a program, for editors: every diagnostic
//! (as `fprog check` reports them) and the kind and dimension of every
//! expression with its span.
//!
//! [`analyze`] runs the one checker over a text once with recording on; the
//! queries then only look the answer up. An expression inside a function is
//! checked once per distinct call, so a span may be recorded more than once;
//! [`Analysis::kind_at`] answers with the first.

use std::path::{Path, PathBuf};

use super::{Options, Session, Ty};
use crate::diag::Diag;
use crate::syntax::span::{FileId, SourceMap, Span};

/// The checker's findings on one text.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The text (file 0) and every module it uses.
    pub sources: SourceMap,
    /// Errors and warnings, sorted by position, as `fprog check` reports them.
    pub diags: Vec<Diag>,
    /// The kind of each expression checked, with its span, in checking order.
    pub kinds: Vec<(Span, Ty)>,
}

/// The file id of the analysed text itself (modules come after it).
pub const MAIN: FileId = FileId(0);

/// Checks `text`, named `name` (a path: modules are looked up beside it).
pub fn analyze(name: &str, text: &str, options: &Options) -> Analysis {
    let mut session = Session::new(options.clone());
    session.ctx.recorded = Some(Vec::new());
    let dir = Path::new(name).parent().map(PathBuf::from);
    // a rejected check's sources hold the modules its diagnostics point
    // into (the context's may not: a module with an error is not taken in)
    let (diags, sources) = match session.check_input(name, text, dir) {
        Ok(_) => (session.take_warnings(), session.ctx.sources.clone()),
        Err(rejected) => (rejected.diags, rejected.sources),
    };
    Analysis {
        sources,
        diags,
        kinds: session.ctx.recorded.take().unwrap_or_default(),
    }
}

impl Analysis {
    /// The innermost expression of the main text whose span holds `offset`
    /// (its end included, so a cursor just after a name finds it), and its kind.
    pub fn kind_at(&self, offset: usize) -> Option<(Span, &Ty)> {
        let offset = offset as u32;
        self.kinds
            .iter()
            .filter(|(s, _)| s.file == MAIN && s.start <= offset && offset <= s.end)
            .min_by_key(|(s, _)| s.len())
            .map(|(s, t)| (*s, t))
    }

    /// The kind recorded for exactly this span, if any.
    pub fn kind_of(&self, span: Span) -> Option<&Ty> {
        self.kinds.iter().find(|(s, _)| *s == span).map(|(_, t)| t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_the_dimension_of_every_expression() {
        let text = "let k = 1000 N/m\nlet d = 2 mm\nlet f = k * d\n";
        let a = analyze("t.fprog", text, &Options::default());
        assert!(a.diags.is_empty(), "{:?}", a.diags);
        let at = text.find("k * d").unwrap();
        let (span, ty) = a.kind_at(at + 2).unwrap();
        assert_eq!(&text[span.start as usize..span.end as usize], "k * d");
        assert_eq!(ty.to_string(), "a force (N)");
        let (_, ty) = a.kind_at(at).unwrap();
        assert_eq!(ty.to_string(), "a stiffness (N/m)");
    }

    #[test]
    fn a_rejected_program_keeps_its_kinds_and_errors() {
        let text = "let v = 2 mm / 1 s\nlet bad = v + 1 N\n";
        let a = analyze("t.fprog", text, &Options::default());
        assert!(a.diags.iter().any(Diag::is_error));
        let (_, ty) = a.kind_at(text.find("v +").unwrap()).unwrap();
        assert_eq!(ty.to_string(), "a velocity (m/s)");
    }
}
