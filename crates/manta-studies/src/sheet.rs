//! A sheet design ready to simulate: the conforming mesh, the clamped outline segments, one
//! pressure cavity per dome chamber on the dome's inlet, the material and optional gravity.
//! Every study of a multi-dome design (rows, actuators, fins) builds one and hands it to the
//! protocols; the dome unit cell is the one-dome case.
//!
//! Pressures: the cavities of the inlets given to [`Sheet::pressurise`] carry the gauge
//! pressure `λ` kPa (the load parameter of the model), all other cavities are vented
//! (zero gauge pressure).
//!
//! Dome state: the signed height of a dome's apex over the plane of its base circle (fitted
//! to the deformed rim nodes, oriented by their counter-clockwise order, so the as-made dome
//! has `+h` however the sheet bends); a dome is inverted when that height is negative.

use manta_geometry::{mesh_design, DesignMesh, SheetDesign, Sizing};
use manta_mesh::vec3::{cross, norm, sub};
use manta_model::{Cavity, CavityControl, EdgeCondition, Load, Material, ShellModel, ShellSpec};

use crate::StudyError;

/// Reference pressure of a pressurised cavity: `λ = 1` is 1 kPa (in MPa).
const KPA: f64 = 1e-3;

/// What to build.
#[derive(Clone, Debug)]
pub struct SheetSetup {
    pub design: SheetDesign,
    pub material: Material,
    /// Mass density (tonne/mm^3).
    pub density: f64,
    /// Element size on the domes, chambers and sheet (mm); finer at the base and chamber
    /// circles.
    pub mesh_size: f64,
    /// Element size on the flat sheet far from the domes as a multiple of `mesh_size` (1 for
    /// rows; larger on wide sheets such as fins, whose dome-free areas then cost less: the
    /// size grades from the rims at 0.3 mm per mm).
    pub sheet_size_factor: f64,
    /// Outline segments `i` (from `outline[i]` to `outline[i + 1]`) that are clamped; every
    /// other edge is free.
    pub clamped_segments: Vec<usize>,
    /// Gravity acceleration (mm/s^2), a dead load on the sheet and the domes.
    pub gravity: Option<[f64; 3]>,
    /// Density of a liquid the sheet is immersed in (tonne/mm^3; 0: in air). Under gravity it
    /// buoys the material (a dead load `-ρ_l g` per volume of shell) and the air in the
    /// chambers (`ρ_l |g| V` of each chamber's as-made volume, upward, shared among the
    /// cavity's nodes by area).
    pub liquid_density: f64,
}

/// A built sheet: its mesh and model.
pub struct Sheet {
    pub setup: SheetSetup,
    pub mesh: DesignMesh,
    pub model: ShellModel,
    /// Cavity of each dome (`None`: the dome has no chamber).
    pub dome_cavity: Vec<Option<usize>>,
    /// What the dome states are measured on (borrowable while the model is lent out).
    pub frames: DomeFrames,
}

/// Reference positions, base-circle rings and apex nodes of the domes: the signed apex
/// height of each dome over its deformed base plane (see the module docs) from the
/// displacements alone (supports fixed at zero, no prescribed displacements).
#[derive(Clone, Debug)]
pub struct DomeFrames {
    nodes: Vec<[f64; 3]>,
    rims: Vec<Vec<usize>>,
    apexes: Vec<usize>,
}

impl DomeFrames {
    fn new(mesh: &DesignMesh) -> Self {
        DomeFrames {
            nodes: mesh.mesh.nodes.clone(),
            rims: mesh.rim_nodes.clone(),
            apexes: mesh.apex_nodes.clone(),
        }
    }

    fn position(&self, u: &[f64], k: usize) -> [f64; 3] {
        let p = self.nodes[k];
        [p[0] + u[3 * k], p[1] + u[3 * k + 1], p[2] + u[3 * k + 2]]
    }

    /// Signed apex height of every dome over its deformed base plane (mm).
    pub fn heights(&self, u: &[f64]) -> Vec<f64> {
        self.rims
            .iter()
            .zip(&self.apexes)
            .map(|(rim, &apex)| {
                let x: Vec<[f64; 3]> = rim.iter().map(|&k| self.position(u, k)).collect();
                let m = x.len() as f64;
                let mut c = [0.0; 3];
                for p in &x {
                    for i in 0..3 {
                        c[i] += p[i] / m;
                    }
                }
                // Newell normal of the counter-clockwise ring
                let mut n = [0.0; 3];
                for (j, p) in x.iter().enumerate() {
                    let q = x[(j + 1) % x.len()];
                    n[0] += (p[1] - q[1]) * (p[2] + q[2]);
                    n[1] += (p[2] - q[2]) * (p[0] + q[0]);
                    n[2] += (p[0] - q[0]) * (p[1] + q[1]);
                }
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
                let a = self.position(u, apex);
                ((a[0] - c[0]) * n[0] + (a[1] - c[1]) * n[1] + (a[2] - c[2]) * n[2]) / len
            })
            .collect()
    }

    /// Which domes are inverted (apex below the base plane).
    pub fn inverted(&self, u: &[f64]) -> Vec<bool> {
        self.heights(u).iter().map(|&h| h < 0.0).collect()
    }
}

fn on_segment(p: [f64; 3], a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2;
    let (qx, qy) = (a[0] + s * dx, a[1] + s * dy);
    p[2].abs() <= tol && (-1e-9..=1.0 + 1e-9).contains(&s) && (p[0] - qx).hypot(p[1] - qy) <= tol
}

/// The conforming mesh of a setup's design: `mesh_size` on the domes, chambers and (times
/// `sheet_size_factor`) the sheet, the rims refined in proportion.
pub fn design_mesh(setup: &SheetSetup) -> Result<DesignMesh, StudyError> {
    let design = &setup.design;
    design.validate()?;
    if !(setup.mesh_size.is_finite() && setup.mesh_size > 0.0) {
        return Err(StudyError::invalid(
            "mesh-size",
            setup.mesh_size,
            "a finite value > 0 mm",
        ));
    }
    if !(setup.sheet_size_factor.is_finite() && (1.0..=10.0).contains(&setup.sheet_size_factor)) {
        return Err(StudyError::invalid(
            "sheet size factor",
            setup.sheet_size_factor,
            "1 <= factor <= 10",
        ));
    }
    let default = Sizing::default_for(design);
    let f = setup.mesh_size / default.dome;
    let sizing = Sizing {
        base: setup.mesh_size * setup.sheet_size_factor,
        dome: setup.mesh_size,
        rim: default.rim * f,
        ..default
    };
    Ok(mesh_design(design, &sizing)?)
}

/// The buoyancy of a sheet immersed in `setup.liquid_density` under gravity `g` (see
/// [`SheetSetup::liquid_density`]); none in air.
fn buoyancy(setup: &SheetSetup, mesh: &DesignMesh, g: [f64; 3]) -> Result<Vec<Load>, StudyError> {
    let rho = setup.liquid_density;
    if !(rho.is_finite() && rho >= 0.0) {
        return Err(StudyError::invalid(
            "liquid density",
            rho,
            ">= 0 tonne/mm^3 (0: in air)",
        ));
    }
    if rho == 0.0 {
        return Ok(vec![]);
    }
    if setup.density <= 0.0 {
        return Err(StudyError::invalid(
            "density",
            setup.density,
            "> 0 tonne/mm^3 for buoyancy in a liquid",
        ));
    }
    let ratio = rho / setup.density;
    let mut loads = vec![Load::Gravity {
        acceleration: g.map(|x| -ratio * x),
        scaled: false,
    }];
    let nodes = &mesh.mesh.nodes;
    for (k, cavity) in mesh.cavities.iter().enumerate() {
        let lift = rho * mesh.cavity_volume(k);
        let areas: Vec<f64> = cavity
            .triangles
            .iter()
            .map(|t| triangle_area(nodes[t[0]], nodes[t[1]], nodes[t[2]]))
            .collect();
        let total: f64 = areas.iter().sum();
        for (t, a) in cavity.triangles.iter().zip(&areas) {
            for &n in t {
                loads.push(Load::NodalForce {
                    node: n,
                    force: g.map(|x| -lift * x * a / (3.0 * total)),
                    scaled: false,
                });
            }
        }
    }
    Ok(loads)
}

fn triangle_area(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

impl Sheet {
    /// Meshes the design and builds the model (all cavities vented).
    pub fn build(setup: SheetSetup) -> Result<Sheet, StudyError> {
        let design = &setup.design;
        let nseg = design.outline.len();
        if let Some(&bad) = setup.clamped_segments.iter().find(|&&s| s >= nseg) {
            return Err(StudyError::invalid(
                "clamped segment",
                bad,
                &format!("an outline segment index below {nseg}"),
            ));
        }
        let mesh = design_mesh(&setup)?;
        let mut spec = ShellSpec::new(mesh.mesh.clone(), design.thickness, setup.material);
        spec.density = setup.density;
        spec.parts = Some(mesh.part.clone());
        // base circles are rigid folds, chamber junctions hinges (separate parts)
        spec.regions = Some(mesh.region.clone());
        let extent = design
            .outline
            .iter()
            .fold(0.0_f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
        let tol = 1e-9 * extent.max(1.0);
        let segments: Vec<([f64; 2], [f64; 2])> = setup
            .clamped_segments
            .iter()
            .map(|&i| (design.outline[i], design.outline[(i + 1) % nseg]))
            .collect();
        for &n in &mesh.outline_nodes {
            let p = mesh.mesh.nodes[n];
            if segments.iter().any(|&(a, b)| on_segment(p, a, b, tol)) {
                for c in 0..3 {
                    spec.constraints.push((n, c, 0.0));
                }
            }
        }
        let clamped = segments.clone();
        spec.edges_where(
            move |p| clamped.iter().any(|&(a, b)| on_segment(p, a, b, tol)),
            EdgeCondition::Clamped,
        );
        if let Some(g) = setup.gravity {
            spec.loads.push(Load::Gravity {
                acceleration: g,
                scaled: false,
            });
            spec.loads.extend(buoyancy(&setup, &mesh, g)?);
        }
        let mut dome_cavity = vec![None; design.domes.len()];
        for (k, cavity) in mesh.cavities.iter().enumerate() {
            dome_cavity[cavity.dome] = Some(k);
            spec.cavities.push(Cavity {
                name: format!("chamber of dome {}", cavity.dome),
                triangles: cavity.triangles.clone(),
                control: CavityControl::Pressure {
                    reference_pressure: 0.0,
                    scaled: true,
                },
            });
        }
        let model = ShellModel::new(spec)?;
        Ok(Sheet {
            frames: DomeFrames::new(&mesh),
            setup,
            mesh,
            model,
            dome_cavity,
        })
    }

    /// Number of domes.
    pub fn domes(&self) -> usize {
        self.setup.design.domes.len()
    }

    /// The cavities of `inlets` carry `λ` kPa, all others are vented.
    pub fn pressurise(&mut self, inlets: &[usize]) -> Result<(), StudyError> {
        for (d, cavity) in self.dome_cavity.iter().enumerate() {
            let Some(c) = *cavity else { continue };
            let on = inlets.contains(&self.setup.design.domes[d].inlet);
            self.model.set_cavity_control(
                c,
                CavityControl::Pressure {
                    reference_pressure: if on { KPA } else { 0.0 },
                    scaled: true,
                },
            )?;
        }
        Ok(())
    }

    /// Domes fed by `inlets`.
    pub fn domes_on(&self, inlets: &[usize]) -> Vec<usize> {
        (0..self.domes())
            .filter(|&d| {
                self.dome_cavity[d].is_some() && inlets.contains(&self.setup.design.domes[d].inlet)
            })
            .collect()
    }

    /// Signed apex height of every dome over its deformed base plane (mm).
    pub fn dome_heights(&self, u: &[f64]) -> Vec<f64> {
        self.frames.heights(u)
    }

    /// Which domes are inverted (apex below the base plane).
    pub fn inverted(&self, u: &[f64]) -> Vec<bool> {
        self.frames.inverted(u)
    }

    /// Strain energy (mJ = N mm) at `u`.
    pub fn strain_energy_mj(&self, u: &[f64]) -> Result<f64, StudyError> {
        let (m, b) = self.model.strain_energy(u, 0.0)?;
        Ok(m + b)
    }

    /// Displacements that mirror the caps of the `chosen` domes through their base planes
    /// (the as-made sheet elsewhere): a start for finding an inverted stable state.
    pub fn mirrored(&self, chosen: &[bool]) -> Vec<f64> {
        let mut u = vec![0.0; self.model.num_nodes() * 3];
        for (d, &on) in chosen.iter().enumerate() {
            if !on {
                continue;
            }
            let cap_region = 1 + d;
            for (t, tri) in self.mesh.mesh.triangles.iter().enumerate() {
                if self.mesh.region[t] != cap_region {
                    continue;
                }
                for &k in tri {
                    u[3 * k + 2] = -2.0 * self.mesh.mesh.nodes[k][2];
                }
            }
        }
        for (ui, &fixed) in u.iter_mut().zip(&self.model.fixed) {
            if fixed {
                *ui = 0.0;
            }
        }
        u
    }
}

/// The setup's design as a printable solid (see [`manta_geometry::printable_shells`]): one
/// closed shell per part of its mesh.
pub fn printable(setup: &SheetSetup) -> Result<Vec<manta_geometry::Shell>, StudyError> {
    let mesh = design_mesh(setup)?;
    Ok(manta_geometry::printable_shells(
        &mesh,
        setup.design.thickness,
    )?)
}
