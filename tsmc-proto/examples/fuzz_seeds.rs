//! Writes the fuzz corpus seeds: `cargo run -p tsmc-proto --example fuzz_seeds -- fuzz/corpus`.

use std::fs;
use std::path::PathBuf;

use tsmc_proto::{encode, Command, Measurement, Message, MAX_FRAME};

fn main() {
    let root = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "fuzz/corpus".into()),
    );
    let node = root.join("node_input");
    let ctl = root.join("controller_step");
    let _ = fs::create_dir_all(&node);
    let _ = fs::create_dir_all(&ctl);
    let mut stream = Vec::new();
    let mut buf = [0u8; MAX_FRAME];
    for k in 1..20u32 {
        let m = Message::<2, 7>::Measurement(Measurement {
            time_us: u64::from(k) * 1000,
            q: [0.01 * k as f32, 0.1],
            qd: [0.0, -0.2],
        });
        let n = encode(k, &m, &mut buf).unwrap_or(0);
        stream.extend_from_slice(&buf[..n]);
    }
    let _ = fs::write(node.join("measurements"), &stream);
    let c = Message::<2, 7>::Command(Command {
        torque: [1.0, -1.0],
        status: 0,
    });
    let n = encode(3, &c, &mut buf).unwrap_or(0);
    let _ = fs::write(node.join("command"), &buf[..n]);
    // controller: 11 f32 a step (q, qd, q_des, qd_des, qdd_des, dt)
    let step = |q: [f32; 2], qd: [f32; 2], dt: f32| {
        let mut v = Vec::new();
        for x in [q[0], q[1], qd[0], qd[1], 0.01, 0.1, 0.0, 0.0, 0.0, 0.0, dt] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        v
    };
    let mut seed = Vec::new();
    for k in 0..10 {
        seed.extend(step([0.001 * k as f32, 0.0], [0.1, -0.1], 1e-3));
    }
    let _ = fs::write(ctl.join("tracking"), &seed);
    let _ = fs::write(
        ctl.join("at_zero_error"),
        step([0.01, 0.1], [0.5, 0.0], 1e-3),
    );
    println!("wrote seeds under {}", root.display());
}
