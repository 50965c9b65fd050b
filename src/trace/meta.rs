//! What a trace stores besides its channels: MCAP Metadata records naming the
//! program, its parameters and seed at the start, and its final state at the end.
//!
//! Names of the records (each a string-to-string map, as MCAP wants):
//! `fprog.program` (`path`, `source`), `fprog.parameters` (one entry per
//! parameter, the value as the program wrote it), `fprog.run` (`seed`,
//! `fprog_version`), and `fprog.final` (`t`, `p_act` as a JSON array,
//! `outcome` = `ok`, `error`, `interrupted` or `aborted`, `message`). Maps are `BTreeMap`s, so
//! their order never depends on hashing.

use std::collections::BTreeMap;

/// The metadata record naming the program.
pub const PROGRAM: &str = "fprog.program";
/// The metadata record of the program's parameters.
pub const PARAMETERS: &str = "fprog.parameters";
/// The metadata record of the run (seed, version).
pub const RUN: &str = "fprog.run";
/// The metadata record of the final state, written by `finish` (or `Drop`).
pub const FINAL: &str = "fprog.final";
/// The names of all metadata records of a finished trace.
pub const META_KEYS: [&str; 4] = [PROGRAM, PARAMETERS, RUN, FINAL];

/// What is known of a run when it starts.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Metadata {
    /// The program's path as given on the command line.
    pub program_path: String,
    /// The program's source text.
    pub source: String,
    /// The program's parameters (name to value as written).
    pub parameters: BTreeMap<String, String>,
    /// The seed of the run's random generator (sensor noise).
    pub seed: u64,
    /// The fprog version that ran it.
    pub fprog_version: String,
}

impl Metadata {
    /// Metadata for a program, with this crate's version and no parameters.
    pub fn new(program_path: &str, source: &str, seed: u64) -> Metadata {
        Metadata {
            program_path: program_path.to_owned(),
            source: source.to_owned(),
            parameters: BTreeMap::new(),
            seed,
            fprog_version: env!("CARGO_PKG_VERSION").to_owned(),
        }
    }

    /// The MCAP Metadata records (name, map) written at the start.
    pub fn records(&self) -> Vec<(&'static str, BTreeMap<String, String>)> {
        let program = BTreeMap::from([
            ("path".to_owned(), self.program_path.clone()),
            ("source".to_owned(), self.source.clone()),
        ]);
        let run = BTreeMap::from([
            ("seed".to_owned(), self.seed.to_string()),
            ("fprog_version".to_owned(), self.fprog_version.clone()),
        ]);
        vec![
            (PROGRAM, program),
            (PARAMETERS, self.parameters.clone()),
            (RUN, run),
        ]
    }
}

/// How a run ended.
#[derive(Clone, PartialEq, Debug)]
pub enum Outcome {
    /// The program ran to its end.
    Ok,
    /// The program stopped with a runtime error (the rendered message).
    Error(String),
    /// The run was stopped from outside (Ctrl-C, SIGTERM, SIGHUP) before the
    /// program's end.
    Interrupted,
}

/// The state at the end of a run, stored as the `fprog.final` metadata.
#[derive(Clone, PartialEq, Debug)]
pub struct FinalState {
    /// Seconds since the start of the run.
    pub t: f64,
    /// The final actual position in the active task frame (m, rad).
    pub p_act: [f64; 6],
    /// How the run ended.
    pub outcome: Outcome,
}

impl FinalState {
    /// The `fprog.final` map.
    pub fn record(&self) -> BTreeMap<String, String> {
        let (outcome, message) = match &self.outcome {
            Outcome::Ok => ("ok", String::new()),
            Outcome::Error(m) => ("error", m.clone()),
            Outcome::Interrupted => (
                "interrupted",
                "stopped by an interrupt (Ctrl-C, SIGTERM or SIGHUP)".to_owned(),
            ),
        };
        let p_act: Vec<String> = self.p_act.iter().map(|v| float_text(*v)).collect();
        BTreeMap::from([
            ("t".to_owned(), float_text(self.t)),
            ("p_act".to_owned(), format!("[{}]", p_act.join(","))),
            ("outcome".to_owned(), outcome.to_owned()),
            ("message".to_owned(), message),
        ])
    }

    /// The `fprog.final` map of a recorder dropped without `finish`.
    pub fn aborted_record() -> BTreeMap<String, String> {
        BTreeMap::from([
            ("outcome".to_owned(), "aborted".to_owned()),
            (
                "message".to_owned(),
                "the recorder was dropped without finish (runtime error, panic or interrupt)"
                    .to_owned(),
            ),
        ])
    }
}

/// A float as JSON number text that reads back exactly (non-finite as `null`).
pub(crate) fn float_text(v: f64) -> String {
    if v.is_finite() {
        ryu::Buffer::new().format_finite(v).to_owned()
    } else {
        "null".to_owned()
    }
}
