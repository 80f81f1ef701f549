//! manta-mesh
