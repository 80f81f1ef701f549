//! Reference-configuration data of the Kirchhoff–Love triangles: local frames, shape-function
//! gradients and the conormal-derivative stencils of every edge.
//!
//! Interior edge `(a, b)` between triangles `T0` and `T1`: a quadratic
//! `phi(s, n) = c0 + c1 s + c2 n + c3 s^2 + c4 s n + c5 n^2` is fitted by least squares, in the
//! edge's mean tangent plane (origin at the mid-point, `n` pointing from `T0` into `T1`), to the
//! nodes of `T0`, `T1` and the four triangles across their other edges. The conormal derivative `d_nu = c2` is linear in the
//! nodal positions, exact for quadratic fields on any mesh, and the same vector for both triangles
//! (with opposite sign), which makes the element curvatures telescope. Where the fit is
//! ill-conditioned the average of the two linear-triangle gradients (the classical BST/EBST
//! choice) is used and counted.
//!
//! Boundary edge: on free or hinged edges the conormal derivative is an independent variable
//! eliminated from the element energy ([`KlTriangle::condense_free_edges`]), which imposes the
//! natural condition (no moment across the edge) exactly. Taking the element's own `F nu`
//! instead, a slope of the linear interpolation, is an O(h) perturbation of the boundary
//! condition: simply supported plates then converged at O(h) (structured) or erratically
//! (unstructured), see `tests/plate_convergence.rs`. Clamped edges project it on the fixed reference conormal
//! `u` of the surface, symmetry edges on the plane normal: `d_nu = u (u . F nu)`, so the deformed
//! surface keeps its tangent plane (clamped) or meets the plane at a right angle (symmetry).
//!
//! Creases: with smooth-region ids per triangle, an interior edge between two regions is a
//! fold. No fit reaches across it: each side takes a one-sided quadratic fit of its own
//! conormal derivative (the element's own `F nu` if that fit is ill-conditioned), and the fold
//! angle is held by a [`Crease`] penalty built from the same two one-sided derivatives.

use manta_mesh::{Topology, TriMesh};

use crate::crease::Crease;
use crate::kl_triangle::{EdgeStencil, KlTriangle};
use crate::material::Material;
use crate::ModelError;
use manta_mesh::vec3::{cross, dot, scale, sub};

/// Rotational condition of a boundary edge (position constraints are separate DOF constraints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeCondition {
    /// Free or hinged (simply supported): no moment across the edge.
    Free,
    /// Tangent plane of the reference surface kept along the edge.
    Clamped,
    /// Mirror plane with the given unit normal through the edge.
    Symmetry { normal: [f64; 3] },
}

/// Counts of how the edge stencils were built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StencilStats {
    pub quadratic_fits: usize,
    pub fallback_averages: usize,
    pub boundary_edges: usize,
    pub max_element_nodes: usize,
    /// Crease edges (folds between smooth regions).
    pub crease_edges: usize,
    /// One-sided crease fits that fell back to the element's own conormal derivative.
    pub crease_fallbacks: usize,
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    scale(a, 1.0 / dot(a, a).sqrt())
}

/// Frame and linear shape functions of one reference triangle.
#[derive(Clone, Copy, Debug)]
pub struct TriangleFrame {
    pub e1: [f64; 3],
    pub e2: [f64; 3],
    pub normal: [f64; 3],
    pub area: f64,
    /// 2D vertex coordinates in the frame.
    pub p: [[f64; 2]; 3],
    pub grad_n: [[f64; 2]; 3],
}

impl TriangleFrame {
    pub fn new(x: [[f64; 3]; 3]) -> Result<Self, ModelError> {
        let z = cross(sub(x[1], x[0]), sub(x[2], x[0]));
        let twice_area = dot(z, z).sqrt();
        let edge = sub(x[1], x[0]);
        if !(twice_area.is_finite() && twice_area > 1e-14 * dot(edge, edge)) {
            return Err(ModelError::Mesh(
                "degenerate triangle in the reference mesh".into(),
            ));
        }
        let normal = scale(z, 1.0 / twice_area);
        let e1 = normalize(edge);
        let e2 = cross(normal, e1);
        let mut p = [[0.0; 2]; 3];
        for k in 0..3 {
            let d = sub(x[k], x[0]);
            p[k] = [dot(d, e1), dot(d, e2)];
        }
        let a2 =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        let mut grad_n = [[0.0; 2]; 3];
        for i in 0..3 {
            let j = (i + 1) % 3;
            let k = (i + 2) % 3;
            grad_n[i] = [(p[j][1] - p[k][1]) / a2, (p[k][0] - p[j][0]) / a2];
        }
        Ok(TriangleFrame {
            e1,
            e2,
            normal,
            area: 0.5 * twice_area,
            p,
            grad_n,
        })
    }

    /// Edge `i` (opposite vertex `i`): local end points, length, 2D unit tangent and outward conormal.
    pub fn edge(&self, i: usize) -> (usize, usize, f64, [f64; 2], [f64; 2]) {
        let a = (i + 1) % 3;
        let b = (i + 2) % 3;
        let d = [self.p[b][0] - self.p[a][0], self.p[b][1] - self.p[a][1]];
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let t = [d[0] / l, d[1] / l];
        (a, b, l, t, [t[1], -t[0]])
    }

    /// Weights of the element's own conormal derivative `F nu = sum_k (grad N_k . nu) x_k`.
    pub fn conormal_weights(&self, nu: [f64; 2]) -> [f64; 3] {
        let mut w = [0.0; 3];
        for k in 0..3 {
            w[k] = self.grad_n[k][0] * nu[0] + self.grad_n[k][1] * nu[1];
        }
        w
    }

    /// 3D direction of a 2D frame vector.
    pub fn to_3d(&self, v: [f64; 2]) -> [f64; 3] {
        [
            self.e1[0] * v[0] + self.e2[0] * v[1],
            self.e1[1] * v[0] + self.e2[1] * v[1],
            self.e1[2] * v[0] + self.e2[2] * v[1],
        ]
    }
}

/// Least-squares weights of the derivative along `n_axis` at `origin` of a quadratic fitted to
/// `points` (in the plane spanned by `s_axis`, `n_axis`). `None` when ill-conditioned.
fn quadratic_derivative_weights(
    points: &[[f64; 3]],
    origin: [f64; 3],
    s_axis: [f64; 3],
    n_axis: [f64; 3],
    length: f64,
) -> Option<Vec<f64>> {
    if points.len() < 6 {
        return None;
    }
    let rows: Vec<[f64; 6]> = points
        .iter()
        .map(|&x| {
            let d = sub(x, origin);
            let s = dot(d, s_axis) / length;
            let n = dot(d, n_axis) / length;
            [1.0, s, n, s * s, s * n, n * n]
        })
        .collect();
    let mut ata = [[0.0; 6]; 6];
    for r in &rows {
        for i in 0..6 {
            for j in 0..6 {
                ata[i][j] += r[i] * r[j];
            }
        }
    }
    // Cholesky with a conditioning guard.
    let max_diag = (0..6).map(|i| ata[i][i]).fold(0.0_f64, f64::max);
    let mut l = [[0.0; 6]; 6];
    for j in 0..6 {
        let mut d = ata[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d <= 1e-10 * max_diag {
            return None;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..6 {
            let mut v = ata[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / l[j][j];
        }
    }
    // y = (A^T A)^{-1} e_2
    let mut y = [0.0; 6];
    y[2] = 1.0;
    for i in 0..6 {
        let mut v = y[i];
        for k in 0..i {
            v -= l[i][k] * y[k];
        }
        y[i] = v / l[i][i];
    }
    for i in (0..6).rev() {
        let mut v = y[i];
        for k in i + 1..6 {
            v -= l[k][i] * y[k];
        }
        y[i] = v / l[i][i];
    }
    Some(
        rows.iter()
            .map(|r| (0..6).map(|i| r[i] * y[i]).sum::<f64>() / length)
            .collect(),
    )
}

/// Fitting stencil of an interior edge: the two triangles of the edge and the triangles across
/// their other four edges (8 nodes in the interior; nodes within one edge of the edge's end
/// points). Falls back to [`edge_neighbourhood`] when fewer than 7 nodes are found.
fn edge_diamond(
    mesh: &TriMesh,
    topo: &Topology,
    edge: usize,
    same: &dyn Fn(usize) -> bool,
) -> Vec<usize> {
    let mut nodes: Vec<usize> = Vec::with_capacity(8);
    for t in topo.edge_triangles[edge].iter().flatten() {
        nodes.extend(mesh.triangles[*t]);
        for k in 0..3 {
            if topo.triangle_edges[*t][k] == edge {
                continue;
            }
            if let Some(nb) = topo.triangle_neighbors[*t][k] {
                if same(nb) {
                    nodes.extend(mesh.triangles[nb]);
                }
            }
        }
    }
    nodes.sort_unstable();
    nodes.dedup();
    if nodes.len() < 7 {
        let [a, b] = topo.edges[edge];
        return edge_neighbourhood(mesh, topo, a, b, same);
    }
    nodes
}

/// Nodes of the triangles accepted by `same` that touch either node of the edge, sorted.
fn edge_neighbourhood(
    mesh: &TriMesh,
    topo: &Topology,
    a: usize,
    b: usize,
    same: &dyn Fn(usize) -> bool,
) -> Vec<usize> {
    let mut nodes: Vec<usize> = topo.node_triangles[a]
        .iter()
        .chain(topo.node_triangles[b].iter())
        .filter(|&&t| same(t))
        .flat_map(|&t| mesh.triangles[t])
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

/// Conormal-derivative weights of every interior edge, oriented from `edge_triangles[0]` into
/// `edge_triangles[1]`; `None` for boundary edges.
fn interior_edge_weights(
    mesh: &TriMesh,
    topo: &Topology,
    frames: &[TriangleFrame],
    region: &dyn Fn(usize) -> usize,
    stats: &mut StencilStats,
) -> Vec<Option<Vec<(usize, f64)>>> {
    let mut out = Vec::with_capacity(topo.edges.len());
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let [Some(t0), Some(t1)] = topo.edge_triangles[e] else {
            out.push(None);
            continue;
        };
        if region(t0) != region(t1) {
            // a crease: one-sided fits, built per element
            out.push(None);
            continue;
        }
        let r0 = region(t0);
        let same = |t: usize| region(t) == r0;
        let xa = mesh.nodes[a];
        let xb = mesh.nodes[b];
        let origin = scale([xa[0] + xb[0], xa[1] + xb[1], xa[2] + xb[2]], 0.5);
        let length = dot(sub(xb, xa), sub(xb, xa)).sqrt();
        let s_axis = normalize(sub(xb, xa));
        let mean_normal = normalize([
            frames[t0].normal[0] + frames[t1].normal[0],
            frames[t0].normal[1] + frames[t1].normal[1],
            frames[t0].normal[2] + frames[t1].normal[2],
        ]);
        let mut n_axis = normalize(cross(mean_normal, s_axis));
        let c1 = centroid(mesh, t1);
        if dot(sub(c1, origin), n_axis) < 0.0 {
            n_axis = scale(n_axis, -1.0);
        }
        let nodes = edge_diamond(mesh, topo, e, &same);
        let points: Vec<[f64; 3]> = nodes.iter().map(|&n| mesh.nodes[n]).collect();
        match quadratic_derivative_weights(&points, origin, s_axis, n_axis, length) {
            Some(w) => {
                stats.quadratic_fits += 1;
                out.push(Some(nodes.into_iter().zip(w).collect()));
            }
            None => {
                stats.fallback_averages += 1;
                // 1/2 (F0 nu0 - F1 nu1): nu0 points into T1, nu1 into T0.
                let mut w: Vec<(usize, f64)> = Vec::new();
                for (t, sign) in [(t0, 0.5), (t1, -0.5)] {
                    let k = topo.triangle_edges[t]
                        .iter()
                        .position(|&x| x == e)
                        .expect("edge of its triangle");
                    let (_, _, _, _, nu) = frames[t].edge(k);
                    let cw = frames[t].conormal_weights(nu);
                    for v in 0..3 {
                        w.push((mesh.triangles[t][v], sign * cw[v]));
                    }
                }
                out.push(Some(w));
            }
        }
    }
    out
}

fn centroid(mesh: &TriMesh, t: usize) -> [f64; 3] {
    let [a, b, c] = mesh.triangles[t];
    let (xa, xb, xc) = (mesh.nodes[a], mesh.nodes[b], mesh.nodes[c]);
    [
        (xa[0] + xb[0] + xc[0]) / 3.0,
        (xa[1] + xb[1] + xc[1]) / 3.0,
        (xa[2] + xb[2] + xc[2]) / 3.0,
    ]
}

/// Reference conormal of the smooth surface at a boundary edge (unit, orthogonal to the edge),
/// from a one-sided quadratic fit; the element's own conormal when the fit is ill-conditioned.
fn boundary_conormal(
    mesh: &TriMesh,
    topo: &Topology,
    frame: &TriangleFrame,
    a: usize,
    b: usize,
    nu: [f64; 2],
    same: &dyn Fn(usize) -> bool,
) -> [f64; 3] {
    let xa = mesh.nodes[a];
    let xb = mesh.nodes[b];
    let origin = scale([xa[0] + xb[0], xa[1] + xb[1], xa[2] + xb[2]], 0.5);
    let length = dot(sub(xb, xa), sub(xb, xa)).sqrt();
    let s_axis = normalize(sub(xb, xa));
    let n_axis = frame.to_3d(nu);
    let nodes = edge_neighbourhood(mesh, topo, a, b, same);
    let points: Vec<[f64; 3]> = nodes.iter().map(|&n| mesh.nodes[n]).collect();
    let fitted = quadratic_derivative_weights(&points, origin, s_axis, n_axis, length).map(|w| {
        let mut d = [0.0; 3];
        for (p, wk) in points.iter().zip(w) {
            for i in 0..3 {
                d[i] += wk * p[i];
            }
        }
        let along = dot(d, s_axis);
        sub(d, scale(s_axis, along))
    });
    match fitted {
        Some(d) if dot(d, d) > 0.25 && dot(d, n_axis) > 0.5 => normalize(d),
        _ => n_axis,
    }
}

/// One-sided conormal-derivative weights (global nodes) of triangle `t`'s edge `(a, b)` along
/// its outward conormal, fitted to the nodes of the triangles accepted by `same` around the
/// edge; `None` when that fit is ill-conditioned.
fn one_sided_weights(
    mesh: &TriMesh,
    topo: &Topology,
    frame: &TriangleFrame,
    (a, b): (usize, usize),
    nu: [f64; 2],
    same: &dyn Fn(usize) -> bool,
) -> Option<Vec<(usize, f64)>> {
    let xa = mesh.nodes[a];
    let xb = mesh.nodes[b];
    let origin = scale([xa[0] + xb[0], xa[1] + xb[1], xa[2] + xb[2]], 0.5);
    let length = dot(sub(xb, xa), sub(xb, xa)).sqrt();
    let s_axis = normalize(sub(xb, xa));
    let n_axis = frame.to_3d(nu);
    // Two rings of triangles on this side: one ring alone spans a single row of nodes
    // behind the edge, too few to fit the quadratic term across it.
    let ring = edge_neighbourhood(mesh, topo, a, b, same);
    let mut nodes: Vec<usize> = ring
        .iter()
        .flat_map(|&n| topo.node_triangles[n].iter())
        .filter(|&&t| same(t))
        .flat_map(|&t| mesh.triangles[t])
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    let points: Vec<[f64; 3]> = nodes.iter().map(|&n| mesh.nodes[n]).collect();
    let w = quadratic_derivative_weights(&points, origin, s_axis, n_axis, length)?;
    Some(nodes.into_iter().zip(w).collect())
}

/// Builds the element data for a mesh. `edge_condition(edge)` is asked for boundary edges only.
/// One smooth region (no creases); see [`build_elements_with_creases`].
pub fn build_elements(
    mesh: &TriMesh,
    topo: &Topology,
    thickness: &[f64],
    material: &[Material],
    edge_condition: &dyn Fn(usize) -> EdgeCondition,
) -> Result<(Vec<KlTriangle>, StencilStats), ModelError> {
    let (elements, _, stats) =
        build_elements_with_creases(mesh, topo, thickness, material, edge_condition, None, 0.0)?;
    Ok((elements, stats))
}

/// Builds the element data and the creases of a mesh. `region[t]` is the smooth-region id of
/// triangle `t` (`None`: one region); interior edges between regions are rigid folds held by
/// [`Crease`] penalties with factor `crease_penalty` (`beta`).
pub fn build_elements_with_creases(
    mesh: &TriMesh,
    topo: &Topology,
    thickness: &[f64],
    material: &[Material],
    edge_condition: &dyn Fn(usize) -> EdgeCondition,
    region: Option<&[usize]>,
    crease_penalty: f64,
) -> Result<(Vec<KlTriangle>, Vec<Crease>, StencilStats), ModelError> {
    let nt = mesh.triangles.len();
    check_section_data(nt, thickness, material, region)?;
    let region_of = |t: usize| region.map_or(0, |r| r[t]);
    let mut stats = StencilStats::default();
    let frames: Vec<TriangleFrame> = mesh
        .triangles
        .iter()
        .map(|t| TriangleFrame::new([mesh.nodes[t[0]], mesh.nodes[t[1]], mesh.nodes[t[2]]]))
        .collect::<Result<_, _>>()?;
    let interior = interior_edge_weights(mesh, topo, &frames, &region_of, &mut stats);
    let mut builder = ElementBuilder {
        mesh,
        topo,
        frames: &frames,
        interior: &interior,
        thickness,
        material,
        edge_condition,
        region,
        stats,
        crease_sides: CreaseSides::new(),
    };
    let mut elements = Vec::with_capacity(nt);
    for e in 0..nt {
        elements.push(builder.element(e)?);
    }
    let crease_sides = std::mem::take(&mut builder.crease_sides);
    let mut creases = Vec::with_capacity(crease_sides.len());
    for (edge, [w0, w1]) in crease_sides {
        creases.push(builder.crease(edge, &w0, &w1, crease_penalty)?);
    }
    Ok((elements, creases, builder.stats))
}

/// Checks that there is one region id (if any), one thickness and one material per triangle.
fn check_section_data(
    nt: usize,
    thickness: &[f64],
    material: &[Material],
    region: Option<&[usize]>,
) -> Result<(), ModelError> {
    if let Some(r) = region {
        if r.len() != nt {
            return Err(ModelError::Mesh(format!(
                "{} region ids given, mesh has {nt} triangles",
                r.len()
            )));
        }
    }
    if thickness.len() != nt || material.len() != nt {
        return Err(ModelError::Mesh(format!(
            "section data for {} / {} elements given, mesh has {nt}",
            thickness.len(),
            material.len()
        )));
    }
    Ok(())
}

/// Per crease edge: the one-sided weights (global nodes) of
/// `(edge_triangles[0], edge_triangles[1])`.
type CreaseSides = std::collections::BTreeMap<usize, [Vec<(usize, f64)>; 2]>;

/// Conormal-derivative weights (global nodes) of an edge and the unit vector it is projected
/// on, if any.
type WeightsAndProjector = (Vec<(usize, f64)>, Option<[f64; 3]>);

/// Reference data shared by the elements and creases of one mesh while they are built, with
/// the counts and crease sides collected on the way.
struct ElementBuilder<'a> {
    mesh: &'a TriMesh,
    topo: &'a Topology,
    frames: &'a [TriangleFrame],
    /// Two-sided weights per interior edge (`None`: boundary or crease edge).
    interior: &'a [Option<Vec<(usize, f64)>>],
    thickness: &'a [f64],
    material: &'a [Material],
    edge_condition: &'a dyn Fn(usize) -> EdgeCondition,
    region: Option<&'a [usize]>,
    stats: StencilStats,
    crease_sides: CreaseSides,
}

impl ElementBuilder<'_> {
    /// Smooth-region id of triangle `t`.
    fn region_of(&self, t: usize) -> usize {
        self.region.map_or(0, |r| r[t])
    }

    /// The Kirchhoff–Love element of triangle `e`: its three edge stencils in local node
    /// numbers, free-edge derivatives condensed, and the reference second fundamental form.
    fn element(&mut self, e: usize) -> Result<KlTriangle, ModelError> {
        let mesh = self.mesh;
        let tri = &mesh.triangles[e];
        let frame = &self.frames[e];
        // Stencils with global node numbers first, then localised.
        let mut global: Vec<EdgeStencil> = Vec::with_capacity(3);
        let mut free_betas: Vec<[f64; 3]> = Vec::new();
        for i in 0..3 {
            global.push(self.edge_stencil(e, i, &mut free_betas)?);
        }
        let (nodes, edges) = localise_stencils(tri, global);
        self.stats.max_element_nodes = self.stats.max_element_nodes.max(nodes.len());
        let mut element = KlTriangle::new(
            nodes,
            frame.grad_n,
            frame.area,
            self.thickness[e],
            self.material[e],
            [edges[0].clone(), edges[1].clone(), edges[2].clone()],
        );
        element.condense_free_edges(&free_betas);
        let x_ref: Vec<[f64; 3]> = element.nodes.iter().map(|&n| mesh.nodes[n]).collect();
        element.b_ref = element.second_form(&x_ref)?;
        Ok(element)
    }

    /// Stencil (global node numbers) of edge `i` of triangle `e`: the membrane and bending
    /// edge factors `alpha = (t_x nu_x, t_y nu_y, t_x nu_y + t_y nu_x) / A` and
    /// `beta = l (nu_x^2, nu_y^2, 2 nu_x nu_y) / A`, and the conormal-derivative weights of an
    /// interior, crease or boundary edge. A free edge's `beta` goes to `free_betas`.
    fn edge_stencil(
        &mut self,
        e: usize,
        i: usize,
        free_betas: &mut Vec<[f64; 3]>,
    ) -> Result<EdgeStencil, ModelError> {
        let topo = self.topo;
        let frame = &self.frames[e];
        let (a, b, l, t, nu) = frame.edge(i);
        let alpha = [
            t[0] * nu[0] / frame.area,
            t[1] * nu[1] / frame.area,
            (t[0] * nu[1] + t[1] * nu[0]) / frame.area,
        ];
        let beta = [
            l * nu[0] * nu[0] / frame.area,
            l * nu[1] * nu[1] / frame.area,
            2.0 * l * nu[0] * nu[1] / frame.area,
        ];
        let edge = topo.triangle_edges[e][i];
        let (weights, projector) = match &self.interior[edge] {
            Some(w) => {
                let sign = if topo.edge_triangles[edge][0] == Some(e) {
                    1.0
                } else {
                    -1.0
                };
                (w.iter().map(|&(n, wk)| (n, sign * wk)).collect(), None)
            }
            None if topo.edge_triangles[edge][1].is_some() => {
                (self.crease_edge_weights(e, edge, (a, b), nu), None)
            }
            None => self.boundary_edge_weights(e, edge, (a, b), nu, beta, free_betas)?,
        };
        Ok(EdgeStencil {
            a,
            b,
            alpha,
            beta,
            weights,
            projector,
        })
    }

    /// One-sided conormal-derivative weights of crease `edge` on triangle `e`'s side (local
    /// vertices `(a, b)`, conormal `nu`), the element's own `F nu` if that fit is
    /// ill-conditioned; recorded as that side of the crease.
    fn crease_edge_weights(
        &mut self,
        e: usize,
        edge: usize,
        (a, b): (usize, usize),
        nu: [f64; 2],
    ) -> Vec<(usize, f64)> {
        let (mesh, topo) = (self.mesh, self.topo);
        let tri = &mesh.triangles[e];
        let frame = &self.frames[e];
        let re = self.region_of(e);
        let same = |t: usize| self.region_of(t) == re;
        let w = match one_sided_weights(mesh, topo, frame, (tri[a], tri[b]), nu, &same) {
            Some(w) => w,
            None => {
                self.stats.crease_fallbacks += 1;
                let cw = frame.conormal_weights(nu);
                (0..3).map(|v| (tri[v], cw[v])).collect()
            }
        };
        let side = usize::from(topo.edge_triangles[edge][0] != Some(e));
        self.crease_sides.entry(edge).or_default()[side] = w.clone();
        w
    }

    /// Weights and projector of boundary `edge` of triangle `e` by its [`EdgeCondition`]: a
    /// free edge has no weights (its derivative is condensed, `beta` pushed to `free_betas`);
    /// otherwise the element's own `F nu`, projected on the reference surface conormal
    /// (clamped) or on the unit plane normal (symmetry).
    fn boundary_edge_weights(
        &mut self,
        e: usize,
        edge: usize,
        (a, b): (usize, usize),
        nu: [f64; 2],
        beta: [f64; 3],
        free_betas: &mut Vec<[f64; 3]>,
    ) -> Result<WeightsAndProjector, ModelError> {
        let (mesh, topo) = (self.mesh, self.topo);
        let tri = &mesh.triangles[e];
        let frame = &self.frames[e];
        self.stats.boundary_edges += 1;
        let condition = (self.edge_condition)(edge);
        let w: Vec<(usize, f64)> = if condition == EdgeCondition::Free {
            // the edge's conormal derivative is eliminated (natural condition)
            free_betas.push(beta);
            Vec::new()
        } else {
            let cw = frame.conormal_weights(nu);
            (0..3).map(|v| (tri[v], cw[v])).collect()
        };
        let re = self.region_of(e);
        let same = |t: usize| self.region_of(t) == re;
        let projector = match condition {
            EdgeCondition::Free => None,
            EdgeCondition::Clamped => Some(boundary_conormal(
                mesh, topo, frame, tri[a], tri[b], nu, &same,
            )),
            EdgeCondition::Symmetry { normal } => {
                let len = dot(normal, normal).sqrt();
                if !(len.is_finite() && len > 0.0) {
                    return Err(ModelError::invalid(
                        "symmetry normal",
                        len,
                        "a non-zero vector",
                    ));
                }
                Some(scale(normal, 1.0 / len))
            }
        };
        Ok((w, projector))
    }

    /// The crease penalty of interior `edge` from its two one-sided weight lists `w0`, `w1`
    /// (global nodes), in the crease's local node numbers (edge end points first).
    fn crease(
        &mut self,
        edge: usize,
        w0: &[(usize, f64)],
        w1: &[(usize, f64)],
        crease_penalty: f64,
    ) -> Result<Crease, ModelError> {
        let mesh = self.mesh;
        let [a, b] = self.topo.edges[edge];
        let mut nodes = vec![a, b];
        let mut others: Vec<usize> = w0
            .iter()
            .chain(w1)
            .map(|&(n, _)| n)
            .filter(|&n| n != a && n != b)
            .collect();
        others.sort_unstable();
        others.dedup();
        nodes.extend(others);
        let local = |n: usize| nodes.iter().position(|&m| m == n).expect("crease node");
        let side0: Vec<(usize, f64)> = w0.iter().map(|&(n, w)| (local(n), w)).collect();
        let side1: Vec<(usize, f64)> = w1.iter().map(|&(n, w)| (local(n), w)).collect();
        let stiffness = self.crease_stiffness(edge, crease_penalty);
        let x_ref: Vec<[f64; 3]> = nodes.iter().map(|&n| mesh.nodes[n]).collect();
        let crease =
            Crease::new(nodes.clone(), side0, side1, stiffness, &x_ref).ok_or_else(|| {
                ModelError::Mesh(format!("degenerate crease stencil at edge ({a}, {b})"))
            })?;
        self.stats.crease_edges += 1;
        self.stats.max_element_nodes = self.stats.max_element_nodes.max(crease.nodes.len());
        Ok(crease)
    }

    /// Rotational stiffness `K = k L` of crease `edge` (length `L`), with `k = beta D / l`,
    /// `D = t^3 / 12 (lambda_s + 2 mu)` averaged over the two sides and `l` the mean height of
    /// the two triangles over the edge.
    fn crease_stiffness(&self, edge: usize, crease_penalty: f64) -> f64 {
        let mesh = self.mesh;
        let [a, b] = self.topo.edges[edge];
        let [Some(t0), Some(t1)] = self.topo.edge_triangles[edge] else {
            unreachable!("crease edges are interior edges")
        };
        let length = dot(
            sub(mesh.nodes[b], mesh.nodes[a]),
            sub(mesh.nodes[b], mesh.nodes[a]),
        )
        .sqrt();
        let mut d_mean = 0.0;
        let mut height = 0.0;
        for t in [t0, t1] {
            let (ls, mu) = self.material[t].plane_stress_lame();
            d_mean += 0.5 * self.thickness[t].powi(3) / 12.0 * (ls + 2.0 * mu);
            height += 0.5 * 2.0 * self.frames[t].area / length;
        }
        crease_penalty * d_mean / height * length
    }
}

/// Element node list of triangle `tri` (its vertices, then the other stencil nodes in
/// ascending order) and its edge stencils renumbered from global to those local nodes.
fn localise_stencils(tri: &[usize; 3], global: Vec<EdgeStencil>) -> (Vec<usize>, Vec<EdgeStencil>) {
    let mut nodes: Vec<usize> = tri.to_vec();
    let mut others: Vec<usize> = global
        .iter()
        .flat_map(|g| g.weights.iter().map(|&(n, _)| n))
        .filter(|n| !tri.contains(n))
        .collect();
    others.sort_unstable();
    others.dedup();
    nodes.extend(others);
    let local = |n: usize| {
        nodes
            .iter()
            .position(|&m| m == n)
            .expect("stencil node listed")
    };
    let edges: Vec<EdgeStencil> = global
        .into_iter()
        .map(|mut g| {
            g.weights = g.weights.iter().map(|&(n, wk)| (local(n), wk)).collect();
            g
        })
        .collect();
    (nodes, edges)
}
