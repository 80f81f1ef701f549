//! Shell models: materials, the Kirchhoff–Love triangle, supports, loads, cavities, mass and the
//! assembled equilibrium problem handed to the solvers.

// Element kernels index several arrays by the same node/component loop variable; index loops
// mirror the formulas better than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod crease;
pub mod error;
mod fixed;
pub use fixed::positions;
mod hessian_product;
pub mod hyperdual;
pub mod kl_triangle;
pub mod material;
pub mod second_form;
mod spec_check;
pub mod stencil;

pub use crease::{Crease, DEFAULT_CREASE_PENALTY};
pub use error::ModelError;
pub use kl_triangle::{ElementOutput, KlTriangle};
pub use material::Material;
pub use stencil::{build_elements, build_elements_with_creases, EdgeCondition, StencilStats};
pub mod cavity;
pub mod loads;
pub mod model;

pub use cavity::{Cavity, CavityControl};
pub use loads::Load;
pub use model::{CavityState, ShellModel, ShellSpec};
pub mod solid;
pub mod structural;
pub use structural::StructuralModel;
pub mod viscous;
pub mod volume_control;
pub use viscous::KelvinVoigt;
pub use volume_control::VolumeControl;
