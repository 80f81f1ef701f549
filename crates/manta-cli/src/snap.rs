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
    /// Local error per step of the overdamped snap (mm, a mass-weighted RMS of the
    /// displacement components; default 0.04).
    #[arg(long, allow_hyphen_values = true)]
    snap_tolerance: Option<f64>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum SnapArg {
    Minimize,
    Overdamped,
}

/// Default `--snap-tolerance` (mm).
const DEFAULT_SNAP_TOLERANCE_MM: f64 = 0.04;

impl SnapArgs {
    /// The snap model the flags give (its tolerance is checked by the inflation options'
    /// validation); a tolerance without `--snap overdamped` is refused, as it would be ignored.
    pub(crate) fn model(&self) -> anyhow::Result<SnapModel> {
        match (self.snap, self.snap_tolerance) {
            (SnapArg::Minimize, None) => Ok(SnapModel::Minimize),
            (SnapArg::Minimize, Some(t)) => anyhow::bail!(
                "--snap-tolerance {t}: the tolerance is of the overdamped snap; give \
                 --snap overdamped with it"
            ),
            (SnapArg::Overdamped, t) => Ok(SnapModel::Overdamped {
                tolerance_mm: t.unwrap_or(DEFAULT_SNAP_TOLERANCE_MM),
            }),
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
