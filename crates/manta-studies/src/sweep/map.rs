//! The multistability map of a sweep (the paper's Fig. 3c), its optimum and its summary.

use std::path::Path;

use manta_output::{IsoLine, MapCell, MapPlot};
use serde::Serialize;
use serde_json::{Map, Value};

use super::record::{DesignRecord, DesignStatus};
use super::run::{SweepRun, SweepSpec};
use crate::StudyError;

/// The paper's optimum: UC = 24 mm, h1 = 5.5 mm.
pub const PAPER_OPTIMUM: (f64, f64) = (24.0, 5.5);

/// Which form of the paper's criterion picks the optimum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimumBy {
    /// `F_distance = (|0.3 RS - P2| + |0.15 RS - P1|) / RS`: the targets met best.
    #[default]
    Distance,
    /// The paper's literal `F = ((0.3 RS - P2) + (0.15 RS - P1)) / RS` (overshooting the
    /// targets scores below meeting them).
    Literal,
}

impl OptimumBy {
    /// The criterion's column name.
    pub fn name(self) -> &'static str {
        match self {
            OptimumBy::Distance => "F_distance",
            OptimumBy::Literal => "F",
        }
    }
}

fn criterion(r: &DesignRecord, by: OptimumBy) -> Option<f64> {
    match by {
        OptimumBy::Distance => r.f_distance,
        OptimumBy::Literal => r.f_literal,
    }
}

/// The fully multistable design of smallest F (the first in grid order on a tie).
pub fn optimum(records: &[DesignRecord], by: OptimumBy) -> Option<&DesignRecord> {
    records
        .iter()
        .filter(|r| r.status == DesignStatus::Ok && r.fully_multistable)
        .filter(|r| criterion(r, by).is_some_and(f64::is_finite))
        .min_by(|a, b| {
            let (fa, fb) = (criterion(a, by), criterion(b, by));
            fa.unwrap_or(f64::INFINITY)
                .total_cmp(&fb.unwrap_or(f64::INFINITY))
        })
}

/// Categories of the map, with their fill colours (Okabe–Ito).
const CATEGORIES: [(&str, (u8, u8, u8)); 4] = [
    ("fully multistable", (0, 158, 115)),
    ("not fully multistable", (230, 159, 0)),
    ("failed", (213, 94, 0)),
    ("invalid design", (200, 200, 200)),
];

fn category(r: &DesignRecord) -> usize {
    match (r.status, r.fully_multistable) {
        (DesignStatus::Ok, true) => 0,
        (DesignStatus::Ok, false) => 1,
        (DesignStatus::Failed, _) => 2,
        (DesignStatus::Invalid, _) => 3,
    }
}

/// Smallest gap between distinct values (1 for a single value).
fn pitch(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup();
    let gap = v
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if gap.is_finite() {
        gap
    } else {
        1.0
    }
}

/// Writes `map.png` and `map.svg`: one cell per design (the first swept field across, the
/// second up), coloured by outcome, labelled with its F; the optimum marked, and the paper's
/// optimum where the sweep is over UC and h1.
pub fn write_sweep_map(
    spec: &SweepSpec,
    records: &[DesignRecord],
    by: OptimumBy,
    dir: &Path,
) -> Result<(), StudyError> {
    let y_of = |r: &DesignRecord| r.values.get(1).copied().unwrap_or(0.0);
    let grid = |k: usize| spec.params.get(k).map_or(vec![0.0], |p| p.values.clone());
    let (xs, ys) = (grid(0), grid(1));
    let (w, h) = (pitch(&xs), pitch(&ys));
    let best = optimum(records, by);
    let cells = records
        .iter()
        .map(|r| {
            let f = criterion(r, by).map(|f| format!("F={f:.3}"));
            let text = match (best.is_some_and(|b| b.values == r.values), f) {
                (true, Some(f)) => Some(format!("OPT {f}")),
                (_, f) => f,
            };
            MapCell {
                x: r.values[0],
                y: y_of(r),
                w,
                h,
                category: category(r),
                text,
            }
        })
        .collect();
    let mut iso_lines = Vec::new();
    let fields: Vec<&str> = spec.params.iter().map(|p| p.field.as_str()).collect();
    let (x, y) = PAPER_OPTIMUM;
    let within = |v: f64, values: &[f64]| {
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &q| {
                (a.min(q), b.max(q))
            });
        v >= lo && v <= hi
    };
    // drawn where it lies in the grid (elsewhere it would only widen the axes)
    if fields == ["cell", "h1"] && within(x, &xs) && within(y, &ys) {
        // an outline inside its cell, so that the cell's F stays readable
        let (dx, dy) = (0.45 * w, 0.45 * h);
        iso_lines.push(IsoLine {
            label: "paper's optimum (UC 24, h1 5.5)".into(),
            points: vec![
                (x - dx, y - dy),
                (x + dx, y - dy),
                (x + dx, y + dy),
                (x - dx, y + dy),
                (x - dx, y - dy),
            ],
        });
    }
    let label = |k: usize| {
        spec.params
            .get(k)
            .map_or("(none)".to_string(), |p| p.column())
    };
    let title = match best {
        Some(b) => format!(
            "multistability map (cells: {}); optimum (smallest among fully multistable) at {:?}",
            by.name(),
            b.values
        ),
        None => format!(
            "multistability map (cells: {}); no fully multistable design",
            by.name()
        ),
    };
    let plot = MapPlot {
        title,
        x_label: label(0),
        y_label: label(1),
        cells,
        categories: CATEGORIES
            .iter()
            .map(|(n, c)| (n.to_string(), *c))
            .collect(),
        iso_lines,
    };
    manta_output::write_map(&plot, &dir.join("map.png"), Some(&dir.join("map.svg")))?;
    Ok(())
}

/// One design in the summary: the swept values under their column names, then the results.
fn design_json(spec: &SweepSpec, r: &DesignRecord) -> Value {
    let mut m = Map::new();
    for (p, v) in spec.params.iter().zip(&r.values) {
        m.insert(p.column(), Value::from(*v));
    }
    let rest = serde_json::to_value(r).expect("a record serialises");
    if let Value::Object(o) = rest {
        for (k, v) in o {
            if k != "values" {
                m.insert(k, v);
            }
        }
    }
    Value::Object(m)
}

/// The summary of a sweep (`summary.json`, `--json`): `designs`, `optimum`, `computed`,
/// `resumed`, and the designs of other shards not in this directory.
pub fn summary(spec: &SweepSpec, run: &SweepRun, by: OptimumBy) -> Value {
    let designs: Vec<Value> = run.records.iter().map(|r| design_json(spec, r)).collect();
    let best = optimum(&run.records, by).map(|b| {
        let mut m = Map::new();
        for (p, v) in spec.params.iter().zip(&b.values) {
            m.insert(p.column(), Value::from(*v));
        }
        // the same keys as a design's: F is the paper's literal form
        m.insert("F".into(), Value::from(b.f_literal));
        m.insert("F_distance".into(), Value::from(b.f_distance));
        m.insert("criterion".into(), Value::from(by.name()));
        Value::Object(m)
    });
    serde_json::json!({
        "designs": designs,
        "optimum": best,
        "optimum_by": by,
        "paper_optimum": {"uc_mm": PAPER_OPTIMUM.0, "h1_mm": PAPER_OPTIMUM.1},
        "computed": run.computed,
        "resumed": run.resumed,
        "failed": run.records.iter().filter(|r| r.status != DesignStatus::Ok).count(),
        "not_in_this_directory": run.other_shards,
        "wall_s": run.wall_s,
    })
}

/// Writes the map (if any design is there), `sweep_sorted.csv` (grid order) and
/// `summary.json` into `dir`.
pub fn write_sweep(
    spec: &SweepSpec,
    run: &SweepRun,
    by: OptimumBy,
    dir: &Path,
) -> Result<Value, StudyError> {
    let columns = spec.columns();
    let column_refs: Vec<&str> = columns.iter().map(String::as_str).collect();
    let rows: Vec<Vec<String>> = run.records.iter().map(DesignRecord::to_row).collect();
    manta_output::write_rows(&dir.join("sweep_sorted.csv"), &column_refs, &rows)?;
    if !run.records.is_empty() {
        write_sweep_map(spec, &run.records, by, dir)?;
    }
    let s = summary(spec, run, by);
    manta_output::write_json_pretty(&dir.join("summary.json"), &s)?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(values: [f64; 2], multistable: bool, f: f64) -> DesignRecord {
        DesignRecord {
            fully_multistable: multistable,
            f_distance: Some(f),
            f_literal: Some(-f),
            status: DesignStatus::Ok,
            ..DesignRecord::unsolved(&values, DesignStatus::Ok, String::new(), 0.0)
        }
    }

    #[test]
    fn the_optimum_is_the_smallest_f_among_fully_multistable_designs() {
        let records = vec![
            rec([20.0, 5.0], false, 0.01),
            rec([22.0, 5.0], true, 0.3),
            rec([24.0, 5.5], true, 0.2),
            DesignRecord::unsolved(&[24.0, 7.0], DesignStatus::Failed, "x".into(), 0.0),
        ];
        let best = optimum(&records, OptimumBy::Distance).unwrap();
        assert_eq!(best.values, vec![24.0, 5.5]);
        // literal F = -F_distance here: the largest distance wins
        let best = optimum(&records, OptimumBy::Literal).unwrap();
        assert_eq!(best.values, vec![22.0, 5.0]);
        assert!(optimum(&records[..1], OptimumBy::Distance).is_none());
    }

    #[test]
    fn the_pitch_is_the_smallest_gap() {
        assert_eq!(pitch(&[20.0, 21.0, 21.0, 23.0]), 1.0);
        assert_eq!(pitch(&[5.0, 5.5, 7.0]), 0.5);
        assert_eq!(pitch(&[5.0]), 1.0);
    }
}
