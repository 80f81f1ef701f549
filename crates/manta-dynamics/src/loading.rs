//! Loads in time. A [`Loading`] puts the problem into its state at time `t` and returns the
//! load factor `λ(t)` passed to the problem (which scales its reference loads, pressures and
//! prescribed displacements).

use manta_model::{CavityControl, ShellModel};
use manta_solvers::Problem;

use crate::error::DynamicsError;
use crate::history::History;

/// Time dependence of a problem's loads.
pub trait Loading<P: ?Sized> {
    /// Sets every time-dependent datum of `problem` for time `t` (s) and returns `λ(t)`.
    fn apply(&self, problem: &mut P, t: f64) -> f64;
    /// Times in `(t0, t1]` where the loading has a corner; the integrator lands on them.
    fn breakpoints(&self, _t0: f64, _t1: f64) -> Vec<f64> {
        Vec::new()
    }
    /// Every amplitude the loading sets at `t`, when it can list them: equal lists at two
    /// times mean the same loads (the audit then skips the work of their change).
    fn amplitudes(&self, _t: f64) -> Option<Vec<f64>> {
        None
    }
}

/// `λ(t) = history(t)`: every scaled load / pressure / prescribed displacement of the problem
/// follows one history (dead loads, e.g. gravity given as unscaled, stay constant).
#[derive(Clone, Debug)]
pub struct LoadFactorLoading(pub History);

impl<P: Problem + ?Sized> Loading<P> for LoadFactorLoading {
    fn apply(&self, _problem: &mut P, t: f64) -> f64 {
        self.0.value(t)
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.0.breakpoints(t0, t1)
    }
    fn amplitudes(&self, t: f64) -> Option<Vec<f64>> {
        Some(vec![self.0.value(t)])
    }
}

/// Per-inlet pressure histories of a [`ShellModel`]: cavity `c` gets the gauge pressure
/// `history_c(t)` (kPa) as an unscaled pressure control; the remaining scaled loads follow
/// `load_factor(t)`.
#[derive(Clone, Debug)]
pub struct CavityPressureLoading {
    pub load_factor: History,
    /// `(cavity index, pressure history in kPa)`.
    pub cavities: Vec<(usize, History)>,
}

impl CavityPressureLoading {
    /// Checks cavity indices and that each listed cavity is pressure-controlled.
    pub fn validate(&self, model: &ShellModel) -> Result<(), DynamicsError> {
        self.load_factor.validate()?;
        for (c, h) in &self.cavities {
            h.validate()?;
            match model.cavities.get(*c) {
                None => {
                    return Err(DynamicsError::invalid(
                        "cavity",
                        c,
                        &format!("0..{} (cavities of the model)", model.cavities.len()),
                    ))
                }
                Some(cav) => {
                    if !matches!(cav.control, CavityControl::Pressure { .. }) {
                        return Err(DynamicsError::invalid(
                            "cavity control",
                            &cav.name,
                            "a pressure-controlled cavity (sealed gas has no inlet)",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

impl Loading<ShellModel> for CavityPressureLoading {
    fn apply(&self, problem: &mut ShellModel, t: f64) -> f64 {
        for (c, h) in &self.cavities {
            problem.cavities[*c].control = CavityControl::Pressure {
                reference_pressure: 1e-3 * h.value(t),
                scaled: false,
            };
        }
        self.load_factor.value(t)
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut v = self.load_factor.breakpoints(t0, t1);
        for (_, h) in &self.cavities {
            v.extend(h.breakpoints(t0, t1));
        }
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
    fn amplitudes(&self, t: f64) -> Option<Vec<f64>> {
        let mut v = vec![self.load_factor.value(t)];
        v.extend(self.cavities.iter().map(|(_, h)| h.value(t)));
        Some(v)
    }
}
