//! The assembled solid model on meshes the tests build by extruding planar and spherical
//! triangle meshes: model derivatives (with closed and open pressure sets and a sealed gas),
//! exact cavity volume, mass totals, the patch test, a slender cantilever against
//! Timoshenko beam theory and a thick sphere under internal pressure against Lamé.

// Index loops mirror the tensor formulas.
#![allow(clippy::needless_range_loop)]

use manta_geometry::{extrude_shell, extrude_shell_along};
use manta_linalg::LowRankTerm;
use manta_mesh::{rectangle_structured, sphere_octant, DiagonalPattern};
use manta_model::solid::element::jacobian;
use manta_model::solid::material3d::det3;
use manta_model::solid::model::set_volume;
use manta_model::solid::tet10::{collapsed_rule, shape, shape_derivatives};
use manta_model::solid::{boundary_faces, FacePressure, SolidModel, SolidSpec};
use manta_model::{CavityControl, Load, Material};
use manta_solvers::{linear_response, newton_solve, NewtonOptions, Problem};

/// Box `[0, lx] x [0, ly] x [0, lz]` of C3D10 elements: `nx x ny` cells, `layers` in z.
fn box_spec(size: [f64; 3], cells: [usize; 2], layers: usize, material: Material) -> SolidSpec {
    let tri = rectangle_structured(
        0.0,
        0.0,
        size[0],
        size[1],
        cells[0],
        cells[1],
        DiagonalPattern::Alternating,
    )
    .unwrap();
    let m = extrude_shell(&tri, size[2], layers).unwrap();
    let nodes = m
        .nodes
        .iter()
        .map(|p| [p[0], p[1], p[2] + 0.5 * size[2]])
        .collect();
    SolidSpec::new(nodes, m.tets, material)
}

fn nh(e: f64, nu: f64) -> Material {
    Material::NeoHookean {
        youngs: e,
        poisson: nu,
    }
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Dense tangent (sparse part plus rank-one terms) from the problem's CSC upper triangle.
fn dense_tangent(model: &mut SolidModel, u: &[f64], lambda: f64) -> Vec<f64> {
    let n = model.num_dofs();
    let pattern = model.pattern();
    let mut values = vec![0.0; pattern.row_idx().len()];
    let mut low: Vec<LowRankTerm> = Vec::new();
    model.tangent(u, lambda, &mut values, &mut low).unwrap();
    let mut k = vec![0.0; n * n];
    for col in 0..n {
        for p in pattern.col_ptr()[col]..pattern.col_ptr()[col + 1] {
            let row = pattern.row_idx()[p];
            k[row * n + col] = values[p];
            k[col * n + row] = values[p];
        }
    }
    for t in &low {
        for i in 0..n {
            for j in 0..n {
                k[i * n + j] += t.coefficient * t.vector[i] * t.vector[j];
            }
        }
    }
    k
}

/// Residual, load vector and tangent of a model with a prescribed displacement, a closed
/// pressure set (all faces), an open pressure set (the top) and a sealed gas, against central
/// differences of the potential and the residual.
#[test]
fn model_residual_tangent_and_load_match_finite_differences() {
    let mut spec = box_spec([1.0, 0.8, 0.6], [2, 1], 1, nh(10.0, 0.4));
    // lift the box to z in [1, 1.6] so that the open bottom set encloses a positive volume
    // with the origin (the sealed gas needs V > 0)
    spec.nodes.iter_mut().for_each(|p| p[2] += 1.0);
    let all = boundary_faces(&spec.tets);
    let top = spec.boundary_faces_where(|p| (p[2] - 1.6).abs() < 1e-12);
    let bottom = spec.boundary_faces_where(|p| (p[2] - 1.0).abs() < 1e-12);
    spec.pressures.push(FacePressure {
        name: "all".into(),
        faces: all,
        control: CavityControl::Pressure {
            reference_pressure: 0.7,
            scaled: true,
        },
    });
    spec.pressures.push(FacePressure {
        name: "top".into(),
        faces: top,
        control: CavityControl::Pressure {
            reference_pressure: -0.3,
            scaled: false,
        },
    });
    spec.pressures.push(FacePressure {
        name: "gas".into(),
        faces: bottom,
        control: CavityControl::IsothermalGas {
            sealed_pressure: 0.2,
            sealed_volume: Some(0.5),
            ambient_pressure: 0.1,
        },
    });
    spec.constraints.push((0, 0, 0.05));
    spec.constraints.push((0, 1, 0.0));
    spec.constraints.push((3, 2, -0.02));
    spec.loads.push(Load::NodalForce {
        node: 5,
        force: [0.1, -0.2, 0.3],
        scaled: true,
    });
    let mut model = SolidModel::new(spec).unwrap();
    assert!(model.open_rims[0].is_empty(), "the full boundary is closed");
    assert!(!model.open_rims[1].is_empty(), "the top alone is open");
    let n = model.num_dofs();
    let mut rng = Lcg(5);
    let u: Vec<f64> = (0..n).map(|_| 0.05 * rng.next()).collect();
    let lambda = 0.8;
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    let energy = |m: &mut SolidModel, u: &[f64], l: f64| {
        let mut r = vec![0.0; n];
        let mut q = vec![0.0; n];
        m.residual(u, l, &mut r, &mut q).unwrap().unwrap()
    };
    model.residual(&u, lambda, &mut r, &mut q).unwrap();
    let k = dense_tangent(&mut model, &u, lambda);
    let fixed = model.fixed.clone();
    let eps = 1e-6;
    let rscale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let kscale = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (mut worst_r, mut worst_k) = (0.0f64, 0.0f64);
    for d in (0..n).filter(|&d| !fixed[d]) {
        let mut up = u.clone();
        let mut um = u.clone();
        up[d] += eps;
        um[d] -= eps;
        let fd = (energy(&mut model, &up, lambda) - energy(&mut model, &um, lambda)) / (2.0 * eps);
        let err = (fd - r[d]).abs() / rscale;
        assert!(err.is_finite(), "dof {d}: {fd} vs {}", r[d]);
        worst_r = worst_r.max(err);
        let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
        let mut qq = vec![0.0; n];
        model.residual(&up, lambda, &mut rp, &mut qq).unwrap();
        model.residual(&um, lambda, &mut rm, &mut qq).unwrap();
        for i in (0..n).filter(|&i| !fixed[i]) {
            worst_k = worst_k.max(((rp[i] - rm[i]) / (2.0 * eps) - k[i * n + d]).abs() / kscale);
        }
    }
    // q = -dr/dlambda (prescribed displacements and the scaled pressure)
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    let mut qq = vec![0.0; n];
    model.residual(&u, lambda + eps, &mut rp, &mut qq).unwrap();
    model.residual(&u, lambda - eps, &mut rm, &mut qq).unwrap();
    let qscale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst_q = (0..n)
        .filter(|&i| !fixed[i])
        .map(|i| ((rm[i] - rp[i]) / (2.0 * eps) - q[i]).abs() / qscale)
        .fold(0.0, f64::max);
    assert!(worst_r.is_finite() && worst_k.is_finite() && worst_q.is_finite());
    assert!(r.iter().chain(&q).chain(&k).all(|v| v.is_finite()));
    println!(
        "relative FD errors: residual {worst_r:.2e}, tangent {worst_k:.2e}, load {worst_q:.2e}"
    );
    assert!(worst_r < 1e-7 && worst_k < 1e-7 && worst_q < 1e-7);
}

/// Volume enclosed by the closed boundary of a deformed mesh with curved (displaced) mid-edge
/// nodes equals minus the solid volume `sum int det F dV0` (the gas is outside), to rounding.
#[test]
fn closed_face_set_volume_is_exact() {
    let spec = box_spec([1.0, 1.0, 0.5], [2, 2], 2, nh(1.0, 0.3));
    let mut rng = Lcg(9);
    let x: Vec<[f64; 3]> = spec
        .nodes
        .iter()
        .map(|p| {
            [
                p[0] + 0.3 * p[1] * p[2] + 0.04 * rng.next(),
                p[1] + 0.2 * p[0] * p[0] + 0.04 * rng.next(),
                1.2 * p[2] + 0.04 * rng.next(),
            ]
        })
        .collect();
    let faces: Vec<[usize; 6]> = boundary_faces(&spec.tets)
        .iter()
        .map(|&(e, f)| {
            std::array::from_fn(|k| spec.tets[e][manta_model::solid::tet10::FACES[f][k]])
        })
        .collect();
    let v_faces = set_volume(&x, &faces);
    let rule = collapsed_rule(3); // det of the quadratic map has degree 3
    let v_solid: f64 = spec
        .tets
        .iter()
        .map(|t| {
            let xe: Vec<[f64; 3]> = t.iter().map(|&n| x[n]).collect();
            rule.iter()
                .map(|(p, w)| w * det3(&jacobian(&xe, &shape_derivatives(*p))))
                .sum::<f64>()
        })
        .sum();
    println!("volume: faces {:.15}, solid {v_solid:.15}", -v_faces);
    assert!(
        (v_faces + v_solid).abs() < 1e-13 * v_solid,
        "{v_faces} vs {v_solid}"
    );
    let _ = shape([0.0; 3]);
}

/// Lumped and consistent mass totals equal density x volume in every direction.
#[test]
fn model_mass_totals() {
    let mut spec = box_spec([2.0, 1.0, 0.5], [3, 2], 2, nh(1.0, 0.3));
    spec.density = 1.22e-9;
    let model = SolidModel::new(spec).unwrap();
    let exact = 1.22e-9 * 1.0;
    assert!((model.volume() - 1.0).abs() < 1e-13);
    let lumped = model.lumped_mass();
    assert!(lumped.iter().all(|&m| m > 0.0), "HRZ masses are positive");
    let m = model.consistent_mass();
    for dir in 0..3 {
        let l: f64 = lumped.iter().skip(dir).step_by(3).sum();
        assert!((l - exact).abs() < 1e-13 * exact);
        let ones: Vec<f64> = (0..model.num_dofs())
            .map(|d| if d % 3 == dir { 1.0 } else { 0.0 })
            .collect();
        let mut y = vec![0.0; ones.len()];
        m.mul_vec(&ones, &mut y);
        let total: f64 = y.iter().zip(&ones).map(|(a, b)| a * b).sum();
        assert!((total - exact).abs() < 1e-13 * exact, "{total} vs {exact}");
    }
}

/// Patch test: a homogeneous finite deformation `x = F X` prescribed on the boundary is
/// reproduced exactly inside (any hyperelastic law), with the same stress at every point.
#[test]
fn patch_test_reproduces_homogeneous_deformation() {
    let f = [[1.2, 0.1, -0.05], [0.05, 0.9, 0.15], [-0.1, 0.08, 1.1]];
    for material in [
        nh(5.0, 0.45),
        Material::StVenantKirchhoff {
            youngs: 5.0,
            poisson: 0.3,
        },
    ] {
        let mut spec = box_spec([1.0, 1.0, 1.0], [3, 3], 3, material);
        let on_boundary = |p: [f64; 3]| {
            p.iter()
                .any(|&v| v.abs() < 1e-12 || (v - 1.0).abs() < 1e-12)
        };
        let exact = |p: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| (0..3).map(|j| f[i][j] * p[j]).sum::<f64>() - p[i])
        };
        let mut interior = 0;
        for (n, &p) in spec.nodes.clone().iter().enumerate() {
            if on_boundary(p) {
                let u = exact(p);
                for c in 0..3 {
                    spec.constraints.push((n, c, u[c]));
                }
            } else {
                interior += 1;
            }
        }
        assert!(interior > 20);
        let mut model = SolidModel::new(spec).unwrap();
        let mut u = vec![0.0; model.num_dofs()];
        for step in 1..=4 {
            let mut lambda = 0.25 * step as f64;
            newton_solve(
                &mut model,
                &mut u,
                &mut lambda,
                None,
                &NewtonOptions::default(),
            )
            .unwrap();
        }
        let ud = model.full_displacement(&u, 1.0);
        let mut worst: f64 = 0.0;
        for (n, &p) in model.nodes.iter().enumerate() {
            let e = exact(p);
            for c in 0..3 {
                worst = worst.max((ud[3 * n + c] - e[c]).abs());
            }
        }
        let x = model.positions(&u, 1.0);
        let s0 = model.elements[0]
            .stresses(&model.elements[0].nodes.map(|n| x[n]))
            .unwrap()[0]
            .stress;
        let mut worst_s: f64 = 0.0;
        for el in &model.elements {
            for s in el.stresses(&el.nodes.map(|n| x[n])).unwrap() {
                for i in 0..3 {
                    for j in 0..3 {
                        worst_s = worst_s.max((s.stress[i][j] - s0[i][j]).abs());
                    }
                }
            }
        }
        println!(
            "{material:?}: displacement error {worst:.2e} mm, stress spread {worst_s:.2e} MPa"
        );
        assert!(worst < 1e-10 && worst_s < 1e-9);
    }
}

/// Consistent nodal forces of a uniform traction on the faces matching `pred`.
fn traction_loads(spec: &SolidSpec, pred: impl Fn([f64; 3]) -> bool, total: [f64; 3]) -> Vec<Load> {
    use manta_model::solid::tet10::{face_rule, triangle6, FACES};
    let faces = spec.boundary_faces_where(pred);
    let mut weights: std::collections::BTreeMap<usize, f64> = Default::default();
    let mut area = 0.0;
    for &(e, f) in &faces {
        let nodes: [usize; 6] = std::array::from_fn(|k| spec.tets[e][FACES[f][k]]);
        for (p, w) in face_rule() {
            let (n, d) = triangle6(p[0], p[1]);
            let mut xs = [0.0; 3];
            let mut xt = [0.0; 3];
            for a in 0..6 {
                for i in 0..3 {
                    xs[i] += d[a][0] * spec.nodes[nodes[a]][i];
                    xt[i] += d[a][1] * spec.nodes[nodes[a]][i];
                }
            }
            let c = [
                xs[1] * xt[2] - xs[2] * xt[1],
                xs[2] * xt[0] - xs[0] * xt[2],
                xs[0] * xt[1] - xs[1] * xt[0],
            ];
            let da = w * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            area += da;
            for a in 0..6 {
                *weights.entry(nodes[a]).or_insert(0.0) += n[a] * da;
            }
        }
    }
    weights
        .into_iter()
        .map(|(node, w)| Load::NodalForce {
            node,
            force: total.map(|t| t * w / area),
            scaled: true,
        })
        .collect()
}

/// Slender cantilever (20 x 1 x 1 mm, clamped end face, uniform shear traction on the free
/// end): tip deflection against Timoshenko, `P L^3 / (3 E I) + P L / (k G A)`,
/// `k = 10 (1 + nu) / (12 + 11 nu)`, in the small-displacement limit (linear response).
#[test]
fn cantilever_tip_deflection_matches_timoshenko() {
    // L / h = 20: the fully clamped end face (no warping, no Poisson contraction) stiffens
    // the 3D beam by about 0.4 % (nu = 0.3) to 1 % (nu = 0.45) of the converged deflection
    // (see `cantilever_mesh_study`); mild volumetric locking at nu = 0.45 adds ~0.1 % here.
    let (l, e) = (20.0, 1000.0);
    for (nu, cells, layers, tol) in [(0.3, [80, 2], 2, 0.01), (0.45, [80, 2], 2, 0.02)] {
        let mut spec = box_spec([l, 1.0, 1.0], cells, layers, nh(e, nu));
        spec.fix_nodes_where(|p| p[0].abs() < 1e-12, &[0, 1, 2]);
        let p = 1.0;
        spec.loads = traction_loads(&spec, |x| (x[0] - l).abs() < 1e-12, [0.0, 0.0, p]);
        let mut model = SolidModel::new(spec).unwrap();
        let u = linear_response(&mut model, 1.0).unwrap();
        // mean deflection of the end face
        let tip: Vec<usize> = (0..model.num_nodes())
            .filter(|&n| (model.nodes[n][0] - l).abs() < 1e-12)
            .collect();
        let w = tip.iter().map(|&n| u[3 * n + 2]).sum::<f64>() / tip.len() as f64;
        let i = 1.0 / 12.0;
        let g = e / (2.0 * (1.0 + nu));
        let k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
        let exact = p * l.powi(3) / (3.0 * e * i) + p * l / (k * g);
        let err = (w - exact) / exact;
        println!(
            "nu = {nu}: {} tets, tip {w:.5} mm vs Timoshenko {exact:.5} mm: error {:+.3} %",
            model.elements.len(),
            100.0 * err
        );
        assert!(err.abs() < tol, "nu = {nu}: error {err}");
    }
}

/// Thick hollow sphere (a = 1, b = 2 mm) under internal pressure, one octant with symmetry
/// planes (the cavity is closed by them: they pass through the origin): radial displacement of
/// the inner surface against Lamé,
/// `u(a) = p a^3 / (E (b^3 - a^3)) ((1 - 2 nu) a + (1 + nu) b^3 / (2 a^2))`.
#[test]
fn thick_sphere_under_pressure_matches_lame() {
    let (a, b, e, nu, p) = (1.0, 2.0, 100.0, 0.3, 1e-3);
    let surface = sphere_octant(0.5 * (a + b), 0.22).unwrap();
    // exact radial offsets keep the nodes of the symmetry planes in them
    let radial: Vec<[f64; 3]> = surface
        .nodes
        .iter()
        .map(|x| {
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            x.map(|v| v / r)
        })
        .collect();
    let m = extrude_shell_along(&surface, b - a, 3, &radial).unwrap();
    let mut spec = SolidSpec::new(m.nodes.clone(), m.tets.clone(), nh(e, nu));
    for axis in 0..3 {
        spec.fix_nodes_where(|x| x[axis].abs() < 1e-9, &[axis]);
    }
    let r = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    // the inner surface is the offset side opposite the sphere's outward normals
    let inner = spec.boundary_faces_where(|x| (r(x) - a).abs() < 0.02);
    spec.pressures.push(FacePressure {
        name: "inner".into(),
        faces: inner,
        control: CavityControl::Pressure {
            reference_pressure: p,
            scaled: true,
        },
    });
    let mut model = SolidModel::new(spec).unwrap();
    let u = linear_response(&mut model, 1.0).unwrap();
    let corners: Vec<usize> = (0..m.surface_vertices).map(|v| m.corner(v, 0)).collect();
    let ur = corners
        .iter()
        .map(|&n| {
            let x = model.nodes[n];
            (0..3).map(|i| u[3 * n + i] * x[i]).sum::<f64>() / r(x)
        })
        .sum::<f64>()
        / corners.len() as f64;
    let exact = p * a.powi(3) / (e * (b.powi(3) - a.powi(3)))
        * ((1.0 - 2.0 * nu) * a + (1.0 + nu) * b.powi(3) / (2.0 * a * a));
    let err = (ur - exact) / exact;
    println!(
        "sphere: {} tets, u(a) = {ur:.6e} mm vs Lamé {exact:.6e} mm: error {:+.3} %",
        model.elements.len(),
        100.0 * err
    );
    assert!(err.abs() < 0.01, "error {err}");
}

/// Mesh study of the cantilever (not a test: `cargo test --release -p manta-model --test
/// solid_model -- --ignored --nocapture`).
#[test]
#[ignore]
fn cantilever_mesh_study() {
    let e = 1000.0;
    for (l, nu) in [(10.0, 0.3), (20.0, 0.3), (20.0, 0.45), (20.0, 0.49)] {
        for (cells, layers) in [([40, 2], 2), ([80, 2], 2), ([80, 4], 4)] {
            let mut spec = box_spec([l, 1.0, 1.0], cells, layers, nh(e, nu));
            spec.fix_nodes_where(|p| p[0].abs() < 1e-12, &[0, 1, 2]);
            spec.loads = traction_loads(&spec, |x| (x[0] - l).abs() < 1e-12, [0.0, 0.0, 1.0]);
            let mut model = SolidModel::new(spec).unwrap();
            let u = linear_response(&mut model, 1.0).unwrap();
            let tip: Vec<usize> = (0..model.num_nodes())
                .filter(|&n| (model.nodes[n][0] - l).abs() < 1e-12)
                .collect();
            let w = tip.iter().map(|&n| u[3 * n + 2]).sum::<f64>() / tip.len() as f64;
            let g = e / (2.0 * (1.0 + nu));
            let k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
            let exact = l.powi(3) / (3.0 * e / 12.0) + l / (k * g);
            println!("L {l} nu {nu} cells {cells:?} layers {layers}: {} tets tip {w:.5} exact {exact:.5} err {:+.3} %", model.elements.len(), 100.0 * (w - exact) / exact);
        }
    }
}
