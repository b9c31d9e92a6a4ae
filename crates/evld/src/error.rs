//! The workflows' one error type: the located errors of the crates below, a setting or a
//! combination of settings refused, each with the context of the step that failed.

use std::fmt::Display;

/// What can go wrong in a workflow. Its `Display` is the outermost step; `source()` leads to
/// the located cause (file, sheet, row, column), as the CLI prints it ("caused by: …").
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file.
    #[error(transparent)]
    Io(#[from] evld_io::IoError),
    /// The fit.
    #[error(transparent)]
    Fit(#[from] evld_fit::FitError),
    /// The simulation.
    #[error(transparent)]
    Sim(#[from] evld_sim::SimError),
    /// Drawing a report.
    #[error(transparent)]
    Report(#[from] evld_report::ReportError),
    /// A fit.json whose model cannot be evaluated.
    #[error(transparent)]
    FittedLosses(#[from] evld_fit::FittedLossesError),
    /// Serialising JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A setting, or a combination of settings, that the workflow refuses, and why.
    #[error("{0}")]
    Invalid(String),
    /// A step that failed, and why.
    #[error("{context}")]
    Context {
        /// The step.
        context: String,
        /// Its cause.
        #[source]
        source: Box<Error>,
    },
}

impl Error {
    /// This error as the cause of the step `context`.
    #[must_use]
    pub fn context_of(self, context: impl Display) -> Self {
        Self::Context { context: context.to_string(), source: Box::new(self) }
    }

    /// The whole chain on one line, outermost first: "step: cause: located cause".
    pub fn chain_text(&self) -> String {
        let mut text = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            // A cause the text already ends with (an I/O error's reason) is not said twice.
            let said = c.to_string();
            if !text.ends_with(&said) {
                text.push_str(": ");
                text.push_str(&said);
            }
            cause = c.source();
        }
        text
    }
}

/// A CSV writer's error (writing into memory, only a record of the wrong length can fail).
#[allow(clippy::needless_pass_by_value, reason = "the shape map_err needs")]
pub(crate) fn csv_error(e: csv::Error) -> Error {
    Error::Invalid(format!("writing a CSV table: {e}"))
}

/// The workflows' result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A refusal: `Err(Error::Invalid(..))` from a format string.
macro_rules! refuse {
    ($($arg:tt)*) => {
        return Err($crate::Error::Invalid(format!($($arg)*)))
    };
}
pub(crate) use refuse;

/// The step a failure happened in, as anyhow's `context` but typed.
pub trait Context<T> {
    /// Wrap the error in `context`.
    fn context(self, context: impl Display) -> Result<T>;
    /// Wrap the error in the context `f` gives (only built on failure).
    fn with_context<C: Display>(self, f: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl Display) -> Result<T> {
        self.map_err(|e| Error::Context { context: context.to_string(), source: Box::new(e.into()) })
    }
    fn with_context<C: Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| Error::Context { context: f().to_string(), source: Box::new(e.into()) })
    }
}

impl<T> Context<T> for Option<T> {
    fn context(self, context: impl Display) -> Result<T> {
        self.ok_or_else(|| Error::Invalid(context.to_string()))
    }
    fn with_context<C: Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.ok_or_else(|| Error::Invalid(f().to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_reads_outermost_first() {
        let inner: Result<()> = Err(Error::Invalid("row 3: not a number".into()));
        let e = inner.context("reading the map").unwrap_err();
        assert_eq!(e.to_string(), "reading the map");
        assert_eq!(e.chain_text(), "reading the map: row 3: not a number");
        let none: Option<u8> = None;
        assert_eq!(none.context("no envelope").unwrap_err().chain_text(), "no envelope");
    }
}
