//! `*DYNAMIC` steps: implicit time integration of the step's model (shell or C3D10) with
//! `manta_dynamics::integrate`, `M a + C v + r(u, lambda(t)) = 0`.
//!
//! * **Scheme.** ABAQUS and CalculiX use the Hilber–Hughes–Taylor (HHT) method with parameter
//!   `ALPHA` in `[-1/3, 0]` (default -0.05). Its spectral radius at infinite frequency is
//!   `rho_inf = (1 + alpha) / (1 - alpha)`. manta-dynamics offers generalized-alpha
//!   (Chung & Hulbert), not HHT proper (which is the member with `alpha_m = 0`), so the step runs
//!   generalized-alpha with the same `rho_inf`: second order, the same damping of the highest
//!   modes, and less numerical damping of the low modes than HHT. `APPLICATION=QUASI-STATIC`
//!   takes `rho_inf = 0` (every high mode annihilated in one increment, the strongly dissipative
//!   setting meant to jump between stable states); `MODERATE DISSIPATION` maps `alpha = -0.41`.
//! * **Increments.** `DIRECT`: fixed increments of the first data value (cut to a quarter on a
//!   Newton divergence and grown back). Otherwise adaptive: the Zienkiewicz–Xie local error
//!   estimate with the tolerance `3e-3` of the step's load scale (the largest displacement of
//!   the linear response to the step's change of loads, or of the start state), from the initial
//!   increment, within the deck's minimum and maximum increment (default `min(dt0, 1e-5 T)` and
//!   the time period `T`), growth at most 1.25 per increment.
//! * **Loads in time.** CalculiX applies the loads of a `*DYNAMIC` step at once (measured with
//!   CalculiX 2.20: a cantilever under a tip load oscillates about the static deflection from the
//!   first increment), so the load factor is 1 over the whole step unless `*STEP,
//!   AMPLITUDE=RAMP` ramps it, the loads name an `*AMPLITUDE`, or the step is quasi-static (ramp).
//! * **Damping.** `*DAMPING, ALPHA=, BETA=` of the material: Rayleigh `C = alpha M + beta K0`,
//!   `K0` the tangent at the start of the step. manta has one `C` per model, so every material of
//!   the model must carry the same coefficients.
//! * **Mass.** Consistent, from `*DENSITY` (required).
//! * **Reactions.** `RF = f_int - f_ext + M a` at the supports: the inertia of the mass
//!   coupled to them is carried by the support too (the Rayleigh damping force is not
//!   included).
//! * **State.** The step starts from the displacement reached by the previous step and the
//!   velocity of a previous `*DYNAMIC` step (zero after a static step); without NLGEOM the
//!   integration is still geometrically nonlinear (a warning says so).

use manta_dynamics::{
    integrate, AdaptiveOptions, DynamicOptions, Loading, Mass, Observation, Rayleigh, Scheme,
};
use manta_solvers::linear_response;

use crate::deck::{Deck, Procedure};
use crate::run::{in_deck_terms, load_factor, DeckModel, StepBuild};
use crate::InpError;

/// Load factor of a dynamic step in step time.
struct StepLoading<'a> {
    deck: &'a Deck,
    amplitude: Option<String>,
    /// Loads applied at once (AMPLITUDE=STEP) instead of ramped over the period.
    at_once: bool,
    period: f64,
    total0: f64,
}

impl StepLoading<'_> {
    fn factor(&self, t: f64) -> f64 {
        if self.amplitude.is_none() && self.at_once {
            1.0
        } else {
            load_factor(self.deck, &self.amplitude, t, self.period, self.total0)
        }
    }
}

impl Loading<dyn DeckModel> for StepLoading<'_> {
    fn apply(&self, _problem: &mut (dyn DeckModel + 'static), t: f64) -> f64 {
        self.factor(t)
    }
    fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let Some(a) = self.amplitude.as_ref().map(|n| &self.deck.amplitudes[n]) else {
            return Vec::new();
        };
        let shift = if a.total_time { self.total0 } else { 0.0 };
        a.points
            .iter()
            .map(|p| p.0 - shift)
            .filter(|&t| t > t0 && t <= t1)
            .collect()
    }
    fn amplitudes(&self, t: f64) -> Option<Vec<f64>> {
        Some(vec![self.factor(t)])
    }
}

/// What a dynamic step produced.
pub(crate) struct DynamicOutcome {
    /// Converged `(step time, load factor, u)` after every increment.
    pub points: Vec<(f64, f64, Vec<f64>)>,
    /// Inertia force `M a` (N) of every point: its rows at the supports belong to the reaction
    /// (the support also accelerates the mass coupled to it).
    pub inertia: Vec<Vec<f64>>,
    /// Velocity at the end (mm/s).
    pub velocity: Vec<f64>,
    pub message: Option<String>,
    pub completed: bool,
    /// Largest relative energy-balance error over the step.
    pub energy_balance_error: f64,
    /// Scheme, increments accepted / rejected / cut, Newton iterations.
    pub summary: String,
}

/// The single Rayleigh damping of the model from the materials' `*DAMPING`.
/// Names of the materials the deck's shell and solid sections use (with repeats).
fn section_materials(deck: &Deck) -> impl Iterator<Item = &str> {
    deck.shell_sections
        .iter()
        .map(|s| s.material.as_str())
        .chain(deck.solid_sections.iter().map(|s| s.material.as_str()))
}

fn rayleigh(deck: &Deck, step_at: &crate::Location) -> Result<Rayleigh, InpError> {
    let used: std::collections::BTreeSet<&str> = section_materials(deck).collect();
    let values: Vec<(&str, (f64, f64))> = used
        .iter()
        .filter_map(|m| deck.materials.get(*m))
        .map(|m| (m.name.as_str(), m.damping.unwrap_or((0.0, 0.0))))
        .collect();
    let Some(&(_, first)) = values.first() else {
        return Ok(Rayleigh::default());
    };
    if let Some((name, other)) = values.iter().find(|(_, d)| *d != first) {
        return Err(InpError::at(step_at, "DYNAMIC", format!(
            "materials carry different *DAMPING (ALPHA, BETA) = {first:?} and {other:?} (material {name}); manta applies one Rayleigh damping to the whole model"
        )));
    }
    Ok(Rayleigh {
        alpha: first.0,
        beta: first.1,
    })
}

fn check_density(deck: &Deck, step_at: &crate::Location) -> Result<(), InpError> {
    for m in section_materials(deck) {
        if let Some(def) = deck.materials.get(m) {
            if !def.density.is_some_and(|r| r > 0.0) {
                return Err(InpError::at(
                    step_at,
                    "DYNAMIC",
                    format!(
                    "material {m} has no *DENSITY > 0: a dynamic step needs the mass (tonne/mm^3)"
                ),
                ));
            }
        }
    }
    Ok(())
}

/// Runs the `*DYNAMIC` step `k` on its built model from `(u0, v0)`.
pub(crate) fn dynamic_step(
    deck: &Deck,
    k: usize,
    build: &mut StepBuild,
    u0: &[f64],
    v0: Option<&[f64]>,
    total_time: f64,
    warnings: &mut Vec<String>,
) -> Result<DynamicOutcome, InpError> {
    let step = &deck.steps[k];
    let Some(Procedure::Dynamic {
        dt0,
        period,
        dt_min,
        dt_max,
        direct,
        alpha,
        quasi_static,
    }) = step.procedure.clone()
    else {
        unreachable!("dynamic_step is called for *DYNAMIC steps")
    };
    let at = &step.at;
    let bad = |m: String| InpError::at(at, "DYNAMIC", m);
    if dt0 > period {
        return Err(bad(format!(
            "initial increment {dt0} s exceeds the time period {period} s"
        )));
    }
    if dt_min < 0.0 || dt_max < 0.0 {
        return Err(bad(format!(
            "minimum / maximum increment {dt_min} / {dt_max} s: expected >= 0 (0: default)"
        )));
    }
    let min_step = if dt_min > 0.0 {
        dt_min
    } else {
        dt0.min(1e-5 * period)
    };
    let max_step = if dt_max > 0.0 { dt_max } else { period };
    let inside = min_step <= dt0 && dt0 <= max_step;
    if !direct && !inside {
        return Err(bad(format!(
            "increments: need minimum {min_step} <= initial {dt0} <= maximum {max_step} s"
        )));
    }
    check_density(deck, at)?;
    if !step.nlgeom {
        warnings.push(format!(
            "{at}: *DYNAMIC without NLGEOM is integrated geometrically nonlinear (manta has no linearised dynamics); the two agree for small displacements"
        ));
    }
    let rho_inf = if quasi_static {
        0.0
    } else {
        (1.0 + alpha) / (1.0 - alpha)
    };
    let scheme = Scheme::GeneralizedAlpha { rho_inf };
    let (node_ids, element_ids) = (build.node_ids.clone(), build.element_ids.clone());
    let deck_terms = |text: String| in_deck_terms(&text, &node_ids, &element_ids);
    let model = &mut *build.model;
    // displacement scale of the step: the linear response to its change of loads
    let lin = |m: &mut (dyn DeckModel + 'static), l: f64| {
        linear_response(m, l).map_err(|e| {
            InpError::Model(deck_terms(format!(
                "step {}: linear response for the error scale: {e}",
                step.name
            )))
        })
    };
    let (ua, ub) = (lin(model, 0.0)?, lin(model, 1.0)?);
    let max_abs = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = max_abs(&mut ua.iter().zip(&ub).map(|(a, b)| b - a))
        .max(max_abs(&mut u0.iter().copied()))
        .max(1e-9);
    let opts = DynamicOptions {
        scheme,
        rayleigh: rayleigh(deck, at)?,
        end_time: period,
        step: dt0,
        adaptive: (!direct).then_some(AdaptiveOptions {
            tolerance: 3e-3 * scale,
            growth: 1.25,
            min_step,
            max_step,
        }),
        min_step,
        max_steps: step.max_increments,
        ..DynamicOptions::default()
    };
    let loading = StepLoading {
        deck,
        amplitude: build.amplitude.clone(),
        at_once: step.step_amplitude.unwrap_or(!quasi_static),
        period,
        total0: total_time,
    };
    let mass = Mass::Consistent(model.consistent_mass());
    let n = model.num_dofs();
    let v0 = v0.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    let mut points = Vec::new();
    let mut inertia = Vec::new();
    let res = integrate(model, &loading, &mass, u0, &v0, 0.0, &opts, &mut |r| {
        if r.step > 0 {
            points.push((r.time, r.lambda, r.u.to_vec()));
            let mut ma = vec![0.0; n];
            mass.apply(r.a, &mut ma, None);
            inertia.push(ma);
        }
        Observation::Continue
    })
    .map_err(|e| bad(deck_terms(format!("{e}"))))?;
    let message = res.failure.as_ref().map(|e| {
        deck_terms(format!(
            "{at}: *DYNAMIC stopped at step time {:.6e} s of {period} s: {e} (last converged state kept)",
            res.time
        ))
    });
    let completed = message.is_none() && res.time >= period * (1.0 - 1e-9);
    Ok(DynamicOutcome {
        points,
        inertia,
        velocity: res.v,
        message,
        completed,
        energy_balance_error: res.audit.max_relative_error(),
        summary: format!(
            "{}, {} increments ({} rejected, {} cut), {} Newton iterations",
            scheme.name(),
            res.steps,
            res.rejected,
            res.cuts,
            res.newton_iterations
        ),
    })
}
