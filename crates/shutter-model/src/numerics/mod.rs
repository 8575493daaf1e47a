//! Time integration, generic over the system integrated (the `OdeSystem` trait): fixed-step RK4 and
//! adaptive Dormand–Prince 5(4) with dense output, their sample clock and error control. The bottom
//! layer: imports nothing of the crate.

pub mod solver;
