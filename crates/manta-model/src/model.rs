//! The assembled shell model: reference mesh, elements, supports, loads and cavities, exposed to
//! the solvers as a [`manta_solvers::Problem`] in the nodal displacements `u` (3 per node).
//!
//! Total potential at load factor `lambda`:
//! `Pi(u) = sum_e Pi_e(X + u) - lambda f_s . u - f_d . u - sum_cavities W_c(V_c(X + u))`,
//! with `W_c = lambda p_ref (V - V_0)` (pressure control) or `p_s V_s ln V - p_amb V` (isothermal
//! gas). Fixed DOFs take `u_i = lambda ubar_i` and are eliminated (zero residual, identity rows).

use std::sync::Arc;

use manta_linalg::{Assembler, LocalContribution, LowRankTerm, SparsityPattern, SymmetricMatrix};
use manta_mesh::{Topology, TriMesh};
use manta_solvers::{Problem, ProblemError};

use crate::cavity::{
    add_volume_gradient, for_each_volume_hessian_block, volume, Cavity, CavityControl,
};
use crate::crease::{Crease, DEFAULT_CREASE_PENALTY};
use crate::fixed::FixedDofs;
use crate::kl_triangle::{ElementOutput, KlTriangle};
use crate::loads::{planar_angle, unwrapped_end_angles, Load};
use crate::material::Material;
use crate::spec_check::{check_density, per_element};
use crate::stencil::{build_elements_with_creases, EdgeCondition, StencilStats};
use crate::ModelError;

/// Rule assigning a rotational condition to boundary edges by their reference end points.
pub type EdgeRule = Box<dyn Fn([f64; 3], [f64; 3]) -> Option<EdgeCondition> + Send + Sync>;

/// Everything needed to build a [`ShellModel`].
pub struct ShellSpec {
    pub mesh: TriMesh,
    /// Thickness (mm) per element, or one value for all.
    pub thickness: Vec<f64>,
    /// Material per element, or one for all.
    pub material: Vec<Material>,
    /// Mass density (tonne/mm^3).
    pub density: f64,
    /// First matching rule wins; boundary edges matched by none are free.
    pub edge_rules: Vec<EdgeRule>,
    /// Fixed DOFs `(node, component, ubar)`: `u = lambda * ubar` (ubar = 0 for supports).
    pub constraints: Vec<(usize, usize, f64)>,
    pub loads: Vec<Load>,
    pub cavities: Vec<Cavity>,
    /// Part id per triangle (`None`: one part). Curvature stencils never cross parts, so a
    /// junction of three or more sheets (a pressure chamber on a sheet) is a hinge line.
    pub parts: Option<Vec<usize>>,
    /// Smooth-region id per triangle (`None`: every part is smooth). An edge between two
    /// regions of one part is a rigid fold (e.g. a dome's base circle), see [`crate::crease`].
    pub regions: Option<Vec<usize>>,
    /// Penalty factor `beta` of the folds (default [`DEFAULT_CREASE_PENALTY`]).
    pub crease_penalty: f64,
}

impl ShellSpec {
    pub fn new(mesh: TriMesh, thickness: f64, material: Material) -> Self {
        ShellSpec {
            mesh,
            thickness: vec![thickness],
            material: vec![material],
            density: 0.0,
            edge_rules: Vec::new(),
            constraints: Vec::new(),
            loads: Vec::new(),
            cavities: Vec::new(),
            parts: None,
            regions: None,
            crease_penalty: DEFAULT_CREASE_PENALTY,
        }
    }

    /// Fixes the listed components of every node matching `pred`.
    pub fn fix_nodes_where(
        &mut self,
        pred: impl Fn([f64; 3]) -> bool,
        components: &[usize],
    ) -> usize {
        let nodes = self.mesh.nodes_where(pred);
        for &n in &nodes {
            for &c in components {
                self.constraints.push((n, c, 0.0));
            }
        }
        nodes.len()
    }

    /// Adds an edge rule for boundary edges whose both end points satisfy `pred`.
    pub fn edges_where(
        &mut self,
        pred: impl Fn([f64; 3]) -> bool + Send + Sync + 'static,
        condition: EdgeCondition,
    ) {
        self.edge_rules.push(Box::new(move |a, b| {
            (pred(a) && pred(b)).then_some(condition)
        }));
    }

    /// Mirror plane `x[axis] = at` (like ABAQUS XSYMM/YSYMM/ZSYMM): nodes within `tol` of it
    /// keep `u[axis] = 0`, and boundary edges lying in it get [`EdgeCondition::Symmetry`].
    /// Returns the number of nodes on the plane.
    pub fn symmetry_plane(&mut self, axis: usize, at: f64, tol: f64) -> usize {
        let on = move |p: [f64; 3]| (p[axis] - at).abs() <= tol;
        let mut normal = [0.0; 3];
        normal[axis] = 1.0;
        self.edges_where(on, EdgeCondition::Symmetry { normal });
        self.fix_nodes_where(on, &[axis])
    }

    /// Sets [`Self::regions`] from the geometry: triangles of one part joined by an edge whose
    /// dihedral angle (between the two triangle normals) is below `feature_angle_deg` belong to
    /// the same smooth region (union–find over the edges); sharper edges become folds. For
    /// meshes without design information, e.g. read from an input deck, where every kink of a
    /// 6-DOF shell mesh is rigid. Returns the number of regions.
    pub fn detect_folds(&mut self, feature_angle_deg: f64) -> usize {
        let tris = &self.mesh.triangles;
        let part = |t: usize| self.parts.as_ref().map_or(0, |p| p[t]);
        let normal = |t: usize| {
            let [a, b, c] = tris[t].map(|i| self.mesh.nodes[i]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
            n.map(|x| x / l)
        };
        let mut by_edge: std::collections::BTreeMap<[usize; 2], Vec<usize>> =
            std::collections::BTreeMap::new();
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                by_edge.entry([a.min(b), a.max(b)]).or_default().push(t);
            }
        }
        let mut root: Vec<usize> = (0..tris.len()).collect();
        fn find(root: &mut [usize], mut i: usize) -> usize {
            while root[i] != i {
                root[i] = root[root[i]];
                i = root[i];
            }
            i
        }
        let cos_limit = feature_angle_deg.to_radians().cos();
        for ts in by_edge.values() {
            let same_part: Vec<usize> = ts.clone();
            if same_part.len() != 2 || part(same_part[0]) != part(same_part[1]) {
                continue;
            }
            let (n0, n1) = (normal(same_part[0]), normal(same_part[1]));
            if n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] >= cos_limit {
                let (r0, r1) = (find(&mut root, same_part[0]), find(&mut root, same_part[1]));
                root[r0.max(r1)] = r0.min(r1);
            }
        }
        let mut ids = std::collections::BTreeMap::new();
        let regions: Vec<usize> = (0..tris.len())
            .map(|t| {
                let r = find(&mut root, t);
                let next = ids.len();
                *ids.entry(r).or_insert(next)
            })
            .collect();
        let count = ids.len();
        self.regions = Some(regions);
        count
    }
}

enum Extra {
    Crease(usize),
    CavityTriangle { cavity: usize, triangle: [usize; 3] },
    RowMomentEnd { load: usize, row: usize },
}

/// Assembled shell model.
pub struct ShellModel {
    pub mesh: TriMesh,
    /// Topology of each part (a part is a manifold set of triangles; parts share nodes along
    /// junctions, where they are hinged together).
    pub topologies: Vec<Topology>,
    pub elements: Vec<KlTriangle>,
    /// Rigid folds between smooth regions.
    pub creases: Vec<Crease>,
    pub stencil_stats: StencilStats,
    pub density: f64,
    pub fixed: Vec<bool>,
    pub prescribed: Vec<f64>,
    pub loads: Vec<Load>,
    pub cavities: Vec<Cavity>,
    reference_volumes: Vec<f64>,
    assembler: Assembler,
    extras: Vec<Extra>,
    f_scaled: Vec<f64>,
    f_dead: Vec<f64>,
    any_prescribed: bool,
    force_scale: f64,
}

/// Per-cavity state at a configuration.
#[derive(Clone, Copy, Debug)]
pub struct CavityState {
    pub volume: f64,
    /// Gauge pressure acting on the walls (MPa).
    pub pressure: f64,
}

type PartBuild = (Vec<Topology>, Vec<KlTriangle>, Vec<Crease>, StencilStats);

/// Topology and elements of every part; elements come back in global triangle order.
fn build_parts(
    mesh: &TriMesh,
    parts: &[usize],
    regions: Option<&[usize]>,
    crease_penalty: f64,
    thickness: &[f64],
    material: &[Material],
    rules: &[EdgeRule],
) -> Result<PartBuild, ModelError> {
    let mut creases = Vec::new();
    let mut ids: Vec<usize> = parts.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let mut topologies = Vec::with_capacity(ids.len());
    let mut slots: Vec<Option<KlTriangle>> = vec![None; mesh.triangles.len()];
    let mut stats = StencilStats::default();
    for id in ids {
        let members: Vec<usize> = (0..parts.len()).filter(|&t| parts[t] == id).collect();
        let sub = TriMesh {
            nodes: mesh.nodes.clone(),
            triangles: members.iter().map(|&t| mesh.triangles[t]).collect(),
        };
        let topology =
            Topology::new(&sub).map_err(|e| ModelError::Mesh(format!("part {id}: {e}")))?;
        let condition = |edge: usize| {
            let [a, b] = topology.edges[edge];
            rules
                .iter()
                .find_map(|r| r(mesh.nodes[a], mesh.nodes[b]))
                .unwrap_or(EdgeCondition::Free)
        };
        let th: Vec<f64> = members.iter().map(|&t| thickness[t]).collect();
        let ma: Vec<Material> = members.iter().map(|&t| material[t]).collect();
        let reg: Option<Vec<usize>> = regions.map(|r| members.iter().map(|&t| r[t]).collect());
        let (elements, part_creases, s) = build_elements_with_creases(
            &sub,
            &topology,
            &th,
            &ma,
            &condition,
            reg.as_deref(),
            crease_penalty,
        )?;
        creases.extend(part_creases);
        stats.crease_edges += s.crease_edges;
        stats.crease_fallbacks += s.crease_fallbacks;
        stats.quadratic_fits += s.quadratic_fits;
        stats.fallback_averages += s.fallback_averages;
        stats.boundary_edges += s.boundary_edges;
        stats.max_element_nodes = stats.max_element_nodes.max(s.max_element_nodes);
        for (t, el) in members.into_iter().zip(elements) {
            slots[t] = Some(el);
        }
        topologies.push(topology);
    }
    let elements = slots
        .into_iter()
        .map(|e| e.expect("every triangle belongs to a part"))
        .collect();
    Ok((topologies, elements, creases, stats))
}

/// Validated per-triangle section data of a [`ShellSpec`]: thickness, material and part id.
type Sections = (Vec<f64>, Vec<Material>, Vec<usize>);

/// Checks the section data, density, parts, regions and crease penalty of `spec` for a mesh of
/// `nt` triangles and expands one-for-all values to one per triangle.
fn validated_sections(spec: &ShellSpec, nt: usize) -> Result<Sections, ModelError> {
    let thickness = per_element(&spec.thickness, nt, "thickness")?;
    for &t in &thickness {
        if !(t.is_finite() && t > 0.0) {
            return Err(ModelError::invalid("thickness", t, "a finite value > 0 mm"));
        }
    }
    let material = per_element(&spec.material, nt, "material")?;
    for m in &material {
        m.validate()?;
    }
    check_density(spec.density)?;
    let parts = match &spec.parts {
        None => vec![0; nt],
        Some(p) if p.len() == nt => p.clone(),
        Some(p) => {
            return Err(ModelError::invalid(
                "parts",
                format!("{} entries", p.len()),
                &format!("one part id per triangle ({nt})"),
            ))
        }
    };
    if let Some(r) = &spec.regions {
        if r.len() != nt {
            return Err(ModelError::invalid(
                "regions",
                format!("{} entries", r.len()),
                &format!("one region id per triangle ({nt})"),
            ));
        }
    }
    if !(spec.crease_penalty.is_finite() && spec.crease_penalty > 0.0) {
        return Err(ModelError::invalid(
            "crease_penalty",
            spec.crease_penalty,
            "a finite factor > 0",
        ));
    }
    Ok((thickness, material, parts))
}

/// Element node lists for the sparsity pattern and what each entry after the shell elements
/// is: shells, then creases, cavity triangles and moment row ends, in that order.
struct AssemblyLists {
    lists: Vec<Vec<usize>>,
    extras: Vec<Extra>,
}

impl AssemblyLists {
    /// Node lists of the shell elements and creases.
    fn new(elements: &[KlTriangle], creases: &[Crease]) -> Self {
        let mut lists: Vec<Vec<usize>> = elements.iter().map(|e| e.nodes.clone()).collect();
        let mut extras = Vec::new();
        for (k, crease) in creases.iter().enumerate() {
            lists.push(crease.nodes.clone());
            extras.push(Extra::Crease(k));
        }
        AssemblyLists { lists, extras }
    }

    /// Adds every cavity triangle, checking its nodes exist among `nn`.
    fn add_cavity_triangles(&mut self, cavities: &[Cavity], nn: usize) -> Result<(), ModelError> {
        for (c, cavity) in cavities.iter().enumerate() {
            for &t in &cavity.triangles {
                if t.iter().any(|&n| n >= nn) {
                    return Err(ModelError::invalid(
                        "cavity triangle",
                        format!("{t:?}"),
                        "existing node numbers",
                    ));
                }
                self.lists.push(t.to_vec());
                self.extras.push(Extra::CavityTriangle {
                    cavity: c,
                    triangle: t,
                });
            }
        }
        Ok(())
    }

    /// Checks the loads' nodes (among `nn`) and adds the last three nodes of every row of
    /// every row moment (the nodes its end angle depends on).
    fn add_row_moment_ends(&mut self, loads: &[Load], nn: usize) -> Result<(), ModelError> {
        for (l, load) in loads.iter().enumerate() {
            match load {
                Load::NodalForce { node, .. } if *node >= nn => {
                    return Err(ModelError::invalid("force node", node, "an existing node"))
                }
                Load::RowMoment {
                    rows,
                    weights,
                    axes,
                    ..
                } => {
                    if rows.len() != weights.len() || axes.0 > 2 || axes.1 > 2 || axes.0 == axes.1 {
                        return Err(ModelError::invalid(
                            "row moment",
                            format!("{} rows, {} weights", rows.len(), weights.len()),
                            "one weight per row, two distinct axes",
                        ));
                    }
                    for (r, row) in rows.iter().enumerate() {
                        if row.len() < 3 || row.iter().any(|&n| n >= nn) {
                            return Err(ModelError::invalid(
                                "row moment row",
                                r,
                                "rows of at least 3 existing nodes",
                            ));
                        }
                        self.lists.push(row[row.len() - 3..].to_vec());
                        self.extras.push(Extra::RowMomentEnd { load: l, row: r });
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

impl ShellModel {
    pub fn new(spec: ShellSpec) -> Result<Self, ModelError> {
        let nt = spec.mesh.triangles.len();
        let nn = spec.mesh.nodes.len();
        if nt == 0 {
            return Err(ModelError::Mesh("mesh has no triangles".into()));
        }
        let (thickness, material, parts) = validated_sections(&spec, nt)?;
        let mesh = spec.mesh;
        let (topologies, elements, creases, stencil_stats) = build_parts(
            &mesh,
            &parts,
            spec.regions.as_deref(),
            spec.crease_penalty,
            &thickness,
            &material,
            &spec.edge_rules,
        )?;
        let fixed_dofs = FixedDofs::from_constraints(nn, &spec.constraints)?;
        let mut lists = AssemblyLists::new(&elements, &creases);
        lists.add_cavity_triangles(&spec.cavities, nn)?;
        lists.add_row_moment_ends(&spec.loads, nn)?;
        let assembler = Assembler::new(nn, 3, lists.lists);

        let mut model = ShellModel {
            reference_volumes: spec
                .cavities
                .iter()
                .map(|c| volume(&mesh.nodes, &c.triangles))
                .collect(),
            mesh,
            topologies,
            elements,
            creases,
            stencil_stats,
            density: spec.density,
            fixed: fixed_dofs.fixed,
            prescribed: fixed_dofs.prescribed,
            loads: spec.loads,
            cavities: spec.cavities,
            assembler,
            extras: lists.extras,
            f_scaled: vec![0.0; 3 * nn],
            f_dead: vec![0.0; 3 * nn],
            any_prescribed: fixed_dofs.any_prescribed,
            force_scale: 1.0,
        };
        model.build_fixed_loads();
        model.force_scale = model.reference_force_scale()?;
        Ok(model)
    }

    fn build_fixed_loads(&mut self) {
        let n = self.f_scaled.len();
        let mut fs = vec![0.0; n];
        let mut fd = vec![0.0; n];
        for load in &self.loads {
            let target = if load.is_scaled() { &mut fs } else { &mut fd };
            match load {
                Load::NodalForce { node, force, .. } => {
                    for i in 0..3 {
                        target[3 * node + i] += force[i];
                    }
                }
                Load::AreaLoad {
                    traction, elements, ..
                } => {
                    let all: Vec<usize> = (0..self.mesh.triangles.len()).collect();
                    for &e in elements.as_ref().unwrap_or(&all) {
                        let a = self.mesh.triangle_area(e) / 3.0;
                        for &v in &self.mesh.triangles[e] {
                            for i in 0..3 {
                                target[3 * v + i] += a * traction[i];
                            }
                        }
                    }
                }
                Load::Gravity { acceleration, .. } => {
                    for (e, el) in self.elements.iter().enumerate() {
                        let m = self.density * el.thickness * el.area / 3.0;
                        for &v in &self.mesh.triangles[e] {
                            for i in 0..3 {
                                target[3 * v + i] += m * acceleration[i];
                            }
                        }
                    }
                }
                Load::RowMoment { .. } => {}
            }
        }
        self.f_scaled = fs;
        self.f_dead = fd;
    }

    fn reference_force_scale(&mut self) -> Result<f64, ModelError> {
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut s = norm(&self.f_scaled) + norm(&self.f_dead);
        for c in &self.cavities {
            let mut g = vec![0.0; self.f_scaled.len()];
            add_volume_gradient(&self.mesh.nodes, &c.triangles, 1.0, &mut g);
            let p = match c.control {
                CavityControl::Pressure {
                    reference_pressure, ..
                } => reference_pressure.abs(),
                CavityControl::IsothermalGas {
                    sealed_pressure,
                    ambient_pressure,
                    ..
                } => sealed_pressure.abs().max(ambient_pressure.abs()),
            };
            s += p * norm(&g);
        }
        for load in &self.loads {
            if let Load::RowMoment {
                rows,
                weights,
                moment,
                ..
            } = load
            {
                for (row, w) in rows.iter().zip(weights) {
                    let (a, b) = (
                        self.mesh.nodes[row[row.len() - 2]],
                        self.mesh.nodes[row[row.len() - 1]],
                    );
                    let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2))
                        .sqrt();
                    s += (moment * w).abs() / l;
                }
            }
        }
        if self.any_prescribed {
            let u = vec![0.0; self.f_scaled.len()];
            let kv = self
                .hessian_times(&u, 0.0, &self.prescribed.clone())
                .map_err(|e| ModelError::Element(e.to_string()))?;
            s += norm(&kv);
        }
        Ok(if s > 0.0 && s.is_finite() { s } else { 1.0 })
    }

    pub fn num_nodes(&self) -> usize {
        self.mesh.nodes.len()
    }

    /// Current positions `X + u`, with fixed DOFs set to `lambda * ubar`.
    pub fn positions(&self, u: &[f64], lambda: f64) -> Vec<[f64; 3]> {
        crate::fixed::positions(&self.mesh.nodes, &self.fixed, &self.prescribed, u, lambda)
    }

    /// Displacements with fixed DOFs set to `lambda * ubar`.
    pub fn full_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        crate::fixed::full_displacement(&self.fixed, &self.prescribed, u, lambda)
    }

    /// Volume and wall pressure of every cavity.
    pub fn cavity_states(&self, u: &[f64], lambda: f64) -> Vec<CavityState> {
        self.states_at(&self.positions(u, lambda), lambda)
    }

    /// Volume and wall pressure of every cavity at the positions `x`.
    fn states_at(&self, x: &[[f64; 3]], lambda: f64) -> Vec<CavityState> {
        (0..self.cavities.len())
            .map(|c| self.cavity_state(c, x, lambda))
            .collect()
    }

    fn cavity_state(&self, c: usize, x: &[[f64; 3]], lambda: f64) -> CavityState {
        let v = volume(x, &self.cavities[c].triangles);
        CavityState {
            volume: v,
            pressure: self.cavities[c]
                .control
                .pressure(v, lambda, self.reference_volumes[c]),
        }
    }

    /// Volume of cavity `c` and its gradient with respect to the free DOFs (fixed entries zero).
    pub fn cavity_volume_gradient(&self, c: usize, u: &[f64], lambda: f64) -> (f64, Vec<f64>) {
        let x = self.positions(u, lambda);
        let mut g = vec![0.0; 3 * self.num_nodes()];
        add_volume_gradient(&x, &self.cavities[c].triangles, 1.0, &mut g);
        for (d, gd) in g.iter_mut().enumerate() {
            if self.fixed[d] {
                *gd = 0.0;
            }
        }
        (volume(&x, &self.cavities[c].triangles), g)
    }

    /// Strain energy split into membrane and bending parts (N mm = mJ).
    pub fn strain_energy(&self, u: &[f64], lambda: f64) -> Result<(f64, f64), ModelError> {
        let x = self.positions(u, lambda);
        let mut m = 0.0;
        let mut b = 0.0;
        for el in &self.elements {
            let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&n| x[n]).collect();
            let s = el.energy_split(&xl)?;
            m += s.membrane;
            b += s.bending;
        }
        // the folds store bending energy
        for crease in &self.creases {
            let xl: Vec<[f64; 3]> = crease.nodes.iter().map(|&n| x[n]).collect();
            let mut g = vec![0.0; 3 * xl.len()];
            b += crease
                .evaluate(&xl, &mut g, None)
                .map_err(ModelError::Mesh)?;
        }
        Ok((m, b))
    }

    /// Changes how cavity `c` is controlled (e.g. which chambers a pressure program inflates)
    /// and updates the force scale of the convergence tests with it.
    pub fn set_cavity_control(
        &mut self,
        c: usize,
        control: CavityControl,
    ) -> Result<(), ModelError> {
        let count = self.cavities.len();
        let cavity = self
            .cavities
            .get_mut(c)
            .ok_or_else(|| ModelError::invalid("cavity", c, &format!("an index below {count}")))?;
        cavity.control = control;
        self.force_scale = self.reference_force_scale()?;
        Ok(())
    }

    /// Internal minus external force at every DOF, fixed ones included (their entries are the
    /// support reactions with opposite sign: the force the support exerts is `-r`).
    pub fn full_residual(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        let mut r = vec![0.0; 3 * self.num_nodes()];
        self.evaluate(u, lambda, &mut r, None, &mut Vec::new())?;
        Ok(r)
    }

    /// Lumped (row-sum) mass per DOF (tonne).
    pub fn lumped_mass(&self) -> Vec<f64> {
        self.lumped_per_dof(self.density)
    }

    /// Lumped sheet volume per DOF (mm^3): the lumped mass at unit density, a mass-like metric
    /// where no density is set.
    pub fn lumped_volume(&self) -> Vec<f64> {
        self.lumped_per_dof(1.0)
    }

    /// `scale t A / 3` of every triangle at each of its vertices, per DOF.
    fn lumped_per_dof(&self, scale: f64) -> Vec<f64> {
        let mut m = vec![0.0; 3 * self.num_nodes()];
        for (e, el) in self.elements.iter().enumerate() {
            let share = scale * el.thickness * el.area / 3.0;
            for &v in &self.mesh.triangles[e] {
                for i in 0..3 {
                    m[3 * v + i] += share;
                }
            }
        }
        m
    }

    /// Consistent mass matrix of the linear triangle, `rho t A / 12 (1 + delta_ij)` per pair of
    /// vertices and direction, on the tangent's pattern.
    pub fn consistent_mass(&self) -> SymmetricMatrix {
        let mut m = SymmetricMatrix::zeros(self.assembler.pattern().clone());
        for (e, el) in self.elements.iter().enumerate() {
            let base = self.density * el.thickness * el.area / 12.0;
            let t = self.mesh.triangles[e];
            for a in 0..3 {
                for b in 0..3 {
                    if t[a] > t[b] {
                        continue;
                    }
                    let v = if a == b { 2.0 * base } else { base };
                    for i in 0..3 {
                        m.add_to(3 * t[a] + i, 3 * t[b] + i, v);
                    }
                }
            }
        }
        m
    }

    /// `H(u) v` for the full (unconstrained) Hessian of the potential.
    pub fn hessian_times(
        &self,
        u: &[f64],
        lambda: f64,
        v: &[f64],
    ) -> Result<Vec<f64>, ProblemError> {
        let x = self.positions(u, lambda);
        let states = self.states_at(&x, lambda);
        let mut out = vec![0.0; v.len()];
        crate::hessian_product::add_hessian_times(&self.assembler, v, &mut out, |e, local| {
            self.kernel(e, &x, lambda, &states, local)
        })?;
        // rank-one gas terms
        for (c, cavity) in self.cavities.iter().enumerate() {
            if let Some(coef) = self.gas_rank_one_coefficient(c, &states[c]) {
                let mut g = vec![0.0; v.len()];
                add_volume_gradient(&x, &cavity.triangles, 1.0, &mut g);
                let gv: f64 = g.iter().zip(v).map(|(a, b)| a * b).sum();
                for (o, gi) in out.iter_mut().zip(&g) {
                    *o += coef * gv * gi;
                }
            }
        }
        Ok(out)
    }

    fn gas_rank_one_coefficient(&self, c: usize, state: &CavityState) -> Option<f64> {
        self.cavities[c]
            .control
            .gas_stiffness(state.volume, self.reference_volumes[c])
    }

    /// One assembly kernel call: shell element, cavity wall triangle or moment row end.
    fn kernel(
        &self,
        e: usize,
        x: &[[f64; 3]],
        lambda: f64,
        states: &[CavityState],
        local: &mut LocalContribution,
    ) -> Result<(), ProblemError> {
        let ns = self.elements.len();
        if e < ns {
            let el = &self.elements[e];
            let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&n| x[n]).collect();
            let hessian = if local.want_hessian {
                Some(&mut local.hessian[..])
            } else {
                None
            };
            return el
                .evaluate(
                    &xl,
                    ElementOutput {
                        energy: &mut local.energy,
                        gradient: &mut local.gradient,
                        hessian,
                    },
                )
                .map_err(|err| ProblemError::msg(format!("element {e}: {err}")));
        }
        match &self.extras[e - ns] {
            Extra::Crease(k) => {
                let crease = &self.creases[*k];
                let xl: Vec<[f64; 3]> = crease.nodes.iter().map(|&n| x[n]).collect();
                let hessian = if local.want_hessian {
                    Some(&mut local.hessian[..])
                } else {
                    None
                };
                local.energy = crease
                    .evaluate(&xl, &mut local.gradient, hessian)
                    .map_err(|err| ProblemError::msg(format!("crease {k}: {err}")))?;
                Ok(())
            }
            Extra::CavityTriangle { cavity, triangle } => {
                // -p V_T: the gas pushes the wall outward; energy handled globally.
                let p = states[*cavity].pressure;
                let pos: Vec<[f64; 3]> = triangle.iter().map(|&n| x[n]).collect();
                let local_tri = [[0usize, 1, 2]];
                add_volume_gradient(&pos, &local_tri, -p, &mut local.gradient);
                if local.want_hessian {
                    let h = &mut local.hessian;
                    for_each_volume_hessian_block(&pos, &local_tri, -p, |i, j, b| {
                        for r in 0..3 {
                            for c in 0..3 {
                                h[(3 * i + r) * 9 + 3 * j + c] += b[r][c];
                            }
                        }
                    });
                }
                Ok(())
            }
            Extra::RowMomentEnd { load, row } => {
                let Load::RowMoment {
                    rows,
                    weights,
                    moment,
                    axes,
                    scaled,
                } = &self.loads[*load]
                else {
                    unreachable!("row moment extra points at a row moment load")
                };
                let factor = if *scaled { lambda } else { 1.0 };
                let m = factor * moment * weights[*row];
                let r = &rows[*row];
                let (t1, t2) = unwrapped_end_angles(x, r, *axes);
                local.energy = -m * (1.5 * t1 - 0.5 * t2);
                // local nodes: 0 = r[n-3], 1 = r[n-2], 2 = r[n-1]; chord 1 = (1 -> 2), chord 2 = (0 -> 1)
                let n = r.len();
                let d = |a: usize, b: usize| {
                    let (p, q) = (x[r[a]], x[r[b]]);
                    [q[axes.0] - p[axes.0], q[axes.1] - p[axes.1]]
                };
                let chords = [(1usize, 2usize, 1.5), (0, 1, -0.5)];
                let dirs = [d(n - 2, n - 1), d(n - 3, n - 2)];
                for (k, &(a, b, w)) in chords.iter().enumerate() {
                    let (_, g, h) = planar_angle(dirs[k]);
                    for (ax_i, &ax) in [axes.0, axes.1].iter().enumerate() {
                        local.gradient[3 * b + ax] += -m * w * g[ax_i];
                        local.gradient[3 * a + ax] -= -m * w * g[ax_i];
                    }
                    if local.want_hessian {
                        let hh = &mut local.hessian;
                        for (i, &ai) in [axes.0, axes.1].iter().enumerate() {
                            for (j, &aj) in [axes.0, axes.1].iter().enumerate() {
                                let v = -m * w * h[i][j];
                                for (p, sp) in [(a, -1.0), (b, 1.0)] {
                                    for (q, sq) in [(a, -1.0), (b, 1.0)] {
                                        hh[(3 * p + ai) * 9 + 3 * q + aj] += sp * sq * v;
                                    }
                                }
                            }
                        }
                    }
                }
                Ok(())
            }
        }
    }

    /// Full residual (all DOFs) and optionally the tangent values (unconstrained) and rank-one
    /// gas terms. Returns the total potential.
    fn evaluate(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        values: Option<&mut [f64]>,
        low_rank: &mut Vec<LowRankTerm>,
    ) -> Result<f64, ProblemError> {
        let x = self.positions(u, lambda);
        let states = self.finite_cavity_states(&x, lambda)?;
        let mut energy = self.assembler.assemble(r, values, |e, local| {
            self.kernel(e, &x, lambda, &states, local)
        })?;
        let ud = self.full_displacement(u, lambda);
        for d in 0..r.len() {
            let f = lambda * self.f_scaled[d] + self.f_dead[d];
            r[d] -= f;
            energy -= f * ud[d];
        }
        for (c, cavity) in self.cavities.iter().enumerate() {
            let s = states[c];
            energy += self.cavity_potential(c, &s);
            if let Some(coef) = self.gas_rank_one_coefficient(c, &s) {
                let mut g = vec![0.0; r.len()];
                add_volume_gradient(&x, &cavity.triangles, 1.0, &mut g);
                for (d, gd) in g.iter_mut().enumerate() {
                    if self.fixed[d] {
                        *gd = 0.0;
                    }
                }
                low_rank.push(LowRankTerm {
                    coefficient: coef,
                    vector: g,
                });
            }
        }
        Ok(energy)
    }

    /// Every cavity's state at positions `x`; an error where a volume is not finite.
    fn finite_cavity_states(
        &self,
        x: &[[f64; 3]],
        lambda: f64,
    ) -> Result<Vec<CavityState>, ProblemError> {
        let states = self.states_at(x, lambda);
        if let Some(bad) = states.iter().position(|s| !s.volume.is_finite()) {
            return Err(ProblemError::msg(format!(
                "cavity {bad} volume is not finite"
            )));
        }
        Ok(states)
    }

    /// The potential of cavity `c`'s gas in state `s` (the wall kernels carry the forces
    /// `-p ∇V` only): `-p (V - V_ref)` at a prescribed pressure, `-p_s V_s ln V + p_a V` for a
    /// sealed isothermal gas.
    fn cavity_potential(&self, c: usize, s: &CavityState) -> f64 {
        self.cavities[c]
            .control
            .potential(s.volume, s.pressure, self.reference_volumes[c])
    }

    /// The total potential `Π(u, λ)` alone, the value [`Problem::residual`] returns, without
    /// forces: the elements' membrane and bending energies from their strains (no
    /// derivatives, [`KlTriangle::energy_split`]), the folds', row moments' and cavities'
    /// energies as in the assembly, minus the work of the nodal loads. Summed in element
    /// order, so it matches the residual's value to round-off, not to the bit.
    pub fn potential(&self, u: &[f64], lambda: f64) -> Result<f64, ProblemError> {
        let x = self.positions(u, lambda);
        let states = self.finite_cavity_states(&x, lambda)?;
        let mut energy = 0.0;
        for (e, el) in self.elements.iter().enumerate() {
            let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&n| x[n]).collect();
            let split = el
                .energy_split(&xl)
                .map_err(|err| ProblemError::msg(format!("element {e}: {err}")))?;
            energy += split.membrane + split.bending;
        }
        let ns = self.elements.len();
        let mut local = LocalContribution::default();
        for k in 0..self.extras.len() {
            let nodes = self.assembler.element_nodes(ns + k);
            local.energy = 0.0;
            local.gradient.clear();
            local.gradient.resize(3 * nodes.len(), 0.0);
            local.hessian.clear();
            local.want_hessian = false;
            self.kernel(ns + k, &x, lambda, &states, &mut local)?;
            energy += local.energy;
        }
        let ud = self.full_displacement(u, lambda);
        for (d, &ud) in ud.iter().enumerate() {
            energy -= (lambda * self.f_scaled[d] + self.f_dead[d]) * ud;
        }
        for (c, s) in states.iter().enumerate() {
            energy += self.cavity_potential(c, s);
        }
        Ok(energy)
    }

    /// The load vector `q = -dr/dlambda` on all DOFs (fixed ones zero).
    fn load_vector(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        let x = self.positions(u, lambda);
        let mut q = self.f_scaled.clone();
        for cavity in &self.cavities {
            if let CavityControl::Pressure {
                reference_pressure,
                scaled: true,
            } = cavity.control
            {
                add_volume_gradient(&x, &cavity.triangles, reference_pressure, &mut q);
            }
        }
        for load in &self.loads {
            if let Load::RowMoment {
                rows,
                weights,
                moment,
                axes,
                scaled: true,
            } = load
            {
                for (row, w) in rows.iter().zip(weights) {
                    let n = row.len();
                    for (a, b, wt) in [(n - 2, n - 1, 1.5), (n - 3, n - 2, -0.5)] {
                        let (p, qq) = (x[row[a]], x[row[b]]);
                        let (_, g, _) =
                            planar_angle([qq[axes.0] - p[axes.0], qq[axes.1] - p[axes.1]]);
                        for (i, &ax) in [axes.0, axes.1].iter().enumerate() {
                            q[3 * row[b] + ax] += moment * w * wt * g[i];
                            q[3 * row[a] + ax] -= moment * w * wt * g[i];
                        }
                    }
                }
            }
        }
        if self.any_prescribed {
            let kv = self.hessian_times(u, lambda, &self.prescribed)?;
            for (qd, k) in q.iter_mut().zip(kv) {
                *qd -= k;
            }
        }
        for (d, qd) in q.iter_mut().enumerate() {
            if self.fixed[d] {
                *qd = 0.0;
            }
        }
        Ok(q)
    }
}

impl Problem for ShellModel {
    fn num_dofs(&self) -> usize {
        3 * self.num_nodes()
    }

    fn pattern(&self) -> Arc<SparsityPattern> {
        self.assembler.pattern().clone()
    }

    fn residual(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        q: &mut [f64],
    ) -> Result<Option<f64>, ProblemError> {
        let energy = self.residual_only(u, lambda, r)?;
        q.copy_from_slice(&self.load_vector(u, lambda)?);
        Ok(energy)
    }

    fn residual_only(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
    ) -> Result<Option<f64>, ProblemError> {
        let energy = self.evaluate(u, lambda, r, None, &mut Vec::new())?;
        crate::fixed::zero_fixed_residual(r, &self.fixed);
        Ok(Some(energy))
    }

    fn tangent(
        &mut self,
        u: &[f64],
        lambda: f64,
        values: &mut [f64],
        low_rank: &mut Vec<LowRankTerm>,
    ) -> Result<(), ProblemError> {
        let mut r = vec![0.0; self.num_dofs()];
        self.evaluate(u, lambda, &mut r, Some(values), low_rank)?;
        crate::fixed::identity_fixed_rows(self.assembler.pattern(), &self.fixed, values);
        Ok(())
    }

    fn fixed_dofs(&self) -> Option<&[bool]> {
        Some(&self.fixed)
    }

    fn force_scale(&self) -> f64 {
        self.force_scale
    }
}
