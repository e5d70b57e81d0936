//! Error types of the library. Every error caused by the user's input names
//! the file and the key or row, and says what is allowed; the binary maps
//! them to exit code 2.

use thiserror::Error;

/// Bad input: a file, the place inside it (a key such as `mass.total_kg` or
/// a row such as `row 812`) and what is wrong, including the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{file}: {place}: {message}")]
pub struct InputError {
    pub file: String,
    pub place: String,
    pub message: String,
}

impl InputError {
    pub fn new(
        file: impl Into<String>,
        place: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        InputError {
            file: file.into(),
            place: place.into(),
            message: message.into(),
        }
    }
}

#[derive(Debug, Error)]
pub enum Error {
    /// The user's input is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// Refusing to overwrite an existing file.
    #[error("{path} already exists; pass --force to overwrite it")]
    Exists { path: String },
    /// The simulation could not produce a lap (for example a car that cannot move).
    #[error("{0}")]
    Sim(String),
}

impl Error {
    /// Process exit code for this error: 2 for anything the user can fix in
    /// their input or arguments.
    pub fn exit_code(&self) -> i32 {
        2
    }

    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            source,
        }
    }
}
