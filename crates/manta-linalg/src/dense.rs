//! Small dense helpers (row-major): cyclic Jacobi eigen-decomposition, the rotation of a
//! block of vectors by its eigenvectors, and LU solve.

/// Eigen-decomposition `A = V diag(w) V^T` of a symmetric `n x n` row-major matrix by the
/// cyclic Jacobi method. Returns `(w, v)` with eigenvalues ascending and `v[i*n + k]` the
/// `i`-th component of eigenvector `k`. Only the upper triangle is trusted (the matrix is
/// symmetrised first). Intended for small `n` (capacitance / Rayleigh–Ritz / tests).
pub fn symmetric_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    assert_eq!(a.len(), n * n, "matrix must be n x n");
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let v = a[i * n + j];
            m[i * n + j] = v;
            m[j * n + i] = v;
        }
    }
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    for _sweep in 0..100 {
        let mut off = 0.0;
        let mut tot = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = m[i * n + j] * m[i * n + j];
                tot += x;
                if i != j {
                    off += x;
                }
            }
        }
        if off <= 1e-30 * tot || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = m[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let app = m[p * n + p];
                let aqq = m[q * n + q];
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let mkp = m[k * n + p];
                    let mkq = m[k * n + q];
                    m[k * n + p] = c * mkp - s * mkq;
                    m[k * n + q] = s * mkp + c * mkq;
                }
                for k in 0..n {
                    let mpk = m[p * n + k];
                    let mqk = m[q * n + k];
                    m[p * n + k] = c * mpk - s * mqk;
                    m[q * n + k] = s * mpk + c * mqk;
                }
                for k in 0..n {
                    let vkp = v[k * n + p];
                    let vkq = v[k * n + q];
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| m[x * n + x].total_cmp(&m[y * n + y]));
    let w: Vec<f64> = order.iter().map(|&k| m[k * n + k]).collect();
    let mut vs = vec![0.0; n * n];
    for (newk, &k) in order.iter().enumerate() {
        for i in 0..n {
            vs[i * n + newk] = v[i * n + k];
        }
    }
    (w, vs)
}

/// Solves `A x = b` (`n x n` row-major, `b` overwritten by `x`) by LU with partial pivoting.
/// Returns `Err((k, pivot / scale))` if the `k`-th pivot satisfies `|u_kk| <= tol * max|A_ij|`.
pub fn lu_solve(a: &[f64], n: usize, b: &mut [f64], tol: f64) -> Result<(), (usize, f64)> {
    let mut m = a.to_vec();
    let scale = m.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let scale = if scale > 0.0 { scale } else { 1.0 };
    for k in 0..n {
        let mut piv = k;
        for i in k + 1..n {
            if m[i * n + k].abs() > m[piv * n + k].abs() {
                piv = i;
            }
        }
        let pv = m[piv * n + k];
        if !pv.is_finite() || pv.abs() <= tol * scale {
            return Err((k, if pv.is_finite() { pv / scale } else { 0.0 }));
        }
        if piv != k {
            for j in 0..n {
                m.swap(k * n + j, piv * n + j);
            }
            b.swap(k, piv);
        }
        for i in k + 1..n {
            let f = m[i * n + k] / pv;
            if f != 0.0 {
                for j in k..n {
                    m[i * n + j] -= f * m[k * n + j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= m[k * n + j] * b[j];
        }
        b[k] = s / m[k * n + k];
    }
    Ok(())
}

/// Vectors `sum_r q[r, c] v_r` for the columns `c` of the `p x p` row-major `q` in `order`.
pub fn rotate_block(
    vs: &[Vec<f64>],
    order: &[usize],
    q: &[f64],
    n: usize,
    p: usize,
) -> Vec<Vec<f64>> {
    order
        .iter()
        .map(|&c| {
            let mut out = vec![0.0; n];
            for (r, v) in vs.iter().enumerate() {
                let coef = q[r * p + c];
                if coef != 0.0 {
                    for (o, vi) in out.iter_mut().zip(v) {
                        *o += coef * vi;
                    }
                }
            }
            out
        })
        .collect()
}
