//! What the studies, the deck runner and the integrators ask a structural model beside its
//! residual and tangent ([`Problem`]): one interface, answered by the shell and the solid
//! model alike.

use manta_linalg::SymmetricMatrix;
use manta_solvers::{Problem, ProblemError};

use crate::solid::SolidModel;
use crate::{ModelError, ShellModel};

/// A structural model: 3 displacement DOFs per node, some fixed at `lambda * ubar`.
pub trait StructuralModel: Problem {
    /// Number of nodes.
    fn node_count(&self) -> usize;
    /// Displacement of every DOF, the fixed ones at `lambda * ubar`.
    fn full_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64>;
    /// Internal minus external force at every DOF, fixed ones included (there it is minus the
    /// support reaction).
    fn full_residual(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError>;
    /// Total strain energy (mJ = N mm).
    fn total_strain_energy(&self, u: &[f64], lambda: f64) -> Result<f64, ModelError>;
    /// Consistent mass matrix (tonne) on the tangent's pattern.
    fn consistent_mass(&self) -> SymmetricMatrix;
}

impl StructuralModel for ShellModel {
    fn node_count(&self) -> usize {
        self.num_nodes()
    }
    fn full_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        ShellModel::full_displacement(self, u, lambda)
    }
    fn full_residual(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        ShellModel::full_residual(self, u, lambda)
    }
    /// Membrane plus bending energy.
    fn total_strain_energy(&self, u: &[f64], lambda: f64) -> Result<f64, ModelError> {
        let (membrane, bending) = self.strain_energy(u, lambda)?;
        Ok(membrane + bending)
    }
    fn consistent_mass(&self) -> SymmetricMatrix {
        ShellModel::consistent_mass(self)
    }
}

impl StructuralModel for SolidModel {
    fn node_count(&self) -> usize {
        self.num_nodes()
    }
    fn full_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        SolidModel::full_displacement(self, u, lambda)
    }
    fn full_residual(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        SolidModel::full_residual(self, u, lambda)
    }
    fn total_strain_energy(&self, u: &[f64], lambda: f64) -> Result<f64, ModelError> {
        self.strain_energy(u, lambda)
    }
    fn consistent_mass(&self) -> SymmetricMatrix {
        SolidModel::consistent_mass(self)
    }
}
