//! Mesh convergence of the dome cell study: the curve features and the inversion pressure on a
//! sequence of dome element sizes, and their relative change from one mesh to the next.
//!
//! For a quantity `q_k` on mesh `k` (sizes decreasing) the change reported is
//! `(q_k - q_{k-1}) / |q_{k-1}|`; a study is called converged in `q` when the change over the
//! last two meshes is below the tolerance (1 % by default, the goal of the dome issue).

use serde::{Deserialize, Serialize};

use super::report::DomeSummary;
use super::DomeCell;

/// Default convergence tolerance on the relative change over the last two meshes.
pub const DEFAULT_TOLERANCE: f64 = 0.01;

/// One mesh of a convergence study (one row of `convergence.csv`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceRow {
    pub mesh_size_mm: f64,
    pub nodes: usize,
    pub dofs: usize,
    pub classification: String,
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: Option<f64>,
    pub peak_displacement_mm: Option<f64>,
    #[serde(rename = "min_force_N")]
    pub min_force_n: Option<f64>,
    /// Zero-force crossings in path order (the barrier state, then the inverted state).
    pub zero_crossings_mm: Vec<f64>,
    #[serde(rename = "inversion_pressure_kPa")]
    pub inversion_pressure_kpa: Option<f64>,
    pub vented_final_state: Option<String>,
    pub newton_iterations: usize,
    pub wall_s: Option<f64>,
}

impl ConvergenceRow {
    /// The row of one finished dome study on mesh size `mesh_size_mm`.
    pub fn from_summary(mesh_size_mm: f64, s: &DomeSummary) -> Self {
        ConvergenceRow {
            mesh_size_mm,
            nodes: s.nodes,
            dofs: s.dofs,
            classification: s.classification.clone(),
            peak_force_n: s.peak_force_n,
            peak_displacement_mm: s.peak_displacement_mm,
            min_force_n: s.min_force_n,
            zero_crossings_mm: s.zero_crossings_mm.clone(),
            inversion_pressure_kpa: s.pneumatic.as_ref().and_then(|p| p.inversion_pressure_kpa),
            vented_final_state: s
                .pneumatic
                .as_ref()
                .and_then(|p| p.vented_final_state.clone()),
            newton_iterations: s.newton_iterations,
            wall_s: s.wall_s,
        }
    }

    /// The named quantities compared between meshes (`None` where a mesh lacks it).
    pub fn quantities(&self) -> Vec<(String, Option<f64>)> {
        let mut q = vec![
            ("peak_force_N".to_string(), self.peak_force_n),
            (
                "peak_displacement_mm".to_string(),
                self.peak_displacement_mm,
            ),
            ("min_force_N".to_string(), self.min_force_n),
        ];
        for (k, z) in self.zero_crossings_mm.iter().enumerate() {
            q.push((format!("zero_crossing_{}_mm", k + 1), Some(*z)));
        }
        q.push((
            "inversion_pressure_kPa".to_string(),
            self.inversion_pressure_kpa,
        ));
        q
    }
}

/// Relative change of one quantity over the last two meshes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QuantityChange {
    pub quantity: String,
    /// Values on every mesh, coarsest first.
    pub values: Vec<Option<f64>>,
    /// `(q_k - q_{k-1}) / |q_{k-1}|` for k = 1.. (None where either value is missing).
    pub changes: Vec<Option<f64>>,
    /// The change over the last two meshes is below the tolerance.
    pub converged: Option<bool>,
}

fn relative_change(previous: Option<f64>, next: Option<f64>) -> Option<f64> {
    match (previous, next) {
        (Some(a), Some(b)) if a.abs() > 0.0 => Some((b - a) / a.abs()),
        _ => None,
    }
}

/// Changes of every quantity that some mesh has, rows ordered from the coarsest mesh.
pub fn quantity_changes(rows: &[ConvergenceRow], tolerance: f64) -> Vec<QuantityChange> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for (name, v) in r.quantities() {
            if v.is_some() && !names.contains(&name) {
                names.push(name);
            }
        }
    }
    names
        .into_iter()
        .map(|name| {
            let values: Vec<Option<f64>> = rows
                .iter()
                .map(|r| {
                    r.quantities()
                        .into_iter()
                        .find(|(n, _)| *n == name)
                        .and_then(|(_, v)| v)
                })
                .collect();
            let changes: Vec<Option<f64>> = values
                .windows(2)
                .map(|w| relative_change(w[0], w[1]))
                .collect();
            let converged = changes
                .last()
                .copied()
                .flatten()
                .map(|c| c.abs() < tolerance);
            QuantityChange {
                quantity: name,
                values,
                changes,
                converged,
            }
        })
        .collect()
}

/// Mesh sizes checked for a study: finite, positive, strictly decreasing (coarse to fine),
/// at least two.
pub fn validate_mesh_sizes(sizes: &[f64]) -> Result<(), String> {
    if sizes.len() < 2 {
        return Err(format!(
            "invalid meshes = {sizes:?}: expected at least two element sizes (mm), coarse to fine"
        ));
    }
    for (k, &m) in sizes.iter().enumerate() {
        if !(m.is_finite() && m > 0.0) {
            return Err(format!(
                "invalid meshes[{k}] = {m}: expected a finite element size > 0 mm"
            ));
        }
        if k > 0 && m >= sizes[k - 1] {
            return Err(format!(
                "invalid meshes[{k}] = {m}: expected sizes decreasing from coarse to fine (after {})",
                sizes[k - 1]
            ));
        }
    }
    Ok(())
}

/// A key naming every cell parameter except the mesh size (and whether the pneumatic test
/// ran), so that resumed rows are known to belong to the same study.
pub fn study_key(cell: &DomeCell, pneumatic: bool) -> String {
    format!(
        "h={} t={} R={} UC={} E={} nu={} {:?} {:?} patch={} rho={} pneumatic={}",
        cell.height,
        cell.thickness,
        cell.radius,
        cell.cell,
        cell.youngs,
        cell.poisson,
        cell.material,
        cell.edge,
        cell.patch_radius,
        cell.density,
        pneumatic
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(m: f64, peak: f64, crossings: Vec<f64>, p: Option<f64>) -> ConvergenceRow {
        ConvergenceRow {
            mesh_size_mm: m,
            nodes: 0,
            dofs: 0,
            classification: "bistable".into(),
            peak_force_n: Some(peak),
            peak_displacement_mm: Some(1.0),
            min_force_n: Some(-1.0),
            zero_crossings_mm: crossings,
            inversion_pressure_kpa: p,
            vented_final_state: None,
            newton_iterations: 0,
            wall_s: None,
        }
    }

    #[test]
    fn changes_are_relative_to_the_coarser_mesh_and_judged_on_the_last_pair() {
        let rows = vec![
            row(1.2, 2.0, vec![5.0, 6.0], Some(30.0)),
            row(0.8, 2.2, vec![5.0, 6.03], None),
            row(0.56, 2.21, vec![5.1], Some(31.0)),
        ];
        let c = quantity_changes(&rows, 0.01);
        let get = |n: &str| c.iter().find(|q| q.quantity == n).unwrap().clone();
        let peak = get("peak_force_N");
        assert!((peak.changes[0].unwrap() - 0.1).abs() < 1e-12);
        assert!((peak.changes[1].unwrap() - 0.01 / 2.2).abs() < 1e-12);
        assert_eq!(peak.converged, Some(true));
        let z2 = get("zero_crossing_2_mm");
        assert!((z2.changes[0].unwrap() - 0.005).abs() < 1e-12);
        // the finest mesh lost the second crossing: no verdict
        assert_eq!(z2.changes[1], None);
        assert_eq!(z2.converged, None);
        let z1 = get("zero_crossing_1_mm");
        assert_eq!(z1.converged, Some(false));
        let p = get("inversion_pressure_kPa");
        assert_eq!(p.changes, vec![None, None]);
    }

    #[test]
    fn mesh_sizes_must_decrease() {
        assert!(validate_mesh_sizes(&[1.2, 0.8]).is_ok());
        let e = validate_mesh_sizes(&[0.8, 1.2]).unwrap_err();
        assert!(e.contains("meshes[1] = 1.2"), "{e}");
        assert!(validate_mesh_sizes(&[0.8]).is_err());
        let e = validate_mesh_sizes(&[1.0, f64::NAN]).unwrap_err();
        assert!(e.contains("meshes[1] = NaN"), "{e}");
    }
}
