//! Three-dimensional hyperelastic laws of the solid element, written in the deformation
//! gradient `F`: energy density `W(F)` per unit reference volume, first Piola–Kirchhoff stress
//! `P = dW/dF` and the tangent `A_iJkL = d2W / dF_iJ dF_kL`.
//!
//! * St. Venant–Kirchhoff: `W = lambda/2 tr(E)^2 + mu tr(E^2)`, `E = 1/2 (F^T F - I)`,
//!   `P = F S`, `S = lambda tr(E) I + 2 mu E`,
//!   `A_iJkL = delta_ik S_JL + lambda F_iJ F_kL + mu ((F F^T)_ik delta_JL + F_iL F_kJ)`.
//! * Compressible neo-Hookean: `W = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2`,
//!   `P = mu F + (lambda ln J - mu) F^-T`,
//!   `A_iJkL = mu delta_ik delta_JL + lambda F^-1_Ji F^-1_Lk - (lambda ln J - mu) F^-1_Li F^-1_Jk`.
//!
//! Both use the 3D Lamé constants `lambda = E nu / ((1 + nu)(1 - 2 nu))`, `mu = E / (2 (1 + nu))`
//! of the shell's [`Material`] parameters (the shell's plane-stress reduction is not used here).

use crate::{Material, ModelError};

/// Fourth-order tangent `A[i][J][k][L]`.
pub type Tangent4 = [[[[f64; 3]; 3]; 3]; 3];

/// Energy density, first Piola–Kirchhoff stress and (optionally filled) tangent at one `F`.
#[derive(Clone, Copy, Debug)]
pub struct SolidStress {
    pub energy: f64,
    pub stress: [[f64; 3]; 3],
    pub tangent: Tangent4,
}

/// The law and its 3D Lamé constants, validated once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolidLaw {
    StVenantKirchhoff { lambda: f64, mu: f64 },
    NeoHookean { lambda: f64, mu: f64 },
}

impl SolidLaw {
    /// The 3D law of a shell [`Material`]; needs `-1 < nu < 0.5`. The incompressible membrane
    /// law has no compressible 3D counterpart here and is refused.
    pub fn from_material(material: &Material) -> Result<Self, ModelError> {
        material.validate()?;
        let lame = |e: f64, nu: f64| -> Result<(f64, f64), ModelError> {
            if !(nu > -1.0 && nu < 0.5) {
                return Err(ModelError::invalid(
                    "poisson",
                    nu,
                    "-1 < nu < 0.5 for a compressible solid",
                ));
            }
            Ok((
                e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
                e / (2.0 * (1.0 + nu)),
            ))
        };
        match *material {
            Material::StVenantKirchhoff { youngs, poisson } => {
                let (lambda, mu) = lame(youngs, poisson)?;
                Ok(SolidLaw::StVenantKirchhoff { lambda, mu })
            }
            Material::NeoHookean { youngs, poisson } => {
                let (lambda, mu) = lame(youngs, poisson)?;
                Ok(SolidLaw::NeoHookean { lambda, mu })
            }
            Material::IncompressibleNeoHookean { .. } => Err(ModelError::invalid(
                "material",
                "IncompressibleNeoHookean",
                "StVenantKirchhoff or NeoHookean for solid elements",
            )),
        }
    }

    /// Energy, stress and, when `with_tangent`, the tangent at `F`. Fails for the neo-Hookean
    /// law when `det F <= 0` (inverted material).
    pub fn evaluate(
        &self,
        f: &[[f64; 3]; 3],
        with_tangent: bool,
    ) -> Result<SolidStress, ModelError> {
        let mut out = SolidStress {
            energy: 0.0,
            stress: [[0.0; 3]; 3],
            tangent: [[[[0.0; 3]; 3]; 3]; 3],
        };
        match *self {
            SolidLaw::StVenantKirchhoff { lambda, mu } => {
                let mut e = [[0.0; 3]; 3];
                for a in 0..3 {
                    for b in 0..3 {
                        let mut c = 0.0;
                        for k in 0..3 {
                            c += f[k][a] * f[k][b];
                        }
                        e[a][b] = 0.5 * (c - if a == b { 1.0 } else { 0.0 });
                    }
                }
                let tr = e[0][0] + e[1][1] + e[2][2];
                let mut s = [[0.0; 3]; 3];
                let mut ee = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        s[a][b] = 2.0 * mu * e[a][b] + if a == b { lambda * tr } else { 0.0 };
                        ee += e[a][b] * e[a][b];
                    }
                }
                out.energy = 0.5 * lambda * tr * tr + mu * ee;
                for i in 0..3 {
                    for jj in 0..3 {
                        out.stress[i][jj] = (0..3).map(|m| f[i][m] * s[m][jj]).sum();
                    }
                }
                if with_tangent {
                    let mut ff = [[0.0; 3]; 3];
                    for i in 0..3 {
                        for k in 0..3 {
                            ff[i][k] = (0..3).map(|m| f[i][m] * f[k][m]).sum();
                        }
                    }
                    let a = &mut out.tangent;
                    for i in 0..3 {
                        for jj in 0..3 {
                            for k in 0..3 {
                                for l in 0..3 {
                                    let mut v =
                                        lambda * f[i][jj] * f[k][l] + mu * f[i][l] * f[k][jj];
                                    if jj == l {
                                        v += mu * ff[i][k];
                                    }
                                    if i == k {
                                        v += s[jj][l];
                                    }
                                    a[i][jj][k][l] = v;
                                }
                            }
                        }
                    }
                }
            }
            SolidLaw::NeoHookean { lambda, mu } => {
                let det = det3(f);
                if !(det.is_finite() && det > 0.0) {
                    return Err(ModelError::Material(format!(
                        "det F = {det:.3e} <= 0: element inverted"
                    )));
                }
                let inv = inverse3(f, det); // inv[J][i] = F^-1_Ji
                let ln_j = det.ln();
                let i1: f64 = f.iter().flatten().map(|v| v * v).sum();
                out.energy = 0.5 * mu * (i1 - 3.0) - mu * ln_j + 0.5 * lambda * ln_j * ln_j;
                let phi = lambda * ln_j - mu;
                for i in 0..3 {
                    for jj in 0..3 {
                        out.stress[i][jj] = mu * f[i][jj] + phi * inv[jj][i];
                    }
                }
                if with_tangent {
                    let a = &mut out.tangent;
                    for i in 0..3 {
                        for jj in 0..3 {
                            for k in 0..3 {
                                for l in 0..3 {
                                    let mut v = lambda * inv[jj][i] * inv[l][k]
                                        - phi * inv[l][i] * inv[jj][k];
                                    if i == k && jj == l {
                                        v += mu;
                                    }
                                    a[i][jj][k][l] = v;
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(out)
    }
}

/// Determinant of a 3x3 matrix.
pub fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Inverse of a 3x3 matrix with determinant `det`.
pub fn inverse3(m: &[[f64; 3]; 3], det: f64) -> [[f64; 3]; 3] {
    let c =
        |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    [
        [
            c(1, 2, 1, 2) / det,
            -c(0, 2, 1, 2) / det,
            c(0, 1, 1, 2) / det,
        ],
        [
            -c(1, 2, 0, 2) / det,
            c(0, 2, 0, 2) / det,
            -c(0, 1, 0, 2) / det,
        ],
        [
            c(1, 2, 0, 1) / det,
            -c(0, 2, 0, 1) / det,
            c(0, 1, 0, 1) / det,
        ],
    ]
}
