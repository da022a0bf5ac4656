//! Inverse kinematics: chains of joints taken from a scene graph, the solver of the paper's eq. (1)
//! Δθ = J⁺Δx + (I − J⁺J)Δz, and the retargeting of a motion to a new end-effector target.

pub mod chain;
pub mod plan;
pub mod retarget;
pub mod solve;
pub mod weight;

pub use chain::{Chain, ChainError, Link};
pub use solve::{Secondary, Solution, SolveOptions, solve};
