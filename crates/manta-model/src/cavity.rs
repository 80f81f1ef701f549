//! Enclosed volume of a closed set of oriented surface triangles and its derivatives.
//!
//! `V(x) = 1/6 sum_T x1 . (x2 x x3)`. Rigid planar walls through the origin contribute nothing,
//! so a cavity closed by symmetry planes through the origin needs no wall triangles.
//! `dV/dx1 = 1/6 x2 x x3` (cyclic), `d2V/dx1 dx2 = -1/6 [x3]x` (cyclic), exactly symmetric:
//! the pressure load `p grad V` is conservative and its stiffness `p hess V` symmetric.

use manta_mesh::vec3::cross;

/// How the gas in a cavity is controlled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CavityControl {
    /// Pressure `lambda * reference_pressure` (MPa) when `scaled`, else constant.
    Pressure {
        reference_pressure: f64,
        scaled: bool,
    },
    /// Isothermal ideal gas sealed at `sealed_pressure` (absolute, MPa) and the volume of the
    /// reference state (or `sealed_volume` when given), plus an ambient pressure acting outside:
    /// `p(V) = p_s V_s / V`, potential `-p_s V_s ln V + p_amb V`.
    IsothermalGas {
        sealed_pressure: f64,
        sealed_volume: Option<f64>,
        ambient_pressure: f64,
    },
}

impl CavityControl {
    /// The wall pressure (gauge, MPa) at volume `v` and load factor `lambda`; `v_ref` is the
    /// reference state's volume (the sealed volume of a gas without its own).
    pub fn pressure(&self, v: f64, lambda: f64, v_ref: f64) -> f64 {
        match *self {
            CavityControl::Pressure {
                reference_pressure,
                scaled,
            } => {
                if scaled {
                    lambda * reference_pressure
                } else {
                    reference_pressure
                }
            }
            CavityControl::IsothermalGas {
                sealed_pressure,
                sealed_volume,
                ambient_pressure,
            } => sealed_pressure * sealed_volume.unwrap_or(v_ref) / v - ambient_pressure,
        }
    }

    /// The potential of the gas at volume `v` under wall pressure `pressure` (the walls carry
    /// the forces `-p ∇V` only): `-p (V - V_ref)` at a prescribed pressure,
    /// `-p_s V_s ln V + p_a V` for a sealed isothermal gas.
    pub fn potential(&self, v: f64, pressure: f64, v_ref: f64) -> f64 {
        match *self {
            CavityControl::Pressure { .. } => -pressure * (v - v_ref),
            CavityControl::IsothermalGas {
                sealed_pressure,
                sealed_volume,
                ambient_pressure,
            } => -sealed_pressure * sealed_volume.unwrap_or(v_ref) * v.ln() + ambient_pressure * v,
        }
    }

    /// `-dp/dV = p_s V_s / V^2` of a sealed gas (the coefficient of its rank-one stiffness
    /// `∇V ∇Vᵀ`); `None` at a prescribed pressure.
    pub fn gas_stiffness(&self, v: f64, v_ref: f64) -> Option<f64> {
        match *self {
            CavityControl::IsothermalGas {
                sealed_pressure,
                sealed_volume,
                ..
            } => Some(sealed_pressure * sealed_volume.unwrap_or(v_ref) / (v * v)),
            CavityControl::Pressure { .. } => None,
        }
    }
}

/// A cavity: the surface triangles (node triples, oriented with the normal pointing OUT of the gas)
/// and its control.
#[derive(Clone, Debug)]
pub struct Cavity {
    pub name: String,
    pub triangles: Vec<[usize; 3]>,
    pub control: CavityControl,
}

/// Enclosed volume for current nodal positions.
pub fn volume(positions: &[[f64; 3]], triangles: &[[usize; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let (a, b, c) = (positions[t[0]], positions[t[1]], positions[t[2]]);
            let bc = cross(b, c);
            a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]
        })
        .sum::<f64>()
        / 6.0
}

/// Adds `scale * dV/dx` into `out` (3 per node).
pub fn add_volume_gradient(
    positions: &[[f64; 3]],
    triangles: &[[usize; 3]],
    scale: f64,
    out: &mut [f64],
) {
    let s = scale / 6.0;
    for t in triangles {
        for k in 0..3 {
            let (b, c) = (positions[t[(k + 1) % 3]], positions[t[(k + 2) % 3]]);
            let g = cross(b, c);
            for i in 0..3 {
                out[3 * t[k] + i] += s * g[i];
            }
        }
    }
}

/// Calls `add(node_i, node_j, block)` with the 3x3 blocks of `scale * d2V/dx_i dx_j` (both orders).
pub fn for_each_volume_hessian_block(
    positions: &[[f64; 3]],
    triangles: &[[usize; 3]],
    scale: f64,
    mut add: impl FnMut(usize, usize, [[f64; 3]; 3]),
) {
    let s = scale / 6.0;
    for t in triangles {
        for k in 0..3 {
            let (i, j, opposite) = (t[k], t[(k + 1) % 3], positions[t[(k + 2) % 3]]);
            // d2V/dx_k dx_{k+1} = -1/6 [x_{k+2}]x
            let x = opposite;
            let blk = [
                [0.0, s * x[2], -s * x[1]],
                [-s * x[2], 0.0, s * x[0]],
                [s * x[1], -s * x[0], 0.0],
            ];
            let mut tr = [[0.0; 3]; 3];
            for p in 0..3 {
                for q in 0..3 {
                    tr[p][q] = blk[q][p];
                }
            }
            add(i, j, blk);
            add(j, i, tr);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
        let x = vec![
            [0.1, 0.2, -0.1],
            [1.3, 0.1, 0.2],
            [0.2, 1.1, 0.0],
            [0.3, 0.2, 0.9],
        ];
        // outward orientation
        let t = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        (x, t)
    }

    #[test]
    fn volume_of_tetrahedron_and_translation_invariance() {
        let (x, t) = tetra();
        let v = volume(&x, &t);
        let d = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (e1, e2, e3) = (d(x[1], x[0]), d(x[2], x[0]), d(x[3], x[0]));
        let c = cross(e1, e2);
        let exact = (c[0] * e3[0] + c[1] * e3[1] + c[2] * e3[2]) / 6.0;
        assert!((v - exact).abs() < 1e-14, "{v} vs {exact}");
        let moved: Vec<[f64; 3]> = x
            .iter()
            .map(|p| [p[0] + 5.0, p[1] - 3.0, p[2] + 1.0])
            .collect();
        assert!((volume(&moved, &t) - v).abs() < 1e-12);
    }

    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        let (x, t) = tetra();
        let n = x.len() * 3;
        let mut g = vec![0.0; n];
        add_volume_gradient(&x, &t, 1.0, &mut g);
        let mut h = vec![0.0; n * n];
        for_each_volume_hessian_block(&x, &t, 1.0, |i, j, b| {
            for p in 0..3 {
                for q in 0..3 {
                    h[(3 * i + p) * n + 3 * j + q] += b[p][q];
                }
            }
        });
        let eps = 1e-6;
        for d in 0..n {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[d / 3][d % 3] += eps;
            xm[d / 3][d % 3] -= eps;
            let fd = (volume(&xp, &t) - volume(&xm, &t)) / (2.0 * eps);
            assert!((fd - g[d]).abs() < 1e-9);
            let mut gp = vec![0.0; n];
            let mut gm = vec![0.0; n];
            add_volume_gradient(&xp, &t, 1.0, &mut gp);
            add_volume_gradient(&xm, &t, 1.0, &mut gm);
            for r in 0..n {
                assert!(((gp[r] - gm[r]) / (2.0 * eps) - h[r * n + d]).abs() < 1e-8);
                assert!((h[r * n + d] - h[d * n + r]).abs() < 1e-15);
            }
        }
    }
}
