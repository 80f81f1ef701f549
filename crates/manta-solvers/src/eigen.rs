//! Eigenvalues nearest zero of the *full* tangent `A = K + Σ c g gᵀ`.
//!
//! Without low-rank terms this is `manta_linalg::eigenvalues_near_zero` on `K`. With low-rank
//! terms (gas cavities) the same block inverse subspace iteration
//! (`manta_linalg::eigenvalues_near_zero_of`) runs on the operator `A y = K y + Σ c g (g·y)`
//! with Woodbury solves of the held factorisation.

use manta_linalg::{eigenvalues_near_zero, eigenvalues_near_zero_of, EigenEstimate, LinalgError};

use crate::problem::{dot, Tangent};

pub(crate) fn apply_full(t: &Tangent, x: &[f64], y: &mut [f64]) {
    t.matrix.mul_vec(x, y);
    for term in &t.low_rank {
        let s = term.coefficient * dot(&term.vector, x);
        for (yi, gi) in y.iter_mut().zip(&term.vector) {
            *yi += s * gi;
        }
    }
}

/// Eigenpairs of the full tangent nearest zero (see module docs). `tangent` must be
/// factorised.
pub(crate) fn full_tangent_eigen(
    tangent: &Tangent,
    mass: Option<&[f64]>,
    fixed: Option<&[bool]>,
    k: usize,
    iters: usize,
) -> Result<EigenEstimate, LinalgError> {
    if tangent.low_rank.is_empty() {
        return eigenvalues_near_zero(&tangent.matrix, &tangent.solver, mass, fixed, k, iters);
    }
    let n = tangent.solver.n();
    let diagonal: Vec<f64> = {
        let mut d = tangent.matrix.diagonal();
        for term in &tangent.low_rank {
            for (di, gi) in d.iter_mut().zip(&term.vector) {
                *di += term.coefficient * gi * gi;
            }
        }
        d
    };
    eigenvalues_near_zero_of(
        n,
        &diagonal,
        &|x, y| apply_full(tangent, x, y),
        &mut |block, columns| {
            for col in block.chunks_mut(n).take(columns) {
                tangent.solve(col)?;
            }
            Ok(())
        },
        mass,
        fixed,
        k,
        iters,
    )
}
