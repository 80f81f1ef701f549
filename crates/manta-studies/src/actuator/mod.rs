//! The combined bistable + metastable actuator of the paper (its Fig. 2c–e): a 2 x N strip of
//! paper cells, root end clamped, the bistable row (two height classes, "to have different
//! curvatures along the actuator length") on one inlet and the metastable row on another.
//!
//! Sequence, per set point:
//! 1. Lock. *Flat*: the as-made strip relaxed to its stable state. *Curved*: the bistable row
//!    inflated through its inversions, held and vented quasi-statically
//!    ([`crate::protocols::inflate_and_vent`]; a syringe or regulator fills the chambers over
//!    seconds, far slower than the strip's lowest period, so inertia plays no part), the
//!    vented state certified stable.
//! 2. Burst, with inertia ([`crate::protocols::run_schedule`]): the metastable row's chambers
//!    get a pulse (rise, hold, vent; peak `pulse_factor` x the row's inversion pressure about
//!    the set point: the pressure where its first dome snaps through under the quasi-static
//!    inflation of its inlet; an event of the locked row on the way, such as a bistable dome
//!    snapping back, is noted and does not count), the motion integrated by generalized-alpha
//!    (`ρ∞ = 0.8`, a little numerical damping of the kHz ringing of snapped domes) with lumped
//!    mass, mass-proportional damping and an objective Kelvin–Voigt viscosity (together the
//!    ratio `ζ = 0.02` at the strip's lowest frequency `f1` about the set point and at
//!    `10 f1`), then free motion for `ring_periods`; pulse times are in periods `1/f1`.
//! 3. Rest: the stable state the strip settles in, by energy minimisation from the end of the
//!    motion, certified. It returns to the set point when every dome is in its set-point
//!    state and the tip is within `return_tolerance_mm` of its set-point height.
//!
//! Tip: the vertical displacement of the free-end midpoint (between the two rows, mm).
//! Burst amplitude: the peak-to-peak vertical tip motion over the run.

mod design;
pub mod report;
mod study;

pub use design::{ActuatorDesign, BISTABLE_INLET, METASTABLE_INLET};
pub use report::{write_actuator, ActuatorSummary};
pub use study::{run, ActuatorOptions, ActuatorResult, RestState, SetPoint, SetPointRun};
