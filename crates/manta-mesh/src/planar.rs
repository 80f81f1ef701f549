use crate::polygon::{orient, point_in_polygon, segments_intersect, signed_area};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, PositionInTriangulation,
    RefinementParameters, Triangulation,
};

use crate::{MeshError, TriMesh};

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Planar region to be meshed by [`mesh_planar`].
///
/// All loops are closed polylines given WITHOUT repeating the first point (a repeated
/// last point equal to the first is tolerated and dropped). Orientation of the loops
/// does not matter. No two segments may cross or touch, except consecutive segments
/// of one loop at their shared vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanarDomain {
    /// Outer boundary polygon (CCW preferred), at least 3 points.
    pub outer: Vec<[f64; 2]>,
    /// Holes: polygons strictly inside `outer`, not nested in each other.
    pub holes: Vec<Vec<[f64; 2]>>,
    /// Interior closed constraint polylines (e.g. circles as polygons) strictly inside
    /// the meshed region; the mesh conforms to them (each segment is a union of mesh edges).
    pub constraints: Vec<Vec<[f64; 2]>>,
}

/// Polygon approximating the circle of `radius` about `centre`: `segments` points
/// (counter-clockwise, first at angle 0) lying exactly on the circle up to rounding.
/// `segments` below 3 is raised to 3.
pub fn circle_polygon(centre: [f64; 2], radius: f64, segments: usize) -> Vec<[f64; 2]> {
    let n = segments.max(3);
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
        })
        .collect()
}

/// Counter-clockwise rectangle `[x0, x0+lx] x [y0, y0+ly]` as 4 points starting at `(x0, y0)`.
pub fn rectangle_polygon(x0: f64, y0: f64, lx: f64, ly: f64) -> Vec<[f64; 2]> {
    vec![[x0, y0], [x0 + lx, y0], [x0 + lx, y0 + ly], [x0, y0 + ly]]
}

/// Evaluates the size field, rejecting non-finite or non-positive values.
fn eval_h(size: &(dyn Fn([f64; 2]) -> f64 + Sync), p: [f64; 2]) -> Result<f64, MeshError> {
    let h = size(p);
    if h.is_finite() && h > 0.0 {
        Ok(h)
    } else {
        Err(MeshError::InvalidSize {
            x: p[0],
            y: p[1],
            value: h,
        })
    }
}

/// Validates one loop; returns it without a duplicated closing point.
fn clean_loop(field: String, pts: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, MeshError> {
    let mut v = pts.to_vec();
    if v.len() > 3 && v.first() == v.last() {
        v.pop();
    }
    if v.len() < 3 {
        return Err(MeshError::InvalidGeometry {
            field,
            reason: format!("needs at least 3 distinct points, got {}", v.len()),
        });
    }
    for (i, p) in v.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(MeshError::InvalidGeometry {
                field: format!("{field}[{i}]"),
                reason: format!("non-finite point {p:?}"),
            });
        }
    }
    for i in 0..v.len() {
        if v[i] == v[(i + 1) % v.len()] {
            return Err(MeshError::InvalidGeometry {
                field: format!("{field}[{i}]"),
                reason: format!("zero-length segment at {:?}", v[i]),
            });
        }
    }
    let a = signed_area(&v);
    let scale = v
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0f64, f64::max);
    if !(a.abs() > 1e-14 * scale * scale) {
        return Err(MeshError::InvalidGeometry {
            field,
            reason: format!("polygon has (numerically) zero area {a:e}"),
        });
    }
    Ok(v)
}

/// Checks that no two segments of all loops intersect except consecutive segments
/// of the same loop at their shared vertex (sweep over x-sorted bounding boxes).
fn check_crossings(loops: &[(String, Vec<[f64; 2]>)]) -> Result<(), MeshError> {
    struct Seg {
        a: [f64; 2],
        b: [f64; 2],
        lp: usize,
        i: usize,
        n: usize,
        xmin: f64,
        xmax: f64,
    }
    let mut segs = Vec::new();
    for (l, (_, pts)) in loops.iter().enumerate() {
        let n = pts.len();
        for i in 0..n {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            segs.push(Seg {
                a,
                b,
                lp: l,
                i,
                n,
                xmin: a[0].min(b[0]),
                xmax: a[0].max(b[0]),
            });
        }
    }
    segs.sort_by(|s, t| s.xmin.total_cmp(&t.xmin));
    for s in 0..segs.len() {
        for t in s + 1..segs.len() {
            if segs[t].xmin > segs[s].xmax {
                break;
            }
            let (p, q) = (&segs[s], &segs[t]);
            if p.a[1].max(p.b[1]) < q.a[1].min(q.b[1]) || q.a[1].max(q.b[1]) < p.a[1].min(p.b[1]) {
                continue;
            }
            if p.lp == q.lp {
                let adjacent = (p.i + 1) % p.n == q.i || (q.i + 1) % q.n == p.i;
                if adjacent {
                    // Only the shared vertex may touch: reject collinear back-tracking.
                    let (shared, pa, qa) = if (p.i + 1) % p.n == q.i {
                        (p.b, p.a, q.b)
                    } else {
                        (p.a, p.b, q.a)
                    };
                    let o = orient(pa, shared, qa);
                    let back = (pa[0] - shared[0]) * (qa[0] - shared[0])
                        + (pa[1] - shared[1]) * (qa[1] - shared[1]);
                    if o == 0.0 && back > 0.0 && p.n > 3 {
                        return Err(MeshError::InvalidGeometry {
                            field: loops[p.lp].0.clone(),
                            reason: format!("segments {} and {} overlap", p.i, q.i),
                        });
                    }
                    continue;
                }
            }
            if segments_intersect(p.a, p.b, q.a, q.b) {
                let (fp, fq) = (&loops[p.lp].0, &loops[q.lp].0);
                return Err(MeshError::InvalidGeometry {
                    field: if p.lp == q.lp {
                        fp.clone()
                    } else {
                        format!("{fp} / {fq}")
                    },
                    reason: format!(
                        "segment {} of {fp} intersects segment {} of {fq} (self-crossing or touching loops)",
                        p.i, q.i
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Splits the closed loop into segments of length about `h` (graded: equal
/// increments of the integral of 1/h along each segment). Input points are kept exactly.
fn split_loop(
    pts: &[[f64; 2]],
    size: &(dyn Fn([f64; 2]) -> f64 + Sync),
    max_nodes: usize,
    count: &mut usize,
    split_slanted: &mut bool,
) -> Result<Vec<[f64; 2]>, MeshError> {
    let n = pts.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        out.push(a);
        *count += 1;
        let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        // Coarse estimate of the integral of 1/h, then a resolved sampling.
        let mut m = 16usize;
        let mut pass = 0;
        let (cum, total) = loop {
            let mut inv = Vec::with_capacity(m + 1);
            for k in 0..=m {
                inv.push(1.0 / eval_h(size, at(k as f64 / m as f64))?);
            }
            let mut cum = vec![0.0; m + 1];
            for k in 0..m {
                cum[k + 1] = cum[k] + 0.5 * (inv[k] + inv[k + 1]) * len / m as f64;
            }
            let total = cum[m];
            let needed = (4.0 * total).ceil();
            if pass > 0 || needed <= m as f64 {
                break (cum, total);
            }
            if !(needed < (max_nodes as f64) * 4.0 + 64.0) {
                return Err(MeshError::NodeBudgetExceeded {
                    max_nodes,
                    needed: needed.min(usize::MAX as f64 / 2.0) as usize / 4,
                    stage: "boundary/constraint segment splitting",
                });
            }
            m = needed as usize;
            pass += 1;
        };
        let nseg = total.round().max(1.0) as usize;
        *split_slanted |= nseg > 1 && a[0] != b[0] && a[1] != b[1];
        if *count + nseg > max_nodes {
            return Err(MeshError::NodeBudgetExceeded {
                max_nodes,
                needed: *count + nseg,
                stage: "boundary/constraint segment splitting",
            });
        }
        let mut k = 0;
        for s in 1..nseg {
            let target = total * s as f64 / nseg as f64;
            while k + 1 < m && cum[k + 1] < target {
                k += 1;
            }
            let seg = cum[k + 1] - cum[k];
            let f = if seg > 0.0 {
                ((target - cum[k]) / seg).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.push(at((k as f64 + f) / m as f64));
            *count += 1;
        }
    }
    Ok(out)
}

/// Surrounds an outer boundary with a constraint frame: the axis-parallel box of its bounding
/// box grown by a quarter of its size on every side. Used where a slanted (neither
/// horizontal nor vertical) outer segment was split into pieces.
///
/// Points interpolated on a slanted segment are not exactly collinear in floating point.
/// Where the outer boundary is the convex hull, three consecutive such points can form a
/// sliver outside it whose circumcentre lies far outside the hull, and the angle refinement
/// (which refines the hull's outer faces too) then splits hull edges without end (a
/// 140 x 150 mm pentagon with one 45 degree edge split in three: no end in 100,000
/// vertices). Inside the frame the boundary has points on both sides, no such sliver is
/// Delaunay, and the triangles between boundary and frame are dropped with the other
/// outer faces. Axis-parallel segments are split exactly, and polygons whose slanted sides
/// are not split (circles at the mesh size) have no such triples: both keep the plain hull,
/// and their meshes stay as they were.
fn add_frame(outer: &[[f64; 2]], vertices: &mut Vec<Point2<f64>>, edges: &mut Vec<[usize; 2]>) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in outer {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let grow = 0.25 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let (x0, y0, x1, y1) = (lo[0] - grow, lo[1] - grow, hi[0] + grow, hi[1] + grow);
    let base = vertices.len();
    for [x, y] in [[x0, y0], [x1, y0], [x1, y1], [x0, y1]] {
        vertices.push(Point2::new(x, y));
    }
    for i in 0..4 {
        edges.push([base + i, base + (i + 1) % 4]);
    }
}

fn circumcircle(p: [[f64; 2]; 3]) -> ([f64; 2], f64) {
    let (ax, ay) = (p[1][0] - p[0][0], p[1][1] - p[0][1]);
    let (bx, by) = (p[2][0] - p[0][0], p[2][1] - p[0][1]);
    let d = 2.0 * (ax * by - ay * bx);
    let a2 = ax * ax + ay * ay;
    let b2 = bx * bx + by * by;
    let ux = (by * a2 - ay * b2) / d;
    let uy = (ax * b2 - bx * a2) / d;
    ([p[0][0] + ux, p[0][1] + uy], (ux * ux + uy * uy).sqrt())
}

/// Minimum interior angle (radians) of a 2D triangle; negative-area triangles give a negative value.
fn min_angle_2d(p: [[f64; 2]; 3]) -> f64 {
    let area2 = orient(p[0], p[1], p[2]);
    let mut m = f64::INFINITY;
    for k in 0..3 {
        let a = p[k];
        let b = p[(k + 1) % 3];
        let c = p[(k + 2) % 3];
        let e1 = [b[0] - a[0], b[1] - a[1]];
        let e2 = [c[0] - a[0], c[1] - a[1]];
        let ang = (e1[0] * e2[1] - e1[1] * e2[0])
            .abs()
            .atan2(e1[0] * e2[0] + e1[1] * e2[1]);
        m = m.min(ang);
    }
    if area2 > 0.0 {
        m
    } else {
        -1.0
    }
}

/// Refinement threshold: a triangle is split while its circumradius exceeds
/// `RADIUS_FACTOR * h(centroid)` (an equilateral triangle of edge `h` has R = 0.577 h).
const RADIUS_FACTOR: f64 = 0.76;
/// Minimum-angle target of spade's Delaunay refinement (degrees).
const ANGLE_LIMIT_DEG: f64 = 28.0;
/// Laplacian smoothing sweeps.
const SMOOTHING_SWEEPS: usize = 4;

/// Unstructured constrained-Delaunay mesh of a planar region (z = 0, normal +z,
/// counter-clockwise triangles) conforming to `domain` with target edge length
/// `size(x, y)`.
///
/// Steps: (1) validate the domain (see [`PlanarDomain`]); (2) split every boundary,
/// hole and constraint segment into pieces of length about `h` (graded); (3) build the
/// spade CDT and alternate spade's Delaunay refinement (minimum angle 28 deg over the
/// whole convex hull, explicit vertex budget) with a size pass over the triangles of the
/// meshed region (outside holes, inside `outer`) that inserts the
/// circumcentre (or, if that is not safely inside the same region, the centroid) of
/// every triangle whose circumradius exceeds `0.76 * h(centroid)`; (4) a few
/// Gauss-Seidel sweeps of Laplacian smoothing of nodes not on any boundary/constraint,
/// where a move is accepted only if no incident triangle inverts and the minimum angle
/// over the incident triangles does not decrease. The result is deterministic.
///
/// Input points are mesh nodes with exactly their input coordinates; nodes inserted on
/// straight segments lie on them up to rounding, so the meshed area equals the
/// polygonal area up to rounding.
///
/// # Errors
/// * [`MeshError::InvalidGeometry`]: fewer than 3 points, non-finite points, zero-length
///   segments, zero-area loops, crossing/touching segments, holes/constraints not inside
///   the region;
/// * `max_nodes` bounds the number of vertices of the whole triangulation, including the
///   (discarded) vertices spade inserts inside holes / concavities of `outer`;
/// * [`MeshError::InvalidSize`]: `size` returned a non-finite or non-positive value;
/// * [`MeshError::NodeBudgetExceeded`]: more than `max_nodes` nodes would be needed;
/// * [`MeshError::Triangulation`]: spade failure (should not happen for valid input).
pub fn mesh_planar(
    domain: &PlanarDomain,
    size: &(dyn Fn([f64; 2]) -> f64 + Sync),
    max_nodes: usize,
) -> Result<TriMesh, MeshError> {
    let (outer, holes, loops) = validated_loops(domain)?;
    if max_nodes < 3 {
        return Err(MeshError::InvalidParameter {
            name: "max_nodes",
            value: max_nodes.to_string(),
            reason: "must be >= 3".into(),
        });
    }
    let mut cdt = split_boundaries(&outer, &loops, size, max_nodes)?;
    let inside = refine(&mut cdt, &outer, &holes, size, max_nodes)?;
    Ok(extract(&cdt, &inside))
}

/// Validated loops of `domain`: the outer loop, the holes, and every loop with its field
/// name (outer first, then holes, then constraints).
type Loops = (
    Vec<[f64; 2]>,
    Vec<Vec<[f64; 2]>>,
    Vec<(String, Vec<[f64; 2]>)>,
);

/// The cleaned loops of `domain` (see [`Loops`]), checked: no crossings, every hole and
/// constraint inside `outer` and outside the other holes.
fn validated_loops(domain: &PlanarDomain) -> Result<Loops, MeshError> {
    let outer = clean_loop("outer".into(), &domain.outer)?;
    let mut loops: Vec<(String, Vec<[f64; 2]>)> = vec![("outer".into(), outer.clone())];
    let mut holes = Vec::new();
    for (i, h) in domain.holes.iter().enumerate() {
        let f = format!("holes[{i}]");
        let h = clean_loop(f.clone(), h)?;
        holes.push(h.clone());
        loops.push((f, h));
    }
    for (i, c) in domain.constraints.iter().enumerate() {
        let f = format!("constraints[{i}]");
        let c = clean_loop(f.clone(), c)?;
        loops.push((f, c));
    }
    check_crossings(&loops)?;
    for (li, (field, pts)) in loops.iter().enumerate().skip(1) {
        let p = pts[0];
        if !point_in_polygon(p, &outer) {
            return Err(MeshError::InvalidGeometry {
                field: field.clone(),
                reason: "not inside `outer`".into(),
            });
        }
        for (hi, h) in holes.iter().enumerate() {
            if hi + 1 != li && point_in_polygon(p, h) {
                return Err(MeshError::InvalidGeometry {
                    field: field.clone(),
                    reason: format!("lies inside holes[{hi}]"),
                });
            }
        }
    }
    Ok((outer, holes, loops))
}

/// The CDT of the `loops` split into segments of about the local size, with a frame around
/// `outer` when its split segments are slanted.
fn split_boundaries(
    outer: &[[f64; 2]],
    loops: &[(String, Vec<[f64; 2]>)],
    size: &(dyn Fn([f64; 2]) -> f64 + Sync),
    max_nodes: usize,
) -> Result<Cdt, MeshError> {
    let mut count = 0usize;
    let mut vertices = Vec::new();
    let mut edges = Vec::new();
    let mut outer_split_slanted = false;
    for (k, (_, pts)) in loops.iter().enumerate() {
        let mut split_slanted = false;
        let split = split_loop(pts, size, max_nodes, &mut count, &mut split_slanted)?;
        outer_split_slanted |= k == 0 && split_slanted;
        let base = vertices.len();
        let n = split.len();
        for (i, p) in split.iter().enumerate() {
            vertices.push(Point2::new(p[0], p[1]));
            edges.push([base + i, base + (i + 1) % n]);
        }
    }
    if outer_split_slanted {
        add_frame(outer, &mut vertices, &mut edges);
    }
    let mut conflict = false;
    let cdt = Cdt::try_bulk_load_cdt(vertices, edges, |_| conflict = true)
        .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
    if conflict {
        return Err(MeshError::Triangulation(
            "conflicting constraint edges after segment splitting (loops too close?)".into(),
        ));
    }
    Ok(cdt)
}

/// A node to insert in the size pass: position, circumradius / size, size.
type Candidate = ([f64; 2], f64, f64);

/// Refines `cdt` until no triangle of the meshed region is too large, alternating spade's
/// angle refinement with a size pass; which faces are in the meshed region.
fn refine(
    cdt: &mut Cdt,
    outer: &[[f64; 2]],
    holes: &[Vec<[f64; 2]>],
    size: &(dyn Fn([f64; 2]) -> f64 + Sync),
    max_nodes: usize,
) -> Result<Vec<bool>, MeshError> {
    let mut iteration = 0;
    loop {
        iteration += 1;
        let budget = max_nodes.saturating_sub(cdt.num_vertices());
        let params = RefinementParameters::<f64>::new()
            .with_angle_limit(AngleLimit::from_deg(ANGLE_LIMIT_DEG))
            .exclude_outer_faces(false)
            .with_max_additional_vertices(budget);
        let res = cdt.refine(params);
        if !res.refinement_complete {
            return Err(MeshError::NodeBudgetExceeded {
                max_nodes,
                needed: cdt.num_vertices() + 1,
                stage: "Delaunay (angle) refinement",
            });
        }
        let inside = classify_faces(cdt, outer, holes);
        let cands = size_candidates(cdt, &inside, size)?;
        if cands.is_empty() {
            return Ok(inside);
        }
        if iteration > 200 {
            return Err(MeshError::Triangulation(
                "size refinement did not converge in 200 passes".into(),
            ));
        }
        let accepted = thin_out(cands);
        if cdt.num_vertices() + accepted.len() > max_nodes {
            return Err(MeshError::NodeBudgetExceeded {
                max_nodes,
                needed: cdt.num_vertices() + accepted.len(),
                stage: "size-field refinement",
            });
        }
        for p in accepted {
            cdt.insert(Point2::new(p[0], p[1]))
                .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
        }
    }
}

/// Size pass: a new node for every triangle of the meshed region whose circumradius exceeds
/// `RADIUS_FACTOR * h(centroid)`.
fn size_candidates(
    cdt: &Cdt,
    inside: &[bool],
    size: &(dyn Fn([f64; 2]) -> f64 + Sync),
) -> Result<Vec<Candidate>, MeshError> {
    let mut cands: Vec<Candidate> = Vec::new();
    for face in cdt.inner_faces() {
        if !inside[face.fix().index()] {
            continue;
        }
        let p = face.positions().map(|q| [q.x, q.y]);
        let c = [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        ];
        let h = eval_h(size, c)?;
        let (cc, r) = circumcircle(p);
        if !(r > RADIUS_FACTOR * h) {
            continue;
        }
        cands.push((insertion_point(cdt, inside, c, cc), r / h, h));
    }
    Ok(cands)
}

/// Where a too-large triangle with centroid `c` and circumcentre `cc` gets its new node: at
/// `cc` when that lies in the meshed region, is reached from `c` without crossing a
/// constraint and encroaches no constraint edge of its face; else at `c`.
fn insertion_point(cdt: &Cdt, inside: &[bool], c: [f64; 2], cc: [f64; 2]) -> [f64; 2] {
    let mut pt = c;
    if cc[0].is_finite() && cc[1].is_finite() {
        let ccp = Point2::new(cc[0], cc[1]);
        if let PositionInTriangulation::OnFace(f) = cdt.locate(ccp) {
            if inside[f.index()] && !cdt.intersects_constraint(Point2::new(c[0], c[1]), ccp) {
                // Reject if cc encroaches a constraint edge of its face.
                let fh = cdt.face(f);
                let encroach = fh.adjacent_edges().iter().any(|e| {
                    if !cdt.is_constraint_edge(e.fix().as_undirected()) {
                        return false;
                    }
                    let [a, b] = e.positions();
                    let m = [(a.x + b.x) * 0.5, (a.y + b.y) * 0.5];
                    let rr = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)) * 0.25;
                    (cc[0] - m[0]).powi(2) + (cc[1] - m[1]).powi(2) <= rr
                });
                if !encroach {
                    pt = cc;
                }
            }
        }
    }
    pt
}

/// The candidates to insert, largest circumradius / size first, without those closer than
/// half their size to one already taken (uniform grid hash).
fn thin_out(mut cands: Vec<Candidate>) -> Vec<[f64; 2]> {
    cands.sort_by(|a, b| b.1.total_cmp(&a.1));
    // Thin out candidates that are too close to each other (uniform grid hash).
    let hmin = cands.iter().map(|c| c.2).fold(f64::INFINITY, f64::min);
    let cell = hmin.max(1e-300);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<[f64; 2]>> =
        std::collections::HashMap::new();
    let key = |p: [f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    let mut accepted = Vec::new();
    for &(p, _, h) in &cands {
        let rad = 0.5 * h;
        let reach = (rad / cell).ceil() as i64;
        let (kx, ky) = key(p);
        let mut ok = true;
        if reach <= 4 {
            'outer: for dx in -reach..=reach {
                for dy in -reach..=reach {
                    if let Some(list) = grid.get(&(kx + dx, ky + dy)) {
                        if list
                            .iter()
                            .any(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) < rad * rad)
                        {
                            ok = false;
                            break 'outer;
                        }
                    }
                }
            }
        } else {
            ok = !accepted
                .iter()
                .any(|q: &[f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) < rad * rad);
        }
        if ok {
            grid.entry((kx, ky)).or_default().push(p);
            accepted.push(p);
        }
    }
    accepted
}

/// The mesh of the faces of `cdt` in the meshed region (`inside`), nodes renumbered in
/// vertex order, smoothed off the boundaries and constraints.
fn extract(cdt: &Cdt, inside: &[bool]) -> TriMesh {
    let nv = cdt.num_vertices();
    let mut index = vec![usize::MAX; nv];
    let mut tri_raw = Vec::new();
    for face in cdt.inner_faces() {
        if !inside[face.fix().index()] {
            continue;
        }
        tri_raw.push(face.vertices().map(|v| v.fix().index()));
    }
    for t in &tri_raw {
        for &v in t {
            index[v] = 0;
        }
    }
    let mut nodes2 = Vec::new();
    let mut fixed = Vec::new();
    let mut is_fixed = vec![false; nv];
    for e in cdt.undirected_edges() {
        if cdt.is_constraint_edge(e.fix()) {
            for v in e.vertices() {
                is_fixed[v.fix().index()] = true;
            }
        }
    }
    for v in cdt.vertices() {
        let i = v.fix().index();
        if index[i] == 0 {
            index[i] = nodes2.len();
            let p = v.position();
            nodes2.push([p.x, p.y]);
            fixed.push(is_fixed[i]);
        }
    }
    let triangles: Vec<[usize; 3]> = tri_raw.iter().map(|t| t.map(|v| index[v])).collect();
    smooth(&mut nodes2, &triangles, &fixed, SMOOTHING_SWEEPS);
    TriMesh {
        nodes: nodes2.iter().map(|p| [p[0], p[1], 0.0]).collect(),
        triangles,
    }
}

/// Marks (by face index) the inner faces of the CDT that lie in the meshed region:
/// faces are grouped into cells connected across non-constraint edges, and each cell
/// is classified by the centroid of one of its faces (inside `outer`, outside all holes).
fn classify_faces(cdt: &Cdt, outer: &[[f64; 2]], holes: &[Vec<[f64; 2]>]) -> Vec<bool> {
    let nf = cdt.num_all_faces();
    let mut inside = vec![false; nf];
    let mut seen = vec![false; nf];
    let mut stack = Vec::new();
    for face in cdt.inner_faces() {
        let fi = face.fix().index();
        if seen[fi] {
            continue;
        }
        let p = face.positions();
        let c = [
            (p[0].x + p[1].x + p[2].x) / 3.0,
            (p[0].y + p[1].y + p[2].y) / 3.0,
        ];
        let is_in = point_in_polygon(c, outer) && !holes.iter().any(|h| point_in_polygon(c, h));
        seen[fi] = true;
        stack.push(face.fix());
        while let Some(f) = stack.pop() {
            inside[f.index()] = is_in;
            for e in cdt.face(f).adjacent_edges() {
                if cdt.is_constraint_edge(e.fix().as_undirected()) {
                    continue;
                }
                if let Some(nb) = e.rev().face().as_inner() {
                    let ni = nb.fix().index();
                    if !seen[ni] {
                        seen[ni] = true;
                        stack.push(nb.fix());
                    }
                }
            }
        }
    }
    inside
}

/// Laplacian smoothing of free nodes; a move is accepted only if it keeps all incident
/// triangles positively oriented and does not decrease their minimum angle (full step,
/// then half step tried).
pub(crate) fn smooth(
    nodes: &mut [[f64; 2]],
    triangles: &[[usize; 3]],
    fixed: &[bool],
    sweeps: usize,
) {
    let n = nodes.len();
    let mut node_tris = vec![Vec::new(); n];
    for (ti, t) in triangles.iter().enumerate() {
        for &v in t {
            node_tris[v].push(ti);
        }
    }
    let mut nbrs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for t in triangles {
        for k in 0..3 {
            nbrs[t[k]].push(t[(k + 1) % 3]);
            nbrs[t[k]].push(t[(k + 2) % 3]);
        }
    }
    for l in nbrs.iter_mut() {
        l.sort_unstable();
        l.dedup();
    }
    let local_min = |nodes: &[[f64; 2]], v: usize| -> f64 {
        node_tris[v]
            .iter()
            .map(|&t| {
                let tt = triangles[t];
                min_angle_2d([nodes[tt[0]], nodes[tt[1]], nodes[tt[2]]])
            })
            .fold(f64::INFINITY, f64::min)
    };
    for _ in 0..sweeps {
        for v in 0..n {
            if fixed[v] || nbrs[v].is_empty() {
                continue;
            }
            let m = nbrs[v].len() as f64;
            let mut target = [0.0, 0.0];
            for &u in &nbrs[v] {
                target[0] += nodes[u][0] / m;
                target[1] += nodes[u][1] / m;
            }
            let old = nodes[v];
            let before = local_min(nodes, v);
            for step in [1.0, 0.5] {
                nodes[v] = [
                    old[0] + step * (target[0] - old[0]),
                    old[1] + step * (target[1] - old[1]),
                ];
                if local_min(nodes, v) > before {
                    break;
                }
                nodes[v] = old;
            }
        }
    }
}
