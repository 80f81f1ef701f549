//! `--snap` and `--snap-tolerance`: how a snap under pressure control lands, for every study
//! that inflates a sheet.

use manta_studies::protocols::SnapModel;

/// Flags of the snap model.
#[derive(clap::Args, Clone, Debug)]
pub(crate) struct SnapArgs {
    /// How a snap under pressure control lands: `minimize` (energy minimisation from the
    /// last stable state) or `overdamped` (the gradient flow in the lumped mass comes to
    /// rest first; its landing does not depend on the minimiser's steps).
    #[arg(long, value_enum, default_value = "minimize")]
    snap: SnapArg,
    /// Local error per step of the overdamped snap (mm, mass-weighted RMS displacement).
    #[arg(long, allow_hyphen_values = true, default_value_t = DEFAULT_SNAP_TOLERANCE_MM)]
    snap_tolerance: f64,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum SnapArg {
    Minimize,
    Overdamped,
}

/// Default `--snap-tolerance` (mm).
const DEFAULT_SNAP_TOLERANCE_MM: f64 = 0.04;

impl SnapArgs {
    /// The snap model the flags give (checked by the inflation options' validation).
    pub(crate) fn model(&self) -> SnapModel {
        match self.snap {
            SnapArg::Minimize => SnapModel::Minimize,
            SnapArg::Overdamped => SnapModel::Overdamped {
                tolerance_mm: self.snap_tolerance,
            },
        }
    }
}

/// The line that says how the snaps of a run landed.
pub(crate) fn describe(snap: SnapModel) -> String {
    match snap {
        SnapModel::Minimize => "snaps landed by energy minimisation".into(),
        SnapModel::Overdamped { tolerance_mm } => {
            format!("snaps landed by the overdamped flow (tolerance {tolerance_mm} mm)")
        }
    }
}
