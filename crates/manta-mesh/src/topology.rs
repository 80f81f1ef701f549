use crate::mesh::{cross, norm, sub};
use crate::{MeshError, TriMesh};

/// Edge-based adjacency of a (manifold, possibly bounded) triangle mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Topology {
    /// Node pairs `[a, b]` with `a < b`, sorted lexicographically.
    pub edges: Vec<[usize; 2]>,
    /// Triangles on each edge: `[0]` always `Some`; `[1]` is `None` on the boundary.
    /// For interior edges `[0]` is the lower triangle index.
    pub edge_triangles: Vec<[Option<usize>; 2]>,
    /// Edge `k` of triangle `t` is OPPOSITE vertex `k`: nodes `(t[(k+1)%3], t[(k+2)%3])`.
    pub triangle_edges: Vec<[usize; 3]>,
    /// Neighbouring triangle across edge `k` (`None` on the boundary).
    pub triangle_neighbors: Vec<[Option<usize>; 3]>,
    /// Triangles incident to each node, sorted.
    pub node_triangles: Vec<Vec<usize>>,
    /// 1-ring nodes of each node, sorted.
    pub node_neighbors: Vec<Vec<usize>>,
}

impl Topology {
    /// Builds the adjacency of `mesh`.
    ///
    /// # Errors
    /// * [`MeshError::NodeIndexOutOfRange`] for a bad node index,
    /// * [`MeshError::DegenerateTriangle`] for repeated nodes or area `<= 1e-14 * longest_edge^2`,
    /// * [`MeshError::NonManifoldEdge`] for an edge shared by more than two triangles,
    /// * [`MeshError::InconsistentOrientation`] when two neighbours traverse their shared edge in the same direction.
    pub fn new(mesh: &TriMesh) -> Result<Topology, MeshError> {
        let nn = mesh.nodes.len();
        let nt = mesh.triangles.len();
        for (ti, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                if v >= nn {
                    return Err(MeshError::NodeIndexOutOfRange {
                        triangle: ti,
                        node: v,
                        num_nodes: nn,
                    });
                }
            }
            let p = [mesh.nodes[t[0]], mesh.nodes[t[1]], mesh.nodes[t[2]]];
            let area = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
            let lmax = (0..3)
                .map(|k| norm(sub(p[(k + 1) % 3], p[k])))
                .fold(0.0f64, f64::max);
            let repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
            if repeated || !(area > 1e-14 * lmax * lmax) {
                return Err(MeshError::DegenerateTriangle {
                    triangle: ti,
                    nodes: *t,
                    area,
                });
            }
        }
        // Half-edges: (min, max, triangle, local k, forward?)
        let mut half: Vec<(usize, usize, usize, usize, bool)> = Vec::with_capacity(3 * nt);
        for (ti, t) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let u = t[(k + 1) % 3];
                let v = t[(k + 2) % 3];
                half.push((u.min(v), u.max(v), ti, k, u < v));
            }
        }
        half.sort_unstable();
        let mut edges = Vec::new();
        let mut edge_triangles = Vec::new();
        let mut triangle_edges = vec![[usize::MAX; 3]; nt];
        let mut triangle_neighbors = vec![[None; 3]; nt];
        let mut i = 0;
        while i < half.len() {
            let mut j = i;
            while j < half.len() && half[j].0 == half[i].0 && half[j].1 == half[i].1 {
                j += 1;
            }
            let (a, b) = (half[i].0, half[i].1);
            let group = &half[i..j];
            if group.len() > 2 {
                return Err(MeshError::NonManifoldEdge {
                    a,
                    b,
                    count: group.len(),
                    triangles: group.iter().map(|h| h.2).collect(),
                });
            }
            let e = edges.len();
            edges.push([a, b]);
            if group.len() == 2 {
                let (h0, h1) = (group[0], group[1]);
                if h0.4 == h1.4 {
                    return Err(MeshError::InconsistentOrientation {
                        a,
                        b,
                        t1: h0.2,
                        t2: h1.2,
                    });
                }
                edge_triangles.push([Some(h0.2), Some(h1.2)]);
                triangle_edges[h0.2][h0.3] = e;
                triangle_edges[h1.2][h1.3] = e;
                triangle_neighbors[h0.2][h0.3] = Some(h1.2);
                triangle_neighbors[h1.2][h1.3] = Some(h0.2);
            } else {
                edge_triangles.push([Some(group[0].2), None]);
                triangle_edges[group[0].2][group[0].3] = e;
            }
            i = j;
        }
        let mut node_triangles = vec![Vec::new(); nn];
        for (ti, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                node_triangles[v].push(ti);
            }
        }
        let mut node_neighbors = vec![Vec::new(); nn];
        for &[a, b] in &edges {
            node_neighbors[a].push(b);
            node_neighbors[b].push(a);
        }
        for l in node_neighbors.iter_mut() {
            l.sort_unstable();
        }
        Ok(Topology {
            edges,
            edge_triangles,
            triangle_edges,
            triangle_neighbors,
            node_triangles,
            node_neighbors,
        })
    }

    /// Indices (ascending) of edges with only one incident triangle.
    pub fn boundary_edges(&self) -> Vec<usize> {
        (0..self.edges.len())
            .filter(|&e| self.edge_triangles[e][1].is_none())
            .collect()
    }

    /// True if node `n` lies on a boundary edge (false for out-of-range `n`).
    pub fn is_boundary_node(&self, n: usize) -> bool {
        match self.node_triangles.get(n) {
            Some(tris) => tris.iter().any(|&t| {
                self.triangle_edges[t]
                    .iter()
                    .any(|&e| self.edge_triangles[e][1].is_none() && self.edges[e].contains(&n))
            }),
            None => false,
        }
    }

    /// Closed boundary loops as node sequences (first node not repeated at the end),
    /// each traversed with the mesh interior on the left (counter-clockwise for the
    /// outer boundary of a CCW planar mesh). Loops are ordered by their smallest
    /// boundary edge index and start at that edge.
    pub fn boundary_loops(&self) -> Vec<Vec<usize>> {
        let nn = self.node_triangles.len();
        // Directed boundary edges u -> v as traversed by their (only) triangle t:
        // edge k of t runs t[(k+1)%3] -> t[(k+2)%3]; edge (k+1)%3 of t contains
        // t[(k+2)%3] = v but not u, which identifies the direction.
        let mut out_edges: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nn];
        let mut starts = Vec::new();
        for e in self.boundary_edges() {
            let Some(t) = self.edge_triangles[e][0] else {
                continue;
            };
            let te = self.triangle_edges[t];
            let Some(k) = te.iter().position(|&x| x == e) else {
                continue;
            };
            let ek = self.edges[e];
            let e_next = self.edges[te[(k + 1) % 3]];
            let (u, v) = if e_next.contains(&ek[0]) {
                (ek[1], ek[0])
            } else {
                (ek[0], ek[1])
            };
            out_edges[u].push((e, v));
            starts.push((e, u));
        }
        let mut used = vec![false; self.edges.len()];
        let mut loops = Vec::new();
        for &(e0, u0) in &starts {
            if used[e0] {
                continue;
            }
            let mut lp = vec![u0];
            let mut cur_e = e0;
            let mut cur = u0;
            loop {
                used[cur_e] = true;
                let next = out_edges[cur]
                    .iter()
                    .find(|&&(e, _)| e == cur_e)
                    .map(|&(_, v)| v)
                    .unwrap_or(cur);
                cur = next;
                if cur == u0 {
                    break;
                }
                match out_edges[cur].iter().find(|&&(e, _)| !used[e]) {
                    Some(&(e, _)) => {
                        lp.push(cur);
                        cur_e = e;
                    }
                    None => break,
                }
            }
            loops.push(lp);
        }
        loops
    }
}
