//! Scratch driver for the benchmark module: `bench_scratch [--json] [--repeats N] [DOFS...]`.
#[path = "../src/bench.rs"]
mod bench;

fn main() -> anyhow::Result<()> {
    let mut json = false;
    let mut repeats = bench::DEFAULT_REPEATS;
    let mut targets = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--json" => json = true,
            "--repeats" => repeats = args.next().unwrap_or_default().parse()?,
            s => targets.push(s.parse()?),
        }
    }
    if targets.is_empty() {
        targets = bench::DEFAULT_TARGETS.to_vec();
    }
    bench::run(&targets, repeats, json)?;
    Ok(())
}
