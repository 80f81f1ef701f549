//! Linear (small-displacement) solution: one Newton step from the reference state.

use manta_model::ShellModel;

/// Solves the linearised problem at load factor `lambda`; returns the displacements.
pub fn linear_solution(model: &mut ShellModel, lambda: f64) -> Result<Vec<f64>, String> {
    manta_solvers::linear_response(model, lambda).map_err(|e| e.to_string())
}
