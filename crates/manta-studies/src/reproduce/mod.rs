//! `manta reproduce`: the paper's numerical figures, one section each, in one report.
//!
//! Sections so far: Fig. 2b(i) (the three unit cells), Fig. 2b(ii) (the bistable and
//! metastable rows) and Fig. 2c–e (the combined actuator's locking and bursting); the
//! figures not reproduced yet are listed in the report with the reason. Each section puts the
//! paper's statements beside manta's numbers with a verdict (agree, differ, or reported where
//! the paper prints only a plot) and, where they differ, the modelling choice it points to.
//!
//! Resuming: a finished section is kept as `NAME/section.json` with the files of its studies,
//! under the parameters it was computed with; a rerun on the same directory reads the
//! sections whose parameters match and computes the others. A section is computed into
//! `NAME.partial` and renamed when whole, so a killed run loses no finished section.

mod actuator;
mod cells;
mod report;
mod rows;
mod run;
mod section;

pub use report::{html, markdown, write_report};
pub use run::{run, Meshes, ReproduceOptions, Reproduction, NOT_YET};
pub use section::{Comparison, Section, Verdict};
