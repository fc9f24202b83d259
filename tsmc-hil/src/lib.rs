//! # tsmc-hil
//!
//! Runs the `tsmc-core` controller against the `tsmc-plant` arm: the paper's Section 4
//! experiment end to end, the baselines the paper argues against, sweeps, reports and
//! the paper's figures. The modules follow the data:
//!
//! - [`scenario`]: a TOML file (or text, or JSON) → a validated [`Scenario`]; the key
//!   table, the validation, the arms it can describe, the `[link]` table;
//! - [`link`]: the path from sensor to controller: ideal, emulated UART, a serial port,
//!   the firmware under QEMU; the link statistics;
//! - [`run`]: a scenario and a [`Target`] set up once as an [`Experiment`], the closed
//!   loop, the [`RunResult`] (trace, [`Summary`], [`Status`]);
//! - [`report`]: the summary table, `trace.csv`, `summary.json`, the figures;
//! - [`study`]: many runs: the comparison of laws, the sweep;
//! - [`command`]: the CLI's commands as calls (a run, a comparison, a sweep into a
//!   folder; what each leaves: [`command::Done`]);
//! - [`dynamic`]: the scenario's controller and plant, sized at run time, for callers
//!   that step them themselves (the Python package).
//!
//! Each group's own types and calls are at its root (`tsmc_hil::link::SerialLink`,
//! `tsmc_hil::run::run`, `tsmc_hil::study::Study`); the files they live in are private.
//! What has a module of its own below a group is a namespace a reader looks for by
//! name: the firmware under QEMU ([`link::qemu`], [`run::pil`]), the recording's MCAP
//! schemas ([`link::record`], [`link::scene`]), the key table ([`scenario::keys`]),
//! URDF arms ([`scenario::urdf`]), the exciting reference ([`scenario::exciting`]),
//! the analyses over runs ([`run::metrics`], [`run::convergence`], [`run::excitation`],
//! [`run::replay`]), the studies' parts ([`study::sweep`], [`study::design`],
//! [`study::compare`], [`study::merge`], [`study::stats`]) and the outputs'
//! ([`report::arrow`], [`report::figures`], [`report::plots`]).
//!
//! Every fallible call returns [`Error`]; a scenario value refused names its field
//! ([`ScenarioError::field`]). A run that starts and then fails is not an error: it
//! returns what it has with its [`Status`].
//!
//! ```
//! use tsmc_hil::{simulate, LinkKind, Scenario, Status};
//!
//! // the paper's Section 4, shortened to two seconds, through the emulated UART
//! let scenario = Scenario::section4().with(&["duration = 2"])?;
//! let run = simulate(&scenario, LinkKind::Uart)?;
//! assert_eq!(run.summary.outcome.status, Status::Ok);
//! let trace = run.trace();
//! assert_eq!(trace.e.len(), trace.rows * 2); // rows × joints, row-major
//! println!("{}", tsmc_hil::report::table(&run.summary));
//! # Ok::<(), tsmc_hil::Error>(())
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

/// Maps a spatial chain's joint count, known at run time, to the const generics of the
/// spatial model: evaluates `$body` with `$N` the count (1 to
/// [`dynamic::MAX_SPATIAL_JOINTS`]) and `$Q` its parameter count (`12N` with friction,
/// `10N` without) as `const`s, in `Some`; `None` for any other count. The one place that
/// lists the sizes (the controller's model and the scenario's arm both dispatch here).
macro_rules! with_spatial_size {
    ($n:expr, $friction:expr, |$N:ident, $Q:ident| $body:expr) => {{
        macro_rules! arm {
            ($k:literal) => {{
                const $N: usize = $k;
                if $friction {
                    const $Q: usize = 12 * $k;
                    Some($body)
                } else {
                    const $Q: usize = 10 * $k;
                    Some($body)
                }
            }};
        }
        match $n {
            1 => arm!(1),
            2 => arm!(2),
            3 => arm!(3),
            4 => arm!(4),
            5 => arm!(5),
            6 => arm!(6),
            7 => arm!(7),
            _ => None,
        }
    }};
}

/// Runs `$body` once the scenario's arm and its sizes are known: `$arm` the arm (an
/// [`scenario::arm::Arm`]), `$A` its type, `$N` its joints and `$Q` its parameters as
/// `const`s, `$s` the scenario; the captures (`name: Type = value`, written with the
/// lifetime `'v` where they borrow) are bound by name inside. The one place of the
/// [`scenario::arm::Visit`] ceremony (a generic closure, which Rust has not): the
/// struct, its impl and the call. Evaluates to
/// `Result<$Out, ScenarioError>` (the arm's own refusal, if it has one).
macro_rules! on_arm {
    (
        $scenario:expr,
        { $($cap:ident : $ty:ty = $val:expr),* $(,)? },
        |$s:ident, $arm:ident : $A:ident, $N:ident, $Q:ident| -> $Out:ty $body:block
    ) => {{
        struct Go<'v> {
            $($cap: $ty,)*
            _borrows: ::core::marker::PhantomData<&'v ()>,
        }
        impl<'v> $crate::scenario::Visit for Go<'v> {
            type Out = $Out;
            #[allow(unused_variables)]
            fn visit<$A: $crate::scenario::Arm<$N, $Q>, const $N: usize, const $Q: usize>(
                self,
                $s: &$crate::scenario::Scenario,
                $arm: $A,
            ) -> Self::Out {
                let Go { $($cap,)* .. } = self;
                $body
            }
        }
        $crate::scenario::visit(
            $scenario,
            Go { $($cap: $val,)* _borrows: ::core::marker::PhantomData },
        )
    }};
}

pub mod command;
pub mod dynamic;
pub(crate) mod error;
pub mod link;
pub mod report;
pub mod run;
pub mod scenario;
pub mod study;

pub use error::{Error, IoSource, ScenarioError};
pub use run::{
    simulate, Experiment, LinkKind, NoProgress, Outcome, Progress, Row, RunResult, Status, Summary,
    Target, Trace, Watch,
};
pub use scenario::{Law, Precision, Scenario};
