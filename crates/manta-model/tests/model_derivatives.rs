//! The assembled model against finite differences: residual = dPi/du, tangent (sparse part plus
#![allow(clippy::needless_range_loop)]
//! rank-one gas terms) = dr/du, load vector q = -dr/dlambda; with shells, a pressure cavity,
//! an isothermal gas cavity, a follower row moment and prescribed displacements all active;
//! and the potential alone (`ShellModel::potential`) against the residual's.

use manta_linalg::{LdltSolver, SymmetricMatrix};
use manta_mesh::{rectangle_structured, sphere_octant, DiagonalPattern};
use manta_model::{Cavity, CavityControl, EdgeCondition, Load, Material, ShellModel, ShellSpec};
use manta_solvers::{newton_solve, NewtonOptions, Problem, SolveError};

fn pseudo_random(k: usize) -> f64 {
    let x = ((k as f64 + 1.0) * 12.9898).sin() * 43758.5453;
    x - x.floor() - 0.5
}

fn octant_with_everything(gas: bool) -> ShellModel {
    let mesh = sphere_octant(1.0, 0.3).unwrap();
    let triangles = mesh.triangles.clone();
    let mut spec = ShellSpec::new(
        mesh,
        0.05,
        Material::NeoHookean {
            youngs: 10.0,
            poisson: 0.4,
        },
    );
    spec.density = 1e-3;
    for axis in 0..3 {
        spec.symmetry_plane(axis, 0.0, 0.0);
    }
    // a prescribed (scaled) displacement at the pole
    let pole = spec.mesh.nearest_node([0.0, 0.0, 1.0]);
    spec.constraints.push((pole, 2, -0.05));
    let control = if gas {
        CavityControl::IsothermalGas {
            sealed_pressure: 0.1,
            sealed_volume: None,
            ambient_pressure: 0.1,
        }
    } else {
        CavityControl::Pressure {
            reference_pressure: 0.02,
            scaled: true,
        }
    };
    spec.cavities.push(Cavity {
        name: "octant".into(),
        triangles,
        control,
    });
    spec.loads.push(Load::Gravity {
        acceleration: [0.0, 0.0, -9810.0],
        scaled: false,
    });
    spec.loads.push(Load::NodalForce {
        node: spec.mesh.nearest_node([1.0, 0.0, 0.0]),
        force: [0.01, 0.0, 0.0],
        scaled: true,
    });
    ShellModel::new(spec).unwrap()
}

fn strip_with_moment() -> ShellModel {
    let (nx, ny) = (8, 2);
    let mesh =
        rectangle_structured(0.0, 0.0, 4.0, 1.0, nx, ny, DiagonalPattern::Alternating).unwrap();
    let mut spec = ShellSpec::new(
        mesh,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 100.0,
            poisson: 0.3,
        },
    );
    spec.fix_nodes_where(|p| p[0] == 0.0, &[0, 1, 2]);
    spec.edges_where(|p| p[0] == 0.0, EdgeCondition::Clamped);
    let rows: Vec<Vec<usize>> = (0..=ny)
        .map(|j| (0..=nx).map(|i| j * (nx + 1) + i).collect())
        .collect();
    spec.loads.push(Load::RowMoment {
        rows,
        weights: vec![0.25, 0.5, 0.25],
        moment: 0.3,
        axes: (0, 2),
        scaled: true,
    });
    ShellModel::new(spec).unwrap()
}

fn check_derivatives(model: &mut ShellModel, scale: f64) {
    let n = model.num_dofs();
    let fixed = model.fixed.clone();
    let u: Vec<f64> = (0..n)
        .map(|k| {
            if fixed[k] {
                0.0
            } else {
                scale * pseudo_random(k)
            }
        })
        .collect();
    let lambda = 0.7;
    let (mut r, mut q) = (vec![0.0; n], vec![0.0; n]);
    let energy = model.residual(&u, lambda, &mut r, &mut q).unwrap().unwrap();
    assert!(energy.is_finite());
    // the potential alone (no forces): loads, cavities and row moments as with the residual
    let alone = model.potential(&u, lambda).unwrap();
    let worst_pi = (alone - energy).abs() / energy.abs().max(1e-300);
    let pattern = model.pattern();
    let mut values = vec![0.0; pattern.nnz()];
    let mut low_rank = Vec::new();
    model
        .tangent(&u, lambda, &mut values, &mut low_rank)
        .unwrap();
    let k = SymmetricMatrix {
        pattern: pattern.clone(),
        values,
    };
    let eps = 1e-6;
    let (mut worst_r, mut worst_k, mut worst_q) = (0.0_f64, 0.0_f64, 0.0_f64);
    let rmax = r.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-12);
    let free: Vec<usize> = (0..n).filter(|&d| !fixed[d]).collect();
    for &d in free.iter().step_by(7) {
        let mut up = u.clone();
        let mut um = u.clone();
        up[d] += eps;
        um[d] -= eps;
        let (mut rp, mut rm, mut qq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let ep = model
            .residual(&up, lambda, &mut rp, &mut qq)
            .unwrap()
            .unwrap();
        let em = model
            .residual(&um, lambda, &mut rm, &mut qq)
            .unwrap()
            .unwrap();
        worst_r = worst_r.max(((ep - em) / (2.0 * eps) - r[d]).abs() / rmax);
        // column d of the full tangent
        let mut e_d = vec![0.0; n];
        e_d[d] = 1.0;
        let mut col = vec![0.0; n];
        k.mul_vec(&e_d, &mut col);
        for t in &low_rank {
            for i in 0..n {
                col[i] += t.coefficient * t.vector[i] * t.vector[d];
            }
        }
        let cmax = col.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-12);
        for &i in &free {
            worst_k = worst_k.max(((rp[i] - rm[i]) / (2.0 * eps) - col[i]).abs() / cmax);
        }
    }
    let (mut rp, mut rm, mut qq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    model.residual(&u, lambda + eps, &mut rp, &mut qq).unwrap();
    model.residual(&u, lambda - eps, &mut rm, &mut qq).unwrap();
    let qmax = q.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-12);
    for &i in &free {
        worst_q = worst_q.max((-(rp[i] - rm[i]) / (2.0 * eps) - q[i]).abs() / qmax);
    }
    println!(
        "relative errors: residual {worst_r:.2e}, tangent {worst_k:.2e}, load vector \
         {worst_q:.2e}, potential alone {worst_pi:.2e}"
    );
    assert!(
        worst_pi < 1e-12,
        "potential alone vs with the residual: {worst_pi:e}"
    );
    assert!(worst_r < 1e-6, "residual vs energy: {worst_r:e}");
    assert!(worst_k < 1e-5, "tangent vs residual: {worst_k:e}");
    assert!(worst_q < 1e-6, "load vector vs residual: {worst_q:e}");
}

#[test]
fn pressure_cavity_gravity_and_prescribed_displacement_match_finite_differences() {
    check_derivatives(&mut octant_with_everything(false), 0.02);
}

#[test]
fn isothermal_gas_cavity_matches_finite_differences() {
    let mut model = octant_with_everything(true);
    check_derivatives(&mut model, 0.02);
}

#[test]
fn follower_row_moment_matches_finite_differences() {
    check_derivatives(&mut strip_with_moment(), 0.05);
}

#[test]
fn lumped_and_consistent_mass_carry_the_total_mass() {
    let model = octant_with_everything(false);
    let area: f64 = model.elements.iter().map(|e| e.area).sum();
    let total = 1e-3 * 0.05 * area;
    let lumped: f64 = model.lumped_mass().iter().sum::<f64>() / 3.0;
    let m = model.consistent_mass();
    let n = model.num_dofs();
    // u = translation in x: u^T M u = total mass
    let ux: Vec<f64> = (0..n).map(|d| if d % 3 == 0 { 1.0 } else { 0.0 }).collect();
    let mut mu = vec![0.0; n];
    m.mul_vec(&ux, &mut mu);
    let consistent: f64 = ux.iter().zip(&mu).map(|(a, b)| a * b).sum();
    println!("mass: exact {total:.6e}, lumped {lumped:.6e}, consistent {consistent:.6e}");
    assert!((lumped - total).abs() < 1e-12 * total);
    assert!((consistent - total).abs() < 1e-12 * total);
}

#[test]
fn gravity_load_resultant_equals_weight() {
    let mesh = rectangle_structured(0.0, 0.0, 2.0, 1.0, 6, 3, DiagonalPattern::Union).unwrap();
    let mut spec = ShellSpec::new(
        mesh,
        0.2,
        Material::StVenantKirchhoff {
            youngs: 26.0,
            poisson: 0.45,
        },
    );
    spec.density = 1.22e-9;
    spec.loads.push(Load::Gravity {
        acceleration: [0.0, 0.0, -9810.0],
        scaled: true,
    });
    spec.fix_nodes_where(|_| true, &[0, 1, 2]);
    let mut model = ShellModel::new(spec).unwrap();
    let n = model.num_dofs();
    let r = model.full_residual(&vec![0.0; n], 1.0).unwrap();
    let fz: f64 = (0..n).filter(|d| d % 3 == 2).map(|d| -r[d]).sum();
    let weight = -1.22e-9 * 0.2 * 2.0 * 9810.0;
    assert!(
        (fz - weight).abs() < 1e-12 * weight.abs(),
        "{fz} vs {weight}"
    );
    let _ = &mut model;
}

#[test]
fn missing_support_is_reported_as_a_singular_tangent() {
    let mesh = rectangle_structured(0.0, 0.0, 1.0, 1.0, 4, 4, DiagonalPattern::Right).unwrap();
    let mut spec = ShellSpec::new(
        mesh,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1.0,
            poisson: 0.3,
        },
    );
    spec.loads.push(Load::NodalForce {
        node: 12,
        force: [0.0, 0.0, 1e-3],
        scaled: true,
    });
    let mut model = ShellModel::new(spec).unwrap();
    let mut u = vec![0.0; model.num_dofs()];
    let mut lambda = 1.0;
    let err = newton_solve(
        &mut model,
        &mut u,
        &mut lambda,
        None,
        &NewtonOptions::default(),
    )
    .unwrap_err();
    let text = err.to_string();
    println!("{text}");
    assert!(
        matches!(
            &err,
            SolveError::Linear(_) | SolveError::NotConverged { .. }
        ),
        "{err:?}"
    );
    assert!(
        text.contains("singular"),
        "message must say the tangent is singular: {text}"
    );
    assert!(
        u.iter().all(|v| *v == 0.0),
        "the caller's state must be kept"
    );
}

#[test]
fn bad_section_values_are_rejected_with_field_names() {
    let mesh = rectangle_structured(0.0, 0.0, 1.0, 1.0, 2, 2, DiagonalPattern::Right).unwrap();
    let err = ShellModel::new(ShellSpec::new(
        mesh.clone(),
        -0.1,
        Material::StVenantKirchhoff {
            youngs: 1.0,
            poisson: 0.3,
        },
    ))
    .err()
    .unwrap();
    assert!(err.to_string().contains("thickness"), "{err}");
    let err = ShellModel::new(ShellSpec::new(
        mesh,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1.0,
            poisson: 1.2,
        },
    ))
    .err()
    .unwrap();
    assert!(err.to_string().contains("poisson"), "{err}");
    let _ = LdltSolver::new;
}
