//! Files of the row study: `row.csv` (the pressure path), `states.csv` (the stable states),
//! PNG/SVG plots (pressure against volume and tip displacement, side views of the states,
//! strain energy per state), ParaView series (`actuation.pvd`, `states.pvd`) and
//! `summary.json`.

use std::path::{Path, PathBuf};

use manta_output::{write_json_pretty, LinePlot, Series, SeriesStyle, Table};
use serde::Serialize;

use super::study::{RowClass, RowResult, RowState};
use crate::protocols::inflation::{PressurePoint, SnapModel};
use crate::sheet_report::{write_plot_pair as plot, write_states_pvd, StateFrame};
use crate::StudyError;

/// The JSON summary.
#[derive(Serialize)]
pub struct RowSummary<'a> {
    pub heights_mm: &'a [f64],
    #[serde(rename = "inversion_pressures_kPa")]
    pub inversion_pressures_kpa: Vec<f64>,
    /// Dome of each inversion pressure (same order).
    pub inversion_domes: Vec<usize>,
    pub states: &'a [RowState],
    pub classification: RowClass,
    pub all_inverted_under_pressure: bool,
    pub rise_end: &'a str,
    pub notes: &'a [String],
    pub failures: &'a [String],
    pub nodes: usize,
    pub dofs: usize,
    pub factorizations: u64,
    pub mesh_size_mm: f64,
    /// How the snaps under pressure control landed.
    pub snap: SnapModel,
    pub wall_s: f64,
}

impl<'a> RowSummary<'a> {
    pub fn of(r: &'a RowResult) -> Self {
        RowSummary {
            heights_mm: &r.design.heights,
            inversion_pressures_kpa: r.inversion_pressures.iter().map(|p| p.1).collect(),
            inversion_domes: r.inversion_pressures.iter().map(|p| p.0).collect(),
            states: &r.states,
            classification: r.classification,
            all_inverted_under_pressure: r.inflation.all_inverted,
            rise_end: &r.inflation.rise_end,
            notes: &r.inflation.notes,
            failures: &r.inflation.failures,
            nodes: r.sheet.model.num_nodes(),
            dofs: r.dofs,
            factorizations: r.factorizations,
            mesh_size_mm: r.design.mesh_size,
            snap: r.inflation.snap,
            wall_s: r.wall_s,
        }
    }
}

/// Total volume of the actuated chambers (mm^3) at a point.
fn volume(r: &RowResult, p: &PressurePoint) -> f64 {
    let states = r.sheet.model.cavity_states(&p.u, p.pressure_kpa);
    r.inflation
        .actuated
        .iter()
        .filter_map(|&d| r.sheet.dome_cavity[d])
        .map(|c| states[c].volume)
        .sum()
}

fn path_table(r: &RowResult) -> Result<Table, StudyError> {
    let n = r.design.heights.len();
    let mut columns = vec![
        "phase".to_string(),
        "pressure_kPa".into(),
        "volume_mm3".into(),
        "tip_displacement_mm".into(),
        "jump".into(),
    ];
    columns.extend((0..n).map(|d| format!("apex_height_dome{}_mm", d + 1)));
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut table = Table::new(&names);
    let vent = r.inflation.vented.as_ref().map_or(&[][..], |v| &v.path[..]);
    for (phase, points) in [(0.0, &r.inflation.rise[..]), (1.0, vent)] {
        for p in points {
            let mut row = vec![
                phase,
                p.pressure_kpa,
                volume(r, p),
                r.frame.tip_displacement(&p.u),
                f64::from(u8::from(p.jump)),
            ];
            row.extend(&p.dome_heights_mm);
            table.push(row)?;
        }
    }
    Ok(table)
}

fn states_table(r: &RowResult) -> Result<Table, StudyError> {
    let n = r.design.heights.len();
    let mut columns = vec![
        "state".to_string(),
        "from_pressure_kPa".into(),
        "tip_displacement_mm".into(),
        "curvature_per_mm".into(),
        "strain_energy_mJ".into(),
        "stable".into(),
        "negative_pivots".into(),
    ];
    columns.extend((0..n).map(|d| format!("inverted_dome{}", d + 1)));
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut table = Table::new(&names);
    for (k, s) in r.states.iter().enumerate() {
        let mut row = vec![
            (k + 1) as f64,
            s.from_pressure_kpa,
            s.tip_displacement_mm,
            s.curvature_per_mm,
            s.strain_energy_mj,
            f64::from(u8::from(s.stable)),
            s.negative_pivots as f64,
        ];
        row.extend(s.inverted.iter().map(|&i| f64::from(u8::from(i))));
        table.push(row)?;
    }
    Ok(table)
}

/// Writes every file of the row study into `dir` and returns their paths.
pub fn write_row(r: &RowResult, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let path = path_table(r)?;
    let csv = dir.join("row.csv");
    path.write_csv(&csv)?;
    files.push(csv);
    let csv = dir.join("states.csv");
    states_table(r)?.write_csv(&csv)?;
    files.push(csv);

    let phase = path.column("phase").unwrap_or_default();
    let column = |name: &str| path.column(name).unwrap_or_default();
    let (p, v, tip) = (
        column("pressure_kPa"),
        column("volume_mm3"),
        column("tip_displacement_mm"),
    );
    let series = |x: &[f64], label: &str, which: f64| Series {
        label: label.into(),
        points: (0..p.len())
            .filter(|&k| phase[k] == which)
            .map(|k| (x[k], p[k]))
            .collect(),
        style: SeriesStyle::SolidWithMarkers,
    };
    let pv = LinePlot {
        title: "row actuation: chamber pressure against volume".into(),
        x_label: "actuated chamber volume [mm^3]".into(),
        y_label: "gauge pressure [kPa]".into(),
        series: vec![series(&v, "inflate", 0.0), series(&v, "vent", 1.0)],
        ..LinePlot::default()
    };
    plot(dir, "pressure_volume", &pv, &mut files)?;
    let pt = LinePlot {
        title: "row actuation: chamber pressure against tip displacement".into(),
        x_label: "tip displacement [mm]".into(),
        y_label: "gauge pressure [kPa]".into(),
        series: vec![series(&tip, "inflate", 0.0), series(&tip, "vent", 1.0)],
        ..LinePlot::default()
    };
    plot(dir, "pressure_tip", &pt, &mut files)?;

    let mut side = LinePlot {
        title: "stable states after venting: side view of the long edge y = -UC/2".into(),
        x_label: "x [mm]".into(),
        y_label: "z [mm]".into(),
        ..LinePlot::default()
    };
    let flat = vec![0.0; r.dofs];
    side.series.push(Series {
        label: "as made".into(),
        points: r.frame.edge_profile(&flat),
        style: SeriesStyle::Dashed,
    });
    for (k, s) in r.states.iter().enumerate() {
        side.series.push(Series {
            label: format!("state {} ({})", k + 1, s.vented_from),
            points: r.frame.edge_profile(&s.u),
            style: SeriesStyle::Solid,
        });
    }
    plot(dir, "states_side", &side, &mut files)?;
    let energy = LinePlot {
        title: "strain energy of the stable states".into(),
        x_label: "state".into(),
        y_label: "strain energy [mJ]".into(),
        series: vec![Series {
            label: "strain energy".into(),
            points: r
                .states
                .iter()
                .enumerate()
                .map(|(k, s)| ((k + 1) as f64, s.strain_energy_mj))
                .collect(),
            style: SeriesStyle::Markers,
        }],
        ..LinePlot::default()
    };
    plot(dir, "strain_energy", &energy, &mut files)?;

    let rise: Vec<StateFrame> = r
        .inflation
        .rise
        .iter()
        .map(|p| StateFrame {
            time: p.pressure_kpa,
            u: &p.u,
        })
        .collect();
    files.push(write_states_pvd(&r.sheet, dir, "actuation", &rise, 40)?);
    let states: Vec<StateFrame> = r
        .states
        .iter()
        .enumerate()
        .map(|(k, s)| StateFrame {
            time: (k + 1) as f64,
            u: &s.u,
        })
        .collect();
    if !states.is_empty() {
        files.push(write_states_pvd(
            &r.sheet,
            dir,
            "states",
            &states,
            usize::MAX,
        )?);
    }
    let summary = dir.join("summary.json");
    write_json_pretty(&summary, &RowSummary::of(r))?;
    files.push(summary);
    Ok(files)
}
