//! Studies built on the shell engine: sheet designs ([`sheet`]) and what is done to them
//! ([`protocols`]), and the studies that build designs and pick protocols: the dome unit cell
//! (indentation, pneumatic inversion, classification maps).

pub mod actuator;
mod checks;
pub mod dome;
pub mod error;
pub mod fin;
pub mod parallel;
pub mod protocols;
pub mod reproduce;
pub mod resumable;
pub mod robot;
pub mod row;
pub mod sheet;
pub mod sheet_report;
pub mod sweep;

pub use error::StudyError;
