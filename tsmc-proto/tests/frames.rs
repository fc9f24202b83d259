//! Round trips, golden bytes, and hostile input for the framing.

use proptest::prelude::*;
use tsmc_proto::*;

type M = Message<2, 7>;

fn hello() -> Hello<2, 7> {
    tsmc_proto::node::hello_of(&tsmc_core::Config::<f32, 2, 7>::paper(), 1000, 5, 10)
}

fn all_messages() -> Vec<M> {
    vec![
        M::Hello(hello()),
        M::HelloAck,
        M::HelloReject(HelloReject {
            reason: RejectReason::Joints,
        }),
        M::Measurement(Measurement {
            time_us: 123_456,
            q: [0.5, -1.25],
            qd: [3.0, -0.0],
        }),
        M::Command(Command {
            torque: [29.5, -6.25],
            status: status::GUARDED,
        }),
        M::Telemetry(Telemetry {
            s: [1e-5, -2e-4],
            e_f: 0.03,
            a_hat: [1.6, 0.2, -0.15, 2.0, 0.36, -0.01, -0.04],
            step_ticks: 1800,
            stack_bytes: 2048,
            period: [400, 350, 1800, 900],
            overruns: 3,
        }),
        M::Fault(Fault {
            code: FaultCode::Watchdog,
        }),
        M::Heartbeat,
        M::Trajectory(Trajectory::of(&tsmc_core::PhasedSines::section4())),
        M::Geometry(Geometry {
            g: 9.81,
            lengths: [0.0; 2],
        }),
    ]
}

fn frame(seq: u32, m: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(seq, m, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn decode_all(bytes: &[u8]) -> Vec<Result<(Header, M), DecodeError>> {
    let mut d = Decoder::<2, 7>::new();
    bytes.iter().filter_map(|&b| d.feed(b)).collect()
}

/// What a node sends encodes to the same bytes through the node's encoder; the host's
/// kinds (Hello, Measurement) are refused there.
#[test]
fn the_node_encoder_is_the_encoder_for_the_node_kinds() {
    let mut scratch = [0u8; MAX_FRAME];
    let mut buf = [0u8; MAX_FRAME];
    for m in all_messages() {
        let got = encode_reply_with(9, &m, &mut scratch, &mut buf).map(|n| buf[..n].to_vec());
        match m {
            M::Hello(_) | M::Measurement(_) | M::Trajectory(_) | M::Geometry(_) => {
                assert_eq!(got, Err(EncodeError))
            }
            _ => assert_eq!(got, Ok(frame(9, &m)), "{m:?}"),
        }
    }
}

#[test]
fn every_message_round_trips() {
    for (i, m) in all_messages().iter().enumerate() {
        let seq = 1000 * i as u32 + 7;
        let f = frame(seq, m);
        assert_eq!(*f.last().unwrap(), 0, "delimiter");
        assert!(!f[..f.len() - 1].contains(&0), "COBS leaves no zero inside");
        let got = decode_all(&f);
        assert_eq!(got.len(), 1);
        let (h, back) = got[0].unwrap();
        assert_eq!((h.seq, h.version, h.kind), (seq, VERSION, m.kind()));
        assert_eq!(back, *m);
    }
}

/// The exact bytes of two frames, so the wire cannot drift silently. Derivation of the
/// measurement (seq 1, t = 1000 µs, Θ = [0.5, −0.25], Θ̇ = [1, 0]):
/// payload `23 01 e8 07 | 00 00 00 3f 00 00 80 be | 00 00 80 3f 00 00 00 00` (tag
/// 0x23 = version 2, kind 3; seq varint 01; 1000 = varint e8 07; four f32 LE), CRC-32 of
/// it `19 eb 6a 68` (LE), then COBS and the delimiter. Both frames were also computed
/// independently (Python's `zlib.crc32` and a COBS of a few lines).
#[test]
fn golden_frames() {
    let m = M::Measurement(Measurement {
        time_us: 1000,
        q: [0.5, -0.25],
        qd: [1.0, 0.0],
    });
    assert_eq!(
        frame(1, &m),
        [
            0x05, 0x23, 0x01, 0xe8, 0x07, 0x01, 0x01, 0x02, 0x3f, 0x01, 0x03, 0x80, 0xbe, 0x01,
            0x03, 0x80, 0x3f, 0x01, 0x01, 0x01, 0x05, 0x19, 0xeb, 0x6a, 0x68, 0x00
        ]
    );
    let c = M::Command(Command {
        torque: [1.5, -2.0],
        status: 0,
    });
    assert_eq!(
        frame(1, &c),
        [
            0x03, 0x24, 0x01, 0x01, 0x03, 0xc0, 0x3f, 0x01, 0x01, 0x02, 0xc0, 0x05, 0x3a, 0xdb,
            0xcb, 0x40, 0x00
        ]
    );
    // the geometry of a planar two-link chain (g = 9.81, lengths 1 and 0.7): tag 0x29
    // (version 2, kind 9), seq 01, three f32 LE; computed independently with Python's
    // `struct`, `zlib.crc32` and a COBS of a few lines
    let g = M::Geometry(Geometry {
        g: 9.81,
        lengths: [1.0, 0.7],
    });
    assert_eq!(
        frame(1, &g),
        [
            0x07, 0x29, 0x01, 0xc3, 0xf5, 0x1c, 0x41, 0x01, 0x0b, 0x80, 0x3f, 0x33, 0x33, 0x33,
            0x3f, 0x32, 0xef, 0xb5, 0xff, 0x00
        ]
    );
    // the CRC is CRC-32/ISO-HDLC: its check value
    assert_eq!(tsmc_proto::frame::CRC32.checksum(b"123456789"), 0xCBF4_3926);
}

#[test]
fn wire_sizes_for_two_joints() {
    let m = |t| {
        M::Measurement(Measurement {
            time_us: t,
            q: [0.5, -0.25],
            qd: [1.0, 0.0],
        })
    };
    // seq and time are varints: 26 bytes at the start, 30 once seq ≥ 16384 and t ≥ 2.1 s
    assert_eq!(frame(1, &m(1000)).len(), 26);
    assert_eq!(frame(60_000, &m(60_000_000)).len(), 30);
    let c = M::Command(Command {
        torque: [1.5, -2.0],
        status: 0,
    });
    assert_eq!(frame(60_000, &c).len(), 19);
    // telemetry: 10 f32; step ticks (1800), stack bytes (2048), the period's parts (400,
    // 350, 1800, 900): 2-byte varints; overruns (3): one byte; header
    let t = |seq| frame(seq, &all_messages()[5]).len();
    assert_eq!((t(1), t(60_000)), (61, 63));
    assert_eq!(frame(0, &M::Hello(hello())).len(), 185);
    const { assert!(185 <= MAX_FRAME) };
}

/// The Hello of the largest arm the host describes (a six-link planar chain, Q = 18,
/// every option on, the longest sequence number) fits a frame: 445 bytes.
#[test]
fn largest_hello_fits() {
    use nalgebra::SVector;
    use tsmc_core::{Config, ParamBox};
    let mut cfg = Config::<f32, 6, 18>::with_paper_gains(SVector::repeat(0.25));
    cfg.options.boundary_layer = Some(SVector::repeat(1e-3));
    cfg.options.torque_limit = Some(SVector::repeat(100.0));
    cfg.options.projection = Some(ParamBox {
        lower: SVector::zeros(),
        upper: SVector::repeat(5.0),
    });
    let h = tsmc_proto::node::hello_of(&cfg, 1000, 10, 10);
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(u32::MAX, &Message::<6, 18>::Hello(h), &mut buf).unwrap();
    assert_eq!(n, 445);
    // and it reads back to the same configuration
    let mut got = Vec::new();
    Decoder::<6, 18>::new().feed_slice(&buf[..n], |r| got.push(r));
    match got.as_slice() {
        [Ok((_, Message::Hello(back)))] => {
            assert_eq!(tsmc_proto::node::config_of::<f32, 6, 18>(back), Some(cfg))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn malformed_inputs_are_errors() {
    let good = frame(3, &M::Heartbeat);
    // bad CRC: flip a payload bit (COBS code bytes left alone)
    let mut bad = good.clone();
    bad[2] ^= 0x01;
    assert!(matches!(
        decode_all(&bad)[..],
        [Err(DecodeError::Crc)] | [Err(DecodeError::Cobs)]
    ));
    // bad COBS: a code byte pointing past the end
    assert_eq!(decode_all(&[0x09, 0x01, 0x00]), [Err(DecodeError::Cobs)]);
    // too short
    assert_eq!(
        decode_all(&[0x02, 0x11, 0x00]),
        [Err(DecodeError::TooShort)]
    );
    // overlong: MAX_FRAME bytes without a delimiter, then a good frame is still read
    let mut long = vec![0x55; MAX_FRAME + 10];
    long.push(0);
    long.extend_from_slice(&good);
    let got = decode_all(&long);
    assert_eq!(got[0], Err(DecodeError::Overlong));
    assert!(got[1].is_ok());
    // unknown kind and wrong version: valid CRC over a bad tag
    for (tag, want) in [
        (0x2F, DecodeError::UnknownKind(0x0F)),
        (0x13, DecodeError::Version(1)),
    ] {
        let mut payload = vec![tag, 0x01];
        payload.extend_from_slice(&tsmc_proto::frame::CRC32.checksum(&payload).to_le_bytes());
        let mut enc = vec![0u8; 32];
        let n = ::cobs::encode(&payload, &mut enc);
        enc.truncate(n);
        enc.push(0);
        assert_eq!(decode_all(&enc), [Err(want)]);
    }
    // a measurement built for N = 3 does not parse as N = 2 (arrays have no length)
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(
        1,
        &Message::<3, 7>::Measurement(Measurement {
            time_us: 0,
            q: [0.0; 3],
            qd: [0.0; 3],
        }),
        &mut buf,
    )
    .unwrap();
    assert_eq!(decode_all(&buf[..n]), [Err(DecodeError::Body)]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Random bytes never panic; whatever decodes passed the CRC.
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode_all(&bytes);
    }

    /// Corrupting a valid frame (1–4 bytes changed, none made zero) is always caught:
    /// CRC-32 detects every burst of up to 32 bits; longer corruptions would slip past
    /// with probability 2⁻³² per frame, which these cases do not reach.
    #[test]
    fn corrupted_frames_are_rejected(
        which in 0usize..8,
        seq in any::<u32>(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..4),
    ) {
        let m = &all_messages()[which];
        let good = frame(seq, m);
        let mut bad = good.clone();
        let body = bad.len() - 1;
        let start = edits[0].0.index(body);
        for (k, (_, x)) in edits.iter().enumerate() {
            let i = (start + k) % body; // adjacent bytes: a burst of at most 32 bits
            bad[i] ^= x;
            if bad[i] == 0 { bad[i] = 1; }
        }
        prop_assume!(bad != good);
        let got = decode_all(&bad);
        prop_assert!(got.iter().all(|r| r.is_err()), "accepted a corrupted frame: {:?}", got);
        // and the decoder resynchronises on the next delimiter
        let mut stream = bad.clone();
        stream.extend_from_slice(&good);
        let got = decode_all(&stream);
        prop_assert_eq!(got.last().copied().unwrap().map(|(h, m)| (h.seq, m)), Ok((seq, *m)));
    }
}

/// The size range of every frame kind for N = 2, Q = 7, pinned (docs/PROTOCOL.md's
/// table): every varint at its shortest (seq 0, time 0, …) and at its longest (seq
/// 2³² − 1; time 2⁴⁰ µs = 12.7 days for the Measurement, a u64 can go to 10 bytes).
/// Below 254 bytes COBS adds exactly one byte, the delimiter one more.
#[test]
fn frame_sizes_for_every_kind() {
    let meas = |t| {
        M::Measurement(Measurement {
            time_us: t,
            q: [0.5, -0.25],
            qd: [1.0, 0.0],
        })
    };
    let tele = |ticks, stack| {
        M::Telemetry(Telemetry {
            s: [0.0; 2],
            e_f: 0.0,
            a_hat: [0.0; 7],
            step_ticks: ticks,
            stack_bytes: stack,
            period: [ticks; 4],
            overruns: ticks,
        })
    };
    let hello_of = |period, watchdog, every| {
        M::Hello(tsmc_proto::node::hello_of(
            &tsmc_core::Config::<f32, 2, 7>::paper(),
            period,
            watchdog,
            every,
        ))
    };
    let cmd = M::Command(Command {
        torque: [1.0, 2.0],
        status: 0,
    });
    let fault = M::Fault(Fault {
        code: FaultCode::Refused,
    });
    let reject = M::HelloReject(HelloReject {
        reason: RejectReason::Watchdog,
    });
    let max = u32::MAX;
    // every varint of a trajectory at its shortest (0) and its longest (u64::MAX)
    let traj = |x: u64| {
        M::Trajectory(Trajectory {
            offset: [0.0; 2],
            a0: [0.0; 2],
            a1: [0.0; 2],
            aw0: [0.0; 2],
            aw1: [0.0; 2],
            aww0: [0.0; 2],
            aww1: [0.0; 2],
            inc0: [x; 2],
            inc1: [x; 2],
            ph0: [x; 2],
            ph1: [x; 2],
        })
    };
    let geo = M::Geometry(Geometry {
        g: 9.81,
        lengths: [1.0, 0.7],
    });
    let cases: [(&str, usize, usize); 10] = [
        (
            "Measurement",
            frame(0, &meas(0)).len(),
            frame(max, &meas(1 << 40)).len(),
        ),
        ("Command", frame(0, &cmd).len(), frame(max, &cmd).len()),
        (
            "Telemetry",
            frame(0, &tele(0, 0)).len(),
            frame(max, &tele(max, max)).len(),
        ),
        (
            "Hello",
            frame(0, &hello_of(1, 1, 0)).len(),
            frame(max, &hello_of(max, u16::MAX, u16::MAX)).len(),
        ),
        (
            "HelloAck",
            frame(0, &M::HelloAck).len(),
            frame(max, &M::HelloAck).len(),
        ),
        (
            "HelloReject",
            frame(0, &reject).len(),
            frame(max, &reject).len(),
        ),
        ("Fault", frame(0, &fault).len(), frame(max, &fault).len()),
        (
            "Heartbeat",
            frame(0, &M::Heartbeat).len(),
            frame(max, &M::Heartbeat).len(),
        ),
        (
            "Trajectory",
            frame(0, &traj(0)).len(),
            frame(max, &traj(u64::MAX)).len(),
        ),
        ("Geometry", frame(0, &geo).len(), frame(max, &geo).len()),
    ];
    let want = [
        // 1 tag + 1–5 seq + 1–6 time + 4 f32 + 4 CRC + 2
        ("Measurement", 25, 34),
        ("Command", 17, 21),
        // 10 f32 (S, e_f, Â) and seven u32 varints (step, stack, four parts, overruns)
        ("Telemetry", 55, 87),
        ("Hello", 184, 196),
        ("HelloAck", 8, 12),
        ("HelloReject", 9, 13),
        ("Fault", 9, 13),
        ("Heartbeat", 8, 12),
        // 1 tag + 1–5 seq + 14 f32 + eight u64 varints of 1–10 bytes + 4 CRC + 2
        ("Trajectory", 72, 148),
        // 1 tag + 1–5 seq + 3 f32 (g, two lengths) + 4 CRC + 2
        ("Geometry", 20, 24),
    ];
    assert_eq!(cases, want);
    // the 64-bit time at its very longest (10 bytes): 4 more than at 2⁴⁰
    assert_eq!(frame(max, &meas(u64::MAX)).len(), 38);
}
