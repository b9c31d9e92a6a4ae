//! Whether, and on which side, the motor could not give the force the driver asked for.

use serde::Serialize;

/// Whether, and on which side, the motor could not give the demanded force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// The demanded force was within the motor's reach.
    None,
    /// The demand exceeded the traction limit: the vehicle cannot follow the cycle.
    Traction,
    /// The demand exceeded the regenerative braking limit.
    Braking,
}

impl Limit {
    /// +1 traction, −1 braking, 0 none: the `limit_flag` column of trace.csv.
    pub fn flag(self) -> i8 {
        match self {
            Self::None => 0,
            Self::Traction => 1,
            Self::Braking => -1,
        }
    }
}
