//! The command line from Python: `cadent._cadent.cli_main(argv)` runs
//! [`cadent::cli::main_with`], the code of the `cadent` binary, so the
//! package's `cadent` script and `python -m cadent` are the binary.

use crate::errors::guard;
use pyo3::prelude::*;
use std::process::ExitCode;

/// Runs the command line with `argv` (the program name first) and returns
/// its exit code (0 success, 2 bad input, 1 other failures). The GIL is
/// released while it runs. With `own_process` (the `cadent` script and
/// `python -m cadent`, where the command is the whole process), SIGINT and
/// SIGPIPE have the binary's default dispositions meanwhile (Ctrl-C stops
/// it, a closed pipe ends it quietly); Python's handlers are restored
/// afterwards.
#[pyfunction]
#[pyo3(signature = (argv, own_process=false))]
pub fn cli_main(py: Python<'_>, argv: Vec<String>, own_process: bool) -> PyResult<i32> {
    guard("the cadent command", || {
        let code = py.detach(|| {
            let _signals = own_process.then(Signals::default_dispositions);
            cadent::cli::main_with(argv)
        });
        Ok((0..=255u8)
            .find(|&n| ExitCode::from(n) == code)
            .map_or(1, i32::from))
    })
}

/// The signal dispositions Python had, restored on drop.
struct Signals {
    #[cfg(unix)]
    saved: [(libc::c_int, libc::sighandler_t); 2],
}

impl Signals {
    #[cfg(unix)]
    fn default_dispositions() -> Signals {
        let mut saved = [(libc::SIGINT, 0), (libc::SIGPIPE, 0)];
        for (sig, old) in saved.iter_mut() {
            // SAFETY: installing the default disposition is async-signal-safe
            // and the old handler is restored on drop.
            *old = unsafe { libc::signal(*sig, libc::SIG_DFL) };
        }
        Signals { saved }
    }

    #[cfg(not(unix))]
    fn default_dispositions() -> Signals {
        Signals {}
    }
}

impl Drop for Signals {
    fn drop(&mut self) {
        #[cfg(unix)]
        for (sig, old) in self.saved {
            if old != libc::SIG_ERR {
                // SAFETY: restores the handler `signal` returned.
                unsafe {
                    libc::signal(sig, old);
                }
            }
        }
    }
}
