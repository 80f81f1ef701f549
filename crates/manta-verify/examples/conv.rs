fn main() {
    let which: u32 = std::env::args().nth(1).unwrap().parse().unwrap();
    for h in std::env::args().skip(2).map(|s| s.parse::<f64>().unwrap()) {
        let t = std::time::Instant::now();
        let (w, label) = match which {
            1 => manta_verify::problems::scordelis_lo::deflection(h).unwrap(),
            2 => manta_verify::problems::pinched_cylinder::deflection(h, 0.1).unwrap(),
            _ => manta_verify::problems::hemisphere::deflection(h).unwrap(),
        };
        println!(
            "h={h} w={w:.6e} [{label}] {:.2}s",
            t.elapsed().as_secs_f64()
        );
    }
}
