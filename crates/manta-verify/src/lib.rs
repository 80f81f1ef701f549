//! manta-verify
