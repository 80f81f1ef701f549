//! Adaptive time steps.
//!
//! Local error estimate of the second-order Newmark family (Zienkiewicz & Xie 1991): the
//! truncation error of `u_{n+1}` is `e = (beta - 1/6) h^2 (a_{n+1} - a_n) + O(h^4 u'''')`,
//! the difference between the scheme's update and the cubic Taylor expansion. The
//! energy-consistent scheme is the trapezoidal rule on linear problems (`beta = 1/4`) and uses
//! the equilibrium accelerations at the step ends.
//!
//! Control: with `err = max_i |e_i| / tolerance` a step is rejected when `err > 1` and retried
//! with `h * max(0.2, 0.9 err^{-1/3})`; an accepted step proposes
//! `h * min(growth, max(0.2, 0.9 err^{-1/3}))` (growth limited to 1.25 by default). A step whose
//! Newton iteration diverges is cut to a quarter. Steps never go below `min_step`.

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, DynamicsError};

/// Options of the step-size controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveOptions {
    /// Allowed local displacement error per step (mm, max norm).
    pub tolerance: f64,
    /// Largest growth factor of the step from one step to the next.
    pub growth: f64,
    /// Smallest and largest step (s).
    pub min_step: f64,
    pub max_step: f64,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        AdaptiveOptions {
            tolerance: 1e-3,
            growth: 1.25,
            min_step: 1e-12,
            max_step: f64::INFINITY,
        }
    }
}

impl AdaptiveOptions {
    pub fn validate(&self) -> Result<(), DynamicsError> {
        check_positive("adaptive tolerance", self.tolerance, "mm")?;
        if !(self.growth.is_finite() && self.growth > 1.0) {
            return Err(DynamicsError::invalid(
                "adaptive growth",
                self.growth,
                "a finite factor > 1",
            ));
        }
        check_positive("adaptive min_step", self.min_step, "s")?;
        if self.max_step.partial_cmp(&self.min_step) != Some(std::cmp::Ordering::Greater) {
            return Err(DynamicsError::invalid(
                "adaptive max_step",
                self.max_step,
                &format!("> min_step = {:e} s", self.min_step),
            ));
        }
        Ok(())
    }

    /// Step factor suggested by the error ratio `err` (for a rejected step pass `growth = 1`).
    pub fn factor(&self, err: f64) -> f64 {
        let f = if err > 0.0 {
            0.9 * err.powf(-1.0 / 3.0)
        } else {
            self.growth
        };
        f.clamp(0.2, self.growth)
    }
}

/// `max_i |e_i|` of the Zienkiewicz–Xie estimate `e = |beta - 1/6| h^2 (a1 - a0)` over free DOFs.
pub fn local_error(beta: f64, h: f64, a0: &[f64], a1: &[f64], fixed: Option<&[bool]>) -> f64 {
    let c = (beta - 1.0 / 6.0).abs() * h * h;
    a0.iter()
        .zip(a1)
        .enumerate()
        .filter(|(i, _)| fixed.map(|f| !f[*i]).unwrap_or(true))
        .fold(0.0f64, |m, (_, (x, y))| m.max((c * (y - x)).abs()))
}
