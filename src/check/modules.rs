//! Module resolution: `use std.NAME` loads `NAME` from the standard library
//! (embedded in the binary, or the directory of `--stdlib` /
//! `$FPROG_STDLIB`), `use NAME` (or `use a.b`) loads `NAME.fprog`
//! (`a/b.fprog`) beside the importing file; inside a module of the embedded
//! standard library, beside it there.
//!
//! Each module is loaded once, in first-use order; its statements are checked
//! in the shared context (its declarations become visible to the importer) and
//! kept in [`Ctx::module_stmts`]. A module used again while it is still being
//! checked is an import cycle, reported with the chain.

use crate::diag::code;
use std::path::{Path, PathBuf};

use super::context::{Ctx, FileState, ModuleInfo};
use super::stdlib::{self, Stdlib};
use crate::diag::suggest;
use crate::syntax::ast::Ident;
use crate::syntax::parse;
use crate::syntax::span::Span;

/// Where a `use` found its module.
enum Found {
    /// A file, by its canonical path.
    File(PathBuf),
    /// A module of the embedded standard library.
    Embedded(&'static stdlib::EmbeddedModule),
}

impl Found {
    /// The key a module is loaded once by: a canonical path, or `<std>/NAME`
    /// (never a canonical path, which is absolute) for an embedded module.
    fn key(&self) -> PathBuf {
        match self {
            Found::File(path) => path.clone(),
            Found::Embedded(m) => PathBuf::from(format!("<std>/{}", m.name)),
        }
    }

    /// The `FileState` its own statements are checked in.
    fn file_state(&self) -> FileState {
        match self {
            Found::File(path) => FileState {
                dir: path.parent().map(Path::to_path_buf),
                in_module: true,
                embedded_folder: None,
            },
            Found::Embedded(m) => FileState {
                dir: None,
                in_module: true,
                embedded_folder: Some(m.name.rsplit_once('/').map_or("", |(d, _)| d).to_owned()),
            },
        }
    }
}

/// Where a `use` looks: a directory or the embedded library's folder.
enum Place {
    Dir { dir: PathBuf, std: bool },
    Embedded(String),
}

impl Ctx {
    /// Loads and checks the module named by `path` (once).
    pub fn use_module(&mut self, path: &[Ident]) {
        let Some(first) = path.first() else { return };
        let path_span = path.iter().skip(1).fold(first.span, |s, p| s.to(p.span));
        let dotted: Vec<&str> = path.iter().map(|p| p.name.as_str()).collect();
        let dotted = dotted.join(".");
        let is_std = first.name == "std" && path.len() > 1;
        let rest = if is_std { &path[1..] } else { path };
        let place = match (&self.options.stdlib, is_std, &self.file.embedded_folder) {
            (Stdlib::Embedded, true, _) => Place::Embedded(String::new()),
            (Stdlib::Dir(dir), true, _) => Place::Dir {
                dir: dir.clone(),
                std: true,
            },
            (_, false, Some(folder)) => Place::Embedded(folder.clone()),
            (_, false, None) => Place::Dir {
                dir: self.file.dir.clone().unwrap_or_else(|| PathBuf::from(".")),
                std: false,
            },
        };
        let names: Vec<&str> = rest.iter().map(|p| p.name.as_str()).collect();
        let Some(found) = self.find_module(&place, &names, &dotted, path_span) else {
            return;
        };
        let key = found.key();
        if let Some(i) = self.modules.iter().position(|m| m.path == key) {
            if !self.modules[i].done {
                let mut chain: Vec<String> =
                    self.modules[i..].iter().map(|m| m.name.clone()).collect();
                chain.push(dotted.clone());
                let d = self.error(
                    code::MODULE,
                    path_span,
                    format!("import cycle: {}", chain.join(" -> ")),
                );
                d.label = format!("`{dotted}` is still being loaded");
                d.help = Some("move what both modules need into a third module".into());
            }
            return;
        }
        let text = match &found {
            Found::Embedded(m) => m.text.to_owned(),
            Found::File(canonical) => match crate::check::read_source(canonical) {
                Ok(t) => t,
                Err(e) => {
                    let why = match e {
                        crate::check::SourceError::Io(e) => {
                            format!("cannot read module `{dotted}`: {e}")
                        }
                        crate::check::SourceError::NotText { message, .. } => {
                            format!("module `{dotted}` ({}) {message}", canonical.display())
                        }
                    };
                    let d = self.error(code::MODULE, path_span, why);
                    d.label = "unreadable".into();
                    return;
                }
            },
        };
        let shown = match (is_std, &self.file.embedded_folder) {
            (false, None) => format!("{}.fprog", names.join("/")),
            _ => match &found {
                Found::Embedded(m) => format!("std/{}.fprog", m.name),
                Found::File(_) => format!("std/{}.fprog", names.join("/")),
            },
        };
        self.check_module(key, dotted, shown, &text, found.file_state());
    }

    /// Finds the module `names` in `place`, or reports it missing.
    fn find_module(
        &mut self,
        place: &Place,
        names: &[&str],
        dotted: &str,
        span: Span,
    ) -> Option<Found> {
        let last = names.last().copied().unwrap_or("");
        match place {
            Place::Embedded(folder) => {
                let mut full: Vec<&str> = Vec::new();
                if !folder.is_empty() {
                    full.push(folder);
                }
                full.extend(names);
                let name = full.join("/");
                if let Some(m) = stdlib::embedded(&name) {
                    return Some(Found::Embedded(m));
                }
                let parent = name.rsplit_once('/').map_or("", |(d, _)| d);
                let mut available = stdlib::embedded_names_in(parent);
                available.sort();
                self.missing_module(dotted, span, last, "in the standard library", &available);
                None
            }
            Place::Dir { dir, std } => {
                let mut file = dir.clone();
                for (i, part) in names.iter().enumerate() {
                    if i + 1 == names.len() {
                        file.push(format!("{part}.fprog"));
                    } else {
                        file.push(part);
                    }
                }
                if let Ok(canonical) = file.canonicalize() {
                    return Some(Found::File(canonical));
                }
                let where_ = if *std {
                    "in the standard library"
                } else {
                    "beside this file"
                };
                let available = modules_in(file.parent().unwrap_or(Path::new(".")));
                self.missing_module(dotted, span, last, where_, &available);
                None
            }
        }
    }

    /// Parses and checks a module's text in the shared context.
    fn check_module(
        &mut self,
        key: PathBuf,
        dotted: String,
        shown: String,
        text: &str,
        state: FileState,
    ) {
        self.modules.push(ModuleInfo {
            path: key,
            name: dotted,
            done: false,
        });
        let index = self.modules.len() - 1;
        let id = self.sources.add(shown, text);
        // The source map keeps the text with its line ends normalised (a
        // byte order mark dropped, CR read as a line end): parse that.
        let text = self.sources.file(id).text.clone();
        match parse(id, &text) {
            Ok(program) => {
                let saved = std::mem::replace(&mut self.file, state);
                let saved_locals = std::mem::take(&mut self.locals);
                let saved_kinds = std::mem::take(&mut self.top_kinds);
                let stmts = self.file_stmts(program.stmts);
                self.top_kinds = saved_kinds;
                self.locals = saved_locals;
                self.file = saved;
                self.module_stmts.extend(stmts);
            }
            Err(diags) => self.diags.extend(diags),
        }
        self.modules[index].done = true;
    }

    fn missing_module(
        &mut self,
        dotted: &str,
        span: Span,
        last: &str,
        place: &str,
        available: &[String],
    ) {
        let s = suggest(last, available.iter().map(String::as_str)).map(str::to_string);
        let d = self.error(code::MODULE, span, format!("no module `{dotted}`"));
        d.label = format!("no file `{last}.fprog` {place}");
        d.help = Some(match (s, available.is_empty()) {
            (Some(s), _) => format!(
                "did you mean `{s}`? modules {place}: {}",
                available.join(", ")
            ),
            (None, true) => format!("there are no modules {place}"),
            (None, false) => format!("modules {place}: {}", available.join(", ")),
        });
    }
}

/// The `.fprog` files in `dir`, by stem, sorted (the empty folder of a
/// bare file name, `fprog check n.fprog`, is the working one).
fn modules_in(dir: &Path) -> Vec<String> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let mut available: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    name.strip_suffix(".fprog").map(str::to_string)
                })
                .collect()
        })
        .unwrap_or_default();
    available.sort();
    available
}
