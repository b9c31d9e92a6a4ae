//! Warnings as data: what a workflow found suspicious, or decided in the user's place, each
//! with its kind and its text. The workflows print nothing; the CLI prints these as
//! `warning:`/`note:` lines, the Python package through Python's `warnings` module.

use serde::Serialize;

/// What a warning is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum WarningKind {
    /// What a reader detected or did (dialect, layout, skipped lines): information.
    Note,
    /// A reader's finding in the input that is legal but suspicious.
    Input,
    /// A setting that has no effect with the others given.
    IgnoredSetting,
    /// A decision taken in place of the one asked or missing: the envelope from the map's
    /// upper hull, one region in place of two, a re-geared car.
    Fallback,
    /// Map points left out of the fit (or kept although off the envelope).
    LeftOut,
    /// A caveat on the fitted model: free signs, an uncertain coefficient, an active bound.
    Caveat,
    /// The simulated run and its cycle: the trace missed, the battery empty.
    Trace,
    /// A loss model used beyond what was measured: a mirrored quadrant.
    Quadrant,
    /// Much of a run's loss energy spent outside the points its losses were made from.
    Extrapolated,
}

/// One warning: its kind and its text, as the CLI prints it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Warning {
    /// What it is about.
    pub kind: WarningKind,
    /// The text.
    pub text: String,
}

impl Warning {
    /// A warning of `kind`.
    pub fn new(kind: WarningKind, text: impl Into<String>) -> Self {
        Self { kind, text: text.into() }
    }

    /// A note (information, not a warning).
    pub fn note(text: impl Into<String>) -> Self {
        Self::new(WarningKind::Note, text)
    }

    /// Whether this is information only.
    pub fn is_note(&self) -> bool {
        self.kind == WarningKind::Note
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}
