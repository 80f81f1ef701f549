//! Conforming, graded shell mesh of a [`SheetDesign`].

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use manta_mesh::{mesh_planar, MeshQuality, PlanarDomain, Topology, TriMesh};

use crate::cap::Cap;
use crate::design::{point_in_polygon, polygon_area, SheetDesign};
use crate::error::DesignError;
use crate::sizing::{Sizing, GRADING};

/// The closed surface bounding the gas of one dome's chamber.
#[derive(Clone, Debug, PartialEq)]
pub struct CavityMesh {
    /// Index of the dome in [`SheetDesign::domes`].
    pub dome: usize,
    /// The dome's pressure inlet.
    pub inlet: usize,
    /// Triangles (global node indices of [`DesignMesh::mesh`]) oriented with normals
    /// pointing OUT of the gas: the chamber triangles as they are, the dome-cap and
    /// sheet-annulus (`R <= r <= Rc`) triangles reversed.
    pub triangles: Vec<[usize; 3]>,
}

/// Mesh of a design, see [`mesh_design`].
#[derive(Clone, Debug, PartialEq)]
pub struct DesignMesh {
    /// All nodes and triangles (sheet, dome caps and chamber caps).
    pub mesh: TriMesh,
    /// Part of each triangle: `0` = sheet including the dome caps, `1 + d` = chamber of dome `d`.
    pub part: Vec<usize>,
    /// Smooth region of each triangle: `0` = flat sheet, `1 + d` = cap of dome `d`,
    /// `1 + n_domes + d` = chamber cap of dome `d`. Within the sheet part the base circles
    /// (where caps meet the flat sheet at an angle) separate regions: they are folds.
    pub region: Vec<usize>,
    /// One cavity per dome that has a chamber (in dome order).
    pub cavities: Vec<CavityMesh>,
    /// Apex node of each dome (exactly at `(centre, h)`).
    pub apex_nodes: Vec<usize>,
    /// Nodes on the outer boundary (outline), in the order of the outline polygon,
    /// starting at the node at `outline[0]`.
    pub outline_nodes: Vec<usize>,
    /// For each dome, the nodes on its base circle `r = R`, by increasing polar angle.
    pub rim_nodes: Vec<Vec<usize>>,
    /// For each dome, the nodes on its chamber circle `r = Rc` (shared by the sheet
    /// and the chamber part), by increasing polar angle; empty without chamber.
    pub chamber_rim_nodes: Vec<Vec<usize>>,
    /// Quality statistics of the whole 3D mesh.
    pub quality: MeshQuality,
    /// Smallest interior angle of all 3D triangles (degrees), `quality.min_angle_deg`.
    pub min_angle_deg: f64,
}

impl DesignMesh {
    /// Number of parts (`1 +` number of domes; chamber parts of domes without chamber are empty).
    pub fn num_parts(&self) -> usize {
        self.part.iter().copied().max().map_or(1, |m| m + 1)
    }

    /// The triangles of part `p` on the full node array (global node indices; nodes of
    /// other parts are left unreferenced, so [`Topology::new`] of the result describes
    /// the part alone).
    pub fn part_mesh(&self, p: usize) -> TriMesh {
        TriMesh {
            nodes: self.mesh.nodes.clone(),
            triangles: self
                .mesh
                .triangles
                .iter()
                .zip(&self.part)
                .filter(|(_, &q)| q == p)
                .map(|(t, _)| *t)
                .collect(),
        }
    }

    /// The closed cavity surface of cavity `k` as a mesh on the full node array.
    pub fn cavity_mesh(&self, k: usize) -> TriMesh {
        TriMesh {
            nodes: self.mesh.nodes.clone(),
            triangles: self
                .cavities
                .get(k)
                .map(|c| c.triangles.clone())
                .unwrap_or_default(),
        }
    }

    /// Enclosed gas volume of cavity `k`, `1/6 sum x1 . (x2 x x3)` over its triangles.
    pub fn cavity_volume(&self, k: usize) -> f64 {
        self.cavity_mesh(k).signed_volume()
    }
}

/// Indices (ascending) of the nodes of `mesh` within Euclidean distance `radius` of `centre`.
pub fn nodes_within(mesh: &TriMesh, centre: [f64; 3], radius: f64) -> Vec<usize> {
    let r2 = radius * radius;
    mesh.nodes_where(|p| {
        let d = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= r2
    })
}

#[derive(Clone, Debug)]
struct Circle {
    centre: [f64; 2],
    radius: f64,
    /// Sorted polar angles in `[0, 2 pi)`, `angles[0] = 0`.
    angles: Vec<f64>,
}

impl Circle {
    fn uniform(centre: [f64; 2], radius: f64, size: f64) -> Circle {
        let n = ((TAU * radius / size).ceil() as usize).max(12);
        Circle {
            centre,
            radius,
            angles: (0..n).map(|i| TAU * i as f64 / n as f64).collect(),
        }
    }
    /// Point of the circle at polar angle `a`.
    fn at(&self, a: f64) -> [f64; 2] {
        [
            self.centre[0] + self.radius * a.cos(),
            self.centre[1] + self.radius * a.sin(),
        ]
    }
    fn point(&self, i: usize) -> [f64; 2] {
        self.at(self.angles[i])
    }
    /// Index `i` of the polygon segment `(i, i + 1)` containing the polar angle `phi` in `[0, 2 pi)`.
    fn segment_of(&self, phi: f64) -> usize {
        self.angles.partition_point(|&a| a <= phi).max(1) - 1
    }
    fn polygon(&self) -> Vec<[f64; 2]> {
        (0..self.angles.len()).map(|i| self.point(i)).collect()
    }
    /// Map from the exact bit pattern of the polygon points to their index.
    fn lookup(&self) -> HashMap<[u64; 2], usize> {
        (0..self.angles.len())
            .map(|i| {
                let p = self.point(i);
                (key(p), i)
            })
            .collect()
    }
    /// `(node, polar angle)` of the nodes that lie on a polygon segment but are not
    /// polygon points (segments split by the mesher).
    fn find_splits(
        &self,
        nodes: &[[f64; 3]],
        lookup: &HashMap<[u64; 2], usize>,
    ) -> Vec<(usize, f64)> {
        let n = self.angles.len();
        let mut max_gap: f64 = 0.0;
        for i in 0..n {
            let next = if i + 1 < n { self.angles[i + 1] } else { TAU };
            max_gap = max_gap.max(next - self.angles[i]);
        }
        let tol = 1e-9 * self.radius;
        let rmin = self.radius * (0.5 * max_gap).cos() - tol;
        let mut out = Vec::new();
        for (ni, p) in nodes.iter().enumerate() {
            let v = [p[0] - self.centre[0], p[1] - self.centre[1]];
            let u = (v[0] * v[0] + v[1] * v[1]).sqrt();
            if u < rmin || u > self.radius + tol || lookup.contains_key(&key([p[0], p[1]])) {
                continue;
            }
            let mut phi = v[1].atan2(v[0]);
            if phi < 0.0 {
                phi += TAU;
            }
            let i = self.segment_of(phi);
            let (a, b) = (self.point(i), self.point((i + 1) % n));
            let ab = [b[0] - a[0], b[1] - a[1]];
            let l = (ab[0] * ab[0] + ab[1] * ab[1]).sqrt();
            let dist = ((p[0] - a[0]) * ab[1] - (p[1] - a[1]) * ab[0]).abs() / l;
            if dist <= tol {
                out.push((ni, phi));
            }
        }
        out
    }
    fn add_angles(&mut self, extra: &[f64]) {
        self.angles.extend_from_slice(extra);
        self.angles.sort_by(f64::total_cmp);
        self.angles.dedup();
    }
}

fn key(p: [f64; 2]) -> [u64; 2] {
    [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits()]
}

/// Per-dome data for the mesher.
struct DomeGeo {
    centre: [f64; 2],
    cap: Cap,
    chamber: Option<Cap>,
    /// Radius of the apex hexagon in the parameter plane.
    apex_hex: f64,
}

struct Sizes {
    base: f64,
    dome: f64,
    rim: f64,
    /// Size at the dome apex (dome caps only, not chambers).
    apex: Option<f64>,
    /// Horizontal radius of the apex circle: the apex size holds over the whole disk it
    /// bounds (see [`cap_param_size`]).
    apex_circle: Option<f64>,
}

impl Sizes {
    /// Physical size on a cap at geodesic distance `d` from its rim.
    fn on_cap(&self, d: f64) -> f64 {
        self.dome.min(self.rim + GRADING * d)
    }
}

/// Target PARAMETER-plane size on the dome cap chart (physical size / chart stretch).
fn cap_param_size(cap: &Cap, sizes: &Sizes, u: f64) -> f64 {
    let to_rim = cap.distance_to_rim(u);
    let mut size = sizes.on_cap(to_rim);
    if let Some(apex) = sizes.apex {
        // Graded from the apex circle, not from the apex: the elements along that circle
        // (the edge of an indenter patch, where the curvature jumps) then have the apex size
        // on every mesh. Graded from the apex, their size was `apex + GRADING * s_circle`,
        // which hardly shrinks with the mesh size, so the patch edge was not refined.
        let reach = sizes
            .apex_circle
            .and_then(|r| cap.chart_parameter_of_radius(r))
            .map_or(0.0, |uc| cap.arc_length() - cap.distance_to_rim(uc));
        size = size.min(apex + GRADING * (cap.arc_length() - to_rim - reach).max(0.0));
    }
    size / cap.chart_stretch(u)
}

/// Parameter-plane size field of the sheet part: identity chart on the flat sheet,
/// conformal cap chart inside each dome base disk (see [`mesh_design`]).
fn sheet_size(domes: &[DomeGeo], sizes: &Sizes, p: [f64; 2]) -> f64 {
    let mut dmin = f64::INFINITY;
    let mut in_chamber = false;
    for g in domes {
        let v = [p[0] - g.centre[0], p[1] - g.centre[1]];
        let u = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if u < g.cap.radius {
            let mut h = cap_param_size(&g.cap, sizes, u);
            if u <= g.apex_hex * (1.0 + 1e-9) {
                h = h.min(g.apex_hex);
            }
            return h;
        }
        dmin = dmin.min(u - g.cap.radius);
        if let Some(c) = &g.chamber {
            dmin = dmin.min((u - c.radius).abs());
            in_chamber |= u < c.radius;
        }
    }
    let cap = if in_chamber { sizes.dome } else { sizes.base };
    cap.min(sizes.rim + GRADING * dmin)
}

/// Maps a parameter-plane point of the cap chart centred at `centre` to 3D.
fn chart_point(cap: &Cap, centre: [f64; 2], p: [f64; 2]) -> [f64; 3] {
    let v = [p[0] - centre[0], p[1] - centre[1]];
    let u = (v[0] * v[0] + v[1] * v[1]).sqrt();
    let (r, z) = cap.chart(u);
    if u > 0.0 {
        [centre[0] + v[0] * r / u, centre[1] + v[1] * r / u, z]
    } else {
        [centre[0], centre[1], z]
    }
}

/// Meshes `design` into a conforming, graded triangle mesh of its shell mid-surfaces.
///
/// # Method
/// * **Charts.** Each part is meshed in a planar parameter domain by
///   [`manta_mesh::mesh_planar`] and mapped to 3D. The flat sheet uses the identity; the
///   base disk `|p - c| <= R` of each dome is mapped onto the cap by the conformal
///   (stereographic) chart of [`Cap::chart`], `tan(theta/2) = h u / R^2`, which maps the
///   rim `u = R` onto itself with stretch 1, so the sheet chart is continuous (with
///   continuous stretch) across the base circle and the outline is unchanged. Being
///   conformal, the chart preserves angles: an isotropic planar mesh stays isotropic on
///   tall caps (the paper's `h = 6.5`, `R = 8`, rim slope `tan(alpha) ~ 4.6`). (An
///   arc-length / geodesic-polar chart would compress the rim circumferentially by
///   `R / S`, i.e. a 1.4 : 1 anisotropy at `h = 6.5`, costing ~10 degrees of minimum angle.)
///   Each chamber cap is meshed in its own parameter disk `|p - c| <= Rc` with the same
///   chart; its boundary polygon is made of exactly the points of the sheet's chamber
///   circle, so those nodes are shared (the junction edges then belong to 3 triangles:
///   the mesh is intentionally non-manifold there; each part alone is manifold).
/// * **Conformity.** Every base circle `r = R` and chamber circle `r = Rc` is a constraint
///   polygon whose vertices lie exactly on the circle (`c + r (cos phi, sin phi)`), so the
///   circles are chains of mesh edges with nodes exactly on them at `z = 0`. If the mesher
///   splits a circle segment (Delaunay encroachment), the split node is moved onto the
///   circle; a chamber-circle split made while meshing the chamber part is inserted into
///   the sheet by splitting the (two) sheet triangles on that segment, so both parts
///   carry exactly the same chamber-circle nodes. With [`Sizing::apex_circle`] the circle
///   at that horizontal radius around each apex is a constraint as well (in the chart, a
///   concentric circle of radius [`Cap::chart_parameter_of_radius`]), so an indenter
///   patch covers the same disk on every mesh.
/// * **Grading.** Physical size `min(cap, rim + 0.3 d)` ([`Sizing`], [`GRADING`]), `d` =
///   distance (geodesic on caps) to the nearest circle, with `rim` clamped to
///   `min(rim, dome, base)`; converted to the parameter plane by dividing by the chart
///   stretch `lambda(u) = (1 + T^2)/(1 + tau^2)`. Circles get `max(12, ceil(2 pi r / rim))`
///   segments.
/// * **Apex.** A small regular hexagonal hole (radius = the parameter size at the apex,
///   at most `R/4`) is left around each dome centre and fan-filled from a node exactly at
///   the centre, which becomes the apex node `(c, h)`.
/// * **Orientation.** All triangles are counter-clockwise in the parameter plane, i.e.
///   normals `+z` on the flat sheet and pointing away from the sphere centre (up /
///   outward) on dome and chamber caps; the sheet normal is continuous.
///
/// Deterministic: the same design and sizing give an identical mesh.
///
/// # Errors
/// [`DesignError::Invalid`] for an invalid design or sizing, [`DesignError::Mesh`] if the
/// mesher fails (e.g. `max_nodes` exceeded).
pub fn mesh_design(design: &SheetDesign, sizing: &Sizing) -> Result<DesignMesh, DesignError> {
    design.validate()?;
    sizing.validate()?;
    let sizes = mesh_sizes(sizing);
    check_node_estimate(design, sizing, &sizes)?;
    let (domes, apex_params) = dome_geometries(design, sizing, &sizes)?;
    let mut circles = Circles::of(&domes, &apex_params, &sizes);
    let mut sheet = mesh_sheet(design, sizing, &domes, &sizes, &circles)?;
    // Circle segments split by the mesher: move the split node onto the circle.
    for c in circles
        .rims
        .iter_mut()
        .chain(circles.chambers.iter_mut().flatten())
        .chain(circles.apex.iter_mut())
    {
        let splits = c.find_splits(&sheet.nodes, &c.lookup());
        let phis: Vec<f64> = splits.iter().map(|s| s.1).collect();
        for (i, phi) in splits {
            let p = c.at(phi);
            sheet.nodes[i] = [p[0], p[1], 0.0];
        }
        c.add_angles(&phis);
    }
    let apex_nodes = fill_apex_holes(&mut sheet, &domes)?;
    let chambers = mesh_chambers(sizing, &domes, &sizes, &mut circles.chambers, &mut sheet)?;
    let parts = Parts {
        design,
        domes: &domes,
        rims: &circles.rims,
        chamber_circles: &circles.chambers,
        sheet,
        chambers,
        apex_nodes,
    };
    assemble(parts, sizing)
}

/// The mesher's sizes of `sizing` (refined), the circle size clamped to the sizes of the
/// regions it borders.
fn mesh_sizes(sizing: &Sizing) -> Sizes {
    let (base, dome_s, rim) = sizing.effective();
    // The circle size cannot exceed the sizes of the regions it borders.
    let rim = rim.min(dome_s).min(base);
    Sizes {
        base,
        dome: dome_s,
        rim,
        apex: sizing.apex.map(|a| a * sizing.refinement),
        apex_circle: sizing.apex_circle,
    }
}

/// Refuses sizes whose mesh would have far more than `sizing.max_nodes` nodes, before
/// meshing.
fn check_node_estimate(
    design: &SheetDesign,
    sizing: &Sizing,
    sizes: &Sizes,
) -> Result<(), DesignError> {
    let (base, dome_s, rim) = (sizes.base, sizes.dome, sizes.rim);
    // Cheap a-priori node estimate (equilateral triangles: 1.155 / h^2 nodes per mm^2).
    let mut est = design.outline_area() * 1.155 / (base.min(dome_s) * base.min(dome_s));
    for d in &design.domes {
        let mut a = d.cap().area();
        if let Some(c) = &d.chamber {
            a += c.cap().area();
        }
        est += a * 1.155 / (rim * rim);
    }
    if !(est < 50.0 * sizing.max_nodes as f64 + 1e4) {
        return Err(DesignError::invalid(
            "sizing",
            format!("{sizing:?}"),
            format!(
                "sizes giving at most about max_nodes = {} nodes (estimate: {est:.3e})",
                sizing.max_nodes
            ),
        ));
    }
    Ok(())
}

/// The mesher's data of every dome, and the chart parameter of its apex circle (with
/// [`Sizing::apex_circle`]; an error when that circle is not well inside the dome).
fn dome_geometries(
    design: &SheetDesign,
    sizing: &Sizing,
    sizes: &Sizes,
) -> Result<(Vec<DomeGeo>, Vec<Option<f64>>), DesignError> {
    let mut apex_params: Vec<Option<f64>> = Vec::with_capacity(design.domes.len());
    let mut domes = Vec::with_capacity(design.domes.len());
    for (i, d) in design.domes.iter().enumerate() {
        let cap = d.cap();
        let h0 = cap_param_size(&cap, sizes, 0.0);
        let apex_circle = match sizing.apex_circle {
            None => None,
            Some(r) => match cap.chart_parameter_of_radius(r) {
                Some(u) if u < 0.9 * cap.radius => Some(u),
                _ => {
                    return Err(DesignError::invalid(
                        "sizing.apex_circle",
                        r,
                        format!(
                            "a radius whose circle lies well inside dome[{i}] (chart parameter \
                             < 0.9 R = {:.4} mm)",
                            0.9 * cap.radius
                        ),
                    ))
                }
            },
        };
        // The apex hexagon must lie well inside the apex circle.
        let hex_limit = apex_circle.map_or(f64::INFINITY, |u| 0.4 * u);
        domes.push(DomeGeo {
            centre: d.centre,
            cap,
            chamber: d.chamber.map(|c| c.cap()),
            apex_hex: h0.min(0.25 * cap.radius).min(hex_limit),
        });
        apex_params.push(apex_circle);
    }
    Ok((domes, apex_params))
}

/// The constraint circles in the parameter plane.
struct Circles {
    /// Base circle of each dome.
    rims: Vec<Circle>,
    /// Chamber circle of each dome that has a chamber.
    chambers: Vec<Option<Circle>>,
    /// Apex circle of each dome (with [`Sizing::apex_circle`]).
    apex: Vec<Circle>,
}

impl Circles {
    /// Uniform circles of `domes`: base and chamber circles at the circle size, apex circles
    /// (at the chart parameters `apex_params`) at the cap's size there.
    fn of(domes: &[DomeGeo], apex_params: &[Option<f64>], sizes: &Sizes) -> Circles {
        let rim = sizes.rim;
        let rims: Vec<Circle> = domes
            .iter()
            .map(|g| Circle::uniform(g.centre, g.cap.radius, rim))
            .collect();
        let chambers: Vec<Option<Circle>> = domes
            .iter()
            .map(|g| {
                g.chamber
                    .as_ref()
                    .map(|c| Circle::uniform(g.centre, c.radius, rim))
            })
            .collect();
        let apex: Vec<Circle> = domes
            .iter()
            .zip(apex_params)
            .filter_map(|(g, u)| {
                u.map(|u| Circle::uniform(g.centre, u, cap_param_size(&g.cap, sizes, u)))
            })
            .collect();
        Circles {
            rims,
            chambers,
            apex,
        }
    }
}

/// The sheet part meshed in the parameter plane: the circles as constraints, a hexagonal
/// hole around each dome centre, a non-convex outline inside a frame discarded afterwards.
fn mesh_sheet(
    design: &SheetDesign,
    sizing: &Sizing,
    domes: &[DomeGeo],
    sizes: &Sizes,
    circles: &Circles,
) -> Result<TriMesh, DesignError> {
    let size_fn = |p: [f64; 2]| sheet_size(domes, sizes, p);
    let mut constraints = Vec::new();
    let mut holes = Vec::new();
    constraints.extend(circles.apex.iter().map(Circle::polygon));
    for (d, g) in domes.iter().enumerate() {
        constraints.push(circles.rims[d].polygon());
        if let Some(c) = &circles.chambers[d] {
            constraints.push(c.polygon());
        }
        let a = g.apex_hex;
        holes.push(
            (0..6)
                .map(|k| {
                    let t = PI / 3.0 * k as f64;
                    [g.centre[0] + a * t.cos(), g.centre[1] + a * t.sin()]
                })
                .collect(),
        );
    }
    // A non-convex outline is meshed as a constraint inside a slightly larger box (the
    // frame outside the outline is discarded afterwards): the Delaunay refinement works
    // on the convex hull, and hull edges forming small angles with the outline would
    // otherwise make it refine without end.
    let convex = is_convex(&design.outline);
    let outer = if convex {
        design.outline.clone()
    } else {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in &design.outline {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let w = 2.0 * sizes.base;
        constraints.push(design.outline.clone());
        vec![
            [lo[0] - w, lo[1] - w],
            [hi[0] + w, lo[1] - w],
            [hi[0] + w, hi[1] + w],
            [lo[0] - w, hi[1] + w],
        ]
    };
    let domain = PlanarDomain {
        outer,
        holes,
        constraints,
    };
    let mut sheet = mesh_planar(&domain, &size_fn, sizing.max_nodes)?;
    if !convex {
        sheet = keep_inside(&sheet, &design.outline);
    }
    Ok(sheet)
}

/// Apex: fan-fills the hexagonal hole around each dome centre from a new node at the
/// centre; the apex node of each dome.
fn fill_apex_holes(sheet: &mut TriMesh, domes: &[DomeGeo]) -> Result<Vec<usize>, DesignError> {
    let mut apex_nodes = Vec::with_capacity(domes.len());
    let topo = Topology::new(sheet)?;
    let loops = topo.boundary_loops();
    for (d, g) in domes.iter().enumerate() {
        let lim = g.apex_hex * (1.0 + 1e-9);
        let within = |n: usize| {
            let q = sheet.nodes[n];
            ((q[0] - g.centre[0]).powi(2) + (q[1] - g.centre[1]).powi(2)).sqrt() <= lim
        };
        let Some(lp) = loops.iter().find(|l| l.iter().all(|&n| within(n))) else {
            return Err(DesignError::Assembly(format!(
                "apex hole of dome[{d}] not found in the sheet mesh"
            )));
        };
        let apex = sheet.nodes.len();
        sheet.nodes.push([g.centre[0], g.centre[1], 0.0]);
        apex_nodes.push(apex);
        let m = lp.len();
        for k in 0..m {
            let (a, b) = (lp[k], lp[(k + 1) % m]);
            let (pa, pb) = (sheet.nodes[a], sheet.nodes[b]);
            let o = (pa[0] - g.centre[0]) * (pb[1] - g.centre[1])
                - (pa[1] - g.centre[1]) * (pb[0] - g.centre[0]);
            sheet
                .triangles
                .push(if o > 0.0 { [apex, a, b] } else { [apex, b, a] });
        }
    }
    Ok(apex_nodes)
}

/// The chamber part of every dome that has one (`None` otherwise), each meshed in its own
/// parameter disk within what is left of the node budget; circle segments it splits are
/// split in `sheet` too.
fn mesh_chambers(
    sizing: &Sizing,
    domes: &[DomeGeo],
    sizes: &Sizes,
    chamber_circles: &mut [Option<Circle>],
    sheet: &mut TriMesh,
) -> Result<Vec<Option<TriMesh>>, DesignError> {
    let mut chambers: Vec<Option<TriMesh>> = Vec::with_capacity(domes.len());
    let mut used = sheet.nodes.len();
    for (d, g) in domes.iter().enumerate() {
        let (Some(ccap), Some(circle)) = (&g.chamber, chamber_circles[d].as_mut()) else {
            chambers.push(None);
            continue;
        };
        let domain = PlanarDomain {
            outer: circle.polygon(),
            holes: Vec::new(),
            constraints: Vec::new(),
        };
        let ccap = *ccap;
        let centre = g.centre;
        let sizes = &Sizes {
            apex: None,
            ..*sizes
        };
        let f = move |p: [f64; 2]| {
            let u = ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt();
            cap_param_size(&ccap, sizes, u.min(ccap.radius))
        };
        let budget = sizing.max_nodes.saturating_sub(used).max(3);
        let mut m = mesh_planar(&domain, &f, budget)?;
        used += m.nodes.len();
        let splits = circle.find_splits(&m.nodes, &circle.lookup());
        if !splits.is_empty() {
            // Project onto the circle and split the matching sheet edges.
            let mut phis: Vec<f64> = splits.iter().map(|s| s.1).collect();
            phis.sort_by(f64::total_cmp);
            split_sheet_circle(d, circle, &phis, sheet)?;
            for (i, phi) in splits {
                let p = circle.at(phi);
                m.nodes[i] = [p[0], p[1], 0.0];
            }
            circle.add_angles(&phis);
        }
        chambers.push(Some(m));
    }
    Ok(chambers)
}

/// Inserts the chamber-circle splits at the sorted polar angles `phis` (made while meshing
/// the chamber part of dome `d`) into `sheet`, by splitting the sheet triangles on each
/// split segment of `circle`.
fn split_sheet_circle(
    d: usize,
    circle: &Circle,
    phis: &[f64],
    sheet: &mut TriMesh,
) -> Result<(), DesignError> {
    let sheet_lookup: HashMap<[u64; 2], usize> = sheet
        .nodes
        .iter()
        .enumerate()
        .map(|(i, q)| (key([q[0], q[1]]), i))
        .collect();
    let n = circle.angles.len();
    let mut groups: Vec<(usize, Vec<f64>)> = Vec::new();
    for &phi in phis {
        let seg = circle.segment_of(phi);
        match groups.last_mut() {
            Some((s, v)) if *s == seg => v.push(phi),
            _ => groups.push((seg, vec![phi])),
        }
    }
    for (seg, group) in &groups {
        let node_of = |i: usize| sheet_lookup.get(&key(circle.point(i))).copied();
        let (Some(a), Some(b)) = (node_of(*seg), node_of((seg + 1) % n)) else {
            return Err(DesignError::Assembly(format!(
                "chamber circle of dome[{d}]: segment {seg} not found in the sheet"
            )));
        };
        let mids: Vec<usize> = group
            .iter()
            .map(|&phi| {
                let p = circle.at(phi);
                sheet.nodes.push([p[0], p[1], 0.0]);
                sheet.nodes.len() - 1
            })
            .collect();
        if split_edge(&mut sheet.triangles, a, b, &mids) == 0 {
            return Err(DesignError::Assembly(format!(
                "chamber circle of dome[{d}]: sheet edge ({a}, {b}) not found"
            )));
        }
    }
    Ok(())
}

/// True if the polygon is (weakly) convex.
fn is_convex(p: &[[f64; 2]]) -> bool {
    let n = p.len();
    let (mut pos, mut neg) = (false, false);
    for i in 0..n {
        let (a, b, c) = (p[i], p[(i + 1) % n], p[(i + 2) % n]);
        let o = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        pos |= o > 0.0;
        neg |= o < 0.0;
    }
    !(pos && neg)
}

/// The triangles of `m` whose centroid is inside `outline`, with unused nodes dropped
/// (node order kept).
fn keep_inside(m: &TriMesh, outline: &[[f64; 2]]) -> TriMesh {
    let tris: Vec<[usize; 3]> = m
        .triangles
        .iter()
        .filter(|t| {
            let c = [
                (m.nodes[t[0]][0] + m.nodes[t[1]][0] + m.nodes[t[2]][0]) / 3.0,
                (m.nodes[t[0]][1] + m.nodes[t[1]][1] + m.nodes[t[2]][1]) / 3.0,
            ];
            point_in_polygon(c, outline)
        })
        .copied()
        .collect();
    let mut index = vec![usize::MAX; m.nodes.len()];
    for t in &tris {
        for &v in t {
            index[v] = 0;
        }
    }
    let mut nodes = Vec::new();
    for (i, q) in m.nodes.iter().enumerate() {
        if index[i] == 0 {
            index[i] = nodes.len();
            nodes.push(*q);
        }
    }
    TriMesh {
        nodes,
        triangles: tris.iter().map(|t| t.map(|v| index[v])).collect(),
    }
}

/// Replaces every triangle containing the edge `a`-`b` by the fan from its opposite
/// vertex over `a, mids..., b` (orientation kept). Returns the number of triangles split.
fn split_edge(tris: &mut Vec<[usize; 3]>, a: usize, b: usize, mids: &[usize]) -> usize {
    let mut out = Vec::with_capacity(tris.len() + 2 * mids.len());
    let mut count = 0;
    for t in tris.iter() {
        let k = (0..3).find(|&k| {
            let (s, e) = (t[k], t[(k + 1) % 3]);
            (s == a && e == b) || (s == b && e == a)
        });
        let Some(k) = k else {
            out.push(*t);
            continue;
        };
        count += 1;
        let (s, q) = (t[k], t[(k + 2) % 3]);
        let mut seq = Vec::with_capacity(mids.len() + 2);
        seq.push(a);
        seq.extend_from_slice(mids);
        seq.push(b);
        if s != a {
            seq.reverse();
        }
        for w in seq.windows(2) {
            out.push([w[0], w[1], q]);
        }
    }
    *tris = out;
    count
}

/// The meshed parts of a design before they are joined: the sheet in its parameter plane,
/// the chambers, the circles that join them and the apex nodes.
struct Parts<'a> {
    design: &'a SheetDesign,
    domes: &'a [DomeGeo],
    rims: &'a [Circle],
    chamber_circles: &'a [Option<Circle>],
    sheet: TriMesh,
    chambers: Vec<Option<TriMesh>>,
    apex_nodes: Vec<usize>,
}

/// The vertices of the base and chamber circles by their parameter-plane position.
struct CircleLookups {
    rims: Vec<HashMap<[u64; 2], usize>>,
    chambers: Vec<Option<HashMap<[u64; 2], usize>>>,
}

impl CircleLookups {
    fn of(rims: &[Circle], chamber_circles: &[Option<Circle>]) -> Self {
        CircleLookups {
            rims: rims.iter().map(Circle::lookup).collect(),
            chambers: chamber_circles
                .iter()
                .map(|c| c.as_ref().map(Circle::lookup))
                .collect(),
        }
    }
}

/// The sheet's nodes in 3-D and the sheet node of every base- and chamber-circle vertex.
struct LiftedSheet {
    nodes: Vec<[f64; 3]>,
    rim_nodes: Vec<Vec<usize>>,
    chamber_rim_nodes: Vec<Vec<usize>>,
}

/// The joined mesh while the chambers are added: nodes, triangles, their part and region,
/// and each chamber's cavity triangles.
struct Joined {
    nodes: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
    part: Vec<usize>,
    region: Vec<usize>,
    cavities: Vec<(usize, Vec<[usize; 3]>)>,
}

/// Joins the parts into the design mesh: the sheet lifted onto its dome caps, the chambers
/// attached at their circles, the parts, regions, cavities and outline recorded.
fn assemble(parts: Parts<'_>, sizing: &Sizing) -> Result<DesignMesh, DesignError> {
    let lookups = CircleLookups::of(parts.rims, parts.chamber_circles);
    let lifted = lift_sheet_nodes(&parts, &lookups)?;
    let n_sheet_nodes = lifted.nodes.len();
    let sheet = &parts.sheet;
    let mut joined = Joined {
        nodes: lifted.nodes,
        triangles: sheet.triangles.clone(),
        part: vec![0usize; sheet.triangles.len()],
        region: sheet_regions(sheet, parts.domes),
        cavities: chamber_cavities(sheet, parts.domes),
    };
    join_chambers(&parts, &lookups, &lifted.chamber_rim_nodes, &mut joined)?;
    if joined.nodes.len() > sizing.max_nodes {
        return Err(DesignError::Mesh(
            manta_mesh::MeshError::NodeBudgetExceeded {
                max_nodes: sizing.max_nodes,
                needed: joined.nodes.len(),
                stage: "design assembly",
            },
        ));
    }
    let mesh = TriMesh::new(joined.nodes, joined.triangles);
    let outline_nodes = outline_nodes(parts.design, &mesh, n_sheet_nodes, sheet)?;
    let cavities = joined
        .cavities
        .into_iter()
        .map(|(d, triangles)| CavityMesh {
            dome: d,
            inlet: parts.design.domes[d].inlet,
            triangles,
        })
        .collect();
    let quality = mesh.quality();
    Ok(DesignMesh {
        min_angle_deg: quality.min_angle_deg,
        quality,
        mesh,
        part: joined.part,
        region: joined.region,
        cavities,
        apex_nodes: parts.apex_nodes,
        outline_nodes,
        rim_nodes: lifted.rim_nodes,
        chamber_rim_nodes: lifted.chamber_rim_nodes,
    })
}

/// The sheet's parameter-plane nodes in 3-D: circle vertices stay in the plane (and are
/// recorded), nodes inside a dome's base circle go onto its cap, the others stay flat.
fn lift_sheet_nodes(
    parts: &Parts<'_>,
    lookups: &CircleLookups,
) -> Result<LiftedSheet, DesignError> {
    let (sheet, domes) = (&parts.sheet, parts.domes);
    let nd = domes.len();
    let mut rim_nodes: Vec<Vec<usize>> = parts
        .rims
        .iter()
        .map(|c| vec![usize::MAX; c.angles.len()])
        .collect();
    let mut chamber_rim_nodes: Vec<Vec<usize>> = parts
        .chamber_circles
        .iter()
        .map(|c| {
            c.as_ref()
                .map_or(Vec::new(), |c| vec![usize::MAX; c.angles.len()])
        })
        .collect();
    let mut nodes = Vec::with_capacity(sheet.nodes.len());
    'node: for (ni, q) in sheet.nodes.iter().enumerate() {
        let p = [q[0], q[1]];
        let k = key(p);
        for d in 0..nd {
            if let Some(&i) = lookups.rims[d].get(&k) {
                rim_nodes[d][i] = ni;
                nodes.push([p[0], p[1], 0.0]);
                continue 'node;
            }
            if let Some(&i) = lookups.chambers[d].as_ref().and_then(|l| l.get(&k)) {
                chamber_rim_nodes[d][i] = ni;
                nodes.push([p[0], p[1], 0.0]);
                continue 'node;
            }
        }
        for g in domes {
            let u = ((p[0] - g.centre[0]).powi(2) + (p[1] - g.centre[1]).powi(2)).sqrt();
            if u < g.cap.radius {
                nodes.push(chart_point(&g.cap, g.centre, p));
                continue 'node;
            }
        }
        nodes.push([p[0], p[1], 0.0]);
    }
    if rim_nodes
        .iter()
        .chain(&chamber_rim_nodes)
        .flatten()
        .any(|&n| n == usize::MAX)
    {
        return Err(DesignError::Assembly(
            "a base/chamber circle vertex is missing from the sheet mesh".into(),
        ));
    }
    Ok(LiftedSheet {
        nodes,
        rim_nodes,
        chamber_rim_nodes,
    })
}

/// The region of every sheet triangle from its parameter-plane centroid: 0 flat sheet,
/// `1 + d` the cap of dome `d` (a base circle is a chain of mesh edges, so no triangle
/// straddles it).
fn sheet_regions(sheet: &TriMesh, domes: &[DomeGeo]) -> Vec<usize> {
    sheet
        .triangles
        .iter()
        .map(|t| {
            let c = [0, 1].map(|k| t.iter().map(|&n| sheet.nodes[n][k]).sum::<f64>() / 3.0);
            domes
                .iter()
                .position(|g| {
                    (c[0] - g.centre[0]).powi(2) + (c[1] - g.centre[1]).powi(2)
                        < g.cap.radius * g.cap.radius
                })
                .map_or(0, |d| 1 + d)
        })
        .collect()
}

/// The sheet triangles inside each chamber circle (dome cap + annulus: all three
/// parameter-plane vertices within `r <= Rc`, the circle a chain of mesh edges), reversed to
/// face the cavity, per dome with a chamber.
fn chamber_cavities(sheet: &TriMesh, domes: &[DomeGeo]) -> Vec<(usize, Vec<[usize; 3]>)> {
    let mut cavities = Vec::new();
    for (d, g) in domes.iter().enumerate() {
        let Some(cc) = &g.chamber else { continue };
        let lim = cc.radius * (1.0 + 1e-12);
        let inside = |n: usize| {
            let q = sheet.nodes[n];
            ((q[0] - g.centre[0]).powi(2) + (q[1] - g.centre[1]).powi(2)).sqrt() <= lim
        };
        let tris: Vec<[usize; 3]> = sheet
            .triangles
            .iter()
            .filter(|t| t.iter().all(|&n| inside(n)))
            .map(|t| [t[0], t[2], t[1]])
            .collect();
        cavities.push((d, tris));
    }
    cavities
}

/// Adds each chamber part: its boundary nodes are the sheet's chamber-circle nodes, its
/// other nodes go onto the chamber cap; its triangles join the dome's cavity.
fn join_chambers(
    parts: &Parts<'_>,
    lookups: &CircleLookups,
    chamber_rim_nodes: &[Vec<usize>],
    joined: &mut Joined,
) -> Result<(), DesignError> {
    let nd = parts.domes.len();
    for (d, m) in parts.chambers.iter().enumerate() {
        let (Some(m), Some(circle), Some(ccap), Some(lookup)) = (
            m,
            &parts.chamber_circles[d],
            &parts.domes[d].chamber,
            lookups.chambers[d].as_ref(),
        ) else {
            continue;
        };
        let mut index = Vec::with_capacity(m.nodes.len());
        for q in &m.nodes {
            let p = [q[0], q[1]];
            if let Some(&i) = lookup.get(&key(p)) {
                index.push(chamber_rim_nodes[d][i]);
            } else {
                let u =
                    ((p[0] - circle.centre[0]).powi(2) + (p[1] - circle.centre[1]).powi(2)).sqrt();
                if !(u < ccap.radius) {
                    return Err(DesignError::Assembly(format!(
                        "chamber[{d}] boundary node at {p:?} is not a chamber-circle vertex"
                    )));
                }
                index.push(joined.nodes.len());
                joined.nodes.push(chart_point(ccap, circle.centre, p));
            }
        }
        let first = joined.triangles.len();
        for t in &m.triangles {
            joined
                .triangles
                .push([index[t[0]], index[t[1]], index[t[2]]]);
            joined.part.push(1 + d);
            joined.region.push(1 + nd + d);
        }
        if let Some(cav) = joined.cavities.iter_mut().find(|c| c.0 == d) {
            cav.1.extend_from_slice(&joined.triangles[first..]);
        }
    }
    Ok(())
}

/// The outline nodes: the boundary loop of the sheet part (the only one), in the outline's
/// orientation, starting at the outline's first vertex.
fn outline_nodes(
    design: &SheetDesign,
    mesh: &TriMesh,
    n_sheet_nodes: usize,
    sheet: &TriMesh,
) -> Result<Vec<usize>, DesignError> {
    let sheet_mesh = TriMesh {
        nodes: mesh.nodes[..n_sheet_nodes].to_vec(),
        triangles: sheet.triangles.clone(),
    };
    let topo = Topology::new(&sheet_mesh)?;
    let loops = topo.boundary_loops();
    if loops.len() != 1 {
        return Err(DesignError::Assembly(format!(
            "the sheet part has {} boundary loops, expected 1 (the outline)",
            loops.len()
        )));
    }
    let mut outline_nodes = loops.into_iter().next().unwrap_or_default();
    if polygon_area(&design.outline) < 0.0 {
        outline_nodes.reverse();
    }
    let o0 = design.outline[0];
    if let Some(pos) = outline_nodes
        .iter()
        .position(|&n| mesh.nodes[n][0] == o0[0] && mesh.nodes[n][1] == o0[1])
    {
        outline_nodes.rotate_left(pos);
    }
    Ok(outline_nodes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_splits_detected_and_edges_split() {
        let mut c = Circle::uniform([1.0, 2.0], 3.0, 1.0);
        let n = c.angles.len();
        let (a, b) = (c.point(0), c.point(1));
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.0];
        let near = [mid[0] - 0.01, mid[1], 0.0];
        let nodes = vec![[a[0], a[1], 0.0], [b[0], b[1], 0.0], mid, near];
        let s = c.find_splits(&nodes, &c.lookup());
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].0, 2);
        assert_eq!(c.segment_of(s[0].1), 0);
        c.add_angles(&[s[0].1]);
        assert_eq!(c.angles.len(), n + 1);
        assert!(c.angles.windows(2).all(|w| w[0] < w[1]));
        let mut tris = vec![[0, 1, 5], [1, 0, 6], [5, 6, 7]];
        assert_eq!(split_edge(&mut tris, 0, 1, &[8, 9]), 2);
        assert_eq!(
            tris,
            vec![
                [0, 8, 5],
                [8, 9, 5],
                [9, 1, 5],
                [1, 9, 6],
                [9, 8, 6],
                [8, 0, 6],
                [5, 6, 7]
            ]
        );
    }
}
