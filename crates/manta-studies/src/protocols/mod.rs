//! Protocols: what is done to a sheet design (inflated and vented, indented, pulsed, relaxed),
//! independent of which design it is.

pub mod inflation;
pub mod limit;
pub mod relax;
pub mod schedule;

pub use inflation::{
    inflate_and_vent, inversion_events, Inflation, InflationOptions, InversionEvent, PressurePoint,
    RiseControl, VentedState,
};
pub use limit::{first_critical_pressure, FirstCritical};
pub use relax::{relax_to_stable, Relaxed};
pub use schedule::{
    lowest_frequency, run_schedule, InletSchedule, ScheduleOptions, ScheduleRun, ScheduleSample,
    Watch,
};
