fn main() {
    let fid = if std::env::args().nth(1).as_deref() == Some("full") {
        manta_verify::Fidelity::Converged
    } else {
        manta_verify::Fidelity::Test
    };
    for p in std::env::args().skip(2).map(|s| s.parse::<u32>().unwrap()) {
        let t = std::time::Instant::now();
        match manta_verify::run(p, fid) {
            Ok(recs) => {
                for r in recs {
                    println!(
                        "{:28} {:40} ref {:>10.5} got {:>10.5} err {:7.4} tol {:.3} {} [{}] {:.2}s",
                        r.problem,
                        r.quantity,
                        r.reference,
                        r.computed,
                        r.rel_error,
                        r.tolerance,
                        if r.passed { "PASS" } else { "FAIL" },
                        r.mesh,
                        r.wall_s
                    )
                }
            }
            Err(e) => println!(
                "problem {p}: ERROR {e} after {:.1}s",
                t.elapsed().as_secs_f64()
            ),
        }
    }
}
