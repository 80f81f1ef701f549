//! Indentation test of a dome cell: the cell's shell model, apex patch and released model,
//! run by the protocol [`crate::protocols::indentation`], which documents the test.

use std::time::Instant;

use super::cell::DomeCell;
pub use crate::protocols::indentation::{
    run_model, CurvePoint, IndentationOptions, IndentationResult, InvertedState,
};
use crate::StudyError;

/// Runs the indentation test.
pub fn run(cell: &DomeCell, opts: &IndentationOptions) -> Result<IndentationResult, StudyError> {
    let start = Instant::now();
    let (model, mesh, patch) = cell.indentation_model()?;
    run_model(cell.height, opts, start, model, mesh, &patch, |m| {
        cell.released_model(m)
    })
}
