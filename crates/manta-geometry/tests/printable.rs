//! The printable solid of a design: closed, outward-oriented shells whose volume is the
//! thickness times the mid-surface area (within 1 %), for a unit cell with its chamber and a
//! row of three cells.

use manta_geometry::{
    enclosed_volume, mesh_design, open_edges, part_area, printable_shells, DomeSpec, SheetDesign,
    Sizing,
};

fn check(design: &SheetDesign) {
    let mesh = mesh_design(design, &Sizing::default_for(design)).unwrap();
    let t = design.thickness;
    let shells = printable_shells(&mesh, t).unwrap();
    assert_eq!(
        shells.len(),
        1 + design.domes.len(),
        "sheet and one shell per chamber"
    );
    let mut total = 0.0;
    let mut expected = 0.0;
    for (p, shell) in shells.iter().enumerate() {
        assert_eq!(open_edges(shell), 0, "shell {p} is not closed");
        let v = enclosed_volume(shell);
        let a = part_area(&mesh, p) * t;
        let rel = (v - a).abs() / a;
        println!(
            "shell {p}: {} triangles, volume {v:.3} mm^3, area x t {a:.3}, {rel:.2e}",
            shell.len()
        );
        // outward orientation: a positive enclosed volume; thickness x area within 1 %
        assert!(v > 0.0 && rel < 0.01, "shell {p}: volume {v}, area x t {a}");
        total += v;
        expected += a;
    }
    assert!((total - expected).abs() / expected < 0.01);
}

#[test]
fn a_unit_cell_with_its_chamber_is_closed_shells_of_its_volume() {
    check(&SheetDesign::unit_cell(22.0, DomeSpec::paper(6.5)));
}

#[test]
fn a_row_of_three_cells_is_closed_shells_of_its_volume() {
    check(&SheetDesign::row(
        3,
        22.0,
        &[DomeSpec::paper(6.5), DomeSpec::paper(3.2)],
    ));
}
