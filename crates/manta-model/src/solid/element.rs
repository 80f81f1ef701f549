//! Total-Lagrangian 10-node tetrahedron: energy, gradient and Hessian in the current nodal
//! positions `x_a`.
//!
//! At each point of the 4-point rule, with `G_a = J0^-T dN_a/dxi` the reference gradients of
//! the shape functions and `dV0 = w det J0`:
//! `F = sum_a x_a (x) G_a`, `E_e = sum_q W(F) dV0`,
//! `dE_e/dx_ai = sum_q P_iJ G_aJ dV0`, `d2E_e/dx_ai dx_bk = sum_q G_aJ A_iJkL G_bL dV0`.

use super::material3d::{SolidLaw, SolidStress};
use super::tet10::{orientation, shape_derivatives, stiffness_rule};
use crate::ModelError;

/// Number of nodes and DOFs of the element.
pub const NODES: usize = 10;
pub const DOFS: usize = 30;

/// One quadrature point of a tetrahedron in its reference configuration.
#[derive(Clone, Copy, Debug)]
pub struct ReferencePoint {
    /// `G_a = dN_a/dX`.
    pub gradients: [[f64; 3]; NODES],
    /// `w det J0` (mm^3).
    pub weight: f64,
}

/// A 10-node tetrahedron with its precomputed reference geometry.
#[derive(Clone, Debug)]
pub struct Tet10 {
    pub nodes: [usize; NODES],
    pub points: Vec<ReferencePoint>,
    pub law: SolidLaw,
    /// Reference volume `sum_q w det J0` (mm^3).
    pub volume: f64,
}

/// Energy, gradient (30) and optionally Hessian (30 x 30 row-major) outputs.
pub struct SolidElementOutput<'a> {
    pub energy: &'a mut f64,
    pub gradient: &'a mut [f64],
    pub hessian: Option<&'a mut [f64]>,
}

/// Jacobian `J_ij = sum_a X_ai dN_a/dxi_j`.
pub fn jacobian(x: &[[f64; 3]], d: &[[f64; 3]; NODES]) -> [[f64; 3]; 3] {
    let mut j = [[0.0; 3]; 3];
    for a in 0..NODES {
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] += x[a][r] * d[a][c];
            }
        }
    }
    j
}

impl Tet10 {
    /// Precomputes the reference gradients. Fails when the element is inverted or degenerate
    /// (`det J0 <= 0` at a quadrature point, or negative corner orientation).
    pub fn new(
        nodes: [usize; NODES],
        reference: &[[f64; 3]],
        law: SolidLaw,
    ) -> Result<Self, ModelError> {
        if orientation(reference) <= 0.0 {
            return Err(ModelError::Element(format!(
                "corner orientation (x2-x1).((x3-x1)x(x4-x1)) = {:.3e} <= 0: renumber the element (C3D10 order)",
                orientation(reference)
            )));
        }
        let mut points = Vec::with_capacity(4);
        let mut volume = 0.0;
        for (p, w) in stiffness_rule() {
            let d = shape_derivatives(p);
            let j = jacobian(reference, &d);
            let det = super::material3d::det3(&j);
            if !(det.is_finite() && det > 0.0) {
                return Err(ModelError::Element(format!(
                    "det J0 = {det:.3e} <= 0 at a quadrature point (distorted mid-edge nodes)"
                )));
            }
            let inv = super::material3d::inverse3(&j, det);
            let mut gradients = [[0.0; 3]; NODES];
            for a in 0..NODES {
                for c in 0..3 {
                    // G_aJ = sum_m d_am Jinv_mJ  (J^-T applied to dN/dxi)
                    gradients[a][c] = (0..3).map(|m| d[a][m] * inv[m][c]).sum();
                }
            }
            points.push(ReferencePoint {
                gradients,
                weight: w * det,
            });
            volume += w * det;
        }
        Ok(Tet10 {
            nodes,
            points,
            law,
            volume,
        })
    }

    /// Deformation gradient at quadrature point `q` for element positions `x`.
    pub fn deformation_gradient(&self, q: usize, x: &[[f64; 3]]) -> [[f64; 3]; 3] {
        let g = &self.points[q].gradients;
        let mut f = [[0.0; 3]; 3];
        for a in 0..NODES {
            for i in 0..3 {
                for jj in 0..3 {
                    f[i][jj] += x[a][i] * g[a][jj];
                }
            }
        }
        f
    }

    /// Stress state at every quadrature point.
    pub fn stresses(&self, x: &[[f64; 3]]) -> Result<Vec<SolidStress>, ModelError> {
        (0..self.points.len())
            .map(|q| self.law.evaluate(&self.deformation_gradient(q, x), false))
            .collect()
    }

    /// Strain energy (N mm).
    pub fn energy(&self, x: &[[f64; 3]]) -> Result<f64, ModelError> {
        let mut e = 0.0;
        for q in 0..self.points.len() {
            let s = self.law.evaluate(&self.deformation_gradient(q, x), false)?;
            e += s.energy * self.points[q].weight;
        }
        Ok(e)
    }

    /// Energy, gradient and (optionally) Hessian at positions `x` (10 nodes). Outputs are
    /// overwritten.
    pub fn evaluate(&self, x: &[[f64; 3]], out: SolidElementOutput) -> Result<(), ModelError> {
        let SolidElementOutput {
            energy,
            gradient,
            mut hessian,
        } = out;
        *energy = 0.0;
        gradient[..DOFS].iter_mut().for_each(|v| *v = 0.0);
        if let Some(h) = hessian.as_deref_mut() {
            h[..DOFS * DOFS].iter_mut().for_each(|v| *v = 0.0);
        }
        for (q, pt) in self.points.iter().enumerate() {
            let f = self.deformation_gradient(q, x);
            let s = self.law.evaluate(&f, hessian.is_some())?;
            let w = pt.weight;
            *energy += s.energy * w;
            let g = &pt.gradients;
            for a in 0..NODES {
                for i in 0..3 {
                    let mut v = 0.0;
                    for jj in 0..3 {
                        v += s.stress[i][jj] * g[a][jj];
                    }
                    gradient[3 * a + i] += v * w;
                }
            }
            if let Some(h) = hessian.as_deref_mut() {
                // t[a][i][k][L] = sum_J G_aJ A_iJkL
                let at = &s.tangent;
                for a in 0..NODES {
                    let mut t = [[[0.0; 3]; 3]; 3];
                    for i in 0..3 {
                        for k in 0..3 {
                            for l in 0..3 {
                                t[i][k][l] = g[a][0] * at[i][0][k][l]
                                    + g[a][1] * at[i][1][k][l]
                                    + g[a][2] * at[i][2][k][l];
                            }
                        }
                    }
                    for b in a..NODES {
                        for i in 0..3 {
                            for k in 0..3 {
                                let v = (t[i][k][0] * g[b][0]
                                    + t[i][k][1] * g[b][1]
                                    + t[i][k][2] * g[b][2])
                                    * w;
                                h[(3 * a + i) * DOFS + 3 * b + k] += v;
                            }
                        }
                    }
                }
            }
        }
        if let Some(h) = hessian {
            // fill the lower node blocks by symmetry; diagonal blocks made exactly symmetric
            for a in 0..NODES {
                for i in 0..3 {
                    for k in 0..i {
                        let (p, q) = (
                            (3 * a + i) * DOFS + 3 * a + k,
                            (3 * a + k) * DOFS + 3 * a + i,
                        );
                        let v = 0.5 * (h[p] + h[q]);
                        h[p] = v;
                        h[q] = v;
                    }
                }

                for b in 0..a {
                    for i in 0..3 {
                        for k in 0..3 {
                            h[(3 * a + i) * DOFS + 3 * b + k] = h[(3 * b + k) * DOFS + 3 * a + i];
                        }
                    }
                }
            }
        }
        Ok(())
    }
}
