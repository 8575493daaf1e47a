//! The rotor: the shutter's shaft on its two bearings, as docs/model.md §1–§8 state it. Its parameter
//! table, the ball-contact loop, the speed profile, the imbalance excitation, the equations of motion,
//! the force-plate outputs, and the simulation that integrates them. Imports `numerics` only.

pub mod bearing;
pub mod drive;
pub mod dynamics;
pub mod exchange;
pub mod excitation;
pub mod outputs;
pub mod parameters;
pub mod reads;
pub mod simulation;
