//! `modes`: the linearised natural frequencies, damping ratios and mode shapes, as a table or JSON.

use super::{input_error, ParameterArgs};
use crate::error::Result;
use clap::Args;
use shutter_model::analysis::modes::{self, ModalAnalysis, Whirl, MAX_SPEED_RAD_S};

#[derive(Debug, Args)]
pub(super) struct ModesArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
    /// Shaft angle α at which the rotating tilt inertia is taken [rad]; default initial.angle.
    #[arg(long, value_name = "RAD", allow_hyphen_values = true)]
    angle: Option<f64>,
    /// Shaft speed for the gyroscopic term [rad/s], |W| ≤ 1e4.
    #[arg(long, default_value_t = 0.0, value_name = "W", allow_hyphen_values = true)]
    speed: f64,
    /// Print JSON (modes and derived bearing values) instead of a table.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(a: ModesArgs) -> Result<()> {
    // Checked here, before the parameters, so that the message names the option: a NaN angle would
    // otherwise reach the mass matrix and be blamed on the inertias.
    if let Some(angle) = a.angle.filter(|v| !v.is_finite()) {
        return Err(input_error(format!("--angle = {angle} is out of range: allowed any finite value [rad]")));
    }
    if a.speed.is_nan() || a.speed.abs() > MAX_SPEED_RAD_S {
        return Err(input_error(format!(
            "--speed = {} is out of range: allowed -{MAX_SPEED_RAD_S} ≤ value ≤ {MAX_SPEED_RAD_S} [rad/s]",
            a.speed
        )));
    }
    let p = a.parameters.load()?;
    let analysis = modes::analyse(&p, a.angle.unwrap_or(p.initial.angle), a.speed)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&analysis).map_err(|e| input_error(e.to_string()))?);
    } else {
        print!("{}", modes_table(&analysis));
    }
    Ok(())
}

fn modes_table(a: &ModalAnalysis) -> String {
    let d = &a.derived;
    let mut s = String::new();
    s += &format!("Hertz constants: inner {:.4e}, outer {:.4e}, ball K_b {:.4e} N/m^1.5\n", d.hertz.inner, d.hertz.outer, d.hertz.ball);
    s += &format!(
        "preload ball load Q0 {:.4} N, deflection δ0 {:.4e} m, ball stiffness k_b {:.4e} N/m, cage ratio κ_c {:.5}\n",
        d.ball_preload_n, d.preload_deflection_m, d.ball_stiffness_n_per_m, d.cage_ratio
    );
    s += &format!(
        "pair stiffness: axial {:.4e} N/m, radial {:.4e} N/m, tilt {:.4e} N·m/rad\n\n",
        d.pair_axial_stiffness_n_per_m, d.pair_radial_stiffness_n_per_m, d.pair_tilt_stiffness_n_m_per_rad
    );
    s += &format!(
        "at shaft angle {} rad and speed {} rad/s; damped values and whirl at that speed\n\n",
        a.shaft_angle_rad, a.shaft_speed_rad_s
    );
    s += "mode  frequency [Hz]  damping ratio  damped [Hz]  whirl     kind           shape [x, y, z, θy, θz]\n";
    for (i, m) in a.modes.iter().enumerate() {
        let shape: Vec<String> = m.shape.iter().map(|v| format!("{v:+.3}")).collect();
        let whirl = match m.whirl {
            Some(Whirl::Forward) => "forward",
            Some(Whirl::Backward) => "backward",
            None => "-",
        };
        s += &format!(
            "{:>4}  {:>14.3}  {:>13.4}  {:>11.3}  {:<8}  {:<13}  [{}]\n",
            i + 1,
            m.frequency_hz,
            m.damping_ratio,
            m.damped_frequency_hz,
            whirl,
            m.kind,
            shape.join(", ")
        );
    }
    s
}
