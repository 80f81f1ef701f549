use crate::mesh::dot;
use crate::{mesh_planar, MeshError, PlanarDomain, Topology, TriMesh};

const INV_SQRT3: f64 = 0.577_350_269_189_625_8;

fn check_positive(name: &'static str, v: f64) -> Result<(), MeshError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(MeshError::InvalidParameter {
            name,
            value: format!("{v}"),
            reason: "must be finite and > 0".into(),
        });
    }
    Ok(())
}

/// Stereographic chart of the unit sphere from the pole `-n`, `n = (1,1,1)/sqrt(3)`,
/// onto the plane through the origin normal to `n` (basis `eu`, `ev`, `eu x ev = n`).
struct Chart {
    n: [f64; 3],
    eu: [f64; 3],
    ev: [f64; 3],
}

impl Chart {
    fn new() -> Chart {
        let s2 = std::f64::consts::FRAC_1_SQRT_2;
        let s6 = 1.0 / 6f64.sqrt();
        Chart {
            n: [INV_SQRT3; 3],
            eu: [s2, -s2, 0.0],
            ev: [s6, s6, -2.0 * s6],
        }
    }
    fn forward(&self, p: [f64; 3]) -> [f64; 2] {
        let t = dot(p, self.n);
        [dot(p, self.eu) / (1.0 + t), dot(p, self.ev) / (1.0 + t)]
    }
    fn inverse(&self, x: [f64; 2]) -> [f64; 3] {
        let s = x[0] * x[0] + x[1] * x[1];
        let mut p = [0.0; 3];
        for (i, pi) in p.iter_mut().enumerate() {
            let w = x[0] * self.eu[i] + x[1] * self.ev[i];
            *pi = (2.0 * w + (1.0 - s) * self.n[i]) / (1.0 + s);
        }
        p
    }
}

fn estimate_nodes(area: f64, h: f64) -> Result<usize, MeshError> {
    // Equilateral triangles of edge h: about 2 / (sqrt(3) h^2) nodes per unit area.
    let est = 1.2 * area / (h * h) + 100.0;
    if !(est < 2.0e7) {
        return Err(MeshError::InvalidParameter {
            name: "target_edge",
            value: format!("{h}"),
            reason: format!("too small: about {est:.3e} nodes needed (limit 2e7)"),
        });
    }
    Ok(est as usize)
}

/// Unstructured mesh of the sphere octant `x, y, z >= 0`, `|x| = radius`, with edge
/// length about `target_edge` and outward normals.
///
/// The octant is mapped conformally (stereographic projection from `-(1,1,1)/sqrt(3)`)
/// onto a planar curvilinear triangle, meshed by [`mesh_planar`] with the size field
/// compensated for the projection's scale factor (so angles are preserved up to
/// discretisation error), and mapped back. Nodes of the three boundary arcs have the
/// corresponding coordinate exactly `0.0` (the corners `(r,0,0)`, `(0,r,0)`, `(0,0,r)`
/// are exact) and all nodes lie on the sphere up to rounding.
///
/// # Errors
/// [`MeshError::InvalidParameter`] for non-positive/non-finite `radius` or
/// `target_edge`, or a `target_edge` so small that more than ~2e7 nodes are needed.
pub fn sphere_octant(radius: f64, target_edge: f64) -> Result<TriMesh, MeshError> {
    check_positive("radius", radius)?;
    check_positive("target_edge", target_edge)?;
    let h = target_edge / radius; // on the unit sphere
    let est = estimate_nodes(std::f64::consts::PI / 2.0, h)?;
    let chart = Chart::new();
    let m = ((std::f64::consts::FRAC_PI_2 / h).ceil() as usize).max(2);
    let mut outer = Vec::with_capacity(3 * m);
    for arc in 0..3 {
        for k in 0..m {
            let phi = std::f64::consts::FRAC_PI_2 * k as f64 / m as f64;
            let (c, s) = if k == 0 {
                (1.0, 0.0)
            } else {
                (phi.cos(), phi.sin())
            };
            let mut p = [0.0; 3];
            p[arc] = c;
            p[(arc + 1) % 3] = s;
            outer.push(chart.forward(p));
        }
    }
    let domain = PlanarDomain {
        outer,
        holes: vec![],
        constraints: vec![],
    };
    let size = move |x: [f64; 2]| h * 0.5 * (1.0 + x[0] * x[0] + x[1] * x[1]);
    let planar = mesh_planar(&domain, &size, 4 * est + 1000)?;
    let topo = Topology::new(&planar)?;
    let mut mesh = planar.clone();
    for (i, node) in mesh.nodes.iter_mut().enumerate() {
        let mut p = chart.inverse([planar.nodes[i][0], planar.nodes[i][1]]);
        for c in p.iter_mut() {
            if c.abs() < 1e-12 || *c < 0.0 {
                *c = 0.0;
            }
        }
        if topo.is_boundary_node(i) {
            let kmin = (0..3)
                .min_by(|&a, &b| p[a].abs().total_cmp(&p[b].abs()))
                .unwrap_or(0);
            p[kmin] = 0.0;
        }
        let l = dot(p, p).sqrt();
        *node = [radius * p[0] / l, radius * p[1] / l, radius * p[2] / l];
        for c in node.iter_mut() {
            if *c == 0.0 {
                *c = 0.0; // normalise -0.0
            }
        }
    }
    // Make orientation outward (chart is orientation preserving, but check).
    let outward: f64 = (0..mesh.num_triangles())
        .map(|t| dot(mesh.triangle_normal(t), mesh.nodes[mesh.triangles[t][0]]))
        .sum();
    if outward < 0.0 {
        mesh.flip_orientation();
    }
    Ok(mesh)
}

/// Closed unstructured mesh of the full sphere of `radius` about the origin, edge length
/// about `target_edge`, outward normals.
///
/// Built from [`sphere_octant`] reflected into all 8 octants (orientation restored for
/// odd reflections) and welded along the coordinate planes, so the mesh is symmetric
/// with respect to the three coordinate planes and contains the three great circles
/// `x = 0`, `y = 0`, `z = 0` as mesh-edge chains.
///
/// # Errors
/// As [`sphere_octant`].
pub fn sphere(radius: f64, target_edge: f64) -> Result<TriMesh, MeshError> {
    let oct = sphere_octant(radius, target_edge)?;
    let mut all = TriMesh::default();
    for code in 0..8u32 {
        let s = [
            if code & 1 != 0 { -1.0 } else { 1.0 },
            if code & 2 != 0 { -1.0 } else { 1.0 },
            if code & 4 != 0 { -1.0 } else { 1.0 },
        ];
        let base = all.nodes.len();
        all.nodes.extend(
            oct.nodes
                .iter()
                .map(|p| [s[0] * p[0], s[1] * p[1], s[2] * p[2]]),
        );
        let flip = code.count_ones() % 2 == 1;
        all.triangles.extend(oct.triangles.iter().map(|t| {
            if flip {
                [base + t[0], base + t[2], base + t[1]]
            } else {
                [base + t[0], base + t[1], base + t[2]]
            }
        }));
    }
    let mut m = all.weld(1e-9 * radius);
    for p in m.nodes.iter_mut() {
        for c in p.iter_mut() {
            if *c == 0.0 {
                *c = 0.0;
            }
        }
    }
    Ok(m)
}
