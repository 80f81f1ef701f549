//! Rigid fold (crease) between two smooth regions of a shell, e.g. the kink where a dome cap
//! meets its flat sheet.
//!
//! A Kirchhoff–Love shell keeps the angle of a fold: the two tangent planes rotate together.
//! The curvature stencils of the triangles on each side use one-sided fits (they never reach
//! across the fold, see [`crate::stencil`]); the fold angle is then held by a penalty energy
//! on the conormal derivatives `a = d_nu0` (side 0, pointing out of side 0 across the edge)
//! and `c = d_nu1` (side 1, pointing out of side 1), both linear in the nodal positions, and
//! the edge chord `t = x_b - x_a`:
//!
//! `p = -a / |a|`, `q = c / |c|`, `C = p . q`, `S = (p x q) . t / |t|` (cosine and sine of the
//! fold angle about the edge),
//!
//! `E = K / 2 [ (C - C_ref)^2 + (S - S_ref)^2 ]` `≈ K / 2 (phi - phi_ref)^2`, `K = k L`,
//!
//! with `L` the reference edge length and `k = beta D / l` (`D` the bending stiffness, `l` the
//! mean height of the two triangles on the edge): `beta >> 1` makes the fold rigid compared to
//! the shell next to it. Invariant under rigid motions (all three vectors rotate together and
//! the fit weights sum to zero). Gradient and Hessian are exact (forward-mode second
//! derivatives in the nine components of `a`, `c`, `t`, chained through the linear stencils).
//!
//! Why not the smooth fit across the fold: a quadratic fitted across a kink turns the kink
//! into a reference curvature `~ angle / h`, i.e. an elastic hinge of stiffness `~ D / h`. It
//! stiffens only as the mesh is refined, so forces of folded shells converge slowly (about
//! `O(h^0.5)` for the indented dome cell).

use crate::hyperdual::{dual_cross, dual_dot, dual_normalize, DualVec3, HyperDual};

/// Default penalty factor `beta` of [`Crease`].
pub const DEFAULT_CREASE_PENALTY: f64 = 1e3;

/// Reference data of one crease edge.
#[derive(Clone, Debug)]
pub struct Crease {
    /// Global node numbers of the stencil (edge end points first: `nodes[0] = a`, `nodes[1] = b`).
    pub nodes: Vec<usize>,
    /// `(local node, weight)` of `a = d_nu0`.
    pub side0: Vec<(usize, f64)>,
    /// `(local node, weight)` of `c = d_nu1`.
    pub side1: Vec<(usize, f64)>,
    /// `K = k L` (N mm per rad^2).
    pub stiffness: f64,
    /// `(C_ref, S_ref)` at the reference configuration.
    pub reference: (f64, f64),
}

type D9 = HyperDual<9>;

/// `(C, S)` of the fold from `a`, `c` and `t` given as hyper-duals.
fn fold_terms(a: &DualVec3<9>, c: &DualVec3<9>, t: &DualVec3<9>) -> (D9, D9) {
    let p = dual_normalize(a).map(|v| -v);
    let q = dual_normalize(c);
    let t = dual_normalize(t);
    let cos = dual_dot(&p, &q);
    let sin = dual_dot(&dual_cross(&p, &q), &t);
    (cos, sin)
}

fn combine(w: &[(usize, f64)], x: &[[f64; 3]]) -> [f64; 3] {
    let mut v = [0.0; 3];
    for &(k, wk) in w {
        for i in 0..3 {
            v[i] += wk * x[k][i];
        }
    }
    v
}

impl Crease {
    /// Builds a crease from its stencils; the reference fold is measured at `x_ref` (local
    /// node order). `None` if a conormal derivative or the chord vanishes there.
    pub fn new(
        nodes: Vec<usize>,
        side0: Vec<(usize, f64)>,
        side1: Vec<(usize, f64)>,
        stiffness: f64,
        x_ref: &[[f64; 3]],
    ) -> Option<Crease> {
        let mut crease = Crease {
            nodes,
            side0,
            side1,
            stiffness,
            reference: (0.0, 0.0),
        };
        let (cos, sin) = crease.fold(x_ref)?;
        crease.reference = (cos, sin);
        Some(crease)
    }

    /// `(C, S)` at local positions `x`; `None` if degenerate.
    pub fn fold(&self, x: &[[f64; 3]]) -> Option<(f64, f64)> {
        let (y, _) = self.inputs(x)?;
        let (cos, sin) = fold_terms(&y[0], &y[1], &y[2]);
        Some((cos.value, sin.value))
    }

    /// The nine inputs `(a, c, t)` as independent variables, or `None` if one vanishes.
    #[allow(clippy::type_complexity)]
    fn inputs(&self, x: &[[f64; 3]]) -> Option<([DualVec3<9>; 3], [[f64; 3]; 3])> {
        let a = combine(&self.side0, x);
        let c = combine(&self.side1, x);
        let t = [x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]];
        let raw = [a, c, t];
        let usable = |v: &[f64; 3]| {
            let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            n2.is_finite() && n2 > 0.0
        };
        if !raw.iter().all(usable) {
            return None;
        }
        let var = |k: usize| -> DualVec3<9> {
            [0, 1, 2].map(|i| HyperDual::variable(3 * k + i, raw[k][i]))
        };
        Some(([var(0), var(1), var(2)], raw))
    }

    /// Energy, and adds the gradient (len `3 n`) and optionally the Hessian (row-major
    /// `3n x 3n`) with respect to the local nodal positions.
    ///
    /// # Errors
    /// A message when the stencil degenerates (a conormal derivative or the chord is zero).
    pub fn evaluate(
        &self,
        x: &[[f64; 3]],
        gradient: &mut [f64],
        hessian: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        let (y, _) = self
            .inputs(x)
            .ok_or_else(|| "crease stencil degenerated (zero conormal or edge)".to_string())?;
        let (cos, sin) = fold_terms(&y[0], &y[1], &y[2]);
        let dc = cos - HyperDual::constant(self.reference.0);
        let ds = sin - HyperDual::constant(self.reference.1);
        let e = (dc * dc + ds * ds).scale(0.5 * self.stiffness);
        // d(input k, comp i)/d(local node m, comp i) = coefficient(k, m)
        let n = self.nodes.len();
        let mut coef = vec![[0.0; 3]; n];
        for &(m, w) in &self.side0 {
            coef[m][0] += w;
        }
        for &(m, w) in &self.side1 {
            coef[m][1] += w;
        }
        coef[0][2] -= 1.0;
        coef[1][2] += 1.0;
        for m in 0..n {
            for i in 0..3 {
                let mut g = 0.0;
                for k in 0..3 {
                    g += coef[m][k] * e.gradient[3 * k + i];
                }
                gradient[3 * m + i] += g;
            }
        }
        if let Some(h) = hessian {
            let nd = 3 * n;
            for m in 0..n {
                for l in 0..n {
                    for k1 in 0..3 {
                        let c1 = coef[m][k1];
                        if c1 == 0.0 {
                            continue;
                        }
                        for k2 in 0..3 {
                            let c2 = coef[l][k2];
                            if c2 == 0.0 {
                                continue;
                            }
                            let s = c1 * c2;
                            for i in 0..3 {
                                for j in 0..3 {
                                    h[(3 * m + i) * nd + 3 * l + j] +=
                                        s * e.hessian[3 * k1 + i][3 * k2 + j];
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(e.value)
    }
}
