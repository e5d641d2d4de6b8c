//! The one error type of the generator.

use std::path::PathBuf;

/// What can go wrong while reading `.lcm` files or generating code from them.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A syntax or semantic error at a place in a `.lcm` file.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The file, as given to the parser.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A problem with the set of types as a whole (an unknown type, a duplicate name, …).
    #[error("{0}")]
    Semantic(String),
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
