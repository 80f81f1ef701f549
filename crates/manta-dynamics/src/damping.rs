//! Rayleigh damping `C = alpha M + beta K0` with `K0` the tangent at the *initial* state (the
//! as-built configuration): a tangent-based `C` would turn indefinite near a snap (where `K`
//! loses definiteness) and feed energy in. Modal damping ratio `zeta(omega) = alpha / (2 omega)
//! + beta omega / 2`.

use manta_linalg::{LowRankTerm, SymmetricMatrix};
use manta_solvers::Problem;
use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, check_positive, DynamicsError};
use crate::mass::Mass;

/// Rayleigh coefficients: `alpha` (1/s) multiplies the mass, `beta` (s) the initial stiffness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rayleigh {
    pub alpha: f64,
    pub beta: f64,
}

impl Rayleigh {
    /// Coefficients giving damping ratio `zeta` at the two frequencies `f1 < f2` (Hz).
    pub fn from_ratio(zeta: f64, f1: f64, f2: f64) -> Result<Self, DynamicsError> {
        check_non_negative("damping ratio", zeta, "")?;
        check_positive("f1", f1, "Hz")?;
        check_positive("f2", f2, "Hz")?;
        let (w1, w2) = (
            2.0 * std::f64::consts::PI * f1,
            2.0 * std::f64::consts::PI * f2,
        );
        if (w2 - w1).abs() < 1e-12 * w2 {
            // one frequency: split equally between mass and stiffness terms
            return Ok(Rayleigh {
                alpha: zeta * w1,
                beta: zeta / w1,
            });
        }
        Ok(Rayleigh {
            alpha: 2.0 * zeta * w1 * w2 / (w1 + w2),
            beta: 2.0 * zeta / (w1 + w2),
        })
    }

    /// Modal damping ratio at frequency `f` (Hz).
    pub fn ratio_at(&self, f: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f;
        self.alpha / (2.0 * w) + self.beta * w / 2.0
    }

    pub fn validate(&self) -> Result<(), DynamicsError> {
        check_non_negative("rayleigh alpha", self.alpha, "1/s")?;
        check_non_negative("rayleigh beta", self.beta, "s")
    }

    pub fn is_zero(&self) -> bool {
        self.alpha == 0.0 && self.beta == 0.0
    }
}

/// The assembled damping operator `C = alpha M + beta K0` (free DOFs only).
pub(crate) struct Damping {
    pub(crate) rayleigh: Rayleigh,
    /// `K0` with fixed rows/columns zeroed (the low-rank terms of `K0`, e.g. sealed gas,
    /// are left out: the damping of a gas is not elastic damping).
    k0: Option<SymmetricMatrix>,
}

impl Damping {
    pub(crate) fn new<P: Problem + ?Sized>(
        rayleigh: Rayleigh,
        problem: &mut P,
        u0: &[f64],
        lambda0: f64,
    ) -> Result<Self, DynamicsError> {
        rayleigh.validate()?;
        let k0 = if rayleigh.beta > 0.0 {
            let mut k = SymmetricMatrix::zeros(problem.pattern());
            let mut lr: Vec<LowRankTerm> = Vec::new();
            problem
                .tangent(u0, lambda0, &mut k.values, &mut lr)
                .map_err(|e| DynamicsError::Problem {
                    time: 0.0,
                    message: e.to_string(),
                })?;
            if let Some(f) = problem.fixed_dofs() {
                let f = f.to_vec();
                k.apply_fixed(&f, 0.0);
            }
            Some(k)
        } else {
            None
        };
        Ok(Damping { rayleigh, k0 })
    }

    /// `y = C v` (fixed entries 0).
    pub(crate) fn apply(&self, mass: &Mass, v: &[f64], y: &mut [f64], fixed: Option<&[bool]>) {
        y.iter_mut().for_each(|x| *x = 0.0);
        if self.rayleigh.is_zero() {
            return;
        }
        let mut tmp = vec![0.0; v.len()];
        if self.rayleigh.alpha > 0.0 {
            mass.apply(v, &mut tmp, fixed);
            for (a, b) in y.iter_mut().zip(&tmp) {
                *a += self.rayleigh.alpha * b;
            }
        }
        if let Some(k) = &self.k0 {
            k.mul_vec(v, &mut tmp);
            for (a, b) in y.iter_mut().zip(&tmp) {
                *a += self.rayleigh.beta * b;
            }
        }
        if let Some(f) = fixed {
            for (yi, &fx) in y.iter_mut().zip(f) {
                if fx {
                    *yi = 0.0;
                }
            }
        }
    }

    /// Adds `c C` to `matrix`.
    pub(crate) fn add_scaled_to(
        &self,
        c: f64,
        mass: &Mass,
        matrix: &mut SymmetricMatrix,
    ) -> Result<(), DynamicsError> {
        if self.rayleigh.alpha > 0.0 {
            mass.add_scaled_to(c * self.rayleigh.alpha, matrix)?;
        }
        if let Some(k) = &self.k0 {
            for (a, b) in matrix.values.iter_mut().zip(&k.values) {
                *a += c * self.rayleigh.beta * b;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_frequency_fit_hits_both_ratios() {
        let r = Rayleigh::from_ratio(0.05, 100.0, 1000.0).unwrap();
        assert!((r.ratio_at(100.0) - 0.05).abs() < 1e-12);
        assert!((r.ratio_at(1000.0) - 0.05).abs() < 1e-12);
        assert!(r.ratio_at(300.0) < 0.05);
        assert!(Rayleigh::from_ratio(-0.1, 1.0, 2.0).is_err());
    }
}
