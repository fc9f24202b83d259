//! Many runs of a scenario: the paper's law against its baselines ([`compare`]);
//! studies: a grid or a Monte-Carlo sample ([`design`]) run in parallel, durably, and
//! in shards for batch schedulers ([`sweep`]), shards merged ([`merge`]), and the
//! statistics of a study ([`stats`]).

pub mod compare;
pub mod design;
pub mod merge;
pub(crate) mod spec;
pub mod stats;
pub mod sweep;

pub use spec::{Durable, Study};
