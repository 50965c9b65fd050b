//! `fprog test` as a robot programmer uses it on a folder of their own
//! programs (bless, pass, a changed set point, a syntax error, the JUnit
//! report, the skip marker, exit statuses); the repository's own programs
//! tested with it against `tests/golden/`; the standard library built into
//! the binary, proved by a copy of the binary run outside the source tree;
//! and `fprog run`'s closing line at a terminal.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fprog_in(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fprog"));
    c.current_dir(dir)
        .env_remove("FPROG_STDLIB")
        .env("NO_COLOR", "1");
    c
}

/// A fresh temporary folder for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-user-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

/// A force step on the decoupled plant: the task's set point is `f` (N).
fn press(f: &str) -> String {
    format!(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
world {{
    spring(axis: z, at: 0 mm, stiffness: 1000 N/m)
}}
task press in base {{
    z: force({f} N, stiffness: 1000 N/m, c: 50/s)
}}
with press {{
    wait 300 ms
    assert(force.z > 0.5 N, \"no contact force\")
}}
"
    )
}

/// A move in position control along x.
const MOVE: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
move lin to base * trans(20 mm, 0 mm, 0 mm) speed 100 mm/s
print(\"moved\")
";

fn test_in(dir: &Path, args: &[&str]) -> (Output, String) {
    let out = fprog_in(dir)
        .arg("test")
        .args(args)
        .output()
        .expect("fprog runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    (out, stdout)
}

fn summary(stdout: &str) -> &str {
    stdout.lines().last().unwrap_or("")
}

/// The `<testcase>` names and whether each has a `<failure>`, read with an
/// XML parser (so the report is well-formed XML).
fn junit_cases(path: &Path) -> Vec<(String, bool)> {
    use quick_xml::events::Event;
    let text = std::fs::read_to_string(path).expect("the JUnit report");
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut cases: Vec<(String, bool)> = Vec::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                b"testcase" => {
                    let name = e
                        .try_get_attribute("name")
                        .expect("attributes")
                        .expect("a name");
                    let name = name
                        .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .expect("text")
                        .into_owned();
                    cases.push((name, false));
                }
                b"failure" => cases.last_mut().expect("inside a testcase").1 = true,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    cases
}

#[test]
fn bless_pass_then_catch_a_changed_set_point_and_a_syntax_error() {
    let dir = temp_dir("cycle");
    std::fs::write(dir.join("press.fprog"), press("1")).unwrap();
    std::fs::write(dir.join("move.fprog"), MOVE).unwrap();

    // No golden trace yet: both fail, and say how to make one.
    let (out, stdout) = test_in(&dir, &[]);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert_eq!(stdout.matches(": no golden").count(), 2, "{stdout}");
    assert_eq!(summary(&stdout), "0 passed, 2 failed");

    let (out, stdout) = test_in(&dir, &["--bless"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert_eq!(
        stdout.matches("blessed (new golden trace)").count(),
        2,
        "{stdout}"
    );
    assert!(dir.join("press.golden.mcap").is_file());
    assert!(dir.join("move.golden.mcap").is_file());

    let (out, stdout) = test_in(&dir, &[]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("./move.fprog: ok\n"), "{stdout}");
    assert!(stdout.contains("./press.fprog: ok\n"), "{stdout}");
    assert_eq!(summary(&stdout), "2 passed, 0 failed");

    // Blessing again rewrites nothing.
    let before = std::fs::read(dir.join("press.golden.mcap")).unwrap();
    let (out, stdout) = test_in(&dir, &["--bless"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert_eq!(
        stdout.matches("golden trace unchanged").count(),
        2,
        "{stdout}"
    );
    assert_eq!(
        before,
        std::fs::read(dir.join("press.golden.mcap")).unwrap()
    );

    // A changed set point: the force set point is the first signal to differ.
    std::fs::write(dir.join("press.fprog"), press("1.2")).unwrap();
    let (out, stdout) = test_in(&dir, &[]);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let line = stdout
        .lines()
        .skip_while(|l| !l.starts_with("./press.fprog: differs"))
        .nth(1)
        .unwrap_or_else(|| panic!("no difference reported:\n{stdout}"));
    assert!(
        line.contains("/fprog/axes f_des.z at t = ") && line.contains("golden 1"),
        "{line}"
    );
    assert!(line.contains("actual 1.2"), "{line}");
    assert!(stdout.contains("./move.fprog: ok\n"), "{stdout}");
    assert_eq!(summary(&stdout), "1 passed, 1 failed");

    // A wide enough tolerance accepts it (0.2 N and 0.2 mm of the spring).
    let (out, stdout) = test_in(&dir, &["--abs", "0.5", "--rel", "0"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");

    // A syntax error: the program fails with its diagnostic.
    std::fs::write(
        dir.join("press.fprog"),
        press("1").replace("wait 300 ms", "wait 300 ms {"),
    )
    .unwrap();
    let junit = dir.join("report.xml");
    let (out, stdout) = test_in(&dir, &["--junit", junit.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("./press.fprog: failed\n"), "{stdout}");
    assert!(stdout.contains("press.fprog:"), "{stdout}");
    assert!(
        stdout.contains("fprog::syntax") || stdout.contains("expected"),
        "{stdout}"
    );

    // Three cases in the report: a skipped third program makes the third.
    std::fs::write(
        dir.join("later.fprog"),
        format!("// fprog test: skip\n{MOVE}"),
    )
    .unwrap();
    let (out, stdout) = test_in(&dir, &["--junit", junit.to_str().unwrap(), "--jobs", "1"]);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("./later.fprog: skipped\n"), "{stdout}");
    assert_eq!(summary(&stdout), "1 passed, 1 failed, 1 skipped");
    let cases = junit_cases(&junit);
    assert_eq!(
        cases,
        vec![
            ("./later.fprog".to_owned(), false),
            ("./move.fprog".to_owned(), false),
            ("./press.fprog".to_owned(), true),
        ]
    );
    let text = std::fs::read_to_string(&junit).unwrap();
    assert!(text.contains("<skipped"), "{text}");
}

#[test]
fn a_failing_assert_fails_and_bad_input_has_its_exit_status() {
    let dir = temp_dir("status");
    let failing = press("1").replace("force.z > 0.5 N", "force.z > 5 N");
    std::fs::write(dir.join("weak.fprog"), failing).unwrap();
    let (out, stdout) = test_in(&dir, &["--bless"]);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("./weak.fprog: failed\n"), "{stdout}");
    assert!(stdout.contains("no contact force"), "{stdout}");
    assert!(
        !dir.join("weak.golden.mcap").exists(),
        "a failed run is not blessed"
    );

    // A wrong command line is 2, a missing folder and an unwritable report 4.
    let (out, _) = test_in(&dir, &["--jobs", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let (out, _) = test_in(&dir, &["--abs", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    let (out, _) = test_in(&dir, &["no-such-folder"]);
    assert_eq!(out.status.code(), Some(4));
    std::fs::write(dir.join("weak.fprog"), MOVE).unwrap();
    let (out, stdout) = test_in(&dir, &["--bless", "--junit", "no-such-folder/r.xml"]);
    assert_eq!(out.status.code(), Some(4), "{stdout}");
    // A damaged golden trace cannot be read: 4.
    std::fs::write(dir.join("weak.golden.mcap"), b"not a trace").unwrap();
    let (out, stdout) = test_in(&dir, &[]);
    assert_eq!(out.status.code(), Some(4), "{stdout}");
    // An empty folder has nothing to pass.
    let empty = temp_dir("empty");
    let (out, stdout) = test_in(&empty, &[]);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert_eq!(summary(&stdout), "0 passed, 0 failed");
}

#[test]
fn golden_folder_is_flat_and_refuses_two_programs_of_one_name() {
    let dir = temp_dir("flat");
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::create_dir_all(dir.join("b")).unwrap();
    std::fs::write(dir.join("a/one.fprog"), MOVE).unwrap();
    std::fs::write(dir.join("b/two.fprog"), MOVE).unwrap();
    let (out, stdout) = test_in(&dir, &["--bless", "--golden", "goldens"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(dir.join("goldens/one.mcap").is_file());
    assert!(dir.join("goldens/two.mcap").is_file());
    std::fs::write(dir.join("b/one.fprog"), MOVE).unwrap();
    let (out, _) = test_in(&dir, &["--golden", "goldens"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("would share the golden trace"), "{err}");
}

/// The repository's own programs, tested by `fprog test` against the
/// repository's golden traces (the same comparison as the `golden` module);
/// the hour-long soak skips itself with its first line.
#[test]
fn the_repository_programs_pass_fprog_test() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (out, stdout) = test_in(root, &["programs", "--golden", "tests/golden"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ran = stdout.lines().filter(|l| l.ends_with(": ok")).count();
    assert!(ran >= 28, "only {ran} programs passed:\n{stdout}");
    let skipped = stdout.lines().filter(|l| l.ends_with(": skipped")).count();
    assert_eq!(skipped, 1, "only the soak skips itself:\n{stdout}");
    assert_eq!(
        summary(&stdout),
        format!("{ran} passed, 0 failed, {skipped} skipped")
    );
}

const USES_STD: &str = "use std.manutec_r2
use std.force
robot = manutec_r2(cycle: 2 ms)
move ptp to home
print(\"at home, q1 range\", q1_range)
";

/// A copy of the binary outside the source tree, with a clean environment
/// and no path to the tree, still has `use std.manutec_r2` and `std.force`.
#[test]
fn an_installed_binary_needs_no_source_tree() {
    let prefix = temp_dir("install");
    let bin = prefix.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let fprog = bin.join("fprog");
    std::fs::copy(env!("CARGO_BIN_EXE_fprog"), &fprog).expect("a copy of the binary");
    let work = prefix.join("work");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(work.join("home.fprog"), USES_STD).unwrap();
    let run = |args: &[&str], env: &[(&str, &Path)]| {
        let mut c = Command::new(&fprog);
        c.env_clear().current_dir(&work).args(args);
        for (k, v) in env {
            c.env(k, v);
        }
        // Another test thread forking while the copy was open for writing
        // holds it open in the child until its exec: the kernel then says
        // the file is busy (ETXTBSY) for a moment.
        for _ in 0..100 {
            match c.output() {
                Err(e) if e.raw_os_error() == Some(26) => {
                    std::thread::sleep(std::time::Duration::from_millis(20))
                }
                other => return other.expect("the copied binary runs"),
            }
        }
        panic!("the copied binary stayed busy for 2 s")
    };
    let out = run(&["run", "home.fprog"], &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("at home, q1 range"), "{stdout}");
    let out = run(&["test", "--bless"], &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );

    // The binary names no path to the source tree's stdlib/.
    let bytes = std::fs::read(&fprog).unwrap();
    let tree = format!("{}/stdlib", env!("CARGO_MANIFEST_DIR"));
    assert!(
        !bytes.windows(tree.len()).any(|w| w == tree.as_bytes()),
        "the binary names {tree}"
    );

    // FPROG_STDLIB and --stdlib replace the built-in library whole.
    let empty = prefix.join("empty-stdlib");
    std::fs::create_dir_all(&empty).unwrap();
    let out = run(&["check", "home.fprog"], &[("FPROG_STDLIB", &empty)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no module `std.manutec_r2`"));
    let own = prefix.join("own-stdlib");
    std::fs::create_dir_all(&own).unwrap();
    std::fs::write(
        own.join("manutec_r2.fprog"),
        "let home = joints(0 deg, -30 deg, 60 deg, 0 deg, 60 deg, 0 deg)\nlet q1_range = 1 deg\n",
    )
    .unwrap();
    std::fs::write(own.join("force.fprog"), "let unused = 1 N\n").unwrap();
    let own_flag = own.to_str().unwrap();
    let out = run(
        &["run", "home.fprog", "--stdlib", own_flag],
        &[("FPROG_STDLIB", &empty)],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("q1 range 1 deg") || stdout.contains("q1 range 0.01745"),
        "{stdout}"
    );
}

/// The embedded library is every file of `stdlib/`, byte for byte.
#[test]
fn the_embedded_stdlib_is_the_stdlib_folder() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib");
    let mut on_disk = Vec::new();
    fn walk(dir: &Path, base: &Path, out: &mut Vec<(String, String)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, base, out);
            } else {
                let rel = path
                    .strip_prefix(base)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                let name = rel
                    .strip_suffix(".fprog")
                    .unwrap_or_else(|| panic!("{rel} is not a .fprog file"))
                    .to_owned();
                out.push((name, std::fs::read_to_string(&path).unwrap()));
            }
        }
    }
    walk(&dir, &dir, &mut on_disk);
    on_disk.sort();
    let embedded: Vec<(String, String)> = fprog::check::stdlib::EMBEDDED
        .iter()
        .map(|m| (m.name.to_owned(), m.text.to_owned()))
        .collect();
    assert_eq!(
        embedded, on_disk,
        "add new stdlib files to check::stdlib::EMBEDDED"
    );
}

/// At a terminal a run ends with one line: outcome, simulated and wall
/// time, the trace and its size. Piped, it says nothing.
#[test]
fn run_at_a_terminal_ends_with_one_closing_line() {
    let dir = temp_dir("terminal");
    std::fs::write(dir.join("press.fprog"), press("1")).unwrap();
    let mut cmd = fprog_in(&dir);
    cmd.args(["run", "press.fprog", "--trace", "press.mcap"])
        .env("TERM", "xterm");
    let mut p = rexpect::session::spawn_command(cmd, Some(60_000)).expect("fprog run starts");
    let line = p
        .exp_regex(r"finished: simulated 0\.[0-9] s in [0-9.]+ s wall[^\r\n]*")
        .expect("a closing line")
        .1;
    p.exp_eof().expect("the run ends");
    assert!(line.contains("real time); trace press.mcap ("), "{line}");
    assert!(
        line.ends_with(" kB)") || line.ends_with(" B)") || line.ends_with(" MB)"),
        "{line}"
    );

    let out = fprog_in(&dir)
        .args(["run", "press.fprog", "--trace", "piped.mcap"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A damaged golden trace: `fprog test` says to rewrite it with its own
/// `--bless` (it named the library's environment variable, which `fprog
/// test` does not read), and `--bless` says it replaced a damaged one
/// (it said "new golden trace"). The skip marker is found after a
/// byte-order mark and before a lone CR, as the checker reads such files.
#[test]
fn a_damaged_golden_is_rewritten_with_bless_and_the_skip_marker_reads_any_line_end() {
    let dir = temp_dir("damaged");
    std::fs::write(dir.join("move.fprog"), MOVE).unwrap();
    let (out, stdout) = test_in(&dir, &["--bless"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let golden = dir.join("move.golden.mcap");
    let bytes = std::fs::read(&golden).unwrap();
    std::fs::write(&golden, &bytes[..bytes.len() / 2]).unwrap();
    let (out, stdout) = test_in(&dir, &[]);
    assert_eq!(out.status.code(), Some(4), "{stdout}");
    assert!(
        stdout.contains("is damaged") && stdout.contains("or rewrite it with `fprog test --bless`"),
        "{stdout}"
    );
    let (out, stdout) = test_in(&dir, &["--bless"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("./move.fprog: blessed (changed)")
            && stdout.contains("the golden trace it replaces was damaged"),
        "{stdout}"
    );
    for (name, text) in [
        (
            "bom.fprog",
            "\u{feff}// fprog test: skip\nlet x = 1 N + 1 m\n",
        ),
        ("cr.fprog", "// fprog test: skip\rlet x = 1 N + 1 m\r"),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let (out, stdout) = test_in(&dir, &["--jobs", "1"]);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert_eq!(
        summary(&stdout),
        "1 passed, 0 failed, 2 skipped",
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
