//! manta-linalg: sparse symmetric linear algebra for the manta nonlinear shell toolkit.
//!
//! * [`SparsityPattern`] / [`Assembler`]: node-blocked upper-CSC patterns and deterministic
//!   parallel finite-element assembly of energy, gradient and Hessian over node-disjoint parts.
//! * [`SymmetricMatrix`]: symmetric matrix on a pattern (mat-vec, Dirichlet elimination).
//! * [`LdltSolver`]: sparse `P A P^T = L D L^T` (faer, AMD once per pattern) with Sylvester
//!   inertia and relative zero-pivot detection.
//! * [`solve_low_rank_updated`] / [`inertia_low_rank_updated`]: Woodbury solves and inertia of
//!   `K + G C G^T`.
//! * [`eigenvalues_near_zero`]: shift-invert block iteration for the eigenvalues nearest zero.

mod assembly;
pub mod dense;
mod eigen;
mod error;
mod ldlt;
mod lowrank;
mod matrix;
mod partition;
mod pattern;
pub mod phases;

pub use assembly::{with_assembly_threads, Assembler, LocalContribution};
pub use eigen::{eigenvalues_near_zero, eigenvalues_near_zero_of, EigenEstimate};
pub use error::{set_diagnostic_dofs_per_node, LinalgError};
pub use ldlt::{FactorKind, Inertia, LdltSolver, DEFAULT_SINGULAR_TOLERANCE};
pub use lowrank::{inertia_low_rank_updated, solve_low_rank_updated, LowRankTerm};
pub use matrix::SymmetricMatrix;
pub use pattern::SparsityPattern;
pub use phases::{Phase, PhaseTotals};

#[cfg(test)]
mod tests;
