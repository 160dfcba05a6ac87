//! The `drmap` command line (README.md#a-tour-of-the-commands).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
