//! One design of a sweep as computed: a row of `sweep.csv`.

use serde::Serialize;

use crate::fin::FinResult;

/// How a design's computation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DesignStatus {
    /// Computed (the states say whether the design is fully multistable).
    Ok,
    /// A solve failed or a state is missing; `reason` says which.
    Failed,
    /// The design is not a valid fin (domes that do not fit, ...); `reason` says why.
    Invalid,
}

impl DesignStatus {
    fn as_str(self) -> &'static str {
        match self {
            DesignStatus::Ok => "ok",
            DesignStatus::Failed => "failed",
            DesignStatus::Invalid => "invalid",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "ok" => DesignStatus::Ok,
            "failed" => DesignStatus::Failed,
            "invalid" => DesignStatus::Invalid,
            _ => return None,
        })
    }
}

/// The result of one design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignRecord {
    /// The swept fields' values, in the order of the sweep's parameters.
    pub values: Vec<f64>,
    pub status: DesignStatus,
    /// Every dome of the bistable rows inverted by the all-active actuation and still
    /// inverted after venting, no other dome inverted, the state stable (with
    /// `--all-states`: every activation subset as intended and stable).
    pub fully_multistable: bool,
    pub domes: usize,
    /// Bistable domes that the all-active actuation left (or vented back) uninverted.
    pub not_inverted: Vec<usize>,
    /// Domes of other rows that the all-active actuation inverted as well.
    pub dragged_over: Vec<usize>,
    /// With `all_states`: the activation subsets (1-based rows) that did not leave exactly
    /// their rows' domes inverted and stable.
    pub subsets_not_as_intended: Vec<Vec<usize>>,
    /// `F = ((0.3 RS - P2) + (0.15 RS - P1)) / RS` and `(|0.3 RS - P2| + |0.15 RS - P1|) / RS`.
    #[serde(rename = "F")]
    pub f_literal: Option<f64>,
    #[serde(rename = "F_distance")]
    pub f_distance: Option<f64>,
    pub p1_mm: Option<f64>,
    pub p2_mm: Option<f64>,
    pub tip_mm: Option<f64>,
    #[serde(rename = "strain_energy_mJ")]
    pub strain_energy_mj: Option<f64>,
    pub dofs: usize,
    pub wall_s: f64,
    /// Why a design failed or is invalid; empty otherwise.
    pub reason: String,
}

/// Columns after the swept fields' own.
pub const RECORD_COLUMNS: [&str; 15] = [
    "status",
    "fully_multistable",
    "domes",
    "not_inverted",
    "dragged_over",
    "subsets_not_as_intended",
    "F",
    "F_distance",
    "p1_mm",
    "p2_mm",
    "tip_mm",
    "strain_energy_mJ",
    "dofs",
    "wall_s",
    "reason",
];

/// `[3, 11]` → `3 11`.
fn spaced(list: &[usize]) -> String {
    let items: Vec<String> = list.iter().map(|d| d.to_string()).collect();
    items.join(" ")
}

/// `3 11` → `[3, 11]`.
fn unspaced(text: &str) -> Result<Vec<usize>, String> {
    text.split_whitespace()
        .map(|s| s.parse().map_err(|_| format!("`{s}` is not a count")))
        .collect()
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), manta_output::format_f64)
}

fn optional(s: &str) -> Result<Option<f64>, String> {
    if s.is_empty() {
        return Ok(None);
    }
    s.parse()
        .map(Some)
        .map_err(|_| format!("`{s}` is not a number"))
}

impl DesignRecord {
    /// A design that was not computed (invalid, or a failure before any state).
    pub fn unsolved(values: &[f64], status: DesignStatus, reason: String, wall_s: f64) -> Self {
        DesignRecord {
            values: values.to_vec(),
            status,
            fully_multistable: false,
            domes: 0,
            not_inverted: vec![],
            dragged_over: vec![],
            subsets_not_as_intended: vec![],
            f_literal: None,
            f_distance: None,
            p1_mm: None,
            p2_mm: None,
            tip_mm: None,
            strain_energy_mj: None,
            dofs: 0,
            wall_s,
            reason,
        }
    }

    /// The record of a fin study over the all-active subset (and, with `all_states`, every
    /// other subset).
    pub fn of(values: &[f64], fin: &FinResult, all_states: bool) -> Self {
        let all = fin.design.bistable_rows;
        let top = fin
            .states
            .iter()
            .find(|s| s.active_rows.len() == all && all > 0);
        let failures: Vec<String> = fin
            .states
            .iter()
            .flat_map(|s| {
                s.failures
                    .iter()
                    .map(move |f| format!("rows {:?}: {f}", s.active_rows))
            })
            .collect();
        let top_multistable = top.is_some_and(|s| s.as_intended && s.stable);
        let mut r = DesignRecord {
            values: values.to_vec(),
            status: if failures.is_empty() {
                DesignStatus::Ok
            } else {
                DesignStatus::Failed
            },
            fully_multistable: if all_states {
                fin.fully_multistable && top_multistable
            } else {
                top_multistable
            },
            domes: fin.domes.len(),
            not_inverted: top.map_or(vec![], |s| s.not_inverted.clone()),
            dragged_over: top.map_or(vec![], |s| s.dragged_over.clone()),
            subsets_not_as_intended: fin
                .states
                .iter()
                .filter(|s| all_states && !(s.as_intended && s.stable))
                .map(|s| s.active_rows.clone())
                .collect(),
            f_literal: fin.f_literal,
            f_distance: fin.f_distance,
            p1_mm: top.map(|s| s.p1_mm),
            p2_mm: top.map(|s| s.p2_mm),
            tip_mm: top.map(|s| s.tip_mm),
            strain_energy_mj: top.map(|s| s.strain_energy_mj),
            dofs: fin.dofs,
            wall_s: fin.wall_s,
            reason: failures.join("; "),
        };
        if top.is_none() {
            r.status = DesignStatus::Failed;
            r.reason = "the design has no bistable row to activate".into();
        }
        r
    }

    /// The row of `sweep.csv` (the swept values first).
    pub fn to_row(&self) -> Vec<String> {
        let mut row: Vec<String> = self
            .values
            .iter()
            .map(|&v| manta_output::format_f64(v))
            .collect();
        row.extend([
            self.status.as_str().to_string(),
            self.fully_multistable.to_string(),
            self.domes.to_string(),
            spaced(&self.not_inverted),
            spaced(&self.dragged_over),
            self.subsets_not_as_intended
                .iter()
                .map(|rows| spaced(rows))
                .collect::<Vec<_>>()
                .join(";"),
            cell(self.f_literal),
            cell(self.f_distance),
            cell(self.p1_mm),
            cell(self.p2_mm),
            cell(self.tip_mm),
            cell(self.strain_energy_mj),
            self.dofs.to_string(),
            manta_output::format_f64(self.wall_s),
            // one line per row, so that a row cut off by a kill is always a partial last line
            self.reason.replace(['\n', '\r'], " "),
        ]);
        row
    }

    /// Reads a row written by [`DesignRecord::to_row`] for a sweep of `params` fields.
    pub fn from_row(row: &[String], params: usize) -> Result<Self, String> {
        if row.len() != params + RECORD_COLUMNS.len() {
            return Err(format!(
                "{} fields, expected {}",
                row.len(),
                params + RECORD_COLUMNS.len()
            ));
        }
        let number = |s: &str| optional(s)?.ok_or_else(|| "an empty number".to_string());
        let values = row[..params]
            .iter()
            .map(|s| number(s))
            .collect::<Result<Vec<f64>, String>>()?;
        let f = &row[params..];
        let whole = |s: &str| {
            s.parse::<usize>()
                .map_err(|_| format!("`{s}` is not a count"))
        };
        Ok(DesignRecord {
            values,
            status: DesignStatus::parse(&f[0]).ok_or_else(|| format!("status `{}`", f[0]))?,
            fully_multistable: f[1] == "true",
            domes: whole(&f[2])?,
            not_inverted: unspaced(&f[3])?,
            dragged_over: unspaced(&f[4])?,
            subsets_not_as_intended: match f[5].as_str() {
                "" => vec![],
                text => text.split(';').map(unspaced).collect::<Result<_, _>>()?,
            },
            f_literal: optional(&f[6])?,
            f_distance: optional(&f[7])?,
            p1_mm: optional(&f[8])?,
            p2_mm: optional(&f[9])?,
            tip_mm: optional(&f[10])?,
            strain_energy_mj: optional(&f[11])?,
            dofs: whole(&f[12])?,
            wall_s: number(&f[13])?,
            reason: f[14].clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_reads_back_from_its_row() {
        let r = DesignRecord {
            values: vec![22.0, 5.5],
            status: DesignStatus::Ok,
            fully_multistable: true,
            domes: 16,
            not_inverted: vec![3, 11],
            dragged_over: vec![17],
            subsets_not_as_intended: vec![vec![1], vec![1, 3]],
            f_literal: Some(-0.125),
            f_distance: Some(0.3),
            p1_mm: Some(13.39),
            p2_mm: Some(2.46),
            tip_mm: Some(2.46),
            strain_energy_mj: Some(271.9),
            dofs: 18735,
            wall_s: 12.5,
            reason: String::new(),
        };
        assert_eq!(DesignRecord::from_row(&r.to_row(), 2).unwrap(), r);
        let bad = DesignRecord::unsolved(&[20.0, 7.0], DesignStatus::Invalid, "x, y".into(), 0.0);
        assert_eq!(DesignRecord::from_row(&bad.to_row(), 2).unwrap(), bad);
        // a reason over several lines is written on one
        let multi = DesignRecord::unsolved(&[1.0, 2.0], DesignStatus::Failed, "a\nb".into(), 0.0);
        assert_eq!(
            DesignRecord::from_row(&multi.to_row(), 2).unwrap().reason,
            "a b"
        );
        assert!(DesignRecord::from_row(&r.to_row(), 1).is_err());
    }
}
