//! Time integration, generic over the system integrated (the `OdeSystem` trait): fixed-step RK4,
//! adaptive Dormand–Prince 5(4) with dense output, their sample clock and error control, and for
//! stiff systems (`StiffSystem`, which also gives its Jacobian) the Rosenbrock method RODAS4 with
//! the linear algebra of its stages, and the switch between the two kinds as a run goes on. The bottom layer: imports nothing of the crate.

pub mod linear;
pub mod rosenbrock;
pub mod solver;
pub mod switching;
