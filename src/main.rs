//! The `drmap` command line (SPEC §7).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
