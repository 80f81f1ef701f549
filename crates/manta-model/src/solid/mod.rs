//! Solid (continuum) model: the total-Lagrangian 10-node tetrahedron (ABAQUS/CalculiX C3D10),
//! 3D St. Venant–Kirchhoff and compressible neo-Hookean laws, consistent and HRZ-lumped mass,
//! face pressures as enclosed volumes, and the assembled [`SolidModel`] — the reference the
//! shell model is measured against.

pub mod element;
pub mod face_pressure;
pub mod mass;
pub mod material3d;
pub mod model;
pub mod tet10;

pub use element::Tet10;
pub use material3d::SolidLaw;
pub use model::{boundary_faces, FacePressure, SolidModel, SolidSpec};
