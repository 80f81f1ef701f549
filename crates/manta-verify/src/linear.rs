//! Linear (small-displacement) solution: one Newton step from the reference state.

use manta_model::ShellModel;

/// Solves the linearised problem at load factor `lambda`; returns the displacements.
pub fn linear_solution(model: &mut ShellModel, lambda: f64) -> Result<Vec<f64>, String> {
    manta_solvers::linear_response(model, lambda).map_err(|e| e.to_string())
}

/// Load factor of [`linear_compliance`]: small enough that the load-dependent stiffness
/// (follower pressure) vanishes against the elastic one.
pub const COMPLIANCE_LOAD_FACTOR: f64 = 1e-6;

/// Compliance `f . u` (N mm) of the linear response to the model's scaled loads at unit load
/// factor, with the displacement `u` (free dofs) at [`COMPLIANCE_LOAD_FACTOR`] `lambda`:
/// `f . u = -r(0, lambda) . u(lambda) / lambda^2` (`-r(0, lambda)` is the load vector at
/// `lambda`, and both scale with it).
pub fn linear_compliance(model: &mut ShellModel) -> Result<(f64, Vec<f64>), String> {
    use manta_solvers::Problem;
    let lambda = COMPLIANCE_LOAD_FACTOR;
    let n = model.num_dofs();
    let (mut r, mut q) = (vec![0.0; n], vec![0.0; n]);
    model
        .residual(&vec![0.0; n], lambda, &mut r, &mut q)
        .map_err(|e| e.to_string())?;
    let u = linear_solution(model, lambda)?;
    let work = -r.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>() / (lambda * lambda);
    Ok((work, u))
}
