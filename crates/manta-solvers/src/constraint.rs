//! Scalar step constraints closing the bordered Newton system.
//!
//! With `K = ∂r/∂u` and `q = -∂r/∂λ`, one Newton correction `(δu, δλ)` of the augmented system
//! `r(u, λ) = 0`, `g(u, λ) = 0` solves
//!
//! ```text
//! [ K      -q     ] [δu]     [ r ]
//! [ ∂g/∂u  ∂g/∂λ  ] [δλ] = - [ g ]
//! ```
//!
//! which is done by two solves with the same factorisation, `K a = -r` and `K b = q`, so that
//! `δu = a + δλ b` and, from the linearised constraint `g + ∂g/∂u·(a + δλ b) + ∂g/∂λ δλ = 0`,
//!
//! ```text
//! δλ = -(g + ∂g/∂u·a) / (∂g/∂u·b + ∂g/∂λ).
//! ```
//!
//! Load control, displacement control, volume (syringe) control and arc-length are all
//! instances of this one bordered Newton.

use crate::error::ProblemError;
use crate::problem::{dot, Problem};

/// Value and gradient of a scalar constraint `g(u, λ)`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ConstraintValue {
    /// `g(u, λ)`.
    pub value: f64,
    /// `∂g/∂u`, dense (len n); an empty vector means zero.
    pub d_du: Vec<f64>,
    /// `∂g/∂λ`.
    pub d_dlambda: f64,
}

impl ConstraintValue {
    /// `∂g/∂u · v` (zero when `d_du` is empty).
    pub fn du_dot(&self, v: &[f64]) -> f64 {
        if self.d_du.is_empty() {
            0.0
        } else {
            dot(&self.d_du, v)
        }
    }
}

/// `g(u, λ) = 0` closes the augmented system `[K -q; ∂g/∂u ∂g/∂λ]`, given the last converged
/// state `(u0, λ0)`.
pub trait StepConstraint<P: Problem + ?Sized> {
    /// Evaluates `g`, `∂g/∂u`, `∂g/∂λ` at `(u, λ)`.
    fn evaluate(
        &mut self,
        problem: &mut P,
        u: &[f64],
        lambda: f64,
        u0: &[f64],
        lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError>;

    /// Optional exact scalar solve for the load correction `δλ`, given the two tangent solves
    /// `a = -K⁻¹ r` and `b = K⁻¹ q` at the iterate `(u, λ)`, for constraints that are not well
    /// served by linearisation (Crisfield's quadratic arc-length). `None` (the default) means
    /// the linearised bordering formula of the module documentation is used.
    fn solve_increment(
        &mut self,
        _u: &[f64],
        _lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
        _a: &[f64],
        _b: &[f64],
    ) -> Option<f64> {
        None
    }
}

/// Load control: `g = λ - target` (the load factor is prescribed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadControl {
    /// Prescribed load factor.
    pub target: f64,
}

impl<P: Problem + ?Sized> StepConstraint<P> for LoadControl {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        _u: &[f64],
        lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        Ok(ConstraintValue {
            value: lambda - self.target,
            d_du: Vec::new(),
            d_dlambda: 1.0,
        })
    }
}

/// Displacement control of one DOF: `g = u[dof] - target`; `λ` is then the force multiplier
/// needed to hold the DOF at the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofControl {
    /// Controlled DOF.
    pub dof: usize,
    /// Prescribed value of `u[dof]`.
    pub target: f64,
}

impl<P: Problem + ?Sized> StepConstraint<P> for DofControl {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        u: &[f64],
        _lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        let Some(&ud) = u.get(self.dof) else {
            return Err(ProblemError::Message(format!(
                "displacement control of dof {} but the problem has only {} dofs",
                self.dof,
                u.len()
            )));
        };
        let mut d_du = vec![0.0; u.len()];
        d_du[self.dof] = 1.0;
        Ok(ConstraintValue {
            value: ud - self.target,
            d_du,
            d_dlambda: 0.0,
        })
    }
}

/// A fixed hyperplane in `(u, λ)` space: `g = n_u·u + n_λ λ - offset`.
///
/// Used internally for bisection of critical points (a plane normal to the secant of a step)
/// and for branch switching (fixing the amplitude along the null vector); also handy for
/// user constraints such as `u0 + u1 = target`.
#[derive(Debug, Clone, PartialEq)]
pub struct HyperplaneConstraint {
    /// `n_u` (dense, len n; empty means zero).
    pub normal_u: Vec<f64>,
    /// `n_λ`.
    pub normal_lambda: f64,
    /// Right-hand side.
    pub offset: f64,
}

impl<P: Problem + ?Sized> StepConstraint<P> for HyperplaneConstraint {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        u: &[f64],
        lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        let un = if self.normal_u.is_empty() {
            0.0
        } else {
            dot(&self.normal_u, u)
        };
        Ok(ConstraintValue {
            value: un + self.normal_lambda * lambda - self.offset,
            d_du: self.normal_u.clone(),
            d_dlambda: self.normal_lambda,
        })
    }
}
