//! The row study: build the row, inflate and vent it, measure and classify its states.

use std::time::Instant;

use manta_geometry::{ChamberSpec, DomeSpec, SheetDesign};
use manta_model::Material;
use serde::{Deserialize, Serialize};

use super::observe::RowFrame;
use crate::protocols::{inflate_and_vent, Inflation, InflationOptions, VentedState};
use crate::sheet::{Sheet, SheetSetup};
use crate::StudyError;

/// Standard gravity (mm/s^2).
const GRAVITY: f64 = 9806.65;

/// A row actuator (mm, MPa, tonne/mm^3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RowDesign {
    /// Dome height of each cell, root first (mm).
    pub heights: Vec<f64>,
    /// Inlet of each cell's chamber (empty: all on inlet 0).
    pub inlets: Vec<usize>,
    pub cell: f64,
    pub thickness: f64,
    pub radius: f64,
    /// Chamber base radius and height over the dome's: `Rc = R + chamber_radius_offset`,
    /// `hc = h + chamber_height_offset` (mm).
    pub chamber_radius_offset: f64,
    pub chamber_height_offset: f64,
    pub youngs: f64,
    pub poisson: f64,
    pub density: f64,
    /// Element size on the domes and the sheet (mm).
    pub mesh_size: f64,
    /// Gravity along -z (the row horizontal).
    pub gravity: bool,
}

impl Default for RowDesign {
    fn default() -> Self {
        RowDesign {
            heights: vec![6.5; 5],
            inlets: Vec::new(),
            cell: 22.0,
            thickness: 0.75,
            radius: 8.0,
            chamber_radius_offset: 1.5,
            chamber_height_offset: 1.0,
            youngs: 26.0,
            poisson: 0.45,
            density: 1.2e-9,
            mesh_size: 0.8,
            gravity: false,
        }
    }
}

impl RowDesign {
    /// Checks the fields the geometry does not (the geometry checks that domes fit).
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.heights.is_empty() {
            return Err(StudyError::invalid(
                "heights",
                "an empty list",
                "one dome height per cell (at least one)",
            ));
        }
        if self.heights.len() > 50 {
            return Err(StudyError::invalid(
                "heights",
                format!("{} cells", self.heights.len()),
                "at most 50 cells",
            ));
        }
        if !self.inlets.is_empty() && self.inlets.len() != self.heights.len() {
            return Err(StudyError::invalid(
                "inlets",
                format!("{} entries", self.inlets.len()),
                &format!("one inlet per cell ({} cells)", self.heights.len()),
            ));
        }
        for (field, v) in [
            ("chamber radius offset", self.chamber_radius_offset),
            ("chamber height offset", self.chamber_height_offset),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(StudyError::invalid(field, v, "a finite value > 0 mm"));
            }
        }
        crate::checks::sheet_fields(
            self.youngs,
            self.poisson,
            self.density,
            self.mesh_size,
            self.radius,
        )?;
        self.design().validate()?;
        Ok(())
    }

    /// The sheet design (cells along x, root cell first).
    pub fn design(&self) -> SheetDesign {
        let mut design = SheetDesign::row(self.heights.len(), self.cell, &[]);
        design.thickness = self.thickness;
        design.domes = self
            .heights
            .iter()
            .enumerate()
            .map(|(i, &h)| {
                let mut d = DomeSpec::new(self.radius, h).at([i as f64 * self.cell, 0.0]);
                d.chamber = Some(ChamberSpec {
                    radius: self.radius + self.chamber_radius_offset,
                    height: h + self.chamber_height_offset,
                });
                d.inlet = self.inlets.get(i).copied().unwrap_or(0);
                d
            })
            .collect();
        design
    }

    /// What to build: the root edge (outline segment 3, `x = -UC/2`) clamped.
    pub fn setup(&self) -> SheetSetup {
        SheetSetup {
            design: self.design(),
            material: Material::StVenantKirchhoff {
                youngs: self.youngs,
                poisson: self.poisson,
            },
            density: self.density,
            mesh_size: self.mesh_size,
            sheet_size_factor: 1.0,
            clamped_segments: vec![3],
            gravity: self.gravity.then_some([0.0, 0.0, -GRAVITY]),
            liquid_density: 0.0,
        }
    }

    /// Distinct inlets, ascending.
    pub fn inlet_ids(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = (0..self.heights.len())
            .map(|i| self.inlets.get(i).copied().unwrap_or(0))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

/// Options of the row study.
#[derive(Clone, Debug, PartialEq)]
pub struct RowOptions {
    pub inflation: InflationOptions,
    /// Inlets actuated (empty: all).
    pub actuate: Vec<usize>,
}

impl Default for RowOptions {
    fn default() -> Self {
        RowOptions {
            inflation: InflationOptions {
                vent_plateaus: true,
                ..InflationOptions::default()
            },
            actuate: Vec::new(),
        }
    }
}

/// A stable state of the row after venting.
#[derive(Clone, Debug, Serialize)]
pub struct RowState {
    /// Where it was vented from: `"plateau k"` or `"top"` (the end of the rise).
    pub vented_from: String,
    /// Pressure vented from (kPa).
    pub from_pressure_kpa: f64,
    pub inverted: Vec<bool>,
    pub tip_displacement_mm: f64,
    pub curvature_per_mm: f64,
    #[serde(rename = "strain_energy_mJ")]
    pub strain_energy_mj: f64,
    pub stable: bool,
    pub negative_pivots: usize,
    #[serde(skip)]
    pub u: Vec<f64>,
}

/// Classification of the actuator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RowClass {
    /// No dome inverted under the actuation.
    Monostable,
    /// Domes inverted and all snapped back on venting.
    Metastable,
    /// Domes stay inverted after venting (the row stays curved).
    Bistable,
    /// Domes inverted, but the state vented from the top of the rise is missing (its vent
    /// failed) or could not be certified stable.
    Inconclusive,
}

impl RowClass {
    /// The class as written in the JSON summary.
    pub fn as_str(self) -> &'static str {
        match self {
            RowClass::Monostable => "monostable",
            RowClass::Metastable => "metastable",
            RowClass::Bistable => "bistable",
            RowClass::Inconclusive => "inconclusive",
        }
    }
}

/// Everything the row study computed.
pub struct RowResult {
    pub design: RowDesign,
    pub sheet: Sheet,
    pub frame: RowFrame,
    pub inflation: Inflation,
    /// Inversion pressure of each dome in the order they inverted: `(dome, kPa)`.
    pub inversion_pressures: Vec<(usize, f64)>,
    /// The vented states of the plateaus before the last, then the state vented from the top
    /// of the rise (the last plateau).
    pub states: Vec<RowState>,
    pub classification: RowClass,
    pub dofs: usize,
    /// Numeric factorisations of the study.
    pub factorizations: u64,
    pub wall_s: f64,
}

fn row_state(frame: &RowFrame, v: &VentedState, from: String, from_pressure_kpa: f64) -> RowState {
    RowState {
        vented_from: from,
        from_pressure_kpa,
        inverted: v.inverted.clone(),
        tip_displacement_mm: frame.tip_displacement(&v.u),
        curvature_per_mm: frame.curvature(&v.u),
        strain_energy_mj: v.strain_energy_mj,
        stable: v.stable,
        negative_pivots: v.negative_pivots,
        u: v.u.clone(),
    }
}

/// Runs the row study.
pub fn run(design: &RowDesign, opts: &RowOptions) -> Result<RowResult, StudyError> {
    let start = Instant::now();
    let before = manta_linalg::phases::snapshot();
    design.validate()?;
    let inlets = if opts.actuate.is_empty() {
        design.inlet_ids()
    } else {
        opts.actuate.clone()
    };
    let mut sheet = Sheet::build(design.setup())?;
    let frame = RowFrame::new(&sheet.mesh, design.heights.len(), design.cell);
    let dofs = sheet.model.num_nodes() * 3;
    let u0 = vec![0.0; dofs];
    let inflation = inflate_and_vent(&mut sheet, &inlets, &u0, &opts.inflation)?;
    let inversion_pressures: Vec<(usize, f64)> = inflation
        .events
        .iter()
        .flat_map(|e| e.inverted.iter().map(move |&d| (d, e.pressure_kpa)))
        .collect();
    let mut states: Vec<RowState> = inflation
        .plateaus
        .iter()
        .zip(&inflation.events)
        .enumerate()
        .map(|(k, (v, e))| {
            let p = inflation.rise[e.point].pressure_kpa;
            row_state(&frame, v, format!("plateau {}", k + 1), p)
        })
        .collect();
    if let Some(v) = &inflation.vented {
        let top = inflation.rise.last().map_or(0.0, |p| p.pressure_kpa);
        states.push(row_state(&frame, v, "top".into(), top));
    }
    let classification = if inflation.events.is_empty() {
        RowClass::Monostable
    } else if inflation.vented.as_ref().is_none_or(|v| !v.stable) {
        RowClass::Inconclusive
    } else if states.last().is_some_and(|s| s.inverted.iter().any(|&i| i)) {
        RowClass::Bistable
    } else {
        RowClass::Metastable
    };
    Ok(RowResult {
        design: design.clone(),
        sheet,
        frame,
        inflation,
        inversion_pressures,
        states,
        classification,
        dofs,
        factorizations: manta_linalg::phases::snapshot()
            .since(&before)
            .factorizations,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
