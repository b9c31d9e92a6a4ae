//! The report crate's error type.

/// A figure or page could not be produced.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// Drawing a figure failed.
    #[error("figure '{figure}': {reason}")]
    Draw {
        /// The figure's file name.
        figure: String,
        /// What plotters reported.
        reason: String,
    },
    /// PNG encoding failed.
    #[error("figure '{figure}': PNG encoding failed: {reason}")]
    Encode {
        /// The figure's file name.
        figure: String,
        /// The encoder's reason.
        reason: String,
    },
}
