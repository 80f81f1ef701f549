//! Error types of the nonlinear solvers.
//!
//! Numerical trouble (divergence, non-finite values, singular tangents, element failures
//! reported by the problem) is never a panic: it is reported through [`SolveError`].

use manta_linalg::LinalgError;

/// An error reported by a [`crate::Problem`] implementation while evaluating the residual or the
/// tangent (e.g. "element inverted at element 12").
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// Free-form description of the failure.
    #[error("{0}")]
    Message(String),
}

impl ProblemError {
    /// Convenience constructor.
    pub fn msg(text: impl Into<String>) -> Self {
        ProblemError::Message(text.into())
    }
}

/// Failure of a nonlinear solve.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The Newton iteration did not converge (divergence, non-finite values, factorisation
    /// failure inside the iteration or iteration limit). The caller's state is untouched.
    #[error(
        "Newton iteration did not converge{}: stopped at iteration {iteration} with load factor \
         {lambda:.6e} and residual norm {residual_norm:.3e} ({reason})",
        step_text(.step)
    )]
    NotConverged {
        /// Path step during which the failure happened (None for a stand-alone solve).
        step: Option<usize>,
        /// Newton iteration at which the solve was abandoned.
        iteration: usize,
        /// Load factor of the last iterate.
        lambda: f64,
        /// Norm of the free residual at the last iterate.
        residual_norm: f64,
        /// Plain-English reason.
        reason: String,
    },
    /// A linear-algebra failure outside the Newton iteration (e.g. factorising the tangent of
    /// a stability certificate).
    #[error("{}", linalg_text(.0))]
    Linear(#[from] LinalgError),
    /// The problem could not evaluate its residual or tangent.
    #[error("the problem could not be evaluated: {0}")]
    Problem(#[from] ProblemError),
}

fn step_text(step: &Option<usize>) -> String {
    match step {
        Some(s) => format!(" in path step {s}"),
        None => String::new(),
    }
}

/// Clear English description of a linear-algebra failure of the tangent.
pub(crate) fn linalg_text(e: &LinalgError) -> String {
    match e {
        LinalgError::Singular {
            dof,
            relative_pivot,
        } => format!(
            "singular tangent stiffness: the factorisation broke down at dof {dof} (relative \
             pivot {relative_pivot:.3e}); the structure is unsupported, a mechanism exists or \
             the point is exactly critical"
        ),
        LinalgError::NotFinite { what, index } => {
            format!("the tangent stiffness contains a non-finite value ({what} at index {index})")
        }
        other => format!("linear algebra failure of the tangent: {other}"),
    }
}
