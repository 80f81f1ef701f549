//! The design sweep of the manta fin (the paper's Fig. 3c): a grid over one or two fields of
//! [`crate::fin::FinDesign`] (by default UC = 20..24 mm by 1 and h1 = 5..7 mm by 0.5, 25
//! designs, `h2 = h1 + h2_offset` as in the fin), each design's fin study through the
//! physical path (every bistable inlet inflated together, held, vented; with `all_states`
//! every activation subset), fully multistable or not, the criterion F both ways, P1 and P2.
//!
//! A design is *fully multistable* (the paper's sense) when the all-active actuation
//! inverts every dome of the bistable rows and they stay inverted after venting, no other
//! dome is inverted and the vented state is certified stable; the domes that do not stay
//! inverted are listed. The optimum is the fully multistable design of smallest F; which form
//! of F is a choice ([`OptimumBy`], default the distance form: the paper's literal F rewards
//! overshooting the targets).
//!
//! Scale: designs run on both cores ([`crate::parallel`]); every finished design is appended
//! at once to `sweep.csv` of the result directory, so that a killed run loses no finished
//! design and a rerun skips them; a directory holds one sweep (`sweep_meta.json`), a run of
//! other parameters is refused. [`Shard`] `i/n` runs every n-th design, so that a Slurm job
//! array ([`slurm_script`]) runs a sweep across nodes and [`merge_dirs`] joins the parts.
//! A design that is not a valid fin, or whose solve fails, is recorded as such with its
//! reason and does not stop the sweep.

mod grid;
mod map;
mod record;
mod run;
mod slurm;

pub use grid::{design_at, grid_points, Shard, SweepParam};
pub use map::{optimum, summary, write_sweep, write_sweep_map, OptimumBy, PAPER_OPTIMUM};
pub use record::{DesignRecord, DesignStatus, RECORD_COLUMNS};
pub use run::{merge_dirs, run_sweep, SweepRun, SweepSpec, CSV_FILE, META_FILE};
pub use slurm::slurm_script;
