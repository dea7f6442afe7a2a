//! The `cadent` binary: see `cadent --help`.

mod cli;

fn main() -> std::process::ExitCode {
    // SAFETY: called first, before any thread exists; restores the default
    // disposition of SIGPIPE (Rust ignores it, which makes println! panic
    // when a pipe closes early).
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cli::main()
}
