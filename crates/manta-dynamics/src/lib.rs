//! manta-dynamics: implicit structural dynamics and modal analysis for manta problems
//! (units mm / N / MPa / tonne / s; energies in N mm = mJ).
//!
//! The semi-discrete equation of motion of any [`manta_solvers::Problem`] with a mass is
//! `M a + C v + r(u, t) = 0` with `r = ∂Π/∂u` the problem's residual (internal minus external
//! forces). Time enters through a [`Loading`] that sets the load factor (and any other
//! time-dependent data, e.g. per-cavity pressures) for a time `t`.
//!
//! * [`scheme`]: generalized-alpha (Chung & Hulbert 1993), Newmark, and an energy-consistent
//!   midpoint scheme with a discrete gradient (Gonzalez 1996);
//! * [`adaptive`]: local error estimate and step-size control;
//! * [`history`]: time histories (tables, ramps, steps, square waves, pulses);
//! * [`damping`]: Rayleigh damping with the *initial* stiffness;
//! * [`viscous`]: rate-dependent internal forces (objective Kelvin–Voigt viscosity);
//! * [`fluid`]: loads of a surrounding liquid (quadratic normal drag, normal added mass);
//! * [`energy`]: energy audit (kinetic, strain, work of loads, dissipated);
//! * [`integrator`]: the time-stepping driver ([`integrate`]);
//! * [`modes`]: natural frequencies and modes about any equilibrium by shift-invert.

pub mod adaptive;
pub mod damping;
pub mod energy;
pub mod error;
pub mod fluid;
pub mod history;
pub mod integrator;
pub mod loading;
pub mod mass;
pub mod modes;
pub mod scheme;
mod settle;
pub mod viscous;

pub use adaptive::AdaptiveOptions;
pub use damping::Rayleigh;
pub use energy::{EnergyAudit, EnergyRecord};
pub use error::DynamicsError;
pub use fluid::{with_added_mass, QuadraticDrag, WettedSurface};
pub use history::History;
pub use integrator::{
    integrate, integrate_with_forces, DynamicOptions, DynamicProblem, DynamicResult, Observation,
    StepRecord,
};
pub use loading::{CavityPressureLoading, LoadFactorLoading, Loading};
pub use mass::Mass;
pub use modes::{natural_frequencies, Mode, ModeOptions};
pub use scheme::Scheme;
pub use viscous::{shell_kelvin_voigt, ViscousForce, ViscousSum};
