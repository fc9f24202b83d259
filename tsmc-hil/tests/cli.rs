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

/// What a user reads: no Rust names, no clap misreading, no label the run does not
/// earn. A negative number is a value in every subcommand (refused by its rule, naming
/// the key); `--help` gives each subcommand its own text; the node's counters at exit
/// are words, not `NodeStats { … }`; a sweep run that ends before the tracking window
/// is "n/a", not LOST, and its missing RMS "n/a", not NaN; `node` on a planar scenario
/// says where a planar chain runs.
#[test]
fn messages_are_for_the_user() {
    for args in [
        &["--duration", "-5"][..],
        &[
            "sweep",
            "--vary",
            "controller.rho=0.1,0.2",
            "--duration",
            "-5",
        ][..],
    ] {
        let o = bin()
            .args(args)
            .args(["--quiet", "--no-plots", "--out", "/nonexistent/x"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("`duration`: -5 s given, must be > 0"),
            "{args:?}: {err}"
        );
    }
    let help = String::from_utf8_lossy(&bin().arg("--help").output().unwrap().stdout).to_string();
    let line = |name: &str| {
        help.lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("{name} not in --help"))
            .to_owned()
    };
    assert!(line("replay").contains("Replay a recording"), "{help}");
    assert!(!line("replay").contains("Fourier"), "{help}");
    assert!(
        line("optimise-reference").contains("Fourier-series reference"),
        "{help}"
    );
    // the node over a pty of its own, idle for 0.2 s: its counters in words
    let o = bin().args(["node", "--max-idle", "0.2"]).output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{err}");
    assert!(out.contains("node: serving on /dev/"), "{out}");
    assert!(out.contains("node: 0 frames, 0 steps"), "{out}");
    assert!(
        !out.contains("NodeStats") && !err.contains("NodeStats"),
        "{out}{err}"
    );
    // a planar scenario on the node
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/three_link.toml");
    let o = bin()
        .arg("--scenario")
        .arg(&root)
        .args(["node", "--max-idle", "0.2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("a planar chain runs on the firmware (--controller qemu)"),
        "{err}"
    );
    // a 1 s sweep: the tracking window (1 s) not reached
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["sweep", "--duration", "1", "--link", "ideal", "--no-plots"])
        .args(["--vary", "controller.rho=0.1,0.2", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("n/a (ends before 1 s)"), "{text}");
    assert!(!text.contains("LOST") && !text.contains("NaN"), "{text}");
}

/// Every subcommand that `--help` lists has a help of its own: `tsmc-hil SUB --help`
/// succeeds, starts with a first line no other subcommand has (not the top-level
/// text), and lists the flags it takes; `sweep merge` too.
#[test]
fn every_subcommand_has_its_own_help() {
    let top = String::from_utf8_lossy(&bin().arg("--help").output().unwrap().stdout).to_string();
    let commands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|c| c != "help")
        .collect();
    for c in [
        "run",
        "compare",
        "sweep",
        "node",
        "keys",
        "excitation",
        "replay",
    ] {
        assert!(commands.iter().any(|x| x == c), "{c} not listed: {top}");
    }
    let mut firsts = std::collections::BTreeMap::new();
    let top_first = top.lines().next().unwrap().to_owned();
    let mut each: Vec<Vec<&str>> = commands.iter().map(|c| vec![c.as_str()]).collect();
    each.push(vec!["sweep", "merge"]);
    for args in &each {
        let o = bin().args(args).arg("--help").output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(
            o.status.success(),
            "{args:?} --help: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let first = text.lines().next().unwrap_or("").to_owned();
        assert!(!first.is_empty() && first != top_first, "{args:?}: {text}");
        assert!(text.contains("Usage: tsmc-hil"), "{args:?}: {text}");
        assert!(
            text.contains("--out"),
            "{args:?} lacks the global flags: {text}"
        );
        if let Some(other) = firsts.insert(first.clone(), args.join(" ")) {
            panic!("{args:?} and {other} share their help's first line: {first}");
        }
    }
}
