//! Volume (syringe) control of a cavity: the step constraint `g(u, lambda) = V_c(u) - V_target`,
//! with `lambda` the cavity's pressure factor as the free Lagrange multiplier. Passes pressure
//! maxima that pressure control cannot.

use manta_solvers::{ConstraintValue, ProblemError, StepConstraint};

use crate::ShellModel;

/// Holds cavity `cavity` at `target` volume (mm^3).
#[derive(Clone, Copy, Debug)]
pub struct VolumeControl {
    pub cavity: usize,
    pub target: f64,
}

impl StepConstraint<ShellModel> for VolumeControl {
    fn evaluate(
        &mut self,
        model: &mut ShellModel,
        u: &[f64],
        lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        if self.cavity >= model.cavities.len() {
            return Err(ProblemError::msg(format!(
                "volume control of cavity {} but the model has {}",
                self.cavity,
                model.cavities.len()
            )));
        }
        let (v, g) = model.cavity_volume_gradient(self.cavity, u, lambda);
        Ok(ConstraintValue {
            value: v - self.target,
            d_du: g,
            d_dlambda: 0.0,
        })
    }
}
