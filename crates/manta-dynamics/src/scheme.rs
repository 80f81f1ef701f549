//! Time-integration schemes for `M a + C v + r(u, t) = 0` on translational DOFs.
//!
//! **Generalized-alpha** (Chung & Hulbert 1993), spectral radius at infinite frequency
//! `rho_inf` in `[0, 1]`:
//! `alpha_m = (2 rho - 1) / (rho + 1)`, `alpha_f = rho / (rho + 1)`,
//! `gamma = 1/2 - alpha_m + alpha_f`, `beta = (1 - alpha_m + alpha_f)^2 / 4`; the balance
//! `M a_{n+1-alpha_m} + C v_{n+1-alpha_f} + r(u_{n+1-alpha_f}, t_{n+1-alpha_f}) = 0` with
//! `x_{n+1-alpha} = (1 - alpha) x_{n+1} + alpha x_n` and the Newmark updates
//! `u_{n+1} = u_n + h v_n + h^2 [(1/2 - beta) a_n + beta a_{n+1}]`,
//! `v_{n+1} = v_n + h [(1 - gamma) a_n + gamma a_{n+1}]`. Second order; `rho_inf = 1` is the
//! trapezoidal rule (no numerical dissipation), `rho_inf = 0` annihilates the highest modes in
//! one step (the "quasi-static" setting).
//!
//! **Newmark** (`alpha_m = alpha_f = 0`, user `beta`, `gamma`; second order only for
//! `gamma = 1/2`).
//!
//! **Energy-consistent midpoint** (Gonzalez 1996 discrete gradient): with `Δu = u_{n+1} - u_n`,
//! `v_{n+1/2} = Δu / h = (v_n + v_{n+1}) / 2`,
//! `M (v_{n+1} - v_n) / h + C v_{n+1/2} + ∇̄Π = 0`, where the discrete gradient at
//! `t_{n+1/2}` is `∇̄Π = ∇Π(u_{n+1/2}) + [Π(u_{n+1}) - Π(u_n) - ∇Π(u_{n+1/2})·Δu] Δu / |Δu|^2`;
//! then `Δu · ∇̄Π = Π(u_{n+1}) - Π(u_n)` exactly, so
//! `T_{n+1} + Π_{n+1} = T_n + Π_n - h v_{n+1/2}^T C v_{n+1/2}` to round-off for ANY potential:
//! the energy audit of this scheme closes to the Newton tolerance.
//! Its Newton matrix drops the derivative of the (small) correction term.

use serde::{Deserialize, Serialize};

use crate::error::DynamicsError;

/// Choice of integrator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Scheme {
    GeneralizedAlpha { rho_inf: f64 },
    Newmark { beta: f64, gamma: f64 },
    EnergyConsistent,
}

/// Spectral radius at infinity of the default scheme ([`Scheme::default`]).
pub const DEFAULT_RHO_INF: f64 = 0.8;

impl Default for Scheme {
    fn default() -> Self {
        Scheme::GeneralizedAlpha {
            rho_inf: DEFAULT_RHO_INF,
        }
    }
}

/// Coefficients of the alpha family (the energy-consistent scheme uses the trapezoidal
/// values `beta = 1/4`, `gamma = 1/2` only for its predictor and error estimate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub alpha_m: f64,
    pub alpha_f: f64,
    pub beta: f64,
    pub gamma: f64,
}

impl Scheme {
    pub fn validate(&self) -> Result<(), DynamicsError> {
        match *self {
            Scheme::GeneralizedAlpha { rho_inf } => {
                if !(rho_inf.is_finite() && (0.0..=1.0).contains(&rho_inf)) {
                    return Err(DynamicsError::invalid(
                        "rho_inf",
                        rho_inf,
                        "0 <= rho_inf <= 1",
                    ));
                }
            }
            Scheme::Newmark { beta, gamma } => {
                if !(gamma.is_finite() && (0.5..=1.0).contains(&gamma)) {
                    return Err(DynamicsError::invalid(
                        "newmark gamma",
                        gamma,
                        "1/2 <= gamma <= 1",
                    ));
                }
                let lo = 0.25 * (gamma + 0.5) * (gamma + 0.5);
                if !(beta.is_finite() && beta >= lo - 1e-15 && beta <= 0.5) {
                    return Err(DynamicsError::invalid(
                        "newmark beta",
                        beta,
                        &format!(
                            "(gamma + 1/2)^2 / 4 = {lo:.4} <= beta <= 1/2 (unconditional stability)"
                        ),
                    ));
                }
            }
            Scheme::EnergyConsistent => {}
        }
        Ok(())
    }

    pub fn coefficients(&self) -> Coefficients {
        match *self {
            Scheme::GeneralizedAlpha { rho_inf } => {
                let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
                let alpha_f = rho_inf / (rho_inf + 1.0);
                let gamma = 0.5 - alpha_m + alpha_f;
                let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
                Coefficients {
                    alpha_m,
                    alpha_f,
                    beta,
                    gamma,
                }
            }
            Scheme::Newmark { beta, gamma } => Coefficients {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta,
                gamma,
            },
            Scheme::EnergyConsistent => Coefficients {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta: 0.25,
                gamma: 0.5,
            },
        }
    }

    /// Order of accuracy of the period (2 for all but Newmark with `gamma != 1/2`).
    pub fn order(&self) -> u32 {
        match *self {
            Scheme::Newmark { gamma, .. } if (gamma - 0.5).abs() > 1e-12 => 1,
            _ => 2,
        }
    }

    pub fn name(&self) -> String {
        match *self {
            Scheme::GeneralizedAlpha { rho_inf } => {
                format!("generalized-alpha (rho_inf = {rho_inf})")
            }
            Scheme::Newmark { beta, gamma } => format!("Newmark (beta = {beta}, gamma = {gamma})"),
            Scheme::EnergyConsistent => "energy-consistent midpoint (discrete gradient)".into(),
        }
    }

    /// Relative period elongation `T_h / T - 1` on an undamped linear oscillator for
    /// `Ω = omega h`, to leading order: `(1/12 - ... )`. Generalized-alpha (Chung & Hulbert
    /// eq. 36 family) and the trapezoidal rule: `Ω^2 (beta/2 - 1/24 + ...)`; this returns the
    /// coefficient `c` of `Ω^2` found from the exact amplification matrix numerically.
    pub fn period_error_coefficient(&self) -> f64 {
        let omega_h = 1e-2;
        (self.discrete_period_ratio(omega_h) - 1.0) / (omega_h * omega_h)
    }

    /// `T_h / T` of the undamped linear oscillator `a + omega^2 u = 0` at `Ω = omega h`, from
    /// the eigenvalues of the one-step amplification matrix (the energy-consistent scheme is
    /// the trapezoidal rule on linear problems).
    pub fn discrete_period_ratio(&self, omega_h: f64) -> f64 {
        let c = self.coefficients();
        let w2 = omega_h * omega_h;
        // unknowns per step (u, h v, h^2 a), omega = 1, h = omega_h: the balance
        // (1-am) a1 + am a0 + w2 [(1-af) u1 + af u0] = 0 (in scaled variables)
        // with u1 = u0 + v0 + (1/2-b) a0 + b a1, v1 = v0 + (1-g) a0 + g a1.
        // Solve for a1 in terms of (u0, v0, a0):
        let den = (1.0 - c.alpha_m) + w2 * (1.0 - c.alpha_f) * c.beta;
        let a_u = -w2 / den;
        let a_v = -w2 * (1.0 - c.alpha_f) / den;
        let a_a = -(c.alpha_m + w2 * (1.0 - c.alpha_f) * (0.5 - c.beta)) / den;
        let a_row = [a_u, a_v, a_a];
        let mut m = [[0.0; 3]; 3];
        for j in 0..3 {
            let e = [
                (j == 0) as u8 as f64,
                (j == 1) as u8 as f64,
                (j == 2) as u8 as f64,
            ];
            let a1 = a_row[j];
            m[0][j] = e[0] + e[1] + (0.5 - c.beta) * e[2] + c.beta * a1;
            m[1][j] = e[1] + (1.0 - c.gamma) * e[2] + c.gamma * a1;
            m[2][j] = a1;
        }
        // principal (complex) eigenvalue pair of the 3x3 matrix: characteristic polynomial
        let tr = m[0][0] + m[1][1] + m[2][2];
        let minors = m[0][0] * m[1][1] - m[0][1] * m[1][0] + m[0][0] * m[2][2] - m[0][2] * m[2][0]
            + m[1][1] * m[2][2]
            - m[1][2] * m[2][1];
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        // z^3 - tr z^2 + minors z - det = 0: find the real (spurious) root by Newton from 0,
        // deflate to the quadratic of the principal pair.
        let p = |z: f64| ((z - tr) * z + minors) * z - det;
        let dp = |z: f64| (3.0 * z - 2.0 * tr) * z + minors;
        let mut z = 0.0;
        for _ in 0..200 {
            let d = dp(z);
            if d == 0.0 {
                break;
            }
            let step = p(z) / d;
            z -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        // quadratic z^2 + b z + c0 after dividing out (z - r)
        let b = z - tr;
        let c0 = minors + b * z;
        let disc = b * b - 4.0 * c0;
        let re = -b / 2.0;
        let im = (-disc).max(0.0).sqrt() / 2.0;
        let phase = im.atan2(re);
        omega_h / phase
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoidal_period_ratio_is_closed_form() {
        // trapezoidal rule: phase = 2 atan(Ω/2)
        let s = Scheme::Newmark {
            beta: 0.25,
            gamma: 0.5,
        };
        for &oh in &[0.1, 0.5, 1.0] {
            let exact = oh / (2.0 * (oh / 2.0f64).atan());
            assert!((s.discrete_period_ratio(oh) - exact).abs() < 1e-10, "{oh}");
        }
        assert!((s.period_error_coefficient() - 1.0 / 12.0).abs() < 1e-4);
        let ga = Scheme::GeneralizedAlpha { rho_inf: 1.0 };
        assert!((ga.discrete_period_ratio(0.3) - s.discrete_period_ratio(0.3)).abs() < 1e-10);
        assert!(Scheme::GeneralizedAlpha { rho_inf: 1.5 }
            .validate()
            .is_err());
    }
}
