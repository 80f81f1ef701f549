//! Deck -> [`SolidModel`] for one step.
//!
//! Elements: C3D10 in ABAQUS node order; every tetrahedron must have positive corner
//! orientation `(x2-x1).((x3-x1)x(x4-x1)) > 0` (ABAQUS rejects the others too), an inverted one
//! is an error naming the element and its line. Materials: `*ELASTIC` is St. Venant–Kirchhoff
//! (what CalculiX uses for linear elasticity with NLGEOM), one `*SOLID SECTION` per element.
//!
//! Supports: solid nodes carry displacements only, so DOFs 1-3 are prescribed displacements
//! `u = lambda ubar` and an explicit DOF 4-6 on a solid node (also via ENCASTRE) is an error;
//! XSYMM/YSYMM/ZSYMM fix the normal displacement (the rotations they also name do not exist).
//!
//! Loads ramp from the previous step's values (dead part) to the new ones (part scaled by the
//! load factor): `*CLOAD` forces on DOFs 1-3, `*DLOAD Pn` pressures on face `Sn` (local face
//! `n - 1`) — with NLGEOM a follower pressure ([`FacePressure`], the enclosed-volume potential),
//! without it the consistent nodal forces `p int N_a n dA` of the reference face — and
//! `*DLOAD GRAV` as consistent body forces `rho int N_a g dV`.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use manta_model::solid::tet10::{
    face_rule, orientation, shape_derivatives, stiffness_rule, triangle6, FACES,
};
use manta_model::solid::{mass::element_volume_weights, FacePressure, SolidModel, SolidSpec};
use manta_model::{CavityControl, Load, Material, ModelError};

use crate::deck::{DLoadKind, Deck, ElementKind, Step, Target};
use crate::history::{dload_kind, Conditions, DLoadKey};
use crate::step_loads::{
    mass_density, now_and_prev, one_amplitude, push_nodal_forces, ramped, Amplitudes,
};
use crate::InpError;

/// The solid model of a step with the id maps back to the deck.
pub struct SolidBuild {
    pub model: SolidModel,
    /// Deck node id of each model node.
    pub node_ids: Vec<i64>,
    pub index_of: HashMap<i64, usize>,
    /// Deck element id of each model tetrahedron.
    pub tet_elements: Vec<i64>,
    /// The amplitude the step's changing loads and displacements follow (`None`: ramp).
    pub amplitude: Option<String>,
    pub warnings: Vec<String>,
}

/// Smallest admitted `det J / det J_straight` of a C3D10 at its integration points and corners,
/// `det J_straight = (x2-x1).((x3-x1)x(x4-x1))` being that of the straight-edged element with the
/// same corners. A mid-edge node a quarter of the edge from a corner (the quarter-point
/// element) makes it 0 at that corner; 0.2 admits mid-edge nodes between 0.3 and 0.7 of their
/// edge, and curved edges off it by a good fraction of the edge length.
pub const MIN_JACOBIAN_RATIO: f64 = 0.2;

/// Largest admitted `det J / det J_straight` (a mid-edge node far off its edge swells the
/// element on one side).
pub const MAX_JACOBIAN_RATIO: f64 = 5.0;

/// Smallest and largest `det J / det J_straight` of a C3D10 with nodes `x` over the 4-point
/// integration rule and the 4 corners, and where the smallest is (`"integration point k"` or
/// `"corner node k"`, 1-based).
pub fn jacobian_ratios(x: &[[f64; 3]]) -> (f64, f64, String) {
    let straight = orientation(x);
    let corners = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let points = stiffness_rule()
        .into_iter()
        .map(|(p, _)| p)
        .enumerate()
        .map(|(k, p)| (p, format!("integration point {}", k + 1)))
        .chain(
            corners
                .into_iter()
                .enumerate()
                .map(|(k, p)| (p, format!("corner node {}", k + 1))),
        );
    let (mut lo, mut hi, mut at) = (f64::INFINITY, f64::NEG_INFINITY, String::new());
    for (p, name) in points {
        let d = shape_derivatives(p);
        let mut j = [[0.0; 3]; 3];
        for (a, da) in d.iter().enumerate() {
            for r in 0..3 {
                for c in 0..3 {
                    j[r][c] += x[a][r] * da[c];
                }
            }
        }
        let det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
            - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
            + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
        let ratio = det / straight;
        // a NaN ratio sticks (and is refused)
        if ratio.is_nan() || (!lo.is_nan() && ratio < lo) {
            lo = ratio;
            at = name;
        }
        if ratio.is_nan() || (!hi.is_nan() && ratio > hi) {
            hi = ratio;
        }
    }
    (lo, hi, at)
}

/// A model error in deck terms: `AtElement` names the deck element (and its line).
fn model_error(deck: &Deck, sm: &SolidMesh, step: &str, e: ModelError) -> InpError {
    match e {
        ModelError::AtElement { element, message } => {
            let id = sm.tet_elements.get(element).copied().unwrap_or(-1);
            match deck.elements.iter().find(|e| e.id == id) {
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

/// Mesh of the C3D10 elements: used nodes (deck id order), tetrahedra, owning element ids.
pub struct SolidMesh {
    pub nodes: Vec<[f64; 3]>,
    pub tets: Vec<[usize; 10]>,
    pub node_ids: Vec<i64>,
    pub index_of: HashMap<i64, usize>,
    pub tet_elements: Vec<i64>,
}

pub fn solid_mesh(deck: &Deck) -> Result<SolidMesh, InpError> {
    if deck.has_shells() {
        return Err(InpError::Model(
            "deck mixes shells with C3D10 solids: not supported".into(),
        ));
    }
    let mut used = BTreeSet::new();
    for e in &deck.elements {
        for id in &e.nodes {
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
    let mut tets = Vec::with_capacity(deck.elements.len());
    let mut tet_elements = Vec::with_capacity(deck.elements.len());
    for e in &deck.elements {
        debug_assert_eq!(e.kind, ElementKind::Tet10);
        let t: [usize; 10] = std::array::from_fn(|k| index_of[&e.nodes[k]]);
        let x: Vec<[f64; 3]> = t.iter().map(|&n| nodes[n]).collect();
        let o = orientation(&x);
        if o.is_nan() || o <= 0.0 {
            return Err(InpError::at(
                &e.at,
                "ELEMENT",
                format!(
                    "C3D10 element {} has corner orientation (x2-x1).((x3-x1)x(x4-x1)) = {o:.6e} mm^3, expected > 0: swap two corner nodes (and their mid-edge nodes) to renumber it",
                    e.id
                ),
            ));
        }
        let (lo, hi, at) = jacobian_ratios(&x);
        let low = lo.is_nan() || lo < MIN_JACOBIAN_RATIO;
        let high = hi.is_nan() || hi > MAX_JACOBIAN_RATIO;
        if low || high {
            let (what, value, bound) = if low {
                (
                    format!("smallest, at its {at}"),
                    lo,
                    format!(">= {MIN_JACOBIAN_RATIO}"),
                )
            } else {
                (
                    "largest".to_string(),
                    hi,
                    format!("<= {MAX_JACOBIAN_RATIO}"),
                )
            };
            return Err(InpError::at(
                &e.at,
                "ELEMENT",
                format!(
                    "C3D10 element {} is distorted: its Jacobian determinant relative to the straight-edged element ({what}) is {value:.4}, expected {bound} ({}): place its mid-edge nodes near the middle of their edges",
                    e.id,
                    if value <= 0.0 { "not positive: the element folds over" } else { "badly distorted" }
                ),
            ));
        }
        tets.push(t);
        tet_elements.push(e.id);
    }
    if tets.is_empty() {
        return Err(InpError::Model("deck has no C3D10 elements".into()));
    }
    Ok(SolidMesh {
        nodes,
        tets,
        node_ids,
        index_of,
        tet_elements,
    })
}

/// Material and density (tonne/mm^3) of every tetrahedron from the `*SOLID SECTION`s.
fn sections(deck: &Deck, sm: &SolidMesh) -> Result<(Vec<Material>, Vec<f64>), InpError> {
    let mut by_element: HashMap<i64, (Material, f64)> = HashMap::new();
    let mut section_of: HashMap<i64, &crate::deck::SolidSection> = HashMap::new();
    for s in &deck.solid_sections {
        let ids = deck.elsets.get(&s.elset).ok_or_else(|| {
            InpError::at(
                &s.at,
                "SOLID SECTION",
                format!("ELSET={} is not defined", s.elset),
            )
        })?;
        let m = deck.materials.get(&s.material).ok_or_else(|| {
            InpError::at(
                &s.at,
                "SOLID SECTION",
                format!("MATERIAL={} is not defined", s.material),
            )
        })?;
        let (e, nu) = m.elastic.ok_or_else(|| {
            InpError::at(
                &s.at,
                "SOLID SECTION",
                format!("material {} has no *ELASTIC", s.material),
            )
        })?;
        if !(e > 0.0 && nu > -1.0 && nu < 0.5) {
            return Err(InpError::at(
                m.at.as_ref().unwrap_or(&s.at),
                "ELASTIC",
                format!(
                    "material {}: E = {e} MPa, nu = {nu}: a solid needs E > 0 and -1 < nu < 0.5",
                    s.material
                ),
            ));
        }
        let mat = Material::StVenantKirchhoff {
            youngs: e,
            poisson: nu,
        };
        for &id in ids {
            if let Some(first) = section_of.insert(id, s) {
                return Err(InpError::at(
                    &s.at,
                    "SOLID SECTION",
                    format!(
                        "element {id} of ELSET={} already has the *SOLID SECTION of ELSET={} at {}: an element takes one section",
                        s.elset, first.elset, first.at
                    ),
                ));
            }
            by_element.insert(id, (mat, m.density.unwrap_or(0.0)));
        }
    }
    let mut mats = Vec::with_capacity(sm.tets.len());
    let mut rho = Vec::with_capacity(sm.tets.len());
    for &id in &sm.tet_elements {
        let (m, r) = by_element
            .get(&id)
            .ok_or_else(|| InpError::Model(format!("element {id} has no *SOLID SECTION")))?;
        mats.push(*m);
        rho.push(*r);
    }
    Ok((mats, rho))
}

/// Consistent nodal forces `p int N_a n dA` of a pressure `p` on the reference 6-node face
/// `x` (normal `x_s x x_t` into the solid, ABAQUS face order), per face node.
pub fn face_pressure_forces(x: &[[f64; 3]; 6], p: f64) -> [[f64; 3]; 6] {
    let mut out = [[0.0; 3]; 6];
    for (q, w) in face_rule() {
        let (n, d) = triangle6(q[0], q[1]);
        let mut xs = [0.0; 3];
        let mut xt = [0.0; 3];
        for a in 0..6 {
            for i in 0..3 {
                xs[i] += d[a][0] * x[a][i];
                xt[i] += d[a][1] * x[a][i];
            }
        }
        let nda = [
            xs[1] * xt[2] - xs[2] * xt[1],
            xs[2] * xt[0] - xs[0] * xt[2],
            xs[0] * xt[1] - xs[1] * xt[0],
        ];
        for a in 0..6 {
            for i in 0..3 {
                out[a][i] += w * p * n[a] * nda[i];
            }
        }
    }
    out
}

/// Deck nodes named by explicit rotational DOFs (4-6) of `*BOUNDARY` lines in force up to
/// `step`, with the line (symmetry keywords excluded: their rotations are implied).
fn rotation_boundaries(
    deck: &Deck,
    step: usize,
) -> impl Iterator<Item = &crate::deck::Boundary> + '_ {
    deck.initial_boundaries
        .iter()
        .chain(deck.steps[..=step].iter().flat_map(|s| s.boundaries.iter()))
        .filter(|b| b.symmetry.is_none() && b.last >= 4)
}

/// Refuses explicit rotational DOFs (4-6) on solid nodes in the `*BOUNDARY`s in force up to
/// `step`: C3D10 nodes have none.
fn refuse_rotations(deck: &Deck, step: usize, sm: &SolidMesh) -> Result<(), InpError> {
    for b in rotation_boundaries(deck, step) {
        let ids = deck.nodes_of(&b.target).unwrap_or_default();
        if let Some(id) = ids.iter().find(|id| sm.index_of.contains_key(id)) {
            let what = match &b.target {
                Target::Set(s) => format!("node set {s} (node {id})"),
                Target::Node(n) => format!("node {n}"),
            };
            return Err(InpError::at(&b.at, "BOUNDARY", format!(
                "DOFs {}-{} on {what}: C3D10 nodes have displacement DOFs 1-3 only, rotations 4-6 do not exist (write DOFs 1, 3 or PINNED)",
                b.first, b.last
            )));
        }
    }
    Ok(())
}

/// A solid step being built: what its parts read (the step, the mesh, the densities, the
/// conditions) and what they gather on the way.
struct SolidStep<'a> {
    s: &'a Step,
    sm: SolidMesh,
    /// Density (tonne/mm^3) per tetrahedron.
    densities: Vec<f64>,
    /// Conditions in force at the end of this step and of the previous one.
    now: Conditions,
    prev: Conditions,
    warnings: Vec<String>,
    /// Boundary and load entries on nodes outside the model.
    skipped: usize,
    amplitudes: Amplitudes,
}

/// The `*DLOAD`s of a solid step gathered over the elements.
struct DistributedLoads {
    /// Consistent nodal force per model node: `[dead, scaled]`.
    nodal: Vec<[[f64; 3]; 2]>,
    /// `(scaled, magnitude bits)` -> `(tetrahedron, local face)`, for follower pressures.
    pressure_groups: BTreeMap<(bool, u64), Vec<(usize, usize)>>,
}

impl SolidStep<'_> {
    /// Prescribed displacements (DOFs 1-3) of the conditions in force.
    fn constraints(&mut self, spec: &mut SolidSpec) {
        for (&(id, d), f) in &self.now.fixed {
            if d > 3 {
                // implied by XSYMM/YSYMM/ZSYMM (explicit rotations were refused above)
                continue;
            }
            let Some(&k) = self.sm.index_of.get(&id) else {
                self.skipped += 1;
                continue;
            };
            spec.constraints.push((k, d - 1, f.value));
            if f.value != 0.0 {
                self.amplitudes.insert(f.amplitude.clone());
            }
        }
    }

    /// Refuses a non-zero `*CLOAD` moment: C3D10 nodes have no rotational DOFs.
    fn refuse_moments(&self) -> Result<(), InpError> {
        for (k, v) in &self.now.cloads {
            if v.magnitude != 0.0 && k.1 > 3 {
                return Err(InpError::at(&v.at, "CLOAD", format!(
                    "moment on DOF {} of node {}: C3D10 nodes have no rotational DOFs (apply a couple of forces)",
                    k.1, k.0
                )));
            }
        }
        Ok(())
    }

    /// `*DLOAD`s: without NLGEOM pressures, and gravity always, as consistent nodal forces;
    /// with NLGEOM pressures as follower pressures on face sets.
    fn distributed_loads(&mut self, spec: &mut SolidSpec) -> Result<(), InpError> {
        let tet_of: HashMap<i64, usize> = self
            .sm
            .tet_elements
            .iter()
            .enumerate()
            .map(|(t, &e)| (e, t))
            .collect();
        let dl = ramped(&self.prev.dloads, &self.now.dloads, &mut self.amplitudes);
        let mut gathered = DistributedLoads {
            nodal: vec![[[0.0; 3]; 2]; self.sm.nodes.len()],
            pressure_groups: BTreeMap::new(),
        };
        for (key, &(p, n)) in &dl {
            self.element_loads(key, (p, n), &tet_of, &mut gathered)?;
        }
        for (k, f) in gathered.nodal.iter().enumerate() {
            for (part, scaled) in [(0, false), (1, true)] {
                if f[part] != [0.0; 3] {
                    spec.loads.push(Load::NodalForce {
                        node: k,
                        force: f[part],
                        scaled,
                    });
                }
            }
        }
        for ((scaled, bits), faces) in gathered.pressure_groups {
            spec.pressures.push(FacePressure {
                name: format!("pressure {}", f64::from_bits(bits)),
                faces,
                control: CavityControl::Pressure {
                    reference_pressure: f64::from_bits(bits),
                    scaled,
                },
            });
        }
        Ok(())
    }

    /// Adds the `*DLOAD` entry `key` to `gathered`, magnitude `p` at the end of the previous
    /// step (dead) and `n` at the end of this one (the change scaled); `tet_of` is the model
    /// tetrahedron of each deck element.
    fn element_loads(
        &self,
        key: &DLoadKey,
        (p, n): (f64, f64),
        tet_of: &HashMap<i64, usize>,
        gathered: &mut DistributedLoads,
    ) -> Result<(), InpError> {
        let sm = &self.sm;
        let (eid, kind) = (key.0, dload_kind(key));
        let at = self
            .now
            .dloads
            .get(key)
            .or(self.prev.dloads.get(key))
            .map(|v| v.at.clone())
            .expect("a load entry has a location");
        let &t = tet_of.get(&eid).ok_or_else(|| {
            InpError::at(
                &at,
                "DLOAD",
                format!("element {eid} is not a C3D10 element of the model"),
            )
        })?;
        let tet = sm.tets[t];
        let nodal = &mut gathered.nodal;
        for (value, scaled) in [(p, false), (n - p, true)] {
            if value == 0.0 {
                continue;
            }
            match kind {
                DLoadKind::Pressure { face: None } => {
                    return Err(InpError::at(
                        &at,
                        "DLOAD",
                        format!("element {eid} is a solid: name the face, P1..P4 (faces S1..S4)"),
                    ))
                }
                DLoadKind::Pressure { face: Some(f) } if self.s.nlgeom => gathered
                    .pressure_groups
                    .entry((scaled, value.to_bits()))
                    .or_default()
                    .push((t, f - 1)),
                DLoadKind::Pressure { face: Some(f) } => {
                    let x: [[f64; 3]; 6] = std::array::from_fn(|a| sm.nodes[tet[FACES[f - 1][a]]]);
                    let forces = face_pressure_forces(&x, value);
                    for a in 0..6 {
                        for i in 0..3 {
                            nodal[tet[FACES[f - 1][a]]][scaled as usize][i] += forces[a][i];
                        }
                    }
                }
                DLoadKind::Gravity { direction } => {
                    let x: Vec<[f64; 3]> = tet.iter().map(|&k| sm.nodes[k]).collect();
                    let w = element_volume_weights(&x);
                    for a in 0..10 {
                        for i in 0..3 {
                            nodal[tet[a]][scaled as usize][i] +=
                                self.densities[t] * w[a] * value * direction[i];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Refuses a follower pressure whose face set has a free node on its open boundary.
    fn check_follower_rims(&self, model: &SolidModel) -> Result<(), InpError> {
        // The follower pressure is the gradient of the enclosed volume p V: exact inside the
        // loaded surface and at fixed nodes, wrong at free nodes on its open boundary.
        let fixed_all = |k: usize| (0..3).all(|c| model.fixed[3 * k + c]);
        for (c, rim) in model.open_rims.iter().enumerate() {
            if let Some(&k) = rim.iter().find(|&&k| !fixed_all(k)) {
                return Err(InpError::Model(format!(
                    "step {}: follower pressure ({}, *DLOAD Pn with NLGEOM) on a face set whose boundary has free nodes (node {}) is not supported; fix the boundary of the loaded surface, close it, or run without NLGEOM",
                    self.s.name, model.pressures[c].name, self.sm.node_ids[k]
                )));
            }
        }
        Ok(())
    }
}

/// Builds the model of step `step` (0-based).
pub fn build_solid_step(deck: &Deck, step: usize) -> Result<SolidBuild, InpError> {
    let sm = solid_mesh(deck)?;
    let (materials, densities) = sections(deck, &sm)?;
    refuse_rotations(deck, step, &sm)?;
    let (now, prev) = now_and_prev(deck, step)?;
    let mut b = SolidStep {
        s: &deck.steps[step],
        sm,
        densities,
        now,
        prev,
        warnings: Vec::new(),
        skipped: 0,
        amplitudes: Amplitudes::new(),
    };

    let mut spec = SolidSpec::new(b.sm.nodes.clone(), b.sm.tets.clone(), materials[0]);
    spec.material = materials;
    spec.density = mass_density(
        &b.densities,
        " (gravity uses each element's own)",
        &mut b.warnings,
    );
    b.constraints(&mut spec);
    let cl = ramped(&b.prev.cloads, &b.now.cloads, &mut b.amplitudes);
    b.refuse_moments()?;
    push_nodal_forces(&cl, &b.sm.index_of, &mut spec.loads, &mut b.skipped);
    b.distributed_loads(&mut spec)?;
    if b.skipped > 0 {
        b.warnings.push(format!(
            "step {}: {} boundary/load entries on nodes outside the solid model ignored",
            b.s.name, b.skipped
        ));
    }
    let amplitude = one_amplitude(b.s, std::mem::take(&mut b.amplitudes))?;
    let model = SolidModel::new(spec).map_err(|e| model_error(deck, &b.sm, &b.s.name, e))?;
    b.check_follower_rims(&model)?;
    Ok(SolidBuild {
        model,
        node_ids: b.sm.node_ids,
        index_of: b.sm.index_of,
        tet_elements: b.sm.tet_elements,
        amplitude,
        warnings: b.warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit corner tetrahedron with mid-edge node `m` (4..=9) at fraction `a` of its edge.
    fn tet(m: usize, a: f64) -> Vec<[f64; 3]> {
        let c = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let edges = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];
        let mut x = c.to_vec();
        for (k, &(p, q)) in edges.iter().enumerate() {
            let s = if k + 4 == m { a } else { 0.5 };
            x.push(std::array::from_fn(|i| (1.0 - s) * c[p][i] + s * c[q][i]));
        }
        x
    }

    #[test]
    fn jacobian_ratios_of_straight_quarter_point_and_folded_elements() {
        let (lo, hi, _) = jacobian_ratios(&tet(7, 0.5));
        assert!((lo - 1.0).abs() < 1e-12 && (hi - 1.0).abs() < 1e-12);
        // quarter point: det J = 0 at the corner the node moved to
        let (lo, _, at) = jacobian_ratios(&tet(7, 0.25));
        assert!(lo.abs() < 1e-12 && at == "corner node 1", "{lo} {at}");
        // onto the far corner: negative at that corner
        let (lo, _, at) = jacobian_ratios(&tet(7, 1.0));
        assert!(lo < 0.0 && at == "corner node 4", "{lo} {at}");
        // inside 0.3 .. 0.7 of the edge: admitted (4 a - 1 = 0.2 at a = 0.3)
        for a in [0.31, 0.69] {
            let (lo, hi, _) = jacobian_ratios(&tet(7, a));
            assert!(
                lo >= MIN_JACOBIAN_RATIO && hi <= MAX_JACOBIAN_RATIO,
                "{a}: {lo} {hi}"
            );
        }
    }
}
