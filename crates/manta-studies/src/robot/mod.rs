//! The two-fin robot of the paper (its Fig. 4b): two fins on a rigid body, the left the mirror
//! image of the right, each in any of its stable states (a subset of active bistable rows,
//! from the fin study). `A_L` and `A_R` are the vertical tip displacements of the two fins;
//! the stroke ratio `A_L / A_R` of every pair of states, the largest one reachable (the paper
//! reports 4.7), and the pairs within the manta's outboard/inboard stroke ratio 1.7 ± 0.6.
//!
//! The amplitudes are measured from the as-made plane (`z = 0`) and signed (up positive), so
//! the ratio of two fins whose tips sit on opposite sides is negative and the largest ratio
//! is the largest signed one. A ratio is reported only where both amplitudes are at least
//! [`RobotOptions::min_amplitude_mm`] in size (a flat fin without gravity has none; under
//! gravity its sag counts), and only between states that the fin study computed and
//! certified stable.

mod pairs;
mod report;

pub use pairs::{pair_states, robot_pairs, RobotOptions, RobotPair, RobotResult, MANTA_RATIO};
pub use report::{write_robot, RobotSummary};
