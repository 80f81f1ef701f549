//! Studies built on the shell engine: the dome unit cell (indentation, pneumatic inversion,
//! classification maps).

pub mod dome;
pub mod error;

pub use error::StudyError;
