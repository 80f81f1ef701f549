//! Element-size specification.

use serde::{Deserialize, Serialize};

use crate::design::SheetDesign;
use crate::error::DesignError;

/// Growth rate of the element size with (geodesic) distance from the nearest base /
/// chamber circle: `size(d) = rim + GRADING * d`, capped by `dome` on domes, chambers
/// and inside chamber circles and by `base` elsewhere.
pub const GRADING: f64 = 0.3;

/// Target element edge lengths (physical, mm, measured on the 3D surface).
///
/// The size field is `min(cap, rim + GRADING * d)` where `d` is the distance (geodesic on
/// the caps) to the nearest dome-base or chamber circle, and `cap = dome` on dome caps,
/// chamber caps and the sheet annuli `R <= r <= Rc`, `cap = base` on the rest of the
/// sheet. All three sizes are multiplied by `refinement`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sizing {
    /// Element size on the flat sheet far from the domes (mm).
    pub base: f64,
    /// Element size on dome and chamber caps (mm).
    pub dome: f64,
    /// Element size at the dome-base and chamber circles (mm).
    pub rim: f64,
    /// Factor multiplying `base`, `dome` and `rim` (convergence studies: 1, 0.7, 0.5, ...);
    /// the node count scales like `1 / refinement^2`.
    pub refinement: f64,
    /// Upper bound on the number of nodes of the whole mesh.
    pub max_nodes: usize,
    /// Optional element size at each dome apex (mm), graded outwards like the rims (e.g. to
    /// resolve an indenter patch); with [`Self::apex_circle`] this size holds over the whole
    /// disk inside that circle and is graded outwards from it. `None` leaves the dome size
    /// there.
    #[serde(default)]
    pub apex: Option<f64>,
    /// Optional horizontal radius (mm, from the dome axis) of a circle around each dome
    /// apex that the mesh conforms to: nodes exactly on it, a chain of mesh edges along it
    /// (the edge of an indenter patch, so the loaded region is the same disk on every
    /// mesh). `None`: no such circle.
    #[serde(default)]
    pub apex_circle: Option<f64>,
}

impl Sizing {
    /// Default sizing: with `R` the smallest dome base radius and `L = sqrt(outline area /
    /// number of domes)` (the cell size, `UC` for unit cells and rows):
    /// `dome = R / 10`, `rim = R / 16`, `base = L / 10`, `refinement = 1`,
    /// `max_nodes = 2_000_000`. For the paper's unit cell (`R = 8`, `UC = 22`) this is
    /// `dome = 0.8`, `rim = 0.5`, `base = 2.2` mm and gives about 2.5-5k nodes
    /// (h = 1.7 ... 6.5 with chamber).
    /// Without domes: `base = dome = rim = L / 10`.
    pub fn default_for(design: &SheetDesign) -> Sizing {
        let nd = design.domes.len().max(1) as f64;
        let area = design.outline_area();
        let cell = if area.is_finite() && area > 0.0 {
            (area / nd).sqrt()
        } else {
            1.0
        };
        let base = cell / 10.0;
        let rmin = design
            .domes
            .iter()
            .map(|d| d.radius)
            .filter(|r| r.is_finite() && *r > 0.0)
            .fold(f64::INFINITY, f64::min);
        let (dome, rim) = if rmin.is_finite() {
            (rmin / 12.0, rmin / 16.0)
        } else {
            (base, base)
        };
        Sizing {
            base,
            dome,
            rim,
            refinement: 1.0,
            max_nodes: 2_000_000,
            apex: None,
            apex_circle: None,
        }
    }

    /// The same sizing with `refinement` set to `f`.
    pub fn refined(mut self, f: f64) -> Sizing {
        self.refinement = f;
        self
    }

    /// Effective sizes `(base, dome, rim)` (mm), i.e. multiplied by `refinement`.
    pub fn effective(&self) -> (f64, f64, f64) {
        (
            self.base * self.refinement,
            self.dome * self.refinement,
            self.rim * self.refinement,
        )
    }

    /// Checks that all sizes and the refinement are finite and positive and `max_nodes >= 3`.
    ///
    /// # Errors
    /// [`DesignError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (name, v) in [
            ("sizing.base", self.base),
            ("sizing.dome", self.dome),
            ("sizing.rim", self.rim),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::invalid(name, v, "a finite size > 0 mm"));
            }
        }
        if let Some(a) = self.apex {
            if !(a.is_finite() && a > 0.0) {
                return Err(DesignError::invalid(
                    "sizing.apex",
                    a,
                    "a finite size > 0 mm",
                ));
            }
        }
        if let Some(r) = self.apex_circle {
            if !(r.is_finite() && r > 0.0) {
                return Err(DesignError::invalid(
                    "sizing.apex_circle",
                    r,
                    "a finite radius > 0 mm",
                ));
            }
        }
        if !(self.refinement.is_finite() && self.refinement > 0.0) {
            return Err(DesignError::invalid(
                "sizing.refinement",
                self.refinement,
                "a finite factor > 0",
            ));
        }
        let (b, d, r) = self.effective();
        for (name, v) in [("sizing.base", b), ("sizing.dome", d), ("sizing.rim", r)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::invalid(
                    name,
                    v,
                    "a finite size > 0 mm after multiplying by sizing.refinement",
                ));
            }
        }
        if self.max_nodes < 3 {
            return Err(DesignError::invalid(
                "sizing.max_nodes",
                self.max_nodes,
                "max_nodes >= 3",
            ));
        }
        Ok(())
    }
}
