//! The controller's arm model of this build, chosen by its features: the two-link model
//! (28) of Section 4 (the default), the planar chain of `N` links (`planarN`), or the
//! spatial chain of six or seven joints (`spatial6`, `spatial7`) on its base parameters
//! (or its full set, `full-set`; with friction columns, `friction`).
//!
//! A build for a shape with no arm to assume (every planar chain but the two-link one,
//! every spatial chain) requires the host's Geometry (a spatial chain's: kind 10) and
//! Trajectory each session ([`tsmc_proto::Node::require_setup`]); its built-in model and
//! reference are placeholders never stepped.

use tsmc_core::PhasedSines;

/// The number of links of a planar build (`planar1` … `planar6`); 0 without one.
#[cfg(feature = "planar")]
const LINKS: usize = if cfg!(feature = "planar1") {
    1
} else if cfg!(feature = "planar2") {
    2
} else if cfg!(feature = "planar3") {
    3
} else if cfg!(feature = "planar4") {
    4
} else if cfg!(feature = "planar5") {
    5
} else if cfg!(feature = "planar6") {
    6
} else {
    0
};

/// The joints of a spatial build (`spatial6`, `spatial7`); 0 without one.
#[cfg(feature = "spatial")]
const JOINTS: usize = if cfg!(feature = "spatial6") {
    6
} else if cfg!(feature = "spatial7") {
    7
} else {
    0
};

const _: () = {
    let planar = cfg!(feature = "planar1") as usize
        + cfg!(feature = "planar2") as usize
        + cfg!(feature = "planar3") as usize
        + cfg!(feature = "planar4") as usize
        + cfg!(feature = "planar5") as usize
        + cfg!(feature = "planar6") as usize;
    let spatial = cfg!(feature = "spatial6") as usize + cfg!(feature = "spatial7") as usize;
    assert!(
        planar + spatial <= 1,
        "choose at most one of the features planar1 … planar6, spatial6, spatial7"
    );
    assert!(
        cfg!(feature = "planar") == (planar == 1) && cfg!(feature = "spatial") == (spatial == 1),
        "the features planar and spatial are set by planarN and spatialN, not alone"
    );
    assert!(
        spatial == 1 || !(cfg!(feature = "full-set") || cfg!(feature = "friction")),
        "full-set and friction apply to a spatial build (spatial6, spatial7)"
    );
};

/// The two-link model (28) of Section 4 (`N = 2`, seven parameters).
#[cfg(not(any(feature = "planar", feature = "spatial")))]
mod chosen {
    pub type Model = tsmc_core::TwoLink<f32>;
    pub const N: usize = 2;
    pub const Q: usize = 7;
}

/// The generic planar chain of `N` links (`3N` parameters).
#[cfg(feature = "planar")]
mod chosen {
    pub type Model = tsmc_core::Planar<f32, { super::LINKS }>;
    pub const N: usize = super::LINKS;
    pub const Q: usize = 3 * super::LINKS;
}

/// The spatial chain's full parameter set: ten a body, and the viscous and Coulomb
/// columns with `friction`.
#[cfg(feature = "spatial")]
const FULL: usize = if cfg!(feature = "friction") {
    12 * JOINTS
} else {
    10 * JOINTS
};

/// A spatial chain on its base parameters: `7N` slots (`9N` with friction), what
/// every revolute chain's base set fits (Mayeda, Yoshida & Osuka 1990), the host says
/// which columns they estimate.
#[cfg(all(feature = "spatial", not(feature = "full-set")))]
mod chosen {
    pub const N: usize = super::JOINTS;
    pub const Q: usize = if cfg!(feature = "friction") {
        9 * N
    } else {
        7 * N
    };
    pub type Model = tsmc_core::base::BaseModel<tsmc_core::Spatial<f32, N>, { super::FULL }, Q>;
}

/// A spatial chain on its full parameter set.
#[cfg(all(feature = "spatial", feature = "full-set"))]
mod chosen {
    pub const N: usize = super::JOINTS;
    pub const Q: usize = super::FULL;
    pub type Model = tsmc_core::Spatial<f32, N>;
}

pub use chosen::{Model, N, Q};

/// The model a session starts with: Section 4's arm for the two-link builds (used until
/// a Geometry replaces it, so that a host that sends none runs Section 4); a
/// placeholder of the right shape for the others (never stepped: they require a
/// Geometry). `None` cannot happen (a placeholder of no columns is a valid selection);
/// the caller parks if it ever did.
#[cfg(not(any(feature = "planar", feature = "spatial")))]
pub fn model() -> Option<Model> {
    Some(tsmc_core::TwoLinkParams::<f32>::section4().model())
}
#[cfg(feature = "planar2")]
pub fn model() -> Option<Model> {
    Some(
        tsmc_core::PlanarParams::from_two_link(&tsmc_core::TwoLinkParams::<f32>::section4())
            .model(),
    )
}
#[cfg(all(feature = "planar", not(feature = "planar2")))]
pub fn model() -> Option<Model> {
    Some(tsmc_core::Planar {
        lengths: [f32::NAN; N],
        g: f32::NAN,
    })
}
#[cfg(feature = "spatial")]
fn placeholder_chain() -> tsmc_core::Spatial<f32, N> {
    use nalgebra::Vector3;
    use tsmc_core::spatial::{Joint, JointKind, Pose};
    let joint = Joint::from_parts(JointKind::Revolute, Pose::identity(), Vector3::z());
    tsmc_core::Spatial::from_parts([joint; N], Vector3::repeat(f32::NAN))
}
#[cfg(all(feature = "spatial", not(feature = "full-set")))]
pub fn model() -> Option<Model> {
    Model::new(placeholder_chain(), &[]).ok()
}
#[cfg(all(feature = "spatial", feature = "full-set"))]
pub fn model() -> Option<Model> {
    Some(placeholder_chain())
}

/// Whether the node of this build needs a Geometry and a Trajectory each session (see
/// [`model`]).
pub const NEEDS_SETUP: bool = (cfg!(feature = "planar") && N != 2) || cfg!(feature = "spatial");

/// The reference a session follows until a Trajectory frame replaces it: Section 4's,
/// computed by the compiler (integer phase and `f32` on the target, the same bits as
/// the host's `f32` runs, `tsmc_proto::node::Reference`). A build of another shape has
/// none (its node requires a Trajectory, see [`model`]): zero, never used.
#[cfg(not(any(all(feature = "planar", not(feature = "planar2")), feature = "spatial")))]
pub const BUILT_IN: PhasedSines<N, 2> = PhasedSines::section4();
#[cfg(any(all(feature = "planar", not(feature = "planar2")), feature = "spatial"))]
pub const BUILT_IN: PhasedSines<N, 2> =
    match PhasedSines::new([0.0; N], [[0.0; 2]; N], [[0.0; 2]; N], [[0.0; 2]; N]) {
        Some(r) => r,
        None => panic!("zero is a valid reference"),
    };
