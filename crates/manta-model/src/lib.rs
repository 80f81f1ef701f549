//! manta-model
