//! The planar n-link model of the core against the independent n-link plant, for
//! N = 1, 2, 3, 4, random arms and random states, through the public identity helper
//! (`tsmc_plant::check_model`), plus an energy balance along a driven trajectory and the
//! helper's power to reject a wrong parameter vector.

use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tsmc_core::identities::{State, TOLERANCE};
use tsmc_core::{ArmModel, PlanarLink, PlanarParams, Real};
use tsmc_plant::{check_model, Body, Dynamics, PlanarArm, Plant, PlantConfig, SensorConfig};

/// A random physically meaningful arm: masses 0.2–3 kg, lengths 0.2–1.2 m, centre of
/// mass inside the link, inertia up to that of a uniform rod twice as heavy.
fn random_arm<const N: usize>(rng: &mut ChaCha8Rng) -> [Body; N] {
    std::array::from_fn(|_| {
        let mass = rng.random_range(0.2..3.0);
        let length = rng.random_range(0.2..1.2);
        Body {
            mass,
            length,
            com: rng.random_range(0.05..0.95) * length,
            inertia: rng.random_range(0.01..2.0) * mass * length * length / 12.0,
            friction: rng.random_range(0.0..0.5),
        }
    })
}

/// The same arm as the core's physical description.
pub fn links<T: Real, const N: usize>(bodies: &[Body; N]) -> [PlanarLink<T>; N] {
    bodies.map(|b| b.link())
}

fn random_state<const N: usize>(rng: &mut ChaCha8Rng) -> State<N> {
    let mut v = |r: f64| SVector::<f64, N>::from_fn(|_, _| rng.random_range(-r..r));
    State {
        q: v(3.2),
        qd: v(3.0),
        qdd: v(10.0),
        qd_r: v(3.0),
        qdd_r: v(10.0),
    }
}

/// All seven identities within the helper's tolerance at 200 states of each of 10 arms.
/// With `Q = 3N` given explicitly (the model checks `Q = 3N` when compiled).
fn identities<const N: usize, const Q: usize>(seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..10 {
        let bodies = random_arm::<N>(&mut rng);
        let g = rng.random_range(0.0..10.0);
        let plant = PlanarArm { links: bodies, g };
        let params = PlanarParams::<f64, N> {
            links: links(&bodies),
            g,
        };
        let (model, a) = (params.model(), params.parameters::<Q>());
        for _ in 0..200 {
            let state = random_state::<N>(&mut rng);
            let r = check_model(&model, &a, &plant, &state);
            if let Err(f) = r.within(TOLERANCE) {
                panic!("N = {N}: {f} at {state:?}\n{r:?}");
            }
            // The rigid-body terms are exact algebra on both sides (no finite
            // differences): a few hundred ulps of terms of order 100 at most.
            assert!(r.torque.unwrap() < 1e-13, "N = {N}: torque {r:?}");
            assert!(r.energy.unwrap() < 1e-13, "N = {N}: energy {r:?}");
        }
    }
}

#[test]
fn identities_one_link() {
    identities::<1, 3>(1);
}

#[test]
fn identities_two_links() {
    identities::<2, 6>(2);
}

#[test]
fn identities_three_links() {
    identities::<3, 9>(3);
}

#[test]
fn identities_four_links() {
    identities::<4, 12>(4);
}

/// A parameter vector 1 % off in any single entry fails the comparison with the plant:
/// the helper can tell a right model from a slightly wrong one.
#[test]
fn a_wrong_parameter_fails() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let bodies = random_arm::<3>(&mut rng);
    let plant = PlanarArm {
        links: bodies,
        g: 9.81,
    };
    let params = PlanarParams::<f64, 3> {
        links: links(&bodies),
        g: 9.81,
    };
    let a = params.parameters::<9>();
    let states: Vec<State<3>> = (0..20).map(|_| random_state(&mut rng)).collect();
    for i in 0..9 {
        let mut wrong = a;
        wrong[i] *= 1.01;
        let failed = states.iter().any(|s| {
            check_model(&params.model(), &wrong, &plant, s)
                .within(TOLERANCE)
                .is_err()
        });
        assert!(failed, "a{} 1 % off passes", i + 1);
    }
}

/// Along a driven 3-link trajectory, `HᵀA(t) − HᵀA(0) = ∫τᵀΘ̇ − ∫FᵀΘ̇` with the plant's
/// integrated work (RK4 at 0.1 ms), in f64 and f32.
fn energy_balance<T: Real>() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let bodies = random_arm::<3>(&mut rng);
    let params = PlanarParams::<T, 3> {
        links: links(&bodies),
        g: T::of(9.81),
    };
    let (model, a) = (params.model(), params.parameters::<9>());
    let arm = PlanarArm {
        links: bodies,
        g: 9.81,
    };
    let mut plant = Plant::new(PlantConfig {
        arm,
        q0: SVector::<f64, 3>::new(0.5, -0.4, 0.9),
        qd0: SVector::zeros(),
        max_substep: 1e-4,
        disturbance: None,
        coulomb: SVector::zeros(),
        coulomb_velocity: 1e-2,
        payload: None,
        torque_limit: None,
        sensor: SensorConfig::default(),
    });
    let energy = |p: &Plant<PlanarArm<3>, 3>| {
        let s = p.state();
        let h: SVector<T, 9> = model.energy_regressor(&s.q.map(T::of), &s.qd.map(T::of));
        h.dot(&a).to_f64()
    };
    let e0 = energy(&plant);
    let mut max_ke: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        plant.set_torque(SVector::<f64, 3>::new(
            15.0 * (1.3 * t).sin() + 10.0,
            6.0 * (2.1 * t).cos(),
            2.0 * (3.7 * t).sin(),
        ));
        plant.advance_to(t + 1e-3);
        let s = plant.state();
        let w = plant.work();
        max_ke = max_ke.max(plant.arm().kinetic(&s.q, &s.qd));
        // RK4 error plus T's rounding of energies up to ~70 J (64 eps each). The RK4
        // error was measured at 2.8e-8 J (worst over the run) and falls 16× at half the
        // substep, so it is integration error; 1e-7 J leaves a margin of 3.5.
        let tol = 1e-7 + 64.0 * T::EPSILON.to_f64() * 50.0;
        let (lhs, rhs) = (energy(&plant) - e0, w.motor - w.friction);
        assert!((lhs - rhs).abs() < tol, "t = {t}: ΔE {lhs} vs work {rhs}");
    }
    assert!(max_ke > 1.0, "trajectory too gentle: {max_ke} J");
}

#[test]
fn energy_balance_f64() {
    energy_balance::<f64>();
}

#[test]
fn energy_balance_f32() {
    energy_balance::<f32>();
}

/// The f32 regressors agree with the f64 ones to f32 rounding (relative 1e-5 of the
/// largest entry: N = 4 sums of ~10 products, a few ulps of 6e-8 each, with margin).
#[test]
fn f32_agrees_with_f64() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let bodies = random_arm::<4>(&mut rng);
    let m64 = PlanarParams::<f64, 4> {
        links: links(&bodies),
        g: 9.81,
    }
    .model();
    let m32 = PlanarParams::<f32, 4> {
        links: links(&bodies),
        g: 9.81,
    }
    .model();
    for _ in 0..200 {
        let s = random_state::<4>(&mut rng);
        let f = |v: &SVector<f64, 4>| v.map(|x| x as f32);
        let r64: tsmc_core::Regressors<f64, 4, 12> = m64.regressors(&s.q, &s.qd, &s.qd_r, &s.qdd_r);
        let r32: tsmc_core::Regressors<f32, 4, 12> =
            m32.regressors(&f(&s.q), &f(&s.qd), &f(&s.qd_r), &f(&s.qdd_r));
        let y = r32.y.map(f64::from) - r64.y;
        assert!(y.amax() < 1e-5 * (1.0 + r64.y.amax()), "{y}");
        let h = r32.h.map(f64::from) - r64.h;
        assert!(h.amax() < 1e-5 * (1.0 + r64.h.amax()), "{h}");
    }
    // the plant's M is positive definite and the model's agrees
    let plant = PlanarArm {
        links: bodies,
        g: 9.81,
    };
    let q = SVector::<f64, 4>::new(0.1, 2.0, -1.0, 0.5);
    assert!(plant.mass_matrix(&q).cholesky().is_some());
}

/// The shipped three-link scenario tracks in closed loop through the emulated serial
/// link (the node's code, framing, a 921,600-baud UART): 10 s, the paper's law.
#[test]
fn three_links_track_through_the_emulated_link() {
    use tsmc_hil::run::{run_with, LinkKind};
    use tsmc_hil::scenario::{Scenario, THREE_LINK};
    let s = Scenario::parse(THREE_LINK, &["duration=10".into()]).unwrap();
    let (r, warning) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    assert_eq!(warning, None);
    let l = r.summary.link_stats.clone().unwrap();
    assert_eq!(
        (l.deadline_misses, l.periods_without_command),
        (0, 0),
        "{l:?}"
    );
    assert_eq!(r.summary.non_finite_samples, 0);
    assert_eq!(r.summary.joints.len(), 3);
    assert_eq!(r.summary.true_parameters.len(), 9);
    for (i, j) in r.summary.joints.iter().enumerate() {
        // Measured: max |e| after 1 s 6.6e-3 / 2.4e-3 / 4.8e-3 rad, RMS after 5 s
        // 1.3e-5 / 5.5e-5 / 6.7e-5 rad, all three below 1e-3 rad for good by 1.9 s.
        // The bounds are the sweep's tracking bound (0.05 rad) for the transient and
        // 1e-3 rad (20× the measured) for the RMS; without adaptation joint 1 stays
        // 0.4 rad off (RMS), so both would catch a controller that does not adapt.
        assert!(
            j.max_abs_error_after_1s.unwrap() < 0.05,
            "joint {}: {j:?}",
            i + 1
        );
        assert!(
            j.rms_error_after_5s.unwrap() < 1e-3,
            "joint {}: {j:?}",
            i + 1
        );
        assert!(
            j.settle_time_1e3.is_some_and(|t| t < 5.0),
            "joint {}: {j:?}",
            i + 1
        );
    }
}

/// Through a zero-delay emulated link the node (tsmc-proto, generic over the arm)
/// steps the planar controller exactly as the ideal link does: bit-for-bit equal
/// torques over 2 s.
#[test]
fn three_links_zero_delay_link_is_the_ideal_link() {
    use tsmc_hil::run::{run_with, LinkKind};
    use tsmc_hil::scenario::{Scenario, THREE_LINK};
    let over = |extra: &[&str]| {
        let mut o: Vec<String> = vec!["duration=2".into()];
        o.extend(extra.iter().map(|x| x.to_string()));
        Scenario::parse(THREE_LINK, &o).unwrap()
    };
    let ideal = run_with(&over(&[]), LinkKind::Ideal, &tsmc_hil::NoProgress)
        .unwrap()
        .0;
    let zero = over(&["link.baud=0", "link.latency=0", "link.compute=0"]);
    let uart = run_with(&zero, LinkKind::Uart, &tsmc_hil::NoProgress)
        .unwrap()
        .0;
    assert_eq!(ideal.rows.len(), uart.rows.len());
    for (a, b) in ideal.rows.iter().zip(&uart.rows) {
        assert_eq!(a.tau(), b.tau(), "t = {}", a.t());
        assert_eq!(a.q(), b.q());
    }
}

/// A scenario for a planar chain of `n` identical links, every option on (the largest
/// Hello), per-joint fields given once for all joints.
fn chain_scenario(n: usize) -> String {
    let link = "{ mass = 1.0, length = 0.3, com = 0.15, inertia = 0.01, friction = 0.1 }";
    let rows = |row: &str| vec![row; n].join(", ");
    let mut a0 = vec!["0.3"; n];
    a0.extend(vec!["0.5"; n]);
    a0.extend(vec!["0.0"; n]);
    format!(
        r#"name = "chain{n}"
duration = 1.0
period = 1e-3
precision = "f32"
decimate = 10
[controller]
law = "paper"
lambda = 10.0
k = 1.5
rho = 0.1
adaptation = 0.5
gamma = 0.1
lambda_f = 10.0
p = [13, 15]
r = [9, 11]
a_hat0 = [{a0}]
error_floor = 1e-6
boundary_layer = 1e-3
projection_lower = 0.0
projection_upper = 5.0
torque_limit = 200.0
[arm]
model = "planar"
g = 9.81
links = [{links}]
[initial]
q = 0.2
qd = 0.0
[reference]
offset = 0.2
amplitude = [{amp}]
omega = [{omega}]
phase = [{phase}]
[plant]
max_substep = 1e-3
"#,
        a0 = a0.join(", "),
        links = rows(link),
        amp = rows("[0.1, 0.1]"),
        omega = rows("[0.7, 0.1]"),
        phase = rows("[0.0, 0.0]"),
    )
}

/// Every chain the scenarios describe (1 to 6 links) handshakes over the emulated link
/// with every option on — the largest Hello (445 bytes at six links) fits the frame
/// limit — and runs a second of closed loop with nothing non-finite; a seventh link is
/// refused with the field named.
#[test]
fn every_chain_size_handshakes_and_runs() {
    use tsmc_hil::run::{run_with, Experiment, LinkKind, Target};
    use tsmc_hil::scenario::Scenario;
    for n in 1..=6 {
        // at 6 links the frames need more than 921,600 baud at 1 kHz: give it 4 Mbaud
        let s = Scenario::parse(&chain_scenario(n), &["link.baud=4000000".into()])
            .unwrap_or_else(|e| panic!("{n} links: {e}"));
        assert_eq!(
            Experiment::new(s.clone(), Target::Uart).and_then(|x| x.feasibility()),
            Ok(None),
            "{n} links"
        );
        let (r, _) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
        assert_eq!(r.summary.non_finite_samples, 0, "{n} links");
        assert_eq!(r.summary.joints.len(), n);
        let l = r.summary.link_stats.unwrap();
        assert_eq!(l.deadline_misses, 0, "{n} links: {l:?}");
    }
    let e = Scenario::parse(&chain_scenario(7), &[]).unwrap_err();
    assert!(
        e.to_string()
            .contains("`arm.links`: 1 to 6 links supported, 7 given"),
        "{e}"
    );
}

/// Theorem 1's reaching-time bound (21) for the three-link arm, in the case it can be
/// evaluated (correction 10): exact parameters, no adaptation, `V = ½SᵀMS`,
/// `α_m = k_min (2/m̄)^η`. `m̄` and `m_min` are the extreme eigenvalues of `M` over a
/// 120 × 120 grid of (θ2, θ3) (`M` does not depend on θ1); a grid maximum is at most the
/// true one, so the bound computed from it is, if anything, tighter. The surface is
/// "reached" when `|S|` enters the band the sampled switching term leaves it in,
/// `ρ dt / m_min` per component.
#[test]
fn three_links_reach_the_surface_within_the_bound() {
    use nalgebra::SymmetricEigen;
    use tsmc_core::{reaching_time_bound, OddRatio};
    use tsmc_hil::scenario::{ArmSpec, Scenario, THREE_LINK};
    let s = Scenario::parse(THREE_LINK, &[]).unwrap();
    let ArmSpec::Planar(spec) = &s.arm else {
        panic!("three-link scenario is planar")
    };
    let plant_arm = spec.chain::<3>().unwrap();
    let params = plant_arm.params::<f64>();
    let a = params.parameters::<9>();
    let (mut m_bar, mut m_min) = (0.0_f64, f64::INFINITY);
    for i in 0..120 {
        for j in 0..120 {
            let step = std::f64::consts::TAU / 120.0;
            let q = SVector::<f64, 3>::new(0.0, i as f64 * step, j as f64 * step);
            let eig = SymmetricEigen::new(plant_arm.mass_matrix(&q)).eigenvalues;
            m_bar = m_bar.max(eig.max());
            m_min = m_min.min(eig.min());
        }
    }
    let mut cfg = tsmc_core::Config::<f64, 3, 9>::with_paper_gains(a);
    cfg.gains.adaptation = SVector::zeros();
    let dt = 1e-3;
    let band = 0.1 * dt / m_min;
    let reference = s.reference::<3>().unwrap();
    let mut pc = s.plant_config(plant_arm).unwrap();
    pc.q0 = reference.evaluate(0.0).q + SVector::<f64, 3>::new(0.1, -0.1, 0.1);
    let (mut v0, mut reached) = (None, None);
    tsmc_tests::run_arm(params.model(), cfg, pc, &reference, dt, 20_000, |x| {
        let ss = x.out.s;
        v0.get_or_insert(0.5 * ss.dot(&(x.m * ss)));
        if reached.is_none() && ss.amax() <= band {
            reached = Some(x.t);
        }
    });
    let bound = reaching_time_bound(v0.unwrap(), 1.5, m_bar, OddRatio::new(9, 11).unwrap());
    let (bound, reached) = (bound.unwrap(), reached.expect("never reached the surface"));
    eprintln!("m̄ = {m_bar:.3}, m_min = {m_min:.4}: reached at {reached} s, bound {bound} s");
    assert!(reached <= bound, "reached at {reached}, bound {bound}");
    // the bound is not vacuous: the same order as the time taken
    assert!(bound < 20.0 * reached, "bound {bound} vs {reached}");
}

/// The sweep and the law comparison take any number of joints: one CSV column and one
/// table row a joint (a single link, the case where two-joint code would index past
/// the end).
#[test]
fn sweep_and_compare_take_any_number_of_joints() {
    use tsmc_hil::run::LinkKind;
    use tsmc_hil::scenario::Scenario;
    use tsmc_hil::study::compare::{compare, table};
    use tsmc_hil::study::sweep::{sweep, write_csv, Axis};
    let text = chain_scenario(1);
    let axes = [Axis::parse("controller.rho=0.1:0.2:2").unwrap()];
    // 2 s: a 1 s run has no sample in the "t ≥ 1 s" window, hence no max error and
    // no claim that tracking held
    let two = ["duration=2".to_owned()];
    let rows = sweep(&text, &two, &axes, LinkKind::Ideal, &tsmc_hil::NoProgress);
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r.error, None);
        assert_eq!((r.rms_error.len(), r.max_error.len()), (1, 1));
        assert!(r.tracked, "{r:?}");
    }
    let dir = tempfile::tempdir().unwrap();
    write_csv(&dir.path().join("sweep.csv"), &axes, &rows).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    assert!(
        csv.starts_with("index,controller.rho,status,rms_e1_after_5s,max_e1_after_1s,chattering1,deadline_misses"),
        "{csv}"
    );
    let s = Scenario::parse(&chain_scenario(3), &["duration=1".into()]).unwrap();
    let (c, runs) = compare(&s, &tsmc_hil::NoProgress).unwrap();
    assert_eq!(runs.len(), 4);
    let t = table(&c);
    assert!(
        t.contains("RMS e, t ≥ 5 s [j3]") && !t.contains("[j4]"),
        "{t}"
    );
}

/// Cross-size consistency of the algorithm: a massless, inertia-free, frictionless
/// link added at the tip changes nothing — the first N − 1 joint torques `Y·A` equal
/// the (N − 1)-link model's, the new joint's torque is zero, and so is its share of the
/// energy — at random arms and states, for N − 1 = 1, 2, 3.
fn massless_tip<const M: usize, const QM: usize, const N: usize, const QN: usize>(seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..200 {
        let short = random_arm::<M>(&mut rng);
        let tip = Body {
            mass: 0.0,
            length: rng.random_range(0.1..1.0),
            com: 0.05,
            inertia: 0.0,
            friction: 0.0,
        };
        let long: [Body; N] = std::array::from_fn(|i| if i < M { short[i] } else { tip });
        let g = 9.81;
        let p_short = PlanarParams::<f64, M> {
            links: links(&short),
            g,
        };
        let p_long = PlanarParams::<f64, N> {
            links: links(&long),
            g,
        };
        let s = random_state::<N>(&mut rng);
        let cut = |v: &SVector<f64, N>| SVector::<f64, M>::from_fn(|i, _| v[i]);
        let y_long: nalgebra::SMatrix<f64, N, QN> = p_long
            .model()
            .torque_regressor(&s.q, &s.qd, &s.qd_r, &s.qdd_r);
        let y_short: nalgebra::SMatrix<f64, M, QM> = p_short.model().torque_regressor(
            &cut(&s.q),
            &cut(&s.qd),
            &cut(&s.qd_r),
            &cut(&s.qdd_r),
        );
        let (t_long, t_short) = (
            y_long * p_long.parameters::<QN>(),
            y_short * p_short.parameters::<QM>(),
        );
        // the same sums with zero terms added: a few ulps of torques up to ~100 N m
        for i in 0..M {
            assert!(
                (t_long[i] - t_short[i]).abs() < 1e-11,
                "joint {i}: {t_long} vs {t_short}"
            );
        }
        assert!(t_long[M].abs() < 1e-12, "tip torque {}", t_long[M]);
        let h_long: SVector<f64, QN> = p_long.model().energy_regressor(&s.q, &s.qd);
        let h_short: SVector<f64, QM> = p_short.model().energy_regressor(&cut(&s.q), &cut(&s.qd));
        let e = h_long.dot(&p_long.parameters::<QN>()) - h_short.dot(&p_short.parameters::<QM>());
        assert!(e.abs() < 1e-11, "energy differs by {e}");
    }
}

#[test]
fn a_massless_tip_link_changes_nothing() {
    massless_tip::<1, 3, 2, 6>(11);
    massless_tip::<2, 6, 3, 9>(12);
    massless_tip::<3, 9, 4, 12>(13);
}

/// An arm of one's own through the library (the guide's section 5): a frictionless
/// pendulum with its own plant (`Dynamics`), its own two-parameter model
/// (`A = [J, m l]`, not the planar model's three) and the `Arm` that ties them, run by
/// `runner::run` through the ideal link; it tracks.
#[test]
fn an_arm_of_ones_own_runs_through_the_library() {
    use nalgebra::SMatrix;
    use tsmc_hil::link::IdealLink;
    use tsmc_hil::run::run;
    use tsmc_hil::scenario::Arm;
    use tsmc_hil::scenario::{Each, Scenario};
    use tsmc_plant::Terms;

    #[derive(Clone)]
    struct Pendulum {
        j: f64,
        ml: f64,
    }
    const G: f64 = 9.81;
    impl Dynamics<1> for Pendulum {
        fn mass_matrix(&self, _q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(self.j)
        }
        fn coriolis(&self, _q: &SVector<f64, 1>, _qd: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::zeros()
        }
        fn gravity(&self, q: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(self.ml * G * q.x.cos())
        }
        fn friction(&self, _qd: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::zeros()
        }
        fn potential(&self, q: &SVector<f64, 1>) -> f64 {
            self.ml * G * q.x.sin()
        }
        fn terms(&self, q: &SVector<f64, 1>, qd: &SVector<f64, 1>) -> Terms<1> {
            Terms {
                m: self.mass_matrix(q),
                c: self.coriolis(q, qd),
                g: self.gravity(q),
            }
        }
        fn with_tip_payload(&self, _mass: f64) -> Self {
            self.clone()
        }
    }
    #[derive(Clone)]
    struct Model;
    impl<T: Real> ArmModel<T, 1, 2> for Model {
        fn torque_regressor(
            &self,
            q: &SVector<T, 1>,
            _qd: &SVector<T, 1>,
            _qd_r: &SVector<T, 1>,
            qdd_r: &SVector<T, 1>,
        ) -> SMatrix<T, 1, 2> {
            SMatrix::<T, 1, 2>::new(qdd_r.x, T::of(G) * T::m_sincos(q.x).1)
        }
        fn energy_regressor(&self, q: &SVector<T, 1>, qd: &SVector<T, 1>) -> SVector<T, 2> {
            SVector::<T, 2>::new(T::of(0.5) * qd.x * qd.x, T::of(G) * T::m_sincos(q.x).0)
        }
        fn dissipation_regressor(&self, _q: &SVector<T, 1>, _qd: &SVector<T, 1>) -> SVector<T, 2> {
            SVector::zeros()
        }
    }
    // its constant is compiled in: it sends no geometry over a wire and takes none
    impl tsmc_hil::scenario::WireModel<1> for Model {}
    impl Arm<1, 2> for Pendulum {
        type Model<T: Real> = Model;
        fn model<T: Real>(&self) -> Model {
            Model
        }
        fn parameters(&self) -> SVector<f64, 2> {
            SVector::<f64, 2>::new(self.j, self.ml)
        }
    }

    let arm = Pendulum { j: 0.3, ml: 0.4 };
    // the model passes the identity checks against its plant first
    let st = State {
        q: SVector::<f64, 1>::new(0.4),
        qd: SVector::<f64, 1>::new(-1.0),
        qdd: SVector::<f64, 1>::new(2.0),
        qd_r: SVector::<f64, 1>::new(0.5),
        qdd_r: SVector::<f64, 1>::new(-3.0),
    };
    let r = check_model(&Model, &arm.parameters(), &arm, &st);
    assert_eq!(r.within(TOLERANCE), Ok(()), "{r:?}");
    // any one-joint scenario for the common fields, then the controller's two parameters
    let mut s = Scenario::parse(&chain_scenario(1), &["duration=10".into()]).unwrap();
    s.controller.a_hat0 = vec![0.2, 0.3];
    s.controller.adaptation = Each::All(0.5);
    s.controller.projection_lower = None;
    s.controller.projection_upper = None;
    let mut link = IdealLink::new(
        Model,
        s.config::<f32, 1, 2>().unwrap(),
        s.reference::<1>().unwrap(),
        s.period,
    )
    .unwrap();
    let out = run(&s, arm, &mut link, &tsmc_hil::NoProgress).unwrap();
    assert_eq!(out.summary.true_parameters, vec![0.3, 0.4]);
    assert_eq!(out.summary.non_finite_samples, 0);
    let j = &out.summary.joints[0];
    // tracks to well inside the sweep's 0.05 rad bound after the first second
    assert!(j.max_abs_error_after_1s.unwrap() < 0.01, "{j:?}");
}
