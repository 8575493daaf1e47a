use clap::error::{ContextKind, ContextValue};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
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
            let first = text.lines().next().unwrap_or("invalid command line").trim_start_matches("error: ");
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
