use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;

use approx::assert_relative_eq;
use manta_geometry::*;
use manta_mesh::{Topology, TriMesh};

const UC: f64 = 22.0;
const HEIGHTS: [f64; 3] = [1.7, 3.2, 6.5];

fn paper_cell(h: f64) -> SheetDesign {
    SheetDesign::unit_cell(UC, DomeSpec::paper(h))
}

fn mesh_default(d: &SheetDesign) -> DesignMesh {
    mesh_design(d, &Sizing::default_for(d)).unwrap()
}

fn err_msg(d: &SheetDesign) -> String {
    let e = d.validate().unwrap_err();
    // mesh_design reports the same error
    assert_eq!(
        mesh_design(d, &Sizing::default_for(d)).unwrap_err(),
        e,
        "mesh_design must validate"
    );
    e.to_string()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Undirected edge -> number of triangles using it.
fn edge_counts(tris: &[[usize; 3]]) -> HashMap<(usize, usize), usize> {
    let mut m = HashMap::new();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *m.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    m
}

#[test]
fn cap_formulas() {
    let c = Cap::new(8.0, 6.5);
    assert_relative_eq!(
        c.sphere_radius(),
        (64.0 + 42.25) / 13.0,
        max_relative = 1e-15
    );
    assert_relative_eq!(
        c.cap_angle().sin(),
        8.0 / c.sphere_radius(),
        max_relative = 1e-12
    );
    // h > R: obtuse branch
    let o = Cap::new(5.0, 7.0);
    assert!(o.cap_angle() > PI / 2.0);
    assert_relative_eq!(
        o.cap_angle(),
        PI - (5.0 / o.sphere_radius()).asin(),
        max_relative = 1e-12
    );
    assert_relative_eq!(o.footprint_radius(), o.sphere_radius());
    // chart: apex, rim, conformal stretch, profile
    for cap in [c, o, Cap::new(8.0, 1.7)] {
        let (r0, z0) = cap.chart(0.0);
        assert_eq!((r0, z0), (0.0, cap.height));
        let (r1, z1) = cap.chart(cap.radius);
        assert_relative_eq!(r1, cap.radius, max_relative = 1e-14);
        assert!(z1.abs() < 1e-12);
        assert_relative_eq!(cap.chart_stretch(cap.radius), 1.0, max_relative = 1e-14);
        for u in [0.5, 2.0, 4.0, 7.0] {
            let (r, z) = cap.chart(u);
            let rho = cap.sphere_radius();
            // on the sphere
            assert_relative_eq!(
                r * r + (z - cap.height + rho).powi(2),
                rho * rho,
                max_relative = 1e-12
            );
            // circumferential stretch r/u = radial stretch |dx/du| = lambda
            let du = 1e-6;
            let (ra, za) = cap.chart(u + du);
            let (rb, zb) = cap.chart(u - du);
            let radial = ((ra - rb).powi(2) + (za - zb).powi(2)).sqrt() / (2.0 * du);
            assert_relative_eq!(radial, r / u, max_relative = 1e-7);
            assert_relative_eq!(cap.chart_stretch(u), r / u, max_relative = 1e-12);
            // geodesic distance to the rim
            let theta = (r / rho).asin();
            if cap.height <= cap.radius {
                assert_relative_eq!(
                    cap.distance_to_rim(u),
                    rho * (cap.cap_angle() - theta),
                    max_relative = 1e-10
                );
            }
        }
    }
    assert_relative_eq!(c.z_at(0.0), 6.5, max_relative = 1e-14);
    assert!(c.z_at(8.0).abs() < 1e-12);
}

#[test]
fn validation_messages() {
    // h <= 0
    for h in [-1.0, 0.0] {
        let mut d = paper_cell(3.2);
        d.domes[0].height = h;
        let m = err_msg(&d);
        assert!(m.contains(&format!("dome[0].height = {h}")), "{m}");
        assert!(m.contains("h > 0 mm"), "{m}");
    }
    let mut d = paper_cell(3.2);
    d.domes[0].height = -1.0;
    assert_eq!(
        d.validate().unwrap_err().to_string(),
        "invalid dome[0].height = -1: expected h > 0 mm"
    );
    // non-finite
    let mut d = paper_cell(3.2);
    d.domes[0].height = f64::NAN;
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].height = NaN") && m.contains("finite"),
        "{m}"
    );
    let mut d = paper_cell(3.2);
    d.domes[0].radius = f64::INFINITY;
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].radius = inf") && m.contains("finite"),
        "{m}"
    );
    // t <= 0 (sheet and dome)
    let m = err_msg(&paper_cell(3.2).with_thickness(0.0));
    assert!(m.contains("thickness = 0") && m.contains("t > 0 mm"), "{m}");
    let m = err_msg(&paper_cell(3.2).with_thickness(-0.5));
    assert!(m.contains("thickness = -0.5"), "{m}");
    let mut d = paper_cell(3.2);
    d.domes[0].thickness = Some(-0.1);
    let m = err_msg(&d);
    assert!(m.contains("dome[0].thickness = -0.1"), "{m}");
    // R <= 0
    let mut d = paper_cell(3.2);
    d.domes[0].radius = 0.0;
    d.domes[0].chamber = None;
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].radius = 0") && m.contains("R > 0"),
        "{m}"
    );
    // R >= UC/2 (no chamber so that the dome itself is reported)
    for r in [11.0, 12.0] {
        let d = SheetDesign::unit_cell(UC, DomeSpec::new(r, 3.2));
        let m = err_msg(&d);
        assert!(m.contains(&format!("dome[0].radius = {r}")), "{m}");
        assert!(m.contains("distance 11 mm"), "{m}");
    }
    // Rc >= UC/2
    let mut d = paper_cell(3.2);
    d.domes[0].chamber = Some(ChamberSpec {
        radius: 11.0,
        height: 4.2,
    });
    let m = err_msg(&d);
    assert!(m.contains("dome[0].chamber.radius = 11"), "{m}");
    // R = 9.8: dome fits but default chamber (11.3) does not
    let m = err_msg(&SheetDesign::unit_cell(
        UC,
        DomeSpec::paper(3.2).with_r(9.8),
    ));
    assert!(m.contains("dome[0].chamber.radius = 11.3"), "{m}");
    // chamber radius / height vs the dome
    let mut d = paper_cell(3.2);
    d.domes[0].chamber = Some(ChamberSpec {
        radius: 8.0,
        height: 4.2,
    });
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].chamber.radius = 8") && m.contains("Rc > R = 8"),
        "{m}"
    );
    let mut d = paper_cell(3.2);
    d.domes[0].chamber = Some(ChamberSpec {
        radius: 9.5,
        height: 3.0,
    });
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].chamber.height = 3") && m.contains("hc > h = 3.2"),
        "{m}"
    );
    // t too large: min(h, R)/2 = 0.85 for h = 1.7
    let m = err_msg(&paper_cell(1.7).with_thickness(0.9));
    assert!(m.contains("thickness (used by dome[0]) = 0.9"), "{m}");
    assert!(m.contains("min(h, R)/2 = 0.85"), "{m}");
    let mut d = paper_cell(3.2);
    d.domes[0].thickness = Some(2.0);
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].thickness = 2") && m.contains("rho/2"),
        "{m}"
    );
    assert!(paper_cell(1.7).with_thickness(0.8).validate().is_ok());
    // overlapping domes
    let outline = vec![[-20.0, -12.0], [40.0, -12.0], [40.0, 12.0], [-20.0, 12.0]];
    let d = SheetDesign {
        outline,
        thickness: 0.75,
        domes: vec![DomeSpec::paper(3.2), DomeSpec::paper(3.2).at([18.0, 0.0])],
    };
    let m = err_msg(&d);
    assert!(
        m.contains("dome[1].centre = [18, 0]") && m.contains("overlap"),
        "{m}"
    );
    // centre outside the outline
    let d = SheetDesign::unit_cell(UC, DomeSpec::new(4.0, 2.0).at([30.0, 0.0]));
    let m = err_msg(&d);
    assert!(
        m.contains("dome[0].centre = [30, 0]") && m.contains("inside the outline"),
        "{m}"
    );
    // outline: too few points, self-intersection, repeated point, non-finite
    let mut d = paper_cell(3.2);
    d.outline.truncate(2);
    assert!(err_msg(&d).contains("outline"));
    let mut d = paper_cell(3.2);
    d.outline.swap(1, 2); // bow-tie
    let m = err_msg(&d);
    assert!(m.contains("self-intersection"), "{m}");
    let mut d = paper_cell(3.2);
    let p0 = d.outline[0];
    d.outline.push(p0);
    assert!(err_msg(&d).contains("outline[0]"));
    let mut d = paper_cell(3.2);
    d.outline[2][1] = f64::NAN;
    assert!(err_msg(&d).contains("outline[2]"));
    // sizing
    let d = paper_cell(3.2);
    for (s, field) in [
        (
            Sizing {
                rim: 0.0,
                ..Sizing::default_for(&d)
            },
            "sizing.rim = 0",
        ),
        (
            Sizing {
                dome: f64::NAN,
                ..Sizing::default_for(&d)
            },
            "sizing.dome = NaN",
        ),
        (
            Sizing::default_for(&d).refined(-1.0),
            "sizing.refinement = -1",
        ),
        (
            Sizing {
                max_nodes: 0,
                ..Sizing::default_for(&d)
            },
            "sizing.max_nodes = 0",
        ),
    ] {
        let m = mesh_design(&d, &s).unwrap_err().to_string();
        assert!(m.contains(field), "{m}");
    }
    // node budget: an error, no panic
    let s = Sizing {
        max_nodes: 500,
        ..Sizing::default_for(&d)
    };
    assert!(matches!(mesh_design(&d, &s), Err(DesignError::Mesh(_))));
    let s = Sizing::default_for(&d).refined(1e-6);
    assert!(mesh_design(&d, &s).is_err());
}

trait WithR {
    fn with_r(self, r: f64) -> Self;
}
impl WithR for DomeSpec {
    fn with_r(mut self, r: f64) -> Self {
        self.radius = r;
        self.chamber = Some(ChamberSpec::paper_default(&self));
        self
    }
}

fn check_conformity(d: &SheetDesign, m: &DesignMesh) {
    let sheet_edges = edge_counts(&m.part_mesh(0).triangles);
    for (i, dome) in d.domes.iter().enumerate() {
        let c = dome.centre;
        let mut circles = vec![(dome.radius, &m.rim_nodes[i])];
        if let Some(ch) = &dome.chamber {
            circles.push((ch.radius, &m.chamber_rim_nodes[i]));
        }
        for (r, nodes) in circles {
            assert!(nodes.len() >= 12);
            let mut last_angle = -1.0;
            for &n in nodes.iter() {
                let p = m.mesh.nodes[n];
                let rr = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
                assert!(
                    (rr - r).abs() <= 1e-9,
                    "node {n} at radius {rr}, circle {r}"
                );
                assert_eq!(p[2], 0.0);
                let mut a = (p[1] - c[1]).atan2(p[0] - c[0]);
                if a < -1e-12 {
                    a += 2.0 * PI;
                }
                assert!(a > last_angle, "circle nodes sorted by angle");
                last_angle = a;
            }
            // consecutive circle nodes are joined by a sheet edge with 2 sheet triangles
            for k in 0..nodes.len() {
                let (a, b) = (nodes[k], nodes[(k + 1) % nodes.len()]);
                assert_eq!(
                    sheet_edges.get(&(a.min(b), a.max(b))),
                    Some(&2),
                    "circle r = {r}: edge ({a}, {b}) missing"
                );
            }
            // no other node on the circle
            let set: HashSet<usize> = nodes.iter().copied().collect();
            for (n, p) in m.mesh.nodes.iter().enumerate() {
                let rr = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
                if (rr - r).abs() < 1e-6 && p[2].abs() < 1e-6 {
                    assert!(set.contains(&n), "stray node {n} on circle r = {r}");
                }
            }
        }
    }
}

fn check_parts_and_orientation(d: &SheetDesign, m: &DesignMesh) {
    assert_eq!(m.part.len(), m.mesh.num_triangles());
    for p in 0..=d.domes.len() {
        let pm = m.part_mesh(p);
        if p > 0 && d.domes[p - 1].chamber.is_none() {
            assert!(pm.triangles.is_empty());
            continue;
        }
        let topo = Topology::new(&pm).unwrap_or_else(|e| panic!("part {p} not manifold: {e}"));
        let loops = topo.boundary_loops();
        assert_eq!(loops.len(), 1, "part {p}: one boundary loop");
        if p > 0 {
            // the chamber boundary is exactly the shared chamber circle
            let mut a = loops[0].clone();
            a.sort();
            let mut b = m.chamber_rim_nodes[p - 1].clone();
            b.sort();
            assert_eq!(a, b, "chamber {p}: boundary = chamber circle nodes");
        }
    }
    // the full mesh is non-manifold exactly along the chamber junctions
    let counts = edge_counts(&m.mesh.triangles);
    let n3 = counts.values().filter(|&&c| c == 3).count();
    let expected: usize = m.chamber_rim_nodes.iter().map(|v| v.len()).sum();
    assert_eq!(n3, expected);
    assert!(counts.values().all(|&c| c <= 3));
    // orientation: +z on the flat sheet, away from the sphere centre on the caps
    for (t, tri) in m.mesh.triangles.iter().enumerate() {
        let n = m.mesh.triangle_normal(t);
        let c: [f64; 3] = std::array::from_fn(|k| {
            (m.mesh.nodes[tri[0]][k] + m.mesh.nodes[tri[1]][k] + m.mesh.nodes[tri[2]][k]) / 3.0
        });
        let part = m.part[t];
        let cap_and_centre = if part > 0 {
            let dome = &d.domes[part - 1];
            Some((dome.chamber.unwrap().cap(), dome.centre))
        } else {
            d.domes
                .iter()
                .find(|dome| {
                    tri.iter().all(|&v| {
                        let p = m.mesh.nodes[v];
                        ((p[0] - dome.centre[0]).powi(2) + (p[1] - dome.centre[1]).powi(2)).sqrt()
                            <= dome.cap().footprint_radius() + 1e-9
                    }) && c[2] > 1e-12
                })
                .map(|dome| (dome.cap(), dome.centre))
        };
        match cap_and_centre {
            None => assert!(n[2] > 1.0 - 1e-12, "flat triangle {t} normal {n:?}"),
            Some((cap, cc)) => {
                let sc = [cc[0], cc[1], cap.height - cap.sphere_radius()];
                let radial = sub(c, sc);
                let l = dot(radial, radial).sqrt();
                assert!(dot(n, radial) / l > 0.95, "cap triangle {t}: normal {n:?}");
            }
        }
    }
}

#[test]
fn unit_cells_conform_orient_and_measure() {
    for h in HEIGHTS {
        let d = paper_cell(h);
        let m = mesh_default(&d);
        let n = m.mesh.num_nodes();
        assert!((2000..=5000).contains(&n), "h = {h}: {n} nodes");
        check_conformity(&d, &m);
        check_parts_and_orientation(&d, &m);
        // apex
        assert_eq!(m.mesh.nodes[m.apex_nodes[0]], [0.0, 0.0, h]);
        // areas
        let dome = d.domes[0];
        let ch = dome.chamber.unwrap();
        let sheet_exact = UC * UC - PI * 64.0 + 2.0 * PI * dome.cap().sphere_radius() * h;
        assert_relative_eq!(d.sheet_area(), sheet_exact, max_relative = 1e-12);
        let a0 = m.part_mesh(0).total_area();
        let a1 = m.part_mesh(1).total_area();
        assert!(
            (a0 / sheet_exact - 1.0).abs() < 0.01,
            "h = {h}: sheet area {a0} vs {sheet_exact}"
        );
        assert!(a0 < sheet_exact, "inscribed mesh area is smaller");
        let ac = ch.cap().area();
        assert!(
            (a1 / ac - 1.0).abs() < 0.01,
            "h = {h}: chamber area {a1} vs {ac}"
        );
        // cavity volume
        assert_eq!(m.cavities.len(), 1);
        assert_eq!((m.cavities[0].dome, m.cavities[0].inlet), (0, 0));
        let vex = ch.cap().volume() - dome.cap().volume();
        let v = m.cavity_volume(0);
        assert!(v > 0.0);
        assert!((v / vex - 1.0).abs() < 0.01, "h = {h}: cavity {v} vs {vex}");
        // cavity surface is closed and consistently oriented
        let cav = m.cavity_mesh(0);
        let topo = Topology::new(&cav).unwrap();
        assert!(topo.boundary_edges().is_empty());
        // quality in 3D
        assert!(
            m.min_angle_deg >= 25.0,
            "h = {h}: min angle {}",
            m.min_angle_deg
        );
        assert_eq!(m.min_angle_deg, m.mesh.quality().min_angle_deg);
        // outline nodes
        let o = &m.outline_nodes;
        assert_eq!(m.mesh.nodes[o[0]], [-11.0, -11.0, 0.0]);
        let perim = |p: [f64; 3]| -> f64 {
            // arc length along the CCW square starting at (-11, -11)
            let (x, y) = (p[0] + 11.0, p[1] + 11.0);
            if y.abs() < 1e-12 {
                x
            } else if (x - 22.0).abs() < 1e-12 {
                22.0 + y
            } else if (y - 22.0).abs() < 1e-12 {
                66.0 - x
            } else {
                assert!(x.abs() < 1e-12, "outline node off the outline: {p:?}");
                88.0 - y
            }
        };
        for w in o.windows(2) {
            assert!(perim(m.mesh.nodes[w[1]]) > perim(m.mesh.nodes[w[0]]));
        }
        let on_outline = m
            .mesh
            .nodes
            .iter()
            .filter(|p| p[0].abs() == 11.0 || p[1].abs() == 11.0)
            .count();
        assert_eq!(on_outline, o.len());
    }
}

#[test]
fn volume_and_area_converge_with_refinement() {
    for h in HEIGHTS {
        let d = paper_cell(h);
        let dome = d.domes[0];
        let ch = dome.chamber.unwrap();
        let vex = ch.cap().volume() - dome.cap().volume();
        let mut last: Option<(usize, f64, f64)> = None;
        for f in [1.0, 0.7, 0.5] {
            let m = mesh_design(&d, &Sizing::default_for(&d).refined(f)).unwrap();
            let n = m.mesh.num_nodes();
            let ev = (m.cavity_volume(0) / vex - 1.0).abs();
            let ea = (m.part_mesh(1).total_area() / ch.cap().area() - 1.0).abs();
            assert!(
                m.min_angle_deg >= 25.0,
                "h = {h}, f = {f}: {}",
                m.min_angle_deg
            );
            if let Some((n0, ev0, ea0)) = last {
                let ratio = n as f64 / n0 as f64;
                let f0 = if f == 0.7 { 1.0 } else { 0.7 };
                let expect = (f0 / f).powi(2);
                assert!(
                    ratio > 0.8 * expect && ratio < 1.25 * expect,
                    "h = {h}: nodes {n0} -> {n} (ratio {ratio}, expected ~{expect})"
                );
                assert!(ev < ev0, "h = {h}: volume error {ev0} -> {ev}");
                assert!(ea < ea0, "h = {h}: area error {ea0} -> {ea}");
            }
            last = Some((n, ev, ea));
        }
    }
}

#[test]
fn five_cell_row() {
    let d = SheetDesign::row(5, UC, &[DomeSpec::paper(6.5)]);
    d.validate().unwrap();
    let m = mesh_default(&d);
    assert_eq!(m.cavities.len(), 5);
    assert_eq!(m.apex_nodes.len(), 5);
    check_conformity(&d, &m);
    check_parts_and_orientation(&d, &m);
    assert!(m.min_angle_deg >= 25.0, "{}", m.min_angle_deg);
    let dome = d.domes[0];
    let vex = dome.chamber.unwrap().cap().volume() - dome.cap().volume();
    for (i, cav) in m.cavities.iter().enumerate() {
        assert_eq!(cav.dome, i);
        assert_eq!(m.mesh.nodes[m.apex_nodes[i]], [i as f64 * UC, 0.0, 6.5]);
        let v = m.cavity_volume(i);
        assert!((v / vex - 1.0).abs() < 0.01, "cavity {i}: {v} vs {vex}");
    }
    let a0 = m.part_mesh(0).total_area();
    assert!((a0 / d.sheet_area() - 1.0).abs() < 0.01);
    // every cell is meshed the same way up to the grading: node counts per cell similar
    let n1 = mesh_default(&paper_cell(6.5)).mesh.num_nodes() as f64;
    let n5 = m.mesh.num_nodes() as f64;
    assert!(n5 > 4.0 * n1 && n5 < 6.0 * n1, "{n1} vs {n5}");
}

#[test]
fn general_fin_design() {
    // Clockwise, non-convex outline; two domes of different size, one without chamber,
    // one overhanging (h > R); different inlets and thicknesses.
    let outline = vec![
        [0.0, 0.0],
        [0.0, 30.0],
        [25.0, 30.0],
        [25.0, 14.0],
        [50.0, 10.0],
        [45.0, 0.0],
    ];
    let mut a = DomeSpec::new(6.0, 2.5)
        .at([10.0, 15.0])
        .with_paper_chamber();
    a.inlet = 3;
    let mut b = DomeSpec::new(3.0, 4.0).at([38.0, 5.0]);
    b.thickness = Some(0.5);
    let mut c = DomeSpec::new(3.0, 4.0).at([20.0, 4.5]);
    c.chamber = Some(ChamberSpec {
        radius: 4.0,
        height: 5.0,
    });
    c.inlet = 1;
    let d = SheetDesign {
        outline: outline.clone(),
        thickness: 0.6,
        domes: vec![a, b, c],
    };
    d.validate().unwrap();
    let m = mesh_default(&d);
    check_conformity(&d, &m);
    check_parts_and_orientation(&d, &m);
    assert_eq!(m.cavities.len(), 2);
    assert_eq!((m.cavities[0].dome, m.cavities[0].inlet), (0, 3));
    assert_eq!((m.cavities[1].dome, m.cavities[1].inlet), (2, 1));
    for cav in &m.cavities {
        let dome = d.domes[cav.dome];
        let vex = dome.chamber.unwrap().cap().volume() - dome.cap().volume();
        let v = m.cavity_volume(m.cavities.iter().position(|c| c.dome == cav.dome).unwrap());
        assert!(
            (v / vex - 1.0).abs() < 0.01,
            "dome {}: {v} vs {vex}",
            cav.dome
        );
    }
    let a0 = m.part_mesh(0).total_area();
    assert!(
        (a0 / d.sheet_area() - 1.0).abs() < 0.01,
        "{a0} vs {}",
        d.sheet_area()
    );
    assert!(m.min_angle_deg >= 20.0, "{}", m.min_angle_deg);
    // outline nodes follow the (clockwise) outline order, starting at outline[0]
    let o = &m.outline_nodes;
    assert_eq!(m.mesh.nodes[o[0]], [0.0, 0.0, 0.0]);
    let second_vertex = o
        .iter()
        .position(|&n| m.mesh.nodes[n] == [0.0, 30.0, 0.0])
        .unwrap();
    let third_vertex = o
        .iter()
        .position(|&n| m.mesh.nodes[n] == [25.0, 30.0, 0.0])
        .unwrap();
    assert!(0 < second_vertex && second_vertex < third_vertex);
    for &n in &o[..second_vertex] {
        assert_eq!(m.mesh.nodes[n][0], 0.0);
    }
}

#[test]
fn deterministic_and_fast() {
    let d = paper_cell(6.5);
    let s = Sizing::default_for(&d);
    let a = mesh_design(&d, &s).unwrap();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = std::time::Instant::now();
        let b = mesh_design(&d, &s).unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(a, b);
    }
    assert!(best < 0.2, "unit cell meshing took {best} s");
}

#[test]
fn nodes_within_and_helpers() {
    let d = paper_cell(3.2);
    let m = mesh_default(&d);
    let apex = m.apex_nodes[0];
    let near = nodes_within(&m.mesh, [0.0, 0.0, 3.2], 1.0);
    assert!(near.contains(&apex));
    assert!(near.windows(2).all(|w| w[0] < w[1]));
    for &n in &near {
        let p = m.mesh.nodes[n];
        assert!(p[0] * p[0] + p[1] * p[1] + (p[2] - 3.2).powi(2) <= 1.0);
    }
    let brute = (0..m.mesh.num_nodes())
        .filter(|&n| {
            let p = m.mesh.nodes[n];
            p[0] * p[0] + p[1] * p[1] + (p[2] - 3.2).powi(2) <= 1.0
        })
        .count();
    assert_eq!(near.len(), brute);
    assert!(nodes_within(&m.mesh, [100.0, 0.0, 0.0], 1.0).is_empty());
    assert_eq!(m.num_parts(), 2);
    let empty = TriMesh::default();
    assert!(nodes_within(&empty, [0.0; 3], 1.0).is_empty());
    // paper defaults
    let ch = ChamberSpec::paper_default(&DomeSpec::new(8.0, 3.2));
    assert_eq!((ch.radius, ch.height), (9.5, 4.2));
    let s = Sizing::default_for(&d);
    assert_relative_eq!(s.base, 2.2, max_relative = 1e-12);
    assert_relative_eq!(s.dome, 8.0 / 12.0, max_relative = 1e-12);
    assert_relative_eq!(s.rim, 0.5, max_relative = 1e-12);
}

/// Convergence table (run with `cargo test -p manta-geometry -- --ignored --nocapture`).
#[test]
#[ignore]
fn report_table() {
    for h in HEIGHTS {
        let d = paper_cell(h);
        let dome = d.domes[0];
        let ch = dome.chamber.unwrap();
        let vex = ch.cap().volume() - dome.cap().volume();
        for f in [1.0, 0.7, 0.5] {
            let t0 = std::time::Instant::now();
            let m = mesh_design(&d, &Sizing::default_for(&d).refined(f)).unwrap();
            let dt = t0.elapsed().as_secs_f64();
            println!(
                "h={h} f={f}: nodes {} tris {} min angle {:.2} mean-min {:.1} | volume err {:+.3}% | sheet area err {:+.3}% | chamber area err {:+.3}% | {:.1} ms",
                m.mesh.num_nodes(),
                m.mesh.num_triangles(),
                m.min_angle_deg,
                m.quality.mean_min_angle_deg,
                100.0 * (m.cavity_volume(0) / vex - 1.0),
                100.0 * (m.part_mesh(0).total_area() / d.sheet_area() - 1.0),
                100.0 * (m.part_mesh(1).total_area() / ch.cap().area() - 1.0),
                dt * 1e3
            );
        }
    }
    let d = SheetDesign::row(5, UC, &[DomeSpec::paper(6.5)]);
    let t0 = std::time::Instant::now();
    let m = mesh_default(&d);
    println!(
        "row 5 x h=6.5: nodes {} min angle {:.2} {:.1} ms",
        m.mesh.num_nodes(),
        m.min_angle_deg,
        t0.elapsed().as_secs_f64() * 1e3
    );
}

#[test]
fn apex_circle_is_a_chain_of_mesh_edges_at_the_requested_radius() {
    for h in [1.7, 6.5] {
        let d = paper_cell(h);
        let sizing = Sizing {
            apex: Some(0.3),
            apex_circle: Some(1.0),
            ..Sizing::default_for(&d)
        };
        let m = mesh_design(&d, &sizing).unwrap();
        let c = m.mesh.nodes[m.apex_nodes[0]];
        let radial = |p: [f64; 3]| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
        let on: Vec<usize> = m
            .mesh
            .nodes_where(|p| p[2] > 0.5 * h && (radial(p) - 1.0).abs() < 1e-9);
        assert!(on.len() >= 12, "h = {h}: {} nodes on the circle", on.len());
        // Every circle node has exactly two circle neighbours along mesh edges.
        let is_on: std::collections::HashSet<usize> = on.iter().copied().collect();
        let mut edges = std::collections::BTreeSet::new();
        for t in &m.mesh.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.insert([a.min(b), a.max(b)]);
            }
        }
        let mut degree = std::collections::HashMap::new();
        for e in &edges {
            if is_on.contains(&e[0]) && is_on.contains(&e[1]) {
                *degree.entry(e[0]).or_insert(0) += 1;
                *degree.entry(e[1]).or_insert(0) += 1;
            }
        }
        assert!(on.iter().all(|n| degree.get(n) == Some(&2)), "h = {h}");
        // The inside holds more than the apex: the patch is resolved.
        let inside = m
            .mesh
            .nodes_where(|p| p[2] > 0.5 * h && radial(p) < 1.0 - 1e-9);
        assert!(inside.len() >= 7, "h = {h}: {} nodes inside", inside.len());
        assert!(m.min_angle_deg > 20.0, "h = {h}: {}", m.min_angle_deg);
    }
    let d = paper_cell(3.2);
    let too_big = Sizing {
        apex_circle: Some(7.9),
        ..Sizing::default_for(&d)
    };
    let msg = mesh_design(&d, &too_big).unwrap_err().to_string();
    assert!(msg.contains("sizing.apex_circle = 7.9"), "{msg}");
}
