//! `manta reproduce`: the paper's numerical figures in one report (flags → options → study →
//! report files and a table or JSON).

use std::path::PathBuf;

use anyhow::{anyhow, Result};
use manta_studies::reproduce::{self, write_report, ReproduceOptions, Reproduction};
use manta_studies::StudyError;

use crate::outdir;
use crate::progress::spinner;

/// Flags of `manta reproduce`.
#[derive(clap::Args, Clone, Debug)]
pub struct ReproduceArgs {
    /// Report directory (resumable: finished sections are kept and reused).
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Coarse meshes: a first look in minutes (said at the top of the report).
    #[arg(long)]
    quick: bool,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    json: bool,
    /// No progress display.
    #[arg(short, long)]
    quiet: bool,
}

fn print_table(r: &Reproduction) {
    for s in &r.sections {
        println!("{}: {}", s.figure, s.title);
        for c in &s.comparisons {
            println!(
                "  {:<8} {}: paper {}; manta {}",
                c.verdict.as_str(),
                c.quantity,
                c.paper,
                c.manta
            );
        }
    }
    for (name, why) in &r.failed {
        println!("failed: {name}: {why}");
    }
    println!(
        "computed {:?}, resumed {:?}; {:.0} s",
        r.computed, r.resumed, r.wall_s
    );
}

/// Runs `manta reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<i32> {
    let opts = ReproduceOptions { quick: args.quick };
    let dir = outdir::open_resumable(&args.out)?;
    let bar = spinner(args.quiet || args.json);
    let result = reproduce::run(dir.path(), &opts, &|m: &str| bar.set_message(m.to_string()));
    bar.finish_and_clear();
    let result = match result {
        Ok(r) => r,
        Err(e @ StudyError::Invalid(_)) => return Err(anyhow!("{e}")),
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(1);
        }
    };
    let files =
        write_report(&result, dir.path()).map_err(|e| anyhow!("writing the report: {e}"))?;
    if args.json {
        println!("{}", manta_output::to_json_pretty(&result));
    } else {
        print_table(&result);
        println!("report: {}", files[1].display());
    }
    Ok(if result.failed.is_empty() { 0 } else { 1 })
}
