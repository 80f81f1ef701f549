//! Protocols: what is done to a sheet design (inflated and vented, indented, pulsed, relaxed),
//! independent of which design it is.

pub mod burst;
pub mod indentation;
pub mod inflation;
pub mod limit;
pub mod medium;
pub mod modes;
pub mod pulse_test;
pub mod pv_test;
pub mod relax;
pub mod schedule;

pub use burst::{
    inversion_pressure, peak_to_peak, pulse_burst, ringing_frequency, Burst, BurstOptions, Pulse,
};
pub use inflation::{
    first_inversion_events, inflate_and_vent, Inflation, InflationOptions, InversionEvent,
    PressurePoint, RiseControl, SnapModel, VentedState,
};
pub use limit::{first_critical_pressure, FirstCritical};
pub use medium::{Liquid, Medium, Surroundings, WATER_DENSITY};
pub use relax::{relax_to_stable, Relaxed};
pub use schedule::{
    lowest_frequency, run_schedule, InletSchedule, ScheduleOptions, ScheduleRun, ScheduleSample,
    Watch,
};
