//! `manta`: design, simulate and verify multistable soft robots made of pneumatic domes.

mod bench;
mod verify;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "manta",
    version,
    about = "Multistable soft-robot simulator: pneumatic bistable domes, rows, fins"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the published verification problems (shared/BENCHMARKS.md 1-10) and print a table.
    Verify(verify::VerifyArgs),
    /// Time assembly, numeric factorisation and one Newton iteration at several model sizes.
    Bench(BenchArgs),
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Target numbers of degrees of freedom.
    #[arg(long, value_delimiter = ',', default_values_t = bench::DEFAULT_TARGETS)]
    dofs: Vec<usize>,
    /// Repeats per measurement (the median is reported).
    #[arg(long, default_value_t = bench::DEFAULT_REPEATS)]
    repeats: usize,
    /// Print a JSON array instead of the table.
    #[arg(long)]
    json: bool,
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Verify(args) => verify::run(&args),
        Command::Bench(args) => {
            if args.repeats == 0 || args.dofs.iter().any(|&d| d < 300) {
                Err(anyhow::anyhow!(
                    "invalid bench arguments: --repeats must be >= 1 and every --dofs value >= 300"
                ))
            } else {
                bench::run(&args.dofs, args.repeats, args.json).map(|_| 0)
            }
        }
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(2);
        }
    }
}
