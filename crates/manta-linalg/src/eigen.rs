//! Eigenvalues nearest zero by block shift-invert iteration with Rayleigh–Ritz.

use crate::dense::{rotate_block, symmetric_eigen};
use crate::error::LinalgError;
use crate::ldlt::LdltSolver;
use crate::matrix::SymmetricMatrix;

/// Ritz approximations of eigenpairs `A x = lambda M x`.
#[derive(Clone, Debug, Default)]
pub struct EigenEstimate {
    /// Ritz values, ascending.
    pub values: Vec<f64>,
    /// Ritz vectors, `M`-normalised (`x^T M x = 1`), zero on fixed DOFs.
    pub vectors: Vec<Vec<f64>>,
    /// `||A x - lambda M x||_2` for each pair (with the normalisation above).
    pub residuals: Vec<f64>,
}

/// Deterministic pseudo-random number in `[-1, 1)` (splitmix64 of `seed`).
fn det_rand(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn m_dot(m: &[f64], x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).zip(m).map(|((a, b), w)| a * b * w).sum()
}

/// `M`-orthonormalises the block in place (two passes of modified Gram–Schmidt). A vector
/// that becomes numerically dependent is replaced by a fresh deterministic random vector.
fn m_orthonormalize(x: &mut [Vec<f64>], m: &[f64], free: &[bool], salt: &mut u64) {
    let p = x.len();
    for j in 0..p {
        for attempt in 0..4 {
            let before = m_dot(m, &x[j], &x[j]).sqrt();
            for _pass in 0..2 {
                for i in 0..j {
                    let (head, tail) = x.split_at_mut(j);
                    let h = m_dot(m, &head[i], &tail[0]);
                    for (a, b) in tail[0].iter_mut().zip(&head[i]) {
                        *a -= h * b;
                    }
                }
            }
            let nrm = m_dot(m, &x[j], &x[j]).sqrt();
            if nrm.is_finite() && nrm > 1e-10 * before && nrm > 0.0 {
                x[j].iter_mut().for_each(|v| *v /= nrm);
                break;
            }
            // dependent: restart this column with a new random vector
            *salt += 1;
            for (i, v) in x[j].iter_mut().enumerate() {
                *v = if free[i] {
                    det_rand((*salt << 32) ^ i as u64)
                } else {
                    0.0
                };
            }
            if attempt == 3 {
                x[j].iter_mut().for_each(|v| *v = 0.0);
            }
        }
    }
}

/// Eigenvalue(s) of the symmetric `matrix` (`A`) nearest zero for `A x = lambda M x`
/// (`M = diag(mass_diag)`, identity if `None`) by block shift-invert (inverse) subspace
/// iteration `X <- K^{-1} M X` with the factorisation held by `solver` (`K`, normally `A`
/// itself, or `A - sigma M` to target eigenvalues near `sigma`), `M`-orthonormalisation and
/// Rayleigh–Ritz on `A` (`X^T A X y = theta y`) after every step.
///
/// The block has `p = min(n_free, max(k + 2, 2k))` deterministic pseudo-random start
/// vectors; the `k` Ritz values of smallest `|theta|` are returned, ascending by value.
/// Entries of `fixed` DOFs are kept zero (the problem is restricted to the free DOFs).
/// Iteration stops after `iters` steps or earlier once all returned residuals are below
/// `1e-14 * max_i |A_ii|`. Convergence per step is about `|lambda_i / lambda_{p+1}|`.
pub fn eigenvalues_near_zero(
    matrix: &SymmetricMatrix,
    solver: &LdltSolver,
    mass_diag: Option<&[f64]>,
    fixed: Option<&[bool]>,
    k: usize,
    iters: usize,
) -> Result<EigenEstimate, LinalgError> {
    let n = matrix.n();
    if solver.n() != n {
        return Err(LinalgError::DimensionMismatch {
            expected: n,
            got: solver.n(),
        });
    }
    if matrix.values.len() != matrix.pattern.nnz() {
        return Err(LinalgError::DimensionMismatch {
            expected: matrix.pattern.nnz(),
            got: matrix.values.len(),
        });
    }
    if let Some(index) = matrix.values.iter().position(|v| !v.is_finite()) {
        return Err(LinalgError::NotFinite {
            what: "matrix values",
            index,
        });
    }
    let diagonal = matrix.diagonal();
    eigenvalues_near_zero_of(
        n,
        &diagonal,
        &|x, y| matrix.mul_vec(x, y),
        &mut |block, columns| solver.solve_in_place_multi(block, columns),
        mass_diag,
        fixed,
        k,
        iters,
    )
}

/// `B <- A^{-1} B` for a block of `p` column-major columns.
pub type BlockSolve<'a> = dyn FnMut(&mut [f64], usize) -> Result<(), LinalgError> + 'a;

/// The same iteration for an operator given by its action `apply(x, y)`: `y = A x`, a block
/// solve `solve(B, p)`: `B <- A^{-1} B` for `p` column-major columns, and its diagonal (for the
/// convergence scale). Used for tangents with low-rank terms (`K + sum c g g^T`).
#[allow(clippy::too_many_arguments)]
pub fn eigenvalues_near_zero_of(
    n: usize,
    diagonal: &[f64],
    apply: &dyn Fn(&[f64], &mut [f64]),
    solve: &mut BlockSolve<'_>,
    mass_diag: Option<&[f64]>,
    fixed: Option<&[bool]>,
    k: usize,
    iters: usize,
) -> Result<EigenEstimate, LinalgError> {
    let _phase = crate::phases::enter(crate::Phase::Eigen);
    let free = free_dofs(n, fixed)?;
    let m = masked_mass(n, mass_diag, &free)?;
    let n_free = free.iter().filter(|&&f| f).count();
    let k = k.min(n_free);
    if k == 0 {
        return Ok(EigenEstimate::default());
    }
    let p = n_free.min((k + 2).max(2 * k));
    let anorm = diagonal
        .iter()
        .zip(&free)
        .filter(|(_, &f)| f)
        .fold(0.0f64, |s, (v, _)| s.max(v.abs()));

    let mut block = SubspaceBlock::new(n, p, &free, &m);
    for it in 0..=iters {
        if it > 0 {
            block.inverse_step(solve)?;
        }
        block.rayleigh_ritz(apply);
        if block.res[..k]
            .iter()
            .all(|&r| r <= 1e-14 * anorm.max(f64::MIN_POSITIVE))
        {
            break;
        }
    }
    Ok(block.lowest(k))
}

/// Free-DOF mask: the complement of `fixed` (all free when `None`), checked to have length `n`.
fn free_dofs(n: usize, fixed: Option<&[bool]>) -> Result<Vec<bool>, LinalgError> {
    Ok(match fixed {
        Some(f) => {
            if f.len() != n {
                return Err(LinalgError::DimensionMismatch {
                    expected: n,
                    got: f.len(),
                });
            }
            f.iter().map(|b| !b).collect()
        }
        None => vec![true; n],
    })
}

/// The mass diagonal (identity when `None`) with the fixed DOFs zeroed, after checking it has
/// length `n`, finite entries and positive entries on the free DOFs.
fn masked_mass(
    n: usize,
    mass_diag: Option<&[f64]>,
    free: &[bool],
) -> Result<Vec<f64>, LinalgError> {
    Ok(match mass_diag {
        Some(md) => {
            if md.len() != n {
                return Err(LinalgError::DimensionMismatch {
                    expected: n,
                    got: md.len(),
                });
            }
            for (i, &v) in md.iter().enumerate() {
                if !v.is_finite() {
                    return Err(LinalgError::NotFinite {
                        what: "mass diagonal",
                        index: i,
                    });
                }
                if free[i] && v <= 0.0 {
                    return Err(LinalgError::InvalidArgument(
                        "mass diagonal must be positive on free dofs",
                    ));
                }
            }
            md.iter()
                .zip(free)
                .map(|(&v, &f)| if f { v } else { 0.0 })
                .collect()
        }
        None => free.iter().map(|&f| if f { 1.0 } else { 0.0 }).collect(),
    })
}

/// State of the block inverse iteration: `p` vectors `X` (zero on fixed DOFs), `A X`, and
/// the Ritz values and residual norms of the last Rayleigh–Ritz step, nearest zero first.
struct SubspaceBlock<'a> {
    n: usize,
    p: usize,
    free: &'a [bool],
    m: &'a [f64],
    x: Vec<Vec<f64>>,
    ax: Vec<Vec<f64>>,
    theta: Vec<f64>,
    res: Vec<f64>,
    /// Column-major `n x p` workspace of the block solve.
    buf: Vec<f64>,
    /// Re-seed counter of the orthonormalisation.
    salt: u64,
}

impl<'a> SubspaceBlock<'a> {
    /// Deterministic pseudo-random start block on the free DOFs.
    fn new(n: usize, p: usize, free: &'a [bool], m: &'a [f64]) -> Self {
        let x: Vec<Vec<f64>> = (0..p)
            .map(|j| {
                (0..n)
                    .map(|i| {
                        if free[i] {
                            det_rand(((j as u64) << 40) ^ i as u64)
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        SubspaceBlock {
            n,
            p,
            free,
            m,
            x,
            ax: vec![vec![0.0; n]; p],
            theta: vec![0.0; p],
            res: vec![0.0; p],
            buf: vec![0.0; n * p],
            salt: 0,
        }
    }

    /// One inverse-iteration step `X <- A^{-1} M X`, the fixed DOFs zeroed.
    fn inverse_step(&mut self, solve: &mut BlockSolve<'_>) -> Result<(), LinalgError> {
        let (n, m, free) = (self.n, self.m, self.free);
        for (j, xj) in self.x.iter().enumerate() {
            for i in 0..n {
                self.buf[j * n + i] = m[i] * xj[i];
            }
        }
        solve(&mut self.buf, self.p)?;
        for (j, xj) in self.x.iter_mut().enumerate() {
            for i in 0..n {
                xj[i] = if free[i] { self.buf[j * n + i] } else { 0.0 };
            }
        }
        Ok(())
    }

    /// M-orthonormalises `X`, then Rayleigh–Ritz: the eigenpairs `(theta, q)` of
    /// `H = X^T A X` rotate `X` and `A X` to the Ritz vectors ordered by `|theta|`, with
    /// residuals `|A x - theta M x|`.
    fn rayleigh_ritz(&mut self, apply: &dyn Fn(&[f64], &mut [f64])) {
        let (n, p, m, free) = (self.n, self.p, self.m, self.free);
        m_orthonormalize(&mut self.x, m, free, &mut self.salt);
        for (xj, axj) in self.x.iter().zip(self.ax.iter_mut()) {
            apply(xj, axj);
            for (v, &f) in axj.iter_mut().zip(free) {
                if !f {
                    *v = 0.0;
                }
            }
        }
        let mut h = vec![0.0; p * p];
        for a in 0..p {
            for b in a..p {
                let v: f64 = self.x[a].iter().zip(&self.ax[b]).map(|(u, w)| u * w).sum();
                h[a * p + b] = v;
                h[b * p + a] = v;
            }
        }
        let (w, q) = symmetric_eigen(&h, p);
        // order Ritz pairs by |theta| (nearest zero first)
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&a, &b| w[a].abs().total_cmp(&w[b].abs()).then(a.cmp(&b)));
        self.x = rotate_block(&self.x, &order, &q, n, p);
        self.ax = rotate_block(&self.ax, &order, &q, n, p);
        for (j, &c) in order.iter().enumerate() {
            self.theta[j] = w[c];
            self.res[j] = self.x[j]
                .iter()
                .zip(&self.ax[j])
                .zip(m)
                .map(|((xi, ai), mi)| {
                    let r = ai - w[c] * mi * xi;
                    r * r
                })
                .sum::<f64>()
                .sqrt();
        }
    }

    /// The `k` Ritz pairs nearest zero, in ascending order of eigenvalue.
    fn lowest(&self, k: usize) -> EigenEstimate {
        let mut sel: Vec<usize> = (0..k).collect();
        sel.sort_by(|&a, &b| self.theta[a].total_cmp(&self.theta[b]));
        EigenEstimate {
            values: sel.iter().map(|&j| self.theta[j]).collect(),
            vectors: sel.iter().map(|&j| self.x[j].clone()).collect(),
            residuals: sel.iter().map(|&j| self.res[j]).collect(),
        }
    }
}
