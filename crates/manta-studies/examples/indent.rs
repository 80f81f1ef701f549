use manta_studies::dome::{indentation, DomeCell};
fn main() {
    let h: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let ms: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.8);
    let cell = DomeCell {
        height: h,
        mesh_size: ms,
        ..DomeCell::default()
    };
    let r = indentation::run(&cell, &indentation::IndentationOptions::default()).unwrap();
    println!(
        "h={h} nodes {} dofs {} its {} wall {:.2}s term {} class {:?}",
        r.nodes, r.dofs, r.newton_iterations, r.wall_s, r.termination, r.classification
    );
    println!(
        "peak {:?} min {:?} zeros {:?} barrier {:?} inverted {:?}",
        r.features.peak,
        r.features.minimum,
        r.features.zero_crossings,
        r.energy_barrier_mj,
        r.inverted
    );
    if std::env::args().nth(3).is_some() {
        for c in &r.curve {
            println!(
                "{:.4} {:.5} {:.4} {:?}",
                c.displacement_mm, c.force_n, c.energy_mj, c.negative_pivots
            );
        }
    }
}
