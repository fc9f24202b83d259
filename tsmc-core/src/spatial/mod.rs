//! A spatial serial chain of `N` revolute or prismatic joints — a URDF arm such as a
//! UR5, a Franka Panda or a KUKA iiwa — as an [`ArmModel`](crate::ArmModel): the
//! Slotine–Li regressor, the energy regressor and the friction-power regressor, by
//! recursions over the chain (no mass or Coriolis matrix is formed), no heap, `f32` or
//! `f64`.
//!
//! ## Model and parameters
//!
//! [`Spatial`] holds the kinematics the controller knows: for each joint its kind, the
//! fixed pose of the joint frame in the parent link's frame (URDF `<origin xyz rpy>`),
//! its unit axis, and the gravity vector in base coordinates. Body `i` is joint `i`'s
//! child link (fixed links beyond it merged into it); its frame is the joint frame
//! moved by `q_i`.
//!
//! The parameters it estimates are Pinocchio's dynamic parameters, ten a body,
//! `π = [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, the first moment and the
//! rotational inertia about the body frame's origin in body axes
//! ([`Inertial::dynamic_parameters`]); with `Q = 12N` the viscous and then the Coulomb
//! coefficient of each joint follow (`F = v q̇ + c sgn q̇`). `Q = 10N` has no friction
//! columns. [`SpatialParams::parameters`] builds `A` from physical data.
//!
//! ## The algorithm
//!
//! Spatial vectors in body coordinates (Featherstone, *Rigid Body Dynamics Algorithms*,
//! 2008, ch. 2–5: [`Motion`], [`Force`], transforms as a rotation and a translation).
//! One forward pass carries, for each body, the velocity `vᵢ = X vₚ + Sᵢ q̇ᵢ`, the
//! reference velocity `v_{r,i} = X v_{r,p} + Sᵢ q̇rᵢ` and the reference acceleration
//! `a_{r,i} = Jᵢ q̈r + J̇ᵢ q̇r = X a_{r,p} + Sᵢ q̈rᵢ + v_{r,i} × Sᵢ q̇ᵢ` (base: `a = −g`,
//! gravity as an upward acceleration), as in the Slotine–Li form of Newton–Euler
//! (Niemeyer & Slotine, "Performance in adaptive manipulator control", IJRR 10(2), 1991)
//! in its Christoffel-consistent variant (Wensing & Slotine, "Coriolis factorizations and
//! their connections to Riemannian geometry", arXiv 2312.14425): the body force
//!
//! ```text
//! fᵢ = Iᵢ a_{r,i} + C_B(Iᵢ, vᵢ) v_{r,i},   C_B(I, v) = ½ [v×* I + (I v)×̄* + I v×]
//! ```
//!
//! is linear in `πᵢ` (`fᵢ = Kᵢ πᵢ`, a 6×10 matrix in closed form), and joint `j ≤ i`
//! feels `(X_{i←j} S_j)ᵀ Kᵢ πᵢ`: `Y`'s block `(j, i)`. The earlier joints' axes are
//! carried into each body's frame as the pass goes, so the work is `O(N²)` small
//! transforms and `10·N(N+1)/2` six-term dot products, no backward pass.
//!
//! `C(q, q̇) = Σᵢ Jᵢᵀ (C_B(Iᵢ, vᵢ) Jᵢ + Iᵢ J̇ᵢ)` is the Christoffel matrix: `C_B` is skew,
//! so `C + Cᵀ = Ṁ`, and `C(q, q̇) q̇r = C(q, q̇r) q̇` (symmetric Christoffel symbols); those
//! two properties determine `C` uniquely, and both are tested (the second exactly, the
//! first against finite differences of `M`). It is the matrix Pinocchio's
//! `computeCoriolisMatrix` returns, so `Ṁ − 2C` is skew, as the paper's proof needs.
//!
//! The energy regressor is `½ vᵀ I v` a body (kinetic) plus `−g·(m p + R h)` (potential,
//! zero at the base frame's origin), from the same pass; the power regressor is the
//! friction power `v q̇² + c |q̇|`.
//!
//! ```
//! use nalgebra::{Matrix3, SVector, Vector3};
//! use tsmc_core::spatial::{Inertial, Joint, JointKind, Pose, Spatial, SpatialParams};
//! use tsmc_core::ArmModel;
//! // a pendulum: one revolute joint about y, its body's centre of mass 0.5 m down x
//! let joint = Joint::new(JointKind::Revolute, Pose::identity(), Vector3::y())?;
//! let arm = Spatial::new([joint], Vector3::new(0.0, 0.0, -9.81))?;
//! let body = Inertial { mass: 2.0, com: Vector3::new(0.5, 0.0, 0.0), inertia: Matrix3::zeros() };
//! let a = SpatialParams { bodies: [body], viscous: [0.0], coulomb: [0.0] }.parameters::<10>();
//! let z = SVector::<f64, 1>::zeros();
//! // held horizontal at rest, the joint carries m g l = 9.81 N m (a turn about +y
//! // lifts +x towards −z, so holding it up takes a negative torque)
//! let tau = ArmModel::<f64, 1, 10>::torque_regressor(&arm, &z, &z, &z, &z) * a;
//! assert!((tau[0] + 9.81).abs() < 1e-12);
//! # Ok::<(), tsmc_core::Error>(())
//! ```

mod chain;
mod motion;
mod pose;
mod regressor;
mod vec3;

pub use chain::{Inertial, Joint, JointKind, Spatial, SpatialParams};
pub use motion::{Force, Motion};
pub use pose::Pose;

#[cfg(test)]
mod tests;
