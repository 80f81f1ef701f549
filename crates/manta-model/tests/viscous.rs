//! Kelvin–Voigt viscosity of the shell: exact Jacobians against finite differences, the
//! assembled Newton tangent against its dense parts, and objectivity under rigid rotation
//! (contrasted with the initial-stiffness Rayleigh term `K0 v`).
#![allow(clippy::needless_range_loop)]

use manta_linalg::{LowRankTerm, SymmetricMatrix};
use manta_mesh::sphere_octant;
use manta_model::{EdgeCondition, KelvinVoigt, Material, ShellModel, ShellSpec};
use manta_solvers::Problem;

fn pseudo_random(k: usize) -> f64 {
    let x = ((k as f64 + 1.0) * 12.9898).sin() * 43758.5453;
    x - x.floor() - 0.5
}

/// Spherical octant (R = 1); `supported`: symmetry planes x = 0, y = 0 (projected conormal
/// stencils), the z = 0 rim clamped; otherwise entirely free.
fn octant(supported: bool) -> ShellModel {
    let mesh = sphere_octant(1.0, 0.3).unwrap();
    let mut spec = ShellSpec::new(
        mesh,
        0.05,
        Material::NeoHookean {
            youngs: 10.0,
            poisson: 0.4,
        },
    );
    if supported {
        spec.symmetry_plane(0, 0.0, 0.0);
        spec.symmetry_plane(1, 0.0, 0.0);
        spec.fix_nodes_where(|p| p[2].abs() < 1e-9, &[0, 1, 2]);
        spec.edges_where(|p| p[2].abs() < 1e-9, EdgeCondition::Clamped);
    }
    ShellModel::new(spec).unwrap()
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn viscous_jacobians_match_finite_differences() {
    let model = octant(true);
    let n = model.num_dofs();
    let free: Vec<usize> = (0..n).filter(|&d| !model.fixed[d]).collect();
    let u: Vec<f64> = (0..n).map(|d| 0.08 * pseudo_random(d)).collect();
    let v: Vec<f64> = (0..n).map(|d| 3.0 * pseudo_random(d + 7 * n)).collect();
    let tau = 0.02;
    let kv = KelvinVoigt::new(&model, tau).unwrap();
    let f = kv.force(&model, &u, &v, 0.0).unwrap();
    let jac = kv.jacobians(&model, &u, &v, 0.0).unwrap();
    let jx: Vec<f64> = jac
        .position_symmetric
        .iter()
        .zip(&jac.position_unsymmetric)
        .map(|(a, b)| a + b)
        .collect();
    let (sx, sv) = (max_abs(&jx), max_abs(&jac.velocity));
    let step = 1e-6;
    let (mut worst_x, mut worst_v) = (0.0f64, 0.0f64);
    for &d in &free {
        let (mut up, mut um) = (u.clone(), u.clone());
        up[d] += step;
        um[d] -= step;
        let fp = kv.force(&model, &up, &v, 0.0).unwrap();
        let fm = kv.force(&model, &um, &v, 0.0).unwrap();
        let (mut vp, mut vm) = (v.clone(), v.clone());
        vp[d] += step;
        vm[d] -= step;
        let gp = kv.force(&model, &u, &vp, 0.0).unwrap();
        let gm = kv.force(&model, &u, &vm, 0.0).unwrap();
        for &r in &free {
            let fd = (fp[r] - fm[r]) / (2.0 * step);
            worst_x = worst_x.max((fd - jx[r * n + d]).abs() / sx);
            let fd = (gp[r] - gm[r]) / (2.0 * step);
            worst_v = worst_v.max((fd - jac.velocity[r * n + d]).abs() / sv);
        }
    }
    println!("viscous Jacobians vs central differences: d/du {worst_x:.2e}, d/dv {worst_v:.2e}");
    assert!(worst_x < 1e-7, "d f_v / d u: {worst_x:e}");
    assert!(worst_v < 1e-8, "d f_v / d v: {worst_v:e}");
    // the unsymmetric part is real (not an identically zero term), the others symmetric
    assert!(max_abs(&jac.position_unsymmetric) > 1e-3 * sx);
    for r in 0..n {
        for c in 0..n {
            let (a, b) = (r * n + c, c * n + r);
            assert!((jac.velocity[a] - jac.velocity[b]).abs() <= 1e-12 * sv);
            assert!((jac.position_symmetric[a] - jac.position_symmetric[b]).abs() <= 1e-12 * sx);
        }
    }
    // power v . f = v^T (dF/dv) v >= 0 (f is linear in v)
    let power: f64 = v.iter().zip(&f).map(|(a, b)| a * b).sum();
    let quad: f64 = (0..n)
        .map(|r| v[r] * (0..n).map(|c| jac.velocity[r * n + c] * v[c]).sum::<f64>())
        .sum();
    assert!(power > 0.0 && (power - quad).abs() <= 1e-10 * power);

    // the assembled Newton tangent is c_x sym + c_v vel on the pattern
    let (c_x, c_v) = (0.5, 250.0);
    let mut k = SymmetricMatrix::zeros(model.pattern());
    kv.add_tangent(&model, &u, &v, 0.0, c_x, c_v, &mut k.values)
        .unwrap();
    let scale = c_x * sx + c_v * sv;
    let mut worst = 0.0f64;
    for r in 0..n {
        let mut e = vec![0.0; n];
        e[r] = 1.0;
        let mut col = vec![0.0; n];
        k.mul_vec(&e, &mut col);
        for c in 0..n {
            let dense = c_x * jac.position_symmetric[c * n + r] + c_v * jac.velocity[c * n + r];
            worst = worst.max((col[c] - dense).abs() / scale);
        }
    }
    println!("assembled tangent vs dense parts: {worst:.2e}");
    assert!(worst < 1e-13, "assembled tangent: {worst:e}");
}

#[test]
fn viscous_force_is_objective_unlike_initial_stiffness_rayleigh() {
    let mut model = octant(false);
    let n = model.num_dofs();
    let u: Vec<f64> = (0..n).map(|d| 0.1 * pseudo_random(d)).collect();
    let x = model.positions(&u, 0.0);
    let omega = [0.3, -1.1, 0.7];
    let rigid: Vec<f64> = x
        .iter()
        .flat_map(|p| {
            [
                omega[1] * p[2] - omega[2] * p[1] + 0.2,
                omega[2] * p[0] - omega[0] * p[2] - 0.4,
                omega[0] * p[1] - omega[1] * p[0] + 0.1,
            ]
        })
        .collect();
    let vnorm = rigid.iter().map(|a| a * a).sum::<f64>().sqrt();
    let generic: Vec<f64> = (0..n).map(|d| pseudo_random(d + 3 * n)).collect();
    let gnorm = generic.iter().map(|a| a * a).sum::<f64>().sqrt();
    let generic: Vec<f64> = generic.iter().map(|a| a * vnorm / gnorm).collect();
    let tau = 0.01;
    let kv = KelvinVoigt::new(&model, tau).unwrap();
    let norm = |a: &[f64]| a.iter().map(|b| b * b).sum::<f64>().sqrt();
    let f_rigid = norm(&kv.force(&model, &u, &rigid, 0.0).unwrap());
    let f_generic = norm(&kv.force(&model, &u, &generic, 0.0).unwrap());
    // Rayleigh beta K0 v with beta = tau, K0 the tangent of the undeformed state
    let mut k0 = SymmetricMatrix::zeros(model.pattern());
    let mut lr: Vec<LowRankTerm> = Vec::new();
    model
        .tangent(&vec![0.0; n], 0.0, &mut k0.values, &mut lr)
        .unwrap();
    let rayleigh = |v: &[f64]| {
        let mut y = vec![0.0; n];
        k0.mul_vec(v, &mut y);
        tau * norm(&y)
    };
    let r_rigid = rayleigh(&rigid);
    let r_generic = rayleigh(&generic);
    // and K0 on the rigid rotation of the undeformed shell (where K0 is objective)
    let x0 = model.positions(&vec![0.0; n], 0.0);
    let rigid0: Vec<f64> = x0
        .iter()
        .flat_map(|p| {
            [
                omega[1] * p[2] - omega[2] * p[1],
                omega[2] * p[0] - omega[0] * p[2],
                omega[0] * p[1] - omega[1] * p[0],
            ]
        })
        .collect();
    let r_rigid0 = rayleigh(&rigid0) / rayleigh(&generic);
    println!(
        "rigid rotation of the deformed octant: |f_KV| / |f_KV(generic v)| = {:.2e}, \
         |tau K0 v| / |tau K0 v(generic)| = {:.2e} (undeformed: {:.2e})",
        f_rigid / f_generic,
        r_rigid / r_generic,
        r_rigid0
    );
    assert!(f_rigid <= 1e-11 * f_generic, "viscous force not objective");
    assert!(
        r_rigid >= 1e-2 * r_generic,
        "Rayleigh K0 v expected to damp the rigid rotation of a deformed shell"
    );
    assert!(
        r_rigid0 <= 1e-10,
        "K0 annihilates rigid rotations of its own state"
    );
    assert!(KelvinVoigt::new(&model, -1.0).is_err());
}
