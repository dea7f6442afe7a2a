//! The `cadent` binary: see `cadent --help` (the command line is
//! [`cadent::cli`], which the Python package's `cadent` command runs too).

fn main() -> std::process::ExitCode {
    // SAFETY: called first, before any thread exists; restores the default
    // disposition of SIGPIPE (Rust ignores it, which makes println! panic
    // when a pipe closes early).
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cadent::cli::main()
}
