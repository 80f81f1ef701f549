//! Deck -> [`ShellModel`] for one step.
//!
//! Elements: S3/S3R/STRI3 are manta's rotation-free Kirchhoff–Love triangle, S4/S4R are split
//! along the shorter diagonal, S6 contributes its corner triangle (mid-side nodes are left out
//! of the model). Materials: `*ELASTIC` is St. Venant–Kirchhoff (what CalculiX uses for linear
//! elasticity with NLGEOM; ABAQUS shells agree at small strain).
//!
//! Supports: DOFs 1-3 are prescribed displacements `u = lambda ubar`. The element has no
//! rotational DOFs, so DOFs 4-6 map onto the boundary edge condition: a boundary edge whose two
//! nodes both have the rotation about the edge direction fixed is clamped (tangent plane kept);
//! an edge whose nodes lie on the same XSYMM/YSYMM/ZSYMM plane gets the mirror condition. Fixed
//! rotations anywhere else cannot be mapped (warning), non-zero rotations are an error.
//!
//! Loads in step `k` ramp from the values at the end of step `k - 1` (dead part) to the new
//! values (part scaled by the load factor): `*CLOAD` forces, `*DLOAD P` pressures (follower
//! pressure with NLGEOM, reference-normal traction without), `*DLOAD GRAV`.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use manta_mesh::{MeshError, Topology, TriMesh};
use manta_model::{
    Cavity, CavityControl, EdgeCondition, Load, Material, ModelError, ShellModel, ShellSpec,
};

use crate::deck::{DLoadKind, Deck, Element, ElementKind, Step};
use crate::history::{dload_kind, Conditions};
use crate::step_loads::{
    mass_density, now_and_prev, one_amplitude, push_nodal_forces, ramped, Amplitudes,
};
use crate::InpError;

/// Edges whose two triangles meet at more than this angle (degrees) are folds (rigid kinks of
/// the deck's 6-DOF shell, e.g. a dome's base circle); smoother edges are fitted across. A
/// smooth surface meshed coarser than about a fifth of its radius of curvature would exceed it.
pub const FOLD_FEATURE_ANGLE_DEG: f64 = 20.0;

/// The shell model of a step with the id maps back to the deck.
pub struct ShellBuild {
    pub model: ShellModel,
    /// Deck node id of each model node.
    pub node_ids: Vec<i64>,
    pub index_of: HashMap<i64, usize>,
    /// Deck element id of each model triangle.
    pub triangle_elements: Vec<i64>,
    /// The amplitude the step's changing loads and displacements follow (`None`: ramp).
    pub amplitude: Option<String>,
    /// Model DOFs `3 n + c` whose prescribed value is non-zero in this step.
    pub prescribed_dofs: Vec<usize>,
    pub warnings: Vec<String>,
}

/// Mesh of the shell elements: used nodes (deck id order), triangles, owning element ids.
pub struct ShellMesh {
    pub mesh: TriMesh,
    pub node_ids: Vec<i64>,
    pub index_of: HashMap<i64, usize>,
    pub triangle_elements: Vec<i64>,
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum()
}

pub fn shell_mesh(deck: &Deck) -> Result<ShellMesh, InpError> {
    if deck.has_solids() {
        return Err(InpError::Model(
            "deck mixes C3D10 solids with shells: not supported".into(),
        ));
    }
    let mut used = BTreeSet::new();
    for e in &deck.elements {
        let corners = if e.kind == ElementKind::Tri6 {
            3
        } else {
            e.nodes.len()
        };
        for id in &e.nodes[..corners] {
            if !deck.nodes.contains_key(id) {
                return Err(InpError::at(
                    &e.at,
                    "ELEMENT",
                    format!("element {} uses undefined node {id}", e.id),
                ));
            }
            used.insert(*id);
        }
    }
    let node_ids: Vec<i64> = used.into_iter().collect();
    let index_of: HashMap<i64, usize> = node_ids
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k))
        .collect();
    let nodes: Vec<[f64; 3]> = node_ids.iter().map(|id| deck.nodes[id]).collect();
    let mut triangles = Vec::new();
    let mut triangle_elements = Vec::new();
    for e in &deck.elements {
        let n: Vec<usize> = e
            .nodes
            .iter()
            .take(if e.kind == ElementKind::Tri6 {
                3
            } else {
                e.nodes.len()
            })
            .map(|id| index_of[id])
            .collect();
        match e.kind {
            ElementKind::Tri3 | ElementKind::Tri6 => {
                triangles.push([n[0], n[1], n[2]]);
                triangle_elements.push(e.id);
            }
            ElementKind::Quad4 => {
                let (a, b, c, d) = (n[0], n[1], n[2], n[3]);
                if dist2(nodes[a], nodes[c]) <= dist2(nodes[b], nodes[d]) {
                    triangles.extend([[a, b, c], [a, c, d]]);
                } else {
                    triangles.extend([[a, b, d], [b, c, d]]);
                }
                triangle_elements.extend([e.id, e.id]);
            }
            ElementKind::Tet10 => unreachable!("solids rejected above"),
        }
    }
    if triangles.is_empty() {
        return Err(InpError::Model("deck has no shell elements".into()));
    }
    Ok(ShellMesh {
        mesh: TriMesh::new(nodes, triangles),
        node_ids,
        index_of,
        triangle_elements,
    })
}

/// Thickness, material and density of every triangle from the `*SHELL SECTION`s.
/// Thickness (mm), material and density (tonne/mm^3) per triangle.
type Sections = (Vec<f64>, Vec<Material>, Vec<f64>);

fn sections(deck: &Deck, sm: &ShellMesh) -> Result<Sections, InpError> {
    let mut by_element: HashMap<i64, (f64, Material, f64)> = HashMap::new();
    let mut section_of: HashMap<i64, &crate::deck::ShellSection> = HashMap::new();
    for s in &deck.shell_sections {
        let ids = deck.elsets.get(&s.elset).ok_or_else(|| {
            InpError::at(
                &s.at,
                "SHELL SECTION",
                format!("ELSET={} is not defined", s.elset),
            )
        })?;
        let m = deck.materials.get(&s.material).ok_or_else(|| {
            InpError::at(
                &s.at,
                "SHELL SECTION",
                format!("MATERIAL={} is not defined", s.material),
            )
        })?;
        let (e, nu) = m.elastic.ok_or_else(|| {
            InpError::at(
                &s.at,
                "SHELL SECTION",
                format!("material {} has no *ELASTIC", s.material),
            )
        })?;
        let mat = Material::StVenantKirchhoff {
            youngs: e,
            poisson: nu,
        };
        for &id in ids {
            if let Some(first) = section_of.insert(id, s) {
                return Err(InpError::at(
                    &s.at,
                    "SHELL SECTION",
                    format!(
                        "element {id} of ELSET={} already has the *SHELL SECTION of ELSET={} at {}: an element takes one section",
                        s.elset, first.elset, first.at
                    ),
                ));
            }
            by_element.insert(id, (s.thickness, mat, m.density.unwrap_or(0.0)));
        }
    }
    let mut t = Vec::new();
    let mut mats = Vec::new();
    let mut rho = Vec::new();
    for &id in &sm.triangle_elements {
        let (th, m, r) = by_element
            .get(&id)
            .ok_or_else(|| InpError::Model(format!("element {id} has no *SHELL SECTION")))?;
        t.push(*th);
        mats.push(*m);
        rho.push(*r);
    }
    Ok((t, mats, rho))
}

fn key(p: [f64; 3]) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// Element of the deck by id.
fn elements_by_id(deck: &Deck) -> HashMap<i64, &Element> {
    deck.elements.iter().map(|e| (e.id, e)).collect()
}

/// A mesh error of the model triangles in deck terms: element and node ids, the element line.
fn mesh_error(deck: &Deck, sm: &ShellMesh, e: MeshError) -> InpError {
    let by_id = elements_by_id(deck);
    let element = |t: usize| sm.triangle_elements.get(t).copied().unwrap_or(-1);
    let node = |k: usize| sm.node_ids.get(k).copied().unwrap_or(-1);
    let at = |t: usize, message: String| match by_id.get(&element(t)) {
        Some(el) => InpError::at(&el.at, "ELEMENT", message),
        None => InpError::Model(message),
    };
    match e {
        MeshError::DegenerateTriangle {
            triangle,
            nodes,
            area,
        } => at(
            triangle,
            format!(
                "element {}: its triangle of nodes {:?} has zero area ({area:e} mm^2)",
                element(triangle),
                nodes.map(node)
            ),
        ),
        MeshError::NonManifoldEdge {
            a,
            b,
            count,
            triangles,
        } => {
            let mut ids: Vec<i64> = triangles.iter().map(|&t| element(t)).collect();
            ids.dedup();
            at(
                triangles.last().copied().unwrap_or(0),
                format!(
                    "the edge of nodes {} and {} is shared by {count} shell triangles (elements {ids:?}); a shell edge joins at most two",
                    node(a),
                    node(b)
                ),
            )
        }
        MeshError::InconsistentOrientation { a, b, t1, t2 } => at(
            t2,
            format!(
                "elements {} and {} run through their common edge (nodes {} and {}) in the same direction: their normals disagree; reverse the node order of one of them",
                element(t1),
                element(t2),
                node(a),
                node(b)
            ),
        ),
        MeshError::NodeIndexOutOfRange { triangle, .. } => at(
            triangle,
            format!("element {}: node out of range", element(triangle)),
        ),
        other => InpError::Model(format!("shell mesh: {other}")),
    }
}

/// A model error in deck terms: `AtElement` names the deck element (and its line).
fn model_error(deck: &Deck, sm: &ShellMesh, step: &str, e: ModelError) -> InpError {
    match e {
        ModelError::AtElement { element, message } => {
            let id = sm.triangle_elements.get(element).copied().unwrap_or(-1);
            match elements_by_id(deck).get(&id) {
                Some(el) => InpError::at(
                    &el.at,
                    "ELEMENT",
                    format!("step {step}: element {id}: {message}"),
                ),
                None => InpError::Model(format!("step {step}: element {id}: {message}")),
            }
        }
        other => InpError::Model(format!("step {step}: {other}")),
    }
}

/// Model nodes with bitwise equal coordinates (the two faces of a cut, a slit) get apart by
/// one unit in the last place of their smallest coordinate, so that the edge rules, which
/// see positions only, tell their edges apart (else the faces share one edge condition:
/// a clamped face of a slit became a hinge, or the free face was clamped too). The change is
/// below the precision of any deck (1 ulp; `0.0` becomes 5e-324).
fn separate_coincident(nodes: &mut [[f64; 3]]) -> usize {
    let mut seen: std::collections::HashSet<[u64; 3]> = std::collections::HashSet::new();
    let mut moved = 0;
    for p in nodes.iter_mut() {
        if seen.insert(key(*p)) {
            continue;
        }
        let c = (0..3)
            .min_by(|&a, &b| p[a].abs().total_cmp(&p[b].abs()))
            .unwrap_or(0);
        while !seen.insert(key(*p)) {
            p[c] = f64::from_bits(if p[c] >= 0.0 {
                p[c].to_bits() + 1
            } else {
                p[c].to_bits() - 1
            });
        }
        moved += 1;
    }
    moved
}

/// A shell step being built: what its parts read (the deck, the step, the mesh, the sections,
/// the conditions) and what they gather on the way.
struct ShellStep<'a> {
    deck: &'a Deck,
    s: &'a Step,
    sm: ShellMesh,
    /// Thickness (mm) per triangle.
    thickness: Vec<f64>,
    /// Density (tonne/mm^3) per triangle.
    densities: Vec<f64>,
    /// Conditions in force at the end of this step and of the previous one.
    now: Conditions,
    prev: Conditions,
    warnings: Vec<String>,
    /// Boundary and load entries on nodes outside the model (S6 mid-side nodes).
    skipped: usize,
    amplitudes: Amplitudes,
}

/// The supports of a shell step: prescribed translations, and the edge conditions the fixed
/// rotations and symmetry planes make.
struct Supports {
    /// `(model node, component, value)` of DOFs 1-3.
    constraints: Vec<(usize, usize, f64)>,
    /// Model DOFs `3 n + c` whose prescribed value is non-zero.
    prescribed_dofs: Vec<usize>,
    edges: BoundaryEdgeRule,
}

/// Fixed rotations (DOFs 4-6) and symmetry plane (axis) of every model node, which decide the
/// condition of a boundary edge.
#[derive(Clone)]
struct BoundaryEdgeRule {
    rot_fixed: Vec<[bool; 3]>,
    symmetry: Vec<Option<usize>>,
}

impl BoundaryEdgeRule {
    /// Condition of the edge from node `a` at `pa` to node `b` at `pb`: the mirror condition
    /// when both lie on one symmetry plane, clamped when both fix the rotation about the edge
    /// direction, none otherwise.
    fn condition(&self, pa: [f64; 3], pb: [f64; 3], a: usize, b: usize) -> Option<EdgeCondition> {
        let (rot_fixed, symmetry) = (&self.rot_fixed, &self.symmetry);
        if let (Some(x), Some(y)) = (symmetry[a], symmetry[b]) {
            if x == y {
                let mut normal = [0.0; 3];
                normal[x] = 1.0;
                return Some(EdgeCondition::Symmetry { normal });
            }
        }
        let d = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
        let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let free: f64 = (0..3)
            .filter(|&c| !(rot_fixed[a][c] && rot_fixed[b][c]))
            .map(|c| d[c] * d[c])
            .sum();
        (l2 > 0.0 && free <= 1e-10 * l2).then_some(EdgeCondition::Clamped)
    }
}

/// Follower pressures (`*DLOAD P` with NLGEOM) gathered over the loaded triangles.
#[derive(Default)]
struct FollowerPressures {
    /// `(scaled, magnitude bits)` -> triangles, one cavity each.
    groups: BTreeMap<(bool, u64), Vec<[usize; 3]>>,
    /// Number of loaded triangles at each edge (an edge with one is on the surface's boundary).
    /// Edges of the follower-loaded triangles and how many triangles share each, in node
    /// order (so that an error names the same edge on every run).
    loaded_edges: BTreeMap<[usize; 2], usize>,
}

impl ShellStep<'_> {
    /// The supports of the conditions in force: DOFs 1-3 are prescribed translations, fixed
    /// DOFs 4-6 and symmetry planes go to the edge rule (a non-zero rotation is an error).
    fn supports(&mut self) -> Result<Supports, InpError> {
        let sm = &self.sm;
        let nn = sm.node_ids.len();
        let mut constraints = Vec::new();
        let mut prescribed_dofs = Vec::new();
        let mut rot_fixed = vec![[false; 3]; nn];
        for (&(id, d), f) in &self.now.fixed {
            let Some(&k) = sm.index_of.get(&id) else {
                self.skipped += 1;
                continue;
            };
            if d <= 3 {
                constraints.push((k, d - 1, f.value));
                if f.value != 0.0 {
                    prescribed_dofs.push(3 * k + d - 1);
                    self.amplitudes.insert(f.amplitude.clone());
                }
            } else {
                if f.value != 0.0 {
                    return Err(InpError::at(&f.at, "BOUNDARY", format!(
                        "non-zero rotation {} on DOF {d} of node {id} cannot be mapped: manta's shell triangle is rotation-free (rotations follow from the displacements)",
                        f.value
                    )));
                }
                rot_fixed[k][d - 4] = true;
            }
        }
        let mut symmetry: Vec<Option<usize>> = vec![None; nn];
        for (&id, &axis) in &self.now.symmetry {
            if let Some(&k) = sm.index_of.get(&id) {
                symmetry[k] = Some(axis);
            }
        }
        Ok(Supports {
            constraints,
            prescribed_dofs,
            edges: BoundaryEdgeRule {
                rot_fixed,
                symmetry,
            },
        })
    }

    /// Warns of the fixed rotations that no boundary edge condition uses: the rotation-free
    /// shell cannot hold them.
    fn warn_unmapped_rotations(&mut self, rule: &BoundaryEdgeRule) -> Result<(), InpError> {
        let sm = &self.sm;
        let nn = sm.node_ids.len();
        let topology = Topology::new(&sm.mesh).map_err(|e| mesh_error(self.deck, sm, e))?;
        let mut mapped = vec![false; nn];
        for e in topology.boundary_edges() {
            let [a, b] = topology.edges[e];
            if rule
                .condition(sm.mesh.nodes[a], sm.mesh.nodes[b], a, b)
                .is_some()
            {
                mapped[a] = true;
                mapped[b] = true;
            }
        }
        let unmapped: Vec<i64> = (0..nn)
            .filter(|&k| rule.rot_fixed[k].iter().any(|&f| f) && !mapped[k])
            .map(|k| sm.node_ids[k])
            .collect();
        if !unmapped.is_empty() {
            self.warnings.push(format!(
                "step {}: fixed rotations (DOF 4-6) of {} node(s) (e.g. node {}) cannot be mapped onto the rotation-free shell: they are not on a boundary edge whose tangent rotation they fix, and are ignored",
                self.s.name,
                unmapped.len(),
                unmapped[0]
            ));
        }
        Ok(())
    }

    /// The model's spec before the loads: sections, mass density, the prescribed translations,
    /// the folds, and the edge rule found by node position.
    fn spec(
        &mut self,
        materials: Vec<Material>,
        constraints: Vec<(usize, usize, f64)>,
        rule: BoundaryEdgeRule,
    ) -> ShellSpec {
        let sm = &self.sm;
        let positions: HashMap<[u64; 3], usize> = sm
            .mesh
            .nodes
            .iter()
            .enumerate()
            .map(|(k, &p)| (key(p), k))
            .collect();
        let mut spec = ShellSpec::new(sm.mesh.clone(), self.thickness[0], materials[0]);
        spec.thickness = self.thickness.clone();
        spec.material = materials;
        spec.density = mass_density(&self.densities, "", &mut self.warnings);
        spec.constraints = constraints;
        // A kink of a 6-DOF shell mesh is rigid; the rotation-free element needs it as a fold.
        spec.detect_folds(FOLD_FEATURE_ANGLE_DEG);
        spec.edge_rules.push(Box::new(move |pa, pb| {
            let a = *positions.get(&key(pa))?;
            let b = *positions.get(&key(pb))?;
            rule.condition(pa, pb, a, b)
        }));
        spec
    }

    /// `*DLOAD`s on the triangles of their elements: gravity and (without NLGEOM) pressure as
    /// area loads, follower pressures (NLGEOM) as cavities.
    fn distributed_loads(&mut self, spec: &mut ShellSpec) -> Result<(), InpError> {
        let mut tris_of: HashMap<i64, Vec<usize>> = HashMap::new();
        for (t, &e) in self.sm.triangle_elements.iter().enumerate() {
            tris_of.entry(e).or_default().push(t);
        }
        let dl = ramped(&self.prev.dloads, &self.now.dloads, &mut self.amplitudes);
        let mut follower = FollowerPressures::default();
        for (key, &(p, n)) in &dl {
            let (eid, kind) = (key.0, dload_kind(key));
            let at = self
                .now
                .dloads
                .get(key)
                .or(self.prev.dloads.get(key))
                .map(|v| v.at.clone());
            let tris = tris_of.get(&eid).ok_or_else(|| match &at {
                Some(at) => InpError::at(
                    at,
                    "DLOAD",
                    format!("element {eid} is not a shell element of the model"),
                ),
                None => InpError::Model(format!("element {eid} is not a shell element")),
            })?;
            if let DLoadKind::Pressure { face: Some(f) } = kind {
                return Err(InpError::at(
                    at.as_ref().expect("load location"),
                    "DLOAD",
                    format!("face load P{f} applies to solid elements; shells take P"),
                ));
            }
            for &t in tris {
                self.triangle_loads(t, &kind, (p, n), spec, &mut follower);
            }
        }
        self.check_follower_boundary(&follower.loaded_edges)?;
        for ((scaled, bits), triangles) in follower.groups {
            spec.cavities.push(Cavity {
                name: format!("pressure {}", f64::from_bits(bits)),
                triangles,
                control: CavityControl::Pressure {
                    reference_pressure: f64::from_bits(bits),
                    scaled,
                },
            });
        }
        Ok(())
    }

    /// Loads of a `*DLOAD` of `kind` on triangle `t`, magnitude `p` at the end of the previous
    /// step (dead) and `n` at the end of this one (the change scaled): area loads into `spec`,
    /// follower pressures into `follower`.
    fn triangle_loads(
        &self,
        t: usize,
        kind: &DLoadKind,
        (p, n): (f64, f64),
        spec: &mut ShellSpec,
        follower: &mut FollowerPressures,
    ) {
        let tri = self.sm.mesh.triangles[t];
        for (value, scaled) in [(p, false), (n - p, true)] {
            if value == 0.0 {
                continue;
            }
            match *kind {
                DLoadKind::Gravity { direction } => spec.loads.push(Load::AreaLoad {
                    traction: direction.map(|c| c * value * self.densities[t] * self.thickness[t]),
                    elements: Some(vec![t]),
                    scaled,
                }),
                DLoadKind::Pressure { .. } if !self.s.nlgeom => {
                    // positive P pushes against the element normal (node order)
                    let nrm = self.sm.mesh.triangle_normal(t);
                    spec.loads.push(Load::AreaLoad {
                        traction: nrm.map(|c| -value * c),
                        elements: Some(vec![t]),
                        scaled,
                    });
                }
                DLoadKind::Pressure { .. } => {
                    follower
                        .groups
                        .entry((scaled, value.to_bits()))
                        .or_default()
                        .push([tri[0], tri[2], tri[1]]);
                }
            }
        }
        if matches!(kind, DLoadKind::Pressure { .. }) && self.s.nlgeom {
            for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
                *follower
                    .loaded_edges
                    .entry([a.min(b), a.max(b)])
                    .or_default() += 1;
            }
        }
    }

    /// Refuses a follower pressure whose loaded surface has a free node on its boundary.
    fn check_follower_boundary(
        &self,
        loaded_edges: &BTreeMap<[usize; 2], usize>,
    ) -> Result<(), InpError> {
        // The follower pressure is the gradient of the cone volume p V: exact at nodes inside
        // the loaded surface and irrelevant at fixed ones, wrong at free nodes on its boundary.
        let (now, sm) = (&self.now, &self.sm);
        let fixed_all = |k: usize| (1..=3).all(|d| now.fixed.contains_key(&(sm.node_ids[k], d)));
        if let Some((edge, _)) = loaded_edges
            .iter()
            .find(|(e, &c)| c == 1 && !(fixed_all(e[0]) && fixed_all(e[1])))
        {
            return Err(InpError::Model(format!(
                "step {}: follower pressure (*DLOAD P with NLGEOM) on a surface whose boundary has free nodes (node {} or {}) is not supported; fix the boundary of the loaded surface or run without NLGEOM",
                self.s.name, sm.node_ids[edge[0]], sm.node_ids[edge[1]]
            )));
        }
        Ok(())
    }
}

/// Builds the model of step `step` (0-based).
pub fn build_shell_step(deck: &Deck, step: usize) -> Result<ShellBuild, InpError> {
    let mut sm = shell_mesh(deck)?;
    separate_coincident(&mut sm.mesh.nodes);
    let (thickness, materials, densities) = sections(deck, &sm)?;
    let (now, prev) = now_and_prev(deck, step)?;
    let mut b = ShellStep {
        deck,
        s: &deck.steps[step],
        sm,
        thickness,
        densities,
        now,
        prev,
        warnings: Vec::new(),
        skipped: 0,
        amplitudes: Amplitudes::new(),
    };
    let supports = b.supports()?;
    b.warn_unmapped_rotations(&supports.edges)?;
    let mut spec = b.spec(materials, supports.constraints, supports.edges);
    let cl = ramped(&b.prev.cloads, &b.now.cloads, &mut b.amplitudes);
    push_nodal_forces(&cl, &b.sm.index_of, &mut spec.loads, &mut b.skipped);
    b.distributed_loads(&mut spec)?;
    if b.skipped > 0 {
        b.warnings.push(format!(
            "step {}: {} boundary/load entries on nodes outside the shell model (e.g. S6 mid-side nodes) ignored",
            b.s.name, b.skipped
        ));
    }
    let amplitude = one_amplitude(b.s, std::mem::take(&mut b.amplitudes))?;
    let model = ShellModel::new(spec).map_err(|e| model_error(deck, &b.sm, &b.s.name, e))?;
    Ok(ShellBuild {
        model,
        node_ids: b.sm.node_ids,
        index_of: b.sm.index_of,
        triangle_elements: b.sm.triangle_elements,
        amplitude,
        prescribed_dofs: supports.prescribed_dofs,
        warnings: b.warnings,
    })
}
