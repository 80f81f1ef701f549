//! First and second derivatives of the Kirchhoff–Love triangle's second fundamental form.
//!
//! With `G_c = Σ_k M_kc x_k` (the curvature operator, linear in the positions), `z = e1 × e2`
//! (`e1 = x_1 - x_0`, `e2 = x_2 - x_0`), `r = |z|` and `n = z / r`, the element's form is
//! `b_c = n · G_c`. Its gradient is
//!
//! `∂b_c/∂x_k = M_kcᵀ n + [k < 3] J_kᵀ G_c`,  `J_k = ∂n/∂x_k = P Z_k / r`,  `P = I - n nᵀ`,
//!
//! with `Z_k = ∂z/∂x_k`: `Z_0 = [e2]× - [e1]×`, `Z_1 = -[e2]×`, `Z_2 = [e1]×`. For weights `m`
//! (the bending moments), `Σ_c m_c ∂²b_c` has
//! * the vertex–vertex part `Z_jᵀ H_zz Z_k` plus the bilinear part of `z` weighted by
//!   `w = P v / r` (`v = Σ_c m_c G_c`, `H_zz = ∂²(n · v)/∂z²`);
//! * the cross parts `J_jᵀ Q_k + Q_kᵀ J_j` with `Q_k = Σ_c m_c M_kc`.
//!
//! The elastic element ([`KlTriangle::evaluate`]) and the viscous one ([`crate::KelvinVoigt`])
//! share these.

use crate::kl_triangle::KlTriangle;
use crate::ModelError;
use manta_mesh::vec3::{cross, dot, sub};

type Mat3 = [[f64; 3]; 3];

/// `[a]x` with `[a]x b = a x b`.
fn skew(a: [f64; 3]) -> Mat3 {
    [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
}

fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

fn transpose(a: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[j][i];
        }
    }
    c
}

/// The second form `b` of one element at a configuration, and what its derivatives need.
pub struct SecondForm {
    /// `G_c` (Voigt, three 3-vectors).
    pub g: [[f64; 3]; 3],
    /// Unit normal `n` of the deformed triangle.
    pub normal: [f64; 3],
    /// `b_c = n · G_c`.
    pub b: [f64; 3],
    /// `∂b_c/∂x_k` stored as `gradient[k][c][i]` (local node `k`, component `i`).
    pub gradient: Vec<[[f64; 3]; 3]>,
    /// `r = |e1 × e2|`.
    r: f64,
    /// `Z_k = ∂z/∂x_k` of the three vertices.
    zk: [Mat3; 3],
    /// `J_k = ∂n/∂x_k` of the three vertices.
    jk: [Mat3; 3],
}

impl KlTriangle {
    /// `b`, `n`, `G` and `∂b/∂x` at positions `x` (local order).
    pub fn second_form_derivatives(&self, x: &[[f64; 3]]) -> Result<SecondForm, ModelError> {
        let g = self.curvature_vectors(x);
        let (e1, e2) = (sub(x[1], x[0]), sub(x[2], x[0]));
        let z = cross(e1, e2);
        let r = dot(z, z).sqrt();
        if !(r.is_finite() && r > 0.0) {
            return Err(ModelError::Element(
                "degenerate (collapsed) triangle in the deformed state".into(),
            ));
        }
        let n = [z[0] / r, z[1] / r, z[2] / r];
        let zk = {
            let (s1, s2) = (skew(e1), skew(e2));
            let z0 = std::array::from_fn(|i| std::array::from_fn(|j| s2[i][j] - s1[i][j]));
            let z1 = std::array::from_fn(|i| std::array::from_fn(|j| -s2[i][j]));
            [z0, z1, s1]
        };
        let proj: Mat3 = std::array::from_fn(|i| {
            std::array::from_fn(|j| f64::from(u8::from(i == j)) - n[i] * n[j])
        });
        let jk: [Mat3; 3] = std::array::from_fn(|k| {
            let pz = matmul(&proj, &zk[k]);
            pz.map(|row| row.map(|v| v / r))
        });
        let gradient = self.form_gradient(&g, n, &jk);
        Ok(SecondForm {
            b: [dot(n, g[0]), dot(n, g[1]), dot(n, g[2])],
            g,
            normal: n,
            gradient,
            r,
            zk,
            jk,
        })
    }

    /// `∂b_c/∂x_k = M_kcᵀ n + [k < 3] J_kᵀ G_c` (see the module doc).
    fn form_gradient(&self, g: &[[f64; 3]; 3], n: [f64; 3], jk: &[Mat3; 3]) -> Vec<[[f64; 3]; 3]> {
        let mut db: Vec<[[f64; 3]; 3]> = self
            .operator
            .scalar
            .iter()
            .map(|sk| std::array::from_fn(|c| n.map(|ni| sk[c] * ni)))
            .collect();
        for &(k, coef, u) in &self.operator.projected {
            let un = dot(u, n);
            for c in 0..3 {
                for i in 0..3 {
                    db[k][c][i] += coef[c] * un * u[i];
                }
            }
        }
        for (k, j) in jk.iter().enumerate() {
            for c in 0..3 {
                for i in 0..3 {
                    db[k][c][i] += j[0][i] * g[c][0] + j[1][i] * g[c][1] + j[2][i] * g[c][2];
                }
            }
        }
        db
    }
}

impl SecondForm {
    /// `Σ_c m_c ∂b_c/∂x` added to `out` (3 per local node).
    pub fn add_weighted_gradient(&self, m: [f64; 3], out: &mut [f64]) {
        for (k, dk) in self.gradient.iter().enumerate() {
            for i in 0..3 {
                out[3 * k + i] += m[0] * dk[0][i] + m[1] * dk[1][i] + m[2] * dk[2][i];
            }
        }
    }

    /// `Σ_c m_c ∂²b_c/∂x²` added to `h` (row-major, `nd x nd`, `nd = 3` x local nodes) for the
    /// element `el` these derivatives belong to.
    pub fn add_weighted_hessian(&self, el: &KlTriangle, m: [f64; 3], h: &mut [f64]) {
        let nd = 3 * self.gradient.len();
        self.add_vertex_part(m, nd, h);
        self.add_cross_part(el, m, nd, h);
    }

    /// `∂²(n · v)` over the vertices, `v = Σ_c m_c G_c` held fixed.
    fn add_vertex_part(&self, m: [f64; 3], nd: usize, h: &mut [f64]) {
        let (n, r) = (self.normal, self.r);
        let v: [f64; 3] = std::array::from_fn(|i| {
            m[0] * self.g[0][i] + m[1] * self.g[1][i] + m[2] * self.g[2][i]
        });
        let vn = dot(v, n);
        let w: [f64; 3] = std::array::from_fn(|i| (v[i] - vn * n[i]) / r);
        let hzz: Mat3 = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let delta = f64::from(u8::from(i == j));
                (-v[i] * n[j] - n[i] * v[j] - vn * delta + 3.0 * vn * n[i] * n[j]) / (r * r)
            })
        });
        // C = -[w]x enters the bilinear part of z = e1 x e2: H01 = C, H02 = -C, H12 = C.
        let cw = skew(w).map(|row| row.map(|x| -x));
        for j in 0..3 {
            let zh = matmul(&transpose(&self.zk[j]), &hzz);
            for k in 0..3 {
                let blk = matmul(&zh, &self.zk[k]);
                let sign = match (j, k) {
                    (0, 1) | (1, 2) | (2, 0) => 1.0,
                    (0, 2) | (1, 0) | (2, 1) => -1.0,
                    _ => 0.0,
                };
                for p in 0..3 {
                    for q in 0..3 {
                        h[(3 * j + p) * nd + 3 * k + q] += blk[p][q] + sign * cw[p][q];
                    }
                }
            }
        }
    }

    /// `J_jᵀ Q_k + Q_kᵀ J_j` with `Q_k = Σ_c m_c M_kc`.
    fn add_cross_part(&self, el: &KlTriangle, m: [f64; 3], nd: usize, h: &mut [f64]) {
        let mut q_blocks = vec![[[0.0; 3]; 3]; self.gradient.len()];
        for (k, sk) in el.operator.scalar.iter().enumerate() {
            let sm = m[0] * sk[0] + m[1] * sk[1] + m[2] * sk[2];
            for d in 0..3 {
                q_blocks[k][d][d] = sm;
            }
        }
        for &(k, coef, u) in &el.operator.projected {
            let cm = m[0] * coef[0] + m[1] * coef[1] + m[2] * coef[2];
            for p in 0..3 {
                for q in 0..3 {
                    q_blocks[k][p][q] += cm * u[p] * u[q];
                }
            }
        }
        for (k, qk) in q_blocks.iter().enumerate() {
            for j in 0..3 {
                let blk = matmul(&transpose(&self.jk[j]), qk);
                for p in 0..3 {
                    for q in 0..3 {
                        h[(3 * j + p) * nd + 3 * k + q] += blk[p][q];
                        h[(3 * k + q) * nd + 3 * j + p] += blk[p][q];
                    }
                }
            }
        }
    }
}
