//! Dense toy problems for the solver tests.
#![allow(dead_code)]

use std::sync::Arc;

use manta_linalg::{LowRankTerm, SparsityPattern};
use manta_solvers::{Problem, ProblemError};

/// A small dense problem: residual, load vector, potential and Hessian.
pub trait Toy {
    fn n(&self) -> usize;
    /// (r, q, Π)
    fn eval(&self, u: &[f64], lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError>;
    fn hessian(&self, u: &[f64], lambda: f64) -> Vec<Vec<f64>>;
    /// Dense rank-one tangent terms (c, g) NOT included in `hessian` (but in `eval`).
    fn low_rank(&self, _u: &[f64], _lambda: f64) -> Vec<(f64, Vec<f64>)> {
        Vec::new()
    }
}

pub struct Dense<T: Toy> {
    pub toy: T,
    pub pattern: Arc<SparsityPattern>,
    pub residual_calls: usize,
    pub tangent_calls: usize,
}

pub fn full_pattern(n: usize) -> Arc<SparsityPattern> {
    let nodes: Vec<usize> = (0..n).collect();
    Arc::new(SparsityPattern::from_element_nodes(n, 1, [&nodes[..]]))
}

impl<T: Toy> Dense<T> {
    pub fn new(toy: T) -> Self {
        let pattern = full_pattern(toy.n());
        Self {
            toy,
            pattern,
            residual_calls: 0,
            tangent_calls: 0,
        }
    }
}

impl<T: Toy> Problem for Dense<T> {
    fn num_dofs(&self) -> usize {
        self.toy.n()
    }
    fn pattern(&self) -> Arc<SparsityPattern> {
        self.pattern.clone()
    }
    fn residual(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        q: &mut [f64],
    ) -> Result<Option<f64>, ProblemError> {
        self.residual_calls += 1;
        let (rr, qq, e) = self.toy.eval(u, lambda)?;
        r.copy_from_slice(&rr);
        q.copy_from_slice(&qq);
        Ok(Some(e))
    }
    fn tangent(
        &mut self,
        u: &[f64],
        lambda: f64,
        values: &mut [f64],
        low_rank: &mut Vec<LowRankTerm>,
    ) -> Result<(), ProblemError> {
        self.tangent_calls += 1;
        for (coefficient, vector) in self.toy.low_rank(u, lambda) {
            low_rank.push(LowRankTerm {
                coefficient,
                vector,
            });
        }
        let h = self.toy.hessian(u, lambda);
        let n = self.toy.n();
        for (r, row) in h.iter().enumerate().take(n) {
            for (c, &v) in row.iter().enumerate().skip(r) {
                if let Some(p) = self.pattern.position(r, c) {
                    values[p] = v;
                }
            }
        }
        Ok(())
    }
}

/// Two nonlinear (hardening) springs in series, loads f on both dofs:
/// Π = ½k1 x0² + ¼c x0⁴ + ½k2 (x1-x0)² + ¼c (x1-x0)⁴ - λ (f0 x0 + f1 x1).
#[derive(Clone, Copy)]
pub struct Springs {
    pub k1: f64,
    pub k2: f64,
    pub c: f64,
    pub f: [f64; 2],
}

impl Toy for Springs {
    fn n(&self) -> usize {
        2
    }
    fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (x0, d) = (u[0], u[1] - u[0]);
        let s0 = self.k1 * x0 + self.c * x0.powi(3);
        let s1 = self.k2 * d + self.c * d.powi(3);
        let r = vec![s0 - s1 - l * self.f[0], s1 - l * self.f[1]];
        let e = 0.5 * self.k1 * x0 * x0
            + 0.25 * self.c * x0.powi(4)
            + 0.5 * self.k2 * d * d
            + 0.25 * self.c * d.powi(4)
            - l * (self.f[0] * u[0] + self.f[1] * u[1]);
        Ok((r, self.f.to_vec(), e))
    }
    fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
        let (x0, d) = (u[0], u[1] - u[0]);
        let a = self.k1 + 3.0 * self.c * x0 * x0;
        let b = self.k2 + 3.0 * self.c * d * d;
        vec![vec![a + b, -b], vec![-b, b]]
    }
}

/// Shallow von Mises two-bar truss (exact geometry, linear bar force in the length change),
/// apex deflection w (down positive), plus an optional series spring ks to a load point v
/// (dof 1) carrying the load P λ. Without the spring the load acts on w directly.
///
/// Π = k (l - L0)² [+ ½ ks (v - w)²] - λ P (w or v),  l = √(L² + (H - w)²).
#[derive(Clone, Copy)]
pub struct Truss {
    pub k: f64,
    pub half_span: f64,
    pub height: f64,
    pub p: f64,
    pub series_spring: Option<f64>,
}

impl Truss {
    pub fn l0(&self) -> f64 {
        (self.half_span.powi(2) + self.height.powi(2)).sqrt()
    }
    pub fn len(&self, w: f64) -> f64 {
        (self.half_span.powi(2) + (self.height - w).powi(2)).sqrt()
    }
    /// Truss resisting force r_t(w) = dΠ_t/dw.
    pub fn force(&self, w: f64) -> f64 {
        let l = self.len(w);
        -2.0 * self.k * (l - self.l0()) * (self.height - w) / l
    }
    /// dr_t/dw.
    pub fn stiffness(&self, w: f64) -> f64 {
        let l = self.len(w);
        let hw = self.height - w;
        2.0 * self.k * (hw * hw / (l * l) + (l - self.l0()) * self.half_span.powi(2) / l.powi(3))
    }
    /// Analytic load factor on the equilibrium path as function of w.
    pub fn lambda_of_w(&self, w: f64) -> f64 {
        self.force(w) / self.p
    }
    /// First limit point (root of the stiffness in (0, H)) by bisection.
    pub fn first_limit(&self) -> (f64, f64) {
        let (mut a, mut b) = (0.0, self.height);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if self.stiffness(m) > 0.0 {
                a = m
            } else {
                b = m
            }
        }
        let w = 0.5 * (a + b);
        (w, self.lambda_of_w(w))
    }
    /// Second limit point (root of the stiffness in (H, 2H)).
    pub fn second_limit(&self) -> (f64, f64) {
        let (mut a, mut b) = (self.height, 2.0 * self.height);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if self.stiffness(m) < 0.0 {
                a = m
            } else {
                b = m
            }
        }
        let w = 0.5 * (a + b);
        (w, self.lambda_of_w(w))
    }
}

impl Toy for Truss {
    fn n(&self) -> usize {
        if self.series_spring.is_some() {
            2
        } else {
            1
        }
    }
    fn eval(&self, u: &[f64], lam: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let w = u[0];
        let l = self.len(w);
        let et = self.k * (l - self.l0()).powi(2);
        match self.series_spring {
            None => Ok((
                vec![self.force(w) - lam * self.p],
                vec![self.p],
                et - lam * self.p * w,
            )),
            Some(ks) => {
                let v = u[1];
                Ok((
                    vec![self.force(w) - ks * (v - w), ks * (v - w) - lam * self.p],
                    vec![0.0, self.p],
                    et + 0.5 * ks * (v - w).powi(2) - lam * self.p * v,
                ))
            }
        }
    }
    fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
        let kt = self.stiffness(u[0]);
        match self.series_spring {
            None => vec![vec![kt]],
            Some(ks) => vec![vec![kt + ks, -ks], vec![-ks, ks]],
        }
    }
}

/// Pitchfork: Π = ½k x² - λ x + ½(a - x) y² + ¼ b y⁴.
/// Fundamental path y = 0, x = λ/k, critical at λc = k a; bifurcated branch
/// x = a + b y², λ = k a + (k b - ½) y² (stable if k b > ½).
#[derive(Clone, Copy)]
pub struct Pitchfork {
    pub k: f64,
    pub a: f64,
    pub b: f64,
}

impl Toy for Pitchfork {
    fn n(&self) -> usize {
        2
    }
    fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (x, y) = (u[0], u[1]);
        let r = vec![
            self.k * x - l - 0.5 * y * y,
            (self.a - x) * y + self.b * y.powi(3),
        ];
        let e =
            0.5 * self.k * x * x - l * x + 0.5 * (self.a - x) * y * y + 0.25 * self.b * y.powi(4);
        Ok((r, vec![1.0, 0.0], e))
    }
    fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
        let (x, y) = (u[0], u[1]);
        vec![
            vec![self.k, -y],
            vec![-y, self.a - x + 3.0 * self.b * y * y],
        ]
    }
}

/// Softening spring with an asymptote: r = k tanh(u) - λ (no solution for λ ≥ k, no limit
/// point: K = k sech²u > 0).
pub struct Tanh {
    pub k: f64,
}

impl Toy for Tanh {
    fn n(&self) -> usize {
        1
    }
    fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        Ok((
            vec![self.k * u[0].tanh() - l],
            vec![1.0],
            self.k * u[0].cosh().ln() - l * u[0],
        ))
    }
    fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
        vec![vec![self.k / u[0].cosh().powi(2)]]
    }
}

/// Springs plus a "gas cavity" rank-one term ½ cg (g·u)² whose stiffness cg g gᵀ is passed as a
/// low-rank tangent term only.
pub struct GasSprings {
    pub springs: Springs,
    pub cg: f64,
    pub g: [f64; 2],
}

impl Toy for GasSprings {
    fn n(&self) -> usize {
        2
    }
    fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (mut r, q, mut e) = self.springs.eval(u, l)?;
        let gu = self.g[0] * u[0] + self.g[1] * u[1];
        r[0] += self.cg * gu * self.g[0];
        r[1] += self.cg * gu * self.g[1];
        e += 0.5 * self.cg * gu * gu;
        Ok((r, q, e))
    }
    fn hessian(&self, u: &[f64], l: f64) -> Vec<Vec<f64>> {
        self.springs.hessian(u, l)
    }
    fn low_rank(&self, _u: &[f64], _l: f64) -> Vec<(f64, Vec<f64>)> {
        vec![(self.cg, self.g.to_vec())]
    }
}
