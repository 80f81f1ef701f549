//! Fig. 2b(ii): the five-dome bistable (6.5 mm) and metastable (3.2 mm) rows, inflated, held
//! and vented: the row's class, tip displacement and strain energy after venting.

use std::path::Path;
use std::time::Instant;

use super::section::{Comparison, Section, Verdict};
use crate::row::{self, write_row, RowClass, RowDesign, RowOptions, RowResult};
use crate::StudyError;

/// The paper's rows: dome height and the class its caption gives.
const ROWS: [(f64, RowClass); 2] = [(6.5, RowClass::Bistable), (3.2, RowClass::Metastable)];

/// Runs both rows at `mesh_size` into `dir` (one directory per row).
pub fn run(dir: &Path, mesh_size: f64) -> Result<Section, StudyError> {
    let start = Instant::now();
    let mut comparisons = Vec::new();
    let mut plots = Vec::new();
    for (height, paper) in ROWS {
        let design = RowDesign {
            heights: vec![height; 5],
            mesh_size,
            ..RowDesign::default()
        };
        let r = row::run(&design, &RowOptions::default())?;
        let name = format!("row_h{height}");
        write_row(&r, &dir.join(&name))?;
        plots.push(format!("rows/{name}/states_side.png"));
        comparisons.extend(lines(height, paper, &r));
    }
    Ok(Section {
        name: String::new(),
        figure: "Fig. 2b(ii)".into(),
        title: "Bistable and metastable rows of five domes".into(),
        setup: format!(
            "five 22 mm cells in a line, root edge clamped, other edges free, chambers \
             Rc = R + 1.5, hc = h + 1 on one inlet, inflated under volume control through \
             every inversion, held 10 % above the last, vented; mesh {mesh_size} mm"
        ),
        comparisons,
        plots,
        wall_s: start.elapsed().as_secs_f64(),
        key: serde_json::Value::Null,
    })
}

fn lines(height: f64, paper: RowClass, r: &RowResult) -> Vec<Comparison> {
    let top = r.states.last();
    let inverted = top.map_or(0, |s| s.inverted.iter().filter(|&&i| i).count());
    let class = Comparison::new(
        &format!("class of the {height} mm row"),
        paper.as_str(),
        format!(
            "{}; {inverted} of 5 domes inverted after venting",
            r.classification.as_str()
        ),
        Verdict::of(r.classification == paper),
        if r.classification == paper {
            ""
        } else {
            "the row's boundary (root clamped, long edges free) and the chambers differ from a \
             clamped cell; see the row's pressure path in its directory"
        },
    );
    let tip = Comparison::new(
        &format!("tip displacement of the {height} mm row after venting"),
        if paper == RowClass::Bistable {
            "curved (tip moved; plot only)"
        } else {
            "flat (returns; plot only)"
        },
        top.map_or("-".into(), |s| {
            format!(
                "{:.2} mm, curvature {:.5} 1/mm",
                s.tip_displacement_mm, s.curvature_per_mm
            )
        }),
        Verdict::Reported,
        "",
    );
    let energy = Comparison::new(
        &format!("strain energy kept by the {height} mm row"),
        if paper == RowClass::Bistable {
            "retained (plot only)"
        } else {
            "released (plot only)"
        },
        top.map_or("-".into(), |s| format!("{:.3} mJ", s.strain_energy_mj)),
        Verdict::Reported,
        "",
    );
    vec![class, tip, energy]
}
