//! Mass of the 10-node tetrahedron.
//!
//! Consistent: `M_ab = rho int N_a N_b dV0` (times the identity in the 3 directions), integrated
//! with the collapsed product rule of 4 points per direction (exact to degree 5, so exact for
//! straight-sided elements, where the integrand has degree 4).
//!
//! Lumped: the row-sum of the consistent matrix gives the corners NEGATIVE mass (-1/20 of the
//! element mass each, the mid-edge nodes 1/5), useless for explicit dynamics and for a
//! positive diagonal mass. HRZ lumping (Hinton, Rock & Zienkiewicz 1976) is used instead:
//! `m_a = M_aa * m_e / sum_b M_bb`, positive and conserving the element mass `m_e` (straight
//! elements: corners 1/36, mid-edge nodes 4/27 of `m_e`).

use super::element::{jacobian, NODES};
use super::material3d::det3;
use super::tet10::{collapsed_rule, shape, shape_derivatives};

/// Consistent mass matrix `rho int N_a N_b dV0` (10 x 10, per direction) of one element.
pub fn consistent_element_mass(reference: &[[f64; 3]], density: f64) -> [[f64; NODES]; NODES] {
    let mut m = [[0.0; NODES]; NODES];
    for (p, w) in collapsed_rule(4) {
        let n = shape(p);
        let det = det3(&jacobian(reference, &shape_derivatives(p)));
        let dm = density * w * det;
        for a in 0..NODES {
            for b in 0..NODES {
                m[a][b] += dm * n[a] * n[b];
            }
        }
    }
    m
}

/// HRZ lumped masses of one element (per direction).
pub fn lumped_element_mass(reference: &[[f64; 3]], density: f64) -> [f64; NODES] {
    let m = consistent_element_mass(reference, density);
    let total: f64 = m.iter().flatten().sum();
    let diag: f64 = (0..NODES).map(|a| m[a][a]).sum();
    let mut out = [0.0; NODES];
    if diag > 0.0 {
        for a in 0..NODES {
            out[a] = m[a][a] * total / diag;
        }
    }
    out
}

/// Consistent load `int N_a dV0` of one element (per unit body force density).
pub fn element_volume_weights(reference: &[[f64; 3]]) -> [f64; NODES] {
    let mut out = [0.0; NODES];
    for (p, w) in collapsed_rule(4) {
        let n = shape(p);
        let det = det3(&jacobian(reference, &shape_derivatives(p)));
        for a in 0..NODES {
            out[a] += w * det * n[a];
        }
    }
    out
}
