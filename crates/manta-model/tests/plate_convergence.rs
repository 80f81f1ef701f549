//! Rate of convergence of the linear plate response on structured and unstructured meshes: the
//! centre deflection of a square plate under uniform pressure against the Navier series
//! (simply supported) and the Timoshenko value (clamped). A consistent rotation-free element
//! converges at O(h^2) on smooth problems; a boundary condition imposed to O(h) shows up here
//! first (it did, for hinged edges, before they were condensed: rate 0.9 on structured meshes).

use manta_mesh::{
    mesh_planar, rectangle_polygon, rectangle_structured, DiagonalPattern, PlanarDomain, TriMesh,
};
use manta_model::{EdgeCondition, Load, Material, ShellModel, ShellSpec};
use manta_solvers::linear_response;

const SIDE: f64 = 10.0;
const THICKNESS: f64 = 0.1;
const YOUNGS: f64 = 1000.0;
const POISSON: f64 = 0.3;

fn flexural_rigidity() -> f64 {
    YOUNGS * THICKNESS.powi(3) / (12.0 * (1.0 - POISSON * POISSON))
}

/// Navier series for the centre deflection of the simply supported square plate under uniform
/// pressure `q`, as the factor of `q a^4 / D` (0.00406235).
fn navier_centre_factor() -> f64 {
    let pi = std::f64::consts::PI;
    let mut s = 0.0;
    for m in (1..400).step_by(2) {
        for n in (1..400).step_by(2) {
            let (mf, nf) = (m as f64, n as f64);
            let sign = if ((m - 1) / 2 + (n - 1) / 2) % 2 == 0 {
                1.0
            } else {
                -1.0
            };
            s += sign * 16.0 / (pi.powi(6) * mf * nf * (mf * mf + nf * nf).powi(2));
        }
    }
    s
}

/// Clamped square plate, uniform pressure: `w_c = 0.00126532 q a^4 / D` (Timoshenko &
/// Woinowsky-Krieger, Table 35, to the digits of Taylor & Govindjee 2004).
const CLAMPED_CENTRE_FACTOR: f64 = 0.00126532;

/// Unstructured mesh of size `SIDE / n` with one node moved onto the centre.
fn unstructured(n: usize) -> TriMesh {
    let domain = PlanarDomain {
        outer: rectangle_polygon(0.0, 0.0, SIDE, SIDE),
        holes: vec![],
        constraints: vec![],
    };
    let h = SIDE / n as f64;
    let mut mesh = mesh_planar(&domain, &|_| h, 1_000_000).unwrap();
    let c = mesh.nearest_node([0.5 * SIDE, 0.5 * SIDE, 0.0]);
    mesh.nodes[c] = [0.5 * SIDE, 0.5 * SIDE, 0.0];
    mesh
}

fn structured(n: usize) -> TriMesh {
    rectangle_structured(0.0, 0.0, SIDE, SIDE, n, n, DiagonalPattern::Alternating).unwrap()
}

/// Linear centre deflection per unit pressure, edges hinged (`Free`) or clamped.
fn centre_deflection(mesh: TriMesh, clamped: bool) -> f64 {
    let centre = mesh.nearest_node([0.5 * SIDE, 0.5 * SIDE, 0.0]);
    let mut spec = ShellSpec::new(
        mesh,
        THICKNESS,
        Material::StVenantKirchhoff {
            youngs: YOUNGS,
            poisson: POISSON,
        },
    );
    let on_edge = |p: [f64; 3]| {
        p[0].abs() < 1e-9
            || p[1].abs() < 1e-9
            || (p[0] - SIDE).abs() < 1e-9
            || (p[1] - SIDE).abs() < 1e-9
    };
    spec.fix_nodes_where(on_edge, &[0, 1, 2]);
    let condition = if clamped {
        EdgeCondition::Clamped
    } else {
        EdgeCondition::Free
    };
    spec.edges_where(on_edge, condition);
    spec.loads.push(Load::AreaLoad {
        traction: [0.0, 0.0, -1.0],
        elements: None,
        scaled: true,
    });
    let mut model = ShellModel::new(spec).unwrap();
    let lambda = 1e-6;
    let u = linear_response(&mut model, lambda).unwrap();
    -u[3 * centre + 2] / lambda
}

/// Relative errors on `n = 8, 16, 32` divisions per side and the observed rates between them.
fn convergence(clamped: bool, mesh: fn(usize) -> TriMesh) -> ([f64; 3], [f64; 2]) {
    let factor = if clamped {
        CLAMPED_CENTRE_FACTOR
    } else {
        navier_centre_factor()
    };
    let reference = factor * SIDE.powi(4) / flexural_rigidity();
    let errors = [8, 16, 32].map(|n| centre_deflection(mesh(n), clamped) / reference - 1.0);
    let rates = [0, 1].map(|i| (errors[i].abs() / errors[i + 1].abs()).log2());
    println!(
        "clamped {clamped}: errors {:+.3e} {:+.3e} {:+.3e} at h = a/8, a/16, a/32; rates {:.2} {:.2}",
        errors[0], errors[1], errors[2], rates[0], rates[1]
    );
    (errors, rates)
}

#[test]
fn navier_series_matches_the_tabulated_value() {
    assert!((navier_centre_factor() - 0.00406235).abs() < 1e-8);
}

#[test]
fn simply_supported_plate_converges_at_second_order_on_a_structured_mesh() {
    let (errors, rates) = convergence(false, structured);
    // measured: +2.9e-2, +5.0e-3, +9.5e-4; rates 2.55, 2.39 (O(h): -2.8e-2 at a/32 before)
    assert!(errors[2].abs() < 2e-3, "{errors:?}");
    assert!(rates.iter().all(|&r| r > 1.8), "{rates:?}");
}

#[test]
fn simply_supported_plate_converges_at_second_order_on_an_unstructured_mesh() {
    let (errors, rates) = convergence(false, unstructured);
    // measured: +3.6e-2, +8.1e-3, +2.1e-3; rates 2.17, 1.91 (erratic before: rate 0.57, 2.6)
    assert!(errors[2].abs() < 4e-3, "{errors:?}");
    assert!(rates.iter().all(|&r| r > 1.6), "{rates:?}");
}

#[test]
fn clamped_plate_converges_at_second_order_on_both_meshes() {
    for mesh in [structured as fn(usize) -> TriMesh, unstructured] {
        let (errors, rates) = convergence(true, mesh);
        // measured: +2.3e-1 / +1.9e-1, then rate 2.0 (clamped edges are exact)
        assert!(errors[2].abs() < 2e-2, "{errors:?}");
        assert!(rates.iter().all(|&r| r > 1.8), "{rates:?}");
    }
}
