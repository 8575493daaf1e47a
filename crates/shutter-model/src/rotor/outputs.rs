//! What the model reports at each instant (docs/model.md §7): the loads a force plate under the housing
//! reads, the shaft's motion and the bearing contact figures. The channel table names them once for
//! CSV headers, plots and the FMU's output variables.

use serde::Serialize;

/// One output channel: structured name, SI unit, meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ChannelSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
}

/// Number of output channels.
pub const CHANNEL_COUNT: usize = 15;

/// The output channels in CSV / FMU order; the first six are the plate loads.
pub static CHANNELS: [ChannelSpec; CHANNEL_COUNT] = [
    ChannelSpec { name: "Fx", unit: "N", description: "axial force on the plate (along the shaft)" },
    ChannelSpec { name: "Fy", unit: "N", description: "radial force on the plate along y" },
    ChannelSpec { name: "Fz", unit: "N", description: "radial force on the plate along z" },
    ChannelSpec { name: "Mx", unit: "N.m", description: "moment on the plate about x (drive reaction −I_p ω̇)" },
    ChannelSpec { name: "My", unit: "N.m", description: "moment on the plate about y, at the plate reference point" },
    ChannelSpec { name: "Mz", unit: "N.m", description: "moment on the plate about z, at the plate reference point" },
    ChannelSpec { name: "shaft.x", unit: "m", description: "axial displacement of the shaft at O" },
    ChannelSpec { name: "shaft.y", unit: "m", description: "radial displacement of the shaft at O along y" },
    ChannelSpec { name: "shaft.z", unit: "m", description: "radial displacement of the shaft at O along z" },
    ChannelSpec { name: "shaft.theta_y", unit: "rad", description: "tilt of the shaft about y" },
    ChannelSpec { name: "shaft.theta_z", unit: "rad", description: "tilt of the shaft about z" },
    ChannelSpec { name: "shaft.angle", unit: "rad", description: "shaft spin angle α" },
    ChannelSpec { name: "shaft.speed", unit: "rad/s", description: "shaft spin speed ω (with ripple)" },
    ChannelSpec {
        name: "bearing.min_deflection",
        unit: "m",
        description: "smallest ball contact deflection δ; ≤ 0 means a ball lost contact",
    },
    ChannelSpec { name: "bearing.max_ball_load", unit: "N", description: "largest ball contact load" },
];

/// Index of the first non-plate channel.
pub const PLATE_CHANNELS: usize = 6;

/// One sample of every output channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Outputs {
    /// Plate force (Fx, Fy, Fz) [N].
    pub force_n: [f64; 3],
    /// Plate moment (Mx, My, Mz) at the reference point [N·m].
    pub moment_n_m: [f64; 3],
    /// q = [x, y, z, θy, θz] [m, m, m, rad, rad].
    pub displacement: [f64; 5],
    pub angle_rad: f64,
    pub speed_rad_s: f64,
    pub min_deflection_m: f64,
    pub max_ball_load_n: f64,
}

impl Outputs {
    /// Values in the order of [`CHANNELS`].
    pub fn to_array(&self) -> [f64; CHANNEL_COUNT] {
        let f = self.force_n;
        let m = self.moment_n_m;
        let q = self.displacement;
        [
            f[0],
            f[1],
            f[2],
            m[0],
            m[1],
            m[2],
            q[0],
            q[1],
            q[2],
            q[3],
            q[4],
            self.angle_rad,
            self.speed_rad_s,
            self.min_deflection_m,
            self.max_ball_load_n,
        ]
    }
}

/// Index of a channel by name.
pub fn channel_index(name: &str) -> Option<usize> {
    CHANNELS.iter().position(|c| c.name == name)
}
