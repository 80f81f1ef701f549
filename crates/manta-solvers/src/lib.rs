//! manta-solvers: nonlinear equilibrium solvers for manta (units mm / N / MPa).
//!
//! * [`Problem`]: residual `r(u, λ) = ∂Π/∂u`, load vector `q = -∂r/∂λ`, tangent
//!   `K = ∂r/∂u` (+ low-rank terms);
//! * [`StepConstraint`]: scalar constraints `g(u, λ) = 0` closing the bordered Newton
//!   system (load, displacement, arc-length, volume, ...);
//! * [`newton_solve`] / [`newton_corrector`]: (bordered) Newton with line search;
//! * [`trace_path`]: continuation with adaptive steps, inertia monitoring, critical point
//!   location/classification and branch switching;
//! * [`stability_certificate`]: inertia and near-zero eigenvalues at an equilibrium;
//! * [`minimize_energy`]: shifted Newton to a local minimum of the potential (jumps to the
//!   next stable state);
//! * [`flow_to_rest`]: the overdamped snap, a gradient flow with error control to the
//!   stable state it rests in (jumps whose landing does not depend on the minimiser's steps);
//! * [`follow_stable_path`]: the stable path of a quasi-static test (load steps, leaving
//!   unstable states, snap-back traces, jumps), with a typed end.

pub mod arc_length;
pub mod broyden;
pub mod constraint;
pub mod critical;
mod eigen;
pub mod error;
pub mod flow;
pub mod fold;
mod lbfgs;
pub mod line_search;
pub mod linear;
pub mod minimize;
mod negative_curvature;
pub mod newton;
pub mod path;
pub mod problem;
mod secant;
pub mod stability;
pub mod stable_path;

pub use arc_length::{ArcLengthConstraint, ArcLengthKind};
pub use broyden::BroydenSteps;
pub use constraint::{
    ConstraintValue, DofControl, HyperplaneConstraint, LoadControl, StepConstraint,
};
pub use critical::{CriticalKind, CriticalPoint, Detection};
pub use error::{ProblemError, SolveError};
pub use flow::{flow_to_rest, FlowOptions, FlowReport};
pub use fold::FoldAnticipation;
pub use line_search::LineSearchOptions;
pub use linear::linear_response;
pub use minimize::{minimize_energy, MinimizeOptions, MinimizeReport};
pub use newton::{newton_corrector, newton_solve, NewtonOptions, NewtonReport};
pub use path::{
    trace_path, ConstraintFactory, CustomStep, PathControl, PathOptions, PathPoint, PathResult,
    StepDecision, Termination,
};
pub use problem::Problem;
pub use stability::{stability_certificate, StabilityCertificate, StabilityOptions};
pub use stable_path::{
    follow_stable_path, Arrival, JumpCause, SegmentFactorizations, SnapBackTracing, StablePath,
    StablePathEnd, StablePathOptions, StablePoint,
};
