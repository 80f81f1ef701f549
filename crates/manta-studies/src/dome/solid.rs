//! Solid (C3D10) model of the dome cell for the indentation test: the shell mid-surface mesh
//! of the cell extruded through the thickness into `layers` layers of 10-node tetrahedra
//! ([`manta_geometry::extrude_shell`]).
//!
//! Supports and load (the solid counterparts of the shell's):
//! * clamped: every node of the cell's four side faces fixed (all 3 components);
//! * pinned: only the nodes of the side faces on the mid-plane line (`zeta = 0`) fixed, so
//!   the section can rotate about it;
//! * indenter: the nodes of the TOP surface above the shell's patch disk are pushed down
//!   together (`u_z = -lambda`, in-plane free). On the cap, a mid-surface circle of radius
//!   `a` lies under the top-surface circle `a (1 + t / (2 rho))` (offset along the sphere
//!   normal), so top nodes within that radius of the apex axis are taken.
//!
//! Results keep the shell's layout: curve states and the released state are reported by the
//! displacement of the mid-surface nodes (the solid nodes at `zeta = 0` on each vertex line).

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use manta_geometry::{extrude_shell, Cap, DesignMesh, SolidMesh, TetQuality};
use manta_linalg::{LowRankTerm, SparsityPattern, SymmetricMatrix};
use manta_model::solid::{SolidModel, SolidSpec};
use manta_model::{ModelError, StructuralModel};
use manta_solvers::{Problem, ProblemError};

use super::cell::{DomeCell, EdgeSupport};
use super::indentable::Indentable;
use super::indentation::{self, IndentationOptions, IndentationResult};
use crate::StudyError;

/// Elements through the thickness when none are asked for (`manta dome --element solid`,
/// the solid decks): the smallest count [`SolidCell::new`] accepts.
pub const DEFAULT_LAYERS: usize = 2;

/// A solid model of the cell with the map from mid-surface vertices to solid nodes.
pub struct SolidCellModel {
    pub model: SolidModel,
    /// Solid node at `zeta = 0` above each mid-surface vertex.
    pub mid_surface: Arc<Vec<usize>>,
}

impl Problem for SolidCellModel {
    fn num_dofs(&self) -> usize {
        self.model.num_dofs()
    }
    fn pattern(&self) -> Arc<SparsityPattern> {
        self.model.pattern()
    }
    fn residual(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        q: &mut [f64],
    ) -> Result<Option<f64>, ProblemError> {
        self.model.residual(u, lambda, r, q)
    }
    fn residual_only(
        &mut self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
    ) -> Result<Option<f64>, ProblemError> {
        self.model.residual_only(u, lambda, r)
    }
    fn tangent(
        &mut self,
        u: &[f64],
        lambda: f64,
        values: &mut [f64],
        low_rank: &mut Vec<LowRankTerm>,
    ) -> Result<(), ProblemError> {
        self.model.tangent(u, lambda, values, low_rank)
    }
    fn fixed_dofs(&self) -> Option<&[bool]> {
        self.model.fixed_dofs()
    }
    fn force_scale(&self) -> f64 {
        self.model.force_scale()
    }
}

impl StructuralModel for SolidCellModel {
    fn node_count(&self) -> usize {
        self.model.num_nodes()
    }
    fn full_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        self.model.full_displacement(u, lambda)
    }
    fn full_residual(&self, u: &[f64], lambda: f64) -> Result<Vec<f64>, ProblemError> {
        self.model.full_residual(u, lambda)
    }
    fn total_strain_energy(&self, u: &[f64], lambda: f64) -> Result<f64, ModelError> {
        self.model.strain_energy(u, lambda)
    }
    fn consistent_mass(&self) -> SymmetricMatrix {
        self.model.consistent_mass()
    }
}

impl Indentable for SolidCellModel {
    fn surface_displacement(&self, u: &[f64], lambda: f64) -> Vec<f64> {
        let d = self.model.full_displacement(u, lambda);
        self.mid_surface
            .iter()
            .flat_map(|&n| [d[3 * n], d[3 * n + 1], d[3 * n + 2]])
            .collect()
    }
}

/// The solid indentation setup: spec with supports (no indenter), indenter nodes, meshes.
pub struct SolidCell {
    pub spec: SolidSpec,
    pub patch: Vec<usize>,
    pub mesh: DesignMesh,
    pub solid: SolidMesh,
    pub mid_surface: Arc<Vec<usize>>,
}

/// Mesh statistics of a solid run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SolidMeshInfo {
    pub layers: usize,
    pub tetrahedra: usize,
    pub nodes: usize,
    pub patch_nodes: usize,
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    pub max_aspect: f64,
    pub mean_aspect: f64,
}

impl SolidMeshInfo {
    fn new(cell: &SolidCell) -> Self {
        let q: TetQuality = cell.solid.quality;
        SolidMeshInfo {
            layers: cell.solid.layers,
            tetrahedra: cell.solid.tets.len(),
            nodes: cell.solid.nodes.len(),
            patch_nodes: cell.patch.len(),
            min_dihedral_deg: q.min_dihedral_deg,
            max_dihedral_deg: q.max_dihedral_deg,
            max_aspect: q.max_aspect,
            mean_aspect: q.mean_aspect,
        }
    }
}

impl SolidCell {
    /// Builds the solid cell (no chamber) with `layers >= 2` elements through the thickness.
    pub fn new(cell: &DomeCell, layers: usize) -> Result<Self, StudyError> {
        if !(2..=16).contains(&layers) {
            return Err(StudyError::invalid("layers", layers, "2 ..= 16"));
        }
        let mesh = cell.mesh(false)?;
        let solid = extrude_shell(&mesh.mesh, cell.thickness, layers)?;
        let half_t = 0.5 * cell.thickness;
        let at = |n: usize, zeta: f64| (solid.through_thickness[n] - zeta).abs() < 1e-9 * half_t;
        let mut mid = HashMap::new();
        for (n, b) in solid.base_vertex.iter().enumerate() {
            if let Some(v) = b {
                if at(n, 0.0) {
                    mid.insert(*v, n);
                }
            }
        }
        let mid_surface: Vec<usize> = (0..solid.surface_vertices)
            .map(|v| {
                mid.get(&v).copied().ok_or_else(|| {
                    StudyError::solve("solid mesh", format!("no mid-plane node above vertex {v}"))
                })
            })
            .collect::<Result<_, _>>()?;

        let mut spec = SolidSpec::new(solid.nodes.clone(), solid.tets.clone(), cell.material());
        spec.density = cell.density;
        let half = 0.5 * cell.cell;
        let on_side = |p: [f64; 3]| {
            (p[0].abs() - half).abs() < 1e-9 * half || (p[1].abs() - half).abs() < 1e-9 * half
        };
        for (n, &p) in solid.nodes.iter().enumerate() {
            let supported = match cell.edge {
                EdgeSupport::Clamped => on_side(p),
                EdgeSupport::Pinned => on_side(p) && at(n, 0.0),
            };
            if supported {
                for c in 0..3 {
                    spec.constraints.push((n, c, 0.0));
                }
            }
        }
        // indenter: the top surface is the side the apex normal points to (up)
        let apex = mesh.apex_nodes[0];
        let top = if solid.normals[apex][2] > 0.0 {
            half_t
        } else {
            -half_t
        };
        let c = solid.nodes[mid_surface[apex]];
        let rho = Cap::new(cell.radius, cell.height).sphere_radius();
        let reach = cell.patch_radius * (1.0 + half_t / rho) * (1.0 + 1e-6);
        let top_apex = solid.corner(apex, if top > 0.0 { layers } else { 0 });
        let mut patch: Vec<usize> = (0..solid.nodes.len())
            .filter(|&n| {
                let p = solid.nodes[n];
                at(n, top)
                    && (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) <= reach * reach
                    && p[2] > 0.5 * cell.height
            })
            .collect();
        if !patch.contains(&top_apex) {
            patch.push(top_apex);
            patch.sort_unstable();
        }
        Ok(SolidCell {
            spec,
            patch,
            mesh,
            solid,
            mid_surface: Arc::new(mid_surface),
        })
    }

    /// The model with the indenter nodes pushed down by `lambda` (`u_z = -lambda`).
    pub fn indentation_model(&self) -> Result<SolidCellModel, StudyError> {
        let mut spec = self.spec.clone();
        for &n in &self.patch {
            spec.constraints.push((n, 2, -1.0));
        }
        Ok(SolidCellModel {
            model: SolidModel::new(spec)?,
            mid_surface: self.mid_surface.clone(),
        })
    }

    /// The same cell with the indenter released.
    pub fn released_model(&self) -> Result<SolidCellModel, StudyError> {
        Ok(SolidCellModel {
            model: SolidModel::new(self.spec.clone())?,
            mid_surface: self.mid_surface.clone(),
        })
    }
}

/// Runs the indentation test on the solid model of the cell.
pub fn run(
    cell: &DomeCell,
    layers: usize,
    opts: &IndentationOptions,
) -> Result<(IndentationResult, SolidMeshInfo), StudyError> {
    let start = Instant::now();
    let setup = SolidCell::new(cell, layers)?;
    let info = SolidMeshInfo::new(&setup);
    let model = setup.indentation_model()?;
    let result = indentation::run_model(
        cell.height,
        opts,
        start,
        model,
        setup.mesh.clone(),
        &setup.patch,
        |_| setup.released_model(),
    )?;
    Ok((result, info))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The solid cell: supports on the side faces only, indenter on the top surface at the
    /// apex, mid-surface map onto the shell vertices.
    #[test]
    fn solid_cell_supports_and_patch() {
        let cell = DomeCell {
            height: 3.2,
            mesh_size: 1.6,
            ..DomeCell::default()
        };
        let s = SolidCell::new(&cell, 2).unwrap();
        let half = 0.5 * cell.cell;
        for &(n, _, _) in &s.spec.constraints {
            let p = s.spec.nodes[n];
            assert!(p[0].abs().max(p[1].abs()) > half - 1e-9);
        }
        assert!(s.patch.len() >= 3);
        for &n in &s.patch {
            let p = s.spec.nodes[n];
            assert!((p[0].hypot(p[1])) < 1.1 * cell.patch_radius);
            assert!(p[2] > cell.height);
        }
        for (v, &n) in s.mid_surface.iter().enumerate() {
            let (a, b) = (s.mesh.mesh.nodes[v], s.spec.nodes[n]);
            assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-12));
        }
        assert!(SolidCell::new(&cell, 1).is_err());
    }
}
