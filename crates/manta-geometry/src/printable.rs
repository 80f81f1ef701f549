//! A design as a printable solid: every part of its mid-surface (the sheet with its dome caps,
//! each chamber cap) thickened through `t` into a closed, outward-oriented triangle shell.
//!
//! Per part: the top face is the mid-surface offset by `+t/2` along the miter-corrected
//! offset directions of [`crate::extrude_shell`] (angle-weighted vertex normals scaled so
//! that both faces of a kink keep the thickness), the bottom face by `-t/2` with the
//! orientation reversed, and each boundary edge `a -> b` of the part (oriented as in its
//! triangle) closes the gap with the wall `(a-, b-, b+)`, `(a-, b+, a+)`, whose normal
//! `(b - a) x n` points away from the part. Every edge of a shell is then shared by exactly
//! two of its triangles. The shells of the chambers stand on the sheet's shell along the
//! chamber circles and overlap it there by about `t x t/2` per unit length: a slicer unites
//! them (the file is one multi-body solid).

use manta_mesh::vec3::{cross, dot, sub};
use manta_mesh::{Topology, TriMesh};

use crate::solid_mesh::offset_directions;
use crate::{DesignError, DesignMesh};

/// One closed shell: its triangles (corner positions, counter-clockwise seen from outside).
pub type Shell = Vec<[[f64; 3]; 3]>;

/// The part's triangles on its own nodes (unreferenced nodes dropped).
fn compact(mesh: &DesignMesh, part: usize) -> TriMesh {
    let mut index = vec![usize::MAX; mesh.mesh.nodes.len()];
    let mut nodes = Vec::new();
    let mut triangles = Vec::new();
    for (t, tri) in mesh.mesh.triangles.iter().enumerate() {
        if mesh.part[t] != part {
            continue;
        }
        triangles.push(tri.map(|v| {
            if index[v] == usize::MAX {
                index[v] = nodes.len();
                nodes.push(mesh.mesh.nodes[v]);
            }
            index[v]
        }));
    }
    TriMesh { nodes, triangles }
}

/// The closed shell of one part mesh thickened through `thickness`.
fn thicken(part: &TriMesh, thickness: f64) -> Result<Shell, DesignError> {
    let dirs = offset_directions(part)?;
    let at = |v: usize, side: f64| {
        let (n, miter) = dirs[v];
        let p = part.nodes[v];
        let s = side * 0.5 * thickness * miter;
        [p[0] + s * n[0], p[1] + s * n[1], p[2] + s * n[2]]
    };
    let mut shell = Vec::with_capacity(2 * part.triangles.len());
    for t in &part.triangles {
        shell.push(t.map(|v| at(v, 1.0)));
        shell.push([at(t[0], -1.0), at(t[2], -1.0), at(t[1], -1.0)]);
    }
    let topo = Topology::new(part).map_err(|e| DesignError::Assembly(format!("{e}")))?;
    for e in topo.boundary_edges() {
        let [Some(t), None] = topo.edge_triangles[e] else {
            continue;
        };
        let tri = part.triangles[t];
        let k = topo.triangle_edges[t]
            .iter()
            .position(|&x| x == e)
            .expect("edge of its triangle");
        // edge k is opposite vertex k and runs counter-clockwise from tri[k+1] to tri[k+2]
        let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
        shell.push([at(a, -1.0), at(b, -1.0), at(b, 1.0)]);
        shell.push([at(a, -1.0), at(b, 1.0), at(a, 1.0)]);
    }
    Ok(shell)
}

/// Every part of the design mesh as a closed shell of thickness `thickness` (mm).
pub fn printable_shells(mesh: &DesignMesh, thickness: f64) -> Result<Vec<Shell>, DesignError> {
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(DesignError::invalid(
            "thickness",
            thickness,
            "a finite value > 0 mm",
        ));
    }
    (0..mesh.num_parts())
        .filter(|&p| mesh.part.contains(&p))
        .map(|p| thicken(&compact(mesh, p), thickness))
        .collect()
}

/// Volume enclosed by a closed, outward-oriented shell (divergence theorem, mm^3).
pub fn enclosed_volume(shell: &Shell) -> f64 {
    shell
        .iter()
        .map(|[a, b, c]| dot(*a, cross(*b, *c)))
        .sum::<f64>()
        / 6.0
}

/// Edges of a shell used by other than exactly two of its triangles, counted over corner
/// positions (0 for a closed shell).
pub fn open_edges(shell: &Shell) -> usize {
    use std::collections::HashMap;
    let key = |p: [f64; 3]| p.map(f64::to_bits);
    let mut uses: HashMap<([u64; 3], [u64; 3]), usize> = HashMap::new();
    for tri in shell {
        for k in 0..3 {
            let (a, b) = (key(tri[k]), key(tri[(k + 1) % 3]));
            *uses.entry(if a < b { (a, b) } else { (b, a) }).or_default() += 1;
        }
    }
    uses.values().filter(|&&n| n != 2).count()
}

/// Area of a triangle mesh's triangles of `part` (mm^2).
pub fn part_area(mesh: &DesignMesh, part: usize) -> f64 {
    mesh.mesh
        .triangles
        .iter()
        .zip(&mesh.part)
        .filter(|(_, &p)| p == part)
        .map(|(t, _)| {
            let p = t.map(|v| mesh.mesh.nodes[v]);
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            0.5 * dot(n, n).sqrt()
        })
        .sum()
}
