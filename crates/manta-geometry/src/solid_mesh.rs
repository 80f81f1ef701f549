//! Solid (10-node tetrahedron) meshes of a shell through its thickness.
//!
//! Method ([`extrude_shell`]):
//! 1. Offset directions: at every mid-surface vertex the angle-weighted mean `n` of the unit
//!    normals of its triangles, scaled by `1 / mean(n . n_f)` (the miter factor, same angle
//!    weights), so that at a kink (the dome rim) both faces keep the thickness `t`.
//! 2. Levels `k = 0..=L` at `zeta_k = (k / L - 1/2) t` along that direction: level 0 is the
//!    side opposite the triangles' normals, level `L` the side they point to.
//! 3. Each prism (triangle x layer) is split into 3 tetrahedra by the vertex-index rule: with
//!    the triangle's vertices sorted by global index `v0 < v1 < v2` (bottom `vi`, top `vi'`),
//!    `(v0 v1 v2 v2')`, `(v0 v1 v1' v2')`, `(v0 v0' v1' v2')`. Every quadrilateral side is cut
//!    along the diagonal from the bottom of its lower-index vertex to the top of the other,
//!    whichever prism it belongs to, so neighbouring prisms conform.
//! 4. Corners are reordered to positive orientation, and mid-edge nodes added at the edge
//!    midpoints (straight edges), shared between elements, numbered after all corner nodes in
//!    order of first use (deterministic). Node order per element: ABAQUS C3D10.

use std::collections::HashMap;

use manta_mesh::TriMesh;

use crate::DesignError;
use manta_mesh::vec3::{cross, dot, sub};

/// Corner pairs of the C3D10 mid-edge nodes 5..=10.
const EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];

/// Shape statistics of a tetrahedral mesh (computed on the corner tetrahedra).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetQuality {
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    /// Aspect ratio `l_max / (2 sqrt(6) r_in)` (1 for the regular tetrahedron): maximum and mean.
    pub max_aspect: f64,
    pub mean_aspect: f64,
    pub min_volume: f64,
}

/// A 10-node tetrahedral mesh extruded from a shell mid-surface.
#[derive(Clone, Debug)]
pub struct SolidMesh {
    pub nodes: Vec<[f64; 3]>,
    /// ABAQUS C3D10 node order, corners positively oriented.
    pub tets: Vec<[usize; 10]>,
    pub layers: usize,
    pub thickness: f64,
    /// Number of mid-surface vertices `nv`: corner node of vertex `v` at level `k` is
    /// `k * nv + v`.
    pub surface_vertices: usize,
    /// Signed distance of every node from the mid-surface along the offset direction,
    /// `-t/2 ..= t/2` (mm; the miter factor is not included).
    pub through_thickness: Vec<f64>,
    /// Mid-surface vertex below every node, for corner nodes and mid-edge nodes of
    /// through-thickness edges (`None` for mid-edge nodes of in-level or diagonal edges).
    pub base_vertex: Vec<Option<usize>>,
    /// Unit offset direction per mid-surface vertex (the triangles' normal side).
    pub normals: Vec<[f64; 3]>,
    pub quality: TetQuality,
}

impl SolidMesh {
    /// Corner node of mid-surface vertex `v` at level `k` (0 = bottom, `layers` = top).
    pub fn corner(&self, v: usize, k: usize) -> usize {
        k * self.surface_vertices + v
    }
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Six times the signed volume of the corner tetrahedron.
fn orientation(x: [[f64; 3]; 4]) -> f64 {
    dot(sub(x[1], x[0]), cross(sub(x[2], x[0]), sub(x[3], x[0])))
}

/// Offset directions (unit) and miter factors of the mid-surface vertices.
pub(crate) fn offset_directions(mesh: &TriMesh) -> Result<Vec<([f64; 3], f64)>, DesignError> {
    let nv = mesh.nodes.len();
    let mut sum = vec![[0.0; 3]; nv];
    let mut faces: Vec<Vec<([f64; 3], f64)>> = vec![Vec::new(); nv];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let p = tri.map(|v| mesh.nodes[v]);
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        if dot(n, n) <= 0.0 {
            return Err(DesignError::Assembly(format!("triangle {t} is degenerate")));
        }
        let n = unit(n);
        for k in 0..3 {
            let (a, b) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
            let angle = (dot(a, b) / (dot(a, a) * dot(b, b)).sqrt())
                .clamp(-1.0, 1.0)
                .acos();
            for i in 0..3 {
                sum[tri[k]][i] += angle * n[i];
            }
            faces[tri[k]].push((n, angle));
        }
    }
    (0..nv)
        .map(|v| {
            if faces[v].is_empty() {
                return Err(DesignError::Assembly(format!(
                    "vertex {v} belongs to no triangle"
                )));
            }
            let n = unit(sum[v]);
            let (mut c, mut w) = (0.0, 0.0);
            for &(nf, a) in &faces[v] {
                c += a * dot(n, nf);
                w += a;
            }
            let cos = c / w;
            if cos < 0.3 {
                return Err(DesignError::Assembly(format!(
                    "vertex {v}: the surface folds too sharply to offset (mean cos = {cos:.3})"
                )));
            }
            Ok((n, 1.0 / cos))
        })
        .collect()
}

/// Extrudes a mid-surface triangle mesh through `thickness` into `layers` layers of
/// 10-node tetrahedra (see the module documentation).
pub fn extrude_shell(
    mesh: &TriMesh,
    thickness: f64,
    layers: usize,
) -> Result<SolidMesh, DesignError> {
    let dirs = offset_directions(mesh)?;
    let offsets: Vec<[f64; 3]> = dirs.iter().map(|(n, m)| n.map(|v| v * m)).collect();
    let mut solid = extrude_shell_along(mesh, thickness, layers, &offsets)?;
    solid.normals = dirs.iter().map(|d| d.0).collect();
    Ok(solid)
}

/// Extrusion along given offset vectors per vertex (node of vertex `v` at level `k` is
/// `X_v + zeta_k d_v`; `|d_v| = 1` offsets by exactly `zeta_k`), e.g. exact surface normals,
/// or normals kept inside symmetry planes.
pub fn extrude_shell_along(
    mesh: &TriMesh,
    thickness: f64,
    layers: usize,
    offsets: &[[f64; 3]],
) -> Result<SolidMesh, DesignError> {
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(DesignError::invalid(
            "thickness",
            thickness,
            "a finite value > 0 mm",
        ));
    }
    if !(1..=64).contains(&layers) {
        return Err(DesignError::invalid("layers", layers, "1 ..= 64"));
    }
    let nv = mesh.nodes.len();
    if offsets.len() != nv || offsets.iter().flatten().any(|v| !v.is_finite()) {
        return Err(DesignError::invalid(
            "offsets",
            format!("{} vectors", offsets.len()),
            format!("{nv} finite vectors (one per vertex)"),
        ));
    }
    let mut nodes = Vec::with_capacity(nv * (layers + 1));
    let mut through = Vec::with_capacity(nv * (layers + 1));
    let mut base = Vec::with_capacity(nv * (layers + 1));
    for k in 0..=layers {
        let zeta = (k as f64 / layers as f64 - 0.5) * thickness;
        for (v, (d, p)) in offsets.iter().zip(&mesh.nodes).enumerate() {
            nodes.push(std::array::from_fn(|i| p[i] + zeta * d[i]));
            through.push(zeta);
            base.push(Some(v));
        }
    }
    let mut corners: Vec<[usize; 4]> = Vec::with_capacity(3 * layers * mesh.triangles.len());
    for k in 0..layers {
        for tri in &mesh.triangles {
            let mut s = *tri;
            s.sort_unstable();
            let b = |i: usize| k * nv + s[i];
            let t = |i: usize| (k + 1) * nv + s[i];
            corners.push([b(0), b(1), b(2), t(2)]);
            corners.push([b(0), b(1), t(1), t(2)]);
            corners.push([b(0), t(0), t(1), t(2)]);
        }
    }
    let mut tets = Vec::with_capacity(corners.len());
    let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
    for (e, c) in corners.iter_mut().enumerate() {
        let o = orientation(c.map(|n| nodes[n]));
        if o == 0.0 || !o.is_finite() {
            return Err(DesignError::Assembly(format!(
                "tetrahedron {e} is degenerate"
            )));
        }
        if o < 0.0 {
            c.swap(1, 2);
        }
        let mut t = [0usize; 10];
        t[..4].copy_from_slice(c);
        for (m, &(a, b)) in EDGES.iter().enumerate() {
            let (p, q) = (c[a].min(c[b]), c[a].max(c[b]));
            let id = *mid.entry((p, q)).or_insert_with(|| {
                nodes.push(std::array::from_fn(|i| 0.5 * (nodes[p][i] + nodes[q][i])));
                through.push(0.5 * (through[p] + through[q]));
                base.push(if base[p] == base[q] { base[p] } else { None });
                nodes.len() - 1
            });
            t[4 + m] = id;
        }
        tets.push(t);
    }
    let quality = tet_quality(&nodes, &tets);
    if quality.min_volume <= 0.0 {
        return Err(DesignError::Assembly(format!(
            "inverted tetrahedron (volume {:.3e}): thickness too large for the surface curvature",
            quality.min_volume
        )));
    }
    Ok(SolidMesh {
        nodes,
        tets,
        layers,
        thickness,
        surface_vertices: nv,
        through_thickness: through,
        base_vertex: base,
        normals: offsets.iter().map(|&d| unit(d)).collect(),
        quality,
    })
}

/// Dihedral angles, aspect ratios and the smallest volume of the corner tetrahedra.
pub fn tet_quality(nodes: &[[f64; 3]], tets: &[[usize; 10]]) -> TetQuality {
    let mut q = TetQuality {
        min_dihedral_deg: 180.0,
        max_dihedral_deg: 0.0,
        max_aspect: 0.0,
        mean_aspect: 0.0,
        min_volume: f64::INFINITY,
    };
    // faces opposite each corner
    let opposite = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
    for t in tets {
        let x: [[f64; 3]; 4] = std::array::from_fn(|a| nodes[t[a]]);
        let vol = orientation(x) / 6.0;
        q.min_volume = q.min_volume.min(vol);
        // outward face normals (unnormalised) and areas
        let mut normals = [[0.0; 3]; 4];
        let mut area_sum = 0.0;
        for (f, o) in opposite.iter().enumerate() {
            let n = cross(sub(x[o[1]], x[o[0]]), sub(x[o[2]], x[o[0]]));
            let s = if dot(n, sub(x[f], x[o[0]])) > 0.0 {
                -1.0
            } else {
                1.0
            };
            normals[f] = n.map(|v| s * v);
            area_sum += 0.5 * dot(n, n).sqrt();
        }
        for a in 0..4 {
            for b in a + 1..4 {
                let (na, nb) = (unit(normals[a]), unit(normals[b]));
                let angle = (180.0 - dot(na, nb).clamp(-1.0, 1.0).acos().to_degrees()).abs();
                q.min_dihedral_deg = q.min_dihedral_deg.min(angle);
                q.max_dihedral_deg = q.max_dihedral_deg.max(angle);
            }
        }
        let mut lmax: f64 = 0.0;
        for a in 0..4 {
            for b in a + 1..4 {
                lmax = lmax.max(dot(sub(x[a], x[b]), sub(x[a], x[b])).sqrt());
            }
        }
        let r_in = 3.0 * vol.abs() / area_sum;
        let aspect = lmax / (2.0 * 6f64.sqrt() * r_in);
        q.max_aspect = q.max_aspect.max(aspect);
        q.mean_aspect += aspect;
    }
    q.mean_aspect /= tets.len().max(1) as f64;
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(n: usize) -> TriMesh {
        let mut nodes = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                nodes.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
            }
        }
        let id = |i: usize, j: usize| j * (n + 1) + i;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(nodes, triangles)
    }

    /// The extruded plate fills the box exactly, faces conform (every interior face is shared
    /// by exactly two tetrahedra, the boundary has the area of the box surface) and the
    /// mid-edge nodes sit at edge midpoints.
    #[test]
    fn extruded_plate_is_a_conforming_box() {
        let (n, t, layers) = (4, 0.3, 3);
        let m = extrude_shell(&square(n), t, layers).unwrap();
        assert_eq!(m.tets.len(), 3 * layers * 2 * n * n);
        let volume: f64 = m
            .tets
            .iter()
            .map(|e| orientation(std::array::from_fn(|a| m.nodes[e[a]])) / 6.0)
            .sum();
        assert!((volume - t).abs() < 1e-12, "{volume}");
        let mut faces: HashMap<[usize; 3], usize> = HashMap::new();
        for e in &m.tets {
            for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
                let mut k = f.map(|a| e[a]);
                k.sort_unstable();
                *faces.entry(k).or_insert(0) += 1;
            }
            for (j, &(a, b)) in EDGES.iter().enumerate() {
                for i in 0..3 {
                    let mid = 0.5 * (m.nodes[e[a]][i] + m.nodes[e[b]][i]);
                    assert!((m.nodes[e[4 + j]][i] - mid).abs() < 1e-15);
                }
            }
        }
        assert!(faces.values().all(|&c| c <= 2));
        let boundary_area: f64 = faces
            .iter()
            .filter(|(_, &c)| c == 1)
            .map(|(k, _)| {
                let p = k.map(|v| m.nodes[v]);
                let c = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                0.5 * dot(c, c).sqrt()
            })
            .sum();
        assert!(
            (boundary_area - (2.0 + 4.0 * t)).abs() < 1e-12,
            "{boundary_area}"
        );
        // corner numbering and through-thickness coordinates
        assert_eq!(m.nodes[m.corner(0, layers)], [0.0, 0.0, 0.5 * t]);
        assert!(m.quality.min_dihedral_deg > 10.0);
    }

    /// Across a kink the miter offset keeps the thickness on both faces.
    #[test]
    fn miter_keeps_thickness_at_a_kink() {
        // two triangles folded by 60 degrees about the y axis
        let (c, s) = (60f64.to_radians().cos(), 60f64.to_radians().sin());
        let mesh = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [-1.0, 0.5, 0.0],
                [c, 0.5, s],
            ],
            vec![[0, 1, 2], [1, 0, 3]],
        );
        let m = extrude_shell(&mesh, 0.2, 2).unwrap();
        let top = m.nodes[m.corner(0, 2)];
        // distance of the offset point from both face planes is t/2
        for tri in &mesh.triangles {
            let p = tri.map(|v| mesh.nodes[v]);
            let n = unit(cross(sub(p[1], p[0]), sub(p[2], p[0])));
            assert!((dot(sub(top, p[0]), n) - 0.1).abs() < 1e-12);
        }
        assert!(extrude_shell(&mesh, -1.0, 2).is_err());
        assert!(extrude_shell(&mesh, 0.2, 0).is_err());
    }
}
