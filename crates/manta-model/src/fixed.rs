//! Fixed DOFs, shared by the shell and solid models: a fixed DOF `d` sits at `lambda * ubar_d`
//! whatever the solver's `u` holds there; its residual entry is zero and its tangent row and
//! column are those of the identity, so the solvers see the free problem without renumbering.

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

/// The displacement of DOF `d`: `lambda * prescribed[d]` when fixed, else `u[d]`.
fn dof_displacement(fixed: &[bool], prescribed: &[f64], u: &[f64], lambda: f64, d: usize) -> f64 {
    if fixed[d] {
        lambda * prescribed[d]
    } else {
        u[d]
    }
}

/// Displacements with the fixed DOFs set to `lambda * prescribed`.
pub(crate) fn full_displacement(
    fixed: &[bool],
    prescribed: &[f64],
    u: &[f64],
    lambda: f64,
) -> Vec<f64> {
    (0..u.len())
        .map(|d| dof_displacement(fixed, prescribed, u, lambda, d))
        .collect()
}

/// Current positions `X + u` of `nodes`, the fixed DOFs at `lambda * prescribed`.
pub(crate) fn positions(
    nodes: &[[f64; 3]],
    fixed: &[bool],
    prescribed: &[f64],
    u: &[f64],
    lambda: f64,
) -> Vec<[f64; 3]> {
    nodes
        .iter()
        .enumerate()
        .map(|(n, x)| {
            let mut p = *x;
            for (i, pi) in p.iter_mut().enumerate() {
                *pi += dof_displacement(fixed, prescribed, u, lambda, 3 * n + i);
            }
            p
        })
        .collect()
}
