//! Runs `Controller::step` of the paper controller (two-link model, paper gains) a
//! given number of times over the same input sweep as `benches/step.rs`, so that
//! `valgrind --tool=callgrind` can count the instructions of a step repeatably on a
//! shared machine (`scripts/bench.py` divides the difference of two counts by the
//! difference of the step counts, which cancels the start-up).
//!
//! ```text
//! cargo build --release -p tsmc-core --example step_count
//! valgrind --tool=callgrind target/release/examples/step_count f64 100000
//! ```

use std::hint::black_box;
use tsmc_core::{Config, Controller, Measurement, Real, ReferencePoint, SumOfSines, TwoLinkParams};

fn run<T: Real>(steps: usize) -> f64 {
    let r = SumOfSines::<T, 2, 2>::section4();
    let data: Vec<(Measurement<T, 2>, ReferencePoint<T, 2>)> = (0..1024)
        .map(|k| {
            let p = r.evaluate(T::of(k as f64 * 1e-3));
            let off = T::of(1e-3 * ((k as f64) * 0.37).sin());
            (
                Measurement {
                    q: p.q.add_scalar(off),
                    qd: p.qd.add_scalar(off * T::of(3.0)),
                },
                p,
            )
        })
        .collect();
    let mut ctl = Controller::new(TwoLinkParams::<T>::section4().model(), Config::paper())
        .expect("the paper's configuration is valid");
    let dt = T::of(1e-3);
    let mut sum = 0.0;
    for i in 0..steps {
        let (m, r) = &data[i & 1023];
        let out = ctl
            .step(black_box(m), black_box(r), dt)
            .expect("an ordinary step");
        sum += out.torque[0].to_f64();
    }
    sum
}

fn main() {
    let mut args = std::env::args().skip(1);
    let precision = args.next().unwrap_or_else(|| "f64".into());
    let steps: usize = match args.next().map(|s| s.parse()) {
        None => 100_000,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("step_count: the step count must be a whole number: {e}");
            std::process::exit(2);
        }
    };
    let sum = match precision.as_str() {
        "f32" => run::<f32>(steps),
        "f64" => run::<f64>(steps),
        other => {
            eprintln!("step_count: precision must be f32 or f64, not {other:?}");
            std::process::exit(2);
        }
    };
    println!("{precision}: {steps} steps, sum of torque[0] {sum:e}");
}
