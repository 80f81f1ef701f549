//! manta-linalg
