//! Arbitrary bytes into a configured node: never a panic, and every command it sends
//! decodes and carries a finite torque.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tsmc_core::{SumOfSines, TwoLink, TwoLinkParams};
use tsmc_proto::{encode, Decoder, Hello, Message, Node, Outbox, MAX_FRAME, VERSION};

fn hello() -> Message<2, 7> {
    Message::Hello(Hello {
        version: VERSION,
        joints: 2,
        params: 7,
        scalar: 0,
        period_us: 1000,
        watchdog_periods: 10,
        telemetry_every: 5,
        lambda: [10.0, 10.0],
        k: [1.5, 1.5],
        rho: [0.1, 0.1],
        adaptation: [0.5; 7],
        gamma: 0.1,
        lambda_f: 10.0,
        p: (13, 15),
        r: (9, 11),
        a_hat0: [1.5, 0.15, 0.25, 1.5, 0.25, 0.0, 0.0],
        error_floor: 1e-6,
        options: 0,
        boundary_layer: [0.0; 2],
        projection_lower: [0.0; 7],
        projection_upper: [0.0; 7],
        torque_limit: [0.0; 2],
    })
}

fuzz_target!(|data: &[u8]| {
    let mut node: Node<f32, TwoLink<f32>, SumOfSines<f64, 2, 2>, 2, 7> = Node::new(
        TwoLinkParams::<f32>::section4().model(),
        SumOfSines::section4(),
    );
    let mut out = Outbox::new();
    let mut buf = [0u8; MAX_FRAME];
    if let Ok(n) = encode(0, &hello(), &mut buf) {
        node.receive(&buf[..n], &mut out);
    }
    out.clear();
    for chunk in data.chunks(37) {
        node.receive(chunk, &mut out);
        node.tick(&mut out);
    }
    let mut d = Decoder::<2, 7>::new();
    for &b in out.iter() {
        if let Some(r) = d.feed(b) {
            let (_, m) = r.expect("the node only sends valid frames");
            if let Message::Command(c) = m {
                assert!(
                    c.torque.iter().all(|t| t.is_finite()),
                    "non-finite torque out"
                );
            }
        }
    }
});
