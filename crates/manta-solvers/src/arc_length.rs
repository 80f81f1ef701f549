//! Arc-length step constraints (Crisfield cylindrical/spherical and Riks normal plane).
//!
//! With the increment from the last converged state `Δu = u - u0`, `Δλ = λ - λ0` and the
//! load weight `w = ψ² ‖q0‖²` (`q0` the load vector at the start of the step; `ψ = 0` for the
//! cylindrical variant):
//!
//! * **Crisfield** (cylindrical / spherical): `‖Δu‖² + w Δλ² = Δs²`. In every iteration the
//!   correction `δu = a + δλ b` (see [`crate::constraint`]) is inserted and the quadratic
//!   `α₁ δλ² + α₂ δλ + α₃ = 0`, with
//!   `α₁ = b·b + w`, `α₂ = 2 b·(Δu + a) + 2 w Δλ`, `α₃ = ‖Δu + a‖² + w Δλ² - Δs²`,
//!   is solved for `δλ`. Of the two roots the one whose new increment makes the smallest angle
//!   with the current increment (largest `Δu_new·Δu + w Δλ_new Δλ`) is chosen. If the roots
//!   are complex, the minimiser `δλ = -α₂ / (2 α₁)` is used (closest point to the cylinder).
//! * **Riks** (linearised, normal plane): the iterates stay on the hyperplane through the
//!   predicted point normal to the predictor `t = (Δu_p, Δλ_p)`:
//!   `g = (Δu_p·Δu + w Δλ_p Δλ) / Δs - Δs = 0`, linear, solved by the generic bordering.

use crate::constraint::{ConstraintValue, StepConstraint};
use crate::error::ProblemError;
use crate::problem::{dot, Problem};

/// Which arc-length constraint to use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArcLengthKind {
    /// Crisfield cylindrical: only displacements enter the arc length (`ψ = 0`).
    Cylindrical,
    /// Crisfield spherical: `‖Δu‖² + ψ² ‖q0‖² Δλ² = Δs²`.
    Spherical {
        /// Load scaling factor `ψ`.
        psi: f64,
    },
    /// Riks / Wempner normal-plane constraint (linearised), displacement metric (`ψ = 0`).
    Riks,
}

impl ArcLengthKind {
    /// `ψ` of the metric.
    pub fn psi(&self) -> f64 {
        match self {
            ArcLengthKind::Spherical { psi } => *psi,
            _ => 0.0,
        }
    }
}

/// An arc-length constraint of length `ds` for one step.
#[derive(Debug, Clone)]
pub struct ArcLengthConstraint {
    /// Constraint kind.
    pub kind: ArcLengthKind,
    /// Arc length `Δs` of the step (same units as `u` for the displacement part).
    pub ds: f64,
    /// Load weight `w = ψ² ‖q0‖²`.
    pub load_weight: f64,
    /// Predictor increment `(Δu_p, Δλ_p)` (required by [`ArcLengthKind::Riks`]; if empty the
    /// Riks plane degenerates to the current increment direction).
    pub predictor_du: Vec<f64>,
    /// `Δλ_p`.
    pub predictor_dlambda: f64,
}

impl ArcLengthConstraint {
    /// New constraint; `q0_norm` is `‖q‖` at the start of the step.
    pub fn new(kind: ArcLengthKind, ds: f64, q0_norm: f64) -> Self {
        let psi = kind.psi();
        Self {
            kind,
            ds,
            load_weight: psi * psi * q0_norm * q0_norm,
            predictor_du: Vec::new(),
            predictor_dlambda: 0.0,
        }
    }

    /// Tangent predictor for this constraint: `Δλ = ±Δs / √(b·b + w)` with `b = K⁻¹ q`,
    /// `Δu = Δλ b`; the sign is that of `direction`.
    pub fn predictor(&self, b: &[f64], direction: f64) -> f64 {
        let denom = (dot(b, b) + self.load_weight).sqrt();
        if denom > 0.0 && denom.is_finite() {
            direction.signum() * self.ds / denom
        } else {
            0.0
        }
    }
}

impl<P: Problem + ?Sized> StepConstraint<P> for ArcLengthConstraint {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        u: &[f64],
        lambda: f64,
        u0: &[f64],
        lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        let du: Vec<f64> = u.iter().zip(u0).map(|(a, b)| a - b).collect();
        let dl = lambda - lambda0;
        let ds = if self.ds > 0.0 { self.ds } else { 1.0 };
        match self.kind {
            ArcLengthKind::Riks if !self.predictor_du.is_empty() => Ok(ConstraintValue {
                value: (dot(&self.predictor_du, &du)
                    + self.load_weight * self.predictor_dlambda * dl)
                    / ds
                    - ds,
                d_du: self.predictor_du.iter().map(|t| t / ds).collect(),
                d_dlambda: self.load_weight * self.predictor_dlambda / ds,
            }),
            _ => Ok(ConstraintValue {
                value: (dot(&du, &du) + self.load_weight * dl * dl - ds * ds) / (2.0 * ds),
                d_dlambda: self.load_weight * dl / ds,
                d_du: du.into_iter().map(|x| x / ds).collect(),
            }),
        }
    }

    fn solve_increment(
        &mut self,
        u: &[f64],
        lambda: f64,
        u0: &[f64],
        lambda0: f64,
        a: &[f64],
        b: &[f64],
    ) -> Option<f64> {
        if self.kind == ArcLengthKind::Riks {
            return None;
        }
        let w = self.load_weight;
        let du: Vec<f64> = u.iter().zip(u0).map(|(x, y)| x - y).collect();
        let dl = lambda - lambda0;
        let dua: Vec<f64> = du.iter().zip(a).map(|(x, y)| x + y).collect();
        let a1 = dot(b, b) + w;
        let a2 = 2.0 * dot(b, &dua) + 2.0 * w * dl;
        let a3 = dot(&dua, &dua) + w * dl * dl - self.ds * self.ds;
        if a1.is_nan() || a1 <= 0.0 || !a1.is_finite() || !a2.is_finite() || !a3.is_finite() {
            return None;
        }
        let disc = a2 * a2 - 4.0 * a1 * a3;
        if disc < 0.0 {
            return Some(-a2 / (2.0 * a1));
        }
        // numerically stable roots
        let sq = disc.sqrt();
        let qq = -0.5 * (a2 + a2.signum() * sq);
        let (r1, r2) = if qq != 0.0 {
            (qq / a1, a3 / qq)
        } else {
            (0.0, 0.0)
        };
        let score = |d: f64| {
            // Δu_new·Δu + w Δλ_new Δλ with Δu_new = Δu + a + d b
            let mut s = 0.0;
            for i in 0..du.len() {
                s += (dua[i] + d * b[i]) * du[i];
            }
            s + w * (dl + d) * dl
        };
        let (s1, s2) = (score(r1), score(r2));
        if s1 == s2 {
            // no reference direction: take the smaller correction
            Some(if r1.abs() <= r2.abs() { r1 } else { r2 })
        } else if s1 > s2 {
            Some(r1)
        } else {
            Some(r2)
        }
    }
}
