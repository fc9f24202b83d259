//! Validation of a scenario: every number against its row of [`crate::scenario::keys::KEYS`], then
//! the rules that tie fields together (a period within the duration, a centre of mass
//! on its link, the limits that protect the machine). The first failure is returned,
//! naming the field as the user wrote it, the value and the rule.

use crate::scenario::keys::{
    self, MAX_OMEGA, MAX_SUBSTEPS, MAX_SUBSTEPS_PER_PERIOD, MAX_TRACE_BYTES,
};
use crate::scenario::{ArmSpec, Each, Scenario, ScenarioError};

/// Walks the fields; stops at the first bad one.
struct Checker;

impl Checker {
    /// `x` at `field` against the field's rule.
    fn num(&self, field: &str, x: f64) -> Result<(), ScenarioError> {
        let Some(k) = keys::find(field) else {
            return Err(ScenarioError::field(
                field,
                "has no entry in the key table (a bug: please report it)",
            ));
        };
        if k.rule.allows(x) {
            Ok(())
        } else {
            Err(ScenarioError::value(field, x, k.unit, k.rule))
        }
    }

    /// Each entry of a per-joint (or per-parameter) value.
    fn each(&self, field: &str, e: &Each) -> Result<(), ScenarioError> {
        match e {
            Each::All(x) => self.num(field, *x),
            Each::List(v) => v
                .iter()
                .enumerate()
                .try_for_each(|(i, x)| self.num(&format!("{field}[{i}]"), *x)),
        }
    }

    /// Each named value.
    fn all(&self, values: &[(&str, f64)]) -> Result<(), ScenarioError> {
        values.iter().try_for_each(|(f, x)| self.num(f, *x))
    }

    fn list(&self, field: &str, v: &[f64]) -> Result<(), ScenarioError> {
        v.iter()
            .enumerate()
            .try_for_each(|(i, x)| self.num(&format!("{field}[{i}]"), *x))
    }

    fn rows(&self, field: &str, rows: &[[f64; 2]]) -> Result<(), ScenarioError> {
        rows.iter().enumerate().try_for_each(|(i, r)| {
            r.iter()
                .enumerate()
                .try_for_each(|(j, x)| self.num(&format!("{field}[{i}][{j}]"), *x))
        })
    }
}

/// Checks every field of `s` and the rules between fields.
pub fn fields(s: &Scenario) -> Result<(), ScenarioError> {
    let c = Checker;
    c.num("duration", s.duration)?;
    c.num("period", s.period)?;
    c.num("start_time", s.start_time)?;
    if s.period > s.duration {
        return Err(ScenarioError::field(
            "period",
            format!(
                "{} s given, must be at most the duration ({} s)",
                keys::number(s.period),
                keys::number(s.duration)
            ),
        ));
    }
    c.num("decimate", f64::from(s.decimate))?;
    let ctl = &s.controller;
    c.each("controller.lambda", &ctl.lambda)?;
    c.each("controller.k", &ctl.k)?;
    c.each("controller.rho", &ctl.rho)?;
    c.each("controller.adaptation", &ctl.adaptation)?;
    c.num("controller.gamma", ctl.gamma)?;
    c.num("controller.lambda_f", ctl.lambda_f)?;
    c.list("controller.a_hat0", &ctl.a_hat0)?;
    match (ctl.a_hat0_scale, ctl.a_hat0.is_empty()) {
        (Some(x), true) => c.num("controller.a_hat0_scale", x)?,
        (Some(_), false) => {
            return Err(ScenarioError::field(
                "controller.a_hat0_scale",
                "given with controller.a_hat0: give one of them",
            ))
        }
        (None, true) => {
            return Err(ScenarioError::field(
                "controller.a_hat0",
                "missing: give Â(0), one a parameter, or controller.a_hat0_scale",
            ))
        }
        (None, false) => {}
    }
    c.num("controller.error_floor", ctl.error_floor)?;
    for (field, v) in [
        ("controller.boundary_layer", &ctl.boundary_layer),
        ("controller.projection_lower", &ctl.projection_lower),
        ("controller.projection_upper", &ctl.projection_upper),
        ("controller.torque_limit", &ctl.torque_limit),
    ] {
        if let Some(v) = v {
            c.each(field, v)?;
        }
    }
    if ctl.projection_lower.is_some() != ctl.projection_upper.is_some() {
        return Err(ScenarioError::field(
            "controller.projection_lower",
            "give both projection bounds or neither",
        ));
    }
    arm(&c, &s.arm)?;
    c.each("initial.q", &s.initial.q)?;
    c.each("initial.qd", &s.initial.qd)?;
    let r = &s.reference;
    c.each("reference.offset", &r.offset)?;
    c.rows("reference.amplitude", &r.amplitude)?;
    c.rows("reference.omega", &r.omega)?;
    c.rows("reference.phase", &r.phase)?;
    if let Some(t) = r.base_period {
        c.num("reference.base_period", t)?;
    }
    for (i, row) in r.harmonics.iter().enumerate() {
        for (j, &n) in row.iter().enumerate() {
            c.num(&format!("reference.harmonics[{i}][{j}]"), f64::from(n))?;
        }
    }
    c.rows("reference.sine", &r.sine)?;
    c.rows("reference.cosine", &r.cosine)?;
    if let (Some(t), Some(n)) = (r.base_period, r.harmonics.iter().flatten().max()) {
        // the highest frequency obeys reference.omega's bound
        c.num(
            "reference.omega",
            f64::from(*n) * 2.0 * core::f64::consts::PI / t,
        )
        .map_err(|_| {
            ScenarioError::field(
                "reference.harmonics",
                format!(
                    "harmonic {n} of base_period {t} s is {:.4e} rad/s, above the \
                         {:e} rad/s reference.omega allows",
                    f64::from(*n) * 2.0 * core::f64::consts::PI / t,
                    MAX_OMEGA
                ),
            )
        })?;
    }
    if let Some(l) = &s.limits {
        c.each("limits.q_min", &l.q_min)?;
        c.each("limits.q_max", &l.q_max)?;
        c.each("limits.qd_max", &l.qd_max)?;
        c.each("limits.qdd_max", &l.qdd_max)?;
        c.each("limits.torque_max", &l.torque_max)?;
    }
    let p = &s.plant;
    c.num("plant.max_substep", p.max_substep)?;
    if let Some(d) = &p.disturbance {
        c.each("plant.disturbance.amplitude", &d.amplitude)?;
        if let Some(w) = &d.omega {
            c.each("plant.disturbance.omega", w)?;
        }
        c.each("plant.disturbance.phase", &d.phase)?;
    }
    c.each("plant.coulomb", &p.coulomb)?;
    c.num("plant.coulomb_velocity", p.coulomb_velocity)?;
    if let Some(pl) = &p.payload {
        c.num("plant.payload.time", pl.time)?;
        c.num("plant.payload.mass", pl.mass)?;
    }
    if let Some(t) = &p.torque_limit {
        c.each("plant.torque_limit", t)?;
    }
    let sn = &s.sensor;
    c.num("sensor.position_noise", sn.position_noise)?;
    c.num("sensor.velocity_noise", sn.velocity_noise)?;
    let l = &s.link;
    c.num("link.bits_per_byte", f64::from(l.bits_per_byte))?;
    c.all(&[
        ("link.latency", l.latency),
        ("link.jitter", l.jitter),
        ("link.compute", l.compute),
        ("link.drop", l.drop),
        ("link.corrupt", l.corrupt),
        ("link.duplicate", l.duplicate),
        ("link.delay", l.delay),
        ("link.delay_time", l.delay_time),
        ("link.outage_start", l.outage_start),
        ("link.outage_length", l.outage_length),
    ])?;
    c.num("link.watchdog_periods", f64::from(l.watchdog_periods))?;
    limits(s)
}

fn arm(c: &Checker, a: &ArmSpec) -> Result<(), ScenarioError> {
    match a {
        ArmSpec::TwoLink(t) => {
            c.all(&[
                ("arm.m1", t.m1),
                ("arm.m2", t.m2),
                ("arm.l1", t.l1),
                ("arm.l2", t.l2),
                ("arm.lc1", t.lc1),
                ("arm.lc2", t.lc2),
                ("arm.i1", t.i1),
                ("arm.i2", t.i2),
                ("arm.v1", t.v1),
                ("arm.v2", t.v2),
                ("arm.g", t.g),
            ])?;
            for (f, lc, l, lf) in [
                ("arm.lc1", t.lc1, t.l1, "l1"),
                ("arm.lc2", t.lc2, t.l2, "l2"),
            ] {
                if lc > l {
                    return Err(ScenarioError::field(
                        f,
                        format!(
                            "{} m given, must be at most {lf} ({} m): the centre of mass lies on the link",
                            keys::number(lc),
                            keys::number(l)
                        ),
                    ));
                }
            }
        }
        ArmSpec::Planar(p) => {
            c.num("arm.g", p.g)?;
            if p.links.is_empty() || p.links.len() > crate::scenario::arm::MAX_PLANAR_LINKS {
                return Err(ScenarioError::field(
                    "arm.links",
                    format!(
                        "1 to {} links supported, {} given",
                        crate::scenario::arm::MAX_PLANAR_LINKS,
                        p.links.len()
                    ),
                ));
            }
            for (i, b) in p.links.iter().enumerate() {
                let f = |n: &str| format!("arm.links[{i}].{n}");
                c.num(&f("mass"), b.mass)?;
                c.num(&f("length"), b.length)?;
                c.num(&f("com"), b.com)?;
                c.num(&f("inertia"), b.inertia)?;
                c.num(&f("friction"), b.friction)?;
                if b.com > b.length {
                    return Err(ScenarioError::field(
                        &f("com"),
                        format!(
                            "{} m given, must be at most the link's length ({} m)",
                            keys::number(b.com),
                            keys::number(b.length)
                        ),
                    ));
                }
            }
        }
        ArmSpec::Urdf(u) => {
            for (i, g) in u.gravity.iter().enumerate() {
                c.num(&format!("arm.gravity[{i}]"), *g)?;
            }
            for (name, v) in &u.locked {
                if !keys::Rule::Magnitude(keys::INPUT_LIMIT).allows(*v) {
                    return Err(ScenarioError::value(
                        &format!("arm.locked.{name}"),
                        *v,
                        "rad or m",
                        keys::Rule::Magnitude(keys::INPUT_LIMIT),
                    ));
                }
            }
            // the file, the selection, the locks and the count: the URDF reader's rules
            // (each refusal names the element, or the key)
            let n = u.chain()?.joints.len();
            if n > crate::scenario::arm::MAX_SPATIAL_JOINTS {
                return Err(ScenarioError::field(
                    "arm.joints",
                    format!(
                        "1 to {} controlled joints supported, {n} given",
                        crate::scenario::arm::MAX_SPATIAL_JOINTS
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The limits that protect the machine: substeps in all and a period.
fn limits(s: &Scenario) -> Result<(), ScenarioError> {
    let substep = s.plant.max_substep.min(s.period);
    let per_period = (s.period / substep).ceil();
    if per_period > MAX_SUBSTEPS_PER_PERIOD {
        return Err(ScenarioError::field(
            "plant.max_substep",
            format!(
                "{} s given: {per_period:.0} substeps a period, at most {MAX_SUBSTEPS_PER_PERIOD:e} supported",
                keys::number(s.plant.max_substep)
            ),
        ));
    }
    let steps = (s.duration / s.period).round();
    let total = steps * per_period;
    if total > MAX_SUBSTEPS {
        return Err(ScenarioError::field(
            "duration",
            format!(
                "{} s given: the run would need {total:.3e} integration substeps, at most {MAX_SUBSTEPS:e} supported (shorten the run or lengthen plant.max_substep)",
                keys::number(s.duration)
            ),
        ));
    }
    Ok(())
}

/// The scenario's name for a field the controller's `Config::validate` names (the
/// user wrote `controller.k`, the core says `gains.k`).
pub fn scenario_field(core: &str) -> &str {
    match core {
        "gains.lambda" => "controller.lambda",
        "gains.k" => "controller.k",
        "gains.rho" => "controller.rho",
        "gains.adaptation" => "controller.adaptation",
        "gains.gamma" => "controller.gamma",
        "gains.lambda_f" => "controller.lambda_f",
        "gains.p" => "controller.p",
        "options.boundary_layer" => "controller.boundary_layer",
        "options.torque_limit" => "controller.torque_limit",
        "options.error_floor" => "controller.error_floor",
        "options.projection.lower" => "controller.projection_lower",
        "options.projection.upper" => "controller.projection_upper",
        "a_hat0" => "controller.a_hat0",
        other => other,
    }
}

/// The in-memory trace of `s` fits [`MAX_TRACE_BYTES`], or the error naming
/// `decimate` with the size it would need (a run whose trace is streamed to disk keeps
/// only a bounded copy in memory and needs no such check).
pub fn trace_fits(s: &Scenario) -> Result<(), ScenarioError> {
    let steps = (s.duration / s.period).round();
    let rows = (steps / f64::from(s.decimate)).ceil() + 1.0;
    let n = s.arm.joints() as f64;
    let q = s.arm.parameters() as f64;
    // a row: Vec header and 2 + 7N + Q f64 values
    let bytes = rows * (8.0 * (2.0 + 7.0 * n + q) + 32.0);
    if bytes > MAX_TRACE_BYTES {
        return Err(ScenarioError::field(
            "decimate",
            format!(
                "{} given: the trace of {rows:.3e} rows would take {:.1} GiB in memory, at most {:.0} GiB supported (raise decimate, or stream the trace: --stream-trace)",
                s.decimate,
                bytes / 1024f64.powi(3),
                MAX_TRACE_BYTES / 1024f64.powi(3)
            ),
        ));
    }
    Ok(())
}

/// Points of the reference sampled for [`warnings`]: enough for the peak of any smooth
/// reference a scenario holds to well under a percent, cheap for a 7-joint arm.
const WARNING_POINTS: usize = 4000;

/// What is allowed but will not do what the user likely means, each naming the key,
/// the value and why: today, a torque limit (the controller's or the plant's) below
/// the torque the reference itself needs (inverse dynamics with the true parameters
/// along `θd`), with which the arm cannot follow the reference however the controller
/// is tuned (a `torque_limit` of 1e-3 N m ran to the end, status ok, 3 rad off). A run
/// goes ahead; the CLI prints these and the run's summary carries them.
pub fn warnings(s: &Scenario) -> Vec<String> {
    let limits: Vec<(&str, &Each)> = [
        (
            "controller.torque_limit",
            s.controller.torque_limit.as_ref(),
        ),
        ("plant.torque_limit", s.plant.torque_limit.as_ref()),
    ]
    .into_iter()
    .filter_map(|(key, limit)| limit.map(|l| (key, l)))
    .collect();
    // the reference's inverse dynamics only when there is a limit to hold it against
    // (every run calls this, most have none)
    if limits.is_empty() {
        return Vec::new();
    }
    let Ok(peaks) = crate::scenario::exciting::reference_peaks(s, WARNING_POINTS) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (key, limit) in limits {
        for (i, need) in peaks.torque.iter().enumerate() {
            let l = match limit {
                Each::All(x) => *x,
                Each::List(v) => v.get(i).copied().unwrap_or(f64::INFINITY),
            };
            if l < *need {
                let at = match limit {
                    Each::All(_) => key.to_owned(),
                    Each::List(_) => format!("{key}[{i}]"),
                };
                out.push(format!(
                    "{at} = {} N m is below the {} N m that joint {} needs to follow the reference (inverse dynamics with the true parameters): the arm cannot track it",
                    keys::number(l),
                    keys::number((need * 1e3).round() / 1e3),
                    i + 1
                ));
            }
        }
    }
    out
}
