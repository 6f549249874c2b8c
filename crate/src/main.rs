//! The native `squadgen` command: one subcommand per pipeline stage.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
