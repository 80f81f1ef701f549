use manta_mesh::*;
use std::f64::consts::PI;

fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1])
        .sum::<f64>()
        .abs()
        * 0.5
}

#[test]
fn rectangle_structured_counts_and_area() {
    for (pat, per) in [
        (DiagonalPattern::Right, 2),
        (DiagonalPattern::Left, 2),
        (DiagonalPattern::Alternating, 2),
        (DiagonalPattern::Union, 4),
    ] {
        let m = rectangle_structured(1.0, -2.0, 3.0, 2.0, 6, 4, pat).unwrap();
        let extra = if per == 4 { 24 } else { 0 };
        assert_eq!(m.num_nodes(), 7 * 5 + extra);
        assert_eq!(m.num_triangles(), per * 24);
        approx::assert_relative_eq!(m.total_area(), 6.0, max_relative = 1e-14);
        // CCW (+z normal)
        for t in 0..m.num_triangles() {
            assert!(m.triangle_normal(t)[2] > 0.999);
        }
        let topo = Topology::new(&m).unwrap();
        let (v, f, e) = (m.num_nodes(), m.num_triangles(), topo.edges.len());
        assert_eq!(e, v + f - 1, "Euler for a disk");
        let loops = topo.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 2 * (6 + 4));
        assert_eq!(topo.boundary_edges().len(), 20);
        // neighbours symmetric and edge k opposite vertex k
        for (t, tri) in m.triangles.iter().enumerate() {
            for k in 0..3 {
                let e = topo.triangle_edges[t][k];
                let mut nodes = [tri[(k + 1) % 3], tri[(k + 2) % 3]];
                nodes.sort();
                assert_eq!(topo.edges[e], nodes);
                assert!(!topo.edges[e].contains(&tri[k]));
                if let Some(n) = topo.triangle_neighbors[t][k] {
                    assert!(topo.triangle_neighbors[n].contains(&Some(t)));
                    assert!(topo.triangle_edges[n].contains(&e));
                } else {
                    assert_eq!(topo.edge_triangles[e][1], None);
                }
            }
        }
        for (a, nb) in topo.node_neighbors.iter().enumerate() {
            assert!(nb.windows(2).all(|w| w[0] < w[1]));
            for &b in nb {
                assert!(topo.node_neighbors[b].contains(&a));
            }
        }
        for e in topo.edges.windows(2) {
            assert!(e[0] < e[1]);
        }
        // corner (x0, y0) is boundary, an interior grid node is not
        assert!(topo.is_boundary_node(0));
        assert!(!topo.is_boundary_node(7 + 1));
    }
}

#[test]
fn rectangle_structured_bad_inputs() {
    assert!(rectangle_structured(0.0, 0.0, -1.0, 1.0, 2, 2, DiagonalPattern::Right).is_err());
    assert!(rectangle_structured(0.0, 0.0, 1.0, f64::NAN, 2, 2, DiagonalPattern::Right).is_err());
    let e = rectangle_structured(0.0, 0.0, 1.0, 1.0, 0, 2, DiagonalPattern::Left).unwrap_err();
    assert!(e.to_string().contains("nx"), "{e}");
}

#[test]
fn topology_errors() {
    // non-manifold: three triangles on edge (0,1)
    let m = TriMesh {
        nodes: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        triangles: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    };
    match Topology::new(&m) {
        Err(MeshError::NonManifoldEdge {
            a: 0,
            b: 1,
            count: 3,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // inconsistent orientation
    let m2 = TriMesh {
        nodes: m.nodes.clone(),
        triangles: vec![[0, 1, 2], [0, 1, 3]],
    };
    assert!(matches!(
        Topology::new(&m2),
        Err(MeshError::InconsistentOrientation { a: 0, b: 1, .. })
    ));
    // degenerate
    let m3 = TriMesh {
        nodes: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        triangles: vec![[0, 1, 2]],
    };
    assert!(matches!(
        Topology::new(&m3),
        Err(MeshError::DegenerateTriangle { triangle: 0, .. })
    ));
    let m4 = TriMesh {
        nodes: vec![[0.0; 3], [1.0, 0.0, 0.0]],
        triangles: vec![[0, 1, 5]],
    };
    assert!(matches!(
        Topology::new(&m4),
        Err(MeshError::NodeIndexOutOfRange { node: 5, .. })
    ));
}

fn holed_domain() -> (PlanarDomain, f64) {
    let outer = rectangle_polygon(0.0, 0.0, 10.0, 10.0);
    let hole = circle_polygon([3.0, 3.0], 1.5, 48);
    let cons = circle_polygon([6.5, 6.5], 2.0, 64);
    let area = polygon_area(&outer) - polygon_area(&hole);
    (
        PlanarDomain {
            outer,
            holes: vec![hole],
            constraints: vec![cons],
        },
        area,
    )
}

fn segment_is_union_of_edges(m: &TriMesh, topo: &Topology, a: [f64; 2], b: [f64; 2]) -> bool {
    // Collect mesh nodes on the segment, sorted by parameter; consecutive ones must be edges.
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let mut on: Vec<(f64, usize)> = Vec::new();
    for (i, p) in m.nodes.iter().enumerate() {
        let t = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2;
        let cr = ((p[0] - a[0]) * d[1] - (p[1] - a[1]) * d[0]).abs() / l2.sqrt();
        if (-1e-12..=1.0 + 1e-12).contains(&t) && cr < 1e-9 {
            on.push((t, i));
        }
    }
    on.sort_by(|x, y| x.0.total_cmp(&y.0));
    if on.len() < 2 || on[0].0.abs() > 1e-12 || (on[on.len() - 1].0 - 1.0).abs() > 1e-12 {
        return false;
    }
    on.windows(2).all(|w| {
        let mut e = [w[0].1, w[1].1];
        e.sort();
        topo.edges.binary_search(&e).is_ok()
    })
}

#[test]
fn mesh_planar_hole_and_constraint() {
    let (dom, area) = holed_domain();
    let h = |_: [f64; 2]| 0.3;
    let m = mesh_planar(&dom, &h, 100_000).unwrap();
    let rel = (m.total_area() - area).abs() / area;
    assert!(rel < 1e-9, "area rel err {rel}");
    let q = m.quality();
    assert!(q.min_angle_deg >= 20.0, "{q:?}");
    assert!(q.mean_edge > 0.2 && q.mean_edge < 0.45, "{q:?}");
    let topo = Topology::new(&m).unwrap();
    assert_eq!(topo.boundary_loops().len(), 2);
    for t in 0..m.num_triangles() {
        assert!(m.triangle_normal(t)[2] > 0.999);
    }
    let c = &dom.constraints[0];
    for i in 0..c.len() {
        assert!(
            segment_is_union_of_edges(&m, &topo, c[i], c[(i + 1) % c.len()]),
            "constraint segment {i} not conforming"
        );
    }
    let hole = &dom.holes[0];
    for i in 0..hole.len() {
        assert!(segment_is_union_of_edges(
            &m,
            &topo,
            hole[i],
            hole[(i + 1) % hole.len()]
        ));
    }
    // no node inside the hole
    assert!(m
        .nodes
        .iter()
        .all(|p| (p[0] - 3.0).powi(2) + (p[1] - 3.0).powi(2) > 1.4 * 1.4));
    // deterministic
    let m2 = mesh_planar(&dom, &h, 100_000).unwrap();
    assert_eq!(m.nodes, m2.nodes);
    assert_eq!(m.triangles, m2.triangles);
}

#[test]
fn mesh_planar_graded() {
    let (dom, area) = holed_domain();
    let h = |p: [f64; 2]| 0.08 + 0.06 * p[0];
    let m = mesh_planar(&dom, &h, 200_000).unwrap();
    assert!((m.total_area() - area).abs() / area < 1e-9);
    let q = m.quality();
    assert!(q.min_angle_deg >= 20.0, "{q:?}");
    let mean_edge_in = |x0: f64, x1: f64| {
        let mut s = 0.0;
        let mut n = 0;
        for t in &m.triangles {
            let c = (m.nodes[t[0]][0] + m.nodes[t[1]][0] + m.nodes[t[2]][0]) / 3.0;
            if c >= x0 && c < x1 {
                for k in 0..3 {
                    let (a, b) = (m.nodes[t[k]], m.nodes[t[(k + 1) % 3]]);
                    s += ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                    n += 1;
                }
            }
        }
        s / n as f64
    };
    let left = mean_edge_in(0.0, 1.0); // h ~ 0.11
    let right = mean_edge_in(9.0, 10.0); // h ~ 0.65
    assert!(left < 0.16 && left > 0.07, "left {left}");
    assert!(right > 0.45 && right < 0.9, "right {right}");
    assert!(right > 3.0 * left);
}

#[test]
fn mesh_planar_bad_inputs() {
    let (dom, _) = holed_domain();
    assert!(matches!(
        mesh_planar(&dom, &|_| 0.0, 10_000),
        Err(MeshError::InvalidSize { .. })
    ));
    assert!(matches!(
        mesh_planar(&dom, &|_| -1.0, 10_000),
        Err(MeshError::InvalidSize { .. })
    ));
    assert!(matches!(
        mesh_planar(&dom, &|_| f64::NAN, 10_000),
        Err(MeshError::InvalidSize { .. })
    ));
    // size valid on the boundary but not inside
    assert!(matches!(
        mesh_planar(
            &dom,
            &|p| if p[0] > 4.0 && p[0] < 5.0 && p[1] > 4.0 && p[1] < 5.0 {
                f64::NAN
            } else {
                0.5
            },
            10_000
        ),
        Err(MeshError::InvalidSize { .. })
    ));
    let two = PlanarDomain {
        outer: vec![[0.0, 0.0], [1.0, 0.0]],
        ..Default::default()
    };
    let e = mesh_planar(&two, &|_| 0.1, 10_000).unwrap_err();
    assert!(e.to_string().contains("outer"), "{e}");
    let bowtie = PlanarDomain {
        outer: vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
        ..Default::default()
    };
    assert!(matches!(
        mesh_planar(&bowtie, &|_| 0.1, 10_000),
        Err(MeshError::InvalidGeometry { .. })
    ));
    let nan = PlanarDomain {
        outer: vec![[0.0, 0.0], [1.0, f64::NAN], [1.0, 1.0]],
        ..Default::default()
    };
    assert!(mesh_planar(&nan, &|_| 0.1, 10_000).is_err());
    // hole outside
    let mut d = dom.clone();
    d.holes.push(circle_polygon([20.0, 3.0], 1.0, 12));
    assert!(matches!(
        mesh_planar(&d, &|_| 0.5, 10_000),
        Err(MeshError::InvalidGeometry { .. })
    ));
    // constraint crossing the hole
    let mut d = dom.clone();
    d.constraints.push(circle_polygon([3.0, 4.5], 1.0, 12));
    assert!(mesh_planar(&d, &|_| 0.5, 10_000).is_err());
    // budget
    match mesh_planar(&dom, &|_| 0.05, 2_000) {
        Err(MeshError::NodeBudgetExceeded {
            max_nodes: 2000, ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match mesh_planar(&dom, &|_| 1e-9, 2_000) {
        Err(MeshError::NodeBudgetExceeded { .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn sphere_closed_outward() {
    let r = 50.0;
    let m = sphere(r, 2.0).unwrap();
    let topo = Topology::new(&m).unwrap();
    assert!(topo.boundary_edges().is_empty());
    let chi = m.num_nodes() as i64 - topo.edges.len() as i64 + m.num_triangles() as i64;
    assert_eq!(chi, 2);
    let a = m.total_area();
    let exact = 4.0 * PI * r * r;
    assert!((a - exact).abs() / exact < 0.01, "{a} vs {exact}");
    let vol = m.signed_volume();
    assert!(vol > 0.0 && (vol - 4.0 / 3.0 * PI * r.powi(3)).abs() / vol < 0.02);
    for p in &m.nodes {
        assert!(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - r).abs() < 1e-9 * r);
    }
    let q = m.quality();
    assert!(q.min_angle_deg > 20.0, "{q:?}");
    assert!(q.mean_edge > 1.4 && q.mean_edge < 2.8, "{q:?}");
    assert!(sphere(-1.0, 0.1).is_err());
    assert!(sphere(1.0, 0.0).is_err());
    assert!(sphere(1.0, 1e-9).is_err());
    // coarse still closed
    let c = sphere(1.0, 0.9).unwrap();
    let tc = Topology::new(&c).unwrap();
    assert!(tc.boundary_edges().is_empty());
    assert!(c.signed_volume() > 0.0);
}

#[test]
fn sphere_octant_planes_area_outward() {
    let r = 10.0;
    let m = sphere_octant(r, 0.5).unwrap();
    let topo = Topology::new(&m).unwrap();
    let loops = topo.boundary_loops();
    assert_eq!(loops.len(), 1);
    for &n in &loops[0] {
        let p = m.nodes[n];
        assert!(p.contains(&0.0), "boundary node {n} {p:?} not on a plane");
    }
    for (i, p) in m.nodes.iter().enumerate() {
        assert!(p.iter().all(|&c| c >= 0.0));
        if !topo.is_boundary_node(i) {
            assert!(p.iter().all(|&c| c > 0.0));
        }
    }
    for corner in [[r, 0.0, 0.0], [0.0, r, 0.0], [0.0, 0.0, r]] {
        assert_eq!(m.nodes[m.nearest_node(corner)], corner);
    }
    let a = m.total_area();
    let exact = PI * r * r / 2.0;
    assert!((a - exact).abs() / exact < 0.01, "{a} vs {exact}");
    for t in 0..m.num_triangles() {
        let c = m.nodes[m.triangles[t][0]];
        let n = m.triangle_normal(t);
        assert!(
            n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0.0,
            "triangle {t} inward"
        );
    }
    let q = m.quality();
    assert!(q.min_angle_deg > 20.0, "{q:?}");
    // unstructured: not all interior valences are 6
    let interior: Vec<usize> = (0..m.num_nodes())
        .filter(|&i| !topo.is_boundary_node(i))
        .collect();
    assert!(interior.iter().any(|&i| topo.node_neighbors[i].len() != 6));
}

#[test]
fn weld_rolled_rectangle_into_cylinder() {
    let (r, len) = (5.0, 20.0);
    let flat = rectangle_structured(
        0.0,
        0.0,
        2.0 * PI * r,
        len,
        24,
        8,
        DiagonalPattern::Alternating,
    )
    .unwrap();
    let cyl = flat.map(|p| {
        let th = p[0] / r;
        [r * th.cos(), r * th.sin(), p[1]]
    });
    assert_eq!(Topology::new(&cyl).unwrap().boundary_loops().len(), 1);
    let w = cyl.weld(1e-9);
    assert_eq!(w.num_nodes(), 24 * 9);
    assert_eq!(w.num_triangles(), flat.num_triangles());
    let topo = Topology::new(&w).unwrap();
    let loops = topo.boundary_loops();
    assert_eq!(loops.len(), 2);
    assert!(loops.iter().all(|l| l.len() == 24));
    let chi = w.num_nodes() as i64 - topo.edges.len() as i64 + w.num_triangles() as i64;
    assert_eq!(chi, 0);
    // deterministic and order-preserving: first nodes unchanged
    assert_eq!(w.nodes[0], cyl.nodes[0]);
    let w2 = cyl.weld(1e-9);
    assert_eq!(w.triangles, w2.triangles);
}

#[test]
fn trimesh_helpers() {
    let mut m = rectangle_structured(0.0, 0.0, 2.0, 1.0, 2, 1, DiagonalPattern::Right).unwrap();
    assert_eq!(m.nodes_where(|p| p[0] == 0.0), vec![0, 3]);
    assert_eq!(m.nearest_node([1.9, 0.8, 0.0]), 5);
    assert_eq!(TriMesh::default().nearest_node([0.0; 3]), usize::MAX);
    approx::assert_relative_eq!(m.triangle_area(0), 0.5);
    m.flip_orientation();
    assert!(m.triangle_normal(0)[2] < -0.999);
    let q = m.quality();
    approx::assert_relative_eq!(q.min_angle_deg, 45.0, epsilon = 1e-9);
    approx::assert_relative_eq!(q.max_angle_deg, 90.0, epsilon = 1e-9);
    approx::assert_relative_eq!(q.max_edge, 2f64.sqrt(), epsilon = 1e-12);
    assert!(TriMesh::default().quality().min_angle_deg.is_nan());
}

/// 20k-node graded mesh: timing and quality (run with --ignored --nocapture).
#[test]
#[ignore]
fn bench_graded_20k() {
    let (dom, _) = holed_domain();
    let h = |p: [f64; 2]| {
        let d = ((p[0] - 3.0).powi(2) + (p[1] - 3.0).powi(2)).sqrt() - 1.5;
        0.016 + 0.045 * d
    };
    let t0 = std::time::Instant::now();
    let m = mesh_planar(&dom, &h, 1_000_000).unwrap();
    let dt = t0.elapsed();
    let u = mesh_planar(&dom, &|_| 0.3, 100_000).unwrap();
    println!("uniform h=0.3: {:?}", u.quality());
    let t1 = std::time::Instant::now();
    let s = sphere(1.0, 0.05).unwrap();
    println!("sphere h=0.05 r=1: {:?} in {:?}", s.quality(), t1.elapsed());
    println!(
        "nodes {} tris {} time {:?} quality {:?}",
        m.num_nodes(),
        m.num_triangles(),
        dt,
        m.quality()
    );
}

/// A boundary with slanted segments (the fin outlines) used to make the angle refinement run
/// without end (the pentagon with one 45 degree edge at size 2.4, no end in 2,000,000
/// vertices); every node of the mesh lies in the polygon and the area is the polygon's.
#[test]
fn mesh_planar_slanted_boundaries_terminate() {
    let pentagon = vec![
        [0.0, 0.0],
        [140.0, 0.0],
        [140.0, 100.0],
        [100.0, 150.0],
        [0.0, 150.0],
    ];
    let fin_like = vec![
        [0.0, 0.0],
        [140.0, 0.0],
        [126.0, 52.5],
        [112.0, 105.0],
        [100.8, 142.5],
        [86.8, 150.0],
        [42.0, 145.5],
        [25.2, 120.0],
        [8.4, 67.5],
    ];
    for outer in [pentagon, fin_like] {
        let area = polygon_area(&outer);
        for h in [2.4, 1.0] {
            let dom = PlanarDomain {
                outer: outer.clone(),
                holes: vec![],
                constraints: vec![circle_polygon([30.0, 30.0], 8.0, 40)],
            };
            let m = mesh_planar(&dom, &|_: [f64; 2]| h, 200_000).unwrap();
            let rel = (m.total_area() - area).abs() / area;
            assert!(rel < 1e-9, "h = {h}: area rel err {rel}");
            let q = m.quality();
            assert!(q.min_angle_deg >= 20.0, "h = {h}: {q:?}");
            let (lo, hi) = (-1e-9, 150.0 + 1e-9);
            assert!(
                m.nodes
                    .iter()
                    .all(|p| p[0] >= lo && p[0] <= 140.0 + 1e-9 && p[1] >= lo && p[1] <= hi),
                "h = {h}: a node of the frame is left in the mesh"
            );
        }
    }
}
