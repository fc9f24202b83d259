//! Studies across machines: shards merged give the unsharded file byte for byte; the
//! batch schedulers' environment variables pick the share; the Slurm recipe runs as
//! Slurm would run it; merge refuses a missing part or index, a duplicated index, an
//! unfinished part, naming them.

use std::path::{Path, PathBuf};
use std::process::Command;

use tsmc_hil::study::sweep::Shard;

const BIN: &str = env!("CARGO_BIN_EXE_tsmc-hil");

/// A short Monte-Carlo study: 2 s runs, two sampled keys.
const STUDY: [&str; 11] = [
    "--duration=2",
    "--link=ideal",
    "--sample",
    "arm.m2=relative:±20%",
    "--sample",
    "plant.coulomb=uniform:0:0.2",
    "--sample",
    "controller.gamma=normal:0.1:0.01",
    "--runs=13",
    "--sample-seed=42",
    "--no-plots",
];

fn sweep(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new(BIN);
    c.args(["sweep", "--quiet", "--out"])
        .arg(out)
        .args(STUDY)
        .args(extra);
    outside_a_scheduler(&mut c);
    c.envs(env.iter().copied());
    c.output().expect("tsmc-hil runs")
}

/// `c` without the variables a scheduler sets (this test may itself run in a Slurm job).
fn outside_a_scheduler(c: &mut Command) {
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(k);
    }
}

fn ok(o: &std::process::Output) {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn merge(dir: &Path) -> std::process::Output {
    Command::new(BIN)
        .args(["sweep", "merge"])
        .arg(dir)
        .arg("--no-plots")
        .output()
        .expect("merge runs")
}

fn part(dir: &Path, k: usize, n: usize) -> PathBuf {
    dir.join(format!("sweep.part-{k:05}-of-{n:05}.csv"))
}

#[test]
fn shards_merged_equal_the_unsharded_study() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, parts) = (tmp.path().join("full"), tmp.path().join("parts"));
    ok(&sweep(&full, &[], &[]));
    for k in 0..3 {
        ok(&sweep(&parts, &["--shard", &format!("{k}/3")], &[]));
        // a part holds exactly its share: indices k, k+3, ...
        let text = std::fs::read_to_string(part(&parts, k, 3)).unwrap();
        let idx: Vec<usize> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(idx, (k..13).step_by(3).collect::<Vec<_>>());
    }
    let m = merge(&parts);
    ok(&m);
    let a = std::fs::read(full.join("sweep.csv")).unwrap();
    let b = std::fs::read(parts.join("sweep.csv")).unwrap();
    assert_eq!(a, b, "merged file differs from the unsharded one");
    // every varied value in every row, and the statistics written
    let header = String::from_utf8_lossy(&a)
        .lines()
        .next()
        .unwrap()
        .to_owned();
    assert!(
        header.starts_with("index,arm.m2,plant.coulomb,controller.gamma,status"),
        "{header}"
    );
    assert!(parts.join("sweep_stats.json").exists() && full.join("sweep_stats.json").exists());
}

#[test]
fn the_scheduler_environment_picks_the_share() {
    let env = |pairs: &[(&str, &str)]| {
        let v: Vec<(String, String)> = pairs
            .iter()
            .map(|(a, b)| ((*a).into(), (*b).into()))
            .collect();
        move |k: &str| v.iter().find(|(a, _)| a == k).map(|(_, b)| b.clone())
    };
    // Slurm sets the task's id, the array's min and count (`--array=5-7`: ids 5, 6, 7)
    let slurm = env(&[
        ("SLURM_ARRAY_TASK_ID", "6"),
        ("SLURM_ARRAY_TASK_MIN", "5"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ]);
    assert_eq!(
        Shard::resolve(None, None, &slurm).unwrap(),
        Some(Shard { k: 1, n: 3 })
    );
    // a stepped array (`--array=0-6:2`: ids 0, 2, 4, 6) gives shares 0–3 of 4
    for (id, k) in [("0", 0), ("2", 1), ("4", 2), ("6", 3)] {
        let stepped = env(&[
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::resolve(None, None, &stepped).unwrap(),
            Some(Shard { k, n: 4 })
        );
    }
    // `sbatch --array=1` (a task run again as an array of one): refused, it would run
    // the whole study as one part; `--array=0` is a study of one part
    let rerun = env(&[
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
    ]);
    let err = Shard::resolve(None, None, &rerun).unwrap_err();
    assert!(err.to_string().contains("needs its share named"), "{err}");
    let one = env(&[
        ("SLURM_ARRAY_TASK_ID", "0"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
    ]);
    assert_eq!(
        Shard::resolve(None, None, &one).unwrap(),
        Some(Shard { k: 0, n: 1 })
    );
    // an Indexed Job sets only the index: N is --shards
    let k8s = env(&[("JOB_COMPLETION_INDEX", "2")]);
    assert_eq!(
        Shard::resolve(None, Some(4), &k8s).unwrap(),
        Some(Shard { k: 2, n: 4 })
    );
    assert_eq!(Shard::resolve(None, None, &k8s).unwrap(), None);
    // an explicit share wins; outside a scheduler there is none
    assert_eq!(
        Shard::resolve(Some("0/2"), None, &slurm).unwrap(),
        Some(Shard { k: 0, n: 2 })
    );
    assert_eq!(Shard::resolve(None, None, &env(&[])).unwrap(), None);
    // refused, naming the source
    for (spec, shards, e, field) in [
        (Some("3/3"), None, env(&[]), "--shard"),
        (Some("a/b"), None, env(&[]), "--shard"),
        (None, Some(4), env(&[]), "--shards"),
        (
            None,
            Some(2),
            env(&[("JOB_COMPLETION_INDEX", "2")]),
            "--shard",
        ),
        (
            None,
            None,
            env(&[
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ]),
            "SLURM_ARRAY_TASK_ID",
        ),
        (
            None,
            None,
            env(&[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            "SLURM_ARRAY_TASK_ID",
        ),
        (
            None,
            None,
            env(&[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_STEP", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            "SLURM_ARRAY_TASK_STEP",
        ),
    ] {
        let err = Shard::resolve(spec, shards, &e).unwrap_err();
        assert_eq!(err.field.as_deref(), Some(field), "{err}");
    }
}

#[test]
fn the_slurm_recipe_runs_as_slurm_runs_it() {
    // without a Slurm cluster here: each array task is the script run with the variables
    // Slurm sets in it, then the merge script; the result equals the unsharded study
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_owned();
    let (out, full) = (tmp.path().join("study"), tmp.path().join("full"));
    // the recipe's own flags include --no-plots
    let study = STUDY[..STUDY.len() - 1].join(" ");
    for id in 10..14 {
        let o = Command::new("bash")
            .arg(root.join("deploy/slurm/sweep.sbatch"))
            .env("TSMC_HIL", BIN)
            .env("OUT", &out)
            .env("STUDY", &study)
            .env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "10")
            .env("SLURM_ARRAY_TASK_COUNT", "4")
            .output()
            .unwrap();
        ok(&o);
    }
    // a task run again (a requeue) keeps its part as it was
    let before = std::fs::read(part(&out, 1, 4)).unwrap();
    let again = Command::new("bash")
        .arg(root.join("deploy/slurm/sweep.sbatch"))
        .env("TSMC_HIL", BIN)
        .env("OUT", &out)
        .env("STUDY", &study)
        .env("SLURM_ARRAY_TASK_ID", "11")
        .env("SLURM_ARRAY_TASK_MIN", "10")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .output()
        .unwrap();
    ok(&again);
    assert_eq!(std::fs::read(part(&out, 1, 4)).unwrap(), before);
    let m = Command::new("bash")
        .arg(root.join("deploy/slurm/merge.sbatch"))
        .env("TSMC_HIL", BIN)
        .env("OUT", &out)
        .output()
        .unwrap();
    ok(&m);
    ok(&sweep(&full, &[], &[]));
    assert_eq!(
        std::fs::read(out.join("sweep.csv")).unwrap(),
        std::fs::read(full.join("sweep.csv")).unwrap()
    );
}

#[test]
fn merge_refuses_what_is_not_one_complete_study() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("p");
    for k in [0, 2] {
        ok(&sweep(&dir, &["--shard", &format!("{k}/3")], &[]));
    }
    // a part missing: named
    let m = merge(&dir);
    assert!(!m.status.success());
    let err = String::from_utf8_lossy(&m.stderr).to_string();
    assert!(err.contains("1 of 3 parts missing: 1"), "{err}");
    assert!(err.contains("run shares 1 of 3 again"), "{err}");
    ok(&sweep(&dir, &["--shard", "1/3"], &[]));
    ok(&merge(&dir));
    // a run index present twice (a row copied into another part): named
    let p0 = part(&dir, 0, 3);
    let p2 = std::fs::read_to_string(part(&dir, 2, 3)).unwrap();
    let extra = p2.lines().nth(1).unwrap().to_owned(); // run 2
    let mut t = std::fs::read_to_string(&p0).unwrap();
    t.push_str(&extra);
    t.push('\n');
    std::fs::write(&p0, &t).unwrap();
    let m = merge(&dir);
    let err = String::from_utf8_lossy(&m.stderr).to_string();
    assert!(
        !m.status.success() && err.contains("present more than once: 2"),
        "{err}"
    );
    // a run index missing (a row lost): named
    let kept: Vec<&str> = t
        .lines()
        .filter(|l| !l.starts_with("3,") && *l != extra)
        .collect();
    std::fs::write(&p0, kept.join("\n") + "\n").unwrap();
    let m = merge(&dir);
    let err = String::from_utf8_lossy(&m.stderr).to_string();
    assert!(
        !m.status.success() && err.contains("1 run index(es) missing: 3"),
        "{err}"
    );
    // a part of another study: refused
    let other = tmp.path().join("other");
    let o = Command::new(BIN)
        .args([
            "sweep",
            "--quiet",
            "--no-plots",
            "--duration=2",
            "--link=ideal",
            "--vary",
            "controller.gamma=0.1,0.2",
            "--shard",
            "1/3",
            "--out",
        ])
        .arg(&other)
        .output()
        .unwrap();
    ok(&o);
    std::fs::copy(part(&other, 1, 3), part(&dir, 1, 3)).unwrap();
    std::fs::copy(
        part(&other, 1, 3).with_extension("json"),
        part(&dir, 1, 3).with_extension("json"),
    )
    .unwrap();
    let m = merge(&dir);
    let err = String::from_utf8_lossy(&m.stderr).to_string();
    assert!(
        !m.status.success() && err.contains("another study"),
        "{err}"
    );
}

#[test]
fn bad_study_files_and_flags_are_refused_by_name() {
    use tsmc_hil::study::Study;
    let tmp = tempfile::tempdir().unwrap();
    let file = |text: &str| {
        let p = tmp.path().join("s.toml");
        std::fs::write(&p, text).unwrap();
        p
    };
    let cases: [(&str, &str); 7] = [
        ("[[vary]]\nkey = \"controller.rho\"\nvalues = [0.1]\n[monte_carlo]\nruns = 2\nsample = [\"arm.m2=uniform:1:2\"]\n", "not both"),
        ("link = \"carrier-pigeon\"\n[[vary]]\nkey = \"controller.rho\"\nvalues = [0.1]\n", "carrier-pigeon"),
        ("colour = \"red\"\n", "unknown field"),
        ("", "needs [[vary]]"),
        ("[[vary]]\nkey = \"controller.rhoo\"\nvalues = [0.1]\n", "controller.rhoo"),
        ("[monte_carlo]\nruns = 0\nsample = [\"arm.m2=uniform:1:2\"]\n", "--runs"),
        ("scenario = \"missing.toml\"\n[[vary]]\nkey = \"controller.rho\"\nvalues = [0.1]\n", "missing.toml"),
    ];
    for (text, needle) in cases {
        let e = Study::load(&file(text)).unwrap_err().to_string();
        assert!(e.contains(needle), "{text:?}: {e}");
    }
    // a wrong value in the file's `set` names the scenario field
    let e = Study::load(&file(
        "set = [\"arm.m1 = -1\"]\n[[vary]]\nkey = \"controller.rho\"\nvalues = [0.1]\n",
    ))
    .unwrap_err();
    assert_eq!(e.field(), Some("arm.m1"));
    // flags: a study file with --sample, --sample without --runs, merge of a folder that is not there
    for args in [
        vec![
            "sweep",
            "--study",
            "x.toml",
            "--sample",
            "arm.m2=uniform:1:2",
            "--runs=2",
        ],
        vec!["sweep", "--sample", "arm.m2=uniform:1:2"],
    ] {
        let o = Command::new(BIN).args(&args).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
    }
    let o = Command::new(BIN)
        .args(["sweep", "merge"])
        .arg(tmp.path().join("nowhere"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nowhere"));
}

/// The Kubernetes Indexed Job's semantics, by the variables Kubernetes sets (no cluster
/// runs here): the manifest's own container args (`deploy/k8s/sweep-job.yaml`, with 4
/// shards of 32 runs instead of 16 of 1,000, and a temporary folder for the volume), run
/// once a pod with `JOB_COMPLETION_INDEX` = 0…3; the pod of index 2 run again, as
/// `backoffLimitPerIndex` retries a failed pod (its part kept, byte for byte, by
/// `--resume`); then the merge: equal to the unsharded study.
#[test]
fn the_indexed_job_runs_as_kubernetes_runs_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_owned();
    let yaml = std::fs::read_to_string(root.join("deploy/k8s/sweep-job.yaml")).unwrap();
    let args: Vec<String> = yaml
        .lines()
        .skip_while(|l| l.trim() != "args:")
        .skip(1)
        .take_while(|l| l.trim_start().starts_with("- "))
        .map(|l| l.trim_start().trim_start_matches("- ").to_owned())
        .collect();
    assert_eq!(args.first().map(String::as_str), Some("sweep"), "{args:?}");
    assert!(args.iter().any(|a| a == "--shards=16"), "{args:?}");
    let tmp = tempfile::tempdir().unwrap();
    let (out, full) = (tmp.path().join("study"), tmp.path().join("full"));
    let pod_args: Vec<String> = args
        .iter()
        .map(|a| match a.as_str() {
            "--shards=16" => "--shards=4".to_owned(),
            "--runs=1000" => "--runs=32".to_owned(),
            "--out=/study" => format!("--out={}", out.display()),
            other => other.to_owned(),
        })
        .collect();
    let pod = |k: usize| {
        let mut c = Command::new(BIN);
        c.args(&pod_args);
        outside_a_scheduler(&mut c);
        c.env("JOB_COMPLETION_INDEX", k.to_string());
        c.output().unwrap()
    };
    for k in 0..4 {
        ok(&pod(k));
    }
    let before = std::fs::read(part(&out, 2, 4)).unwrap();
    ok(&pod(2));
    assert_eq!(std::fs::read(part(&out, 2, 4)).unwrap(), before);
    ok(&merge(&out));
    let unsharded: Vec<String> = pod_args
        .iter()
        .filter(|a| !a.starts_with("--shards=") && !a.starts_with("--out="))
        .cloned()
        .chain([format!("--out={}", full.display())])
        .collect();
    let mut c = Command::new(BIN);
    c.args(&unsharded);
    outside_a_scheduler(&mut c);
    ok(&c.output().unwrap());
    assert_eq!(
        std::fs::read(out.join("sweep.csv")).unwrap(),
        std::fs::read(full.join("sweep.csv")).unwrap()
    );
}

/// A key varied twice would have its first axis (or sample) overwritten in every run,
/// so the study's column would lie: refused, naming the key, from the CLI, a study
/// value and a Monte-Carlo sample.
#[test]
fn a_key_varied_twice_is_refused_by_name() {
    use tsmc_hil::study::design::Design;
    use tsmc_hil::study::sweep::Axis;
    use tsmc_hil::study::Study;
    use tsmc_hil::{LinkKind, Scenario};
    let axes = vec![
        Axis::parse("link.drop=0,0.1").unwrap(),
        Axis::parse("link.drop=0.2,0.3").unwrap(),
    ];
    let e = Study::grid(&Scenario::section4(), axes, LinkKind::Uart).unwrap_err();
    assert!(
        e.to_string().contains("link.drop") && e.to_string().contains("twice"),
        "{e}"
    );
    let table = toml::from_str::<toml::Table>(tsmc_hil::scenario::SECTION4).unwrap();
    let specs = [
        "arm.m2=normal:1:0.1".to_string(),
        "arm.m2=uniform:1:2".to_string(),
    ];
    let e = Design::monte_carlo(&specs, 10, 1, &table).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("arm.m2"), "{e}");
    assert!(e.message.contains("twice"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args([
            "sweep",
            "--vary",
            "controller.k=1,2",
            "--vary",
            "controller.k=3,4",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("controller.k") && err.contains("twice"),
        "{err}"
    );
}

/// A study file keeps its own law: `sweep --study FILE` without `--laws` runs the law
/// of the study's scenario (as the Python path and `Study` do), not the CLI's default,
/// so the same file gives one answer: equal, byte for byte, to naming that law, and
/// unlike another law.
#[test]
fn a_study_file_runs_its_own_law() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("study.toml");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/section4.toml");
    std::fs::write(
        &file,
        format!(
            "scenario = {:?}\nlink = \"ideal\"\nset = [\"duration = 1.5\", \"controller.law = \\\"linear\\\"\"]\n\n[[vary]]\nkey = \"controller.rho\"\nvalues = [0.1, 0.2]\n",
            scenario.display().to_string()
        ),
    )
    .unwrap();
    let run = |out: &str, laws: &[&str]| {
        let out = dir.path().join(out);
        let mut c = Command::new(BIN);
        c.args(["sweep", "--quiet", "--no-plots", "--study"])
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .args(laws);
        outside_a_scheduler(&mut c);
        let o = c.output().unwrap();
        ok(&o);
        out
    };
    let own = std::fs::read(run("own", &[]).join("sweep.csv")).unwrap();
    let linear =
        std::fs::read(run("linear", &["--laws", "linear"]).join("sweep_linear.csv")).unwrap();
    let paper = std::fs::read(run("paper", &["--laws", "paper"]).join("sweep_paper.csv")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&own).lines().count(),
        3,
        "a header and two runs"
    );
    assert_eq!(own, linear, "the study's own law is linear");
    assert_ne!(own, paper);
}

/// A grid's bad value is refused when the study is made, naming the key and the entry
/// (it used to be accepted and fail each of its runs).
#[test]
fn a_bad_axis_value_is_refused_before_any_run() {
    use tsmc_hil::study::sweep::Axis;
    use tsmc_hil::study::Study;
    use tsmc_hil::{LinkKind, Scenario};
    for bad in ["nan", "-1", "inf"] {
        let axis = Axis {
            key: "controller.rho".into(),
            values: vec![0.1, bad.parse().unwrap()],
        };
        let e = Study::grid(&Scenario::section4(), vec![axis], LinkKind::Ideal).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("controller.rho") && text.contains("value 1"),
            "{bad}: {text}"
        );
    }
    let fine = Axis {
        key: "link.seed".into(),
        values: vec![1.0, 2.0],
    };
    assert!(Study::grid(&Scenario::section4(), vec![fine], LinkKind::Ideal).is_ok());
}
