//! Rigid central boss in a clamped circular plate (the indenter patch of the dome cell on a
//! flat plate): boss force per unit boss deflection against the closed form. The boss disk is
//! a part of its own and its circle is clamped on both sides, so no curvature stencil is
//! fitted across the circle where the exact curvature jumps (zero on the boss, the largest
//! moment of the plate just outside). Fitted across it (boss nodes only prescribed `w`), the
//! stiffness converged at O(h) from below: -18.8 %, -8.7 %, -4.4 % on these meshes.

use manta_mesh::{circle_polygon, mesh_planar, PlanarDomain, TriMesh};
use manta_model::{EdgeCondition, Material, ShellModel, ShellSpec};
use manta_solvers::linear_response;

const OUTER: f64 = 8.0;
const BOSS: f64 = 1.0;
const THICKNESS: f64 = 0.75;
const YOUNGS: f64 = 26.0;
const POISSON: f64 = 0.45;

/// Boss stiffness `W / delta` of the clamped annular plate `b <= r <= a` with a rigid boss:
/// `w = W / (8 pi D) r^2 ln r + B r^2 + C ln r + A` (ring shear `W / (2 pi r)`), with zero slope
/// at both edges, `delta = w(b) - w(a)`. Tends to the point-load value `16 pi D / a^2` as
/// `b -> 0`.
fn boss_stiffness(a: f64, b: f64, d: f64) -> f64 {
    let k = 1.0 / (8.0 * std::f64::consts::PI * d);
    // w'(r) = k (2 r ln r + r) + 2 B r + C / r
    let g = |r: f64| k * (2.0 * r * r.ln() + r);
    let det = 2.0 * a / b - 2.0 * b / a;
    let bb = (g(b) / a - g(a) / b) / det;
    let cc = (2.0 * b * g(a) - 2.0 * a * g(b)) / det;
    let w = |r: f64| k * r * r * r.ln() + bb * r * r + cc * r.ln();
    1.0 / (w(b) - w(a))
}

fn flexural_rigidity() -> f64 {
    YOUNGS * THICKNESS.powi(3) / (12.0 * (1.0 - POISSON * POISSON))
}

/// Unstructured mesh of size `h` conforming to the boss circle.
fn plate_mesh(h: f64) -> TriMesh {
    let segments = |r: f64| (2.0 * std::f64::consts::PI * r / h).ceil() as usize;
    let domain = PlanarDomain {
        outer: circle_polygon([0.0, 0.0], OUTER, segments(OUTER)),
        holes: vec![],
        constraints: vec![circle_polygon([0.0, 0.0], BOSS, segments(BOSS))],
    };
    mesh_planar(&domain, &|_| h, 1_000_000)
        .unwrap()
        .map(|p| [p[0], p[1], 0.0])
}

/// Linear boss stiffness (N/mm) on a mesh of size `h`.
fn boss_plate(h: f64) -> f64 {
    let mesh = plate_mesh(h);
    let radius = |p: [f64; 3]| p[0].hypot(p[1]);
    let boss = mesh.nodes_where(|p| radius(p) <= BOSS * (1.0 + 1e-9));
    let parts: Vec<usize> = mesh
        .triangles
        .iter()
        .map(|t| usize::from(t.iter().all(|n| boss.binary_search(n).is_ok())))
        .collect();
    let mut spec = ShellSpec::new(
        mesh,
        THICKNESS,
        Material::StVenantKirchhoff {
            youngs: YOUNGS,
            poisson: POISSON,
        },
    );
    let on_rim = move |p: [f64; 3]| (radius(p) - OUTER).abs() < 1e-9 * OUTER;
    let on_boss_circle = move |p: [f64; 3]| (radius(p) - BOSS).abs() < 1e-9 * BOSS;
    spec.fix_nodes_where(on_rim, &[0, 1, 2]);
    spec.edges_where(on_rim, EdgeCondition::Clamped);
    spec.parts = Some(parts);
    spec.edges_where(on_boss_circle, EdgeCondition::Clamped);
    for &n in &boss {
        spec.constraints.push((n, 2, -1.0));
    }
    let mut model = ShellModel::new(spec).unwrap();
    let lambda = 1e-6;
    let u = linear_response(&mut model, lambda).unwrap();
    let r = model.full_residual(&u, lambda).unwrap();
    -boss.iter().map(|&n| r[3 * n + 2]).sum::<f64>() / lambda
}

#[test]
fn closed_form_tends_to_the_point_load_stiffness() {
    let d = flexural_rigidity();
    let point = 16.0 * std::f64::consts::PI * d / (OUTER * OUTER);
    assert!((boss_stiffness(OUTER, 1e-5 * OUTER, d) / point - 1.0).abs() < 1e-3);
    // 1.26818 N/mm for the dome cell's material, t = 0.75, a = 8, b = 1 mm
    assert!((boss_stiffness(OUTER, BOSS, d) - 1.26818).abs() < 1e-5);
}

#[test]
fn rigid_boss_with_a_clamped_circle_converges_at_second_order() {
    let reference = boss_stiffness(OUTER, BOSS, flexural_rigidity());
    let hs = [0.8, 0.4, 0.2];
    let errors = hs.map(|h| boss_plate(h) / reference - 1.0);
    let rates = [0, 1].map(|i| (errors[i].abs() / errors[i + 1].abs()).log2());
    println!("boss plate: errors {errors:?} at h = {hs:?} mm; rates {rates:.2?}");
    // measured: -6.3e-2, -1.6e-2, -4.2e-3; rates 2.00, 1.90
    assert!(errors[2].abs() < 6e-3, "{errors:?}");
    assert!(rates.iter().all(|&r| r > 1.7), "{rates:?}");
}
