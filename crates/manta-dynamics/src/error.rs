//! Errors of the dynamics crate.

/// Failure of a dynamic analysis or of a modal analysis.
#[derive(Debug, thiserror::Error)]
pub enum DynamicsError {
    /// A user-supplied value is outside its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    Invalid {
        field: String,
        value: String,
        allowed: String,
    },
    /// The step could not be completed even at the minimum step size; the last converged state
    /// is kept in the result.
    #[error(
        "time step {step} at t = {time:.6e} s (dt = {dt:.3e} s) did not converge: {reason} (residual {residual:.3e})"
    )]
    NotConverged {
        step: usize,
        time: f64,
        dt: f64,
        residual: f64,
        reason: String,
    },
    /// Evaluation of the problem failed.
    #[error("problem evaluation at t = {time:.6e} s failed: {message}")]
    Problem { time: f64, message: String },
    /// Linear algebra failure (factorisation, eigen iteration).
    #[error("linear algebra: {0}")]
    Linear(String),
}

impl DynamicsError {
    pub fn invalid(field: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        DynamicsError::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// `Ok` when `v` is finite and `v > 0`, else an error naming `field`.
pub(crate) fn check_positive(field: &str, v: f64, unit: &str) -> Result<(), DynamicsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::invalid(
            field,
            v,
            &format!("a finite value > 0 {unit}"),
        ))
    }
}

/// `Ok` when `v` is finite and `v >= 0`.
pub(crate) fn check_non_negative(field: &str, v: f64, unit: &str) -> Result<(), DynamicsError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::invalid(
            field,
            v,
            &format!("a finite value >= 0 {unit}"),
        ))
    }
}
