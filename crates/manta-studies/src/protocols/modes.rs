//! Natural frequencies of a sheet about given states: the lowest modes of `K(u) φ = ω² M φ`
//! by shift-invert ([`manta_dynamics::natural_frequencies`]), `K(u)` the tangent about each
//! state at zero load.

use manta_dynamics::{natural_frequencies, Mass, ModeOptions};
use manta_model::ShellModel;
use manta_solvers::Problem;
use serde::Serialize;

use crate::StudyError;

/// The frequencies about one state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateModes {
    /// The state's name (`flat`, `inverted`, ...).
    pub state: String,
    #[serde(rename = "frequencies_Hz")]
    pub frequencies_hz: Vec<f64>,
    /// `|K φ - ω² M φ| / |K φ|` of each mode.
    pub relative_residuals: Vec<f64>,
    pub dofs: usize,
}

/// The lowest `count` frequencies of `model` with `mass` about each named state `(name, u)`.
pub fn modes_about(
    model: &mut ShellModel,
    mass: &Mass,
    states: Vec<(String, Vec<f64>)>,
    count: usize,
) -> Result<Vec<StateModes>, StudyError> {
    let n = model.num_dofs();
    let mut out = Vec::new();
    for (name, u) in states {
        let modes = natural_frequencies(model, mass, &u, 0.0, count, &ModeOptions::default())
            .map_err(|e| {
                StudyError::solve(&format!("modes about the {name} state"), e.to_string())
            })?;
        out.push(StateModes {
            state: name,
            frequencies_hz: modes.iter().map(|m| m.frequency_hz).collect(),
            relative_residuals: modes.iter().map(|m| m.relative_residual).collect(),
            dofs: n,
        });
    }
    Ok(out)
}
