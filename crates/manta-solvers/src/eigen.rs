//! Eigenvalues nearest zero of the *full* tangent `A = K + Σ c g gᵀ`.
//!
//! Without low-rank terms this is `manta_linalg::eigenvalues_near_zero` on `K`. With low-rank
//! terms (gas cavities) it is a block inverse subspace iteration on the full tangent:
//! `Y = A⁻¹ M X` (Woodbury solves with the held factorisation), `M`-orthonormalisation of `Y`
//! (two passes of modified Gram–Schmidt, fixed DOFs kept zero) and Rayleigh–Ritz
//! `Yᵀ A Y z = θ z`, `X = Y Z`, with `A y = K y + Σ c g (g·y)`. The block has
//! `p = min(n_free, max(k + 2, 2k))` columns; iteration stops after `iters` steps or when the
//! residuals `‖A x - θ M x‖` of the `k` returned pairs are below `1e-12 · max|A_ii|`.
//! The `k` pairs of smallest `|θ|` are returned ascending by value.

use manta_linalg::dense::symmetric_eigen;
use manta_linalg::{eigenvalues_near_zero, EigenEstimate, LinalgError};

use crate::problem::{dot, Tangent};

fn det_rand(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn apply_full(t: &Tangent, x: &[f64], y: &mut [f64]) {
    t.matrix.mul_vec(x, y);
    for term in &t.low_rank {
        let s = term.coefficient * dot(&term.vector, x);
        for (yi, gi) in y.iter_mut().zip(&term.vector) {
            *yi += s * gi;
        }
    }
}

/// Eigenpairs of the full tangent nearest zero (see module docs). `tangent` must be
/// factorised.
pub(crate) fn full_tangent_eigen(
    tangent: &Tangent,
    mass: Option<&[f64]>,
    fixed: Option<&[bool]>,
    k: usize,
    iters: usize,
) -> Result<EigenEstimate, LinalgError> {
    if tangent.low_rank.is_empty() {
        return eigenvalues_near_zero(&tangent.matrix, &tangent.solver, mass, fixed, k, iters);
    }
    let n = tangent.solver.n();
    let free: Vec<bool> = match fixed {
        Some(f) if f.len() == n => f.iter().map(|x| !x).collect(),
        Some(f) => {
            return Err(LinalgError::DimensionMismatch {
                expected: n,
                got: f.len(),
            })
        }
        None => vec![true; n],
    };
    let m: Vec<f64> = match mass {
        Some(m) if m.len() == n => {
            if m.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(LinalgError::InvalidArgument(
                    "mass diagonal entries must be positive and finite",
                ));
            }
            m.to_vec()
        }
        Some(m) => {
            return Err(LinalgError::DimensionMismatch {
                expected: n,
                got: m.len(),
            })
        }
        None => vec![1.0; n],
    };
    let n_free = free.iter().filter(|f| **f).count();
    if n_free == 0 || k == 0 {
        return Ok(EigenEstimate::default());
    }
    let p = n_free.min((k + 2).max(2 * k));
    let k = k.min(p);
    let scale = tangent
        .matrix
        .diagonal()
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()))
        .max(1e-300);
    let mdot = |x: &[f64], y: &[f64]| -> f64 {
        x.iter().zip(y).zip(&m).map(|((a, b), w)| a * b * w).sum()
    };
    let mut salt = 0u64;
    let mut x: Vec<Vec<f64>> = (0..p)
        .map(|j| {
            (0..n)
                .map(|i| {
                    if free[i] {
                        det_rand(((j as u64) << 32) ^ i as u64)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let mut out = EigenEstimate::default();
    let mut ax = vec![0.0; n];
    for _ in 0..iters.max(1) {
        // Y = A^{-1} M X
        for col in x.iter_mut() {
            for i in 0..n {
                col[i] *= m[i];
            }
            tangent.solve(col)?;
            for i in 0..n {
                if !free[i] {
                    col[i] = 0.0;
                }
            }
        }
        // M-orthonormalise
        for j in 0..p {
            for attempt in 0..4 {
                let before = mdot(&x[j], &x[j]).sqrt();
                for _ in 0..2 {
                    for i in 0..j {
                        let (head, tail) = x.split_at_mut(j);
                        let h = mdot(&head[i], &tail[0]);
                        for (a, b) in tail[0].iter_mut().zip(&head[i]) {
                            *a -= h * b;
                        }
                    }
                }
                let nrm = mdot(&x[j], &x[j]).sqrt();
                if nrm.is_finite() && nrm > 1e-10 * before && nrm > 0.0 {
                    x[j].iter_mut().for_each(|v| *v /= nrm);
                    break;
                }
                salt += 1;
                for (i, v) in x[j].iter_mut().enumerate() {
                    *v = if free[i] {
                        det_rand((salt << 40) ^ i as u64)
                    } else {
                        0.0
                    };
                }
                if attempt == 3 {
                    x[j].iter_mut().for_each(|v| *v = 0.0);
                }
            }
        }
        // Rayleigh-Ritz
        let ay: Vec<Vec<f64>> = x
            .iter()
            .map(|col| {
                apply_full(tangent, col, &mut ax);
                (0..n).map(|i| if free[i] { ax[i] } else { 0.0 }).collect()
            })
            .collect();
        let mut h = vec![0.0; p * p];
        for i in 0..p {
            for j in i..p {
                let v = dot(&x[i], &ay[j]);
                h[i * p + j] = v;
                h[j * p + i] = v;
            }
        }
        if h.iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::NotFinite {
                what: "Rayleigh-Ritz matrix",
                index: 0,
            });
        }
        let (w, v) = symmetric_eigen(&h, p);
        let mut newx = vec![vec![0.0; n]; p];
        let mut newax = vec![vec![0.0; n]; p];
        for c in 0..p {
            for r in 0..p {
                let z = v[r * p + c];
                if z != 0.0 {
                    for i in 0..n {
                        newx[c][i] += z * x[r][i];
                        newax[c][i] += z * ay[r][i];
                    }
                }
            }
        }
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&a, &b| w[a].abs().total_cmp(&w[b].abs()));
        order.truncate(k);
        order.sort_by(|&a, &b| w[a].total_cmp(&w[b]));
        let residuals: Vec<f64> = order
            .iter()
            .map(|&c| {
                (0..n)
                    .map(|i| (newax[c][i] - w[c] * m[i] * newx[c][i]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        out = EigenEstimate {
            values: order.iter().map(|&c| w[c]).collect(),
            vectors: order.iter().map(|&c| newx[c].clone()).collect(),
            residuals: residuals.clone(),
        };
        x = newx;
        if residuals.iter().all(|r| *r <= 1e-12 * scale) {
            break;
        }
    }
    Ok(out)
}
