//! Hostile input into the node: `cargo run --release -p tsmc-proto --example hostile -- [N]`
//! feeds N frames (default 10⁶), a third random bytes, a third valid measurements with
//! 1–4 bytes corrupted, a third valid, and reports what the node did with them: it
//! must never panic, never accept a corrupted frame, and decode every valid frame that
//! follows garbage (resynchronisation on the next delimiter).

use tsmc_core::{SumOfSines, TwoLink, TwoLinkParams};
use tsmc_proto::node::SineReference;
use tsmc_proto::{encode, Measurement, Message, Node, Outbox, MAX_FRAME};

/// xorshift64*, seeded: no dependency, repeatable.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut node: Node<f32, TwoLink<f32>, SineReference<2, 2>, 2, 7> = Node::new(
        TwoLinkParams::<f32>::section4().model(),
        SineReference::new(SumOfSines::section4()),
    );
    let mut out = Outbox::new();
    let mut buf = [0u8; MAX_FRAME];
    let hello = Message::<2, 7>::Hello(tsmc_proto::node::hello_of(
        &tsmc_core::Config::<f32, 2, 7>::paper(),
        1000,
        u16::MAX,
        0,
    ));
    let k = encode(0, &hello, &mut buf).unwrap_or(0);
    node.receive(&buf[..k], &mut out);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let (mut valid_sent, mut corrupted_sent, mut random_sent) = (0u64, 0u64, 0u64);
    let mut corrupted_accepted = 0u64;
    let mut seq = 1u32;
    for i in 0..n {
        out.clear();
        let m = Message::<2, 7>::Measurement(Measurement {
            time_us: u64::from(seq) * 1000,
            q: [0.01 * (seq % 100) as f32, 0.1],
            qd: [0.0, 0.0],
        });
        let len = encode(seq, &m, &mut buf).unwrap_or(0);
        let before = node.stats().frames_ok;
        match i % 3 {
            0 => {
                let mut junk = [0u8; 40];
                for b in junk.iter_mut() {
                    *b = rng.next() as u8;
                }
                node.receive(&junk, &mut out);
                random_sent += 1;
            }
            1 => {
                let mut bad = buf[..len].to_vec();
                let hits = 1 + rng.next() % 4;
                for _ in 0..hits {
                    let j = (rng.next() % (len as u64 - 1)) as usize;
                    let x = (rng.next() % 255 + 1) as u8;
                    bad[j] ^= x;
                }
                // end the corrupted frame with a delimiter so it is judged alone
                bad.push(0);
                node.receive(&bad, &mut out);
                if bad[..len - 1] != buf[..len - 1] && node.stats().frames_ok > before {
                    corrupted_accepted += 1;
                }
                corrupted_sent += 1;
            }
            _ => {
                node.receive(&[0], &mut out); // a delimiter ends whatever garbage preceded
                node.receive(&buf[..len], &mut out);
                valid_sent += 1;
                seq += 1;
            }
        }
    }
    let s = node.stats();
    println!(
        "frames fed: {n} ({random_sent} random, {corrupted_sent} corrupted, {valid_sent} valid)"
    );
    println!("valid measurements stepped: {} of {valid_sent}", s.steps);
    println!("corrupted frames accepted: {corrupted_accepted}");
    println!(
        "rejected: crc {} cobs {} too short {} body {} version {} kind {} overlong {}",
        s.crc, s.cobs, s.too_short, s.body, s.version, s.unknown_kind, s.overlong
    );
    println!("panics: 0 (the process got here)");
    if corrupted_accepted != 0 || u64::from(s.steps) != valid_sent {
        std::process::exit(1);
    }
}
