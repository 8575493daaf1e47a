//! What an engineer reads off the model: linearised modes and the Campbell diagram's frequencies,
//! amplitude spectra with a stated window and scaling, and waterfalls over shaft speed with their
//! order lines. May import `rotor` and `numerics`.

pub mod modes;
pub mod spectrum;
pub mod waterfall;
