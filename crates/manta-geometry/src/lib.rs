//! manta-geometry: sheet / dome / chamber designs of pneumatic bistable-dome soft
//! robots and their conforming, graded triangle meshes of the shell mid-surfaces
//! (rotation-free Kirchhoff–Love shell; units: mm).
//!
//! # Geometry conventions
//! * **Sheet**: flat plate of thickness `t`, mid-plane `z = 0`, arbitrary simple polygonal
//!   planform ([`SheetDesign::outline`]).
//! * **Dome**: spherical-cap mid-surface of base radius `R` and apex height `h` above the
//!   sheet mid-plane, sphere radius `rho = (R^2 + h^2) / (2h)`,
//!   `z(r) = sqrt(rho^2 - r^2) - (rho - h)`, `r <= R` ([`Cap`]).
//! * **Chamber**: a second concentric cap on the same side (+z), base radius `Rc > R`,
//!   height `hc > h` (paper: `R + 1.5`, `h + 1`), same thickness, joined to the sheet along
//!   `r = Rc`. The gas cavity is bounded by the chamber cap, the dome cap and the sheet
//!   annulus `R <= r <= Rc`. (`hc > h` and `Rc > R` imply that the dome lies strictly
//!   inside the chamber: the distance from the chamber-sphere centre to a dome point is
//!   monotone in the dome's polar angle, so its maximum is at the apex or at the rim.)
//! * **Unit cell**: square `UC x UC` centred at the origin with the dome at its centre
//!   (paper: `t = 0.75`, `R = 8`, `UC = 22`); **rows**: `n` cells side by side along x.
//!
//! # Validation ([`SheetDesign::validate`])
//! `t, R, h > 0` and finite; `Rc > R`, `hc > h`; thin shell: `t < min(h, R)/2` and
//! `t < rho/2` for every dome and chamber cap; every dome footprint (with its chamber)
//! strictly inside the outline with a clearance of `t/2` (for the unit cell:
//! `R, Rc < UC/2 - t/2`); footprints of different domes at least `t/2` apart; outline:
//! `>= 3` finite points, simple polygon, non-zero area. Errors ([`DesignError`]) name the
//! field, the value and the admissible range.
//!
//! # Meshing
//! [`mesh_design`] (see there for the method): conformal cap charts, conforming base and
//! chamber circles, shared chamber-junction nodes, graded sizes ([`Sizing`]), exact apex
//! nodes, consistent orientation, and cavity surfaces ([`CavityMesh`]) oriented out of
//! the gas.

#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod cap;
mod design;
mod error;
mod meshing;
mod printable;
mod sizing;
mod solid_mesh;

pub use cap::Cap;
pub use design::{ChamberSpec, DomeSpec, SheetDesign, PAPER_CELL, PAPER_THICKNESS};
pub use error::DesignError;
pub use meshing::{mesh_design, nodes_within, CavityMesh, DesignMesh};
pub use printable::{enclosed_volume, open_edges, part_area, printable_shells, Shell};
pub use sizing::{Sizing, GRADING};
pub use solid_mesh::{extrude_shell, extrude_shell_along, tet_quality, SolidMesh, TetQuality};
