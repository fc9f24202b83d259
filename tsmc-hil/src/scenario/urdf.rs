//! URDF in: a robot description → the serial chain the controller drives
//! ([`UrdfChain`]: the kinematics, the true inertial parameters, the joint limits).
//!
//! The chain is the controlled joints (`arm.joints`, base outwards; by default every
//! movable joint that mimics no other), each a revolute, continuous or prismatic joint
//! of one branch of the tree. Every other movable joint is locked (at 0, or at its
//! `arm.locked` value) and becomes rigid, as fixed joints are; each link is then merged
//! into the body of the nearest controlled joint between it and the root (links with
//! none, the base, do not move). So a hand, a tool flange or a second finger adds its
//! mass and inertia to the last body where it is attached.
//!
//! Conventions (the URDF specification's): a joint's `<origin xyz rpy>` is the joint
//! frame in the parent link's frame, `rpy` fixed-axis roll, pitch, yaw; `<axis>` is in
//! the joint frame (default `1 0 0`); a link's `<inertial>` has its centre-of-mass frame
//! (`<origin>`), `<mass value>` and `<inertia ixx ixy ixz iyy iyz izz>` about the centre
//! of mass in that frame's axes. Friction is `<dynamics damping friction>` (viscous,
//! Coulomb). The root link's frame is the base frame, where gravity is given.
//!
//! What is refused, each with the file, line and column, the element and the rule:
//!
//! | what | rule |
//! |---|---|
//! | the document | well-formed XML whose root element is `<robot>` |
//! | a number | finite; `xyz`, `rpy` exactly three |
//! | `<inertial>` | has `<mass>` and `<inertia>`; mass ≥ 0; a mass of 0 only with an inertia of 0 (a frame link, as URDFs write tool frames: the UR5's `ee_link`, the Panda's `panda_link8`), unless the link is part of the fixed base and never moves; otherwise the inertia positive definite and its principal moments obeying the triangle inequality (`I₁ + I₂ ≥ I₃`, to 1e-9 relative) |
//! | names | links and joints each named once; a joint's parent and child are links of the file |
//! | the tree | one root (a link that is no joint's child); no link the child of two joints; every link reachable from the root (no loop) |
//! | a joint | of type `revolute`, `continuous`, `prismatic` or `fixed` (a `floating` or `planar` joint can be neither controlled nor locked); an axis that is not zero; `<limit>` with `effort` and `velocity` for `revolute` and `prismatic` |
//! | `arm.joints` | names of movable joints of the file, each once, none mimicking another, on one branch, listed from the base out |
//! | `arm.locked` | names of movable, uncontrolled joints; values finite and within the joint's limits |
//! | the chain | each controlled joint moves some mass (else `M` is singular) |

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use tsmc_core::spatial::{Inertial, Joint, JointKind, Pose};

/// A URDF that cannot be used, with where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfError {
    /// The file (as given) or `<text>`.
    pub file: String,
    /// Line and column (1-based) of the element at fault, where there is one.
    pub at: Option<(u32, u32)>,
    /// The element (`<inertial> of link "panda_link3"`) or the key (`arm.joints`).
    pub element: String,
    /// The value and the rule it breaks.
    pub rule: String,
    /// For a file that could not be read: why (`NotFound`, `PermissionDenied`, …).
    pub io: Option<std::io::ErrorKind>,
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}: {}", self.file, self.element, self.rule),
            None => write!(f, "{}: {}: {}", self.file, self.element, self.rule),
        }
    }
}

impl std::error::Error for UrdfError {}

/// A joint's limits as the URDF gives them (`None` where it gives none: a continuous
/// joint has no position limits).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: Option<f64>,
    /// Upper position limit.
    pub upper: Option<f64>,
    /// Velocity limit (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Effort limit (N m or N).
    pub effort: Option<f64>,
}

/// The serial chain a URDF describes, ready for [`tsmc_core::spatial::Spatial`] and
/// `tsmc_plant::SpatialArm`: all vectors are one entry a controlled joint, base out.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfChain {
    /// The robot's name.
    pub robot: String,
    /// The controlled joints' names.
    pub joint_names: Vec<String>,
    /// The controlled joints (kind, origin in the previous body's frame, axis).
    pub joints: Vec<Joint<f64>>,
    /// Each controlled joint's body, every link rigidly attached to it merged in.
    pub bodies: Vec<Inertial<f64>>,
    /// The links merged into each body, by name.
    pub links: Vec<Vec<String>>,
    /// Viscous friction a joint (`<dynamics damping>`, 0 if absent).
    pub viscous: Vec<f64>,
    /// Coulomb friction a joint (`<dynamics friction>`, 0 if absent).
    pub coulomb: Vec<f64>,
    /// The controlled joints' limits.
    pub limits: Vec<JointLimits>,
    /// The tool point: the origin of the deepest link fixed to the last body, in its
    /// frame (where a payload attaches).
    pub tip: Vector3<f64>,
    /// That link's name.
    pub tip_link: String,
    /// The root link's name: the base frame's.
    pub root_link: String,
}

impl UrdfChain {
    /// The plant of exactly `N` joints with gravity `gravity` (base frame), `None` for
    /// another number of joints.
    pub fn spatial_arm<const N: usize>(
        &self,
        gravity: Vector3<f64>,
    ) -> Option<tsmc_plant::SpatialArm<N>> {
        Some(tsmc_plant::SpatialArm {
            joints: self.joints.clone().try_into().ok()?,
            gravity,
            bodies: self.bodies.clone().try_into().ok()?,
            viscous: self.viscous.clone().try_into().ok()?,
            tip: self.tip,
        })
    }

    /// Each parameter's name in URDF terms: `<link>.m`, `<link>.mcx` … `<link>.Izz` for
    /// the body of each controlled joint (named by the joint's child link), then, with
    /// `friction`, `<joint>.viscous` a joint and `<joint>.coulomb` a joint.
    pub fn parameter_names(&self, friction: bool) -> Vec<String> {
        const P: [&str; 10] = [
            "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
        ];
        let mut out: Vec<String> = self
            .links
            .iter()
            .flat_map(|links| {
                let body = links.first().cloned().unwrap_or_default();
                P.iter().map(move |p| format!("{body}.{p}"))
            })
            .collect();
        if friction {
            for kind in ["viscous", "coulomb"] {
                out.extend(self.joint_names.iter().map(|j| format!("{j}.{kind}")));
            }
        }
        out
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

struct Link {
    name: String,
    at: (u32, u32),
    /// Pinocchio's ten parameters about the link frame's origin, link axes.
    pi: [f64; 10],
    /// A mass of 0 with an inertia that is not: refused if the link moves (a base link
    /// never does, and real URDFs carry such base links, the pybullet iiwa's among them).
    massless_inertia: Option<UrdfError>,
}

struct UJoint {
    name: String,
    at: (u32, u32),
    kind: Kind,
    parent: usize,
    child: usize,
    origin: Pose<f64>,
    axis: Vector3<f64>,
    limits: JointLimits,
    damping: f64,
    friction: f64,
    mimic: bool,
}

/// A parsed URDF: its links and joints, checked one by one and as a tree.
pub struct Urdf {
    file: String,
    robot: String,
    links: Vec<Link>,
    joints: Vec<UJoint>,
    /// The joint whose child each link is (`None` for the root).
    parent_joint: Vec<Option<usize>>,
    root: usize,
}

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn pos(&self, n: roxmltree::Node) -> (u32, u32) {
        let p = self.doc.text_pos_at(n.range().start);
        (p.row, p.col)
    }

    fn err(
        &self,
        n: roxmltree::Node,
        element: impl Into<String>,
        rule: impl Into<String>,
    ) -> UrdfError {
        UrdfError {
            file: self.file.to_owned(),
            at: Some(self.pos(n)),
            element: element.into(),
            rule: rule.into(),
            io: None,
        }
    }

    /// A finite number attribute, `None` if absent.
    fn number(&self, n: roxmltree::Node, attr: &str, what: &str) -> Result<Option<f64>, UrdfError> {
        let Some(text) = n.attribute(attr) else {
            return Ok(None);
        };
        match text.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(self.err(n, what, format!("{attr}=\"{text}\" is not a finite number"))),
        }
    }

    fn required(&self, n: roxmltree::Node, attr: &str, what: &str) -> Result<f64, UrdfError> {
        self.number(n, attr, what)?
            .ok_or_else(|| self.err(n, what, format!("the attribute `{attr}` is missing")))
    }

    /// Three finite numbers, `default` if the attribute is absent.
    fn triple(
        &self,
        n: roxmltree::Node,
        attr: &str,
        what: &str,
        default: [f64; 3],
    ) -> Result<[f64; 3], UrdfError> {
        let Some(text) = n.attribute(attr) else {
            return Ok(default);
        };
        let parts: Vec<&str> = text.split_whitespace().collect();
        let bad = || {
            self.err(
                n,
                what,
                format!("{attr}=\"{text}\" must be three finite numbers"),
            )
        };
        if parts.len() != 3 {
            return Err(bad());
        }
        let mut out = [0.0; 3];
        for (o, p) in out.iter_mut().zip(parts) {
            *o = p
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(bad)?;
        }
        Ok(out)
    }

    /// An `<origin>` child, identity if absent.
    fn origin(&self, parent: roxmltree::Node, what: &str) -> Result<Pose<f64>, UrdfError> {
        match child(parent, "origin") {
            None => Ok(Pose::identity()),
            Some(o) => {
                let what = format!("<origin> of {what}");
                let xyz = self.triple(o, "xyz", &what, [0.0; 3])?;
                let rpy = self.triple(o, "rpy", &what, [0.0; 3])?;
                Ok(Pose::from_xyz_rpy(xyz, rpy))
            }
        }
    }
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.has_tag_name(tag))
}

/// `I_c` (about the centre of mass) moved to the origin: `I_c + m (|c|² 1 − c cᵀ)`.
fn about_origin(ic: &Matrix3<f64>, m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    ic + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m
}

/// Ten parameters from mass, centre of mass and inertia about the origin.
fn pack(m: f64, h: &Vector3<f64>, io: &Matrix3<f64>) -> [f64; 10] {
    [
        m,
        h.x,
        h.y,
        h.z,
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ]
}

/// The ten parameters of a body seen from another frame: `pose` is the body's frame in
/// the new one.
fn transform_parameters(pi: &[f64; 10], pose: &Pose<f64>) -> [f64; 10] {
    let m = pi[0];
    #[rustfmt::skip]
    let io = Matrix3::new(pi[4], pi[5], pi[7], pi[5], pi[6], pi[8], pi[7], pi[8], pi[9]);
    let h = Vector3::new(pi[1], pi[2], pi[3]);
    if m == 0.0 {
        return [0.0; 10];
    }
    let c = h / m;
    let ic = io - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
    let r = pose.rotation;
    let c_new = pose.translation + r * c;
    let ic_new = r * ic * r.transpose();
    pack(m, &(c_new * m), &about_origin(&ic_new, m, &c_new))
}

impl Urdf {
    /// Reads and checks a URDF file.
    pub fn load(path: &Path) -> Result<Urdf, UrdfError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError {
            file: file.clone(),
            at: None,
            element: "the file".into(),
            rule: format!("cannot be read: {e}"),
            io: Some(e.kind()),
        })?;
        Urdf::parse(&text, &file)
    }

    /// Parses and checks URDF text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Urdf, UrdfError> {
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            let p = e.pos();
            UrdfError {
                file: file.into(),
                at: Some((p.row, p.col)),
                element: "the document".into(),
                rule: format!("is not well-formed XML: {e}"),
                io: None,
            }
        })?;
        let cx = Ctx { file, doc: &doc };
        let root_el = doc.root_element();
        if !root_el.has_tag_name("robot") {
            return Err(cx.err(
                root_el,
                format!("<{}>", root_el.tag_name().name()),
                "the root element must be <robot>: this is not a URDF",
            ));
        }
        let robot = root_el.attribute("name").unwrap_or("").to_owned();
        let mut links = Vec::new();
        for n in root_el
            .children()
            .filter(|c| c.is_element() && c.has_tag_name("link"))
        {
            links.push(parse_link(&cx, n)?);
        }
        for (i, l) in links.iter().enumerate() {
            if let Some(first) = links.iter().take(i).find(|o| o.name == l.name) {
                return Err(UrdfError {
                    at: Some(l.at),
                    ..cx.err(
                        root_el,
                        format!("<link name=\"{}\">", l.name),
                        format!(
                            "a second link of this name (the first is at line {})",
                            first.at.0
                        ),
                    )
                });
            }
        }
        let mut joints = Vec::new();
        for n in root_el
            .children()
            .filter(|c| c.is_element() && c.has_tag_name("joint"))
        {
            let j = parse_joint(&cx, n, &links)?;
            if let Some(first) = joints.iter().find(|o: &&UJoint| o.name == j.name) {
                return Err(cx.err(
                    n,
                    format!("<joint name=\"{}\">", j.name),
                    format!(
                        "a second joint of this name (the first is at line {})",
                        first.at.0
                    ),
                ));
            }
            joints.push(j);
        }
        if links.is_empty() {
            return Err(cx.err(root_el, "<robot>", "has no <link>"));
        }
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        for (ji, j) in joints.iter().enumerate() {
            if let Some(other) = parent_joint[j.child] {
                return Err(UrdfError {
                    at: Some(j.at),
                    ..cx.err(root_el, format!("<joint name=\"{}\">", j.name), format!(
                        "link \"{}\" is already the child of joint \"{}\": a link has one parent (a loop, or a second parent, is not a tree)",
                        links[j.child].name, joints[other].name
                    ))
                });
            }
            parent_joint[j.child] = Some(ji);
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => return Err(cx.err(root_el, "<robot>", "every link is some joint's child: the joints form a loop, and there is no root")),
            [a, b, ..] => {
                return Err(UrdfError {
                    at: Some(links[*b].at),
                    ..cx.err(root_el, format!("<link name=\"{}\">", links[*b].name), format!(
                        "a second root: links \"{}\" and \"{}\" are both no joint's child (a URDF is one tree)",
                        links[*a].name, links[*b].name
                    ))
                })
            }
        };
        // every link reachable from the root: walking up from each must end there
        for start in 0..links.len() {
            let mut at = start;
            let mut steps = 0;
            while let Some(j) = parent_joint[at] {
                at = joints[j].parent;
                steps += 1;
                if steps > links.len() {
                    return Err(UrdfError {
                        at: Some(links[start].at),
                        ..cx.err(
                            root_el,
                            format!("<link name=\"{}\">", links[start].name),
                            "lies on a loop of joints: not reachable from the root",
                        )
                    });
                }
            }
        }
        Ok(Urdf {
            file: file.into(),
            robot,
            links,
            joints,
            parent_joint,
            root,
        })
    }

    /// The movable joints (revolute, continuous, prismatic) in document order.
    pub fn movable_joints(&self) -> Vec<&str> {
        self.joints
            .iter()
            .filter(|j| j.kind != Kind::Fixed)
            .map(|j| j.name.as_str())
            .collect()
    }

    fn key_err(&self, key: &str, rule: String) -> UrdfError {
        UrdfError {
            file: self.file.clone(),
            at: None,
            element: key.into(),
            rule,
            io: None,
        }
    }

    fn joint_err(&self, j: &UJoint, rule: String) -> UrdfError {
        UrdfError {
            file: self.file.clone(),
            at: Some(j.at),
            element: format!("<joint name=\"{}\">", j.name),
            rule,
            io: None,
        }
    }

    /// Is link `a` the link `b` or an ancestor of it?
    fn ancestor_or_self(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.parent_joint[b] {
                Some(j) => b = self.joints[j].parent,
                None => return false,
            }
        }
    }

    /// The chain of the controlled joints `joints` (by default every movable joint
    /// that mimics none), every other movable joint locked at `locked[name]` or 0.
    pub fn chain(
        &self,
        joints: Option<&[String]>,
        locked: &BTreeMap<String, f64>,
    ) -> Result<UrdfChain, UrdfError> {
        let movable = || self.movable_joints().join(", ");
        let controlled: Vec<usize> = match joints {
            Some(names) => {
                if names.is_empty() {
                    return Err(
                        self.key_err("arm.joints", "is empty: name at least one joint".into())
                    );
                }
                let mut out = Vec::with_capacity(names.len());
                for (k, name) in names.iter().enumerate() {
                    let Some(ji) = self.joints.iter().position(|j| &j.name == name) else {
                        return Err(self.key_err(
                            &format!("arm.joints[{k}]"),
                            format!(
                                "\"{name}\" is no joint of the file; its movable joints are: {}",
                                movable()
                            ),
                        ));
                    };
                    if names.iter().take(k).any(|n| n == name) {
                        return Err(self.key_err(
                            &format!("arm.joints[{k}]"),
                            format!("\"{name}\" is listed twice"),
                        ));
                    }
                    out.push(ji);
                }
                out
            }
            None => (0..self.joints.len())
                .filter(|&i| self.joints[i].kind != Kind::Fixed && !self.joints[i].mimic)
                .collect(),
        };
        if controlled.is_empty() {
            return Err(self.key_err(
                "arm.joints",
                "the file has no movable joint to control".into(),
            ));
        }
        for (k, &ji) in controlled.iter().enumerate() {
            let j = &self.joints[ji];
            let key = format!("arm.joints[{k}]");
            if j.kind == Kind::Fixed {
                return Err(self.key_err(&key, format!("\"{}\" is a fixed joint: only revolute, continuous and prismatic joints can be controlled", j.name)));
            }
            if j.mimic {
                return Err(self.key_err(&key, format!("\"{}\" mimics another joint: it cannot be controlled on its own (lock it, or control the joint it follows)", j.name)));
            }
        }
        for (k, w) in controlled.windows(2).enumerate() {
            let (a, b) = (&self.joints[w[0]], &self.joints[w[1]]);
            if !self.ancestor_or_self(a.child, b.parent) {
                let rule = if self.ancestor_or_self(b.child, a.parent) {
                    format!("\"{}\" comes before \"{}\" on the chain: list the joints from the base out", b.name, a.name)
                } else {
                    format!("\"{}\" and \"{}\" are on different branches: the controlled joints must form one serial chain", a.name, b.name)
                };
                return Err(self.key_err(&format!("arm.joints[{}]", k + 1), rule));
            }
        }
        for (name, &value) in locked {
            let key = format!("arm.locked.{name}");
            let Some(ji) = self.joints.iter().position(|j| &j.name == name) else {
                return Err(self.key_err(
                    &key,
                    format!(
                        "\"{name}\" is no joint of the file; its movable joints are: {}",
                        movable()
                    ),
                ));
            };
            let j = &self.joints[ji];
            if j.kind == Kind::Fixed {
                return Err(self.key_err(
                    &key,
                    format!("\"{name}\" is a fixed joint: it has no position to lock"),
                ));
            }
            if controlled.contains(&ji) {
                return Err(self.key_err(
                    &key,
                    format!("\"{name}\" is controlled (in arm.joints): it cannot also be locked"),
                ));
            }
            if !value.is_finite() {
                return Err(self.key_err(&key, format!("{value} must be finite")));
            }
            let (lo, hi) = (
                j.limits.lower.unwrap_or(f64::NEG_INFINITY),
                j.limits.upper.unwrap_or(f64::INFINITY),
            );
            if j.kind != Kind::Continuous && !(lo..=hi).contains(&value) {
                return Err(self.key_err(
                    &key,
                    format!("{value} is outside the joint's limits [{lo}, {hi}]"),
                ));
            }
        }

        // each link's owner (the controlled joint whose body it joins) and its pose
        // there, from the root down
        let n = controlled.len();
        let mut owner: Vec<Option<usize>> = vec![None; self.links.len()];
        let mut pose: Vec<Pose<f64>> = vec![Pose::identity(); self.links.len()];
        let mut depth: Vec<usize> = vec![0; self.links.len()];
        let mut order = vec![self.root];
        let mut k = 0;
        while k < order.len() {
            let link = order[k];
            k += 1;
            for (ji, j) in self
                .joints
                .iter()
                .enumerate()
                .filter(|(_, j)| j.parent == link)
            {
                order.push(j.child);
                depth[j.child] = depth[link] + 1;
                if let Some(c) = controlled.iter().position(|&x| x == ji) {
                    owner[j.child] = Some(c);
                    pose[j.child] = Pose::identity();
                } else {
                    let q = locked.get(&j.name).copied().unwrap_or(0.0);
                    let local = match j.kind {
                        Kind::Fixed => j.origin,
                        Kind::Revolute | Kind::Continuous => {
                            Joint::new(JointKind::Revolute, j.origin, j.axis)
                                .map_err(|e| self.joint_err(j, e.to_string()))?
                                .pose(q)
                        }
                        Kind::Prismatic => Joint::new(JointKind::Prismatic, j.origin, j.axis)
                            .map_err(|e| self.joint_err(j, e.to_string()))?
                            .pose(q),
                    };
                    owner[j.child] = owner[link];
                    pose[j.child] = pose[link].then(&local);
                }
            }
        }

        let mut out_joints = Vec::with_capacity(n);
        let mut pis = vec![[0.0; 10]; n];
        let mut merged = vec![Vec::new(); n];
        for (c, &ji) in controlled.iter().enumerate() {
            let j = &self.joints[ji];
            // the chain check above puts each controlled joint's parent link in the
            // previous joint's body (the base for the first)
            if owner[j.parent] != c.checked_sub(1) {
                return Err(self.joint_err(
                    j,
                    "is not the next joint of the chain after the previous controlled joint".into(),
                ));
            }
            let kind = match j.kind {
                Kind::Prismatic => JointKind::Prismatic,
                _ => JointKind::Revolute,
            };
            let origin = pose[j.parent].then(&j.origin);
            out_joints.push(
                Joint::new(kind, origin, j.axis).map_err(|e| self.joint_err(j, e.to_string()))?,
            );
        }
        for (li, l) in self.links.iter().enumerate() {
            if let Some(c) = owner[li] {
                if let Some(e) = &l.massless_inertia {
                    return Err(e.clone());
                }
                let t = transform_parameters(&l.pi, &pose[li]);
                for (a, b) in pis[c].iter_mut().zip(t) {
                    *a += b;
                }
                merged[c].push(l.name.clone());
            }
        }
        let mut bodies = Vec::with_capacity(n);
        for (c, pi) in pis.iter().enumerate() {
            let j = &self.joints[controlled[c]];
            let m = pi[0];
            if m <= 0.0 {
                return Err(self.joint_err(j, format!("moves no mass (its links {:?} are all massless): the mass matrix would be singular", merged[c])));
            }
            let c_m = Vector3::new(pi[1], pi[2], pi[3]) / m;
            #[rustfmt::skip]
            let io = Matrix3::new(pi[4], pi[5], pi[7], pi[5], pi[6], pi[8], pi[7], pi[8], pi[9]);
            let ic = io - (Matrix3::identity() * c_m.norm_squared() - c_m * c_m.transpose()) * m;
            bodies.push(Inertial {
                mass: m,
                com: c_m,
                inertia: ic,
            });
        }
        // the tool point: the deepest link of the last body reached through fixed joints
        let last = n - 1;
        let mut tip_link = self.joints[controlled[last]].child;
        for &li in &order {
            if owner[li] == Some(last) && depth[li] > depth[tip_link] {
                let mut at = li;
                let mut fixed_path = true;
                while at != self.joints[controlled[last]].child {
                    match self.parent_joint[at] {
                        Some(j) if self.joints[j].kind == Kind::Fixed => at = self.joints[j].parent,
                        _ => {
                            fixed_path = false;
                            break;
                        }
                    }
                }
                if fixed_path {
                    tip_link = li;
                }
            }
        }
        let pick = |f: &dyn Fn(&UJoint) -> f64| {
            controlled
                .iter()
                .map(|&ji| f(&self.joints[ji]))
                .collect::<Vec<_>>()
        };
        Ok(UrdfChain {
            root_link: self.links[self.root].name.clone(),
            robot: self.robot.clone(),
            joint_names: controlled
                .iter()
                .map(|&ji| self.joints[ji].name.clone())
                .collect(),
            joints: out_joints,
            bodies,
            links: merged,
            viscous: pick(&|j| j.damping),
            coulomb: pick(&|j| j.friction),
            limits: controlled
                .iter()
                .map(|&ji| self.joints[ji].limits)
                .collect(),
            tip: pose[tip_link].translation,
            tip_link: self.links[tip_link].name.clone(),
        })
    }
}

fn parse_link(cx: &Ctx, n: roxmltree::Node) -> Result<Link, UrdfError> {
    let name = n
        .attribute("name")
        .ok_or_else(|| cx.err(n, "<link>", "has no name"))?
        .to_owned();
    let what = format!("<inertial> of link \"{name}\"");
    let mut pi = [0.0; 10];
    if let Some(inertial) = child(n, "inertial") {
        let origin = cx.origin(inertial, &format!("the inertial of link \"{name}\""))?;
        let mass_el =
            child(inertial, "mass").ok_or_else(|| cx.err(inertial, &what, "has no <mass>"))?;
        let mass = cx.required(mass_el, "value", &format!("<mass> of link \"{name}\""))?;
        if mass < 0.0 {
            return Err(cx.err(
                mass_el,
                format!("<mass> of link \"{name}\""),
                format!("value={mass} must be ≥ 0"),
            ));
        }
        let in_el = child(inertial, "inertia")
            .ok_or_else(|| cx.err(inertial, &what, "has no <inertia>"))?;
        let iw = format!("<inertia> of link \"{name}\"");
        let g = |a: &str| cx.required(in_el, a, &iw);
        let (xx, xy, xz, yy, yz, zz) = (
            g("ixx")?,
            g("ixy")?,
            g("ixz")?,
            g("iyy")?,
            g("iyz")?,
            g("izz")?,
        );
        #[rustfmt::skip]
        let ic = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        if mass == 0.0 {
            if ic.amax() != 0.0 {
                let e = cx.err(in_el, iw, "a moving link of mass 0 must have an inertia of 0 (a massless frame); give it a mass, or zero its inertia");
                return Ok(Link {
                    name,
                    at: cx.pos(n),
                    pi,
                    massless_inertia: Some(e),
                });
            }
        } else {
            let eig = ic.symmetric_eigenvalues();
            let (lo, sum) = (eig.min(), eig.sum());
            if lo <= 0.0 {
                return Err(cx.err(
                    in_el,
                    iw,
                    format!(
                        "is not positive definite (principal moments {:.6e}, {:.6e}, {:.6e})",
                        eig[0], eig[1], eig[2]
                    ),
                ));
            }
            // I₁ + I₂ ≥ I₃ for each ordering: the largest moment at most half the trace
            if 2.0 * eig.max() > sum * (1.0 + 1e-9) {
                return Err(cx.err(in_el, iw, format!("breaks the triangle inequality of principal moments (I₁ + I₂ ≥ I₃): {:.6e}, {:.6e}, {:.6e} is no rigid body", eig[0], eig[1], eig[2])));
            }
        }
        let c = origin.translation;
        let r = origin.rotation;
        let ic_link = r * ic * r.transpose();
        pi = pack(mass, &(c * mass), &about_origin(&ic_link, mass, &c));
    }
    Ok(Link {
        name,
        at: cx.pos(n),
        pi,
        massless_inertia: None,
    })
}

fn parse_joint(cx: &Ctx, n: roxmltree::Node, links: &[Link]) -> Result<UJoint, UrdfError> {
    let name = n
        .attribute("name")
        .ok_or_else(|| cx.err(n, "<joint>", "has no name"))?
        .to_owned();
    let what = format!("<joint name=\"{name}\">");
    let ty = n.attribute("type").unwrap_or("");
    let kind = match ty {
        "revolute" => Kind::Revolute,
        "continuous" => Kind::Continuous,
        "prismatic" => Kind::Prismatic,
        "fixed" => Kind::Fixed,
        "floating" | "planar" => {
            return Err(cx.err(n, what, format!("type=\"{ty}\": a {ty} joint can be neither controlled nor locked (tsmc drives fixed-base serial chains of revolute and prismatic joints)")))
        }
        _ => return Err(cx.err(n, what, format!("type=\"{ty}\" is not one of revolute, continuous, prismatic, fixed"))),
    };
    let link_of = |tag: &str| -> Result<usize, UrdfError> {
        let el = child(n, tag).ok_or_else(|| cx.err(n, &what, format!("has no <{tag}>")))?;
        let l = el.attribute("link").ok_or_else(|| {
            cx.err(
                el,
                format!("<{tag}> of joint \"{name}\""),
                "has no link attribute",
            )
        })?;
        links.iter().position(|x| x.name == l).ok_or_else(|| {
            cx.err(
                el,
                format!("<{tag}> of joint \"{name}\""),
                format!("link=\"{l}\" is no link of the file"),
            )
        })
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    if parent == child_link {
        return Err(cx.err(n, what, "its parent and child are the same link"));
    }
    let origin = cx.origin(n, &format!("joint \"{name}\""))?;
    let axis = match child(n, "axis") {
        Some(a) => {
            let v = cx.triple(
                a,
                "xyz",
                &format!("<axis> of joint \"{name}\""),
                [1.0, 0.0, 0.0],
            )?;
            let v = Vector3::new(v[0], v[1], v[2]);
            if kind != Kind::Fixed && v.norm() == 0.0 {
                return Err(cx.err(
                    a,
                    format!("<axis> of joint \"{name}\""),
                    "xyz=\"0 0 0\": a joint's axis cannot be zero",
                ));
            }
            v
        }
        None => Vector3::x(),
    };
    let mut limits = JointLimits::default();
    match child(n, "limit") {
        Some(l) => {
            let lw = format!("<limit> of joint \"{name}\"");
            limits.effort = cx.number(l, "effort", &lw)?;
            limits.velocity = cx.number(l, "velocity", &lw)?;
            if kind != Kind::Continuous {
                limits.lower = Some(cx.number(l, "lower", &lw)?.unwrap_or(0.0));
                limits.upper = Some(cx.number(l, "upper", &lw)?.unwrap_or(0.0));
            }
            if matches!(kind, Kind::Revolute | Kind::Prismatic)
                && (limits.effort.is_none() || limits.velocity.is_none())
            {
                return Err(cx.err(
                    l,
                    lw,
                    "a revolute or prismatic joint's <limit> needs effort and velocity",
                ));
            }
            for (attr, v) in [("effort", limits.effort), ("velocity", limits.velocity)] {
                if v.is_some_and(|x| x < 0.0) {
                    return Err(cx.err(l, &lw, format!("{attr}={} must be ≥ 0", v.unwrap_or(0.0))));
                }
            }
            if let (Some(lo), Some(hi)) = (limits.lower, limits.upper) {
                if lo > hi {
                    return Err(cx.err(l, &lw, format!("lower={lo} is above upper={hi}")));
                }
            }
        }
        None if matches!(kind, Kind::Revolute | Kind::Prismatic) => {
            return Err(cx.err(
                n,
                what,
                format!("a {ty} joint needs a <limit> (effort, velocity, lower, upper)"),
            ));
        }
        None => {}
    }
    let (mut damping, mut friction) = (0.0, 0.0);
    if let Some(d) = child(n, "dynamics") {
        let dw = format!("<dynamics> of joint \"{name}\"");
        damping = cx.number(d, "damping", &dw)?.unwrap_or(0.0);
        friction = cx.number(d, "friction", &dw)?.unwrap_or(0.0);
        if damping < 0.0 || friction < 0.0 {
            return Err(cx.err(
                d,
                dw,
                format!("damping={damping} and friction={friction} must be ≥ 0"),
            ));
        }
    }
    Ok(UJoint {
        name,
        at: cx.pos(n),
        kind,
        parent,
        child: child_link,
        origin,
        axis,
        limits,
        damping,
        friction,
        mimic: child(n, "mimic").is_some(),
    })
}
