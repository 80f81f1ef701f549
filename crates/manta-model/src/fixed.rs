//! Fixed DOFs, shared by the shell and solid models: a fixed DOF `d` sits at `lambda * ubar_d`
//! whatever the solver's `u` holds there; its residual entry is zero and its tangent row and
//! column are those of the identity, so the solvers see the free problem without renumbering.

use manta_linalg::SparsityPattern;

use crate::ModelError;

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

/// Current positions `X + u` of `nodes`, the fixed DOFs at `lambda * prescribed` (for callers
/// that hold a model's nodes and supports apart from the model, e.g. while it is borrowed).
pub fn positions(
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

/// Fixed-DOF mask and prescribed displacements `ubar` (mm) of a model's `3 nn` DOFs.
pub(crate) struct FixedDofs {
    pub fixed: Vec<bool>,
    pub prescribed: Vec<f64>,
    /// Whether any `ubar` is non-zero.
    pub any_prescribed: bool,
}

impl FixedDofs {
    /// From `(node, component, ubar)` constraints on `nn` nodes; a DOF listed twice keeps the
    /// last value.
    pub(crate) fn from_constraints(
        nn: usize,
        constraints: &[(usize, usize, f64)],
    ) -> Result<Self, ModelError> {
        let mut fixed = vec![false; 3 * nn];
        let mut prescribed = vec![0.0; 3 * nn];
        for &(node, comp, value) in constraints {
            if node >= nn || comp > 2 {
                return Err(ModelError::invalid(
                    "constraint",
                    format!("node {node} component {comp}"),
                    "an existing node and component 0..=2",
                ));
            }
            if !value.is_finite() {
                return Err(ModelError::invalid(
                    "prescribed displacement",
                    value,
                    "a finite value (mm)",
                ));
            }
            fixed[3 * node + comp] = true;
            prescribed[3 * node + comp] = value;
        }
        let any_prescribed = prescribed.iter().any(|&v| v != 0.0);
        Ok(FixedDofs {
            fixed,
            prescribed,
            any_prescribed,
        })
    }
}
