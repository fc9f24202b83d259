//! Encode and decode of the two frames of every control period, N = 2.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tsmc_proto::{encode, Command, Decoder, Measurement, Message, MAX_FRAME};

fn codec(c: &mut Criterion) {
    let m = Message::<2, 7>::Measurement(Measurement {
        time_us: 31_415_926,
        q: [0.61, 1.1],
        qd: [-0.25, 0.4],
    });
    let cmd = Message::<2, 7>::Command(Command {
        torque: [17.25, -1.5],
        status: 0,
    });
    for (name, msg, seq) in [("measurement", m, 31_415u32), ("command", cmd, 31_415)] {
        let mut buf = [0u8; MAX_FRAME];
        c.bench_function(&format!("encode/{name}"), |b| {
            b.iter(|| encode(black_box(seq), black_box(&msg), &mut buf))
        });
        let n = encode(seq, &msg, &mut buf).unwrap_or(0);
        let frame = buf[..n].to_vec();
        // one decoder, reused: it is empty again after each delimiter
        let mut d = Decoder::<2, 7>::new();
        c.bench_function(&format!("decode/{name}"), |b| {
            b.iter(|| {
                let mut last = None;
                for &byte in black_box(&frame) {
                    if let Some(r) = d.feed(byte) {
                        last = Some(r);
                    }
                }
                last
            })
        });
    }
}

criterion_group!(benches, codec);
criterion_main!(benches);
