//! Elimination of fixed DOFs shared by the shell and solid models: their residual entries are
//! zero and their tangent rows and columns are those of the identity, so the solvers see the
//! free problem without renumbering.

use manta_linalg::SparsityPattern;

/// Sets `r[d] = 0` for every fixed DOF `d`.
pub(crate) fn zero_fixed_residual(r: &mut [f64], fixed: &[bool]) {
    for (rd, &f) in r.iter_mut().zip(fixed) {
        if f {
            *rd = 0.0;
        }
    }
}

/// Replaces the rows and columns of fixed DOFs in the upper-CSC `values` by the identity.
pub(crate) fn identity_fixed_rows(pattern: &SparsityPattern, fixed: &[bool], values: &mut [f64]) {
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    for col in 0..fixed.len() {
        for p in col_ptr[col]..col_ptr[col + 1] {
            let row = row_idx[p];
            if fixed[col] || fixed[row] {
                values[p] = if row == col { 1.0 } else { 0.0 };
            }
        }
    }
}
