//! Mass operators: lumped (diagonal) or consistent (sparse, on the tangent's pattern).
//! Rows and columns of fixed DOFs are ignored everywhere (those DOFs do not move freely).

use manta_linalg::{LdltSolver, SymmetricMatrix};

use crate::error::DynamicsError;

/// Mass matrix `M` (tonne).
#[derive(Clone, Debug)]
pub enum Mass {
    /// Diagonal (row-sum) mass per DOF.
    Lumped(Vec<f64>),
    /// Consistent mass on the problem's tangent pattern (upper CSC).
    Consistent(SymmetricMatrix),
}

impl Mass {
    pub fn n(&self) -> usize {
        match self {
            Mass::Lumped(m) => m.len(),
            Mass::Consistent(m) => m.n(),
        }
    }

    /// `y = M x` restricted to the free DOFs (fixed rows and columns dropped).
    pub fn apply(&self, x: &[f64], y: &mut [f64], fixed: Option<&[bool]>) {
        match self {
            Mass::Lumped(m) => {
                for ((yi, xi), mi) in y.iter_mut().zip(x).zip(m) {
                    *yi = mi * xi;
                }
            }
            Mass::Consistent(m) => match fixed {
                None => m.mul_vec(x, y),
                Some(f) => {
                    let xf: Vec<f64> = x
                        .iter()
                        .zip(f)
                        .map(|(&v, &fx)| if fx { 0.0 } else { v })
                        .collect();
                    m.mul_vec(&xf, y);
                }
            },
        }
        if let Some(f) = fixed {
            for (yi, &fx) in y.iter_mut().zip(f) {
                if fx {
                    *yi = 0.0;
                }
            }
        }
    }

    /// `x^T M x` over the free DOFs.
    pub fn quadratic(&self, x: &[f64], fixed: Option<&[bool]>) -> f64 {
        let mut y = vec![0.0; x.len()];
        self.apply(x, &mut y, fixed);
        y.iter().zip(x).map(|(a, b)| a * b).sum()
    }

    /// Adds `c M` to tangent values on `pattern` (the consistent mass must share it).
    pub fn add_scaled_to(&self, c: f64, matrix: &mut SymmetricMatrix) -> Result<(), DynamicsError> {
        match self {
            Mass::Lumped(m) => {
                for (i, &mi) in m.iter().enumerate() {
                    if !matrix.add_to(i, i, c * mi) {
                        return Err(DynamicsError::Linear(format!(
                            "diagonal entry {i} missing from the tangent pattern"
                        )));
                    }
                }
            }
            Mass::Consistent(m) => {
                if m.values.len() != matrix.values.len() {
                    return Err(DynamicsError::Linear(
                        "consistent mass is not on the tangent's pattern".into(),
                    ));
                }
                for (a, b) in matrix.values.iter_mut().zip(&m.values) {
                    *a += c * b;
                }
            }
        }
        Ok(())
    }

    /// Total mass of the free translational DOFs in direction `dir` (nodes of 3 DOFs):
    /// `1^T M 1` restricted to that direction.
    pub fn total(&self, dir: usize, fixed: Option<&[bool]>) -> f64 {
        let n = self.n();
        let one: Vec<f64> = (0..n)
            .map(|i| if i % 3 == dir { 1.0 } else { 0.0 })
            .collect();
        self.quadratic(&one, fixed)
    }

    /// Validates entries (finite, positive lumped mass on free DOFs).
    pub fn validate(&self, fixed: Option<&[bool]>) -> Result<(), DynamicsError> {
        match self {
            Mass::Lumped(m) => {
                for (i, &v) in m.iter().enumerate() {
                    let free = fixed.map(|f| !f[i]).unwrap_or(true);
                    if !v.is_finite() || (free && v <= 0.0) {
                        return Err(DynamicsError::invalid(
                            &format!("mass[{i}]"),
                            v,
                            "finite and > 0 tonne on every free DOF (is the density set?)",
                        ));
                    }
                }
            }
            Mass::Consistent(m) => {
                if let Some(i) = m.values.iter().position(|v| !v.is_finite()) {
                    return Err(DynamicsError::invalid(
                        &format!("consistent mass value {i}"),
                        m.values[i],
                        "finite",
                    ));
                }
                let d = m.diagonal();
                for (i, &v) in d.iter().enumerate() {
                    let free = fixed.map(|f| !f[i]).unwrap_or(true);
                    if free && v <= 0.0 {
                        return Err(DynamicsError::invalid(
                            &format!("mass[{i}]"),
                            v,
                            "> 0 tonne on every free DOF (is the density set?)",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Solver of `M x = b` on the free DOFs (fixed entries of `x` are 0), factorised once.
pub(crate) struct MassSolver {
    kind: MassSolverKind,
    fixed: Vec<bool>,
}

enum MassSolverKind {
    Diagonal(Vec<f64>),
    Factor(Box<LdltSolver>),
}

impl MassSolver {
    pub(crate) fn new(mass: &Mass, fixed: &[bool]) -> Result<Self, DynamicsError> {
        let kind = match mass {
            Mass::Lumped(m) => MassSolverKind::Diagonal(m.clone()),
            Mass::Consistent(m) => {
                let mut a = m.clone();
                a.apply_fixed(fixed, 1.0);
                let mut s = LdltSolver::new(&a.pattern)
                    .map_err(|e| DynamicsError::Linear(e.to_string()))?;
                s.set_parallel(false);
                s.factorize(&a.values)
                    .map_err(|e| DynamicsError::Linear(format!("mass matrix: {e}")))?;
                MassSolverKind::Factor(Box::new(s))
            }
        };
        Ok(MassSolver {
            kind,
            fixed: fixed.to_vec(),
        })
    }

    pub(crate) fn solve(&self, b: &mut [f64]) -> Result<(), DynamicsError> {
        for (bi, &f) in b.iter_mut().zip(&self.fixed) {
            if f {
                *bi = 0.0;
            }
        }
        match &self.kind {
            MassSolverKind::Diagonal(m) => {
                for (bi, (&mi, &f)) in b.iter_mut().zip(m.iter().zip(&self.fixed)) {
                    if !f {
                        *bi /= mi;
                    }
                }
            }
            MassSolverKind::Factor(s) => s
                .solve_in_place(b)
                .map_err(|e| DynamicsError::Linear(e.to_string()))?,
        }
        for (bi, &f) in b.iter_mut().zip(&self.fixed) {
            if f {
                *bi = 0.0;
            }
        }
        Ok(())
    }
}
