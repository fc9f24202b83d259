//! Recording and replay: every link's recording replays bit for bit against the host
//! node (ideal, emulated with and without faults), the summary counts what the file
//! holds, a changed gain is a mismatch at the first command, the shipped golden PIL
//! recording replays, and what cannot be written or read is an error naming the file.
//! (The golden against the firmware: tests/pil.rs, under QEMU.)

use std::path::{Path, PathBuf};

use tsmc_hil::link::record::Direction;
use tsmc_hil::run::replay::{against_host, Recording};
use tsmc_hil::run::{Experiment, LinkKind, Target, Watch};
use tsmc_hil::{Error, Scenario};

/// The golden recording: `tsmc-hil --controller qemu --duration 0.3 --record
/// tsmc-hil/tests/data/section4_pil.mcap` (the firmware on mps2-an386, lock step).
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/section4_pil.mcap");

fn record(s: &Scenario, link: LinkKind, path: &Path) -> Result<tsmc_hil::RunResult, Error> {
    let bar = tsmc_hil::NoProgress;
    let watch = Watch {
        record: Some(path),
        ..Watch::new(&bar)
    };
    Experiment::new(s.clone(), Target::of(link)?)?.run(&watch)
}

fn scenario(set: &[&str]) -> Scenario {
    let o: Vec<String> = set.iter().map(|s| (*s).to_owned()).collect();
    Scenario::parse(tsmc_hil::scenario::SECTION4, &o).unwrap()
}

fn temp(name: &str) -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join(name);
    (d, p)
}

/// Ideal, emulated, emulated with every fault: the recording replays against the host
/// node with every command identical, as many as recorded; the summary's counts are
/// the file's; the commands in the file are the run's (one a period on the ideal link).
#[test]
fn every_link_records_and_replays_bit_exact() {
    let faults = [
        "duration=2",
        "link.drop=0.05",
        "link.corrupt=0.05",
        "link.duplicate=0.02",
        "link.delay=0.02",
        "link.jitter=0.0002",
    ];
    for (link, set) in [
        (LinkKind::Ideal, &["duration=1"][..]),
        (LinkKind::Ideal, &["duration=1", "start_time=1000"][..]),
        (LinkKind::Uart, &["duration=1"][..]),
        (LinkKind::Uart, &faults[..]),
    ] {
        let (_d, path) = temp("run.mcap");
        let s = scenario(set);
        let run = record(&s, link, &path).unwrap();
        let rec = Recording::read(&path).unwrap();
        let count = |d: Direction| rec.events.iter().filter(|e| e.direction == d).count() as u64;
        let summary = run.summary.recording.clone().unwrap();
        assert_eq!(
            summary.to_node,
            count(Direction::ToNode),
            "{link:?} {set:?}"
        );
        assert_eq!(
            summary.to_host,
            count(Direction::ToHost),
            "{link:?} {set:?}"
        );
        assert_eq!(rec.scenario, s);
        assert_eq!(rec.metadata["clock"], "virtual");
        let report = against_host(&rec, &|_| {}).unwrap();
        assert!(report.passed(), "{link:?} {set:?}: {report:?}");
        assert!(report.recorded_commands > 0);
        if link == LinkKind::Ideal {
            assert_eq!(report.recorded_commands, run.summary.steps);
        }
        if set.len() > 2 {
            // the faults happened, and the node saw them as recorded
            let st = run.summary.link_stats.unwrap();
            assert!(st.dropped > 0 && st.corrupted > 0, "{st:?}");
            assert!(report.recorded_commands < run.summary.steps);
        }
    }
}

/// A gain changed in the replaying node (k₁ × 1.001, in the Hello it is fed) is
/// reported at the first command, with the torque that moved and both values.
#[test]
fn a_changed_gain_is_a_mismatch_at_the_first_command() {
    let (_d, path) = temp("run.mcap");
    record(&scenario(&["duration=0.2"]), LinkKind::Uart, &path).unwrap();
    let rec = Recording::read(&path).unwrap();
    let report = against_host(&rec, &|k| k[0] *= 1.001).unwrap();
    assert!(!report.passed());
    let m = report.mismatch.unwrap();
    assert_eq!((m.index, m.seq), (0, 0), "{m:?}");
    assert!(m.field.starts_with("torque["), "{m:?}");
    assert_ne!(m.recorded, m.replayed);
    assert_eq!(report.identical, 0);
}

/// The shipped golden recording (the firmware's own commands) replays against the host
/// node: SIL = PIL, from the file alone.
#[test]
fn the_golden_recording_replays_against_the_host_node() {
    let rec = Recording::read(Path::new(GOLDEN)).unwrap();
    assert_eq!(rec.metadata["clock"], "wall");
    assert_eq!(rec.scenario.name, "section4");
    let report = against_host(&rec, &|_| {}).unwrap();
    assert!(report.passed(), "{report:?}");
    assert_eq!(report.recorded_commands, 300);
}

/// The spatial golden recording: `tsmc-hil --scenario scenarios/panda.toml --precision
/// f32 --set 'arm.parameter_set="base"' --controller qemu --board f405 --duration 0.1
/// --record tsmc-hil/tests/data/panda_pil.mcap` (the `spatial7` firmware, lock step).
const SPATIAL_GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/panda_pil.mcap");

/// The Panda's recording from the firmware (its chain sent as a SpatialGeometry, the
/// URDF attached) replays against the host's node with every command identical.
#[test]
fn the_spatial_golden_recording_replays_against_the_host_node() {
    let rec = Recording::read(Path::new(SPATIAL_GOLDEN)).unwrap();
    assert_eq!(rec.scenario.name, "panda");
    let report = against_host(&rec, &|_| {}).unwrap();
    assert!(report.passed(), "{report:?}");
    assert_eq!(report.recorded_commands, 100);
}

/// A URDF arm's recording replays where its URDF is no more: the scenario names the file
/// by the path it had when recorded (here a temporary folder, deleted before the
/// replay), and the replay takes the copy the recording carries (`robot.urdf`) — as the
/// shipped recording does on any checkout.
#[test]
fn a_urdf_recording_replays_without_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("arm.urdf");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/ur5.urdf"),
        &urdf,
    )
    .unwrap();
    let s = Scenario::load(
        Some(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/ur5.toml"
        ))),
        &[
            format!(
                "arm.urdf={}",
                toml::Value::String(urdf.display().to_string())
            ),
            "precision=\"f32\"".into(),
            "duration=0.05".into(),
        ],
    )
    .unwrap();
    let (_d, path) = temp("ur5.mcap");
    record(&s, LinkKind::Uart, &path).unwrap();
    drop(dir); // the URDF is gone
    let rec = Recording::read(&path).unwrap();
    let report = against_host(&rec, &|_| {}).unwrap();
    assert!(report.passed(), "{report:?}");
    assert_eq!(report.recorded_commands, 50);
}

/// A file that cannot be created, one that is not MCAP, a truncated one, and an f64
/// recording (no node can reproduce it) are errors naming what is wrong.
#[test]
fn unwritable_and_unreadable_recordings_are_errors_naming_the_file() {
    let e = record(
        &scenario(&["duration=0.1"]),
        LinkKind::Uart,
        Path::new("/nonexistent/dir/x.mcap"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("/nonexistent/dir/x.mcap"), "{e}");

    let (_d, path) = temp("bad.mcap");
    std::fs::write(&path, b"not an mcap file").unwrap();
    let e = Recording::read(&path).unwrap_err();
    assert!(e.to_string().contains("bad.mcap"), "{e}");

    let good = std::fs::read(GOLDEN).unwrap();
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    assert!(Recording::read(&path).is_err());

    let (_d2, p64) = temp("f64.mcap");
    record(
        &scenario(&["duration=0.1", "precision=\"f64\""]),
        LinkKind::Ideal,
        &p64,
    )
    .unwrap();
    let e = against_host(&Recording::read(&p64).unwrap(), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("f64"), "{e}");
}

/// The CLI: `--record` then `replay` (exit 0, replay.json), `replay` of a missing file
/// (an error naming it), and `--record` on a command that does not record (excitation) is warned
/// about.
#[test]
fn cli_record_and_replay() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_tsmc-hil");
    let file = dir.path().join("run.mcap");
    let o = std::process::Command::new(bin)
        .args(["--quiet", "--no-plots", "--duration", "0.2", "--record"])
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("run/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["recording"]["to_node"], 201);
    let o = std::process::Command::new(bin)
        .args(["replay", "--quiet"])
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("replay"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("every command identical"));
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("replay/replay.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(report["recorded_commands"], 200);
    assert_eq!(report["identical"], 200);
    assert!(report["mismatch"].is_null());

    let o = std::process::Command::new(bin)
        .args(["replay", "--quiet", "/nonexistent.mcap"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.mcap"));

    let o = std::process::Command::new(bin)
        .args([
            "excitation",
            "--quiet",
            "--no-plots",
            "--duration",
            "0.1",
            "--record",
        ])
        .arg(dir.path().join("x.mcap"))
        .arg("--out")
        .arg(dir.path().join("ex"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("--record has no effect"));
    assert!(!dir.path().join("x.mcap").exists());
}

/// A URDF arm's recording carries its motion for Foxglove: `/joint_states` every
/// period with the trace's positions, `/tf` at 100 Hz with one transform a controlled
/// joint named by the URDF's links (root link first), `/robot_description` once with
/// the URDF's text, also attached as `robot.urdf`; and it still replays bit for bit.
#[test]
fn a_urdf_arms_recording_carries_its_joint_states_frames_and_urdf() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/panda.toml");
    // f32: the node replays as the firmware computes
    let s = Scenario::load(
        Some(&file),
        &["duration = 0.1".into(), "precision = \"f32\"".into()],
    )
    .unwrap();
    let (_d, path) = temp("panda.mcap");
    let run = record(&s, LinkKind::Ideal, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let (mut states, mut tf, mut descriptions) = (Vec::new(), Vec::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/joint_states" => states.push(v),
            "/tf" => tf.push(v),
            "/robot_description" => descriptions.push(v),
            _ => {}
        }
    }
    let urdf =
        std::fs::read_to_string(file.parent().unwrap().join("../robots/panda.urdf")).unwrap();
    assert_eq!(descriptions.len(), 1);
    assert_eq!(descriptions[0]["data"].as_str(), Some(urdf.as_str()));
    let tr = run.trace();
    assert_eq!(states.len(), 100, "one a period");
    for (k, st) in states.iter().enumerate() {
        assert_eq!(st["name"][0], "panda_joint1");
        for j in 0..7 {
            // the trace's row k is the plant at the start of period k, as recorded
            assert_eq!(st["position"][j].as_f64(), Some(tr.q[k * 7 + j]), "row {k}");
        }
    }
    // 100 Hz of a 1 kHz loop over 0.1 s: periods 0, 10, …, 90
    assert_eq!(tf.len(), 10);
    let t0 = tf[0]["transforms"].as_array().unwrap();
    assert_eq!(t0.len(), 7);
    assert_eq!(t0[0]["parent_frame_id"], "panda_link0");
    assert_eq!(t0[0]["child_frame_id"], "panda_link1");
    assert_eq!(t0[6]["parent_frame_id"], "panda_link6");
    for x in t0 {
        let r = &x["rotation"];
        let norm: f64 = ["x", "y", "z", "w"]
            .iter()
            .map(|k| r[k].as_f64().unwrap().powi(2))
            .sum();
        // a unit quaternion from an orthonormal matrix: 1 to rounding
        assert!((norm - 1.0).abs() < 1e-12, "{norm}");
    }
    let a = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&a).unwrap().unwrap();
    let names: Vec<_> = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect();
    assert!(names.contains(&"robot.urdf".to_string()), "{names:?}");
    let rec = Recording::read(&path).unwrap();
    let report = against_host(&rec, &|_| {}).unwrap();
    assert!(
        report.passed() && report.recorded_commands == 100,
        "{report:?}"
    );
}
