//! The command line, as a user runs it.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
}

#[test]
fn run_writes_files_and_prints_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["--duration", "2", "--decimate", "10", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("RMS e, t ≥ 5 s"), "{text}");
    for f in [
        "trace.csv",
        "summary.json",
        "fig2_tracking_errors.png",
        "fig3_torques.png",
        "fig4_parameters.png",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
}

/// The shipped three-link scenario from the command line: a table with three joint
/// columns, nine parameters, a trace with the matching header.
#[test]
fn three_link_scenario_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["--scenario"])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/three_link.toml"
        ))
        .args(["--duration", "2", "--decimate", "10", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("joint 3") && text.contains("a9 "), "{text}");
    assert!(text.contains("link emulated-uart"), "{text}");
    let trace = std::fs::read_to_string(dir.path().join("trace.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    assert!(header.starts_with("t,q1,q2,q3,qd1"), "{header}");
    assert!(
        header.ends_with("ef,a1,a2,a3,a4,a5,a6,a7,a8,a9"),
        "{header}"
    );
    for f in ["fig2_tracking_errors.png", "fig4_parameters.png"] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    // a node on a port runs f32 (the firmware has a build for every chain): a clear
    // refusal of the f64 run, before any port is opened
    let out = bin()
        .args(["--scenario"])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/three_link.toml"
        ))
        .args([
            "--link",
            "serial",
            "--port",
            "/dev/null",
            "--precision",
            "f64",
            "--quiet",
            "--no-plots",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("use --precision f32"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn bad_override_names_the_field() {
    let out = bin()
        .args([
            "--set",
            "controller.k=[1.0, -2.0]",
            "--no-plots",
            "--quiet",
            "--out",
            "/nonexistent/x",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    // named as the user wrote it, with the value and the rule
    assert!(
        err.contains("`controller.k[1]`: -2 given, must be > 0"),
        "{err}"
    );
}

#[test]
fn help_documents_overrides() {
    let out = bin().arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--scenario",
        "--out",
        "--set",
        "--duration",
        "--precision",
        "--law",
        "compare",
    ] {
        assert!(text.contains(flag), "--help lacks {flag}");
    }
}
