//! The parsed command line converted into the libraries' settings, at the edge: every
//! clap choice becomes the library's own enum here, and no clap type goes further.

use crate::cli::{
    DuplicatesArg, FeedForwardArg, ModelArg, QuadrantsArg, ShapeArg, SimulateArgs, SolverArg, TuneArgs,
};

impl From<ModelArg> for evld_sim::DriverModel {
    fn from(model: ModelArg) -> Self {
        match model {
            ModelArg::One => Self::Pedal,
            ModelArg::Two => Self::Force,
        }
    }
}

impl From<FeedForwardArg> for evld_sim::FeedForward {
    fn from(feed_forward: FeedForwardArg) -> Self {
        match feed_forward {
            FeedForwardArg::RoadLoad => Self::RoadLoad,
            FeedForwardArg::RoadLoadInertia => Self::RoadLoadAndInertia,
        }
    }
}

/// `--thesis` as the simulation mode.
fn mode_of(thesis: bool) -> evld_sim::Mode {
    if thesis { evld_sim::Mode::Thesis } else { evld_sim::Mode::Physics }
}

impl From<&SimulateArgs> for evld_sim::SimSettings {
    fn from(args: &SimulateArgs) -> Self {
        Self { driver: args.model.into(), mode: mode_of(args.thesis), feed_forward: args.feed_forward.into() }
    }
}

impl From<&TuneArgs> for evld_sim::SimSettings {
    fn from(args: &TuneArgs) -> Self {
        Self { driver: args.model.into(), mode: mode_of(args.thesis), ..Self::default() }
    }
}

impl From<SolverArg> for evld_fit::Solver {
    fn from(solver: SolverArg) -> Self {
        match solver {
            SolverArg::Auto => Self::Auto,
            SolverArg::Clarabel => Self::Clarabel,
        }
    }
}

impl From<ShapeArg> for evld_fit::Shape {
    fn from(shape: ShapeArg) -> Self {
        match shape {
            ShapeArg::None => Self::None,
            ShapeArg::Nonnegative => Self::Nonnegative,
            ShapeArg::Monotone => Self::Monotone,
        }
    }
}

impl From<QuadrantsArg> for evld_fit::Quadrants {
    fn from(quadrants: QuadrantsArg) -> Self {
        match quadrants {
            QuadrantsArg::Both => Self::Both,
            QuadrantsArg::Motoring => Self::Motoring,
            QuadrantsArg::Generating => Self::Generating,
        }
    }
}

impl From<DuplicatesArg> for evld_io::Duplicates {
    fn from(duplicates: DuplicatesArg) -> Self {
        match duplicates {
            DuplicatesArg::Error => Self::Error,
            DuplicatesArg::Mean => Self::Mean,
        }
    }
}
