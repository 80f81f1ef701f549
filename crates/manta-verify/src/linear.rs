//! Linear (small-displacement) solution: one Newton step from the reference state,
//! `K(0) u = lambda f`.

use manta_linalg::{LdltSolver, LowRankTerm};
use manta_model::ShellModel;
use manta_solvers::Problem;

/// Solves the linearised problem at load factor `lambda`; returns the displacements.
pub fn linear_solution(model: &mut ShellModel, lambda: f64) -> Result<Vec<f64>, String> {
    let n = model.num_dofs();
    let zero = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    model
        .residual(&zero, lambda, &mut r, &mut q)
        .map_err(|e| e.to_string())?;
    let pattern = model.pattern();
    let mut values = vec![0.0; pattern.nnz()];
    let mut low_rank: Vec<LowRankTerm> = Vec::new();
    model
        .tangent(&zero, lambda, &mut values, &mut low_rank)
        .map_err(|e| e.to_string())?;
    let mut solver = LdltSolver::new(&pattern).map_err(|e| e.to_string())?;
    solver.set_parallel(false);
    solver.factorize(&values).map_err(|e| e.to_string())?;
    for v in r.iter_mut() {
        *v = -*v;
    }
    solver.solve_in_place(&mut r).map_err(|e| e.to_string())?;
    Ok(r)
}
