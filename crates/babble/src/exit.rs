//! Error reporting and exit codes: one line for the error, then its cause chain.

use std::process::ExitCode;

/// A usage or configuration error (exit code 2), as opposed to a runtime failure (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Whether `err` (or anything in its chain) is a usage/configuration error.
fn is_usage(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.is::<UsageError>()
            || e.is::<babble_lab::config::ConfigError>()
            || matches!(e.downcast_ref::<babble_lab::Error>(), Some(babble_lab::Error::Config(_)))
    })
}

/// Prints `err` and its causes to stderr and returns the exit code for it.
pub fn report(err: &anyhow::Error) -> ExitCode {
    eprintln!("error: {err}");
    for cause in err.chain().skip(1) {
        eprintln!("  caused by: {cause}");
    }
    if is_usage(err) { ExitCode::from(2) } else { ExitCode::from(1) }
}
