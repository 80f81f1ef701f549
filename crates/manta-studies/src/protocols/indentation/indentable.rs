//! What the indentation driver needs from a model of the cell beyond a
//! [`StructuralModel`], so the same driver runs the shell and the solid model.

use manta_model::{ShellModel, StructuralModel};

/// A cell model the indentation test can drive (see [`super::run_model`]).
pub trait Indentable: StructuralModel {
    /// Displacement of the shell mid-surface nodes (3 per node of the cell's `DesignMesh`),
    /// for the result files.
    fn surface_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64>;
}

impl Indentable for ShellModel {
    fn surface_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        self.full_displacement(u, lambda)
    }
}
