//! Fig. 2b(i): the three unit cells (h = 6.5, 3.2, 1.7 mm) indented at the apex, their
//! force–displacement curves and classes.

use std::path::Path;
use std::time::Instant;

use manta_output::{LinePlot, Series, SeriesStyle};

use super::section::{Comparison, Section, Verdict};
use crate::dome::indentation::{self, IndentationOptions};
use crate::dome::report::{write_indentation, write_summary, DomeSummary};
use crate::dome::DomeCell;
use crate::sheet_report::write_plot_pair;
use crate::StudyError;

/// The paper's cells and their classes (its Fig. 2b(i) caption).
const CELLS: [(f64, &str); 3] = [(6.5, "bistable"), (3.2, "metastable"), (1.7, "monostable")];

/// Runs the three cells at `mesh_size` into `dir` (one directory per cell).
pub fn run(dir: &Path, mesh_size: f64) -> Result<Section, StudyError> {
    let start = Instant::now();
    let mut comparisons = Vec::new();
    let mut plot = LinePlot {
        title: "unit cells: apex force against indentation (paper Fig. 2b(i))".into(),
        x_label: "apex displacement [mm]".into(),
        y_label: "indenter force [N]".into(),
        ..LinePlot::default()
    };
    for (height, paper_class) in CELLS {
        let cell = DomeCell {
            height,
            mesh_size,
            ..DomeCell::default()
        };
        let result = indentation::run(&cell, &IndentationOptions::default())?;
        let summary = DomeSummary::from_indentation(&result, &cell);
        let cell_dir = dir.join(format!("cell_h{height}"));
        write_indentation(&result, &cell, &cell_dir)?;
        write_summary(&summary, &cell_dir)?;
        plot.series.push(Series {
            label: format!("h = {height} mm: {}", summary.classification),
            points: result
                .curve
                .iter()
                .map(|p| (p.displacement_mm, p.force_n))
                .collect(),
            style: SeriesStyle::Solid,
        });
        comparisons.push(class_line(height, paper_class, &summary));
    }
    let mut files = Vec::new();
    write_plot_pair(dir, "cells_force", &plot, &mut files)?;
    Ok(Section {
        name: String::new(),
        figure: "Fig. 2b(i)".into(),
        title: "Unit cells: force–displacement and class".into(),
        setup: format!(
            "paper cell (UC 22, R 8, t 0.75 mm, TPU E 26 MPa, nu 0.45), clamped cell edges, \
             1 mm apex patch pushed to 2.2 h; mesh {mesh_size} mm"
        ),
        comparisons,
        plots: vec!["cells/cells_force.png".into()],
        wall_s: start.elapsed().as_secs_f64(),
        key: serde_json::Value::Null,
    })
}

fn class_line(height: f64, paper: &str, s: &DomeSummary) -> Comparison {
    let manta = format!(
        "{}; inverted state {}; peak {} N",
        s.classification,
        if s.inverted_state_stable {
            "stable"
        } else {
            "not stable"
        },
        s.peak_force_n.map_or("-".into(), |f| format!("{f:.3}"))
    );
    let note = if s.classification == paper {
        ""
    } else if paper == "metastable" && s.classification == "bistable" {
        "manta's cell has its four edges clamped (the paper does not state its cell's \
         supports); the 3.2 mm row of Fig. 2b(ii), whose long edges are free, is below"
    } else if paper == "monostable"
        && s.classification == "metastable"
        && s.zero_crossings_mm.is_empty()
    {
        "a definition: manta's curve has a force maximum and falls without reaching zero \
         (a snap under force control, no second zero-force state); manta calls a force \
         maximum without a stable inverted state metastable, a curve that stays positive \
         may be what the paper calls monostable"
    } else {
        "see the cell's curve: the class follows the zero crossings and the inverted state's \
         certificate"
    };
    Comparison::new(
        &format!("class of the h = {height} mm cell"),
        paper,
        manta,
        Verdict::of(s.classification == paper),
        note,
    )
}
