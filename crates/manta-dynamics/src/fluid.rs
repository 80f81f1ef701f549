//! Loads of a surrounding liquid on a thin sheet moving in it (units mm / N / tonne / s):
//! quadratic normal drag as a velocity-dependent force, and added mass normal to the sheet.
//!
//! Both act on a *wetted surface*: triangles of the sheet's mid-surface, each of which sees
//! the liquid on both faces (a plate, not a closed body). Per node `a` the surface carries the
//! area-weighted normal `N_a = Σ_t A_t n_t / 3` of its triangles in the current configuration
//! (`A_a = |N_a|`, `n_a = N_a / A_a`).
//!
//! * **Drag** (Morison's quadratic term, panel by panel): the normal velocity `w_a = v_a · n_a`
//!   meets the pressure difference `½ ρ C_D |w| w` across the plate, so
//!   `f_a = ½ ρ C_D A_a |w_a| w_a n_a`, entering `M a + C v + f_v + r = 0` as a resisting
//!   force; it dissipates `v · f = ½ ρ C_D Σ A_a |w_a|³ ≥ 0`. Its Newton tangent is
//!   `∂f_a/∂v_a = ρ C_D A_a |w_a| n_a n_aᵀ` (symmetric); the dependence of `n_a` and `A_a` on
//!   the displacement is left out of the tangent (a modified Newton: the residual, and so the
//!   converged state, is exact).
//! * **Added mass** (linear potential flow, small motion about a reference state): a node
//!   moving along its normal drags liquid of mass `μ_a A_a` along, `μ_a` the added mass per
//!   unit area there; it adds the block `μ_a A_a n_a n_aᵀ` to the node's mass, with `n_a` of the
//!   reference state (tangential motion of a thin plate carries no liquid).

use std::sync::Arc;

use manta_linalg::{SparsityPattern, SymmetricMatrix};
use manta_mesh::vec3::{cross, dot, norm, scale, sub};
use manta_solvers::Problem;

use crate::error::DynamicsError;
use crate::mass::Mass;
use crate::viscous::ViscousForce;

/// The wetted surface: reference node positions and the wetted triangles.
#[derive(Clone, Debug)]
pub struct WettedSurface {
    pub nodes: Vec<[f64; 3]>,
    pub triangles: Vec<[usize; 3]>,
}

impl WettedSurface {
    /// Area-weighted nodal normals `N_a` (mm^2) at displacements `u` (3 per node).
    pub fn nodal_normals(&self, u: &[f64]) -> Vec<[f64; 3]> {
        let x = |k: usize| {
            let p = self.nodes[k];
            [p[0] + u[3 * k], p[1] + u[3 * k + 1], p[2] + u[3 * k + 2]]
        };
        let mut normals = vec![[0.0; 3]; self.nodes.len()];
        for t in &self.triangles {
            let a = x(t[0]);
            // A_t n_t / 3 = (e1 x e2) / 6
            let n = scale(cross(sub(x(t[1]), a), sub(x(t[2]), a)), 1.0 / 6.0);
            for &k in t {
                for i in 0..3 {
                    normals[k][i] += n[i];
                }
            }
        }
        normals
    }

    fn check(&self, len: usize) -> Result<(), String> {
        if len != 3 * self.nodes.len() {
            return Err(format!(
                "{len} DOFs given to a wetted surface of {} nodes",
                self.nodes.len()
            ));
        }
        Ok(())
    }
}

/// `A_a` and `n_a` of an area-weighted normal (`None` for a node off the surface).
fn area_and_unit(n: [f64; 3]) -> Option<(f64, [f64; 3])> {
    let a = norm(n);
    (a > 0.0).then(|| (a, scale(n, 1.0 / a)))
}

/// The velocity of node `a` out of the DOF vector `v`.
fn node_velocity(v: &[f64], a: usize) -> [f64; 3] {
    [v[3 * a], v[3 * a + 1], v[3 * a + 2]]
}

/// Quadratic normal drag of a liquid of density `density` (tonne/mm^3) on a wetted surface
/// with drag coefficient `drag_coefficient` (see the module docs).
#[derive(Clone, Debug)]
pub struct QuadraticDrag {
    pub surface: WettedSurface,
    pub density: f64,
    pub drag_coefficient: f64,
}

impl QuadraticDrag {
    /// `½ ρ C_D`.
    fn k(&self) -> f64 {
        0.5 * self.density * self.drag_coefficient
    }

    /// The drag force on every DOF at displacements `u` and velocities `v` (N).
    pub fn drag(&self, u: &[f64], v: &[f64]) -> Result<Vec<f64>, String> {
        self.surface.check(u.len())?;
        let mut f = vec![0.0; u.len()];
        for (a, n) in self.surface.nodal_normals(u).into_iter().enumerate() {
            let Some((area, n)) = area_and_unit(n) else {
                continue;
            };
            let w = dot(n, node_velocity(v, a));
            let s = self.k() * area * w.abs() * w;
            for i in 0..3 {
                f[3 * a + i] = s * n[i];
            }
        }
        Ok(f)
    }
}

impl<P: Problem + ?Sized> ViscousForce<P> for QuadraticDrag {
    fn force(&self, _problem: &P, u: &[f64], v: &[f64], _lambda: f64) -> Result<Vec<f64>, String> {
        self.drag(u, v)
    }

    fn add_tangent(
        &self,
        problem: &P,
        u: &[f64],
        v: &[f64],
        _lambda: f64,
        _c_u: f64,
        c_v: f64,
        values: &mut [f64],
    ) -> Result<(), String> {
        self.surface.check(u.len())?;
        let pattern = problem.pattern();
        for (a, n) in self.surface.nodal_normals(u).into_iter().enumerate() {
            let Some((area, n)) = area_and_unit(n) else {
                continue;
            };
            let w = dot(n, node_velocity(v, a));
            let s = c_v * 2.0 * self.k() * area * w.abs();
            if s == 0.0 {
                continue;
            }
            add_node_block(&pattern, values, a, s, n)?;
        }
        Ok(())
    }
}

/// Adds `s n nᵀ` to the 3 x 3 block of node `a` (upper triangle) of `values` on `pattern`.
fn add_node_block(
    pattern: &SparsityPattern,
    values: &mut [f64],
    a: usize,
    s: f64,
    n: [f64; 3],
) -> Result<(), String> {
    for i in 0..3 {
        for j in i..3 {
            let k = pattern
                .position(3 * a + i, 3 * a + j)
                .ok_or_else(|| format!("node {a}'s block is missing from the pattern"))?;
            values[k] += s * n[i] * n[j];
        }
    }
    Ok(())
}

/// The mass `lumped` (diagonal, per DOF) with the added mass `μ_a A_a n_a n_aᵀ` of a liquid on
/// `surface` about displacements `u_ref`, as a matrix on `pattern`; `per_area(a)` is `μ_a`
/// (tonne/mm^2) at node `a`.
pub fn with_added_mass(
    lumped: &[f64],
    pattern: Arc<SparsityPattern>,
    surface: &WettedSurface,
    u_ref: &[f64],
    per_area: &dyn Fn(usize) -> f64,
) -> Result<Mass, DynamicsError> {
    surface
        .check(u_ref.len())
        .map_err(|e| DynamicsError::invalid("reference state", u_ref.len(), &e))?;
    if lumped.len() != u_ref.len() {
        return Err(DynamicsError::invalid(
            "lumped mass length",
            lumped.len(),
            &format!("{} (the DOFs)", u_ref.len()),
        ));
    }
    let mut m = SymmetricMatrix::zeros(pattern);
    for (i, &mi) in lumped.iter().enumerate() {
        if !m.add_to(i, i, mi) {
            return Err(DynamicsError::Linear(format!(
                "diagonal entry {i} missing from the pattern"
            )));
        }
    }
    for (a, n) in surface.nodal_normals(u_ref).into_iter().enumerate() {
        let Some((area, n)) = area_and_unit(n) else {
            continue;
        };
        let mu = per_area(a);
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(DynamicsError::invalid(
                &format!("added mass per area at node {a}"),
                mu,
                ">= 0 tonne/mm^2",
            ));
        }
        let pattern = m.pattern.clone();
        add_node_block(&pattern, &mut m.values, a, mu * area, n).map_err(DynamicsError::Linear)?;
    }
    Ok(Mass::Consistent(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square in the x-y plane of two triangles, 4 nodes.
    fn square() -> WettedSurface {
        WettedSurface {
            nodes: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn normals_sum_to_the_area_and_follow_a_rotation() {
        let s = square();
        let n = s.nodal_normals(&[0.0; 12]);
        let total: f64 = n.iter().map(|v| v[2]).sum();
        assert!((total - 1.0).abs() < 1e-14, "{total}");
        // rotated by 90 degrees about x: y -> z, the normal -> -y
        let mut u = vec![0.0; 12];
        for (k, p) in s.nodes.iter().enumerate() {
            u[3 * k + 1] = -p[1];
            u[3 * k + 2] = p[1];
        }
        let n = s.nodal_normals(&u);
        let ty: f64 = n.iter().map(|v| v[1]).sum();
        let tz: f64 = n.iter().map(|v| v[2]).sum();
        assert!((ty + 1.0).abs() < 1e-14 && tz.abs() < 1e-14, "{ty} {tz}");
    }

    #[test]
    fn a_plate_moving_along_its_normal_feels_half_rho_cd_a_w_squared() {
        let drag = QuadraticDrag {
            surface: square(),
            density: 1e-9,
            drag_coefficient: 2.0,
        };
        let w = 300.0; // mm/s
        let mut v = vec![0.0; 12];
        for k in 0..4 {
            v[3 * k + 2] = w;
            v[3 * k] = 50.0; // tangential motion: no drag
        }
        let f = drag.drag(&[0.0; 12], &v).unwrap();
        let fz: f64 = (0..4).map(|k| f[3 * k + 2]).sum();
        let fx: f64 = (0..4).map(|k| f[3 * k]).sum();
        let expected = 0.5 * 1e-9 * 2.0 * 1.0 * w * w;
        assert!((fz - expected).abs() < 1e-12 * expected, "{fz} {expected}");
        assert_eq!(fx, 0.0);
        let reversed: Vec<f64> = v.iter().map(|x| -x).collect();
        let g = drag.drag(&[0.0; 12], &reversed).unwrap();
        assert!(f.iter().zip(&g).all(|(a, b)| (a + b).abs() < 1e-20));
    }

    #[test]
    fn the_velocity_tangent_matches_finite_differences() {
        let drag = QuadraticDrag {
            surface: square(),
            density: 1e-9,
            drag_coefficient: 1.7,
        };
        let mut u = vec![0.0; 12];
        u[8] = 0.2; // a warped, non-planar square
        u[4] = 0.05;
        let v: Vec<f64> = (0..12).map(|i| 100.0 * ((i as f64) * 0.7).sin()).collect();
        let nodes: Vec<Vec<usize>> = vec![vec![0, 1, 2, 3]];
        let pattern = Arc::new(SparsityPattern::from_element_nodes(
            4,
            3,
            nodes.iter().map(|n| n.as_slice()),
        ));
        let problem = PatternOnly(pattern.clone());
        let mut values = vec![0.0; pattern.nnz()];
        ViscousForce::<PatternOnly>::add_tangent(
            &drag,
            &problem,
            &u,
            &v,
            0.0,
            0.0,
            1.0,
            &mut values,
        )
        .unwrap();
        let scale = drag
            .drag(&u, &v)
            .unwrap()
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()));
        let mut worst = 0.0_f64;
        for j in 0..12 {
            let h = 1e-4 * 100.0;
            let (mut vp, mut vm) = (v.clone(), v.clone());
            vp[j] += h;
            vm[j] -= h;
            let (fp, fm) = (drag.drag(&u, &vp).unwrap(), drag.drag(&u, &vm).unwrap());
            for i in 0..12 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                // only the node's own 3 x 3 block is coupled
                let exact = if i / 3 == j / 3 {
                    values[pattern.position(i.min(j), i.max(j)).unwrap()]
                } else {
                    0.0
                };
                worst = worst.max((fd - exact).abs() * 100.0 / scale);
            }
        }
        assert!(worst < 1e-6, "largest tangent error {worst:.2e} of |f|/|v|");
    }

    #[test]
    fn added_mass_acts_along_the_normal_only() {
        let s = square();
        let pattern = Arc::new(SparsityPattern::from_element_nodes(
            4,
            3,
            [[0usize, 1, 2, 3].as_slice()],
        ));
        let lumped = vec![1e-9; 12];
        let m = with_added_mass(&lumped, pattern, &s, &[0.0; 12], &|_| 2e-9).unwrap();
        // total vertical mass: structure 4e-9 + 2e-9 per mm^2 x 1 mm^2
        assert!(
            (m.total(2, None) - 6e-9).abs() < 1e-22,
            "{}",
            m.total(2, None)
        );
        assert!((m.total(0, None) - 4e-9).abs() < 1e-22);
        let bad = with_added_mass(&lumped, m_pattern(&m), &s, &[0.0; 12], &|_| -1.0);
        assert!(bad.unwrap_err().to_string().contains("added mass per area"));
    }

    fn m_pattern(m: &Mass) -> Arc<SparsityPattern> {
        match m {
            Mass::Consistent(m) => m.pattern.clone(),
            Mass::Lumped(_) => unreachable!("built consistent"),
        }
    }

    /// A problem that only has a pattern (the drag tangent needs no more).
    struct PatternOnly(Arc<SparsityPattern>);

    impl Problem for PatternOnly {
        fn num_dofs(&self) -> usize {
            self.0.n()
        }
        fn pattern(&self) -> Arc<SparsityPattern> {
            self.0.clone()
        }
        fn residual(
            &mut self,
            _u: &[f64],
            _lambda: f64,
            _r: &mut [f64],
            _q: &mut [f64],
        ) -> Result<Option<f64>, manta_solvers::ProblemError> {
            unreachable!("not called")
        }
        fn tangent(
            &mut self,
            _u: &[f64],
            _lambda: f64,
            _values: &mut [f64],
            _low_rank: &mut Vec<manta_linalg::LowRankTerm>,
        ) -> Result<(), manta_solvers::ProblemError> {
            unreachable!("not called")
        }
    }
}
