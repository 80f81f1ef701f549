//! The row study on a coarse mesh: a one-cell 6.5 mm row (root clamped, other edges free)
//! inverts under pressure and stays inverted and curved after venting; bad designs are refused
//! with the field named.

use manta_studies::row::{run, RowClass, RowDesign, RowOptions};

fn one_cell(height: f64) -> RowDesign {
    RowDesign {
        heights: vec![height],
        mesh_size: 1.6,
        ..RowDesign::default()
    }
}

#[test]
fn a_tall_dome_row_locks_curved_after_venting() {
    let r = run(&one_cell(6.5), &RowOptions::default()).unwrap();
    let (dome, p) = r.inversion_pressures[0];
    println!(
        "inversion {p:.2} kPa; states {:?}; {} factorisations",
        r.states
            .iter()
            .map(|s| (
                s.inverted.clone(),
                s.tip_displacement_mm,
                s.curvature_per_mm,
                s.strain_energy_mj,
                s.stable
            ))
            .collect::<Vec<_>>(),
        r.factorizations
    );
    assert_eq!(dome, 0);
    assert_eq!(r.inversion_pressures.len(), 1);
    // measured at mesh 1.6: 81.2 kPa (the clamped-edge 1 x 1 sheet: 79.4 kPa); after venting
    // tip 7.15 mm, curvature 0.0231 /mm, 45.0 mJ, certified stable
    assert!((70.0..95.0).contains(&p), "{p}");
    assert_eq!(r.classification, RowClass::Bistable);
    let last = r.states.last().unwrap();
    assert_eq!(last.inverted, vec![true]);
    assert!(last.stable, "{} negative pivots", last.negative_pivots);
    // an inverted dome pulls its sheet into a curve: the tip leaves the plane of the root by
    // a measurable amount, and the curvature has the sign of the tip's side
    let tip = last.tip_displacement_mm.abs();
    assert!((4.0..12.0).contains(&tip), "{tip}");
    let curvature = last.curvature_per_mm.abs();
    assert!((0.01..0.05).contains(&curvature), "{curvature}");
    assert_eq!(
        last.curvature_per_mm.signum(),
        last.tip_displacement_mm.signum()
    );
    assert!(last.strain_energy_mj > 0.0);
}

#[test]
fn bad_row_designs_name_the_field() {
    let cases: [(RowDesign, &str); 4] = [
        (
            RowDesign {
                heights: vec![],
                ..RowDesign::default()
            },
            "heights",
        ),
        (
            RowDesign {
                inlets: vec![0, 1],
                ..RowDesign::default()
            },
            "inlets",
        ),
        (
            RowDesign {
                mesh_size: -1.0,
                ..RowDesign::default()
            },
            "mesh-size",
        ),
        (
            RowDesign {
                density: f64::NAN,
                ..RowDesign::default()
            },
            "density",
        ),
    ];
    for (design, field) in cases {
        let message = design.validate().unwrap_err().to_string();
        assert!(message.contains(field), "{field}: {message}");
    }
    let too_tall = RowDesign {
        heights: vec![6.5, 40.0],
        ..RowDesign::default()
    };
    assert!(too_tall.validate().is_err());
}
