//! Viscous (rate-dependent) internal forces `f_v(u, v)` in the equation of motion
//! `M a + C v + f_v(u, v) + r(u, t) = 0`, e.g. the objective Kelvin–Voigt viscosity of the
//! shell material ([`manta_model::KelvinVoigt`], `DynamicOptions::viscous_tau`).
//!
//! Each scheme evaluates `f_v` where it evaluates `r` and `C v`: generalized-alpha and Newmark
//! at `(u_{n+1-αf}, v_{n+1-αf})`, the midpoint scheme at `(u_{n+1/2}, Δu / h)`. The step's
//! dissipation is `h v̄ · f_v(ū, v̄)` (midpoint values); for the midpoint scheme this is exactly
//! the work `Δu · f_v` in its energy identity, so its audit still closes to the Newton tolerance.
//! The Newton matrix gains `c_u (∂f_v/∂u)_sym + c_v ∂f_v/∂v` with the scheme's `c_u = ∂ū/∂u_{n+1}`
//! and `c_v = ∂v̄/∂u_{n+1}` (the same factors as for `K` and `C`).

use manta_model::{KelvinVoigt, ShellModel};

use crate::error::DynamicsError;

/// A velocity-dependent internal force of problem `P` with its (symmetric part of the) tangent.
pub trait ViscousForce<P: ?Sized> {
    /// `f_v(u, v)` at load factor `lambda`, all DOFs (the caller masks fixed ones).
    fn force(&self, problem: &P, u: &[f64], v: &[f64], lambda: f64) -> Result<Vec<f64>, String>;

    /// Adds `c_u (∂f_v/∂u)_sym + c_v ∂f_v/∂v` to `values` on the problem's pattern.
    #[allow(clippy::too_many_arguments)]
    fn add_tangent(
        &self,
        problem: &P,
        u: &[f64],
        v: &[f64],
        lambda: f64,
        c_u: f64,
        c_v: f64,
        values: &mut [f64],
    ) -> Result<(), String>;
}

impl ViscousForce<ShellModel> for KelvinVoigt {
    fn force(
        &self,
        problem: &ShellModel,
        u: &[f64],
        v: &[f64],
        lambda: f64,
    ) -> Result<Vec<f64>, String> {
        KelvinVoigt::force(self, problem, u, v, lambda).map_err(|e| e.to_string())
    }

    fn add_tangent(
        &self,
        problem: &ShellModel,
        u: &[f64],
        v: &[f64],
        lambda: f64,
        c_u: f64,
        c_v: f64,
        values: &mut [f64],
    ) -> Result<(), String> {
        KelvinVoigt::add_tangent(self, problem, u, v, lambda, c_u, c_v, values)
            .map_err(|e| e.to_string())
    }
}

/// Builds the Kelvin–Voigt viscosity of a shell model (`tau` in s).
pub fn shell_kelvin_voigt(
    model: &ShellModel,
    tau: f64,
) -> Result<Box<dyn ViscousForce<ShellModel>>, DynamicsError> {
    KelvinVoigt::new(model, tau)
        .map(|k| Box::new(k) as Box<dyn ViscousForce<ShellModel>>)
        .map_err(|e| DynamicsError::invalid("viscous tau", tau, &e.to_string()))
}

/// Several velocity-dependent forces acting together (e.g. the material's viscosity and the
/// drag of a surrounding liquid): forces and tangents add.
pub struct ViscousSum<P: ?Sized>(pub Vec<Box<dyn ViscousForce<P>>>);

impl<P: ?Sized> ViscousForce<P> for ViscousSum<P> {
    fn force(&self, problem: &P, u: &[f64], v: &[f64], lambda: f64) -> Result<Vec<f64>, String> {
        let mut total = vec![0.0; u.len()];
        for f in &self.0 {
            for (t, x) in total.iter_mut().zip(f.force(problem, u, v, lambda)?) {
                *t += x;
            }
        }
        Ok(total)
    }

    fn add_tangent(
        &self,
        problem: &P,
        u: &[f64],
        v: &[f64],
        lambda: f64,
        c_u: f64,
        c_v: f64,
        values: &mut [f64],
    ) -> Result<(), String> {
        for f in &self.0 {
            f.add_tangent(problem, u, v, lambda, c_u, c_v, values)?;
        }
        Ok(())
    }
}
