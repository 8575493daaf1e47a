//! The shutter → telescope-pointing chain computed without FMI: the reference the co-simulation
//! engines are checked against. The shutter's plate loads are sampled on a fine grid and drive the
//! pointing model as straight lines between samples (which it integrates exactly), so the only
//! approximation is that interpolation, O(h²) with h the inner step, against the engines' one-step lag.

use crate::error::{Error, Result};
use crate::pointing::{PointingModel, PointingParameters};
use crate::rotor::drive::SpeedProfile;
use crate::rotor::parameters::Parameters;
use crate::rotor::simulation::Simulation;

/// One output sample of the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSample {
    pub time_s: f64,
    /// Fx, Fy, Fz [N], Mx, My, Mz [N·m] on the mount.
    pub loads: [f64; 6],
    pub los_arcsec: [f64; 2],
    pub rms_arcsec: [f64; 2],
    pub ree80_arcsec: f64,
    pub ellipticity: f64,
    pub ree80_ok: bool,
    pub ellipticity_ok: bool,
}

/// Column names of [`ChainSample`] in CSV order (the FMUs' variable names).
pub const CHAIN_COLUMNS: [&str; 15] = [
    "time",
    "Fx",
    "Fy",
    "Fz",
    "Mx",
    "My",
    "Mz",
    "los.x",
    "los.y",
    "jitter.rms_x",
    "jitter.rms_y",
    "psf.ree80",
    "psf.ellipticity",
    "psf.ree80_ok",
    "psf.ellipticity_ok",
];

impl ChainSample {
    pub fn to_row(&self) -> [f64; 15] {
        let l = self.loads;
        [
            self.time_s,
            l[0],
            l[1],
            l[2],
            l[3],
            l[4],
            l[5],
            self.los_arcsec[0],
            self.los_arcsec[1],
            self.rms_arcsec[0],
            self.rms_arcsec[1],
            self.ree80_arcsec,
            self.ellipticity,
            self.ree80_ok as u8 as f64,
            self.ellipticity_ok as u8 as f64,
        ]
    }
}

/// Runs the built-in shutter stroke into the pointing model from 0 to `stop_s`, sampled every
/// `output_s`, with the coupling refined to `inner_s` (a divisor of `output_s`).
pub fn run(shutter: &Parameters, pointing: &PointingParameters, stop_s: f64, output_s: f64, inner_s: f64) -> Result<Vec<ChainSample>> {
    let per_output = (output_s / inner_s).round();
    if !(stop_s.is_finite() && stop_s > 0.0)
        || !(output_s > 0.0 && inner_s > 0.0)
        || (per_output * inner_s - output_s).abs() > 1e-9 * output_s
    {
        return Err(Error::Input(format!(
            "chain: stop {stop_s} s, output step {output_s} s and inner step {inner_s} s: all must be > 0 and the output step a multiple of the inner step"
        )));
    }
    let per_output = per_output as usize;
    let mut sim = Simulation::new(shutter, SpeedProfile::trapezoid(&shutter.drive))?;
    let mut model = PointingModel::new(pointing).map_err(|e| Error::Input(e.to_string()))?;
    let loads_of = |sim: &Simulation| {
        let o = sim.outputs();
        [o.force_n[0], o.force_n[1], o.force_n[2], o.moment_n_m[0], o.moment_n_m[1], o.moment_n_m[2]]
    };
    let sample = |t: f64, loads: [f64; 6], model: &PointingModel| {
        let jitter = model.jitter();
        let psf = model.psf();
        ChainSample {
            time_s: t,
            loads,
            los_arcsec: model.los_arcsec(),
            rms_arcsec: [jitter.rms_x_arcsec, jitter.rms_y_arcsec],
            ree80_arcsec: psf.ree80_arcsec,
            ellipticity: psf.ellipticity,
            ree80_ok: psf.ree80_within_budget,
            ellipticity_ok: psf.ellipticity_within_budget,
        }
    };
    let steps = (stop_s / inner_s).round() as usize;
    let mut loads = loads_of(&sim);
    let mut samples = vec![sample(0.0, loads, &model)];
    for k in 1..=steps {
        let t = k as f64 * inner_s;
        sim.advance_to(t)?;
        let next = loads_of(&sim);
        let slope: [f64; 6] = std::array::from_fn(|j| (next[j] - loads[j]) / inner_s);
        model.step(inner_s, &loads, &slope).map_err(|e| Error::Input(e.to_string()))?;
        loads = next;
        if k % per_output == 0 {
            samples.push(sample(t, loads, &model));
        }
    }
    Ok(samples)
}
