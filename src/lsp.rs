//! `fprog lsp`: a language server over standard input and output
//! (`lsp-server` for the transport, `lsp-types` for the protocol).
//!
//! It keeps each open document's text (full synchronisation) and, on every
//! open and change, runs the one checker over it ([`crate::check::query`]):
//! its diagnostics are published with the messages `fprog check` prints, and
//! the kinds it found answer hover. Completion, go-to-definition and hover of
//! signatures work from the text, so a half-typed program still gets them;
//! formatting is [`crate::fmt::format_source`].
//!
//! Invariant: no request can end the server. A handler that panicked (a
//! bug) is answered with an internal error and the server goes on.

pub mod complete;
pub mod document;
pub mod goto;
pub mod hover;
pub mod symbols;
pub mod text;

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::{
    DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument, Notification as _,
    PublishDiagnostics,
};
use lsp_types::request::{Completion, Formatting, GotoDefinition, HoverRequest, Request as _};
use lsp_types::{
    CompletionOptions, Diagnostic, DiagnosticRelatedInformation, DiagnosticSeverity,
    DidChangeTextDocumentParams, DidCloseTextDocumentParams, DidOpenTextDocumentParams, Hover,
    HoverContents, HoverProviderCapability, Location, MarkupContent, MarkupKind, NumberOrString,
    OneOf, Position, PublishDiagnosticsParams, Range, ServerCapabilities,
    TextDocumentPositionParams, TextDocumentSyncCapability, TextDocumentSyncKind, TextEdit, Uri,
};

use crate::check::query::MAIN;
use crate::check::Options;
use crate::diag::{Diag, Severity};
use document::Document;
use text::{path_to_uri, uri_to_path};

/// Serves the protocol on standard input and output until `exit`.
pub fn serve_stdio(options: Options) -> Result<(), String> {
    let (connection, io) = Connection::stdio();
    serve(&connection, options)?;
    drop(connection);
    io.join().map_err(|e| e.to_string())
}

/// What the server offers.
pub fn capabilities() -> ServerCapabilities {
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![".".into(), "(".into(), ",".into()]),
            ..CompletionOptions::default()
        }),
        definition_provider: Some(OneOf::Left(true)),
        document_formatting_provider: Some(OneOf::Left(true)),
        ..ServerCapabilities::default()
    }
}

/// Serves one connection: the handshake, then requests until `shutdown`
/// and `exit`.
pub fn serve(connection: &Connection, options: Options) -> Result<(), String> {
    let caps = serde_json::to_value(capabilities()).map_err(|e| e.to_string())?;
    connection.initialize(caps).map_err(|e| e.to_string())?;
    let mut server = Server {
        options,
        docs: BTreeMap::new(),
    };
    for msg in &connection.receiver {
        match msg {
            Message::Request(req) => {
                if connection
                    .handle_shutdown(&req)
                    .map_err(|e| e.to_string())?
                {
                    return Ok(());
                }
                let resp = server.request(req);
                send(connection, Message::Response(resp))?;
            }
            Message::Notification(note) => {
                for out in server.notification(note) {
                    send(connection, Message::Notification(out))?;
                }
            }
            Message::Response(_) => {}
        }
    }
    Ok(())
}

fn send(connection: &Connection, msg: Message) -> Result<(), String> {
    connection.sender.send(msg).map_err(|e| e.to_string())
}

/// The open documents, by URI.
struct Server {
    options: Options,
    docs: BTreeMap<String, Document>,
}

impl Server {
    fn request(&mut self, req: Request) -> Response {
        let id = req.id.clone();
        match catch_unwind(AssertUnwindSafe(|| self.answer(req))) {
            Ok(Ok(value)) => Response::new_ok(id, value),
            Ok(Err((code, message))) => Response::new_err(id, code as i32, message),
            Err(_) => Response::new_err(
                id,
                ErrorCode::InternalError as i32,
                "internal error in fprog lsp (a bug; please report it)".into(),
            ),
        }
    }

    fn answer(&mut self, req: Request) -> Result<serde_json::Value, (ErrorCode, String)> {
        let bad = |e: serde_json::Error| (ErrorCode::InvalidParams, e.to_string());
        let json = |v: Result<serde_json::Value, serde_json::Error>| v.map_err(bad);
        match req.method.as_str() {
            HoverRequest::METHOD => {
                let p: lsp_types::HoverParams = serde_json::from_value(req.params).map_err(bad)?;
                json(serde_json::to_value(
                    self.hover(&p.text_document_position_params),
                ))
            }
            Completion::METHOD => {
                let p: lsp_types::CompletionParams =
                    serde_json::from_value(req.params).map_err(bad)?;
                let at = &p.text_document_position;
                let items = self.at(at).map(|(doc, off)| complete::complete(doc, off));
                json(serde_json::to_value(items.unwrap_or_default()))
            }
            GotoDefinition::METHOD => {
                let p: lsp_types::GotoDefinitionParams =
                    serde_json::from_value(req.params).map_err(bad)?;
                json(serde_json::to_value(
                    self.definition(&p.text_document_position_params),
                ))
            }
            Formatting::METHOD => {
                let p: lsp_types::DocumentFormattingParams =
                    serde_json::from_value(req.params).map_err(bad)?;
                let edits = self.format(p.text_document.uri.as_str())?;
                json(serde_json::to_value(edits))
            }
            other => Err((
                ErrorCode::MethodNotFound,
                format!("`{other}` is not served"),
            )),
        }
    }

    fn notification(&mut self, note: Notification) -> Vec<Notification> {
        let uri = match note.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidOpenTextDocumentParams>(note.params) else {
                    return Vec::new();
                };
                self.open(p.text_document.uri, p.text_document.text)
            }
            DidChangeTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidChangeTextDocumentParams>(note.params)
                else {
                    return Vec::new();
                };
                let Some(change) = p.content_changes.into_iter().last() else {
                    return Vec::new();
                };
                self.open(p.text_document.uri, change.text)
            }
            DidCloseTextDocument::METHOD => {
                if let Ok(p) = serde_json::from_value::<DidCloseTextDocumentParams>(note.params) {
                    self.docs.remove(p.text_document.uri.as_str());
                    return vec![publish(p.text_document.uri, Vec::new())];
                }
                return Vec::new();
            }
            _ => return Vec::new(),
        };
        let diags = catch_unwind(AssertUnwindSafe(|| self.diagnostics(uri.as_str())));
        vec![publish(uri, diags.unwrap_or_default())]
    }

    fn open(&mut self, uri: Uri, text: String) -> Uri {
        let path = uri_to_path(uri.as_str());
        let options = &self.options;
        let doc = catch_unwind(AssertUnwindSafe(|| Document::new(text, path, options)));
        if let Ok(doc) = doc {
            self.docs.insert(uri.as_str().to_string(), doc);
        }
        uri
    }

    fn at(&self, at: &TextDocumentPositionParams) -> Option<(&Document, usize)> {
        let doc = self.docs.get(at.text_document.uri.as_str())?;
        Some((doc, doc.index.offset(&doc.text, at.position)))
    }

    fn diagnostics(&self, uri: &str) -> Vec<Diagnostic> {
        let Some(doc) = self.docs.get(uri) else {
            return Vec::new();
        };
        doc.analysis
            .diags
            .iter()
            .map(|d| diagnostic(doc, d))
            .collect()
    }

    fn hover(&self, at: &TextDocumentPositionParams) -> Option<Hover> {
        let (doc, offset) = self.at(at)?;
        let (md, (start, end)) = hover::hover(doc, offset)?;
        Some(Hover {
            contents: HoverContents::Markup(MarkupContent {
                kind: MarkupKind::Markdown,
                value: md,
            }),
            range: Some(doc.index.range(&doc.text, start, end)),
        })
    }

    fn definition(&self, at: &TextDocumentPositionParams) -> Option<Location> {
        let (doc, offset) = self.at(at)?;
        let target = goto::definition(doc, offset)?;
        match &target.file {
            None => Some(Location::new(
                at.text_document.uri.clone(),
                doc.index.range(&doc.text, target.start, target.end),
            )),
            Some(path) => {
                let module = doc.modules.iter().find(|m| &m.path == path)?;
                let uri: Uri = path_to_uri(path).parse().ok()?;
                let range = module.index.range(&module.text, target.start, target.end);
                Some(Location::new(uri, range))
            }
        }
    }

    fn format(&self, uri: &str) -> Result<Vec<TextEdit>, (ErrorCode, String)> {
        let Some(doc) = self.docs.get(uri) else {
            return Ok(Vec::new());
        };
        match crate::fmt::format_source(&doc.text) {
            Ok(text) if text == doc.text => Ok(Vec::new()),
            Ok(text) => {
                let range = doc.index.range(&doc.text, 0, doc.text.len());
                Ok(vec![TextEdit::new(range, text)])
            }
            Err(e) => Err((ErrorCode::RequestFailed, e.to_string())),
        }
    }
}

fn publish(uri: Uri, diagnostics: Vec<Diagnostic>) -> Notification {
    let params = PublishDiagnosticsParams::new(uri, diagnostics, None);
    Notification::new(PublishDiagnostics::METHOD.to_string(), params)
}

/// A diagnostic as the editor shows it: the message `fprog check` prints,
/// its label and help line, at its span (a module's at the file's start).
fn diagnostic(doc: &Document, d: &Diag) -> Diagnostic {
    let range = if d.span.file == MAIN {
        doc.index
            .range(&doc.text, d.span.start as usize, d.span.end as usize)
    } else {
        Range::new(Position::new(0, 0), Position::new(0, 0))
    };
    let mut message = d.message.clone();
    // (a span into a file the analysis does not hold is shown unplaced)
    if d.span.file != MAIN && (d.span.file.0 as usize) < doc.analysis.sources.len() {
        let file = &doc.analysis.sources.file(d.span.file).name;
        let (line, col) = doc.analysis.sources.line_col(d.span);
        message = format!("{file}:{line}:{col}: {message}");
    }
    if !d.label.is_empty() {
        message.push_str(&format!(" ({})", d.label));
    }
    if let Some(help) = &d.help {
        message.push_str(&format!("\nhelp: {help}"));
    }
    let related = related(doc, d);
    Diagnostic {
        range,
        severity: Some(match d.severity {
            Severity::Error => DiagnosticSeverity::ERROR,
            Severity::Warning => DiagnosticSeverity::WARNING,
        }),
        code: Some(NumberOrString::String(d.code.to_string())),
        source: Some("fprog".into()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..Diagnostic::default()
    }
}

fn related(doc: &Document, d: &Diag) -> Vec<DiagnosticRelatedInformation> {
    let Some(uri) = doc
        .path
        .as_deref()
        .and_then(|p| path_to_uri(p).parse::<Uri>().ok())
    else {
        return Vec::new();
    };
    d.related
        .iter()
        .filter(|(s, _)| s.file == MAIN)
        .map(|(s, label)| DiagnosticRelatedInformation {
            location: Location::new(
                uri.clone(),
                doc.index.range(&doc.text, s.start as usize, s.end as usize),
            ),
            message: label.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A program using a module with an error gets the module's diagnostic,
    /// named by the module's file and place, as `fprog check` reports it.
    /// Before, the analysis kept the sources of the context, which lack a
    /// module that failed, and making the diagnostic panicked: the server
    /// caught it and published none, so the editor showed a clean file.
    #[test]
    fn a_modules_error_reaches_the_editor() {
        let dir = std::env::temp_dir().join(format!("fprog-lsp-module-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("broken.fprog"), "let bad = 1 N + 1 m\n").unwrap();
        let main = dir.join("main.fprog");
        let text = "use broken\nlet y = 1 N + 1 m\n".to_string();
        let doc = Document::new(text, Some(main), &Options::default());
        let messages: Vec<String> = doc
            .analysis
            .diags
            .iter()
            .map(|d| diagnostic(&doc, d).message)
            .collect();
        std::fs::remove_dir_all(&dir).ok();
        assert!(
            messages.iter().any(
                |m| m.starts_with("broken.fprog:1:15: cannot add a force (N) and a length (m)")
            ),
            "{messages:?}"
        );
    }

    /// Lone CR line ends and a byte-order mark: diagnostics where the
    /// editor shows the text, as `fprog check` places them. Before, a
    /// lone-CR file was all line 0, and a mark moved every column by 3.
    #[test]
    fn line_ends_and_a_mark_keep_diagnostics_in_place() {
        for text in [
            "let a = 1 N\rlet c = a + 1 m\r",
            "\u{feff}let a = 1 N\nlet c = a + 1 m\n",
        ] {
            let doc = Document::new(text.to_string(), None, &Options::default());
            let ranges: Vec<Range> = doc
                .analysis
                .diags
                .iter()
                .map(|d| diagnostic(&doc, d).range)
                .collect();
            assert_eq!(
                ranges,
                [Range::new(Position::new(1, 10), Position::new(1, 11))],
                "{text:?}"
            );
        }
    }
}
