//! The `cadent` binary: see `cadent --help`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
