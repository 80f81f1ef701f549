//! Snap dynamics of the pneumatic dome cell: the cell as a [`PulseSubject`] (its chamber the
//! cavity, the dome's apex watched), run by the protocol [`crate::protocols::pulse_test`],
//! which documents the protocols.

use std::time::Instant;

use manta_model::ShellModel;

use super::cell::DomeCell;
pub use crate::protocols::pulse_test::{
    ringing, DynamicDomeOptions, DynamicDomeResult, MassKind, Protocol, PulseSubject, Sample,
};
use crate::{protocols::pulse_test, StudyError};

/// The inversion pressure (kPa) of the static pneumatic test of `cell`
/// ([`pulse_test::static_inversion_pressure`]).
pub fn static_inversion_pressure(
    cell: &DomeCell,
    model: &mut ShellModel,
    apex: usize,
    max_kpa: f64,
) -> Result<Option<f64>, StudyError> {
    pulse_test::static_inversion_pressure(cell.height, model, apex, max_kpa)
}

/// Runs the dynamic test on `cell`.
pub fn run(cell: &DomeCell, opts: &DynamicDomeOptions) -> Result<DynamicDomeResult, StudyError> {
    opts.validate()?;
    let start = Instant::now();
    let mesh = cell.mesh(true)?;
    let model = cell.pneumatic_model(&mesh, None)?;
    if cell.density <= 0.0 {
        return Err(StudyError::invalid(
            "density",
            cell.density,
            "> 0 tonne/mm^3 for dynamics",
        ));
    }
    let apex = mesh.apex_nodes[0];
    let subject = PulseSubject {
        model,
        mesh,
        apex,
        height: cell.height,
    };
    pulse_test::run(subject, opts, start)
}
