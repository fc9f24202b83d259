//! Loud edges: every class of bad input refused with its field named, failed runs
//! reported as failed, interrupted work kept, sessions past the old 32-bit limits.

use std::path::Path;
use std::process::{Command, Output};

use tsmc_hil::run::Status;
use tsmc_hil::run::{run_with, LinkKind};
use tsmc_hil::scenario::Scenario;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
}

fn run_cli(args: &[&str], out: &Path) -> Output {
    bin()
        .args(args)
        .args(["--quiet", "--no-plots", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

/// One row a case, several a class: the arguments and what the error must name.
/// Each must exit non-zero without a panic, name the field (and so the rule's
/// subject), and leave no output folder that looks like a success.
#[test]
fn invalid_inputs_are_refused_naming_the_field() {
    let cases: &[(&str, &[&str], &str)] = &[
        // physical parameters: non-positive, non-finite
        ("mass", &["--set", "arm.m1=-2"], "`arm.m1`: -2 kg given"),
        ("mass zero", &["--set", "arm.m2=0"], "`arm.m2`"),
        ("length", &["--set", "arm.l1=0"], "`arm.l1`"),
        ("inertia", &["--set", "arm.i2=-0.1"], "`arm.i2`"),
        ("com off the link", &["--set", "arm.lc1=1.5"], "`arm.lc1`"),
        ("nan mass", &["--set", "arm.m1=nan"], "`arm.m1`: NaN"),
        ("inf gravity", &["--set", "arm.g=inf"], "`arm.g`"),
        // initial state and reference
        (
            "nan initial",
            &["--set", "initial.q=[nan, 0.0]"],
            "`initial.q[0]`",
        ),
        ("inf velocity", &["--set", "initial.qd=inf"], "`initial.qd`"),
        (
            "nan reference",
            &["--set", "reference.offset=[0.1, nan]"],
            "`reference.offset[1]`",
        ),
        (
            "inf amplitude",
            &["--set", "reference.amplitude=[[inf, 0.3], [0.5, 0.5]]"],
            "`reference.amplitude[0][0]`",
        ),
        // link probabilities and times
        (
            "drop > 1",
            &["--set", "link.drop=1.5"],
            "`link.drop`: 1.5 given, must be in [0, 1]",
        ),
        (
            "corrupt < 0",
            &["--set", "link.corrupt=-0.1"],
            "`link.corrupt`",
        ),
        (
            "latency < 0",
            &["--set", "link.latency=-1e-6"],
            "`link.latency`",
        ),
        ("jitter inf", &["--set", "link.jitter=inf"], "`link.jitter`"),
        (
            "compute < 0",
            &["--set", "link.compute=-1"],
            "`link.compute`",
        ),
        (
            "outage < 0",
            &["--set", "link.outage_length=-1"],
            "`link.outage_length`",
        ),
        (
            "bits 0",
            &["--set", "link.bits_per_byte=0"],
            "`link.bits_per_byte`",
        ),
        (
            "watchdog 0",
            &["--set", "link.watchdog_periods=0"],
            "`link.watchdog_periods`",
        ),
        ("policy", &["--set", "link.late_policy=\"later\""], "later"),
        // plant and sensor
        (
            "noise < 0",
            &["--set", "sensor.position_noise=-1"],
            "`sensor.position_noise`",
        ),
        (
            "payload < 0",
            &["--set", "plant.payload={time=1.0, mass=-1.0}"],
            "`plant.payload.mass`",
        ),
        (
            "torque limit < 0",
            &["--set", "plant.torque_limit=-1"],
            "`plant.torque_limit`",
        ),
        (
            "coulomb < 0",
            &["--set", "plant.coulomb=-0.1"],
            "`plant.coulomb`",
        ),
        // unknown keys in every table
        (
            "unknown arm key",
            &["--set", "arm.mass=1"],
            "`arm.mass`: is not a scenario key (the nearest is `arm.m1`",
        ),
        (
            "unknown payload key",
            &["--set", "plant.payload={time=1.0, mass=1.0, at=2}"],
            "unknown field `at`",
        ),
        (
            "unknown link key",
            &["--set", "link.speed=1"],
            "`link.speed`: is not a scenario key",
        ),
        (
            "unknown top key",
            &["--set", "durations=1"],
            "`durations`: is not a scenario key (the nearest is `duration`",
        ),
        // a value of the wrong kind, named with its rule, never a line of a document
        // the user did not write (the re-serialised scenario)
        (
            "text for a number",
            &["--set", "duration=abc"],
            "`duration`: the text \"abc\" given, must be > 0",
        ),
        (
            "a list for a number",
            &["--set", "duration=[1,2]"],
            "`duration`: a list given, must be > 0",
        ),
        (
            "out of f64's range",
            &["--set", "duration=1e400"],
            "`duration`: the text \"1e400\" given",
        ),
        (
            "two equals signs",
            &["--set", "duration=3=4"],
            "`duration`: the text \"3=4\" given",
        ),
        (
            "a non-finite entry by its index",
            &["--set", "controller.k=[1, nan]"],
            "`controller.k[1]`: NaN given",
        ),
        (
            "a negative whole number",
            &["--set", "link.seed=-1"],
            "`link.seed`: -1 given, must be a whole number ≥ 0",
        ),
        (
            "a fraction for a whole number",
            &["--set", "decimate=1.5"],
            "`decimate`: 1.5 given, must be a whole number ≥ 1",
        ),
        (
            "a pair with an extra entry (was truncated silently)",
            &["--set", "controller.p=[13, 15, 17]"],
            "`controller.p`: 2 entries expected (an odd ratio z1/z2), 3 given",
        ),
        (
            "a huge number in exponent form",
            &["--set", "duration=1e300"],
            "`duration`: 1e300 s given",
        ),
        // controller, named as the user wrote it
        (
            "gain",
            &["--set", "controller.k=[1.0, -2.0]"],
            "`controller.k[1]`: -2 given",
        ),
        ("rho flag", &["--rho", "nan"], "`controller.rho`"),
        ("gamma", &["--gamma=-1"], "`controller.gamma`"),
        ("ratio", &["--set", "controller.p=[2, 3]"], "`controller.p`"),
        (
            "floor",
            &["--set", "controller.error_floor=0"],
            "`controller.error_floor`",
        ),
        // time, period and the machine's limits
        (
            "period > max_dt",
            &["--period", "2", "--duration", "10"],
            "`period`",
        ),
        (
            "period > duration",
            &["--period", "0.5", "--duration", "0.1"],
            "`period`",
        ),
        ("duration nan", &["--duration", "nan"], "`duration`"),
        ("duration huge", &["--duration", "1e9"], "`duration`"),
        (
            "substep tiny",
            &["--set", "plant.max_substep=1e-9"],
            "`plant.max_substep`",
        ),
        ("decimate 0", &["--decimate", "0"], "`decimate`"),
        (
            "trace too large for memory",
            &["--duration", "2e6"],
            "`decimate`: 1 given: the trace of",
        ),
        // the command line itself
        (
            "max idle nan",
            &["node", "--max-idle=nan", "--port", "/dev/null"],
            "--max-idle",
        ),
        (
            "max idle inf",
            &["node", "--max-idle=inf", "--port", "/dev/null"],
            "--max-idle",
        ),
        (
            "max idle huge",
            &["node", "--max-idle=1e30", "--port", "/dev/null"],
            "--max-idle",
        ),
        (
            "max idle < 0",
            &["node", "--max-idle=-1", "--port", "/dev/null"],
            "--max-idle",
        ),
        (
            "huge grid",
            &["sweep", "--vary", "controller.rho=0:1:100000000"],
            "100000000 values",
        ),
        (
            "board",
            &["--controller", "qemu", "--board", "f999"],
            "`f999` is not a board",
        ),
        (
            "reference too fast for a node",
            &[
                "--controller",
                "qemu",
                "--precision",
                "f32",
                "--set",
                "reference.omega=[[4e6, 0.1], [0.9, 0.1]]",
            ],
            "reference.omega",
        ),
        (
            "cell limit",
            &[
                "sweep",
                "--vary",
                "controller.rho=0.1,0.2",
                "--cell-limit=-1",
            ],
            "--cell-limit",
        ),
    ];
    for (name, args, want) in cases {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let o = run_cli(args, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: accepted ({args:?})");
        assert!(!err.contains("panicked"), "{name}: panic: {err}");
        // nothing quotes the re-serialised scenario (its lines are in no file) and no
        // Rust type name reaches the user
        for leak in [
            "TOML parse error",
            "expected f64",
            "expected u32",
            "expected u64",
            "expected struct",
        ] {
            assert!(!err.contains(leak), "{name}: `{leak}` in {err}");
        }
        assert!(
            err.contains(want),
            "{name}: error does not name `{want}`: {err}"
        );
        assert!(
            !out.join("summary.json").exists() && !out.join("sweep.csv").exists(),
            "{name}: an output folder was left behind"
        );
    }
}

/// A run that loses the arm exits non-zero, says so on its first line with the time,
/// and writes its outputs marked `diverged`; its metrics are not zeros.
#[test]
fn diverged_run_says_so() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["--rho", "1e4", "--duration", "3"][..],
        &["--set", "initial.qd=[1e3, 0.0]", "--duration", "3"][..],
        &["--period", "0.05", "--duration", "10"][..],
    ] {
        let o = run_cli(args, dir.path());
        assert_eq!(o.status.code(), Some(3), "{args:?}");
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.starts_with("RUN DIVERGED"), "{args:?}: {stdout}");
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(j["status"], "diverged", "{args:?}");
        assert!(j["status_time"].as_f64().is_some());
        // the error after 1 s: no data (null) or a real number, never a 0 that reads
        // as perfect tracking
        for joint in j["joints"].as_array().unwrap() {
            let m = &joint["max_abs_error_after_1s"];
            assert!(m.is_null() || m.as_f64().unwrap() > 0.0, "{args:?}: {m}");
            assert!(joint["settle_time_1e3"].is_null(), "{args:?}");
        }
    }
}

/// A window without samples is `null` (a 2 s run has no "RMS after 5 s"), and a good
/// run's status is `ok` with exit 0.
#[test]
fn empty_window_is_null_and_ok_is_ok() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_cli(&["--duration", "2", "--link", "ideal"], dir.path());
    assert!(o.status.success());
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["status"], "ok");
    assert!(j["joints"][0]["rms_error_after_5s"].is_null());
    assert!(j["joints"][0]["max_abs_error_after_1s"].as_f64().unwrap() > 0.0);
}

/// A run into a folder of an earlier one replaces every file: the figures of an
/// earlier run with plots do not stay beside a later run without them.
#[test]
fn outputs_never_mix_two_runs() {
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["--duration", "1", "--decimate", "50", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(dir.path().join("fig2_tracking_errors.png").exists());
    let o = run_cli(&["--duration", "1"], dir.path());
    assert!(o.status.success());
    assert!(dir.path().join("summary.json").exists());
    assert!(!dir.path().join("fig2_tracking_errors.png").exists());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// A run refused before it starts says that the earlier run's files in its output
/// folder are left untouched (they are not this run's).
#[test]
fn a_refused_run_names_the_earlier_files_it_left() {
    let dir = tempfile::tempdir().unwrap();
    assert!(run_cli(&["--duration", "1"], dir.path()).status.success());
    let o = run_cli(&["--set", "arm.m1=-1"], dir.path());
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("left untouched: trace.csv, summary.json"),
        "{err}"
    );
}

/// Ctrl-C during a sweep keeps every finished row and marks the sweep interrupted;
/// `--resume` finishes it to the same bytes as an uninterrupted sweep.
#[test]
fn interrupted_sweep_keeps_rows_and_resumes_identically() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    let part = dir.path().join("part");
    let args = [
        "sweep",
        "--vary",
        "controller.rho=0.05:0.5:30",
        "--duration",
        "30",
    ];
    assert!(run_cli(&args, &full).status.success());
    let child = bin()
        .args(args)
        .args(["--quiet", "--no-plots", "--out"])
        .arg(&part)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // let a few runs finish (each is ~20-40 ms here), then interrupt
    let csv = part.join("sweep.csv");
    let t0 = std::time::Instant::now();
    while t0.elapsed().as_secs() < 60 {
        let lines = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if lines >= 3 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(part.join("sweep.json")).unwrap()).unwrap();
    let kept = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    if o.status.code() == Some(130) {
        assert_eq!(side["state"], "interrupted");
        assert!(kept >= 2, "finished rows were lost: {kept}");
        assert!(String::from_utf8_lossy(&o.stdout).contains("SWEEP INTERRUPTED"));
    } else {
        // the sweep finished before the signal landed: nothing to resume, but the
        // file must be complete
        assert_eq!(o.status.code(), Some(0));
        assert_eq!(side["state"], "complete");
    }
    let r = run_cli(&[&args[..], &["--resume"]].concat(), &part);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(full.join("sweep.csv")).unwrap(),
        "a resumed sweep must equal an uninterrupted one"
    );
    // a resume of another sweep is refused
    let other = run_cli(
        &[
            "sweep",
            "--vary",
            "controller.rho=0.05:0.5:31",
            "--duration",
            "30",
            "--resume",
        ],
        &part,
    );
    assert!(!other.status.success());
    assert!(String::from_utf8_lossy(&other.stderr).contains("another sweep"));
}

/// A value on a sweep's axis that its key's rule refuses stops the sweep before any
/// run, naming the key and the entry (as a study from a file or Python does); a run
/// that fails while it runs (here: diverges) is recorded with its reason and the rest
/// go on.
#[test]
fn a_failed_cell_does_not_stop_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_cli(
        &[
            "sweep",
            "--vary",
            "link.drop=0.5,1.5,0.1",
            "--duration",
            "2",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`link.drop`") && err.contains("value 1 is refused"),
        "{err}"
    );
    assert!(!dir.path().join("sweep.csv").exists(), "no run was made");
    // λ = 1e4 diverges within the run; the other values run to the end
    let o = run_cli(
        &[
            "sweep",
            "--vary",
            "controller.lambda=1,1e4,2",
            "--duration",
            "2",
        ],
        dir.path(),
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "a sweep with a failed run is not a success"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("run 1 (10000): diverged"), "{err}");
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    assert!(csv.lines().nth(2).unwrap().contains(",diverged,"), "{csv}");
    assert!(csv.lines().nth(3).unwrap().contains(",ok,"), "{csv}");
}

/// Sessions past 2³² µs (71.6 minutes) run on the ideal and the emulated link: the
/// wire's time used to wrap there (error 2.4e-4 → 1.2 rad at 4,296 s).
#[test]
fn sessions_past_4295_seconds() {
    for link in [LinkKind::Ideal, LinkKind::Uart] {
        let s = Scenario::parse(
            tsmc_hil::scenario::SECTION4,
            &["duration=4400".into(), "decimate=1000".into()],
        )
        .unwrap();
        let (r, _) = run_with(&s, link, &tsmc_hil::NoProgress).unwrap();
        assert_eq!(r.summary.outcome.status, Status::Ok, "{link:?}");
        assert_eq!(r.summary.steps, 4_400_000);
        // every sample after the wrap point tracks as well as before it (the paper
        // run's max |e| after 1 s is 7.6e-3 rad; after an hour far less)
        let late = r.rows.iter().filter(|row| row.t() > 4290.0);
        let worst = late
            .flat_map(|row| row.e().to_vec())
            .fold(0.0f64, |m, e| m.max(e.abs()));
        assert!(worst < 1e-3, "{link:?}: |e| = {worst} after 4,290 s");
    }
}

/// With a round trip longer than the period, the `drop` policy misses every deadline
/// and the drive times out; `apply` applies each command one period late and tracks.
#[test]
fn late_command_policy() {
    let base = [
        "duration=5".to_owned(),
        "link.latency=0.0006".to_owned(),
        "controller.rho=0.05".to_owned(),
    ];
    let run = |policy: &str| {
        let mut o = base.to_vec();
        o.push(format!("link.late_policy=\"{policy}\""));
        let s = Scenario::parse(tsmc_hil::scenario::SECTION4, &o).unwrap();
        run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress)
            .unwrap()
            .0
    };
    let drop = run("drop");
    let apply = run("apply");
    let (ld, la) = (
        drop.summary.link_stats.clone().unwrap(),
        apply.summary.link_stats.clone().unwrap(),
    );
    // drop: every command misses, the drive times out to zero torque and the arm
    // falls (the run stops where it is lost)
    assert_eq!(ld.late_applied, 0);
    assert!(
        ld.deadline_misses + 2 >= drop.summary.steps as u64,
        "{ld:?}"
    );
    assert!(ld.drive_timeouts > 0, "{ld:?}");
    assert_eq!(drop.summary.outcome.status, Status::Diverged);
    assert!(
        la.late_applied > 4900 && la.late_applied <= la.deadline_misses,
        "{la:?}"
    );
    assert_eq!(la.drive_timeouts, 0);
    assert_eq!(apply.summary.outcome.status, Status::Ok);
    let worst = |r: &tsmc_hil::run::RunResult| {
        tsmc_hil::run::metrics::worst(r.summary.joints.iter().map(|j| j.max_abs_error_after_1s))
    };
    assert!(worst(&apply) < 0.05, "apply: {}", worst(&apply));
}

/// The ideal link answers a measurement the controller refuses as the node does
/// (zero torque, REJECTED) instead of ending the run; the run goes on and ends with
/// the status `controller_refused`, the count and the first reason.
#[test]
fn controller_refusal_is_a_status_not_an_abort() {
    use tsmc_hil::link::{IdealLink, Link, Reply, Sample};
    use tsmc_hil::scenario::Arm;
    use tsmc_hil::Error;
    /// The ideal link with every 500th measurement made non-finite on its way.
    struct Faulty<L>(L);
    impl<L: Link<2, 7>> Link<2, 7> for Faulty<L> {
        fn exchange(
            &mut self,
            sample: &Sample<2>,
            next_t: f64,
            replies: &mut Vec<Reply<2, 7>>,
        ) -> Result<(), Error> {
            let mut s = *sample;
            if s.seq % 500 == 499 {
                s.qd[1] = f64::NAN;
            }
            self.0.exchange(&s, next_t, replies)
        }
        fn name(&self) -> &'static str {
            "faulty"
        }
        fn refusal(&self) -> Option<String> {
            self.0.refusal()
        }
        fn record(&mut self, recorder: Option<std::sync::Arc<tsmc_hil::link::record::Recorder>>) {
            self.0.record(recorder)
        }
    }
    let s = Scenario::parse(tsmc_hil::scenario::SECTION4, &["duration=3".into()]).unwrap();
    let arm = tsmc_plant::TwoLinkArm::section4();
    let ideal = IdealLink::new(
        arm.model::<f32>(),
        s.config::<f32, 2, 7>().unwrap(),
        s.reference::<2>().unwrap(),
        s.period,
    )
    .unwrap();
    let r = tsmc_hil::run::run(&s, arm, &mut Faulty(ideal), &tsmc_hil::NoProgress).unwrap();
    let o = &r.summary.outcome;
    assert_eq!(o.status, Status::ControllerRefused);
    assert_eq!(r.summary.steps, 3000, "the run went on to the end");
    assert_eq!(r.summary.refused_steps, 6);
    assert_eq!(o.time, Some(0.499));
    let why = o.reason.as_deref().unwrap();
    assert!(
        why.contains("6 measurement") && why.contains("qd[1]"),
        "{why}"
    );
    // the refused periods got zero torque, the others tracked
    let row = &r.rows[499];
    assert_eq!(row.tau(), [0.0, 0.0]);
    assert!(r
        .summary
        .joints
        .iter()
        .all(|j| j.max_abs_error_after_1s.unwrap() < 0.05));
}

/// Ctrl-C during a long run writes what ran, marked `interrupted`, and exits 130.
#[test]
fn interrupted_run_writes_what_it_has() {
    let dir = tempfile::tempdir().unwrap();
    let child = bin()
        .args([
            "--duration",
            "3000",
            "--decimate",
            "100",
            "--quiet",
            "--no-plots",
            "--out",
        ])
        .arg(dir.path())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("RUN INTERRUPTED"));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["status"], "interrupted");
    let t = j["status_time"].as_f64().unwrap();
    assert!(t > 0.0 && t < 3000.0, "{t}");
    let rows = std::fs::read_to_string(dir.path().join("trace.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    // one row in 100 periods of 1 ms: the rows cover the time that ran
    assert_eq!(rows as f64, (t / 0.1).ceil(), "{rows} rows for {t} s");
}

/// `--stream-trace` writes the same trace.csv, byte for byte, as the in-memory path.
#[test]
fn streamed_trace_is_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("mem"), dir.path().join("stream"));
    assert!(run_cli(&["--duration", "3", "--decimate", "7"], &a)
        .status
        .success());
    let o = run_cli(
        &["--duration", "3", "--decimate", "7", "--stream-trace"],
        &b,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ta = std::fs::read(a.join("trace.csv")).unwrap();
    assert_eq!(ta, std::fs::read(b.join("trace.csv")).unwrap());
    assert_eq!(
        String::from_utf8_lossy(&ta).lines().count(),
        1 + 3000usize.div_ceil(7)
    );
    // no staging folder stays behind
    assert_eq!(std::fs::read_dir(&b).unwrap().count(), 2);
}

/// Sequence numbers through the emulated link across 2³² − 1 → 0: every measurement
/// is answered with its own seq and controlled (the node used to drop every one after
/// the wrap as out of order).
#[test]
fn emulated_link_across_the_seq_wrap() {
    use tsmc_hil::link::EmulatedLink;
    use tsmc_hil::link::{Link, Sample};
    use tsmc_hil::scenario::Arm;
    let s = Scenario::section4();
    let arm = tsmc_plant::TwoLinkArm::section4();
    let mut link = EmulatedLink::new(
        arm.model::<f32>(),
        &s.config::<f32, 2, 7>().unwrap(),
        s.reference::<2>().unwrap(),
        s.period,
        s.duration,
        s.link.clone(),
    )
    .unwrap();
    let r = s.reference::<2>().unwrap();
    let mut replies = Vec::new();
    for k in 0..40u32 {
        let seq = (u32::MAX - 19).wrapping_add(k);
        let t = f64::from(k) * s.period;
        let p = r.evaluate(t);
        replies.clear();
        link.exchange(
            &Sample {
                seq,
                t,
                q: p.q,
                qd: p.qd,
            },
            t + s.period,
            &mut replies,
        )
        .unwrap();
        assert_eq!(replies.len(), 1, "seq {seq}");
        let bad =
            tsmc_proto::status::WATCHDOG | tsmc_proto::status::REJECTED | tsmc_proto::status::FAULT;
        assert_eq!((replies[0].seq, replies[0].status & bad), (seq, 0));
    }
    let st = link.node().stats();
    assert_eq!((st.steps, st.out_of_order, st.duplicates), (40, 0, 0));
}

/// A trace that cannot be written (a full disk: Linux's /dev/full refuses every write
/// with ENOSPC) is an error naming the file, from the row that found it or at the
/// finish, for `trace.csv` (written on its own thread) and `trace.arrow`; never a
/// silent short file.
#[test]
fn a_full_disk_is_an_error_naming_the_trace() {
    use tsmc_hil::report::arrow::ArrowFile;
    use tsmc_hil::report::TraceFile;
    use tsmc_hil::run::TraceSink;
    let full = Path::new("/dev/full");
    assert!(full.exists(), "this test needs Linux's /dev/full");
    let mut s = Scenario::section4();
    s.duration = 10.0;
    let run = tsmc_hil::simulate(&s, LinkKind::Ideal).unwrap();
    let csv = TraceFile::create(full, s.precision).unwrap();
    let arrow = ArrowFile::create(full, s.precision).unwrap();
    for (name, sink, finish) in [
        (
            "trace.csv",
            &csv as &dyn TraceSink,
            Box::new(|| csv.finish()) as Box<dyn Fn() -> _>,
        ),
        ("trace.arrow", &arrow, Box::new(|| arrow.finish())),
    ] {
        let fed = run.rows.iter().try_for_each(|r| sink.row(r));
        let err = match fed {
            Err(e) => e,
            Ok(()) => finish().expect_err(name).to_string(),
        };
        assert!(
            err.contains("/dev/full") && err.contains("space"),
            "{name}: {err}"
        );
    }
}

/// A time-triggered node on the ideal link, which has no node, is refused naming the
/// key, before anything runs; the emulated link takes it.
#[test]
fn a_timer_node_needs_a_node() {
    let mut s = tsmc_hil::Scenario::section4();
    s.link.node_step = tsmc_hil::link::NodeStep::Timer;
    match tsmc_hil::Experiment::new(s.clone(), tsmc_hil::Target::Ideal) {
        Err(tsmc_hil::Error::Input { field, message }) => {
            assert_eq!(field, "link.node_step");
            assert!(message.contains("ideal link has none"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert!(tsmc_hil::Experiment::new(s, tsmc_hil::Target::Uart).is_ok());
    // and from a scenario file's text, by name and rule
    let e = tsmc_hil::Scenario::parse(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/section4.toml"
        ))
        .unwrap(),
        &["link.node_step=\"sometimes\"".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("link.node_step") || e.contains("node_step"),
        "{e}"
    );
}

/// Every shipped scenario, and the scenario as the library writes it back, passes the
/// key-by-key check of a whole tree (which runs on a file before its overrides and on a
/// Python dict): no key the library writes is missing from the table.
#[test]
fn every_shipped_scenario_and_its_serialisation_pass_the_tree_check() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        tsmc_hil::scenario::keys::check_tree(&toml::from_str(&text).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let s = Scenario::load(Some(&path), &["duration = 1".into()])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let back: toml::Table = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        tsmc_hil::scenario::keys::check_tree(&back)
            .unwrap_or_else(|e| panic!("{} written back: {e}", path.display()));
        seen += 1;
    }
    assert!(seen >= 10, "{seen} scenarios");
}

/// A bad value in the file is refused even when an override replaces it.
#[test]
fn a_files_bad_value_is_refused_under_an_override() {
    let file = tempfile::NamedTempFile::new().unwrap();
    let text = tsmc_hil::scenario::SECTION4.replace("duration = 60.0", "duration = \"60\"");
    assert_ne!(
        text,
        tsmc_hil::scenario::SECTION4,
        "the shipped text spells duration so"
    );
    std::fs::write(file.path(), text).unwrap();
    let e = Scenario::load(Some(file.path()), &["duration = 2".into()]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("duration"), "{e}");
    assert!(
        e.message
            .contains("line 7 of the scenario file, checked before the overrides"),
        "{e}"
    );
}

/// A torque limit below what the reference needs is allowed (a robustness study may
/// mean it) but said: the scenario's warnings name the key, the entry and the torque
/// needed, and the run's summary carries them; the shipped scenarios have none (the
/// URDF arms' limits are their efforts, above what their references need).
#[test]
fn a_torque_limit_the_reference_cannot_live_with_is_warned_of() {
    let s = Scenario::section4();
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    let low = Scenario::parse(
        tsmc_hil::scenario::SECTION4,
        &[
            "controller.torque_limit = [1e-3, 100.0]".into(),
            "duration = 2".into(),
        ],
    )
    .unwrap();
    let w = low.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("controller.torque_limit[0] = 0.001 N m is below the"),
        "{w:?}"
    );
    assert!(w[0].contains("joint 1"), "{w:?}");
    let run = tsmc_hil::simulate(&low, LinkKind::Ideal).unwrap();
    assert_eq!(run.summary.warnings, w);
    let plant = Scenario::parse(
        tsmc_hil::scenario::SECTION4,
        &["plant.torque_limit = 0.5".into()],
    )
    .unwrap();
    assert!(
        plant
            .warnings()
            .iter()
            .any(|x| x.starts_with("plant.torque_limit = 0.5")),
        "{:?}",
        plant.warnings()
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for name in ["panda", "ur5", "iiwa", "section4", "three_link", "six_link"] {
        let s = Scenario::load(Some(&dir.join(format!("{name}.toml"))), &[]).unwrap();
        assert!(s.warnings().is_empty(), "{name}: {:?}", s.warnings());
    }
}

/// A sensor noise that could carry a measurement beyond the controller's input limit is
/// refused at its key (it used to run with every such measurement refused by the node,
/// "the node answered REJECTED" naming nothing); the bound itself runs.
#[test]
fn a_sensor_noise_the_node_would_refuse_is_refused_at_its_key() {
    let bound = tsmc_hil::scenario::keys::MAX_NOISE;
    for key in ["sensor.position_noise", "sensor.velocity_noise"] {
        let e = Scenario::parse(
            tsmc_hil::scenario::SECTION4,
            &[format!("{key} = {}", bound * 10.0)],
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some(key), "{e}");
        assert!(
            Scenario::parse(
                tsmc_hil::scenario::SECTION4,
                &[format!("{key} = {bound:e}")]
            )
            .is_ok(),
            "{key} at its bound"
        );
    }
}

/// A `Scenario`'s fields are public (a library user builds one in code), so one can be
/// changed after it was made valid: every run checks it again before it starts
/// (`Scenario::check`), through each entry point — `simulate`/`run_with` (an
/// `Experiment`) on the ideal and the emulated link, and the lower-level
/// `tsmc_hil::run::run` on a link of the caller's — and refuses, naming the field, a
/// value of each class: out of its range, a list of the wrong length, a cross-field
/// rule, a controller gain the core refuses.
#[test]
fn a_scenario_changed_after_it_was_made_is_checked_before_it_runs() {
    use tsmc_hil::link::IdealLink;
    use tsmc_hil::scenario::Arm as _;
    type Change = fn(&mut Scenario);
    let cases: [(&str, Change); 6] = [
        ("duration", |s| s.duration = -1.0),
        ("decimate", |s| s.decimate = 0),
        ("controller.a_hat0", |s| s.controller.a_hat0 = vec![1.0; 9]),
        ("controller.p", |s| s.controller.p = [16, 15]),
        ("link.watchdog_periods", |s| s.link.watchdog_periods = 0),
        ("controller.gamma", |s| s.controller.gamma = f64::NAN),
    ];
    for (field, change) in cases {
        let mut s = Scenario::section4();
        change(&mut s);
        for kind in [LinkKind::Ideal, LinkKind::Uart] {
            let e = run_with(&s, kind, &tsmc_hil::NoProgress).unwrap_err();
            assert_eq!(e.field(), Some(field), "{kind:?}: {e}");
        }
        // a link built from the scenario as it was made, run with the changed one
        let good = Scenario::section4();
        let arm = tsmc_plant::TwoLinkArm::section4();
        let mut link = IdealLink::new(
            arm.model::<f64>(),
            good.config::<f64, 2, 7>().unwrap(),
            good.reference::<2>().unwrap(),
            good.period,
        )
        .unwrap();
        let e = tsmc_hil::run::run(&s, arm, &mut link, &tsmc_hil::NoProgress).unwrap_err();
        assert_eq!(e.field(), Some(field), "run::run: {e}");
    }
}
