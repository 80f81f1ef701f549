//! The assembled solid model: 10-node tetrahedra, supports, nodal loads and face pressures,
//! exposed to the solvers as a [`manta_solvers::Problem`] in the nodal displacements `u`
//! (3 per node), exactly like [`crate::ShellModel`].
//!
//! Total potential at load factor `lambda`:
//! `Pi(u) = sum_e E_e(X + u) - lambda f_s . u - f_d . u - sum_c W_c(V_c(X + u))`,
//! `W_c = p_c (V_c - V_c0)` with `p_c = lambda p_ref` or `p_ref` (pressure control), or
//! `p_s V_s ln V - p_amb V` (isothermal gas); `V_c` is the volume enclosed by the faces of
//! pressure set `c` on the side away from the solid (see [`super::face_pressure`]). Fixed DOFs
//! take `u_i = lambda ubar_i` and are eliminated (zero residual, identity rows).

use std::sync::Arc;

use manta_linalg::{Assembler, LocalContribution, LowRankTerm, SparsityPattern, SymmetricMatrix};
use manta_solvers::{Problem, ProblemError};

use super::element::{SolidElementOutput, Tet10, DOFS, NODES};
use super::face_pressure::{
    add_face_volume_gradient, add_face_volume_hessian, face_volume, open_rim_nodes,
};
use super::mass::{consistent_element_mass, element_volume_weights, lumped_element_mass};
use super::material3d::SolidLaw;
use super::tet10::FACES;
use crate::fixed::FixedDofs;
use crate::spec_check::{check_density, per_element};
use crate::{CavityControl, CavityState, Load, Material, ModelError};

/// A pressure acting on element faces: the gas lies on the side of the faces away from the
/// solid and pushes on them (positive pressure pushes into the elements, as an ABAQUS `P`
/// distributed load).
#[derive(Clone, Debug)]
pub struct FacePressure {
    pub name: String,
    /// `(element, local face)` with faces numbered 0..=3 for ABAQUS S1..S4
    /// (S1 = 1-2-3, S2 = 1-4-2, S3 = 2-4-3, S4 = 3-4-1).
    pub faces: Vec<(usize, usize)>,
    /// Pressure control (`p = lambda p_ref` when scaled) or sealed isothermal gas.
    pub control: CavityControl,
}

/// Everything needed to build a [`SolidModel`].
#[derive(Clone, Debug)]
pub struct SolidSpec {
    /// Reference node positions (mm).
    pub nodes: Vec<[f64; 3]>,
    /// 10-node tetrahedra in ABAQUS C3D10 order (4 corners, then mid-edge nodes
    /// 5:(1-2) 6:(2-3) 7:(3-1) 8:(1-4) 9:(2-4) 10:(3-4)), corners positively oriented:
    /// `(x2-x1).((x3-x1)x(x4-x1)) > 0`.
    pub tets: Vec<[usize; 10]>,
    /// Material per element, or one for all (3D Lamé constants, `-1 < nu < 0.5`).
    pub material: Vec<Material>,
    /// Mass density (tonne/mm^3).
    pub density: f64,
    /// Fixed DOFs `(node, component, ubar)`: `u = lambda * ubar` (ubar = 0 for supports).
    pub constraints: Vec<(usize, usize, f64)>,
    /// [`Load::NodalForce`] and [`Load::Gravity`] (consistent `rho int N_a g dV`); the
    /// shell-only loads are refused.
    pub loads: Vec<Load>,
    pub pressures: Vec<FacePressure>,
}

impl SolidSpec {
    pub fn new(nodes: Vec<[f64; 3]>, tets: Vec<[usize; 10]>, material: Material) -> Self {
        SolidSpec {
            nodes,
            tets,
            material: vec![material],
            density: 0.0,
            constraints: Vec::new(),
            loads: Vec::new(),
            pressures: Vec::new(),
        }
    }

    /// Fixes the listed components of every node matching `pred`; returns the node count.
    pub fn fix_nodes_where(
        &mut self,
        pred: impl Fn([f64; 3]) -> bool,
        components: &[usize],
    ) -> usize {
        let mut count = 0;
        for (n, &p) in self.nodes.iter().enumerate() {
            if pred(p) {
                count += 1;
                for &c in components {
                    self.constraints.push((n, c, 0.0));
                }
            }
        }
        count
    }

    /// Boundary faces `(element, local face)` (faces used by one element only) whose 6 nodes
    /// all satisfy `pred`, in element order.
    pub fn boundary_faces_where(&self, pred: impl Fn([f64; 3]) -> bool) -> Vec<(usize, usize)> {
        boundary_faces(&self.tets)
            .into_iter()
            .filter(|&(e, f)| FACES[f].iter().all(|&k| pred(self.nodes[self.tets[e][k]])))
            .collect()
    }
}

/// All boundary faces `(element, local face)` of a tetrahedral mesh, in element order.
pub fn boundary_faces(tets: &[[usize; 10]]) -> Vec<(usize, usize)> {
    use std::collections::HashMap;
    let mut count: HashMap<[usize; 3], usize> = HashMap::new();
    let key = |e: usize, f: usize| {
        let mut k = [
            tets[e][FACES[f][0]],
            tets[e][FACES[f][1]],
            tets[e][FACES[f][2]],
        ];
        k.sort_unstable();
        k
    };
    for e in 0..tets.len() {
        for f in 0..4 {
            *count.entry(key(e, f)).or_insert(0) += 1;
        }
    }
    let mut out = Vec::new();
    for e in 0..tets.len() {
        for f in 0..4 {
            if count[&key(e, f)] == 1 {
                out.push((e, f));
            }
        }
    }
    out
}

/// Assembled solid model.
pub struct SolidModel {
    pub nodes: Vec<[f64; 3]>,
    pub elements: Vec<Tet10>,
    pub density: f64,
    pub fixed: Vec<bool>,
    pub prescribed: Vec<f64>,
    pub pressures: Vec<FacePressure>,
    /// The 6 global nodes of every face of every pressure set.
    pub pressure_faces: Vec<Vec<[usize; 6]>>,
    /// Rim nodes of open pressure sets (see [`super::face_pressure`]); empty when closed.
    pub open_rims: Vec<Vec<usize>>,
    reference_volumes: Vec<f64>,
    assembler: Assembler,
    /// `(set, face)` of each assembly entry after the elements.
    extras: Vec<(usize, usize)>,
    f_scaled: Vec<f64>,
    f_dead: Vec<f64>,
    any_prescribed: bool,
    force_scale: f64,
}

/// Checks the nodes, materials and density of `spec` and builds its reference elements, in
/// element order.
fn solid_elements(spec: &SolidSpec) -> Result<Vec<Tet10>, ModelError> {
    let nn = spec.nodes.len();
    let ne = spec.tets.len();
    if let Some(p) = spec
        .nodes
        .iter()
        .position(|p| p.iter().any(|v| !v.is_finite()))
    {
        return Err(ModelError::invalid("node", p, "finite coordinates (mm)"));
    }
    let material = per_element(&spec.material, ne, "material")?;
    let mut laws = Vec::with_capacity(ne);
    for m in &material {
        laws.push(SolidLaw::from_material(m)?);
    }
    check_density(spec.density)?;
    let mut elements = Vec::with_capacity(ne);
    for (e, t) in spec.tets.iter().enumerate() {
        if t.iter().any(|&n| n >= nn) {
            return Err(ModelError::invalid(
                "tetrahedron",
                format!("{e}: {t:?}"),
                &format!("node numbers below {nn}"),
            ));
        }
        let x: Vec<[f64; 3]> = t.iter().map(|&n| spec.nodes[n]).collect();
        let el = Tet10::new(*t, &x, laws[e]).map_err(|err| ModelError::AtElement {
            element: e,
            message: err.to_string(),
        })?;
        elements.push(el);
    }
    Ok(elements)
}

/// The faces of every pressure set as 6 global nodes, their open rims, and the element node
/// lists of the sparsity pattern (tetrahedra, then pressure faces) with the `(set, face)` of
/// each entry after the elements.
struct PressureAssembly {
    pressure_faces: Vec<Vec<[usize; 6]>>,
    open_rims: Vec<Vec<usize>>,
    lists: Vec<Vec<usize>>,
    extras: Vec<(usize, usize)>,
}

impl PressureAssembly {
    /// Resolves the `(element, local face)` pairs of `spec`'s pressure sets.
    fn new(spec: &SolidSpec) -> Result<Self, ModelError> {
        let ne = spec.tets.len();
        let mut lists: Vec<Vec<usize>> = spec.tets.iter().map(|t| t.to_vec()).collect();
        let mut extras = Vec::new();
        let mut pressure_faces = Vec::with_capacity(spec.pressures.len());
        let mut open_rims = Vec::with_capacity(spec.pressures.len());
        for (c, set) in spec.pressures.iter().enumerate() {
            let mut faces = Vec::with_capacity(set.faces.len());
            for &(e, f) in &set.faces {
                if e >= ne || f > 3 {
                    return Err(ModelError::invalid(
                        "pressure face",
                        format!("{}: element {e} face {f}", set.name),
                        &format!("element < {ne}, local face 0..=3 (S1..S4)"),
                    ));
                }
                let nodes: [usize; 6] = std::array::from_fn(|k| spec.tets[e][FACES[f][k]]);
                extras.push((c, faces.len()));
                lists.push(nodes.to_vec());
                faces.push(nodes);
            }
            open_rims.push(open_rim_nodes(&faces));
            pressure_faces.push(faces);
        }
        Ok(PressureAssembly {
            pressure_faces,
            open_rims,
            lists,
            extras,
        })
    }
}

/// The load-factor-scaled and dead nodal force vectors `(f_s, f_d)` of `spec`'s loads: nodal
/// forces, and gravity `f_a = rho int N_a dV g` per element.
fn solid_fixed_loads(spec: &SolidSpec) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let nn = spec.nodes.len();
    let mut f_scaled = vec![0.0; 3 * nn];
    let mut f_dead = vec![0.0; 3 * nn];
    for load in &spec.loads {
        let target = if load.is_scaled() {
            &mut f_scaled
        } else {
            &mut f_dead
        };
        match load {
            Load::NodalForce { node, force, .. } => {
                if *node >= nn {
                    return Err(ModelError::invalid("force node", node, "an existing node"));
                }
                for i in 0..3 {
                    target[3 * node + i] += force[i];
                }
            }
            Load::Gravity { acceleration, .. } => {
                for t in &spec.tets {
                    let x: Vec<[f64; 3]> = t.iter().map(|&n| spec.nodes[n]).collect();
                    let w = element_volume_weights(&x);
                    for a in 0..NODES {
                        for i in 0..3 {
                            target[3 * t[a] + i] += spec.density * w[a] * acceleration[i];
                        }
                    }
                }
            }
            other => {
                return Err(ModelError::invalid(
                    "load",
                    format!("{other:?}"),
                    "NodalForce or Gravity for solid models",
                ))
            }
        }
    }
    Ok((f_scaled, f_dead))
}

impl SolidModel {
    pub fn new(spec: SolidSpec) -> Result<Self, ModelError> {
        let nn = spec.nodes.len();
        if spec.tets.is_empty() {
            return Err(ModelError::Mesh("mesh has no tetrahedra".into()));
        }
        let elements = solid_elements(&spec)?;
        let fixed_dofs = FixedDofs::from_constraints(nn, &spec.constraints)?;
        let pressure = PressureAssembly::new(&spec)?;
        let assembler = Assembler::new(nn, 3, pressure.lists);
        let (f_scaled, f_dead) = solid_fixed_loads(&spec)?;

        let reference_volumes = pressure
            .pressure_faces
            .iter()
            .map(|faces| set_volume(&spec.nodes, faces))
            .collect();
        let mut model = SolidModel {
            nodes: spec.nodes,
            elements,
            density: spec.density,
            fixed: fixed_dofs.fixed,
            prescribed: fixed_dofs.prescribed,
            pressures: spec.pressures,
            pressure_faces: pressure.pressure_faces,
            open_rims: pressure.open_rims,
            reference_volumes,
            assembler,
            extras: pressure.extras,
            f_scaled,
            f_dead,
            any_prescribed: fixed_dofs.any_prescribed,
            force_scale: 1.0,
        };
        model.force_scale = model.reference_force_scale()?;
        Ok(model)
    }

    fn reference_force_scale(&self) -> Result<f64, ModelError> {
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut s = norm(&self.f_scaled) + norm(&self.f_dead);
        for (c, set) in self.pressures.iter().enumerate() {
            let mut g = vec![0.0; self.f_scaled.len()];
            add_set_gradient(&self.nodes, &self.pressure_faces[c], 1.0, &mut g);
            let p = match set.control {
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
        if self.any_prescribed {
            let u = vec![0.0; self.f_scaled.len()];
            let kv = self
                .hessian_times(&u, 0.0, &self.prescribed)
                .map_err(|e| ModelError::Element(e.to_string()))?;
            s += norm(&kv);
        }
        Ok(if s > 0.0 && s.is_finite() { s } else { 1.0 })
    }

    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Current positions `X + u`, with fixed DOFs set to `lambda * ubar`.
    pub fn positions(&self, u: &[f64], lambda: f64) -> Vec<[f64; 3]> {
        crate::fixed::positions(&self.nodes, &self.fixed, &self.prescribed, u, lambda)
    }

    /// Displacements with fixed DOFs set to `lambda * ubar`.
    pub fn full_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        crate::fixed::full_displacement(&self.fixed, &self.prescribed, u, lambda)
    }

    /// Volume and pressure of every pressure set.
    pub fn cavity_states(&self, u: &[f64], lambda: f64) -> Vec<CavityState> {
        self.states_at(&self.positions(u, lambda), lambda)
    }

    /// Volume and pressure of every pressure set at the positions `x`.
    fn states_at(&self, x: &[[f64; 3]], lambda: f64) -> Vec<CavityState> {
        (0..self.pressures.len())
            .map(|c| self.cavity_state(c, x, lambda))
            .collect()
    }

    fn cavity_state(&self, c: usize, x: &[[f64; 3]], lambda: f64) -> CavityState {
        let v = set_volume(x, &self.pressure_faces[c]);
        CavityState {
            volume: v,
            pressure: self.pressures[c]
                .control
                .pressure(v, lambda, self.reference_volumes[c]),
        }
    }

    /// Volume of pressure set `c` and its gradient with respect to the free DOFs.
    pub fn cavity_volume_gradient(&self, c: usize, u: &[f64], lambda: f64) -> (f64, Vec<f64>) {
        let x = self.positions(u, lambda);
        let mut g = vec![0.0; 3 * self.num_nodes()];
        add_set_gradient(&x, &self.pressure_faces[c], 1.0, &mut g);
        for (d, gd) in g.iter_mut().enumerate() {
            if self.fixed[d] {
                *gd = 0.0;
            }
        }
        (set_volume(&x, &self.pressure_faces[c]), g)
    }

    /// Strain energy (N mm = mJ).
    pub fn strain_energy(&self, u: &[f64], lambda: f64) -> Result<f64, ModelError> {
        let x = self.positions(u, lambda);
        let mut total = 0.0;
        for (e, el) in self.elements.iter().enumerate() {
            let xl: Vec<[f64; 3]> = el.nodes.iter().map(|&n| x[n]).collect();
            total += el.energy(&xl).map_err(|err| ModelError::AtElement {
                element: e,
                message: err.to_string(),
            })?;
        }
        Ok(total)
    }

    /// Reference volume of the solid (mm^3).
    pub fn volume(&self) -> f64 {
        self.elements.iter().map(|e| e.volume).sum()
    }

    /// Internal minus external force at every DOF, fixed ones included (their entries are the
    /// support reactions with opposite sign: the force the support exerts is `-r`).
    pub fn full_residual(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        let mut r = vec![0.0; 3 * self.num_nodes()];
        self.evaluate(u, lambda, &mut r, None, &mut Vec::new())?;
        Ok(r)
    }

    /// HRZ lumped mass per DOF (tonne), positive (see [`super::mass`]).
    pub fn lumped_mass(&self) -> Vec<f64> {
        let mut m = vec![0.0; 3 * self.num_nodes()];
        for el in &self.elements {
            let x: Vec<[f64; 3]> = el.nodes.iter().map(|&n| self.nodes[n]).collect();
            let me = lumped_element_mass(&x, self.density);
            for a in 0..NODES {
                for i in 0..3 {
                    m[3 * el.nodes[a] + i] += me[a];
                }
            }
        }
        m
    }

    /// Consistent mass matrix `rho int N_a N_b dV0` per direction, on the tangent's pattern.
    pub fn consistent_mass(&self) -> SymmetricMatrix {
        let mut m = SymmetricMatrix::zeros(self.assembler.pattern().clone());
        for el in &self.elements {
            let x: Vec<[f64; 3]> = el.nodes.iter().map(|&n| self.nodes[n]).collect();
            let me = consistent_element_mass(&x, self.density);
            let t = el.nodes;
            for a in 0..NODES {
                for b in 0..NODES {
                    if t[a] > t[b] {
                        continue;
                    }
                    for i in 0..3 {
                        m.add_to(3 * t[a] + i, 3 * t[b] + i, me[a][b]);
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
            self.kernel(e, &x, &states, local)
        })?;
        for c in 0..self.pressures.len() {
            if let Some(coef) = self.gas_rank_one_coefficient(c, &states[c]) {
                let mut g = vec![0.0; v.len()];
                add_set_gradient(&x, &self.pressure_faces[c], 1.0, &mut g);
                let gv: f64 = g.iter().zip(v).map(|(a, b)| a * b).sum();
                for (o, gi) in out.iter_mut().zip(&g) {
                    *o += coef * gv * gi;
                }
            }
        }
        Ok(out)
    }

    fn gas_rank_one_coefficient(&self, c: usize, state: &CavityState) -> Option<f64> {
        self.pressures[c]
            .control
            .gas_stiffness(state.volume, self.reference_volumes[c])
    }

    /// One assembly kernel call: a tetrahedron or a pressure face.
    fn kernel(
        &self,
        e: usize,
        x: &[[f64; 3]],
        states: &[CavityState],
        local: &mut LocalContribution,
    ) -> Result<(), ProblemError> {
        let ne = self.elements.len();
        if e < ne {
            let el = &self.elements[e];
            let xl: [[f64; 3]; NODES] = std::array::from_fn(|a| x[el.nodes[a]]);
            let hessian = if local.want_hessian {
                Some(&mut local.hessian[..DOFS * DOFS])
            } else {
                None
            };
            return el
                .evaluate(
                    &xl,
                    SolidElementOutput {
                        energy: &mut local.energy,
                        gradient: &mut local.gradient,
                        hessian,
                    },
                )
                .map_err(|err| ProblemError::msg(format!("element {e}: {err}")));
        }
        let (c, f) = self.extras[e - ne];
        // -p V_f: the gas pushes the faces; the potential itself is added globally.
        let p = states[c].pressure;
        let nodes = &self.pressure_faces[c][f];
        let pos: [[f64; 3]; 6] = std::array::from_fn(|k| x[nodes[k]]);
        add_face_volume_gradient(&pos, -p, &mut local.gradient);
        if local.want_hessian {
            add_face_volume_hessian(&pos, -p, &mut local.hessian);
        }
        Ok(())
    }

    /// Full residual (all DOFs) and optionally the unconstrained tangent values and rank-one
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
        let states = self.states_at(&x, lambda);
        if let Some(bad) = states.iter().position(|s| !s.volume.is_finite()) {
            return Err(ProblemError::msg(format!(
                "pressure set {bad} volume is not finite"
            )));
        }
        let mut energy = self
            .assembler
            .assemble(r, values, |e, local| self.kernel(e, &x, &states, local))?;
        let ud = self.full_displacement(u, lambda);
        for d in 0..r.len() {
            let f = lambda * self.f_scaled[d] + self.f_dead[d];
            r[d] -= f;
            energy -= f * ud[d];
        }
        for (c, set) in self.pressures.iter().enumerate() {
            let s = states[c];
            energy += set
                .control
                .potential(s.volume, s.pressure, self.reference_volumes[c]);
            if let Some(coef) = self.gas_rank_one_coefficient(c, &s) {
                let mut g = vec![0.0; r.len()];
                add_set_gradient(&x, &self.pressure_faces[c], 1.0, &mut g);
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

    /// The load vector `q = -dr/dlambda` on all DOFs (fixed ones zero).
    fn load_vector(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        let x = self.positions(u, lambda);
        let mut q = self.f_scaled.clone();
        for (c, set) in self.pressures.iter().enumerate() {
            if let CavityControl::Pressure {
                reference_pressure,
                scaled: true,
            } = set.control
            {
                add_set_gradient(&x, &self.pressure_faces[c], reference_pressure, &mut q);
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

/// Volume enclosed by a set of faces (global node lists) at positions `x`.
pub fn set_volume(x: &[[f64; 3]], faces: &[[usize; 6]]) -> f64 {
    faces.iter().map(|f| face_volume(&f.map(|n| x[n]))).sum()
}

/// Adds `scale * dV/dx` of a face set to `out` (3 per node).
pub fn add_set_gradient(x: &[[f64; 3]], faces: &[[usize; 6]], scale: f64, out: &mut [f64]) {
    let mut g = [0.0; 18];
    for f in faces {
        g.iter_mut().for_each(|v| *v = 0.0);
        add_face_volume_gradient(&f.map(|n| x[n]), scale, &mut g);
        for (k, &n) in f.iter().enumerate() {
            for i in 0..3 {
                out[3 * n + i] += g[3 * k + i];
            }
        }
    }
}

impl Problem for SolidModel {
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
