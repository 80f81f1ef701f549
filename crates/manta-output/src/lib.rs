//! manta-output
