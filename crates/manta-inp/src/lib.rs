//! ABAQUS/CalculiX input decks (`.inp`) for manta: a keyword reader with line numbers, the deck
//! data model, builders of manta shell and C3D10 solid models from decks, step execution with ABAQUS-style
//! output requests, and a deck writer for the models manta builds.
//!
//! Supported subset: see [`parse`]. Unsupported keywords are errors naming the keyword and the
//! line; keywords without effect on the result (`*PREPRINT`, ...) are warnings.
//!
//! Hostile input gives errors, never a panic or a silently wrong answer: duplicate or
//! non-positive node and element ids, a repeated node in an element, a second `*MATERIAL` of
//! a name or section of an element, distorted C3D10 (Jacobian ratio outside
//! [`build_solid::MIN_JACOBIAN_RATIO`]..[`build_solid::MAX_JACOBIAN_RATIO`]) are errors naming
//! the file:line, the id and the value. Sizes are bounded: files [`lexer::MAX_FILE_BYTES`]
//! (all includes [`lexer::MAX_DECK_BYTES`]), sets [`parse::MAX_SET_ENTRIES`] ids (all sets
//! [`parse::MAX_TOTAL_SET_ENTRIES`]), `*FREQUENCY` [`run::MAX_FREQUENCY_BYTES`], increments
//! `INC` (also of linear steps).

pub mod build_shell;
pub mod build_solid;
pub mod deck;
pub mod dynamic;
pub mod history;
pub mod lexer;
pub mod parse;
pub mod run;
mod step_loads;
pub mod writer;

pub use deck::Deck;
pub use lexer::Location;
pub use parse::{parse_file, parse_str};

/// What went wrong with a deck.
#[derive(Debug, thiserror::Error)]
pub enum InpError {
    #[error("{location}: *{keyword}: {message}")]
    At {
        location: String,
        keyword: String,
        message: String,
    },
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
    #[error("{0}")]
    Model(String),
}

impl InpError {
    pub fn at(location: &Location, keyword: &str, message: impl Into<String>) -> Self {
        InpError::At {
            location: location.to_string(),
            keyword: keyword.to_string(),
            message: message.into(),
        }
    }
}
