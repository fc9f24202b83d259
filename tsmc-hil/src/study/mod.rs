//! Many runs of a scenario: the paper's law against its baselines ([`compare`]) and
//! grids of overrides ([`sweep`]).

pub mod compare;
pub mod sweep;
