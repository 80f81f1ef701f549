//! Natural frequencies of the dome cell (with its chamber, vented) about the flat (as-built)
//! state and optionally about the vented inverted state of the static pneumatic test
//! ([`super::pneumatic::run`]): the lowest modes of `K φ = ω² M φ` by shift-invert
//! ([`crate::protocols::modes`]).

use manta_dynamics::Mass;
use manta_solvers::Problem;

use super::cell::DomeCell;
use super::dynamic::MassKind;
use super::pneumatic::{self, PneumaticOptions, VentedState};
use crate::StudyError;

/// Most frequencies asked of one state.
pub const MAX_COUNT: usize = 200;

/// Options of the modes study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModesOptions {
    /// Number of frequencies per state (1..=[`MAX_COUNT`]).
    pub count: usize,
    /// Mass matrix.
    pub mass: MassKind,
    /// Also about the vented inverted state (runs the static pneumatic test first).
    pub inverted: bool,
}

impl Default for ModesOptions {
    fn default() -> Self {
        ModesOptions {
            count: 6,
            mass: MassKind::Consistent,
            inverted: false,
        }
    }
}

impl ModesOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.count == 0 || self.count > MAX_COUNT {
            return Err(StudyError::Invalid(format!(
                "invalid --count {}: expected 1..={MAX_COUNT}",
                self.count
            )));
        }
        Ok(())
    }
}

pub use crate::protocols::modes::{modes_about, StateModes};

/// The result of the modes study.
#[derive(Clone, Debug, PartialEq)]
pub struct ModesResult {
    /// The flat state, then the inverted one when asked for and found.
    pub states: Vec<StateModes>,
    /// What the user should hear of (no vented inverted state).
    pub notes: Vec<String>,
}

/// Runs the modes study of `cell` (valid with its chamber, see [`DomeCell::validate`]).
pub fn run(cell: &DomeCell, opts: &ModesOptions) -> Result<ModesResult, StudyError> {
    opts.validate()?;
    let mesh = cell.mesh(true)?;
    let mut model = cell.pneumatic_model(&mesh, None)?;
    let n = model.num_dofs();
    let mass = match opts.mass {
        MassKind::Lumped => Mass::Lumped(model.lumped_mass()),
        MassKind::Consistent => Mass::Consistent(model.consistent_mass()),
    };
    let mut notes = Vec::new();
    let mut states = vec![("flat".to_string(), vec![0.0; n])];
    if opts.inverted {
        let p = pneumatic::run(cell, &PneumaticOptions::default())?;
        match (
            p.vented_final_state,
            p.states.iter().rev().find(|s| s.0 == "final"),
        ) {
            (Some(VentedState::Inverted), Some(s)) => states.push(("inverted".into(), s.2.clone())),
            (st, _) => notes.push(format!(
                "no vented inverted state (static pneumatic test: {st:?})"
            )),
        }
    }
    let out = modes_about(&mut model, &mass, states, opts.count)?;
    Ok(ModesResult { states: out, notes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_state_frequencies_are_positive_and_ascending() {
        let cell = DomeCell {
            height: 3.2,
            mesh_size: 2.0,
            ..DomeCell::default()
        };
        let opts = ModesOptions {
            count: 3,
            ..ModesOptions::default()
        };
        let r = run(&cell, &opts).unwrap();
        assert_eq!(r.states.len(), 1);
        let f = &r.states[0].frequencies_hz;
        assert_eq!(f.len(), 3);
        assert!(f[0] > 0.0 && f.windows(2).all(|w| w[0] <= w[1]), "{f:?}");
        let bad = ModesOptions { count: 0, ..opts };
        assert!(run(&cell, &bad)
            .unwrap_err()
            .to_string()
            .contains("--count 0"));
    }
}
