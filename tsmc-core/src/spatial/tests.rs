//! The spatial chain against its defining properties and against the planar model.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::*;
use crate::identities::{check, State, TOLERANCE};
use crate::{ArmModel, PlanarLink, PlanarParams};

/// A small deterministic generator (this crate has no rand dev-dependency).
struct Lcg(u64);
impl Lcg {
    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn vec3(&mut self, r: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }
    fn vector<const N: usize>(&mut self, r: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.uniform(-r, r))
    }
}

/// A random chain: arbitrary origins and axes, every third joint prismatic.
fn random_chain<const N: usize>(rng: &mut Lcg) -> (Spatial<f64, N>, SpatialParams<f64, N>) {
    let joints = core::array::from_fn(|i| {
        let origin = Pose::from_xyz_rpy(
            [
                rng.uniform(-0.4, 0.4),
                rng.uniform(-0.4, 0.4),
                rng.uniform(0.0, 0.5),
            ],
            [
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            ],
        );
        let kind = if i % 3 == 2 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        Joint::new(kind, origin, rng.vec3(1.0)).expect("a random joint is valid")
    });
    let bodies = core::array::from_fn(|_| {
        // a positive definite inertia about the centre of mass: L Lᵀ + small diagonal
        let l = Matrix3::from_fn(|_, _| rng.uniform(-0.3, 0.3));
        Inertial {
            mass: rng.uniform(0.5, 4.0),
            com: rng.vec3(0.3),
            inertia: l * l.transpose() + Matrix3::identity() * 0.01,
        }
    });
    let params = SpatialParams {
        bodies,
        viscous: core::array::from_fn(|_| rng.uniform(0.0, 0.5)),
        coulomb: core::array::from_fn(|_| rng.uniform(0.0, 0.5)),
    };
    let chain = Spatial::new(joints, Vector3::new(0.3, -0.2, -9.81)).expect("finite gravity");
    (chain, params)
}

fn torque<const N: usize, const Q: usize>(
    m: &Spatial<f64, N>,
    a: &SVector<f64, Q>,
    s: [&SVector<f64, N>; 4],
) -> SVector<f64, N> {
    let y: SMatrix<f64, N, Q> = m.torque_regressor(s[0], s[1], s[2], s[3]);
    y * a
}

/// The Christoffel symbols are symmetric in their last two indices, so
/// `C(q, x) y = C(q, y) x`; with no friction columns
/// `Y(q, x, y, 0)A − Y(q, 0, 0, 0)A = C(q, x) y`. A factorisation that is skew but not
/// Christoffel's (Niemeyer–Slotine's `v × S q̇r` recursion, or `C_B` with `− I v×`)
/// fails this by the size of the Coriolis terms.
#[test]
fn coriolis_is_symmetric_in_its_velocities() {
    let mut rng = Lcg(7);
    for _ in 0..20 {
        let (chain, p) = random_chain::<7>(&mut rng);
        let a = p.parameters::<70>();
        let (q, x, y) = (
            rng.vector::<7>(2.0),
            rng.vector::<7>(2.0),
            rng.vector::<7>(2.0),
        );
        let z = SVector::<f64, 7>::zeros();
        let g = torque(&chain, &a, [&q, &z, &z, &z]);
        let cxy = torque(&chain, &a, [&q, &x, &y, &z]) - g;
        let cyx = torque(&chain, &a, [&q, &y, &x, &z]) - g;
        // entries of order 10–100 after a few hundred roundings: 1e-12 relative to the
        // largest is ~50 ulp, while a wrong factorisation differs at order one
        let scale = 1.0 + cxy.amax() + g.amax();
        assert!((cxy - cyx).amax() / scale < 1e-12, "{cxy} {cyx}");
    }
}

/// The identities the paper's proof rests on, on random 7-joint chains with friction:
/// `Ṁ − 2C` skew, `M` symmetric positive definite, the energy's rate equal to the
/// power in minus the friction loss, `Y` linear in `(q̇r, q̈r)`.
#[test]
fn identities_hold_on_random_chains() {
    let mut rng = Lcg(11);
    for _ in 0..20 {
        let (chain, p) = random_chain::<7>(&mut rng);
        let a = p.parameters::<84>();
        let state = State {
            q: rng.vector(2.0),
            qd: rng.vector(1.5),
            qdd: rng.vector(3.0),
            qd_r: rng.vector(1.5),
            qdd_r: rng.vector(3.0),
        };
        let r = check(&chain, &a, &state);
        r.within(TOLERANCE).unwrap_or_else(|e| panic!("{e}: {r:?}"));
    }
}

/// A spatial chain whose joints all turn about z, laid out along x with gravity along
/// −y, is the planar chain: the same torques and energy, from two derivations (the
/// planar one in absolute angles, `crate::planar`).
#[test]
fn planar_layout_reproduces_the_planar_model() {
    let links = [
        PlanarLink {
            mass: 2.0,
            length: 1.0,
            com: 0.4,
            inertia: 0.25,
            friction: 0.1,
        },
        PlanarLink {
            mass: 1.2,
            length: 0.7,
            com: 0.3,
            inertia: 0.15,
            friction: 0.2,
        },
        PlanarLink {
            mass: 0.8,
            length: 0.5,
            com: 0.2,
            inertia: 0.05,
            friction: 0.3,
        },
    ];
    let planar = PlanarParams { links, g: 9.81 };
    let joints = core::array::from_fn(|i| {
        let x = if i == 0 { 0.0 } else { links[i - 1].length };
        Joint::new(
            JointKind::Revolute,
            Pose::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]),
            Vector3::z(),
        )
        .expect("valid")
    });
    let chain = Spatial::new(joints, Vector3::new(0.0, -9.81, 0.0)).expect("finite");
    let sp = SpatialParams {
        bodies: links.map(|l| Inertial {
            mass: l.mass,
            com: Vector3::new(l.com, 0.0, 0.0),
            // the x and y moments never enter a motion about z
            inertia: Matrix3::from_diagonal(&Vector3::new(0.7, 0.9, l.inertia)),
        }),
        viscous: links.map(|l| l.friction),
        coulomb: [0.0; 3],
    };
    let (a_s, a_p) = (sp.parameters::<36>(), planar.parameters::<9>());
    let model_p = planar.model();
    let mut rng = Lcg(3);
    for _ in 0..50 {
        let s = [
            rng.vector::<3>(3.0),
            rng.vector(2.0),
            rng.vector(2.0),
            rng.vector(4.0),
        ];
        let ts = torque(&chain, &a_s, [&s[0], &s[1], &s[2], &s[3]]);
        let yp: SMatrix<f64, 3, 9> = model_p.torque_regressor(&s[0], &s[1], &s[2], &s[3]);
        let tp = yp * a_p;
        // torques up to ~60 N m from two orders of summation: 1e-12 absolute is ~50 ulp
        assert!((ts - tp).amax() < 1e-12, "{ts} {tp}");
        let hs: SVector<f64, 36> = chain.energy_regressor(&s[0], &s[1]);
        let hp: SVector<f64, 9> = model_p.energy_regressor(&s[0], &s[1]);
        assert!((hs.dot(&a_s) - hp.dot(&a_p)).abs() < 1e-12);
        let ps: SVector<f64, 36> = chain.dissipation_regressor(&s[0], &s[1]);
        let pp: SVector<f64, 9> = model_p.dissipation_regressor(&s[0], &s[1]);
        assert!((ps.dot(&a_s) - pp.dot(&a_p)).abs() < 1e-12);
    }
}

/// `regressors` (one shared pass) is the three methods, and f32 follows f64.
#[test]
fn shared_pass_and_f32() {
    let mut rng = Lcg(5);
    let (chain, p) = random_chain::<6>(&mut rng);
    let s = [
        rng.vector::<6>(2.0),
        rng.vector(1.0),
        rng.vector(1.0),
        rng.vector(2.0),
    ];
    let r: crate::Regressors<f64, 6, 72> = chain.regressors(&s[0], &s[1], &s[2], &s[3]);
    type M = dyn ArmModel<f64, 6, 72>;
    let m: &M = &chain;
    assert_eq!(r.y, m.torque_regressor(&s[0], &s[1], &s[2], &s[3]));
    assert_eq!(r.h, m.energy_regressor(&s[0], &s[1]));
    assert_eq!(r.phi, m.dissipation_regressor(&s[0], &s[1]));
    let joints = chain.joints().map(|j| {
        let o = j.origin();
        Joint::new(
            j.kind(),
            Pose {
                rotation: o.rotation.cast::<f32>(),
                translation: o.translation.cast(),
            },
            j.axis().cast(),
        )
        .expect("a rounded rotation is within 100 ε")
    });
    let c32 = Spatial::new(joints, chain.gravity().cast()).expect("finite");
    let s32 = s.map(|v| v.cast::<f32>());
    let y32: SMatrix<f32, 6, 72> = c32.torque_regressor(&s32[0], &s32[1], &s32[2], &s32[3]);
    let a = p.parameters::<72>();
    let t32 = (y32.cast::<f64>() * a).amax();
    let t64 = (r.y * a).amax();
    // f32 carries ~7 digits through six frames: 1e-4 relative is ~800 ε_f32
    assert!((t32 - t64).abs() / (1.0 + t64) < 1e-4, "{t32} {t64}");
}

/// The body-force columns `K π` equal the direct 6×6 expression
/// `I(a + ½ v×v_r) + ½[v×*(I v_r) + v_r×*(I v)]`.
#[test]
fn body_columns_match_the_spatial_inertia() {
    let mut rng = Lcg(9);
    let mot = |rng: &mut Lcg| Motion {
        ang: rng.vec3(2.0),
        lin: rng.vec3(2.0),
    };
    for _ in 0..20 {
        let (v, vr, a) = (mot(&mut rng), mot(&mut rng), mot(&mut rng));
        let l = Matrix3::from_fn(|_, _| rng.uniform(-0.3, 0.3));
        let body = Inertial {
            mass: 1.7,
            com: rng.vec3(0.4),
            inertia: l * l.transpose(),
        };
        let pi = body.dynamic_parameters();
        // the spatial inertia about the origin applied to a motion
        let (m, h) = (pi[0], Vector3::new(pi[1], pi[2], pi[3]));
        #[rustfmt::skip]
        let ib = Matrix3::new(pi[4], pi[5], pi[7], pi[5], pi[6], pi[8], pi[7], pi[8], pi[9]);
        let inertia = |u: &Motion<f64>| Force {
            ang: ib * u.ang + h.cross(&u.lin),
            lin: u.lin * m - h.cross(&u.ang),
        };
        let b = a.add(&v.cross(&vr).scale(0.5));
        let want = inertia(&b).add(
            &v.cross_force(&inertia(&vr))
                .add(&vr.cross_force(&inertia(&v)))
                .scale_half(),
        );
        let k = super::regressor::body_columns(&v, &vr, &a);
        let got = k
            .iter()
            .zip(pi.iter())
            .fold(Force::zero(), |f, (c, p)| Force {
                ang: f.ang + c.ang * *p,
                lin: f.lin + c.lin * *p,
            });
        assert!((got.ang - want.ang).amax() < 1e-12 && (got.lin - want.lin).amax() < 1e-12);
    }
}

trait Half {
    fn scale_half(&self) -> Self;
}
impl Half for Force<f64> {
    fn scale_half(&self) -> Self {
        Force {
            ang: self.ang * 0.5,
            lin: self.lin * 0.5,
        }
    }
}

/// Bad geometry is refused by name.
#[test]
fn bad_joints_are_refused() {
    let bad_rot = Pose {
        rotation: Matrix3::identity() * 2.0,
        translation: Vector3::zeros(),
    };
    assert!(matches!(
        Joint::new(JointKind::Revolute, bad_rot, Vector3::z()),
        Err(crate::Error::InvalidConfig {
            field: "joint.origin",
            ..
        })
    ));
    let nan = Pose {
        rotation: Matrix3::identity(),
        translation: Vector3::new(f64::NAN, 0.0, 0.0),
    };
    assert!(Joint::new(JointKind::Revolute, nan, Vector3::z()).is_err());
    assert!(matches!(
        Joint::new(
            JointKind::Prismatic,
            Pose::identity(),
            Vector3::new(0.0, f64::INFINITY, 0.0)
        ),
        Err(crate::Error::InvalidConfig {
            field: "joint.axis",
            ..
        })
    ));
    let j = Joint::new(JointKind::Revolute, Pose::identity(), Vector3::z()).expect("valid");
    assert!(Spatial::new([j], Vector3::new(0.0, 0.0, f64::NAN)).is_err());
}

/// The spatial chain's own selection (only the selected columns written) is the default
/// one (the full regressors, then selected) to the bit, with and without the friction
/// columns, for selections that skip columns and leave inert slots; in `f32` as the
/// firmware runs it too.
#[test]
fn selected_regressors_are_the_full_ones_selected() {
    /// The trait's default method on the chain's full regressors.
    struct Full<'a, const N: usize>(&'a Spatial<f64, N>);
    impl<const N: usize, const Q: usize> ArmModel<f64, N, Q> for Full<'_, N>
    where
        Spatial<f64, N>: ArmModel<f64, N, Q>,
    {
        fn torque_regressor(
            &self,
            q: &SVector<f64, N>,
            qd: &SVector<f64, N>,
            qr: &SVector<f64, N>,
            qa: &SVector<f64, N>,
        ) -> SMatrix<f64, N, Q> {
            self.0.torque_regressor(q, qd, qr, qa)
        }
        fn energy_regressor(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, Q> {
            self.0.energy_regressor(q, qd)
        }
        fn dissipation_regressor(
            &self,
            q: &SVector<f64, N>,
            qd: &SVector<f64, N>,
        ) -> SVector<f64, Q> {
            self.0.dissipation_regressor(q, qd)
        }
    }
    let mut rng = Lcg(11);
    let (chain, _) = random_chain::<4>(&mut rng);
    for _ in 0..20 {
        let s = [
            rng.vector::<4>(2.0),
            rng.vector(1.0),
            rng.vector(1.0),
            rng.vector(2.0),
        ];
        // every third column and every friction column; 48 marks an inert slot
        let mut cols = [48usize; 30];
        let picked: Vec<usize> = (0..48).filter(|c| c % 3 == 1 || *c >= 40).collect();
        cols[..picked.len()].copy_from_slice(&picked);
        let mine =
            ArmModel::<f64, 4, 48>::selected_regressors(&chain, &s[0], &s[1], &s[2], &s[3], &cols);
        let theirs = ArmModel::<f64, 4, 48>::selected_regressors(
            &Full(&chain),
            &s[0],
            &s[1],
            &s[2],
            &s[3],
            &cols,
        );
        assert_eq!(mine, theirs);
        assert!(mine.y.column(29).iter().all(|x| *x == 0.0) && mine.h[29] == 0.0);
        // no friction columns (Q = 10N): friction indices are beyond the set, inert
        let cols10: [usize; 12] = core::array::from_fn(|j| 3 * j + 2);
        let mine = ArmModel::<f64, 4, 40>::selected_regressors(
            &chain, &s[0], &s[1], &s[2], &s[3], &cols10,
        );
        let theirs = ArmModel::<f64, 4, 40>::selected_regressors(
            &Full(&chain),
            &s[0],
            &s[1],
            &s[2],
            &s[3],
            &cols10,
        );
        assert_eq!(mine, theirs);
        // and the f32 chain the firmware runs
        let c32 = chain.cast::<f32>();
        let s32 = s.map(|v| v.cast::<f32>());
        let full: crate::Regressors<f32, 4, 48> =
            c32.regressors(&s32[0], &s32[1], &s32[2], &s32[3]);
        let sel = ArmModel::<f32, 4, 48>::selected_regressors(
            &c32, &s32[0], &s32[1], &s32[2], &s32[3], &cols,
        );
        for (j, &c) in cols.iter().enumerate() {
            if c < 48 {
                assert_eq!(sel.y.column(j), full.y.column(c));
                assert_eq!((sel.h[j], sel.phi[j]), (full.h[c], full.phi[c]));
            }
        }
    }
}
