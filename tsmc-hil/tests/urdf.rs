//! URDF in: the shipped arms load, links merge and joints lock as the physics says, and
//! every class of bad file or selection is refused naming the element and the rule.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{SMatrix, SVector, Vector3};
use tsmc_hil::scenario::urdf::{Urdf, UrdfChain, UrdfError};
use tsmc_plant::{Dynamics, SpatialArm};

fn robots() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots")
}

fn load(name: &str, joints: Option<&[&str]>) -> UrdfChain {
    let u = Urdf::load(&robots().join(name)).unwrap_or_else(|e| panic!("{e}"));
    let owned: Option<Vec<String>> = joints.map(|j| j.iter().map(|s| s.to_string()).collect());
    u.chain(owned.as_deref(), &BTreeMap::new())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn arm<const N: usize>(c: &UrdfChain) -> SpatialArm<N> {
    c.spatial_arm::<N>(Vector3::new(0.0, 0.0, -9.81))
        .expect("N joints")
}

const PANDA: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// The three shipped arms: their joints, limits and total moving mass, summed from the
/// files' `<mass>` elements by hand.
#[test]
fn shipped_arms_load() {
    let panda = load("panda.urdf", Some(&PANDA));
    assert_eq!(panda.joint_names, PANDA);
    // links 1–7 and the hand with its two fingers: 4.970684 + 0.646926 + 3.228604 +
    // 3.587895 + 1.225946 + 1.666555 + 0.735522 + 0.73 + 2·0.015
    let moving: f64 = panda.bodies.iter().map(|b| b.mass).sum();
    assert!((moving - 16.822132).abs() < 1e-9, "{moving}");
    assert_eq!(panda.limits[3].upper, Some(-0.0698));
    assert_eq!(panda.limits[0].effort, Some(87.0));
    assert_eq!(panda.tip_link, "panda_hand_tcp");
    // the hand and fingers are the last body's
    assert!(panda.links[6].iter().any(|l| l == "panda_leftfinger"));

    let ur5 = load("ur5.urdf", None);
    assert_eq!(ur5.joint_names.len(), 6);
    assert_eq!(ur5.joint_names[0], "shoulder_pan_joint");
    let moving: f64 = ur5.bodies.iter().map(|b| b.mass).sum();
    // shoulder 3.7 + upper arm 8.393 + forearm 2.275 + wrists 1.219 + 1.219 + 0.1879
    assert!((moving - 16.9939).abs() < 1e-9, "{moving}");

    let iiwa = load("iiwa.urdf", None);
    assert_eq!(iiwa.joint_names.len(), 7);
    assert!(iiwa.viscous.iter().all(|&v| v == 0.5));
}

/// A fixed child link is merged: the body's mass and centre of mass are the two links'.
#[test]
fn fixed_links_merge_into_their_body() {
    let text = two_links(
        r#"<joint name="tool" type="fixed"><parent link="b"/><child link="t"/><origin xyz="0 0 1"/></joint>
        <link name="t"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#,
    );
    let c = Urdf::parse(&text, "t.urdf")
        .unwrap()
        .chain(None, &BTreeMap::new())
        .unwrap();
    let b = c.bodies[0];
    assert_eq!(b.mass, 3.0);
    // b's centre at (0.5, 0, 0) with 2 kg, t's at (0, 0, 1) with 1 kg
    assert!((b.com - Vector3::new(1.0 / 3.0, 0.0, 1.0 / 3.0)).amax() < 1e-15);
    assert_eq!(c.tip_link, "t");
    assert_eq!(c.tip, Vector3::new(0.0, 0.0, 1.0));
}

/// A locked joint is rigid at its value: the chain with joint 2 of 3 locked at 0.7 has
/// the mass matrix of the full chain at q₂ = 0.7 with row and column 2 taken out.
#[test]
fn locked_joints_are_rigid_at_their_value() {
    let u = Urdf::load(&robots().join("panda.urdf")).unwrap();
    let three: Vec<String> = ["panda_joint1", "panda_joint2", "panda_joint3"]
        .map(String::from)
        .to_vec();
    let two: Vec<String> = ["panda_joint1", "panda_joint3"].map(String::from).to_vec();
    // joints 4–7 locked at their defaults (0 is outside joint 4's limits: lock it at −1)
    let mut locked = BTreeMap::from([("panda_joint4".to_string(), -1.0)]);
    let full = arm::<3>(&u.chain(Some(&three), &locked).unwrap());
    locked.insert("panda_joint2".into(), 0.7);
    let reduced = arm::<2>(&u.chain(Some(&two), &locked).unwrap());
    let q3 = SVector::<f64, 3>::new(0.3, 0.7, -0.4);
    let q2 = SVector::<f64, 2>::new(0.3, -0.4);
    let m3 = full.mass_matrix(&q3);
    let m2: SMatrix<f64, 2, 2> = reduced.mass_matrix(&q2);
    let want = SMatrix::<f64, 2, 2>::new(m3[(0, 0)], m3[(0, 2)], m3[(2, 0)], m3[(2, 2)]);
    // entries of order 0.1–1 through different frame compositions: ~10 ulp
    assert!((m2 - want).amax() < 1e-13, "{m2} {want}");
    let g3 = full.gravity(&q3);
    let g2 = reduced.gravity(&q2);
    assert!((g2 - SVector::<f64, 2>::new(g3[0], g3[2])).amax() < 1e-12);
}

/// A one-joint robot with room for more elements.
fn two_links(extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="t">
  <link name="base"/>
  <link name="b"><inertial><origin xyz="0.5 0 0"/><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="b"/><axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-1" upper="1"/></joint>
  {extra}
</robot>"#
    )
}

fn refused(text: &str, joints: Option<&[&str]>, locked: &[(&str, f64)]) -> UrdfError {
    let locked: BTreeMap<String, f64> = locked.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let owned: Option<Vec<String>> = joints.map(|j| j.iter().map(|s| s.to_string()).collect());
    match Urdf::parse(text, "bad.urdf").and_then(|u| u.chain(owned.as_deref(), &locked)) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

/// Every class of bad file: the message names the file, the element and the rule, and
/// the line where the element is.
#[test]
fn bad_files_are_refused_by_element() {
    let cases: Vec<(String, &str, &str)> = vec![
        ("<robot".into(), "the document", "not well-formed"),
        ("<sdf name=\"x\"/>".into(), "<sdf>", "not a URDF"),
        (two_links("").replace("<mass value=\"2\"/>", ""), "<inertial> of link \"b\"", "no <mass>"),
        (two_links("").replace("value=\"2\"", "value=\"-2\""), "<mass> of link \"b\"", "must be ≥ 0"),
        (two_links("").replace("value=\"2\"", "value=\"abc\""), "<mass> of link \"b\"", "not a finite number"),
        (two_links("").replace("value=\"2\"", "value=\"NaN\""), "<mass> of link \"b\"", "not a finite number"),
        (two_links("").replace("iyy=\"0.2\"", "iyy=\"-0.2\""), "<inertia> of link \"b\"", "not positive definite"),
        (two_links("").replace("ixx=\"0.1\"", "ixx=\"0.5\""), "<inertia> of link \"b\"", "triangle inequality"),
        (two_links("").replace("value=\"2\"", "value=\"0\""), "<inertia> of link \"b\"", "mass 0 must have an inertia of 0"),
        (two_links("<link name=\"b\"/>"), "<link name=\"b\">", "a second link"),
        (two_links("<link name=\"c\"/>"), "<link name=\"c\">", "a second root"),
        (two_links("<link name=\"c\"/><joint name=\"k\" type=\"fixed\"><parent link=\"base\"/><child link=\"b\"/></joint><joint name=\"k2\" type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/></joint>"), "<joint name=\"k\">", "already the child"),
        (two_links("<link name=\"c\"/><link name=\"d\"/><joint name=\"k\" type=\"fixed\"><parent link=\"c\"/><child link=\"d\"/></joint><joint name=\"k2\" type=\"fixed\"><parent link=\"d\"/><child link=\"c\"/></joint>"), "<link name=\"c\">", "loop"),
        (two_links("<link name=\"c\"/><joint name=\"k\" type=\"fixed\"><parent link=\"nope\"/><child link=\"c\"/></joint>"), "<parent> of joint \"k\"", "no link of the file"),
        (two_links("<link name=\"c\"/><joint name=\"k\" type=\"floating\"><parent link=\"b\"/><child link=\"c\"/></joint>"), "<joint name=\"k\">", "neither controlled nor locked"),
        (two_links("<link name=\"c\"/><joint name=\"k\" type=\"planar\"><parent link=\"b\"/><child link=\"c\"/></joint>"), "<joint name=\"k\">", "neither controlled nor locked"),
        (two_links("<link name=\"c\"/><joint name=\"k\" type=\"hinge\"><parent link=\"b\"/><child link=\"c\"/></joint>"), "<joint name=\"k\">", "not one of"),
        (two_links("").replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"), "<axis> of joint \"j\"", "cannot be zero"),
        (two_links("").replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1\"/>"), "<axis> of joint \"j\"", "three finite numbers"),
        (two_links("").replace("<limit effort=\"10\" velocity=\"1\" lower=\"-1\" upper=\"1\"/>", ""), "<joint name=\"j\">", "needs a <limit>"),
        (two_links("").replace("effort=\"10\" ", ""), "<limit> of joint \"j\"", "effort and velocity"),
        (two_links("").replace("lower=\"-1\"", "lower=\"2\""), "<limit> of joint \"j\"", "above upper"),
        (two_links("").replace("<mass value=\"2\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.2\" iyz=\"0\" izz=\"0.2\"/>", "<mass value=\"0\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>"), "<joint name=\"j\">", "moves no mass"),
    ];
    for (text, element, rule) in &cases {
        let e = refused(text, None, &[]);
        let msg = e.to_string();
        assert!(msg.starts_with("bad.urdf:"), "{msg}");
        assert_eq!(&e.element, element, "{msg}");
        assert!(e.rule.contains(rule), "{msg} lacks {rule:?}");
        assert!(e.at.is_some(), "{msg} has no position");
    }
    // the position is the element's own line
    let e = refused(
        &two_links("").replace("value=\"2\"", "value=\"-2\""),
        None,
        &[],
    );
    assert_eq!(e.at.map(|a| a.0), Some(4));
}

/// Every class of bad selection names the key and the entry.
#[test]
fn bad_selections_are_refused_by_key() {
    let chain3 = two_links(
        r#"<link name="c"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <joint name="k" type="revolute"><parent link="b"/><child link="c"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
        <link name="d"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <joint name="m" type="revolute"><parent link="b"/><child link="d"/><mimic joint="k"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
        <link name="e"/><joint name="f" type="fixed"><parent link="c"/><child link="e"/></joint>"#,
    );
    // (arm.joints, arm.locked, the key named, the rule)
    type Case<'a> = (Option<Vec<&'a str>>, Vec<(&'a str, f64)>, &'a str, &'a str);
    let cases: Vec<Case> = vec![
        (Some(vec![]), vec![], "arm.joints", "is empty"),
        (
            Some(vec!["j", "nope"]),
            vec![],
            "arm.joints[1]",
            "no joint of the file",
        ),
        (
            Some(vec!["j", "j"]),
            vec![],
            "arm.joints[1]",
            "listed twice",
        ),
        (Some(vec!["j", "f"]), vec![], "arm.joints[1]", "fixed joint"),
        (Some(vec!["j", "m"]), vec![], "arm.joints[1]", "mimics"),
        (
            Some(vec!["k", "j"]),
            vec![],
            "arm.joints[1]",
            "from the base out",
        ),
        (
            Some(vec!["j"]),
            vec![("nope", 0.0)],
            "arm.locked.nope",
            "no joint of the file",
        ),
        (
            Some(vec!["j"]),
            vec![("j", 0.0)],
            "arm.locked.j",
            "is controlled",
        ),
        (
            Some(vec!["j"]),
            vec![("f", 0.0)],
            "arm.locked.f",
            "fixed joint",
        ),
        (
            Some(vec!["j"]),
            vec![("k", 1.5)],
            "arm.locked.k",
            "outside the joint's limits",
        ),
        (
            Some(vec!["j"]),
            vec![("k", f64::NAN)],
            "arm.locked.k",
            "finite",
        ),
    ];
    for (joints, locked, key, rule) in &cases {
        let e = refused(&chain3, joints.as_deref(), locked);
        assert_eq!(&e.element, key, "{e}");
        assert!(e.rule.contains(rule), "{e} lacks {rule:?}");
    }
    // two branches: a second movable joint off b, beside k
    let branches = chain3.replace("<mimic joint=\"k\"/>", "");
    let e = refused(&branches, Some(&["k", "m"]), &[]);
    assert!(e.rule.contains("different branches"), "{e}");
    // the default selection skips the mimic joint
    let c = Urdf::parse(&chain3, "ok.urdf")
        .unwrap()
        .chain(None, &BTreeMap::new())
        .unwrap();
    assert_eq!(c.joint_names, ["j", "k"]);
    // and d (the mimic joint's child, locked at 0) joins body j
    assert!(c.links[0].iter().any(|l| l == "d"));
}

/// A file that cannot be read says why, as an `io::ErrorKind`.
#[test]
fn missing_file_is_not_found() {
    let e = match Urdf::load(Path::new("robots/nope.urdf")) {
        Err(e) => e,
        Ok(_) => panic!("a missing file loaded"),
    };
    assert_eq!(e.io, Some(std::io::ErrorKind::NotFound));
    assert!(
        e.to_string()
            .starts_with("robots/nope.urdf: the file: cannot be read"),
        "{e}"
    );
}

fn scenarios() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// The three shipped URDF scenarios load (their arm.urdf relative to the scenario file),
/// name their parameters in URDF terms, and track on the emulated link: 2 s, every
/// joint's error at the end below a tenth of its initial 0.1 rad.
#[test]
fn shipped_urdf_scenarios_track() {
    use tsmc_hil::{simulate, LinkKind, Scenario, Status};
    for (name, n, q) in [("panda", 7, 70), ("ur5", 6, 60), ("iiwa", 7, 84)] {
        let file = scenarios().join(format!("{name}.toml"));
        let s = Scenario::load(Some(&file), &["duration = 2".to_string()])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((s.arm.joints(), s.arm.parameters()), (n, q), "{name}");
        let names = s.parameter_names();
        assert_eq!(names.len(), q);
        let run = simulate(&s, LinkKind::Uart).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(run.summary.outcome.status, Status::Ok, "{name}");
        assert_eq!(run.summary.parameter_names, names);
        let tr = run.trace();
        let last = &tr.e[(tr.rows - 1) * n..tr.rows * n];
        // the error starts at 0.1 rad on every joint; the sliding surface's 0.2 s time
        // constant brings it below 1e-2 within 2 s (the full runs reach ~1e-3)
        assert!(last.iter().all(|e| e.abs() < 1e-2), "{name}: {last:?}");
    }
}

/// A URDF scenario's bad values are refused by key: a joint the file does not have, a
/// locked joint outside its limits, a reference beyond the URDF's limits, a file that
/// is not there.
#[test]
fn bad_urdf_scenarios_are_refused_by_key() {
    use tsmc_hil::Scenario;
    let file = scenarios().join("panda.toml");
    let refuse = |set: &str| match Scenario::load(Some(&file), &[set.to_string()]) {
        Ok(_) => panic!("{set} accepted"),
        Err(e) => e,
    };
    let e = refuse("arm.joints = [\"panda_joint1\", \"nope\"]");
    assert_eq!(e.field.as_deref(), Some("arm.joints[1]"), "{e}");
    assert!(e.message.contains("no joint of the file"), "{e}");
    let e = refuse("arm.locked.panda_finger_joint1 = 0.5");
    assert_eq!(
        e.field.as_deref(),
        Some("arm.locked.panda_finger_joint1"),
        "{e}"
    );
    assert!(e.message.contains("outside the joint's limits"), "{e}");
    let e = refuse("reference.offset = [0.0, -0.785, 0.0, -0.1, 0.0, 1.571, 0.785]");
    assert_eq!(e.field.as_deref(), Some("reference.offset[3]"), "{e}");
    assert!(e.message.contains("outside the URDF's limits"), "{e}");
    let e = refuse("reference.omega = [[9.0, 2.1], [0.9, 1.7], [1.0, 1.3], [0.7, 1.9], [1.1, 2.3], [0.6, 1.5], [1.2, 2.5]]");
    assert!(e.message.contains("velocity limit"), "{e}");
    let e = refuse("arm.urdf = \"../robots/nope.urdf\"");
    assert_eq!(e.field.as_deref(), Some("arm.urdf"), "{e}");
    assert!(e.message.contains("cannot be read"), "{e}");
    let e = refuse("arm.gravity = [0.0, 0.0, nan]");
    assert_eq!(e.field.as_deref(), Some("arm.gravity[2]"), "{e}");
    // Â(0) both ways, or neither
    let e = refuse("controller.a_hat0 = [1.0]");
    assert_eq!(e.field.as_deref(), Some("controller.a_hat0_scale"), "{e}");
}

/// The base set of each shipped arm has the count the identification literature gives
/// (Panda and iiwa 43 rigid-body parameters, UR5 36; friction adds two a joint, all
/// independent), and a scenario on it estimates that many, named in URDF terms.
#[test]
fn base_set_scenarios_estimate_the_base_parameters() {
    use tsmc_hil::Scenario;
    for (name, q, b) in [("panda", 70, 43), ("ur5", 60, 36), ("iiwa", 84, 43 + 14)] {
        let file = scenarios().join(format!("{name}.toml"));
        let s = Scenario::load(
            Some(&file),
            &["duration = 2".into(), "arm.parameter_set = \"base\"".into()],
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.arm.parameters(), b, "{name}: base count (full {q})");
        let names = s.parameter_names();
        assert_eq!(names.len(), b, "{name}");
        // a combination is marked, a parameter that stands alone is not
        assert!(
            names.iter().any(|n| n.starts_with("base:")),
            "{name}: {names:?}"
        );
        assert!(
            names.iter().any(|n| !n.starts_with("base:")),
            "{name}: {names:?}"
        );
    }
}

/// The base set changes the parameterisation, not the controller: with the estimates
/// frozen (`no-adaptation`), the base-set controller at `Â_b = A_ind + β A_dep` of the
/// full one's `Â` gives the same torque at every state. Both are stepped on the same
/// measurements (the states of the full set's closed loop on the ideal link, 1 s of
/// each arm, with and without the friction columns): the torque and the filtered
/// prediction error `e_f` agree, whose regressor `W` takes the selection too (the
/// potential-energy constant a dependent parameter carries is cancelled by the `W`
/// filter's start at `−H(0)`; were it not, `e_f` would differ by that constant's
/// filtered share from the first steps). Fed the same states, not run in two closed
/// loops: the singularity guard and a Coulomb column switch where an error or a
/// velocity crosses a threshold, and two loops 1e-12 apart cross it a step apart
/// (seen on the iiwa at 55 ms). Tolerance: `β` comes from a least-squares solve, exact
/// to ~1e-13 relative; seen on the Panda: 2e-14 N m, 2e-13 J. 1e-10 (N m, J) is far
/// above that and far below what a wrong column (a parameter of 1e-3 or more) changes.
#[test]
fn base_set_and_full_set_are_the_same_controller() {
    use tsmc_hil::dynamic::Controller;
    use tsmc_hil::{simulate, LinkKind, Scenario, Status};
    for (name, friction) in [
        ("panda", false),
        ("ur5", false),
        ("ur5", true),
        ("iiwa", false),
        ("iiwa", true),
    ] {
        let file = scenarios().join(format!("{name}.toml"));
        let load = |set: &str| {
            let over: Vec<String> = vec![
                "duration = 1".into(),
                format!("arm.friction = {friction}"),
                "controller.law = \"no-adaptation\"".into(),
                format!("arm.parameter_set = \"{set}\""),
            ];
            Scenario::load(Some(&file), &over).unwrap_or_else(|e| panic!("{name}: {e}"))
        };
        let (sf, sb) = (load("full"), load("base"));
        let run = simulate(&sf, LinkKind::Ideal).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(run.summary.outcome.status, Status::Ok, "{name}");
        let tr = run.trace();
        let n = tr.joints;
        let (mut full, mut base) = (Controller::new(&sf).unwrap(), Controller::new(&sb).unwrap());
        assert!(base.parameters() < full.parameters(), "{name}");
        let (mut dtau, mut def, mut biggest_ef) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..tr.rows {
            let (q, qd) = (&tr.q[k * n..(k + 1) * n], &tr.qd[k * n..(k + 1) * n]);
            let dt = if k == 0 {
                sf.period
            } else {
                tr.t[k] - tr.t[k - 1]
            };
            let a = full.step(q, qd, tr.t[k], dt).unwrap();
            let b = base.step(q, qd, tr.t[k], dt).unwrap();
            for (x, y) in a.torque.iter().zip(&b.torque) {
                dtau = dtau.max((x - y).abs());
            }
            def = def.max((a.e_f - b.e_f).abs());
            biggest_ef = biggest_ef.max(a.e_f.abs());
        }
        assert!(
            dtau < 1e-10 && def < 1e-10,
            "{name} ({friction}): {dtau:e} N m, {def:e} J"
        );
        // and e_f is not trivially zero: the torque does work on the arm
        assert!(biggest_ef > 1e-4, "{name}: {biggest_ef:e}");
    }
}

/// A base-set scenario refuses a per-parameter list of the full set's length, naming
/// the key and the count it needs.
#[test]
fn base_set_lists_have_the_base_count() {
    use tsmc_hil::Scenario;
    let file = scenarios().join("ur5.toml");
    let err = Scenario::load(
        Some(&file),
        &[
            "arm.parameter_set = \"base\"".into(),
            format!("controller.adaptation = [{}]", vec!["0.1"; 60].join(", ")),
        ],
    )
    .expect_err("60 gains for 36 parameters");
    assert_eq!(err.field.as_deref(), Some("controller.adaptation"), "{err}");
    assert!(err.message.contains("36 entries expected"), "{err}");
    let ok = Scenario::load(
        Some(&file),
        &[
            "arm.parameter_set = \"base\"".into(),
            format!("controller.adaptation = [{}]", vec!["0.1"; 36].join(", ")),
        ],
    );
    assert!(ok.is_ok(), "{:?}", ok.err());
}

/// An exciting reference for a URDF arm is optimised on its base set: on the full set
/// `λ_min(∫YᵀY)` is 0 for every reference, and the optimiser says so by key.
#[test]
fn optimise_reference_on_a_urdf_arm_needs_the_base_set() {
    use tsmc_hil::scenario::exciting::{optimise, DesignOptions};
    use tsmc_hil::Scenario;
    let s = Scenario::load(Some(&scenarios().join("ur5.toml")), &[]).unwrap();
    let e = optimise(&s, &DesignOptions::default()).expect_err("full set");
    assert_eq!(e.field.as_deref(), Some("arm.parameter_set"), "{e}");
    assert!(e.message.contains("base"), "{e}");
}
