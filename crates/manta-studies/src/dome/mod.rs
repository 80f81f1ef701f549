//! The dome unit-cell studies: indentation, pneumatic inversion, classification, maps.

pub mod cell;
pub mod convergence;
pub mod dynamic;
pub mod dynamic_report;
pub mod indentation;
pub mod map;
pub mod modes;
pub mod pneumatic;
pub mod report;
pub mod solid;

pub use crate::protocols::indentation::{
    classify, curve_features, indentable, Classification, CurveFeatures,
};
pub use cell::{DomeCell, EdgeSupport, MaterialLaw};
