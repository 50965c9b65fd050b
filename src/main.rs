//! The `fprog` command line: see `fprog --help`.

fn main() -> std::process::ExitCode {
    fprog::cli::main()
}
