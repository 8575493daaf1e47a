use clap::error::{ContextKind, ContextValue};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    restore_default_sigpipe();
    let cli = match shutter_fmu::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: clap's own text on stdout.
            print!("{e}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // One line naming the problem, like every other error of the command.
            let text = e.to_string();
            let mut lines = text.lines();
            let mut first = lines.next().unwrap_or("invalid command line").trim_start_matches("error: ").to_string();
            // "the following required arguments were not provided:" names them on the lines after.
            if first.ends_with(':') {
                let named: Vec<&str> = lines.take_while(|l| !l.trim().is_empty()).map(str::trim).collect();
                first = format!("{} {}", first, named.join(", "));
            }
            // clap lists a choice's values on a line of their own: they belong in the one line.
            let allowed = match e.get(ContextKind::ValidValue) {
                Some(ContextValue::Strings(values)) if !first.contains("possible values") => format!(": allowed {}", values.join(", ")),
                _ => String::new(),
            };
            eprintln!("shutter-fmu: error: {first}{allowed} (see --help)");
            return ExitCode::from(2);
        }
    };
    match shutter_fmu::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("shutter-fmu: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Rust ignores SIGPIPE, so a closed pipe (`shutter-fmu params | head -1`) turns every print into
/// a panic. A command line tool should end quietly instead, as `cat` does: the default action.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
