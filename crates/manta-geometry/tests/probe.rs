use manta_geometry::*;

#[test]
fn probe_splits() {
    let mut fails = 0;
    for h in [1.7, 3.2, 6.5] {
        for rim in [0.2, 0.35, 0.5, 0.8, 1.2] {
            for dome in [0.5, 1.0, 2.0] {
                for base in [0.5, 2.0, 5.0] {
                    let d = SheetDesign::row(2, 22.0, &[DomeSpec::paper(h)]);
                    let s = Sizing { base, dome, rim, refinement: 1.0, max_nodes: 1_000_000 };
                    match mesh_design(&d, &s) {
                        Ok(m) => { if m.min_angle_deg < 25.0 { println!("h={h} rim={rim} dome={dome} base={base}: min {:.2}", m.min_angle_deg); } }
                        Err(e) => { fails += 1; println!("h={h} rim={rim} dome={dome} base={base}: {e}"); }
                    }
                }
            }
        }
    }
    println!("fails {fails}");
}
