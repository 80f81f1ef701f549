//! manta-solvers
