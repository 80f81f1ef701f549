//! The dome unit cell of the paper: a square sheet `UC x UC`, a spherical-cap dome (base radius
//! `R`, apex height `h`, thickness `t`) at its centre, optionally the pressure chamber
//! (`Rc = R + 1.5`, `hc = h + 1`). Builds the shell models of the indentation and pneumatic tests.

use manta_geometry::{mesh_design, ChamberSpec, DesignMesh, DomeSpec, SheetDesign, Sizing};
use manta_model::{Cavity, CavityControl, EdgeCondition, Material, ShellModel, ShellSpec};
use serde::{Deserialize, Serialize};

use crate::checks::positive;
use crate::StudyError;

/// Support of the cell's outer edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeSupport {
    /// Positions and tangent plane fixed.
    Clamped,
    /// Positions fixed, free to rotate.
    Pinned,
}

/// Constitutive law of the sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaterialLaw {
    /// St. Venant–Kirchhoff (linear elastic with large rotations, as ABAQUS NLGEOM elastic).
    Svk,
    /// Compressible neo-Hookean, plane stress.
    NeoHookean,
}

/// Parameters of a dome cell study (mm, MPa).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DomeCell {
    pub height: f64,
    pub thickness: f64,
    pub radius: f64,
    pub cell: f64,
    pub youngs: f64,
    pub poisson: f64,
    pub material: MaterialLaw,
    pub edge: EdgeSupport,
    /// Nodes within this horizontal distance of the apex are pushed together (mm).
    pub patch_radius: f64,
    /// Keep the patch's tangent plane along the patch circle in the indentation model (the
    /// patch is its own part, its circle clamped on both sides): the curvature jumps across
    /// that circle, and stencils fitted across it converge at O(h) only (see
    /// [`DomeCell::indentation_spec`]). Off by default: with it the h = 3.2 mm peak force
    /// went from 3.043 N (mesh 0.8) to 2.973 N (0.56), -2.3 %, and the path at 0.56 jumped
    /// over the first zero crossing, while without it the peak converges monotonically (3.030,
    /// 3.084, 3.123, 3.149 N on 0.8 ... 0.28).
    pub clamp_patch_edge: bool,
    /// Element size on the dome (mm); the rim and sheet sizes scale with it.
    pub mesh_size: f64,
    /// Mass density (tonne/mm^3).
    pub density: f64,
}

impl Default for DomeCell {
    fn default() -> Self {
        DomeCell {
            height: 6.5,
            thickness: 0.75,
            radius: 8.0,
            cell: 22.0,
            youngs: 26.0,
            poisson: 0.45,
            material: MaterialLaw::Svk,
            edge: EdgeSupport::Clamped,
            patch_radius: 1.0,
            clamp_patch_edge: false,
            mesh_size: 0.8,
            density: 1.22e-9,
        }
    }
}

impl DomeCell {
    /// Checks every field; geometric feasibility is checked by the geometry crate.
    pub fn validate(&self, with_chamber: bool) -> Result<(), StudyError> {
        positive("height", self.height, "mm")?;
        positive("thickness", self.thickness, "mm")?;
        positive("radius", self.radius, "mm")?;
        positive("cell", self.cell, "mm")?;
        positive("youngs", self.youngs, "MPa")?;
        positive("mesh-size", self.mesh_size, "mm")?;
        // physically meaningful ranges: outside them the arithmetic breaks down (a modulus of
        // 1e300 MPa overflowed the stiffness and was reported as a mechanism)
        let shown = manta_output::format_f64;
        if !(1e-6..=1e6).contains(&self.youngs) {
            let range = "1e-6 <= E <= 1e6 MPa (1 Pa to 1000 GPa)";
            return Err(StudyError::invalid("youngs", shown(self.youngs), range));
        }
        if self.thickness < 1e-3 {
            let range = "t >= 1e-3 mm (1 um)";
            return Err(StudyError::invalid(
                "thickness",
                shown(self.thickness),
                range,
            ));
        }
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(StudyError::invalid(
                "poisson",
                self.poisson,
                "-1 < nu < 0.5",
            ));
        }
        if !(self.patch_radius.is_finite()
            && self.patch_radius >= 0.0
            && self.patch_radius < self.radius)
        {
            return Err(StudyError::invalid(
                "patch-radius",
                self.patch_radius,
                &format!("0 <= r < R = {} mm", self.radius),
            ));
        }
        if !(self.density.is_finite() && (0.0..=1e-7).contains(&self.density)) {
            return Err(StudyError::invalid(
                "density",
                shown(self.density),
                "0 <= density <= 1e-7 tonne/mm^3 (100 g/cm^3)",
            ));
        }
        if self.mesh_size > self.radius / 3.0 {
            return Err(StudyError::invalid(
                "mesh-size",
                self.mesh_size,
                &format!("at most R/3 = {:.3} mm", self.radius / 3.0),
            ));
        }
        self.design(with_chamber).validate()?;
        Ok(())
    }

    pub fn design(&self, with_chamber: bool) -> SheetDesign {
        let mut dome = DomeSpec::new(self.radius, self.height);
        if with_chamber {
            dome.chamber = Some(ChamberSpec::paper_default(&dome));
        }
        SheetDesign::unit_cell(self.cell, dome).with_thickness(self.thickness)
    }

    /// Element sizes of the cell mesh: `mesh_size` on the dome *and on the sheet*, the
    /// default rim-to-dome ratio at the base and chamber circles.
    ///
    /// The sheet of a clamped cell is no far field: the annulus between the base circle and
    /// the clamped edge (3 mm wide at the edge mid-points for the paper's cell) carries the
    /// fold's bending moment into the clamp. With the generic far-field size (`UC / 10` scaled
    /// by `mesh_size / (R / 12)`, i.e. 3.3 `mesh_size`) it had two to three elements across, and at h = 6.5, mesh 0.4, the
    /// indentation peak force rose +1.0 % when only the sheet size was halved and +2.0 % at
    /// the dome size, more than halving the dome (+1.3 %) or the rim (+0.7 %) alone.
    pub fn sizing(&self, design: &SheetDesign) -> Sizing {
        let default = Sizing::default_for(design);
        let f = self.mesh_size / default.dome;
        Sizing {
            base: self.mesh_size,
            dome: self.mesh_size,
            rim: default.rim * f,
            ..default
        }
    }

    pub fn material(&self) -> Material {
        match self.material {
            MaterialLaw::Svk => Material::StVenantKirchhoff {
                youngs: self.youngs,
                poisson: self.poisson,
            },
            MaterialLaw::NeoHookean => Material::NeoHookean {
                youngs: self.youngs,
                poisson: self.poisson,
            },
        }
    }

    /// Mesh of the cell (with or without the chamber). The indentation mesh (no chamber) is
    /// refined at the apex (size 0.4 `mesh_size`, graded outwards) and conforms to the patch
    /// circle, so the pushed disk is the same on every mesh (with nodes only inside it, the
    /// loaded region grows with refinement and the peak force converges slowly from below).
    pub fn mesh(&self, with_chamber: bool) -> Result<DesignMesh, StudyError> {
        self.validate(with_chamber)?;
        let design = self.design(with_chamber);
        let mut sizing = self.sizing(&design);
        if !with_chamber {
            sizing.apex = Some(0.4 * self.mesh_size);
            if self.patch_radius > 0.0 {
                sizing.apex_circle = Some(self.patch_radius);
            }
        }
        Ok(mesh_design(&design, &sizing)?)
    }

    /// Shell spec with the cell edges supported (no loads yet).
    pub fn spec(&self, mesh: &DesignMesh) -> ShellSpec {
        let mut spec = ShellSpec::new(mesh.mesh.clone(), self.thickness, self.material());
        spec.density = self.density;
        spec.parts = Some(mesh.part.clone());
        // The base circle is a fold between the cap and the flat sheet (rigid, as in the
        // printed part); chamber junctions stay hinges (separate parts).
        spec.regions = Some(mesh.region.clone());
        let half = 0.5 * self.cell;
        let on_edge = move |p: [f64; 3]| {
            (p[0].abs() - half).abs() < 1e-9 * half || (p[1].abs() - half).abs() < 1e-9 * half
        };
        for &n in &mesh.outline_nodes {
            for c in 0..3 {
                spec.constraints.push((n, c, 0.0));
            }
        }
        if self.edge == EdgeSupport::Clamped {
            spec.edges_where(on_edge, EdgeCondition::Clamped);
        }
        spec
    }

    /// Nodes of the indenter patch (horizontal distance to the apex `<= patch_radius`; at
    /// least the apex node).
    pub fn patch_nodes(&self, mesh: &DesignMesh) -> Vec<usize> {
        let apex = mesh.apex_nodes[0];
        let c = mesh.mesh.nodes[apex];
        // The mesh conforms to the patch circle: keep its nodes despite round-off.
        let r2 = (self.patch_radius * (1.0 + 1e-9)).powi(2);
        let half_height = 0.5 * self.height;
        let mut nodes = mesh.mesh.nodes_where(|p| {
            (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) <= r2 && p[2] > half_height
        });
        if !nodes.contains(&apex) {
            nodes.push(apex);
        }
        nodes.sort_unstable();
        nodes
    }

    /// Indentation spec on `mesh` (without chamber): the `patch` nodes pushed down by
    /// `lambda` mm (`u_z = -lambda`, in-plane free).
    ///
    /// With [`Self::clamp_patch_edge`] the patch triangles form a part of their own and the
    /// patch circle is clamped on both sides. The pushed disk moves as a rigid body in `w`, so
    /// the exact surface leaves it tangentially while its curvature jumps at the circle
    /// (zero inside, the largest bending moment of the shell just outside). A quadratic
    /// fitted across that jump is an O(h) error in the edge slopes: a clamped flat plate with
    /// a rigid boss (b = 1, a = 8 mm) converged at O(h) from below (-18.8 % at h = 0.8,
    /// -4.4 % at h = 0.2 mm), with the clamped circle at O(h^2) (-6.3 %, -0.42 %), see
    /// `manta-model/tests/boss_plate_convergence.rs`. The clamp keeps the reference tangent
    /// plane along the circle, while the patch's in-plane freedom would tilt it by `u_r / rho`:
    /// negligible, on the clamped cap alone (R = 8, h = 3.2, b = 1 mm) both extrapolate to
    /// 6.62-6.65 N/mm.
    pub fn indentation_spec(&self, mesh: &DesignMesh, patch: &[usize]) -> ShellSpec {
        let mut spec = self.spec(mesh);
        for &n in patch {
            spec.constraints.push((n, 2, -1.0));
        }
        if self.clamp_patch_edge && self.patch_radius > 0.0 {
            let in_patch = |n: &usize| patch.binary_search(n).is_ok();
            let mut parts = mesh.part.clone();
            let patch_part = parts.iter().max().map_or(0, |p| p + 1);
            for (t, tri) in mesh.mesh.triangles.iter().enumerate() {
                if tri.iter().all(in_patch) {
                    parts[t] = patch_part;
                }
            }
            spec.parts = Some(parts);
            let c = mesh.mesh.nodes[mesh.apex_nodes[0]];
            let (r, half_height) = (self.patch_radius, 0.5 * self.height);
            // the mesh conforms to the patch circle: its nodes lie on it up to round-off
            let on_circle = move |p: [f64; 3]| {
                ((p[0] - c[0]).hypot(p[1] - c[1]) - r).abs() <= 1e-9 * r && p[2] > half_height
            };
            spec.edges_where(on_circle, EdgeCondition::Clamped);
        }
        spec
    }

    /// Indentation model: chamber off, patch pushed down by `lambda` mm (u_z = -lambda).
    pub fn indentation_model(&self) -> Result<(ShellModel, DesignMesh, Vec<usize>), StudyError> {
        let mesh = self.mesh(false)?;
        let patch = self.patch_nodes(&mesh);
        let model = ShellModel::new(self.indentation_spec(&mesh, &patch))?;
        Ok((model, mesh, patch))
    }

    /// The same cell with the patch released (every DOF of the dome free).
    pub fn released_model(&self, mesh: &DesignMesh) -> Result<ShellModel, StudyError> {
        Ok(ShellModel::new(self.spec(mesh))?)
    }

    /// Pneumatic model: chamber on, cavity pressure `lambda * 1 kPa` (pressure control), or
    /// sealed gas when `gas` is given as `(absolute pressure MPa, volume mm^3)` with ambient
    /// `ambient` MPa outside.
    pub fn pneumatic_model(
        &self,
        mesh: &DesignMesh,
        gas: Option<(f64, f64, f64)>,
    ) -> Result<ShellModel, StudyError> {
        let mut spec = self.spec(mesh);
        let control = match gas {
            None => CavityControl::Pressure {
                reference_pressure: 1e-3,
                scaled: true,
            },
            Some((p, v, ambient)) => CavityControl::IsothermalGas {
                sealed_pressure: p,
                sealed_volume: Some(v),
                ambient_pressure: ambient,
            },
        };
        let cavity = mesh
            .cavities
            .first()
            .ok_or_else(|| StudyError::solve("pneumatic", "the design has no chamber"))?;
        spec.cavities.push(Cavity {
            name: "chamber".into(),
            triangles: cavity.triangles.clone(),
            control,
        });
        Ok(ShellModel::new(spec)?)
    }
}
