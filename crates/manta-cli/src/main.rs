//! `manta`: design, simulate and verify multistable soft robots made of pneumatic domes.

mod actuator;
mod bench;
mod bench_dome;
mod bench_dynamics;
mod bench_sheet;
mod cost;
mod crosscheck;
mod dome;
mod dome_convergence;
mod dome_dynamic;
mod dome_map;
mod export_inp;
mod fin;
mod fin_burst;
mod logger;
mod modes;
mod outdir;
mod progress;
mod pulse;
mod reproduce;
mod robot;
mod row;
mod snap;
mod solve;
mod stl;
mod sweep;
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
    /// Print solver progress on stderr (-v: every path point and solve, -vv: more).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
}

#[derive(Subcommand)]
enum Command {
    /// Run the published verification problems 1-11 (crates/manta-verify) and print a table.
    ///
    /// The problems, their published references and tolerances: the crate doc of manta-verify
    /// (`cargo doc -p manta-verify --open`) and one module per problem in
    /// crates/manta-verify/src/problems/.
    Verify(verify::VerifyArgs),
    /// Time assembly, numeric factorisation and one Newton iteration at several model sizes.
    Bench(BenchArgs),
    /// Indentation test of one dome unit cell: force-displacement curve, classification
    /// (monostable / metastable / bistable), plots, ParaView series and a JSON summary.
    Dome(DomeCommand),
    /// Run a scenario file (TOML, `study = "dome"` with a `[dome]` table); flags override it.
    Run(dome::RunArgs),
    /// Run an ABAQUS/CalculiX input deck (.inp): node_print.csv, VTU/PVD series, JSON summary.
    Solve(solve::SolveArgs),
    /// Write a model manta builds as an ABAQUS/CalculiX deck (S3, S6 or C3D10).
    ExportInp(export_inp::ExportArgs),
    /// Run a model in manta and in CalculiX (ccx) and compare curve features and wall times.
    Crosscheck(crosscheck::CrosscheckArgs),
    /// Lowest natural frequencies of the dome cell about the flat (and inverted) state.
    Modes(modes::ModesArgs),
    /// Row actuator: N dome cells in a line (root clamped), inflated through their
    /// inversions, held and vented; the stable states (tip, curvature, energy) and the class.
    Row(Box<row::RowArgs>),
    /// Combined actuator: a bistable and a metastable row side by side (root clamped); the
    /// set points (flat, curved) and the burst of the metastable row about each, with inertia.
    Actuator(Box<actuator::ActuatorArgs>),
    /// The paper's numerical figures in one report (report/index.html, report.md): the unit
    /// cells, the rows, the combined actuator, each beside the paper's statements.
    Reproduce(reproduce::ReproduceArgs),
    /// Manta fin: domes in rows from the leading edge (bistable zones h1, h2 and metastable
    /// rows); the stable state of every subset of active bistable rows, P1, P2, criterion F.
    Fin(Box<FinCommand>),
    /// Fin design sweep over UC and h1 (or any one or two fin fields): fully multistable or
    /// not, F, P1, P2 per design, the multistability map and the optimum; resumable,
    /// shardable (--shard, merge, --emit-slurm for a Slurm job array).
    Sweep(Box<sweep::SweepCommand>),
    /// Two-fin robot (left the mirror of right): every pair of the fin's stable states, the
    /// stroke ratio A_L/A_R of the tips, the largest one and the manta-like pairs (1.7 ± 0.6).
    Robot(Box<robot::RobotArgs>),
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct DomeCommand {
    #[command(subcommand)]
    sub: Option<DomeSub>,
    #[command(flatten)]
    args: dome::DomeArgs,
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct FinCommand {
    #[command(subcommand)]
    sub: Option<FinSub>,
    #[command(flatten)]
    args: fin::FinArgs,
}

#[derive(Subcommand)]
enum FinSub {
    /// Bursting about a set point (flat, curved or any rows) in air or water: the metastable
    /// rows pulsed, the motion integrated with inertia to rest; tip and P1 amplitudes (mm and
    /// RS), trailing-edge paths, return to the set point, ringing frequency, energy audit.
    Burst(Box<fin_burst::FinBurstArgs>),
}

#[derive(Subcommand)]
enum DomeSub {
    /// Classification map over ranges of h and t (points in parallel, resumable), CSV and a
    /// PNG/SVG map with the shallow-shell lambda contours.
    Map(dome_map::MapArgs),
    /// Snap dynamics: pressure pulse, hold, venting and ring-down (or --quasi-static); CSV,
    /// PNG plots, a ParaView animation and a JSON summary.
    Dynamic(Box<dome_dynamic::DynamicArgs>),
    /// Mesh convergence: the study on a sequence of element sizes, the change of the peak
    /// force, zero crossings and inversion pressure from mesh to mesh (CSV, JSON, PNG; resumable).
    Convergence(dome_convergence::ConvergenceArgs),
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct BenchArgs {
    #[command(subcommand)]
    sub: Option<BenchSub>,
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

#[derive(Subcommand)]
enum BenchSub {
    /// Adaptive against fixed time steps on the dome-cell pulse: errors, steps, steps/s.
    Dynamics(Box<bench_dynamics::BenchDynamicsArgs>),
    /// Where the time of the dome indentation study goes: per-phase cost of one Newton
    /// iteration, iterations and wall time, mesh by mesh.
    Dome(Box<bench_dome::BenchDomeArgs>),
    /// Multi-dome sheets (rows x cols paper cells): the stable state from mirrored domes and
    /// the inflation of one row through its inversions; DOFs, factorisations, wall time, peak
    /// memory and the exponent of wall time against DOFs.
    Sheet(Box<bench_sheet::BenchSheetArgs>),
}

/// Longest error message printed (characters); longer ones are cut with their length.
const MAX_MESSAGE: usize = 2000;

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // help and version go to stdout as clap prints them
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // clap echoes a bad value whole: cut long values down
            let text = e.render().to_string();
            eprint!("{}", manta_output::shorten_quoted(&text, MAX_MESSAGE));
            std::process::exit(e.exit_code());
        }
    };
    logger::install(cli.verbose);
    let result = match cli.command {
        Command::Verify(args) => verify::run(&args),
        Command::Dome(DomeCommand {
            sub: Some(DomeSub::Map(map)),
            ..
        }) => dome_map::run(&map),
        Command::Dome(DomeCommand {
            sub: Some(DomeSub::Dynamic(d)),
            ..
        }) => dome_dynamic::run(&d),
        Command::Dome(DomeCommand {
            sub: Some(DomeSub::Convergence(c)),
            ..
        }) => dome_convergence::run(&c),
        Command::Modes(args) => modes::run(&args),
        Command::Row(args) => row::run(&args),
        Command::Actuator(args) => actuator::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Fin(f) => match f.sub {
            Some(FinSub::Burst(b)) => fin_burst::run(&b),
            None => fin::run(&f.args),
        },
        Command::Sweep(args) => sweep::run(&args),
        Command::Robot(args) => robot::run(&args),
        Command::Dome(DomeCommand { sub: None, args }) => dome::run_dome(&args),
        Command::Run(args) => dome::run_file(&args),
        Command::Solve(args) => solve::run(&args),
        Command::ExportInp(args) => export_inp::run(&args),
        Command::Crosscheck(args) => crosscheck::run(&args),
        Command::Bench(BenchArgs {
            sub: Some(BenchSub::Dynamics(d)),
            ..
        }) => bench_dynamics::run(&d),
        Command::Bench(BenchArgs {
            sub: Some(BenchSub::Sheet(d)),
            ..
        }) => bench_sheet::run(&d),
        Command::Bench(BenchArgs {
            sub: Some(BenchSub::Dome(d)),
            ..
        }) => bench_dome::run(&d),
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
            let text = format!("{e:#}");
            eprintln!(
                "error: {}",
                manta_output::shorten_quoted(&text, MAX_MESSAGE)
            );
            std::process::exit(2);
        }
    }
}
