//! Boundary conditions and loads in force in a step, by ABAQUS propagation rules: model-level
//! `*BOUNDARY` always; step definitions persist into later steps, a later definition of the same
//! node/DOF (or element/load type) replaces the earlier one, `OP=NEW` drops all earlier ones of
//! that kind first. Within a `*STATIC` step loads ramp from the previous step's values to the new
//! ones (ABAQUS default `RAMP`), or follow the step's `*AMPLITUDE`.

use std::collections::BTreeMap;

use crate::deck::{DLoadKind, Deck, Target};
use crate::lexer::Location;
use crate::InpError;

/// A prescribed DOF (1..=6).
#[derive(Clone, Debug)]
pub struct FixedDof {
    pub value: f64,
    pub amplitude: Option<String>,
    pub at: Location,
}

/// A load entry with its amplitude.
#[derive(Clone, Debug)]
pub struct LoadValue {
    pub magnitude: f64,
    pub amplitude: Option<String>,
    pub at: Location,
}

/// Distributed load key: element id and load type (pressure face or gravity direction bits).
pub type DLoadKey = (i64, u8, [u64; 3]);

pub fn dload_key(element: i64, kind: &DLoadKind) -> DLoadKey {
    match kind {
        DLoadKind::Pressure { face } => (element, face.map_or(0, |f| f as u8), [0; 3]),
        DLoadKind::Gravity { direction } => (element, 100, direction.map(f64::to_bits)),
    }
}

pub fn dload_kind(key: &DLoadKey) -> DLoadKind {
    match key.1 {
        100 => DLoadKind::Gravity {
            direction: key.2.map(f64::from_bits),
        },
        0 => DLoadKind::Pressure { face: None },
        f => DLoadKind::Pressure {
            face: Some(f as usize),
        },
    }
}

/// Everything in force at the end of a step (deck node/element ids).
#[derive(Clone, Debug, Default)]
pub struct Conditions {
    pub fixed: BTreeMap<(i64, usize), FixedDof>,
    /// Nodes on XSYMM/YSYMM/ZSYMM planes: axis.
    pub symmetry: BTreeMap<i64, usize>,
    pub cloads: BTreeMap<(i64, usize), LoadValue>,
    pub dloads: BTreeMap<DLoadKey, LoadValue>,
}

fn nodes(deck: &Deck, t: &Target, at: &Location, kw: &str) -> Result<Vec<i64>, InpError> {
    let ids = deck
        .nodes_of(t)
        .ok_or_else(|| InpError::at(at, kw, format!("node set {t:?} is not defined")))?;
    if let Some(bad) = ids.iter().find(|id| !deck.nodes.contains_key(id)) {
        return Err(InpError::at(at, kw, format!("node {bad} is not defined")));
    }
    Ok(ids)
}

/// Conditions in force at the end of step `step` (`None`: the model-level boundaries only).
pub fn conditions(deck: &Deck, step: Option<usize>) -> Result<Conditions, InpError> {
    let mut c = Conditions::default();
    let apply_boundaries = |c: &mut Conditions, list: &[crate::deck::Boundary]| {
        for b in list {
            for id in nodes(deck, &b.target, &b.at, "BOUNDARY")? {
                if let Some(axis) = b.symmetry {
                    c.symmetry.insert(id, axis);
                    // the mirror plane also fixes the two rotations in it
                    for r in 0..3 {
                        if r != axis {
                            c.fixed.insert(
                                (id, 4 + r),
                                FixedDof {
                                    value: 0.0,
                                    amplitude: None,
                                    at: b.at.clone(),
                                },
                            );
                        }
                    }
                }
                for d in b.first..=b.last {
                    c.fixed.insert(
                        (id, d),
                        FixedDof {
                            value: b.value,
                            amplitude: b.amplitude.clone(),
                            at: b.at.clone(),
                        },
                    );
                }
            }
        }
        Ok::<(), InpError>(())
    };
    apply_boundaries(&mut c, &deck.initial_boundaries)?;
    let Some(last) = step else { return Ok(c) };
    for s in &deck.steps[..=last] {
        if s.boundary_reset {
            c.fixed.clear();
            c.symmetry.clear();
            apply_boundaries(&mut c, &deck.initial_boundaries)?;
        }
        apply_boundaries(&mut c, &s.boundaries)?;
        if s.cload_reset {
            c.cloads.clear();
        }
        for l in &s.cloads {
            for id in nodes(deck, &l.target, &l.at, "CLOAD")? {
                c.cloads.insert(
                    (id, l.dof),
                    LoadValue {
                        magnitude: l.magnitude,
                        amplitude: l.amplitude.clone(),
                        at: l.at.clone(),
                    },
                );
            }
        }
        if s.dload_reset {
            c.dloads.clear();
        }
        for l in &s.dloads {
            let ids = deck.elements_of(&l.target).ok_or_else(|| {
                InpError::at(
                    &l.at,
                    "DLOAD",
                    format!("element set {:?} is not defined", l.target),
                )
            })?;
            for id in ids {
                c.dloads.insert(
                    dload_key(id, &l.kind),
                    LoadValue {
                        magnitude: l.magnitude,
                        amplitude: l.amplitude.clone(),
                        at: l.at.clone(),
                    },
                );
            }
        }
    }
    Ok(c)
}
