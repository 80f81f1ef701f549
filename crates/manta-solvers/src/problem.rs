//! The discrete equilibrium problem and the factorised tangent used by all solvers.

use std::sync::Arc;

use manta_linalg::{
    inertia_low_rank_updated, solve_low_rank_updated, Inertia, LdltSolver, LinalgError,
    LowRankTerm, SparsityPattern, SymmetricMatrix,
};

use crate::error::ProblemError;

/// A discrete equilibrium problem in `n` unknowns `u` with a scalar load parameter `lambda`.
///
/// * residual `r(u, λ) = ∂Π/∂u` (internal minus external forces). Constrained DOFs are already
///   eliminated by the problem: their residual entries are 0 and their tangent rows/columns are
///   identity;
/// * load vector `q(u, λ) = -∂r/∂λ` (may depend on `u`: follower/pressure loads, prescribed
///   displacements scaled by `λ`);
/// * tangent `K = ∂r/∂u` (symmetric), optionally plus a few dense rank-one terms
///   `Σ c_k g_k g_kᵀ` (isothermal gas cavities): the full tangent is `K + Σ c_k g_k g_kᵀ`.
pub trait Problem {
    /// Number of unknowns `n`.
    fn num_dofs(&self) -> usize;
    /// Sparsity pattern of the sparse part of the tangent (upper triangle, CSC).
    fn pattern(&self) -> Arc<SparsityPattern>;
    /// Fills `r` and `q` (len n) and returns the total potential `Π(u, λ)` if the problem has
    /// one (`None` otherwise).
    fn residual(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        q: &mut [f64],
    ) -> Result<Option<f64>, ProblemError>;
    /// Fills `r` alone and returns the potential, for solvers at a fixed load that never read
    /// `q` (minimisers, flows, difference quotients). The default calls [`Problem::residual`];
    /// problems whose load vector costs an assembly of its own (prescribed displacements:
    /// `q = -K ubar`) skip it here.
    fn residual_only(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
    ) -> Result<Option<f64>, ProblemError> {
        let mut q = vec![0.0; r.len()];
        self.residual(u, lambda, r, &mut q)
    }
    /// Fills tangent values (upper CSC in pattern order, len nnz) and the low-rank list
    /// (cleared by the caller).
    fn tangent(
        &mut self,
        u: &[f64],
        lambda: f64,
        values: &mut [f64],
        low_rank: &mut Vec<LowRankTerm>,
    ) -> Result<(), ProblemError>;
    /// Mask of DOFs fixed by the problem (for norms / eigen estimates). Default: none fixed.
    fn fixed_dofs(&self) -> Option<&[bool]> {
        None
    }
    /// Scale for the force convergence test (e.g. norm of the reference load); default 1.
    fn force_scale(&self) -> f64 {
        1.0
    }
}

/// Failure while assembling or factorising the tangent.
#[derive(Debug)]
pub(crate) enum TangentFailure {
    Problem(ProblemError),
    Linear(LinalgError),
}

impl std::fmt::Display for TangentFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TangentFailure::Problem(e) => write!(f, "tangent evaluation failed: {e}"),
            TangentFailure::Linear(e) => write!(f, "{}", crate::error::linalg_text(e)),
        }
    }
}

/// The tangent `K + Σ c g gᵀ` of a problem at one state, factorised once (symbolic analysis is
/// done once in [`Tangent::new`]).
pub(crate) struct Tangent {
    pub(crate) matrix: SymmetricMatrix,
    pub(crate) solver: LdltSolver,
    pub(crate) low_rank: Vec<LowRankTerm>,
    factorized: bool,
}

/// An error naming the first non-finite entry of a solution of the tangent system.
fn finite_solution(x: &[f64]) -> Result<(), LinalgError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(LinalgError::NotFinite {
            what: "solution of the tangent system",
            index,
        }),
        None => Ok(()),
    }
}

impl Tangent {
    pub(crate) fn new(pattern: Arc<SparsityPattern>) -> Result<Self, LinalgError> {
        let mut solver = LdltSolver::new(&pattern)?;
        // faer's parallel factorisation was slower than sequential at 15k-60k DOFs on 2 cores
        // (and sequential makes the factor bit-reproducible).
        solver.set_parallel(false);
        Ok(Self {
            matrix: SymmetricMatrix::zeros(pattern),
            solver,
            low_rank: Vec::new(),
            factorized: false,
        })
    }

    /// Assembles the tangent at `(u, λ)` and factorises it.
    pub(crate) fn assemble<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &[f64],
        lambda: f64,
    ) -> Result<(), TangentFailure> {
        self.assemble_plus_diagonal(problem, u, lambda, &[])
    }

    /// Assembles the tangent at `(u, λ)`, adds `d` to the value at position `k` for every
    /// `(k, d)` of `diagonal` (diagonal entries of the sparse part), and factorises it.
    pub(crate) fn assemble_plus_diagonal<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &[f64],
        lambda: f64,
        diagonal: &[(usize, f64)],
    ) -> Result<(), TangentFailure> {
        self.factorized = false;
        self.low_rank.clear();
        self.matrix.values.iter_mut().for_each(|v| *v = 0.0);
        problem
            .tangent(u, lambda, &mut self.matrix.values, &mut self.low_rank)
            .map_err(TangentFailure::Problem)?;
        for &(k, d) in diagonal {
            self.matrix.values[k] += d;
        }
        if let Some(i) = self.matrix.values.iter().position(|v| !v.is_finite()) {
            return Err(TangentFailure::Linear(LinalgError::NotFinite {
                what: "tangent value",
                index: i,
            }));
        }
        self.solver
            .factorize(&self.matrix.values)
            .map_err(TangentFailure::Linear)?;
        self.factorized = true;
        Ok(())
    }

    pub(crate) fn is_factorized(&self) -> bool {
        self.factorized
    }

    pub(crate) fn invalidate(&mut self) {
        self.factorized = false;
    }

    /// Solves `(K + Σ c g gᵀ) x = b` in place.
    pub(crate) fn solve(&self, rhs: &mut [f64]) -> Result<(), LinalgError> {
        if self.low_rank.is_empty() {
            self.solver.solve_in_place(rhs)?;
        } else {
            solve_low_rank_updated(&self.solver, &self.low_rank, rhs)?;
        }
        finite_solution(rhs)
    }

    /// Solves `(K + Σ c g gᵀ) x = a` and `= b` in place, in one pass over the factor where
    /// there are no low-rank terms (the factor is read once for both).
    pub(crate) fn solve_pair(&self, a: &mut [f64], b: &mut [f64]) -> Result<(), LinalgError> {
        if !self.low_rank.is_empty() {
            self.solve(a)?;
            return self.solve(b);
        }
        let n = a.len();
        let mut both = [&*a, &*b].concat();
        self.solver.solve_in_place_multi(&mut both, 2)?;
        a.copy_from_slice(&both[..n]);
        b.copy_from_slice(&both[n..]);
        finite_solution(a)?;
        finite_solution(b)
    }

    /// Inertia of the full tangent `K + Σ c g gᵀ` (Sylvester's law via the LDLᵀ pivots and
    /// the low-rank correction).
    pub(crate) fn inertia(&self) -> Result<Inertia, LinalgError> {
        if self.low_rank.is_empty() {
            self.solver.inertia().ok_or(LinalgError::NotFinite {
                what: "inertia (matrix not factorised)",
                index: 0,
            })
        } else {
            inertia_low_rank_updated(&self.solver, &self.low_rank)
        }
    }
}

// ---- small dense vector helpers -------------------------------------------------------------

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Euclidean norm over the free (not fixed) DOFs.
pub(crate) fn free_norm(a: &[f64], fixed: Option<&[bool]>) -> f64 {
    match fixed {
        Some(f) => a
            .iter()
            .zip(f)
            .filter(|(_, &fx)| !fx)
            .map(|(x, _)| x * x)
            .sum::<f64>()
            .sqrt(),
        None => norm(a),
    }
}
