//! manta-mesh: triangulated surface meshes for the manta thin-shell toolkit (units: mm).
//!
//! * [`TriMesh`]: node coordinates + counter-clockwise triangles, with simple
//!   geometric queries, welding and quality statistics ([`MeshQuality`]).
//! * [`Topology`]: edge-based adjacency (edges, neighbours, boundary loops) with
//!   manifoldness / orientation / degeneracy checks.
//! * Planar generators: [`rectangle_structured`] and the unstructured,
//!   size-graded constrained-Delaunay mesher [`mesh_planar`].
//! * Surface generators: [`sphere`] and [`sphere_octant`].
//!
//! Fallible operations return [`MeshError`], which names the offending field or value.

// `!(x > y)` is used deliberately so that NaN values are rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![allow(clippy::needless_range_loop)]

mod error;
mod mesh;
mod planar;
pub mod polygon;
mod structured;
mod surfaces;
mod topology;
pub mod vec3;

pub use error::MeshError;
pub use mesh::{MeshQuality, TriMesh};
pub use planar::{circle_polygon, mesh_planar, rectangle_polygon, PlanarDomain};
pub use structured::{rectangle_structured, DiagonalPattern};
pub use surfaces::{sphere, sphere_octant};
pub use topology::Topology;
