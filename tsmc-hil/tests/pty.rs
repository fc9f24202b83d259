//! Two processes over a pty pair, exactly as host and board would talk: this test is
//! the host (plant and runner), `tsmc-hil node --port <pty>` the board.

mod common;

use std::process::{Command, Stdio};
use std::sync::RwLock;
use std::time::Duration;

use tsmc_hil::link::hello_of;
use tsmc_hil::link::SerialLink;
use tsmc_hil::run::run;
use tsmc_hil::scenario::Scenario;
use tsmc_plant::TwoLinkArm;
use tsmc_proto::node::SineReference;

/// The real-time test runs alone (it takes this lock for writing, every other test of
/// this file for reading): its deadlines are the wall clock's, and the other tests'
/// processes on a 2-core machine made its host overrun a sixth of its periods in CI.
static WALL_CLOCK: RwLock<()> = RwLock::new(());

/// A shared hold on [`WALL_CLOCK`] (a test that panicked while holding it poisons
/// nothing that matters: the lock guards no data).
fn beside_others() -> std::sync::RwLockReadGuard<'static, ()> {
    WALL_CLOCK.read().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn two_processes_over_a_pty() {
    let _clock = beside_others();
    let (master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = serialport::SerialPort::name(&slave).expect("slave path");
    let child = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args(["node", "--port", &path, "--max-idle", "3"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn node");
    drop(slave); // the child holds its own handle now
                 // a session clock that crosses 2³² µs (4,294.967 s) a second in: the wire's time
                 // used to wrap there; started on the reference's state, so it tracks at once
    let mut scenario = Scenario::section4();
    scenario.duration = 2.0;
    scenario.decimate = 10;
    scenario.start_time = 4294.0;
    // a wall-clock watchdog on the other process: see command_line_host_over_a_pty
    scenario.link.watchdog_periods = 1000;
    let r = scenario
        .reference::<2>()
        .unwrap()
        .evaluate(scenario.start_time);
    scenario.initial.q = r.q.iter().copied().collect::<Vec<f64>>().into();
    scenario.initial.qd = r.qd.iter().copied().collect::<Vec<f64>>().into();
    let hello = hello_of(
        &scenario.config::<f32, 2, 7>().unwrap(),
        scenario.period,
        &scenario.link,
    );
    // give the child a moment to open the port, then handshake (retried inside)
    std::thread::sleep(Duration::from_millis(300));
    let mut link =
        SerialLink::new(master, hello, None, None, Duration::from_secs(5)).expect("handshake");
    let r = run(
        &scenario,
        TwoLinkArm::section4(),
        &mut link,
        &tsmc_hil::NoProgress,
    )
    .expect("run");
    drop(link);
    let out = child.wait_with_output().expect("node exit");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let l = r.summary.link_stats.clone().unwrap();
    assert_eq!(l.periods_without_command, 0, "{l:?}");
    assert_eq!(l.host_decode_errors, 0);
    assert_eq!(r.summary.non_finite_samples, 0);
    // the first 2 s: past the reaching phase, below the Section 4 run's 1 s level
    let e_end = r.rows.last().unwrap().e();
    assert!(e_end[0].abs() < 5e-3 && e_end[1].abs() < 5e-3, "{e_end:?}");
}

/// A Section 4 node served in this process on a pty's master side, until 3 s idle:
/// the slave's path, the slave itself — kept open until the end: with no slave open,
/// the master's reads fail (EIO) and the node would take that for the end of the
/// session — and the serving thread.
fn node_on_a_pty() -> (
    String,
    serialport::TTYPort,
    std::thread::JoinHandle<Result<tsmc_proto::NodeStats, tsmc_hil::Error>>,
) {
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = serialport::SerialPort::name(&slave).expect("slave path");
    let server = std::thread::spawn(move || {
        let s = Scenario::section4();
        tsmc_hil::link::serve(
            &mut master,
            s.reference::<2>().unwrap(),
            s.arm.g(),
            Duration::from_secs(3),
        )
    });
    (path, slave, server)
}

/// The other way round: the command-line host (`--link serial --port`) against a node
/// served in this process on the pty's master side.
#[test]
fn command_line_host_over_a_pty() {
    let _clock = beside_others();
    let (path, _keep, server) = node_on_a_pty();
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args([
            "--link",
            "serial",
            "--port",
            &path,
            "--duration",
            "1",
            "--decimate",
            "10",
            // the node here ticks its watchdog by the wall clock, and a lock-step host
            // on a loaded 2-core machine can pause longer than 10 ms between two
            // measurements (seen with other tests running); the watchdog is tested on
            // its own (tsmc-proto/tests/node.rs, tests/link.rs)
            "--set",
            "link.watchdog_periods=1000",
            "--no-plots",
            "--quiet",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .expect("host");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("link serial"), "{text}");
    let stats = server.join().expect("server thread").expect("serve");
    assert_eq!(stats.steps, 1000, "{stats:?}");
    assert_eq!(stats.decode_errors(), 0);
}

/// A node that latches a fault mid-run (a measurement whose time jumps 2 s ahead) is
/// recovered by the serial host: it sees the FAULT bit, sends a Hello before its next
/// measurement, and control resumes. The port is an in-process node, so the test can
/// alter one frame on its way.
#[test]
fn serial_host_recovers_from_a_latched_fault() {
    let _clock = beside_others();
    use std::collections::VecDeque;
    use std::io::{Read, Write};
    use tsmc_core::{SumOfSines, TwoLink};
    use tsmc_proto::{encode, Decoder, Message, Node, Outbox, MAX_FRAME};

    struct NodePort {
        node: Node<f32, TwoLink<f32>, SineReference<2, 2>, 2, 7>,
        decoder: Decoder<2, 7>,
        inbox: VecDeque<u8>,
        measurements: usize,
    }
    impl Write for NodePort {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            let mut frames = Vec::new();
            self.decoder.feed_slice(bytes, |r| frames.push(r));
            for (h, m) in frames.into_iter().flatten() {
                let m = match m {
                    Message::Measurement(mut x) => {
                        self.measurements += 1;
                        if self.measurements == 1000 {
                            x.time_us += 2_000_000; // the jump
                        }
                        Message::Measurement(x)
                    }
                    other => other,
                };
                let mut buf = [0u8; MAX_FRAME];
                let n = encode(h.seq, &m, &mut buf).unwrap();
                let mut out = Outbox::new();
                self.node.receive(&buf[..n], &mut out);
                self.inbox.extend(out.iter());
            }
            Ok(bytes.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    // in memory, a read never waits: there is nothing to bound
    impl tsmc_hil::link::Port for NodePort {
        fn wait_at_most(&mut self, _: Duration) -> std::io::Result<()> {
            Ok(())
        }
    }
    impl Read for NodePort {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            match self.inbox.pop_front() {
                Some(b) => {
                    buf[0] = b;
                    Ok(1)
                }
                None => Err(std::io::ErrorKind::TimedOut.into()),
            }
        }
    }
    let mut scenario = Scenario::section4();
    scenario.duration = 3.0;
    let port = NodePort {
        node: Node::new(
            TwoLink { g: 9.81 },
            SineReference::new(SumOfSines::section4()),
        ),
        decoder: Decoder::new(),
        inbox: VecDeque::new(),
        measurements: 0,
    };
    let hello = hello_of(
        &scenario.config::<f32, 2, 7>().unwrap(),
        scenario.period,
        &scenario.link,
    );
    let mut link = SerialLink::new(port, hello, None, None, Duration::from_secs(1)).unwrap();
    let r = run(
        &scenario,
        TwoLinkArm::section4(),
        &mut link,
        &tsmc_hil::NoProgress,
    )
    .unwrap();
    let l = r.summary.link_stats.clone().unwrap();
    assert_eq!(
        l.handshakes, 2,
        "one handshake to start, one to recover: {l:?}"
    );
    assert_eq!(l.periods_without_command, 0, "{l:?}");
    // the faulted period got the safe torque; the next ones are controlled again
    assert_eq!(r.rows[999].tau(), [0.0, 0.0]);
    assert!(r.rows[1001].tau()[0] != 0.0);
    assert_eq!(r.summary.outcome.status, tsmc_hil::run::Status::Ok);
    let e_end = r.rows.last().unwrap().e();
    assert!(e_end[0].abs() < 5e-3 && e_end[1].abs() < 5e-3, "{e_end:?}");
}

/// `tsmc-hil node` (two joints, seven parameters) over a pty answers a Hello for a
/// three-link arm with a HelloReject naming the joints, and one with `watchdog_periods
/// = 0` with its reason — a client built for another arm gets a reason, not silence.
#[test]
fn node_over_a_pty_rejects_hellos_with_the_reason() {
    let _clock = beside_others();
    use std::io::{Read, Write};
    use tsmc_proto::{encode, Decoder, Message, RejectReason, MAX_FRAME};
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = serialport::SerialPort::name(&slave).expect("slave path");
    let mut child = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args(["node", "--port", &path, "--max-idle", "2"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn node");
    drop(slave);
    std::thread::sleep(Duration::from_millis(300));
    serialport::SerialPort::set_timeout(&mut master, Duration::from_millis(50)).unwrap();
    let mut ask = |frame: &[u8]| -> Option<RejectReason> {
        master.write_all(frame).unwrap();
        let mut d = Decoder::<2, 7>::new();
        let t0 = std::time::Instant::now();
        let mut b = [0u8; 64];
        while t0.elapsed() < Duration::from_secs(3) {
            if let Ok(n) = master.read(&mut b) {
                for &x in &b[..n] {
                    if let Some(Ok((_, Message::HelloReject(r)))) = d.feed(x) {
                        return Some(r.reason);
                    }
                }
            }
        }
        None
    };
    let mut buf = [0u8; MAX_FRAME];
    let cfg3 = tsmc_core::Config::<f32, 3, 9>::with_paper_gains(nalgebra::SVector::repeat(0.1));
    let h3 = Message::<3, 9>::Hello(tsmc_proto::node::hello_of(&cfg3, 1000, 10, 0));
    let n = encode(1, &h3, &mut buf).unwrap();
    assert_eq!(ask(&buf[..n]), Some(RejectReason::Joints));
    let h0 = Message::<2, 7>::Hello(tsmc_proto::node::hello_of(
        &tsmc_core::Config::<f32, 2, 7>::paper(),
        1000,
        0,
        0,
    ));
    let n = encode(2, &h0, &mut buf).unwrap();
    assert_eq!(ask(&buf[..n]), Some(RejectReason::Watchdog));
    drop(master);
    let _ = child.wait();
}

/// Real time (`--realtime`): 3 s against a node on a pty, the plant paced to the wall
/// clock. Checked for plausibility, not against an absolute time: every period is
/// accounted for (on time + missed = periods = steps; a late command is one that missed
/// its period), the node stepped once a period it received, the send lag is
/// non-negative and its median within a period (the host kept its clock: with an
/// absolute deadline a period begun late is still sent at its deadline plus the delay),
/// on-time latencies lie within the period by definition, and when at most a third of the
/// periods were missed the arm tracks (max |e| after 1 s below 2e-2 rad). The summary
/// table reports it and realtime.png is written. Whether the deadlines are met depends
/// on the machine's load (on this project's shared 2-core machines the same code meets
/// them in one run and misses two thirds of them in the next); the exit status must then
/// be the summary's (`link_failed`, or `diverged` when the late torques lost the arm),
/// never `ok`.
#[test]
fn realtime_run_against_a_node_on_a_pty() {
    let _alone = WALL_CLOCK.write().unwrap_or_else(|e| e.into_inner());
    let (path, _keep, server) = node_on_a_pty();
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args([
            "--link",
            "serial",
            "--port",
            &path,
            "--realtime",
            "--duration",
            "3",
        ])
        .args(["--decimate", "10", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .expect("host");
    let node = server.join().expect("server thread").expect("serve");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let rt = &summary["link_stats"]["realtime"];
    let n = |k: &str| rt[k].as_u64().unwrap();
    let f = |k: &str| rt[k].as_f64().unwrap();
    // the outcome depends on the machine (a loaded 2-core machine misses 1 ms
    // deadlines); what must hold whatever the load: the exit status is the summary's,
    // it is ok unless periods were missed, and every period is accounted for
    let status = summary["status"].as_str().unwrap().to_owned();
    let code = out.status.code().unwrap();
    let want = match status.as_str() {
        "ok" => 0,
        "link_failed" => 5,
        "diverged" => 3,
        other => panic!("status {other}: {}", String::from_utf8_lossy(&out.stderr)),
    };
    assert_eq!(
        code,
        want,
        "{status}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    if status != "ok" {
        assert!(n("missed") > 0, "{status} with every period on time: {rt}");
    }
    if status == "link_failed" {
        assert!(n("missed") * 2 > n("periods"), "{rt}");
    }
    // a diverged run stops at the period that lost the arm
    if status == "diverged" {
        assert!(n("periods") <= 3000, "{rt}");
    } else {
        assert_eq!(n("periods"), 3000, "{rt}");
    }
    assert_eq!(n("on_time") + n("missed"), n("periods"), "{rt}");
    // a late command answers a missed period, unless the node's watchdog tripped: a
    // latched node sends its WATCHDOG command every tick, measured or not
    if node.watchdog_trips == 0 {
        assert!(n("late_commands") <= n("missed"), "{rt} {node:?}");
    }
    // a node whose watchdog tripped refused measurements until the next Hello
    if node.watchdog_trips == 0 && status != "diverged" {
        assert_eq!(node.steps, 3000, "{node:?}");
    } else {
        assert!(u64::from(node.steps) <= n("periods"), "{node:?}");
    }
    assert!(f("send_lag_p50") >= 0.0, "{rt}");
    if status == "ok" {
        // the host kept its clock (a host that overran its own periods did not)
        assert!(f("send_lag_p50") < 1e-3, "{rt}");
    }
    assert!(f("send_lag_max") >= f("send_lag_p99") && f("send_lag_p99") >= f("send_lag_p50"));
    // within its period: a command completed after the period's end counts as late
    // (10 µs: the gap between the deadline check and the latency's clock read)
    assert!(f("latency_max") <= 1e-3 + 1e-5, "{rt}");
    assert!(rt["realtime_priority"].is_boolean());
    if !rt["realtime_priority"].as_bool().unwrap() {
        assert!(rt["priority_note"].as_str().unwrap().contains("SCHED_FIFO"));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("real time: {} periods", n("periods"))),
        "{text}"
    );
    if n("missed") * 3 <= n("periods") {
        // within 3× of the lock-step Section 4 run's worse joint (7.6e-3 rad, README):
        // the torque reaches the arm a latency into each period instead of at its start,
        // and a missed period holds the last torque a period longer (seen on this
        // project's 2-core VM: 4–8e-3 rad with 16–35 % missed; 2.65e-2 with 48 % missed,
        // hence the bound is checked only up to a third)
        for j in summary["joints"].as_array().unwrap() {
            let e = j["max_abs_error_after_1s"].as_f64().unwrap();
            assert!(e < 2e-2, "{e}: {rt}");
        }
    }
    assert!(dir.path().join("realtime.png").exists());
}

/// `--realtime` on a path that runs in virtual time (ideal, emulated) is refused with
/// the reason, before anything runs (the firmware under QEMU runs free with it:
/// `tests/pil.rs`).
#[test]
fn realtime_elsewhere_is_refused() {
    let _clock = beside_others();
    for link in [&["--link", "ideal"][..], &["--link", "uart"][..]] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
            .args(link)
            .args(["--realtime", "--duration", "0.1", "--quiet", "--out"])
            .arg(dir.path())
            .output()
            .expect("host");
        assert!(!out.status.success(), "{link:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--realtime needs --link serial"),
            "{link:?}: {err}"
        );
        assert!(!dir.path().join("summary.json").exists());
    }
}

/// A node served in this process ([`node_on_a_pty`]) and the host's end of its pty,
/// opened at 921,600 baud with reads bounded to 1 ms; the slave kept open, and the
/// serving thread.
fn port_to_a_node() -> (
    serialport::TTYPort,
    serialport::TTYPort,
    std::thread::JoinHandle<Result<tsmc_proto::NodeStats, tsmc_hil::Error>>,
) {
    let (path, keep, server) = node_on_a_pty();
    let port = serialport::new(&path, 921_600)
        .timeout(Duration::from_millis(1))
        .open_native()
        .expect("open the pty");
    (port, keep, server)
}

/// The node server keeps its period when nothing arrives (it used to wait out the
/// port's 10 ms read timeout and then run the missed ticks in a burst): with
/// `watchdog_periods = 5` at 1 ms, the watchdog's Fault arrives between 5 and 7 ms after
/// the last measurement (it trips at the sixth tick after it: 5–6 ms, plus one period
/// for the scheduler of a shared 2-core VM), and the latched WATCHDOG Commands arrive
/// one a tick — their median spacing within 0.3 ms of the period (a burst gives a
/// median near 0). Medians over 5 trips, each recovered by one Hello whose answer is
/// the HelloAck alone (no stale WATCHDOG, no re-trip before the next measurement).
#[test]
fn node_server_keeps_its_period_when_the_line_is_idle() {
    use std::io::{Read, Write};
    use std::time::Instant;
    use tsmc_proto::{Decoder, Message};
    let _alone = WALL_CLOCK.write().unwrap_or_else(|e| e.into_inner());
    let (mut port, _keep, server) = port_to_a_node();
    let mut scenario = Scenario::section4();
    scenario.link.watchdog_periods = 5;
    let hello = tsmc_hil::link::hello_bytes(hello_of(
        &scenario.config::<f32, 2, 7>().unwrap(),
        scenario.period,
        &scenario.link,
    ))
    .unwrap();
    let mut decoder = Decoder::<2, 7>::new();
    // every frame that arrives within `for_`, with its arrival time
    let mut read_for = |port: &mut serialport::TTYPort, for_: Duration| {
        let end = Instant::now() + for_;
        let mut got = Vec::new();
        let mut buf = [0u8; 256];
        while Instant::now() < end {
            if let Ok(n) = port.read(&mut buf) {
                let at = Instant::now();
                for &b in &buf[..n] {
                    if let Some(Ok((_, m))) = decoder.feed(b) {
                        got.push((at, m));
                    }
                }
            }
        }
        got
    };
    let (mut trips, mut spacings) = (Vec::new(), Vec::new());
    let mut seq = 0u32;
    for trial in 0..5 {
        port.write_all(&hello).unwrap();
        let answer = read_for(&mut port, Duration::from_millis(30));
        let messages: Vec<_> = answer.iter().map(|(_, m)| m).collect();
        // the Hello's answer is the HelloAck and nothing after it (no stale WATCHDOG,
        // no re-trip); before it may come the latched WATCHDOG Commands of ticks the
        // node ran before it read the Hello (the tick and the write race on the pty)
        let ack = messages.iter().position(|m| matches!(m, Message::HelloAck));
        assert!(
            ack == Some(messages.len() - 1)
                && messages[..messages.len() - 1].iter().all(
                    |m| matches!(m, Message::Command(c) if c.status == tsmc_proto::status::WATCHDOG)
                ),
            "trial {trial}: {messages:?}"
        );
        seq += 1;
        let m = Message::<2, 7>::Measurement(tsmc_proto::Measurement {
            time_us: 1000 * u64::from(seq),
            q: [0.0, 0.0],
            qd: [0.0, 0.0],
        });
        port.write_all(&tsmc_hil::link::frame_bytes(seq, &m))
            .unwrap();
        let sent = Instant::now();
        let got = read_for(&mut port, Duration::from_millis(40));
        let (trip, spacing) =
            common::watchdog_trip(&got, sent, &format!("trial {trial}, in 40 ms"));
        trips.push(trip);
        spacings.extend(spacing);
    }
    drop(port);
    server.join().expect("server thread").expect("serve");
    let trip = common::median(&mut trips);
    assert!(
        (5e-3..=7e-3).contains(&trip),
        "trip after {trip} s: {trips:?}"
    );
    let spacing = common::median(&mut spacings);
    assert!((0.7e-3..=1.3e-3).contains(&spacing), "spacing {spacing} s");
}

/// The time-triggered node (`link.node_step = "timer"`, the Hello's sampled bit) answers
/// at its next control tick, so a lock-step round trip is one period at most plus the
/// pty's and the scheduler's time — it used to be about 10 ms at a 1 ms period (the
/// ticks ran in bursts of the port's read timeout). In lock step each measurement
/// arrives just after the tick that sent the previous Command, so the round trip is
/// close to the whole period: 400 of them, the median below 1.2 ms (the period plus
/// 0.2 ms for the pty and the thread's wake-up; 0.97–1.03 ms in 8 runs here; a burst
/// timer gives 10 ms). Only medians are asserted: this VM is descheduled for about
/// 10 ms some 25 times a second even idle (a busy loop's clock gaps), which sets every
/// tail. Every measurement is answered by its own Command with its seq.
///
/// Then 1,000 measurements paced at 1 kHz by the host's clock, half a period out of
/// phase with the node's ticks: the Commands come one a tick (median spacing within
/// 0.3 ms of the period; a burst gives about 0), every measurement is either stepped
/// once or overwritten (counted), and the overwritten ones are the host's doing — a
/// measurement sent more than half a period late shares a tick with the next: at
/// most the late sends plus 5 % (the node's own late ticks) are overwritten.
#[test]
fn time_triggered_node_answers_within_a_period() {
    use std::io::{Read, Write};
    use std::time::Instant;
    use tsmc_proto::{Decoder, Message};
    let _alone = WALL_CLOCK.write().unwrap_or_else(|e| e.into_inner());
    let (mut port, _keep, server) = port_to_a_node();
    let mut scenario = Scenario::section4();
    scenario.link.node_step = tsmc_hil::link::NodeStep::Timer;
    scenario.link.watchdog_periods = 50;
    let hello = hello_of(
        &scenario.config::<f32, 2, 7>().unwrap(),
        scenario.period,
        &scenario.link,
    );
    assert_ne!(hello.options & tsmc_proto::options::SAMPLED, 0);
    port.write_all(&tsmc_hil::link::hello_bytes(hello).unwrap())
        .unwrap();
    let mut decoder = Decoder::<2, 7>::new();
    let mut buf = [0u8; 256];
    let mut queue = std::collections::VecDeque::new();
    // the next decoded message (its arrival, seq, message) within `within`, or None
    let mut next = |port: &mut serialport::TTYPort, within: Duration| {
        let end = Instant::now() + within;
        loop {
            if let Some(m) = queue.pop_front() {
                return Some(m);
            }
            // blocked in the read until the bound, not spinning: a spinning host takes
            // the core that the pty's delivery and the node need
            let left = end.saturating_duration_since(Instant::now());
            serialport::SerialPort::set_timeout(port, left.max(Duration::from_micros(1))).unwrap();
            if let Ok(n) = port.read(&mut buf) {
                let at = Instant::now();
                for &b in &buf[..n] {
                    if let Some(Ok((h, m))) = decoder.feed(b) {
                        queue.push_back((at, (h.seq, m)));
                    }
                }
            } else if Instant::now() >= end {
                return None;
            }
        }
    };
    assert!(
        matches!(
            next(&mut port, Duration::from_millis(200)),
            Some((_, (_, Message::HelloAck)))
        ),
        "no HelloAck"
    );
    let measurement = |seq: u32| {
        tsmc_hil::link::frame_bytes(
            seq,
            &Message::<2, 7>::Measurement(tsmc_proto::Measurement {
                time_us: 1000 * u64::from(seq),
                q: [0.0, 0.0],
                qd: [0.0, 0.0],
            }),
        )
    };
    let (mut rtts, mut last_tick) = (Vec::new(), Instant::now());
    for seq in 1..=400u32 {
        port.write_all(&measurement(seq)).unwrap();
        let sent = Instant::now();
        loop {
            match next(&mut port, Duration::from_millis(100)) {
                Some((at, (s, Message::Command(c)))) => {
                    assert_eq!((s, c.status & tsmc_proto::status::WATCHDOG), (seq, 0));
                    rtts.push((at - sent).as_secs_f64());
                    last_tick = at;
                    break;
                }
                Some((_, (_, Message::Telemetry(_)))) => {}
                other => panic!("measurement {seq}: {other:?}"),
            }
        }
    }
    rtts.sort_by(f64::total_cmp);
    let (p50, p90, p99) = (rtts[200], rtts[360], rtts[396]);
    println!("lock-step round trip at 1 ms: p50 {p50:.6} s, p90 {p90:.6} s, p99 {p99:.6} s");
    assert!(p50 < 1.2e-3, "median round trip {p50} s");
    // paced: a measurement every millisecond by the host's clock, read meanwhile, half
    // a period out of phase with the node's ticks (the last Command left at a tick) —
    // as a host paced beside a time-triggered drive should be: in phase, the
    // measurements' jitter straddles the tick and every other one may be overwritten
    let start = last_tick + Duration::from_micros(1500);
    let mut commands = 0u32;
    let (mut arrivals, mut late) = (Vec::new(), 0u32);
    for k in 0..1000u32 {
        let due = start + Duration::from_micros(1000 * u64::from(k));
        while let Some((at, (_, m))) =
            next(&mut port, due.saturating_duration_since(Instant::now()))
        {
            if matches!(m, Message::Command(_)) {
                commands += 1;
                arrivals.push(at);
            }
        }
        late += u32::from(Instant::now() > due + Duration::from_micros(500));
        port.write_all(&measurement(401 + k)).unwrap();
    }
    while let Some((_, (_, m))) = next(&mut port, Duration::from_millis(20)) {
        commands += u32::from(matches!(m, Message::Command(_)));
    }
    let mut spacing: Vec<f64> = arrivals
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64())
        .collect();
    spacing.sort_by(f64::total_cmp);
    let spacing = spacing[spacing.len() / 2];
    drop(port);
    let stats = server.join().expect("server thread").expect("serve");
    println!(
        "paced at 1 kHz: {commands} Commands (median spacing {spacing:.6} s), {} overwritten, \
         {late} sent over half a period late",
        stats.overwritten
    );
    assert_eq!(stats.overwritten + commands, 1000, "{stats:?}");
    assert!((0.7e-3..=1.3e-3).contains(&spacing), "spacing {spacing} s");
    assert!(stats.overwritten <= late + 50, "{stats:?}, {late} late");
}
