//! `chain`: the shutter's stroke driving the telescope pointing model in-process, without FMI: the
//! reference the co-simulations of the two FMUs are checked against.

use super::{check_positive, ParameterArgs};
use crate::error::Result;
use crate::io::tables::write_table;
use clap::Args;
use shutter_model::pointing::chain::{self, CHAIN_COLUMNS};
use shutter_model::pointing::PointingParameters;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub(super) struct ChainArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Output sample interval [s].
    #[arg(long, default_value_t = 1e-3, value_name = "DT", allow_hyphen_values = true)]
    dt: f64,
    /// Coupling step inside each output interval [s] (loads are straight lines between these).
    #[arg(long, default_value_t = 1e-5, value_name = "DT", allow_hyphen_values = true)]
    inner_dt: f64,
    /// Simulated time [s]; default the end of the exposure window.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// CSV output: time, the six loads, LOS, jitter and PSF figures.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

pub(super) fn run(a: ChainArgs) -> Result<()> {
    let shutter = a.parameters.load()?;
    let pointing = PointingParameters::default();
    let stop = a.duration.unwrap_or(pointing.exposure_start_s + pointing.exposure_duration_s);
    check_positive("--duration", stop, 1e5)?;
    check_positive("--dt", a.dt, stop)?;
    check_positive("--inner-dt", a.inner_dt, a.dt)?;
    let samples = chain::run(&shutter, &pointing, stop, a.dt, a.inner_dt)?;
    write_table(&a.out, &CHAIN_COLUMNS, samples.iter().map(|s| s.to_row()))?;
    let last = samples.last().expect("at least the start sample");
    let verdict = |ok: bool| if ok { "pass" } else { "FAIL" };
    println!(
        "chain over {stop} s: jitter RMS {:.4} mas (x), {:.4} mas (y); PSF R_EE80 {:.5}\" (budget {}\": {}), ellipticity {:.5} (budget {}: {}); wrote {}",
        last.rms_arcsec[0] * 1e3,
        last.rms_arcsec[1] * 1e3,
        last.ree80_arcsec,
        pointing.budget_ree80_arcsec,
        verdict(last.ree80_ok),
        last.ellipticity,
        pointing.budget_ellipticity,
        verdict(last.ellipticity_ok),
        a.out.display()
    );
    Ok(())
}
