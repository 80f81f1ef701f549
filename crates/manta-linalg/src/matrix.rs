//! Symmetric sparse matrices stored as the upper triangle of a [`SparsityPattern`].

use crate::pattern::SparsityPattern;
use std::sync::Arc;

/// A symmetric matrix `A = A^T` on a pattern: `values[k]` is `A[row_idx[k], col]` for the
/// upper-triangle CSC entries (`row <= col`).
#[derive(Clone, Debug)]
pub struct SymmetricMatrix {
    /// The pattern (shared with the assembler / solver).
    pub pattern: Arc<SparsityPattern>,
    /// Upper CSC values, length `pattern.nnz()`.
    pub values: Vec<f64>,
}

impl SymmetricMatrix {
    /// The zero matrix on `pattern`.
    pub fn zeros(pattern: Arc<SparsityPattern>) -> Self {
        let nnz = pattern.nnz();
        Self {
            pattern,
            values: vec![0.0; nnz],
        }
    }

    /// Dimension `n`.
    pub fn n(&self) -> usize {
        self.pattern.n()
    }

    /// `y = A x`, using `A[j, i] = A[i, j]` for the stored upper entries.
    ///
    /// # Panics
    /// If `x.len()` or `y.len()` differ from `n`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let n = self.pattern.n();
        assert_eq!(x.len(), n, "x length must equal n");
        assert_eq!(y.len(), n, "y length must equal n");
        y.fill(0.0);
        let cp = self.pattern.col_ptr();
        let ri = self.pattern.row_idx();
        for j in 0..n {
            let xj = x[j];
            let mut acc = 0.0;
            for (&i, &v) in ri[cp[j]..cp[j + 1]]
                .iter()
                .zip(&self.values[cp[j]..cp[j + 1]])
            {
                if i == j {
                    acc += v * xj;
                } else {
                    acc += v * x[i];
                    y[i] += v * xj;
                }
            }
            y[j] += acc;
        }
    }

    /// Adds `v` to `A[row, col]` (and thereby to `A[col, row]`); the indices may be given in
    /// either order. Returns `false` (and does nothing) if the entry is not in the pattern.
    pub fn add_to(&mut self, row: usize, col: usize, v: f64) -> bool {
        let (r, c) = if row <= col { (row, col) } else { (col, row) };
        match self.pattern.position(r, c) {
            Some(k) => {
                self.values[k] += v;
                true
            }
            None => false,
        }
    }

    /// The diagonal `A[i, i]`, `i = 0..n`.
    pub fn diagonal(&self) -> Vec<f64> {
        let n = self.pattern.n();
        let cp = self.pattern.col_ptr();
        let ri = self.pattern.row_idx();
        (0..n)
            .map(|j| {
                // the diagonal is the last entry of each column
                let e = cp[j + 1];
                if e > cp[j] && ri[e - 1] == j {
                    self.values[e - 1]
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Dirichlet elimination: for each DOF `i` with `fixed[i]`, sets `A[i, :] = A[:, i] = 0`
    /// and `A[i, i] = diag`. (The caller is responsible for the matching right-hand side.)
    ///
    /// # Panics
    /// If `fixed.len() != n`.
    pub fn apply_fixed(&mut self, fixed: &[bool], diag: f64) {
        let n = self.pattern.n();
        assert_eq!(fixed.len(), n, "fixed mask length must equal n");
        let cp = self.pattern.col_ptr();
        let ri = self.pattern.row_idx();
        for j in 0..n {
            let (s, e) = (cp[j], cp[j + 1]);
            for (&i, v) in ri[s..e].iter().zip(&mut self.values[s..e]) {
                if fixed[i] || fixed[j] {
                    *v = if i == j { diag } else { 0.0 };
                }
            }
        }
    }

    /// Dense row-major copy (`n x n`, both triangles); intended for tests / small problems.
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.pattern.n();
        let mut a = vec![0.0; n * n];
        let cp = self.pattern.col_ptr();
        let ri = self.pattern.row_idx();
        for j in 0..n {
            for (&i, &v) in ri[cp[j]..cp[j + 1]]
                .iter()
                .zip(&self.values[cp[j]..cp[j + 1]])
            {
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
        }
        a
    }
}
