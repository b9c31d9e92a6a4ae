//! The answer a report opens with: one sentence, the figures behind it, and what to know
//! before trusting it — each caveat with its number and what to do about it.

use crate::table::Table;

/// A report's verdict, already worded (the report lays it out, it judges nothing).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Verdict {
    /// One sentence: the answer (the model and how well it fits; the consumption and range).
    pub headline: String,
    /// The figures behind it: (quantity with unit, value).
    pub facts: Vec<(String, String)>,
    /// A table under the facts (the coefficients with their intervals), when there is one.
    pub table: Option<Table>,
    /// What a reader must know before trusting the answer, in the warning style.
    pub caveats: Vec<Caveat>,
}

/// One caveat: what is wrong (with its number) and what to do.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Caveat {
    /// The sentence, with the number behind it.
    pub text: String,
    /// The suggested action (empty: none).
    pub action: String,
}

impl Caveat {
    /// A caveat with its suggested action.
    pub fn new(text: impl Into<String>, action: impl Into<String>) -> Self {
        Self { text: text.into(), action: action.into() }
    }
}
