//! One module per verification problem.

pub mod cantilever;
pub mod clamped_plate;
pub mod hemisphere;
pub mod hinged_roof;
pub mod pinched_cylinder;
pub mod scordelis_lo;
pub mod sphere;
pub mod spherical_cap;
