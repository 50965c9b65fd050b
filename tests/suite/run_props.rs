//! Property: every program the checker accepts runs on the decoupled plant
//! to its end or to a user-facing runtime error, never to an internal error
//! (an internal error is a guarantee of the checker broken). The programs:
//! those of `programs/` and `programs/examples/` on the decoupled plant,
//! line-level mutations of them (lines deleted, duplicated, swapped, names
//! exchanged), and small generated programs that pass tasks and sensors
//! through functions, `let` and `with` blocks. Runs are capped at a number
//! of cycles (the cap stops them with a runtime error, which is allowed).

use fprog::check::{check_source, Options};
use fprog::diag::Kind;
use fprog::interp::{Interpreter, Observer, Stop};
use fprog::trace::{AxesRecord, JointsRecord, WrenchRecord};
use proptest::prelude::*;

const D: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)";

/// The longest run, in cycles (4 s of simulated time).
const MAX_CYCLES: u64 = 2_000;

/// An observer that stops a run after [`MAX_CYCLES`].
struct Cap(u64);

impl Observer for Cap {
    fn cycle(
        &mut self,
        _: &AxesRecord,
        _: &JointsRecord,
        _: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        self.0 += 1;
        if self.0 > MAX_CYCLES {
            return Err("cycle cap of the property test".into());
        }
        Ok(())
    }
    fn event(&mut self, _: f64, _: u32, _: &str) {}
}

/// The shipped programs, each with its robot replaced by the decoupled plant.
fn shipped() -> Vec<String> {
    let mut paths = Vec::new();
    for dir in ["programs", "programs/examples"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        for e in std::fs::read_dir(dir).expect("programs").flatten() {
            if e.path().extension().is_some_and(|x| x == "fprog") {
                paths.push(e.path());
            }
        }
    }
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).expect("readable");
            text.lines()
                .map(|l| {
                    if l.trim_start().starts_with("robot =") {
                        D
                    } else {
                        l
                    }
                })
                .collect::<Vec<_>>()
                .join("\n")
        })
        .collect()
}

/// Checks `text`; if accepted, runs it and fails on an internal error.
fn runs_without_internal_error(text: &str) -> Result<(), TestCaseError> {
    let Ok(checked) = check_source("prop.fprog", text, &Options::default()) else {
        return Ok(());
    };
    let mut out = Vec::new();
    let mut interp = Interpreter::new(
        checked.sources.clone(),
        Box::new(fprog::sim::target::Simulator::default()),
        Box::new(Cap(0)),
        Box::new(&mut out),
    );
    match interp.run(&checked) {
        Ok(_) | Err(Stop::Interrupted { .. }) => Ok(()),
        Err(Stop::Return(_)) => Err(TestCaseError::fail(format!(
            "`return` escaped the program:\n{text}"
        ))),
        Err(Stop::Jump(_)) => Err(TestCaseError::fail(format!(
            "`break` or `continue` escaped its loop:\n{text}"
        ))),
        Err(Stop::Error(d)) => {
            prop_assert!(
                d.kind != Kind::Internal,
                "{}\nfor the accepted program:\n{text}",
                d.message
            );
            Ok(())
        }
    }
}

#[test]
fn every_shipped_program_runs_on_the_decoupled_plant_without_an_internal_error() {
    for text in shipped() {
        runs_without_internal_error(&text).unwrap();
    }
}

/// A line-level mutation.
#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    /// Every whole-word occurrence of the name at index .0 of the program's
    /// declared names becomes the one at .1.
    Rename(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Rename(a, b)),
    ]
}

/// The names the program declares (`task N`, `sensor N`, `fn N`, `let N`).
fn declared(lines: &[String]) -> Vec<String> {
    let mut names = Vec::new();
    for l in lines {
        let mut words = l.split(|c: char| !(c.is_alphanumeric() || c == '_'));
        let words: Vec<&str> = words.by_ref().filter(|w| !w.is_empty()).collect();
        for pair in words.windows(2) {
            if matches!(pair[0], "task" | "sensor" | "fn" | "let") {
                names.push(pair[1].to_string());
            }
        }
    }
    names
}

fn rename(line: &str, from: &str, to: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    for c in line.chars().chain(std::iter::once(' ')) {
        if c.is_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            out.push_str(if word == from { to } else { &word });
            word.clear();
            out.push(c);
        }
    }
    out.pop();
    out
}

fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for m in mutations {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match *m {
            Mutation::Delete(i) => {
                lines.remove(i % n);
            }
            Mutation::Duplicate(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::Swap(a, b) => lines.swap(a % n, b % n),
            Mutation::Rename(a, b) => {
                let names = declared(&lines);
                if names.len() >= 2 {
                    let (from, to) = (
                        names[a % names.len()].clone(),
                        names[b % names.len()].clone(),
                    );
                    for l in &mut lines {
                        *l = rename(l, &from, &to);
                    }
                }
            }
        }
    }
    lines.join("\n")
}

/// Declarations of the generated programs: two force tasks on one spring,
/// a velocity task, the wrist sensor, and functions that take them.
const PRELUDE: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
sensor ft = force_torque(period: 2 ms, delay: 0 ms, bandwidth: 500/s)
world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }
task a in base { z: force(1 N, stiffness: 2000 N/m) }
task t in base { z: force(2 N, stiffness: 2000 N/m) }
task v in base { x: velocity(2 mm/s) }
fn hold(x) { with x { wait 20 ms } }
fn set(x, f) { x.z.setpoint = f }
fn pick(k) {
 if k { return a }
 return t
}
fn sw(x) { switch x.z to position }
fn go(x) { with x { move lin to trans(1 mm, 0 mm, 1 mm) speed 20 mm/s } }
fn tare(s) { zero s over 10 ms }
fn twice(x) { hold(x)
 hold(x) }
fn read(x) { return x.z.setpoint }
";

/// A statement for the top level, outside any `with`.
fn outside() -> BoxedStrategy<String> {
    let task = prop_oneof![
        Just("a"),
        Just("t"),
        Just("v"),
        Just("b"),
        Just("pick(true)")
    ];
    prop_oneof![
        task.clone().prop_map(|x| format!("hold({x})")),
        task.clone().prop_map(|x| format!("twice({x})")),
        task.clone().prop_map(|x| format!("go({x})")),
        prop_oneof![Just("a"), Just("t"), Just("b")].prop_map(|x| format!("print(read({x}))")),
        Just("let c = pick(false)".to_string()),
        Just("b = pick(false)".to_string()),
        Just("tare(ft)".to_string()),
        Just("wait 10 ms".to_string()),
        Just("move lin to trans(0 mm, 1 mm, 2 mm)".to_string()),
        Just("move ptp to trans(0 mm, 0 mm, 1 mm)".to_string()),
        Just("print(force.z)".to_string()),
    ]
    .boxed()
}

/// A statement inside `with x`, for a task `x` with a force axis z (or,
/// with `force` false, a task of position and velocity axes).
fn inside(x: &'static str, force: bool) -> BoxedStrategy<String> {
    let any = prop_oneof![
        Just("wait 10 ms".to_string()),
        Just("move lin to trans(1 mm, 1 mm, 3 mm) speed 30 mm/s".to_string()),
        Just("print(force.z)".to_string()),
        Just("tare(ft)".to_string()),
        Just(format!("sw({x})")),
        Just(format!("switch {x}.x to velocity(1 mm/s)")),
        Just("wait until force.z > 0.5 N timeout 50 ms else { print(time) }".to_string()),
    ];
    if !force {
        return prop_oneof![any, Just("move ptp to trans(0 mm, 2 mm, 0 mm)".to_string())].boxed();
    }
    prop_oneof![
        3 => any,
        1 => Just(format!("set({x}, 3 N)")),
        1 => Just(format!("{x}.z.setpoint = 2 N")),
        1 => Just(format!("print(read({x}))")),
        1 => Just(format!("switch {x}.z to impedance(k_rel: 1, stiffness: 2000 N/m)")),
        1 => Just(format!("{x}.z.c = 40/s")),
    ]
    .boxed()
}

/// A `with` block of generated statements.
fn with_block() -> BoxedStrategy<String> {
    prop_oneof![
        Just(("a", true)),
        Just(("t", true)),
        Just(("b", true)),
        Just(("v", false))
    ]
    .prop_flat_map(|(x, force)| {
        prop::collection::vec(inside(x, force), 0..5)
            .prop_map(move |body| format!("with {x} {{\n{}\n}}", body.join("\n")))
    })
    .boxed()
}

/// A function of a task parameter `y` whose body is a `with y` block.
fn function(n: usize) -> BoxedStrategy<String> {
    prop::collection::vec(inside("y", true), 0..4)
        .prop_map(move |body| format!("fn g{n}(y) {{\n with y {{\n{}\n }}\n}}", body.join("\n")))
        .boxed()
}

fn generated() -> impl Strategy<Value = String> {
    let stmt = prop_oneof![
        3 => outside(),
        3 => with_block(),
        1 => prop_oneof![Just("a"), Just("t"), Just("b")].prop_map(|x| format!("g0({x})")),
        1 => prop_oneof![Just("a"), Just("t")].prop_map(|x| format!("g1({x})")),
        // now and then something the checker must refuse
        1 => prop_oneof![
            Just("a.z.setpoint = 2 N".to_string()),
            Just("with a { t.z.setpoint = 2 N }".to_string()),
            Just("with a { move ptp to trans(0 mm, 0 mm, 1 mm) }".to_string()),
        ],
    ];
    (function(0), function(1), prop::collection::vec(stmt, 1..8)).prop_map(|(g0, g1, stmts)| {
        format!(
            "{PRELUDE}{g0}\n{g1}\nlet b = pick(true)\n{}\n",
            stmts.join("\n")
        )
    })
}

proptest! {
    // the shipped programs run long: few cases, each up to the cycle cap
    #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_programs_the_checker_accepts_run_without_an_internal_error(
        which in any::<usize>(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let programs = shipped();
        let text = mutate(&programs[which % programs.len()], &mutations);
        runs_without_internal_error(&text)?;
    }

}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn generated_programs_the_checker_accepts_run_without_an_internal_error(text in generated()) {
        runs_without_internal_error(&text)?;
    }
}
