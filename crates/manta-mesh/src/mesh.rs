pub(crate) use crate::vec3::{cross, dot, norm, sub};
use std::collections::HashMap;

/// Triangulated surface: node coordinates and triangles (counter-clockwise seen
/// from the side the normal points to).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Node coordinates (mm).
    pub nodes: Vec<[f64; 3]>,
    /// Triangles as node-index triples, counter-clockwise about the normal.
    pub triangles: Vec<[usize; 3]>,
}

/// Element-quality statistics of a [`TriMesh`] (angles in degrees, lengths in mesh units).
///
/// Edges shared by two triangles are counted once per triangle for the edge statistics.
/// For a mesh without triangles all angle/length fields are `NaN`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    /// Smallest interior angle over all triangles.
    pub min_angle_deg: f64,
    /// Mean over triangles of each triangle's smallest interior angle.
    pub mean_min_angle_deg: f64,
    /// Largest interior angle over all triangles.
    pub max_angle_deg: f64,
    /// Shortest triangle edge.
    pub min_edge: f64,
    /// Longest triangle edge.
    pub max_edge: f64,
    /// Mean triangle edge length (each triangle contributes its three edges).
    pub mean_edge: f64,
    /// Number of nodes of the mesh.
    pub num_nodes: usize,
    /// Number of triangles of the mesh.
    pub num_triangles: usize,
    /// Number of triangles whose smallest angle is below 20 degrees.
    pub num_min_angle_below_20: usize,
}

/// Interior angles (radians) of the triangle `p` at its three vertices.
pub(crate) fn triangle_angles(p: [[f64; 3]; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let e1 = sub(p[(k + 1) % 3], p[k]);
        let e2 = sub(p[(k + 2) % 3], p[k]);
        *o = norm(cross(e1, e2)).atan2(dot(e1, e2));
    }
    out
}

impl TriMesh {
    /// Creates a mesh from nodes and triangles (no validation; see [`crate::Topology::new`]).
    pub fn new(nodes: Vec<[f64; 3]>, triangles: Vec<[usize; 3]>) -> TriMesh {
        TriMesh { nodes, triangles }
    }

    /// Number of nodes.
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Returns a copy whose node `i` is moved to `f(nodes[i])`; connectivity unchanged.
    pub fn map(&self, f: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
        TriMesh {
            nodes: self.nodes.iter().map(|&p| f(p)).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Merges nodes closer than `tol` (Euclidean distance, e.g. along seams), drops
    /// nodes not referenced by any triangle and drops triangles that collapse
    /// (two equal nodes after merging) as well as triangles referencing non-existent nodes.
    ///
    /// Deterministic: nodes are processed in index order and each node is merged into
    /// the first earlier kept node within `tol`; surviving nodes keep their relative
    /// order and keep their own coordinates. `tol <= 0` (or NaN) merges only exactly
    /// equal coordinates.
    pub fn weld(&self, tol: f64) -> TriMesh {
        let n = self.nodes.len();
        let mut rep = vec![usize::MAX; n];
        if tol > 0.0 && tol.is_finite() {
            let cell = |x: f64| -> i64 {
                let c = (x / tol).floor();
                if c.is_finite() {
                    c.clamp(-9.0e18, 9.0e18) as i64
                } else {
                    0
                }
            };
            let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
            for i in 0..n {
                let p = self.nodes[i];
                let c = [cell(p[0]), cell(p[1]), cell(p[2])];
                let mut found = usize::MAX;
                'search: for dx in -1i64..=1 {
                    for dy in -1i64..=1 {
                        for dz in -1i64..=1 {
                            let key = [
                                c[0].saturating_add(dx),
                                c[1].saturating_add(dy),
                                c[2].saturating_add(dz),
                            ];
                            if let Some(list) = grid.get(&key) {
                                for &j in list {
                                    if j < found && norm(sub(self.nodes[j], p)) <= tol {
                                        found = j;
                                    }
                                }
                            }
                            if found == 0 {
                                break 'search;
                            }
                        }
                    }
                }
                if found == usize::MAX {
                    rep[i] = i;
                    grid.entry(c).or_default().push(i);
                } else {
                    rep[i] = found;
                }
            }
        } else {
            let mut seen: HashMap<[u64; 3], usize> = HashMap::new();
            for i in 0..n {
                let p = self.nodes[i];
                // Normalise -0.0 to 0.0 so that mirrored zero coordinates match.
                let key = [
                    (p[0] + 0.0).to_bits(),
                    (p[1] + 0.0).to_bits(),
                    (p[2] + 0.0).to_bits(),
                ];
                rep[i] = *seen.entry(key).or_insert(i);
            }
        }
        let mut tris = Vec::with_capacity(self.triangles.len());
        let mut used = vec![false; n];
        for t in &self.triangles {
            if t.iter().any(|&v| v >= n) {
                continue;
            }
            let r = [rep[t[0]], rep[t[1]], rep[t[2]]];
            if r[0] == r[1] || r[1] == r[2] || r[0] == r[2] {
                continue;
            }
            for &v in &r {
                used[v] = true;
            }
            tris.push(r);
        }
        let mut new_index = vec![usize::MAX; n];
        let mut nodes = Vec::new();
        for i in 0..n {
            if used[i] {
                new_index[i] = nodes.len();
                nodes.push(self.nodes[i]);
            }
        }
        for t in &mut tris {
            for v in t.iter_mut() {
                *v = new_index[*v];
            }
        }
        TriMesh {
            nodes,
            triangles: tris,
        }
    }

    /// Reverses the orientation of every triangle (swaps its 2nd and 3rd node).
    pub fn flip_orientation(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// Indices (ascending) of the nodes whose coordinates satisfy `pred`.
    pub fn nodes_where(&self, pred: impl Fn([f64; 3]) -> bool) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| pred(self.nodes[i]))
            .collect()
    }

    /// Index of the node closest (Euclidean) to `p`; ties go to the lowest index.
    /// Returns `usize::MAX` for a mesh without nodes (see [`Self::try_nearest_node`]).
    pub fn nearest_node(&self, p: [f64; 3]) -> usize {
        self.try_nearest_node(p).unwrap_or(usize::MAX)
    }

    /// Index of the node closest to `p`, `None` if the mesh has no nodes.
    pub fn try_nearest_node(&self, p: [f64; 3]) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, &q) in self.nodes.iter().enumerate() {
            let d = dot(sub(q, p), sub(q, p));
            match best {
                Some((_, bd)) if !(d < bd) => {}
                _ => best = Some((i, d)),
            }
        }
        best.map(|b| b.0)
    }

    /// Area of triangle `t` (half the norm of the edge cross product).
    ///
    /// # Panics
    /// If `t` or one of its node indices is out of range.
    pub fn triangle_area(&self, t: usize) -> f64 {
        let [a, b, c] = self.triangles[t];
        let (pa, pb, pc) = (self.nodes[a], self.nodes[b], self.nodes[c]);
        0.5 * norm(cross(sub(pb, pa), sub(pc, pa)))
    }

    /// Sum of all triangle areas.
    pub fn total_area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| self.triangle_area(t))
            .sum()
    }

    /// Signed enclosed volume `1/6 * sum x1 . (x2 x x3)` over triangles; positive for
    /// a closed surface with outward normals.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (self.nodes[t[0]], self.nodes[t[1]], self.nodes[t[2]]);
                dot(a, cross(b, c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Unit normal of triangle `t` (right-hand rule on its node order); zero vector
    /// for a degenerate triangle.
    ///
    /// # Panics
    /// If `t` or one of its node indices is out of range.
    pub fn triangle_normal(&self, t: usize) -> [f64; 3] {
        let [a, b, c] = self.triangles[t];
        let n = cross(
            sub(self.nodes[b], self.nodes[a]),
            sub(self.nodes[c], self.nodes[a]),
        );
        let l = norm(n);
        if l > 0.0 {
            [n[0] / l, n[1] / l, n[2] / l]
        } else {
            [0.0; 3]
        }
    }

    /// Angle and edge-length statistics, see [`MeshQuality`].
    ///
    /// # Panics
    /// If a triangle references a node index out of range.
    pub fn quality(&self) -> MeshQuality {
        let mut q = MeshQuality {
            min_angle_deg: f64::INFINITY,
            mean_min_angle_deg: 0.0,
            max_angle_deg: f64::NEG_INFINITY,
            min_edge: f64::INFINITY,
            max_edge: f64::NEG_INFINITY,
            mean_edge: 0.0,
            num_nodes: self.nodes.len(),
            num_triangles: self.triangles.len(),
            num_min_angle_below_20: 0,
        };
        if self.triangles.is_empty() {
            q.min_angle_deg = f64::NAN;
            q.mean_min_angle_deg = f64::NAN;
            q.max_angle_deg = f64::NAN;
            q.min_edge = f64::NAN;
            q.max_edge = f64::NAN;
            q.mean_edge = f64::NAN;
            return q;
        }
        let mut sum_min = 0.0;
        let mut sum_edge = 0.0;
        for t in &self.triangles {
            let p = [self.nodes[t[0]], self.nodes[t[1]], self.nodes[t[2]]];
            let ang = triangle_angles(p);
            let amin = ang[0].min(ang[1]).min(ang[2]).to_degrees();
            let amax = ang[0].max(ang[1]).max(ang[2]).to_degrees();
            q.min_angle_deg = q.min_angle_deg.min(amin);
            q.max_angle_deg = q.max_angle_deg.max(amax);
            sum_min += amin;
            if amin < 20.0 {
                q.num_min_angle_below_20 += 1;
            }
            for k in 0..3 {
                let l = norm(sub(p[(k + 1) % 3], p[k]));
                q.min_edge = q.min_edge.min(l);
                q.max_edge = q.max_edge.max(l);
                sum_edge += l;
            }
        }
        q.mean_min_angle_deg = sum_min / self.triangles.len() as f64;
        q.mean_edge = sum_edge / (3 * self.triangles.len()) as f64;
        q
    }
}
