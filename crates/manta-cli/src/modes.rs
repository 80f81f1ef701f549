//! `manta modes`: lowest natural frequencies of the dome cell (with its chamber, vented) about
//! the flat (as-built) state and optionally about the vented inverted state of the static
//! pneumatic test ([`manta_studies::dome::modes`]).

use anyhow::{anyhow, Result};
use manta_studies::dome::modes::{self, ModesOptions};

use crate::dome::DomeFlags;
use crate::dome_dynamic::MassArg;

/// Flags of `manta modes`.
#[derive(clap::Args, Clone, Debug)]
pub struct ModesArgs {
    #[command(flatten)]
    cell: DomeFlags,
    /// Number of frequencies.
    #[arg(long, default_value_t = ModesOptions::default().count)]
    count: usize,
    /// Mass matrix.
    #[arg(long, value_enum, default_value_t = ModesOptions::default().mass.into())]
    mass: MassArg,
    /// Also about the inverted state (runs the static pneumatic test first).
    #[arg(long)]
    inverted: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &ModesArgs) -> Result<i32> {
    let opts = ModesOptions {
        count: args.count,
        mass: args.mass.kind(),
        inverted: args.inverted,
    };
    opts.validate().map_err(|e| anyhow!("{e}"))?;
    let cell = args.cell.apply(Default::default());
    cell.validate(true).map_err(|e| anyhow!("{e}"))?;
    crate::cost::check_cell(&cell, true, args.cell.force)?;
    let result = modes::run(&cell, &opts).map_err(|e| anyhow!("{e}"))?;
    for n in &result.notes {
        eprintln!("note: {n}");
    }
    if args.json {
        println!("{}", manta_output::to_json_pretty(&result.states));
    } else {
        for s in &result.states {
            println!(
                "natural frequencies about the {} state ({} DOFs):",
                s.state, s.dofs
            );
            for (k, f) in s.frequencies_hz.iter().enumerate() {
                println!("  {:>3}  {:>12.3} Hz", k + 1, f);
            }
        }
    }
    Ok(0)
}
