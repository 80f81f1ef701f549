//! The medium a sheet moves in, for the dynamic protocols: air (the sheet's own mass, no
//! fluid load) or water (added mass, quadratic drag and, under gravity, buoyancy).
//!
//! The water model, for a thin plate-like sheet of slow, large motion (units mm / tonne / s):
//! * **wetted surface**: the sheet's mid-surface with its dome caps (part 0 of the mesh); the
//!   chambers lie inside the domes' footprints, so their walls add no area facing the flow;
//! * **added mass**, strip theory: a chordwise strip of local chord `c` moving normal to
//!   itself carries `C_a ρ π c² / 4` per unit span (the potential-flow added mass of a flat
//!   plate), spread evenly over the chord: `μ = C_a ρ π c / 4` per unit area, along the
//!   surface normal of the set point (linear, about the state the motion starts from).
//!   Strip theory ignores the three-dimensional relief at the tip and the edges; on a fin
//!   of aspect ratio about 1 it overestimates the added mass, `C_a < 1` corrects for that;
//! * **drag**: `½ ρ C_D |w| w` per unit area against the normal velocity `w`, panel by
//!   panel (Morison's quadratic term, `C_D` about 2 for a plate broadside to the flow);
//! * **buoyancy** (only with gravity): see [`crate::sheet::SheetSetup::liquid_density`].
//!
//! See [`manta_dynamics::fluid`] for the forces and their tangents.

use manta_dynamics::{with_added_mass, Mass, QuadraticDrag, WettedSurface};
use serde::{Deserialize, Serialize};

use crate::sheet::Sheet;
use crate::StudyError;

/// Water at 20 °C (tonne/mm^3).
pub const WATER_DENSITY: f64 = 1.0e-9;

/// The liquid's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Liquid {
    /// Density (tonne/mm^3).
    pub density: f64,
    /// Quadratic drag coefficient of the plate broadside to the flow.
    pub drag_coefficient: f64,
    /// Factor on strip theory's added mass (1: strip theory).
    pub added_mass_coefficient: f64,
}

impl Default for Liquid {
    fn default() -> Self {
        Liquid {
            density: WATER_DENSITY,
            drag_coefficient: 2.0,
            added_mass_coefficient: 1.0,
        }
    }
}

/// What the sheet moves in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Medium {
    Air,
    Water(Liquid),
}

impl Medium {
    pub fn name(&self) -> &'static str {
        match self {
            Medium::Air => "air",
            Medium::Water(_) => "water",
        }
    }

    /// Density of the liquid for buoyancy (0 in air).
    pub fn liquid_density(&self) -> f64 {
        match self {
            Medium::Air => 0.0,
            Medium::Water(l) => l.density,
        }
    }

    pub fn validate(&self) -> Result<(), StudyError> {
        let Medium::Water(l) = self else {
            return Ok(());
        };
        crate::checks::positive("liquid density", l.density, "tonne/mm^3")?;
        for (field, v) in [
            ("drag coefficient", l.drag_coefficient),
            ("added mass coefficient", l.added_mass_coefficient),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(StudyError::invalid(field, v, "a finite value >= 0"));
            }
        }
        Ok(())
    }
}

/// The mass and fluid forces of a sheet in its medium.
pub struct Surroundings {
    pub medium: Medium,
    pub mass: Mass,
    pub drag: Option<QuadraticDrag>,
}

impl Surroundings {
    /// The sheet in air: its lumped mass, no fluid load.
    pub fn air(sheet: &Sheet) -> Self {
        Surroundings {
            medium: Medium::Air,
            mass: Mass::Lumped(sheet.model.lumped_mass()),
            drag: None,
        }
    }

    /// The sheet in `medium` about the state `u_ref`, with `chord(p)` the local chord (mm) of
    /// the strip through the reference point `p` (for the added mass).
    pub fn of(
        sheet: &Sheet,
        medium: &Medium,
        u_ref: &[f64],
        chord: &dyn Fn([f64; 3]) -> f64,
    ) -> Result<Self, StudyError> {
        medium.validate()?;
        let Medium::Water(liquid) = medium else {
            return Ok(Surroundings::air(sheet));
        };
        let surface = wetted_surface(sheet);
        let per_area = |a: usize| {
            let c = chord(surface.nodes[a]);
            liquid.added_mass_coefficient * liquid.density * std::f64::consts::PI * c / 4.0
        };
        let mass = with_added_mass(
            &sheet.model.lumped_mass(),
            manta_solvers::Problem::pattern(&sheet.model),
            &surface,
            u_ref,
            &per_area,
        )
        .map_err(|e| StudyError::Invalid(format!("added mass: {e}")))?;
        Ok(Surroundings {
            medium: *medium,
            mass,
            drag: Some(QuadraticDrag {
                surface,
                density: liquid.density,
                drag_coefficient: liquid.drag_coefficient,
            }),
        })
    }

    /// Added mass over the sheet's own, in the vertical direction (0 in air).
    pub fn added_mass_ratio(&self, sheet: &Sheet) -> f64 {
        let own = Mass::Lumped(sheet.model.lumped_mass());
        let fixed = Some(sheet.model.fixed.as_slice());
        self.mass.total(2, fixed) / own.total(2, fixed) - 1.0
    }
}

/// The sheet's mid-surface with its dome caps (mesh part 0).
fn wetted_surface(sheet: &Sheet) -> WettedSurface {
    let mesh = &sheet.mesh;
    WettedSurface {
        nodes: mesh.mesh.nodes.clone(),
        triangles: mesh
            .mesh
            .triangles
            .iter()
            .zip(&mesh.part)
            .filter(|(_, &p)| p == 0)
            .map(|(t, _)| *t)
            .collect(),
    }
}
