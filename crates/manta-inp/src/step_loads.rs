//! What the shell and the solid builder share of a step's loads: the conditions in force at
//! its end and at the end of the step before, every load as the previous value (dead) and the
//! change the load factor scales, the one amplitude the changes follow, and the single density
//! of the mass.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use manta_model::Load;

use crate::deck::{Deck, Step};
use crate::history::{conditions, Conditions, LoadValue};
use crate::InpError;

/// Amplitudes (`None`: ramp) of the loads and displacements a step changes.
pub(crate) type Amplitudes = BTreeSet<Option<String>>;

/// Conditions in force at the end of step `step` and at the end of the step before (nothing
/// before the first step).
pub(crate) fn now_and_prev(deck: &Deck, step: usize) -> Result<(Conditions, Conditions), InpError> {
    let now = conditions(deck, Some(step))?;
    let prev = if step == 0 {
        Conditions::default()
    } else {
        conditions(deck, Some(step - 1))?
    };
    Ok((now, prev))
}

/// Magnitude of every load entry at the end of the previous step and of this one
/// (`(previous, now)`, 0 where absent); the amplitude of every entry this step changes goes
/// into `amplitudes`.
pub(crate) fn ramped<K: Copy + Ord>(
    prev: &BTreeMap<K, LoadValue>,
    now: &BTreeMap<K, LoadValue>,
    amplitudes: &mut Amplitudes,
) -> BTreeMap<K, (f64, f64)> {
    let mut out: BTreeMap<K, (f64, f64)> = BTreeMap::new();
    for (k, v) in prev {
        out.entry(*k).or_default().0 = v.magnitude;
    }
    for (k, v) in now {
        out.entry(*k).or_default().1 = v.magnitude;
        if prev.get(k).map(|p| p.magnitude) != Some(v.magnitude) {
            amplitudes.insert(v.amplitude.clone());
        }
    }
    out
}

/// Nodal forces of the ramped `*CLOAD`s `cl` (per deck node and DOF 1-3) on the model nodes
/// `index_of`: the previous value dead, the change scaled. Entries on nodes outside the model
/// are counted in `skipped`.
pub(crate) fn push_nodal_forces(
    cl: &BTreeMap<(i64, usize), (f64, f64)>,
    index_of: &HashMap<i64, usize>,
    loads: &mut Vec<Load>,
    skipped: &mut usize,
) {
    for (&(id, d), &(p, n)) in cl {
        let Some(&k) = index_of.get(&id) else {
            *skipped += 1;
            continue;
        };
        let mut force = [0.0; 3];
        for (value, scaled) in [(p, false), (n - p, true)] {
            if value != 0.0 {
                force[d - 1] = value;
                loads.push(Load::NodalForce {
                    node: k,
                    force,
                    scaled,
                });
            }
        }
    }
}

/// The amplitude the changes of step `s` follow (`None`: ramp); an error when they follow
/// more than one.
pub(crate) fn one_amplitude(s: &Step, amplitudes: Amplitudes) -> Result<Option<String>, InpError> {
    if amplitudes.len() > 1 {
        return Err(InpError::at(&s.at, "STEP", format!(
            "the loads and displacements changed in this step follow different amplitudes ({:?}); manta drives one load factor per step",
            amplitudes.iter().map(|a| a.clone().unwrap_or_else(|| "RAMP".into())).collect::<Vec<_>>()
        )));
    }
    Ok(amplitudes.into_iter().next().flatten())
}

/// Density of the mass (tonne/mm^3): the largest of the elements' `densities`. The mass takes
/// one density, so differing ones get a warning (its text ends in `note`).
pub(crate) fn mass_density(densities: &[f64], note: &str, warnings: &mut Vec<String>) -> f64 {
    let mut distinct: Vec<f64> = densities.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() > 1 {
        warnings.push(format!(
            "materials have {} different densities; the mass uses the largest, {:e} tonne/mm^3{note}",
            distinct.len(),
            distinct[distinct.len() - 1]
        ));
    }
    distinct.last().copied().unwrap_or(0.0)
}
