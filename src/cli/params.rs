//! `params`: the parameter table with its defaults, as plain text or Markdown (README's table).

use crate::error::Result;
use clap::Args;
use shutter_model::rotor::parameters::{Parameters, PARAMETER_TABLE};

#[derive(Debug, Args)]
pub(super) struct ParamsArgs {
    /// Print a Markdown table instead of plain text.
    #[arg(long)]
    markdown: bool,
}

pub(super) fn run(a: ParamsArgs) -> Result<()> {
    print!("{}", parameter_listing(a.markdown));
    Ok(())
}

/// The parameter table with defaults, as plain text or Markdown.
pub fn parameter_listing(markdown: bool) -> String {
    let defaults = Parameters::default();
    let mut s = String::new();
    if markdown {
        s += "| name | unit | default | allowed | meaning |\n|---|---|---|---|---|\n";
    }
    for spec in PARAMETER_TABLE {
        let default = spec.format((spec.get)(&defaults));
        if markdown {
            s += &format!("| `{}` | {} | {} | {} | {} |\n", spec.name, spec.unit, default, spec.allowed(), spec.description);
        } else {
            s += &format!("{:<26} {:<10} {:<14} {:<28} {}\n", spec.name, spec.unit, default, spec.allowed(), spec.description);
        }
    }
    s
}
