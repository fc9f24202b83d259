//! Arbitrary floats (any bit pattern) into `Controller::step`: never a panic; an
//! accepted step has a finite torque, a rejected one leaves the state unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::SVector;
use tsmc_core::{Config, Controller, Measurement, ReferencePoint, TwoLinkParams};

fuzz_target!(|data: &[u8]| {
    let mut ctl =
        Controller::new(TwoLinkParams::<f32>::section4().model(), Config::paper()).expect("paper");
    for chunk in data.chunks_exact(44) {
        let f: Vec<f32> = chunk
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let v = |i: usize| SVector::<f32, 2>::new(f[i], f[i + 1]);
        let m = Measurement { q: v(0), qd: v(2) };
        let r = ReferencePoint {
            q: v(4),
            qd: v(6),
            qdd: v(8),
        };
        let before = ctl.clone();
        match ctl.step(&m, &r, f[10]) {
            Ok(out) => assert!(
                out.torque.iter().all(|t| t.is_finite()),
                "non-finite torque"
            ),
            Err(_) => assert!(ctl == before, "state changed by a rejected step"),
        }
    }
});
