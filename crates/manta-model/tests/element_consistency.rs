//! Consistency of the Kirchhoff–Love triangle on unstructured meshes: objectivity, rigid-body
#![allow(clippy::needless_range_loop)]
//! invariance and the membrane and bending patch tests (BENCHMARKS.md, "Element consistency").

use manta_mesh::{mesh_planar, rectangle_polygon, PlanarDomain, Topology, TriMesh};
use manta_model::{build_elements, EdgeCondition, ElementOutput, KlTriangle, Material};

fn irregular_square(h: f64) -> TriMesh {
    let domain = PlanarDomain {
        outer: rectangle_polygon(0.0, 0.0, 1.0, 1.0),
        holes: vec![],
        constraints: vec![],
    };
    let size = move |p: [f64; 2]| h * (1.0 + 0.6 * p[0] * p[1]);
    mesh_planar(&domain, &size, 100_000).unwrap()
}

/// A curved reference surface: the square lifted onto a saddle-like shell.
fn curved(mesh: &TriMesh) -> TriMesh {
    mesh.map(|p| {
        [
            p[0],
            p[1],
            0.3 * p[0] * p[0] - 0.2 * p[1] * p[1] + 0.1 * p[0] * p[1],
        ]
    })
}

fn elements(mesh: &TriMesh) -> Vec<KlTriangle> {
    let topo = Topology::new(mesh).unwrap();
    let nt = mesh.triangles.len();
    let mat = Material::NeoHookean {
        youngs: 100.0,
        poisson: 0.3,
    };
    build_elements(mesh, &topo, &vec![0.05; nt], &vec![mat; nt], &|_| {
        EdgeCondition::Free
    })
    .unwrap()
    .0
}

fn total(els: &[KlTriangle], x: &[[f64; 3]]) -> (f64, Vec<f64>) {
    let mut energy = 0.0;
    let mut g = vec![0.0; 3 * x.len()];
    for el in els {
        let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&n| x[n]).collect();
        let mut e = 0.0;
        let mut ge = vec![0.0; 3 * xl.len()];
        el.evaluate(
            &xl,
            ElementOutput {
                energy: &mut e,
                gradient: &mut ge,
                hessian: None,
            },
        )
        .unwrap();
        energy += e;
        for (k, &n) in el.nodes.iter().enumerate() {
            for i in 0..3 {
                g[3 * n + i] += ge[3 * k + i];
            }
        }
    }
    (energy, g)
}

fn rotation(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let (x, y, z) = (axis[0] / n, axis[1] / n, axis[2] / n);
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

fn apply(r: &[[f64; 3]; 3], p: [f64; 3], shift: [f64; 3]) -> [f64; 3] {
    let mut q = shift;
    for i in 0..3 {
        for j in 0..3 {
            q[i] += r[i][j] * p[j];
        }
    }
    q
}

#[test]
fn energy_is_objective_and_rigid_motions_are_force_free() {
    let mesh = curved(&irregular_square(0.12));
    let els = elements(&mesh);
    let deformed: Vec<[f64; 3]> = mesh
        .nodes
        .iter()
        .map(|p| {
            [
                p[0] * 1.1 + 0.05 * p[1],
                p[1] * 0.95,
                p[2] + 0.2 * (3.0 * p[0]).sin() * p[1],
            ]
        })
        .collect();
    let (e0, _) = total(&els, &deformed);
    let r = rotation([0.3, -1.0, 0.7], 2.1);
    let moved: Vec<[f64; 3]> = deformed
        .iter()
        .map(|&p| apply(&r, p, [3.0, -1.0, 2.0]))
        .collect();
    let (e1, _) = total(&els, &moved);
    let rel = (e1 - e0).abs() / e0;
    println!("objectivity: energy {e0:.6e}, relative change under rotation {rel:.2e}");
    assert!(
        rel < 1e-10,
        "energy changed by {rel:e} under a rigid motion"
    );

    let rigid: Vec<[f64; 3]> = mesh
        .nodes
        .iter()
        .map(|&p| apply(&r, p, [1.0, 2.0, -0.5]))
        .collect();
    let (er, gr) = total(&els, &rigid);
    let gmax = gr.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    println!("rigid motion of the reference: energy {er:.2e}, max force {gmax:.2e}");
    assert!(er.abs() < 1e-12 * e0 && gmax < 1e-10);
}

/// Nodes within `rings` edges of the boundary.
fn boundary_rings(mesh: &TriMesh, rings: usize) -> Vec<bool> {
    let topo = Topology::new(mesh).unwrap();
    let mut mark: Vec<bool> = (0..mesh.nodes.len())
        .map(|n| topo.is_boundary_node(n))
        .collect();
    for _ in 0..rings {
        let prev = mark.clone();
        for n in 0..mesh.nodes.len() {
            if prev[n] {
                for &m in &topo.node_neighbors[n] {
                    mark[m] = true;
                }
            }
        }
    }
    mark
}

/// Solves the linear problem K u = -g with the outer nodes prescribed (dense, small meshes).
fn solve_with_prescribed(
    els: &[KlTriangle],
    x_target: &[[f64; 3]],
    x_start: &[[f64; 3]],
    fixed_node: &[bool],
) -> Vec<[f64; 3]> {
    let n = x_start.len();
    let nd = 3 * n;
    let mut x = x_start.to_vec();
    for k in 0..n {
        if fixed_node[k] {
            x[k] = x_target[k];
        }
    }
    for _newton in 0..4 {
        let mut k = vec![0.0; nd * nd];
        let mut g = vec![0.0; nd];
        for el in els {
            let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&m| x[m]).collect();
            let m = 3 * xl.len();
            let (mut e, mut ge, mut he) = (0.0, vec![0.0; m], vec![0.0; m * m]);
            el.evaluate(
                &xl,
                ElementOutput {
                    energy: &mut e,
                    gradient: &mut ge,
                    hessian: Some(&mut he),
                },
            )
            .unwrap();
            for a in 0..m {
                let ga = 3 * el.nodes[a / 3] + a % 3;
                g[ga] += ge[a];
                for b in 0..m {
                    k[ga * nd + 3 * el.nodes[b / 3] + b % 3] += he[a * m + b];
                }
            }
        }
        let free: Vec<usize> = (0..nd).filter(|&d| !fixed_node[d / 3]).collect();
        let nf = free.len();
        let mut a = vec![0.0; nf * nf];
        let mut b = vec![0.0; nf];
        for (i, &di) in free.iter().enumerate() {
            b[i] = -g[di];
            for (j, &dj) in free.iter().enumerate() {
                a[i * nf + j] = k[di * nd + dj];
            }
        }
        manta_linalg::dense::lu_solve(&a, nf, &mut b, 1e-300).unwrap();
        for (i, &di) in free.iter().enumerate() {
            x[di / 3][di % 3] += b[i];
        }
    }
    x
}

#[test]
fn membrane_patch_test_reproduces_constant_strain_exactly() {
    let mesh = irregular_square(0.2);
    let els = elements(&mesh);
    let target: Vec<[f64; 3]> = mesh
        .nodes
        .iter()
        .map(|p| [1.02 * p[0] + 0.01 * p[1], -0.015 * p[0] + 0.99 * p[1], 0.0])
        .collect();
    let fixed = boundary_rings(&mesh, 0);
    let x = solve_with_prescribed(&els, &target, &mesh.nodes, &fixed);
    let err = x
        .iter()
        .zip(&target)
        .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    println!(
        "membrane patch test: max nodal error {err:.2e} on {} nodes",
        mesh.nodes.len()
    );
    assert!(err < 1e-10);
}

#[test]
fn bending_patch_test_reproduces_constant_curvature_on_irregular_mesh() {
    // Small-amplitude quadratic deflection: the linearised plate problem (nonlinear terms O(eps^2)).
    let mesh = irregular_square(0.09);
    let els = elements(&mesh);
    let eps = 1e-5;
    let w = |p: [f64; 3]| eps * (0.5 * 1.0 * p[0] * p[0] + 0.3 * p[0] * p[1] - 0.25 * p[1] * p[1]);
    let target: Vec<[f64; 3]> = mesh.nodes.iter().map(|&p| [p[0], p[1], w(p)]).collect();
    let fixed = boundary_rings(&mesh, 2);
    let free = fixed.iter().filter(|f| !**f).count();
    assert!(
        free > 20,
        "mesh too coarse for the patch test: {free} free nodes"
    );
    let x = solve_with_prescribed(&els, &target, &mesh.nodes, &fixed);
    let err = x
        .iter()
        .zip(&target)
        .map(|(a, b)| (a[2] - b[2]).abs())
        .fold(0.0, f64::max)
        / eps;
    println!("bending patch test: max relative deflection error {err:.2e} ({free} free nodes)");
    assert!(err < 1e-6, "constant curvature not reproduced: {err:e}");

    // Each element's curvature of the exact field is the exact curvature.
    let x_exact: Vec<[f64; 3]> = mesh
        .nodes
        .iter()
        .map(|&p| {
            [
                p[0],
                p[1],
                0.02 * (0.5 * p[0] * p[0] + 0.3 * p[0] * p[1] - 0.25 * p[1] * p[1]),
            ]
        })
        .collect();
    let interior = boundary_rings(&mesh, 0);
    let mut worst = 0.0_f64;
    for (e, el) in els.iter().enumerate() {
        if mesh.triangles[e].iter().any(|&v| interior[v]) {
            continue;
        }
        let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&n| x_exact[n]).collect();
        let b = el.second_form(&xl).unwrap();
        // rotate exact curvature (Hessian of w) into the element frame: kxx = 0.02, kxy = 0.006, kyy = -0.01
        let (kxx, kxy, kyy) = (0.02, 0.006, -0.01);
        let trace_exact = kxx + kyy;
        let det_exact = kxx * kyy - kxy * kxy;
        let (b11, b22, b12) = (b[0], b[1], 0.5 * b[2]);
        // invariants are frame independent (normal ~ z, small slopes: compare to 1e-3)
        worst = worst
            .max(((b11 + b22) - trace_exact).abs() / 0.02)
            .max(((b11 * b22 - b12 * b12) - det_exact).abs() / 4e-4);
    }
    println!("element curvature invariants vs exact: worst relative error {worst:.2e}");
    assert!(worst < 2e-3, "{worst}");
}
