//! The fin study: every subset of active bistable rows inflated together from the as-made
//! fin, held and vented; the stable state each gives, its targeted points and energy; fully
//! multistable or not; the paper's criterion F of the all-active state.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::design::{FinDesign, FinDome};
use crate::parallel::{run_jobs, thread_count};
use crate::protocols::{inflate_and_vent, relax_to_stable, InflationOptions, SnapModel};
use crate::sheet::Sheet;
use crate::StudyError;

/// Options of the fin study.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FinOptions {
    pub inflation: InflationOptions,
    /// Subsets to compute, each a list of bistable rows (0-based); empty: all `2^n`.
    pub subsets: Vec<Vec<usize>>,
    /// Subsets computed at the same time, each on its own thread and sheet (0: one per core);
    /// the states do not depend on it.
    pub jobs: usize,
}

/// The stable state of one activation subset.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FinState {
    /// Active bistable rows, 1-based from the leading edge.
    pub active_rows: Vec<usize>,
    /// Inversion pressures on the way up: `(dome, kPa)`.
    pub inversions: Vec<(usize, f64)>,
    /// Which domes are inverted after venting.
    pub inverted: Vec<bool>,
    /// Exactly the domes of the active rows are inverted.
    pub as_intended: bool,
    /// Domes of active rows that are not inverted, and inverted domes of other rows.
    pub not_inverted: Vec<usize>,
    pub dragged_over: Vec<usize>,
    pub p1_mm: f64,
    pub p2_mm: f64,
    pub tip_mm: f64,
    #[serde(rename = "strain_energy_mJ")]
    pub strain_energy_mj: f64,
    pub stable: bool,
    pub negative_pivots: usize,
    /// What went wrong (a vent that failed, ...), empty when nothing did.
    pub failures: Vec<String>,
    pub notes: Vec<String>,
    pub wall_s: f64,
    #[serde(skip)]
    pub u: Vec<f64>,
}

impl FinState {
    /// The state of `rows` before anything is computed (the as-made displacements).
    fn unsolved(rows: &[usize], domes: usize, dofs: usize) -> Self {
        FinState {
            active_rows: rows.iter().map(|r| r + 1).collect(),
            inversions: vec![],
            inverted: vec![false; domes],
            as_intended: false,
            not_inverted: vec![],
            dragged_over: vec![],
            p1_mm: f64::NAN,
            p2_mm: f64::NAN,
            tip_mm: f64::NAN,
            strain_energy_mj: f64::NAN,
            stable: false,
            negative_pivots: 0,
            failures: vec![],
            notes: vec![],
            wall_s: 0.0,
            u: vec![0.0; dofs],
        }
    }
}

/// Everything the fin study computed.
pub struct FinResult {
    pub design: FinDesign,
    pub domes: Vec<FinDome>,
    pub sheet: Sheet,
    /// Mesh nodes of P1, P2 and the tip.
    pub nodes: [usize; 3],
    pub states: Vec<FinState>,
    pub fully_multistable: bool,
    /// `F = ((0.3 RS - P2) + (0.15 RS - P1)) / RS` of the all-active state, and its distance
    /// form `(|0.3 RS - P2| + |0.15 RS - P1|) / RS` (`None` without that state).
    pub f_literal: Option<f64>,
    pub f_distance: Option<f64>,
    pub dofs: usize,
    /// How the snaps under pressure control landed.
    pub snap: SnapModel,
    pub factorizations: u64,
    pub wall_s: f64,
}

/// The paper's criterion of a state (literal and distance forms).
pub fn criterion(robot_span: f64, p1: f64, p2: f64) -> (f64, f64) {
    let (t1, t2) = (0.15 * robot_span, 0.3 * robot_span);
    (
        ((t2 - p2) + (t1 - p1)) / robot_span,
        ((t2 - p2).abs() + (t1 - p1).abs()) / robot_span,
    )
}

/// Every subset of `0..n` in binary order (the empty set first).
pub fn all_subsets(n: usize) -> Vec<Vec<usize>> {
    (0..1usize << n)
        .map(|mask| (0..n).filter(|&r| mask >> r & 1 == 1).collect())
        .collect()
}

pub(super) fn nearest_outline_node(sheet: &Sheet, p: [f64; 2]) -> usize {
    let nodes = &sheet.mesh.mesh.nodes;
    *sheet
        .mesh
        .outline_nodes
        .iter()
        .min_by(|&&a, &&b| {
            let d = |k: usize| (nodes[k][0] - p[0]).hypot(nodes[k][1] - p[1]);
            d(a).total_cmp(&d(b))
        })
        .expect("an outline")
}

/// The as-made fin at rest (the empty subset): the stable state at zero pressure nearest the
/// as-made shape, by energy minimisation from it (under gravity the sheet sags; without, the
/// as-made shape itself), certified.
fn as_made(sheet: &mut Sheet) -> Result<(Vec<f64>, usize, bool), StudyError> {
    let u = vec![0.0; sheet.model.num_nodes() * 3];
    let rest = relax_to_stable(sheet, &u, 0.0)?;
    Ok((rest.u, rest.negative_pivots, rest.stable))
}

/// Runs one subset from the as-made fin.
pub(super) fn run_subset(
    sheet: &mut Sheet,
    domes: &[FinDome],
    rows: &[usize],
    opts: &InflationOptions,
    nodes: [usize; 3],
) -> Result<FinState, StudyError> {
    let start = Instant::now();
    let n = sheet.model.num_nodes() * 3;
    let mut state = FinState::unsolved(rows, domes.len(), n);
    if rows.is_empty() {
        let (u, negative, stable) = as_made(sheet)?;
        state.u = u;
        (state.negative_pivots, state.stable) = (negative, stable);
    } else {
        let inflation = inflate_and_vent(sheet, rows, &vec![0.0; n], opts)?;
        state.inversions = inflation
            .events
            .iter()
            .flat_map(|e| e.inverted.iter().map(move |&d| (d, e.pressure_kpa)))
            .collect();
        state.notes = inflation.notes;
        state.failures = inflation.failures;
        if let Some(v) = inflation.vented {
            state.u = v.u;
            (state.negative_pivots, state.stable) = (v.negative_pivots, v.stable);
        } else {
            state.failures.push("no vented state".into());
        }
    }
    state.inverted = sheet.inverted(&state.u);
    for (k, d) in domes.iter().enumerate() {
        let active = rows.contains(&d.row);
        if active && !state.inverted[k] {
            state.not_inverted.push(k);
        }
        if !active && state.inverted[k] {
            state.dragged_over.push(k);
        }
    }
    state.as_intended =
        state.failures.is_empty() && state.not_inverted.is_empty() && state.dragged_over.is_empty();
    let uz = |k: usize| state.u[3 * k + 2];
    (state.p1_mm, state.p2_mm, state.tip_mm) = (uz(nodes[0]), uz(nodes[1]), uz(nodes[2]));
    state.strain_energy_mj = sheet.strain_energy_mj(&state.u)?;
    state.wall_s = start.elapsed().as_secs_f64();
    Ok(state)
}

/// The states of `subsets` that an earlier run finished (same DOFs and domes), `None` for
/// those still to compute.
fn kept_states(
    subsets: &[Vec<usize>],
    finished: &[FinState],
    dofs: usize,
    domes: usize,
) -> Vec<Option<FinState>> {
    subsets
        .iter()
        .map(|rows| {
            let active: Vec<usize> = rows.iter().map(|r| r + 1).collect();
            finished
                .iter()
                .find(|s| s.active_rows == active && s.u.len() == dofs && s.inverted.len() == domes)
                .cloned()
        })
        .collect()
}

/// A subset's outcome for the study: a failed solve is recorded in the state with its reason
/// (the other subsets go on), an invalid input stays the error.
fn recorded(
    outcome: Result<FinState, StudyError>,
    rows: &[usize],
    domes: usize,
    dofs: usize,
) -> Result<FinState, StudyError> {
    match outcome {
        Err(e) if !matches!(e, StudyError::Invalid(_)) => {
            let mut s = FinState::unsolved(rows, domes, dofs);
            s.failures.push(e.to_string());
            Ok(s)
        }
        other => other,
    }
}

/// Runs the fin study. `finished` are states of earlier runs of the same design and options
/// (a resumed run): their subsets are not computed again. `on_state` hears of every state
/// as it is finished (taken from `finished` first, then computed ones in the order they
/// finish: several at a time with [`FinOptions::jobs`]) with the count done and the total,
/// so that a caller can keep it at once.
pub fn run(
    design: &FinDesign,
    opts: &FinOptions,
    finished: &[FinState],
    on_state: &mut dyn FnMut(&FinState, usize, usize) -> Result<(), StudyError>,
) -> Result<FinResult, StudyError> {
    let start = Instant::now();
    let before = manta_linalg::phases::snapshot();
    design.validate()?;
    opts.inflation.validate()?;
    let subsets = if opts.subsets.is_empty() {
        all_subsets(design.bistable_rows)
    } else {
        opts.subsets.clone()
    };
    if let Some(bad) = subsets
        .iter()
        .flatten()
        .find(|&&r| r >= design.bistable_rows)
    {
        return Err(StudyError::invalid(
            "active rows",
            bad + 1,
            &format!("bistable rows 1 to {}", design.bistable_rows),
        ));
    }
    let domes = design.domes();
    let sheet = Sheet::build(design.setup())?;
    let nodes = [
        nearest_outline_node(&sheet, design.target_point(design.p1_span_fraction)),
        nearest_outline_node(&sheet, design.target_point(design.p2_span_fraction)),
        nearest_outline_node(&sheet, design.tip_point()),
    ];
    let dofs = sheet.model.num_nodes() * 3;
    let mut states = kept_states(&subsets, finished, dofs, domes.len());
    let mut done = 0;
    for s in states.iter().flatten() {
        done += 1;
        on_state(s, done, subsets.len())?;
    }
    let todo: Vec<usize> = (0..subsets.len())
        .filter(|&k| states[k].is_none())
        .collect();
    let computed = run_jobs(
        todo.len(),
        thread_count(opts.jobs, todo.len()),
        || Sheet::build(design.setup()),
        |sheet, j| {
            let rows = &subsets[todo[j]];
            let outcome = run_subset(sheet, &domes, rows, &opts.inflation, nodes);
            recorded(outcome, rows, domes.len(), dofs)
        },
        &mut |_, state: &Result<FinState, StudyError>| match state {
            Ok(s) => {
                done += 1;
                on_state(s, done, subsets.len())
            }
            // an invalid input ends the study (its message is all there is to keep)
            Err(e) => Err(StudyError::Invalid(e.to_string())),
        },
    )?;
    for (j, state) in computed.into_iter().enumerate() {
        states[todo[j]] = Some(state?);
    }
    let states: Vec<FinState> = states.into_iter().flatten().collect();
    let all: Vec<usize> = (0..design.bistable_rows).collect();
    let top = states
        .iter()
        .find(|s| s.active_rows.len() == all.len() && !all.is_empty());
    let rs = design.robot_span();
    let (f_literal, f_distance) = match top {
        Some(s) if s.failures.is_empty() => {
            let (a, b) = criterion(rs, s.p1_mm, s.p2_mm);
            (Some(a), Some(b))
        }
        _ => (None, None),
    };
    Ok(FinResult {
        design: design.clone(),
        domes,
        dofs: sheet.model.num_nodes() * 3,
        sheet,
        nodes,
        fully_multistable: states.iter().all(|s| s.as_intended && s.stable),
        states,
        f_literal,
        f_distance,
        snap: opts.inflation.snap,
        factorizations: manta_linalg::phases::snapshot()
            .since(&before)
            .factorizations,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn criterion_both_ways() {
        // on target: both zero; overshooting both: literal negative, distance positive
        let (a, b) = criterion(100.0, 15.0, 30.0);
        assert!(a.abs() < 1e-12 && b.abs() < 1e-12);
        let (a, b) = criterion(100.0, 20.0, 40.0);
        assert!((a + 0.15).abs() < 1e-12 && (b - 0.15).abs() < 1e-12);
    }

    #[test]
    fn subsets_in_binary_order() {
        assert_eq!(all_subsets(2), vec![vec![], vec![0], vec![1], vec![0, 1]]);
        assert_eq!(all_subsets(3).len(), 8);
    }
}
