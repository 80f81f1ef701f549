//! The dome unit-cell studies: indentation, pneumatic inversion, classification, maps.

pub mod cell;
pub mod classify;
pub mod convergence;
pub mod dynamic;
pub mod dynamic_report;
pub mod indentable;
pub mod indentation;
pub mod map;
pub mod modes;
pub mod pneumatic;
pub mod report;
pub mod solid;

pub use cell::{DomeCell, EdgeSupport, MaterialLaw};
pub use classify::{classify, curve_features, Classification, CurveFeatures};
