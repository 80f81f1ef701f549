//! The combined actuator: a bistable row and a metastable row side by side.

use manta_geometry::{ChamberSpec, DomeSpec, SheetDesign};
use manta_model::Material;
use serde::{Deserialize, Serialize};

use crate::sheet::SheetSetup;
use crate::StudyError;

/// Standard gravity (mm/s^2).
const GRAVITY: f64 = 9806.65;
/// Inlet of the bistable row (the row at `y = 0`).
pub const BISTABLE_INLET: usize = 0;
/// Inlet of the metastable row (the row at `y = UC`).
pub const METASTABLE_INLET: usize = 1;

/// A 2 x N strip of paper cells (mm, MPa, tonne/mm^3): the bistable row along `y = 0` on
/// inlet 0, the metastable row along `y = UC` on inlet 1, root end (`x = -UC/2`) clamped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorDesign {
    /// Dome heights of the bistable row, root first (mm). Default: the paper's H1 = 6.5 for
    /// the three cells nearest the root and H2 = 7.5 for the two at the tip.
    pub bistable_heights: Vec<f64>,
    /// Dome heights of the metastable row, root first (mm; as many as the bistable row's).
    /// Default: the paper's H3 = 3.15.
    pub metastable_heights: Vec<f64>,
    pub cell: f64,
    pub thickness: f64,
    pub radius: f64,
    /// `Rc = R + chamber_radius_offset`, `hc = h + chamber_height_offset` (mm).
    pub chamber_radius_offset: f64,
    pub chamber_height_offset: f64,
    pub youngs: f64,
    pub poisson: f64,
    pub density: f64,
    /// Element size on the domes and the sheet (mm).
    pub mesh_size: f64,
    /// Gravity along -z (the strip horizontal).
    pub gravity: bool,
}

impl Default for ActuatorDesign {
    fn default() -> Self {
        ActuatorDesign {
            bistable_heights: vec![6.5, 6.5, 6.5, 7.5, 7.5],
            metastable_heights: vec![3.15; 5],
            cell: 22.0,
            thickness: 0.75,
            radius: 8.0,
            chamber_radius_offset: 1.5,
            chamber_height_offset: 1.0,
            youngs: 26.0,
            poisson: 0.45,
            density: 1.2e-9,
            mesh_size: 1.6,
            gravity: false,
        }
    }
}

impl ActuatorDesign {
    /// Cells per row.
    pub fn cells(&self) -> usize {
        self.bistable_heights.len()
    }

    pub fn validate(&self) -> Result<(), StudyError> {
        let n = self.bistable_heights.len();
        if n == 0 || n > 50 {
            return Err(StudyError::invalid(
                "bistable heights",
                format!("{n} cells"),
                "1 to 50 cells",
            ));
        }
        if self.metastable_heights.len() != n {
            return Err(StudyError::invalid(
                "metastable heights",
                format!("{} cells", self.metastable_heights.len()),
                &format!("as many cells as the bistable row ({n})"),
            ));
        }
        for (field, v) in [
            ("chamber radius offset", self.chamber_radius_offset),
            ("chamber height offset", self.chamber_height_offset),
        ] {
            crate::checks::positive(field, v, "mm")?;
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

    fn dome(&self, h: f64, centre: [f64; 2], inlet: usize) -> DomeSpec {
        let mut d = DomeSpec::new(self.radius, h).at(centre);
        d.chamber = Some(ChamberSpec {
            radius: self.radius + self.chamber_radius_offset,
            height: h + self.chamber_height_offset,
        });
        d.inlet = inlet;
        d
    }

    /// The sheet design: dome `i` of the bistable row is dome `i`, dome `i` of the
    /// metastable row is dome `N + i`.
    pub fn design(&self) -> SheetDesign {
        let mut design = SheetDesign::grid(2, self.cells(), self.cell, &[]);
        design.thickness = self.thickness;
        let x = |i: usize| i as f64 * self.cell;
        let bistable = self.bistable_heights.iter().enumerate();
        let metastable = self.metastable_heights.iter().enumerate();
        design.domes = bistable
            .map(|(i, &h)| self.dome(h, [x(i), 0.0], BISTABLE_INLET))
            .chain(metastable.map(|(i, &h)| self.dome(h, [x(i), self.cell], METASTABLE_INLET)))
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
}
