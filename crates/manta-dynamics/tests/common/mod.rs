//! Models and signal tools shared by the dynamics tests.

use std::f64::consts::PI;

use manta_mesh::{circle_polygon, mesh_planar, PlanarDomain};
use manta_model::{EdgeCondition, Material, ShellModel, ShellSpec};

/// Thickness (mm) and density (tonne/mm^3) of [`clamped_plate`].
#[allow(dead_code)] // not every test file needs them
pub const THICKNESS: f64 = 0.2;
#[allow(dead_code)]
pub const DENSITY: f64 = 1.0e-9;

/// Clamped circular plate a = 10 mm, t = 0.2 mm, E = 1e4 MPa, nu = 0.3, rho = 1e-9 t/mm^3.
pub fn clamped_plate(element: f64) -> ShellModel {
    let a = 10.0;
    let segments = (2.0 * PI * a / element).ceil() as usize;
    let domain = PlanarDomain {
        outer: circle_polygon([0.0, 0.0], a, segments),
        holes: vec![],
        constraints: vec![],
    };
    let mesh = mesh_planar(&domain, &|_| element, 1_000_000).unwrap();
    let on_rim = move |p: [f64; 3]| (p[0].hypot(p[1]) - a).abs() < 1e-6 * a;
    let mut spec = ShellSpec::new(
        mesh,
        THICKNESS,
        Material::StVenantKirchhoff {
            youngs: 1.0e4,
            poisson: 0.3,
        },
    );
    spec.density = DENSITY;
    spec.fix_nodes_where(on_rim, &[0, 1, 2]);
    spec.edges_where(on_rim, EdgeCondition::Clamped);
    ShellModel::new(spec).unwrap()
}

/// Peaks of `q` (parabolic interpolation through the three samples around each maximum).
pub fn peaks(q: &[f64]) -> Vec<f64> {
    (1..q.len() - 1)
        .filter(|&i| q[i] > q[i - 1] && q[i] >= q[i + 1] && q[i] > 0.0)
        .map(|i| {
            let (a, b, c) = (q[i - 1], q[i], q[i + 1]);
            let den = a - 2.0 * b + c;
            if den == 0.0 {
                b
            } else {
                b - 0.125 * (a - c) * (a - c) / den
            }
        })
        .collect()
}
