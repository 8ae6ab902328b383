use std::fmt;
use std::path::{Path, PathBuf};

/// An error in a user's data, located as precisely as the input allows:
/// `poses.csv:12: field qw: not a number: "abc"`.
#[derive(Debug, Clone, PartialEq)]
pub struct DataError {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub field: Option<String>,
    pub message: String,
}

impl DataError {
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        DataError {
            file: file.to_path_buf(),
            line: None,
            field: None,
            message: message.into(),
        }
    }

    pub fn line(file: &Path, line: usize, message: impl Into<String>) -> Self {
        DataError {
            line: Some(line),
            ..DataError::file(file, message)
        }
    }

    pub fn field(file: &Path, line: usize, field: &str, message: impl Into<String>) -> Self {
        DataError {
            field: Some(field.to_string()),
            ..DataError::line(file, line, message)
        }
    }
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": field {field}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for DataError {}
