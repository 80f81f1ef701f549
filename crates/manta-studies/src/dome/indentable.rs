//! What the indentation driver needs from a model of the cell, so the same driver runs the
//! shell and the solid model.

use manta_model::ShellModel;
use manta_solvers::{Problem, ProblemError};

use crate::StudyError;

/// A cell model the indentation test can drive (see [`super::indentation::run_model`]).
pub trait Indentable: Problem {
    /// Residual at every DOF, fixed ones included (minus the support reactions).
    fn reactions(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError>;
    /// Total strain energy (mJ).
    fn strain_energy_mj(&self, u: &[f64], lambda: f64) -> Result<f64, StudyError>;
    /// Displacement of every model DOF, fixed ones at `lambda * ubar`.
    fn full_displacement_of(&self, u: &[f64], lambda: f64) -> Vec<f64>;
    /// Displacement of the shell mid-surface nodes (3 per node of the cell's `DesignMesh`),
    /// for the result files.
    fn surface_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64>;
    /// Number of nodes of the model.
    fn node_count(&self) -> usize;
}

impl Indentable for ShellModel {
    fn reactions(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        self.full_residual(u, lambda)
    }
    fn strain_energy_mj(&self, u: &[f64], lambda: f64) -> Result<f64, StudyError> {
        let (m, b) = self.strain_energy(u, lambda)?;
        Ok(m + b)
    }
    fn full_displacement_of(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        self.full_displacement(u, lambda)
    }
    fn surface_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        self.full_displacement(u, lambda)
    }
    fn node_count(&self) -> usize {
        self.num_nodes()
    }
}
