//! Meshes of the verification problems: unstructured planar meshes of a parameter rectangle
//! mapped onto the shell surface.

use manta_mesh::{mesh_planar, rectangle_polygon, MeshError, PlanarDomain, TriMesh};

/// Unstructured mesh of the rectangle `[0, lx] x [0, ly]` with element size `size(x, y)`.
pub fn rectangle(
    lx: f64,
    ly: f64,
    size: impl Fn([f64; 2]) -> f64 + Sync,
) -> Result<TriMesh, MeshError> {
    let domain = PlanarDomain {
        outer: rectangle_polygon(0.0, 0.0, lx, ly),
        holes: vec![],
        constraints: vec![],
    };
    mesh_planar(&domain, &size, 2_000_000)
}

/// Snaps coordinates within `tol` of zero to exactly zero (nodes on symmetry planes).
pub fn snap_zero(mut mesh: TriMesh, tol: f64) -> TriMesh {
    for p in &mut mesh.nodes {
        for c in p.iter_mut() {
            if c.abs() < tol {
                *c = 0.0;
            }
        }
    }
    mesh
}

/// Rolls a planar mesh onto the cylinder of radius `r` about the y axis: `x` is the arc length
/// from the crown, `(x, y) -> (r sin(x/r), y, r cos(x/r))`; nodes on `x = 0` stay exactly on the
/// plane `x = 0`.
pub fn roll_onto_cylinder(flat: &TriMesh, r: f64) -> TriMesh {
    snap_zero(
        flat.map(|p| {
            let phi = p[0] / r;
            [r * phi.sin(), p[1], r * phi.cos()]
        }),
        1e-9,
    )
}
