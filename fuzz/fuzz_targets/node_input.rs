//! Arbitrary bytes into a configured node: never a panic, and every command it sends
//! decodes and carries a finite torque.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tsmc_core::{SumOfSines, TwoLink, TwoLinkParams};
use tsmc_proto::node::SineReference;
use tsmc_proto::{encode, Decoder, Message, Node, Outbox, MAX_FRAME};

fn hello() -> Message<2, 7> {
    Message::Hello(tsmc_proto::node::hello_of(
        &tsmc_core::Config::<f32, 2, 7>::paper(),
        1000,
        10,
        5,
    ))
}

fuzz_target!(|data: &[u8]| {
    let mut node: Node<f32, TwoLink<f32>, SineReference<2, 2>, 2, 7> = Node::new(
        TwoLinkParams::<f32>::section4().model(),
        SineReference::new(SumOfSines::section4()),
    );
    let mut out = Outbox::new();
    let mut buf = [0u8; MAX_FRAME];
    if let Ok(n) = encode(0, &hello(), &mut buf) {
        node.receive(&buf[..n], &mut out);
    }
    out.clear();
    // every reply is checked, chunk by chunk, and the outbox drained after each, so
    // that a full outbox never hides the replies that follow
    let mut d = Decoder::<2, 7>::new();
    for chunk in data.chunks(37) {
        node.receive(chunk, &mut out);
        node.tick(&mut out);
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
        out.clear();
    }
});
