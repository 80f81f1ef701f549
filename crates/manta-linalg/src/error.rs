//! Error type of the crate.

use std::sync::atomic::{AtomicUsize, Ordering};

/// DOFs per node used only to decorate `Singular` messages with `(node, component)`.
/// Set by [`crate::LdltSolver::new`] from the pattern (last solver created wins) or explicitly
/// via [`set_diagnostic_dofs_per_node`]. `0` = unknown (node/component omitted).
static DIAGNOSTIC_DOFS_PER_NODE: AtomicUsize = AtomicUsize::new(0);

/// Sets the DOFs-per-node used to print `(node, component)` in [`LinalgError::Singular`]
/// messages (`node = dof / d`, `component = dof % d`). Purely cosmetic.
pub fn set_diagnostic_dofs_per_node(dofs_per_node: usize) {
    DIAGNOSTIC_DOFS_PER_NODE.store(dofs_per_node, Ordering::Relaxed);
}

fn singular_message(dof: usize, relative_pivot: f64) -> String {
    let d = DIAGNOSTIC_DOFS_PER_NODE.load(Ordering::Relaxed);
    let loc = match (dof.checked_div(d), dof.checked_rem(d)) {
        (Some(node), Some(c)) => format!(" (node {node}, component {c})"),
        _ => String::new(),
    };
    format!(
        "singular tangent: pivot {relative_pivot:.1e} (relative) at dof {dof}{loc}: a rigid-body mode or missing support?"
    )
}

/// Errors of the linear-algebra layer. Numeric problems never panic; they end up here.
#[derive(Debug, thiserror::Error)]
pub enum LinalgError {
    /// The matrix is singular: a pivot `d_i` of `A = P^T L D L^T P` vanished relative to the
    /// matrix scale (`|d_i| <= tol * max_j |A_jj|`) at this ORIGINAL (unpermuted) dof index.
    #[error("{}", singular_message(*dof, *relative_pivot))]
    Singular {
        /// original dof index of the vanishing pivot
        dof: usize,
        /// `d_i / max_j |A_jj|` (0 for an exact zero or non-finite pivot)
        relative_pivot: f64,
    },
    /// A NaN or infinity was found in an input (`what`) at `index`.
    #[error("non-finite value in {what} at index {index}")]
    NotFinite {
        /// which input
        what: &'static str,
        /// index into that input
        index: usize,
    },
    /// A slice had the wrong length.
    #[error("dimension mismatch: expected {expected}, got {got}")]
    DimensionMismatch {
        /// expected length
        expected: usize,
        /// actual length
        got: usize,
    },
    /// `solve_in_place` (or a consumer of the factor) was called without a successful
    /// `factorize`.
    #[error("the solver has no valid factorisation (factorize failed or was not called)")]
    NotFactorized,
    /// The low-rank update makes the matrix singular: the capacitance matrix
    /// `S = C^{-1} + G^T K^{-1} G` has a vanishing pivot (at low-rank term `term`).
    #[error("singular low-rank update: capacitance pivot {relative_pivot:.1e} (relative) at term {term}")]
    SingularLowRank {
        /// index of the low-rank term (pivot column of the capacitance matrix)
        term: usize,
        /// pivot relative to the capacitance matrix scale
        relative_pivot: f64,
    },
    /// An invalid argument (e.g. a non-positive mass entry or zero low-rank coefficient).
    #[error("invalid argument: {0}")]
    InvalidArgument(&'static str),
    /// faer failed in the symbolic analysis (out of memory / index overflow).
    #[error("symbolic factorisation failed: {0}")]
    Symbolic(String),
}
