//! Low-rank (Woodbury) updates of a factorised matrix and their inertia.

use crate::dense::{lu_solve, symmetric_eigen};
use crate::error::LinalgError;
use crate::ldlt::{Inertia, LdltSolver};

/// One rank-one term `c g g^T` (`c != 0`).
#[derive(Clone, Debug)]
pub struct LowRankTerm {
    /// coefficient `c_r` (finite, non-zero)
    pub coefficient: f64,
    /// vector `g_r` (length `n`)
    pub vector: Vec<f64>,
}

/// `(K^{-1} G` column-major `n x k`, capacitance `S = C^{-1} + G^T K^{-1} G` row-major `k x k`,
/// scale of the terms entering `S`).
fn capacitance(
    solver: &LdltSolver,
    terms: &[LowRankTerm],
) -> Result<(Vec<f64>, Vec<f64>, f64), LinalgError> {
    let n = solver.n();
    let k = terms.len();
    let mut kg = Vec::with_capacity(n * k);
    for t in terms {
        if t.vector.len() != n {
            return Err(LinalgError::DimensionMismatch {
                expected: n,
                got: t.vector.len(),
            });
        }
        if !t.coefficient.is_finite() {
            return Err(LinalgError::NotFinite {
                what: "low-rank coefficient",
                index: 0,
            });
        }
        if t.coefficient == 0.0 {
            return Err(LinalgError::InvalidArgument(
                "low-rank coefficient must be non-zero",
            ));
        }
        if let Some(index) = t.vector.iter().position(|v| !v.is_finite()) {
            return Err(LinalgError::NotFinite {
                what: "low-rank vector",
                index,
            });
        }
        kg.extend_from_slice(&t.vector);
    }
    solver.solve_in_place_multi(&mut kg, k)?;
    let mut s = vec![0.0; k * k];
    let mut scale = 0.0f64;
    for r in 0..k {
        for q in r..k {
            // symmetrised g_r^T K^{-1} g_q
            let a: f64 = terms[r]
                .vector
                .iter()
                .zip(&kg[q * n..(q + 1) * n])
                .map(|(x, y)| x * y)
                .sum();
            let b: f64 = terms[q]
                .vector
                .iter()
                .zip(&kg[r * n..(r + 1) * n])
                .map(|(x, y)| x * y)
                .sum();
            let v = 0.5 * (a + b);
            scale = scale.max(v.abs());
            s[r * k + q] = v;
            s[q * k + r] = v;
        }
        let ci = 1.0 / terms[r].coefficient;
        scale = scale.max(ci.abs());
        s[r * k + r] += ci;
    }
    Ok((kg, s, scale))
}

/// Solves `(K + sum_r c_r g_r g_r^T) x = b` in place with `K` factorised in `solver`, by the
/// Sherman–Morrison–Woodbury formula with `G = [g_1 .. g_k]`, `C = diag(c)`:
///
/// `x = K^{-1} b - K^{-1} G S^{-1} G^T K^{-1} b`, `S = C^{-1} + G^T K^{-1} G` (dense `k x k`,
/// solved by partial-pivoting LU). Costs `k + 1` solves with `K`.
///
/// Errors: [`LinalgError::SingularLowRank`] if `S` is singular (then the updated matrix is
/// singular), plus the usual dimension / finiteness / not-factorised errors.
pub fn solve_low_rank_updated(
    solver: &LdltSolver,
    terms: &[LowRankTerm],
    rhs: &mut [f64],
) -> Result<(), LinalgError> {
    let n = solver.n();
    if rhs.len() != n {
        return Err(LinalgError::DimensionMismatch {
            expected: n,
            got: rhs.len(),
        });
    }
    let (kg, s, scale) = capacitance(solver, terms)?;
    solver.solve_in_place(rhs)?;
    let k = terms.len();
    if k == 0 {
        return Ok(());
    }
    let mut z: Vec<f64> = terms
        .iter()
        .map(|t| t.vector.iter().zip(rhs.iter()).map(|(a, b)| a * b).sum())
        .collect();
    // LU relative to max|S_ij|; rescale the tolerance so it is relative to all terms of S.
    let smax = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let tol = solver.singular_tolerance().max(1e-15);
    let tol_lu = if smax > 0.0 { tol * scale / smax } else { tol };
    lu_solve(&s, k, &mut z, tol_lu).map_err(|(term, rel)| LinalgError::SingularLowRank {
        term,
        relative_pivot: rel * smax.max(f64::MIN_POSITIVE) / scale.max(f64::MIN_POSITIVE),
    })?;
    for (r, zr) in z.iter().enumerate() {
        for (x, y) in rhs.iter_mut().zip(&kg[r * n..(r + 1) * n]) {
            *x -= zr * y;
        }
    }
    Ok(())
}

/// Inertia of `K + G C G^T` from the inertia of the factorised `K` and the capacitance
/// matrix, by Haynsworth inertia additivity applied to the bordered matrix
/// `B = [K G; G^T -C^{-1}]` (both Schur complements):
///
/// `In(K + G C G^T) + In(-C^{-1}) = In(B) = In(K) + In(-C^{-1} - G^T K^{-1} G) = In(K) + In(-S)`.
///
/// So `neg = neg(K) + pos(S) - #{c_r > 0}`, `pos = pos(K) + neg(S) - #{c_r < 0}`,
/// `zero = zero(K) + zero(S)`; eigenvalues of `S` (dense Jacobi) with
/// `|lambda| <= tol * scale(S)` count as zero (`tol` = the solver's singular tolerance).
pub fn inertia_low_rank_updated(
    solver: &LdltSolver,
    terms: &[LowRankTerm],
) -> Result<Inertia, LinalgError> {
    let base = solver.inertia().ok_or(LinalgError::NotFactorized)?;
    let (_, s, scale) = capacitance(solver, terms)?;
    let k = terms.len();
    let (w, _) = symmetric_eigen(&s, k);
    let tol = solver.singular_tolerance().max(1e-15) * scale;
    let (mut sneg, mut szero, mut spos) = (0i64, 0i64, 0i64);
    for &l in &w {
        if !l.is_finite() || l.abs() <= tol {
            szero += 1;
        } else if l < 0.0 {
            sneg += 1;
        } else {
            spos += 1;
        }
    }
    let cpos = terms.iter().filter(|t| t.coefficient > 0.0).count() as i64;
    let cneg = k as i64 - cpos;
    let neg = base.negative as i64 + spos - cpos;
    let pos = base.positive as i64 + sneg - cneg;
    Ok(Inertia {
        negative: neg.max(0) as usize,
        zero: base.zero + szero as usize,
        positive: pos.max(0) as usize,
    })
}
