//! Rotation-free Kirchhoff–Love shell triangle (positions only, total Lagrangian).
//!
//! Energy of one element with reference area `A`, thickness `t`:
//!
//! `Pi_e = A [ t W_m(E) + t^3/12 W_b(kappa) ]`
//!
//! * Membrane: constant-strain triangle, `F = sum_k x_k (grad N_k)^T` (3x2, reference frame of the
//!   element where the reference metric is the identity), `E = 1/2 (F^T F - I)`.
//! * Bending: the second fundamental form is averaged over the element with the divergence
//!   theorem, `int_A phi_,ab dA = sum_i l_i g_i[:, a] nu_i,b`, where `g_i = d_t,i t_i^T + d_nu,i nu_i^T`
//!   is the surface gradient at the mid-point of edge `i` (`t_i`, `nu_i` its unit tangent and outward
//!   conormal), `d_t,i = (x_b - x_a)/l_i` (exact for quadratic fields) and `d_nu,i` a conormal
//!   derivative shared by the two triangles of the edge (see [`crate::stencil`]). Then
//!   `G_ab = 1/A sym(sum_i ...)`, `b_ab = n . G_ab` with `n` the unit normal of the deformed triangle,
//!   `kappa = b - b_ref`. Because `G` is linear in the positions and the edge gradients are shared,
//!   curvature sums telescope between neighbours (constant-curvature patch test on any mesh).
//!   A moment-free boundary edge has no `d_nu`: it is eliminated from the energy, which leaves
//!   condensed bending moduli `D~` for the element ([`KlTriangle::condense_free_edges`]).
//!
//! Voigt form with engineering shear everywhere: `E = (E11, E22, 2E12)`, `kappa = (k11, k22, 2k12)`.

use crate::material::Material;
use crate::ModelError;
use manta_mesh::vec3::{cross, dot, sub};

/// How the conormal derivative at one edge mid-point is built from nodal positions:
/// `d_nu = P sum_k w_k x_k`, with `P = I` or `P = u u^T` (clamped edges and symmetry planes).
#[derive(Clone, Debug)]
pub struct EdgeStencil {
    /// Local indices of the edge end points `a -> b` (counter-clockwise in the element).
    pub a: usize,
    pub b: usize,
    /// Coefficients of `d_t` in `G` (already divided by the edge length), Voigt.
    pub alpha: [f64; 3],
    /// Coefficients of `d_nu` in `G`, Voigt.
    pub beta: [f64; 3],
    /// `(local node, weight)` pairs of the conormal derivative.
    pub weights: Vec<(usize, f64)>,
    /// Unit direction `u` when the conormal derivative is projected (`P = u u^T`).
    pub projector: Option<[f64; 3]>,
}

/// Reference data of one element.
#[derive(Clone, Debug)]
pub struct KlTriangle {
    /// Global node numbers; the first three are the triangle's own vertices.
    pub nodes: Vec<usize>,
    /// Gradients of the linear shape functions of vertices 0..3 in the element frame.
    pub grad_n: [[f64; 2]; 3],
    pub area: f64,
    pub thickness: f64,
    pub material: Material,
    pub edges: [EdgeStencil; 3],
    /// Reference value of `b` (Voigt), so the reference state is stress free.
    pub b_ref: [f64; 3],
    /// Compact form of the curvature operator, see [`CurvatureOperator`].
    pub operator: CurvatureOperator,
    /// Bending moduli (Voigt, per unit `t^3/12`): the material's initial plane-stress tangent,
    /// condensed for moment-free edges (see [`KlTriangle::condense_free_edges`]).
    pub bending_moduli: [[f64; 3]; 3],
}

/// `G_c = sum_k M_kc x_k` with `M_kc = s_kc I + sum_(projected terms of k) a_c u u^T`: scalar
/// weights per local node and Voigt component, plus the few projected (boundary) terms.
#[derive(Clone, Debug, Default)]
pub struct CurvatureOperator {
    pub scalar: Vec<[f64; 3]>,
    /// `(local node, coefficients per Voigt component, unit direction u)`.
    pub projected: Vec<(usize, [f64; 3], [f64; 3])>,
}

impl CurvatureOperator {
    /// Builds the operator of the three edge stencils of an element with `num_nodes` local nodes.
    pub fn from_edges(edges: &[EdgeStencil; 3], num_nodes: usize) -> Self {
        let mut scalar = vec![[0.0; 3]; num_nodes];
        let mut projected = Vec::new();
        for edge in edges {
            for c in 0..3 {
                scalar[edge.b][c] += edge.alpha[c];
                scalar[edge.a][c] -= edge.alpha[c];
            }
            for &(k, w) in &edge.weights {
                let coef = [edge.beta[0] * w, edge.beta[1] * w, edge.beta[2] * w];
                match edge.projector {
                    None => {
                        for c in 0..3 {
                            scalar[k][c] += coef[c];
                        }
                    }
                    Some(u) => projected.push((k, coef, u)),
                }
            }
        }
        CurvatureOperator { scalar, projected }
    }
}

/// Energy, gradient and (optionally) Hessian of one element.
pub struct ElementOutput<'a> {
    pub energy: &'a mut f64,
    pub gradient: &'a mut [f64],
    pub hessian: Option<&'a mut [f64]>,
}

/// Split of an element energy into membrane and bending parts.
#[derive(Clone, Copy, Debug, Default)]
pub struct EnergySplit {
    pub membrane: f64,
    pub bending: f64,
}

impl KlTriangle {
    /// Builds an element from its reference data (the compact curvature operator is derived).
    pub fn new(
        nodes: Vec<usize>,
        grad_n: [[f64; 2]; 3],
        area: f64,
        thickness: f64,
        material: Material,
        edges: [EdgeStencil; 3],
    ) -> Self {
        let operator = CurvatureOperator::from_edges(&edges, nodes.len());
        let bending_moduli = material.linear_tangent();
        KlTriangle {
            bending_moduli,
            nodes,
            grad_n,
            area,
            thickness,
            material,
            edges,
            b_ref: [0.0; 3],
            operator,
        }
    }

    /// Makes the conormal derivatives of moment-free edges independent variables and eliminates
    /// them. Such an edge enters `b` only through `s = n . d_nu` as `b = b_0 + beta s` (`beta` its
    /// Voigt coefficients, the edge itself left out of `b_0`), so minimising the bending energy
    /// over `s` is exact at every configuration: `W_b = 1/2 kappa_0^T D~ kappa_0` with
    /// `D~ = D - D beta beta^T D / (beta^T D beta)`, one rank-one update per free edge. The
    /// element then carries no moment `m_nu nu` across the edge, the edge's natural condition,
    /// instead of the O(h) error of a slope taken from the element's own linear interpolation.
    pub fn condense_free_edges(&mut self, betas: &[[f64; 3]]) {
        let mut d = self.bending_moduli;
        let scale = (0..3).map(|i| d[i][i].abs()).fold(0.0_f64, f64::max);
        for beta in betas {
            let mut db = [0.0; 3];
            for i in 0..3 {
                db[i] = d[i][0] * beta[0] + d[i][1] * beta[1] + d[i][2] * beta[2];
            }
            let bdb = db[0] * beta[0] + db[1] * beta[1] + db[2] * beta[2];
            let bb = dot(*beta, *beta);
            // already condensed along beta (three free edges leave nothing to bend)
            if bdb.is_nan() || bdb <= 1e-12 * scale * bb {
                continue;
            }
            for i in 0..3 {
                for j in 0..3 {
                    d[i][j] -= db[i] * db[j] / bdb;
                }
            }
        }
        self.bending_moduli = d;
    }

    /// `G` (Voigt, three 3-vectors) at positions `x` (local order).
    pub fn curvature_vectors(&self, x: &[[f64; 3]]) -> [[f64; 3]; 3] {
        let mut g = [[0.0; 3]; 3];
        for (xk, s) in x.iter().zip(&self.operator.scalar) {
            for c in 0..3 {
                for i in 0..3 {
                    g[c][i] += s[c] * xk[i];
                }
            }
        }
        for &(k, coef, u) in &self.operator.projected {
            let ux = dot(u, x[k]);
            for c in 0..3 {
                for i in 0..3 {
                    g[c][i] += coef[c] * ux * u[i];
                }
            }
        }
        g
    }

    /// Unit normal of the triangle spanned by the first three positions.
    pub fn unit_normal(x: &[[f64; 3]]) -> Result<([f64; 3], f64), ModelError> {
        let z = cross(sub(x[1], x[0]), sub(x[2], x[0]));
        let r = dot(z, z).sqrt();
        if !(r.is_finite() && r > 0.0) {
            return Err(ModelError::Element(
                "degenerate (collapsed) triangle in the deformed state".into(),
            ));
        }
        Ok(([z[0] / r, z[1] / r, z[2] / r], r))
    }

    /// Reference second fundamental form (Voigt) at reference positions `x_ref`.
    pub fn second_form(&self, x: &[[f64; 3]]) -> Result<[f64; 3], ModelError> {
        let g = self.curvature_vectors(x);
        let (n, _) = Self::unit_normal(x)?;
        Ok([dot(n, g[0]), dot(n, g[1]), dot(n, g[2])])
    }

    /// Membrane strain and deformation gradient columns at positions `x`.
    fn membrane_strain(&self, x: &[[f64; 3]]) -> ([f64; 3], [[f64; 3]; 2]) {
        let mut f = [[0.0; 3]; 2];
        for k in 0..3 {
            for a in 0..2 {
                for i in 0..3 {
                    f[a][i] += x[k][i] * self.grad_n[k][a];
                }
            }
        }
        let e = [
            0.5 * (dot(f[0], f[0]) - 1.0),
            0.5 * (dot(f[1], f[1]) - 1.0),
            dot(f[0], f[1]),
        ];
        (e, f)
    }

    /// Membrane and bending energies at positions `x` (local order), without derivatives.
    pub fn energy_split(&self, x: &[[f64; 3]]) -> Result<EnergySplit, ModelError> {
        let (e, _) = self.membrane_strain(x);
        let wm = self.material.membrane(e)?.energy;
        let kappa = {
            let b = self.second_form(x)?;
            [
                b[0] - self.b_ref[0],
                b[1] - self.b_ref[1],
                b[2] - self.b_ref[2],
            ]
        };
        let wb = crate::material::linear_state(&self.bending_moduli, kappa).energy;
        let t = self.thickness;
        Ok(EnergySplit {
            membrane: self.area * t * wm,
            bending: self.area * t * t * t / 12.0 * wb,
        })
    }

    /// Energy, gradient (3 per local node) and Hessian (row-major, full) at positions `x`.
    /// Output buffers must be zeroed by the caller; results are added.
    pub fn evaluate(&self, x: &[[f64; 3]], out: ElementOutput<'_>) -> Result<(), ModelError> {
        let nl = self.nodes.len();
        let nd = 3 * nl;
        let t = self.thickness;
        let a0 = self.area;

        // ---------------- membrane (vertices 0..3)
        let (e, f) = self.membrane_strain(x);
        let st = self.material.membrane(e)?;
        let wm = a0 * t;
        *out.energy += wm * st.energy;
        // dE_c/dx_k as 3-vectors
        let mut de = [[[0.0; 3]; 3]; 3]; // [k][c][i]
        for (k, dek) in de.iter_mut().enumerate() {
            let g = self.grad_n[k];
            for i in 0..3 {
                dek[0][i] = g[0] * f[0][i];
                dek[1][i] = g[1] * f[1][i];
                dek[2][i] = g[0] * f[1][i] + g[1] * f[0][i];
            }
        }
        for k in 0..3 {
            for i in 0..3 {
                out.gradient[3 * k + i] += wm
                    * (st.stress[0] * de[k][0][i]
                        + st.stress[1] * de[k][1][i]
                        + st.stress[2] * de[k][2][i]);
            }
        }

        // ---------------- bending
        let form = self.second_form_derivatives(x)?;
        let kappa: [f64; 3] = std::array::from_fn(|c| form.b[c] - self.b_ref[c]);
        let wb = a0 * t * t * t / 12.0;
        let dbend = self.bending_moduli.map(|row| row.map(|c| wb * c));
        let m: [f64; 3] = std::array::from_fn(|i| {
            dbend[i][0] * kappa[0] + dbend[i][1] * kappa[1] + dbend[i][2] * kappa[2]
        });
        *out.energy += 0.5 * (m[0] * kappa[0] + m[1] * kappa[1] + m[2] * kappa[2]);
        form.add_weighted_gradient(m, out.gradient);

        let Some(h) = out.hessian else {
            return Ok(());
        };

        // membrane Hessian: dE^T C dE + S . d2E
        for j in 0..3 {
            for k in 0..3 {
                let gj = self.grad_n[j];
                let gk = self.grad_n[k];
                let geo = st.stress[0] * gj[0] * gk[0]
                    + st.stress[1] * gj[1] * gk[1]
                    + st.stress[2] * (gj[0] * gk[1] + gj[1] * gk[0]);
                for p in 0..3 {
                    for q in 0..3 {
                        let mut v = 0.0;
                        for c in 0..3 {
                            for d in 0..3 {
                                v += de[j][c][p] * st.tangent[c][d] * de[k][d][q];
                            }
                        }
                        if p == q {
                            v += geo;
                        }
                        h[(3 * j + p) * nd + 3 * k + q] += wm * v;
                    }
                }
            }
        }

        // bending material part: db^T D db
        let db = &form.gradient;
        let ddb: Vec<[[f64; 3]; 3]> = db
            .iter()
            .map(|dk| {
                std::array::from_fn(|c| {
                    std::array::from_fn(|i| {
                        dbend[c][0] * dk[0][i] + dbend[c][1] * dk[1][i] + dbend[c][2] * dk[2][i]
                    })
                })
            })
            .collect();
        for j in 0..nl {
            for p in 0..3 {
                let row = (3 * j + p) * nd;
                for k in 0..nl {
                    for q in 0..3 {
                        h[row + 3 * k + q] += db[j][0][p] * ddb[k][0][q]
                            + db[j][1][p] * ddb[k][1][q]
                            + db[j][2][p] * ddb[k][2][q];
                    }
                }
            }
        }
        // bending geometric part: m . d2b
        form.add_weighted_hessian(self, m, h);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stencil::TriangleFrame;

    /// Small deterministic pseudo-random generator for test configurations.
    pub(crate) struct Lcg(u64);
    impl Lcg {
        pub(crate) fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn synthetic_element(material: Material, rng: &mut Lcg) -> KlTriangle {
        let x = [[0.0, 0.0, 0.0], [1.1, 0.1, 0.05], [0.3, 0.9, -0.1]];
        let frame = TriangleFrame::new(x).unwrap();
        let nl = 8;
        let edges: Vec<EdgeStencil> = (0..3)
            .map(|i| {
                let (a, b, l, t, nu) = frame.edge(i);
                let weights = (0..nl).map(|k| (k, rng.next())).collect();
                let projector = if i == 1 {
                    let u = [rng.next(), rng.next(), rng.next()];
                    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                    Some([u[0] / n, u[1] / n, u[2] / n])
                } else {
                    None
                };
                EdgeStencil {
                    a,
                    b,
                    alpha: [t[0] * nu[0], t[1] * nu[1], t[0] * nu[1] + t[1] * nu[0]],
                    beta: [
                        l * nu[0] * nu[0],
                        l * nu[1] * nu[1],
                        2.0 * l * nu[0] * nu[1],
                    ],
                    weights,
                    projector,
                }
            })
            .collect();
        let mut el = KlTriangle::new(
            (0..nl).collect(),
            frame.grad_n,
            frame.area,
            0.3,
            material,
            [edges[0].clone(), edges[1].clone(), edges[2].clone()],
        );
        el.b_ref = [0.2 * rng.next(), 0.2 * rng.next(), 0.2 * rng.next()];
        el
    }

    fn energy(el: &KlTriangle, x: &[[f64; 3]]) -> f64 {
        let mut e = 0.0;
        let mut g = vec![0.0; 3 * x.len()];
        el.evaluate(
            x,
            ElementOutput {
                energy: &mut e,
                gradient: &mut g,
                hessian: None,
            },
        )
        .unwrap();
        e
    }

    fn gradient(el: &KlTriangle, x: &[[f64; 3]]) -> Vec<f64> {
        let mut e = 0.0;
        let mut g = vec![0.0; 3 * x.len()];
        el.evaluate(
            x,
            ElementOutput {
                energy: &mut e,
                gradient: &mut g,
                hessian: None,
            },
        )
        .unwrap();
        g
    }

    /// Gradient and Hessian against central differences on strongly deformed random states.
    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        let mut rng = Lcg(7);
        for material in [
            Material::StVenantKirchhoff {
                youngs: 10.0,
                poisson: 0.3,
            },
            Material::NeoHookean {
                youngs: 10.0,
                poisson: 0.45,
            },
            Material::IncompressibleNeoHookean { shear_modulus: 3.0 },
        ] {
            for _trial in 0..3 {
                let el = synthetic_element(material, &mut rng);
                let nl = el.nodes.len();
                let base = [[0.0, 0.0, 0.0], [1.1, 0.1, 0.05], [0.3, 0.9, -0.1]];
                let x: Vec<[f64; 3]> = (0..nl)
                    .map(|k| {
                        let b = if k < 3 {
                            base[k]
                        } else {
                            [rng.next(), rng.next(), rng.next()]
                        };
                        [
                            b[0] + 0.3 * rng.next(),
                            b[1] + 0.3 * rng.next(),
                            b[2] + 0.3 * rng.next(),
                        ]
                    })
                    .collect();
                let nd = 3 * nl;
                let mut e = 0.0;
                let mut g = vec![0.0; nd];
                let mut h = vec![0.0; nd * nd];
                el.evaluate(
                    &x,
                    ElementOutput {
                        energy: &mut e,
                        gradient: &mut g,
                        hessian: Some(&mut h),
                    },
                )
                .unwrap();
                let step = 1e-5;
                let gmax = g.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let hmax = h.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let mut worst_g = 0.0_f64;
                let mut worst_h = 0.0_f64;
                for d in 0..nd {
                    let mut xp = x.clone();
                    let mut xm = x.clone();
                    xp[d / 3][d % 3] += step;
                    xm[d / 3][d % 3] -= step;
                    let fd = (energy(&el, &xp) - energy(&el, &xm)) / (2.0 * step);
                    worst_g = worst_g.max((fd - g[d]).abs() / gmax);
                    let (gp, gm) = (gradient(&el, &xp), gradient(&el, &xm));
                    for r in 0..nd {
                        let fd = (gp[r] - gm[r]) / (2.0 * step);
                        worst_h = worst_h.max((fd - h[r * nd + d]).abs() / hmax);
                    }
                }
                println!("{material:?}: gradient error {worst_g:.2e}, Hessian error {worst_h:.2e}");
                assert!(worst_g < 1e-7, "{material:?}: gradient error {worst_g:e}");
                assert!(worst_h < 1e-6, "{material:?}: Hessian error {worst_h:e}");
                for r in 0..nd {
                    for c in 0..nd {
                        assert!(
                            (h[r * nd + c] - h[c * nd + r]).abs() <= 1e-12 * hmax,
                            "Hessian not symmetric"
                        );
                    }
                }
            }
        }
    }
}
