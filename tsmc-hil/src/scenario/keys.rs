//! Every scenario key with its unit, default and allowed range, in one table: the
//! scenario's validation checks each value against its row, and `tsmc-hil keys` prints
//! the table, so that what is refused and what is documented cannot drift apart.
//!
//! A per-joint key (`controller.k`) takes one number for every joint or a list of one a
//! joint, and an error names the entry (`controller.k[1]`); the planar links are
//! `arm.links[i].mass` and so on.

use std::fmt;

use crate::error::ScenarioError;

/// What a number must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Finite and `> 0`.
    Positive,
    /// Finite and `≥ 0`.
    NonNegative,
    /// Finite, any sign.
    Finite,
    /// Finite and `|x| ≤` the bound.
    Magnitude(f64),
    /// In `[lo, hi]` (so finite).
    Range(f64, f64),
    /// Finite, `> 0` and at most the bound.
    PositiveAtMost(f64),
    /// A whole number at least this.
    AtLeast(u64),
    /// A whole number of any value the type holds (seeds, counts where 0 means off).
    Any,
    /// A choice among names.
    Choice(&'static [&'static str]),
    /// A string (a name, a path).
    Text,
    /// `true` or `false`.
    Flag,
}

impl Rule {
    /// Whether `x` obeys the rule.
    pub fn allows(self, x: f64) -> bool {
        match self {
            Rule::Positive => x.is_finite() && x > 0.0,
            Rule::NonNegative => x.is_finite() && x >= 0.0,
            Rule::Finite => x.is_finite(),
            Rule::Magnitude(m) => x.is_finite() && x.abs() <= m,
            Rule::Range(lo, hi) => x >= lo && x <= hi,
            Rule::PositiveAtMost(m) => x.is_finite() && x > 0.0 && x <= m,
            Rule::AtLeast(n) => x >= n as f64,
            Rule::Any | Rule::Choice(_) | Rule::Text | Rule::Flag => true,
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rule::Positive => f.write_str("must be > 0 and finite"),
            Rule::NonNegative => f.write_str("must be ≥ 0 and finite"),
            Rule::Finite => f.write_str("must be finite"),
            Rule::Magnitude(m) => write!(f, "must be finite with |x| ≤ {m:e}"),
            Rule::Range(lo, hi) => write!(f, "must be in [{}, {}]", number(*lo), number(*hi)),
            Rule::PositiveAtMost(m) => write!(f, "must be > 0 and ≤ {}", number(*m)),
            Rule::AtLeast(n) => write!(f, "must be a whole number ≥ {n}"),
            Rule::Any => f.write_str("must be a whole number ≥ 0"),
            Rule::Choice(c) => write!(f, "one of {}", c.join(", ")),
            Rule::Text => f.write_str("a string"),
            Rule::Flag => f.write_str("true or false"),
        }
    }
}

/// An `f64` as TOML: `nan` and `inf` spelled as TOML spells them (Rust's `NaN` and
/// `inf` are not TOML), so that an override carrying one is refused by its key's rule
/// instead of failing to parse.
pub fn toml_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// A number as a user reads it in an error or the table: plain where that is short
/// (`-2`, `0.25`, `1000`), in exponent form where it would be long (`1e300`, not 301
/// digits; `1e-30`, not 31 zeros).
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && x != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    /// Dotted path as written in a scenario or after `--set`.
    pub key: &'static str,
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// Default when the key is left out (`required` where it must be given).
    pub default: &'static str,
    /// What the value must be.
    pub rule: Rule,
    /// One line.
    pub doc: &'static str,
}

/// The largest magnitude accepted for positions, velocities and reference values: the
/// controller's input limit ([`tsmc_core::INPUT_LIMIT`], that of the paper preset).
pub const INPUT_LIMIT: f64 = tsmc_core::INPUT_LIMIT;

/// The largest sensor noise (standard deviation): a hundredth of [`INPUT_LIMIT`], so
/// that no draw (a Gaussian sample in `f64` stays within about 40 σ) can carry a
/// measurement beyond the controller's input limit — a noise that could would have
/// every such measurement refused by the node, far from the key that caused it.
pub const MAX_NOISE: f64 = INPUT_LIMIT / 100.0;

/// The longest control period: the controller refuses steps longer than 1 s
/// (`tsmc_core::Options::max_dt`), so every step of a longer period would be refused.
pub const MAX_PERIOD: f64 = 1.0;

/// The most integration substeps a run may need (`duration / min(max_substep,
/// period)`); above it the run is refused before it starts, with the count. At the
/// default one substep a period this is 115 days of simulated time at 1 kHz.
pub const MAX_SUBSTEPS: f64 = 1e10;

/// The most substeps within one control period.
pub const MAX_SUBSTEPS_PER_PERIOD: f64 = 1e5;

/// The most memory the in-memory trace of one run may take (bytes); a longer run is
/// refused with the size it would need (raise `decimate`).
pub const MAX_TRACE_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

const LAWS: &[&str] = &["paper", "linear", "tracking-only", "no-adaptation"];
const PRECISIONS: &[&str] = &["f32", "f64"];
const MODELS: &[&str] = &["two-link", "planar", "urdf"];
const PARAMETER_SETS: &[&str] = &["full", "base"];
const POLICIES: &[&str] = &["drop", "apply"];
const NODE_STEPS: &[&str] = &["event", "timer"];
const REFERENCE_KINDS: &[&str] = &["sines", "fourier"];

/// The highest reference frequency (rad/s): `reference.omega`'s bound, and the bound on
/// a Fourier series' highest harmonic.
pub const MAX_OMEGA: f64 = 1e3;

macro_rules! key {
    ($k:expr, $u:expr, $d:expr, $r:expr, $doc:expr) => {
        Key {
            key: $k,
            unit: $u,
            default: $d,
            rule: $r,
            doc: $doc,
        }
    };
}

/// Every key a scenario has.
pub const KEYS: &[Key] = &[
    key!("name", "-", "required", Rule::Text, "short name"),
    key!("description", "-", "\"\"", Rule::Text, "one line"),
    key!(
        "duration",
        "s",
        "required",
        Rule::Positive,
        "simulated time"
    ),
    key!(
        "start_time",
        "s",
        "0",
        Rule::Range(0.0, 1e9),
        "session clock at the first sample (wire time, reference, trace)"
    ),
    key!(
        "period",
        "s",
        "required",
        Rule::PositiveAtMost(MAX_PERIOD),
        "control period Ts (at most the duration)"
    ),
    key!(
        "precision",
        "-",
        "required",
        Rule::Choice(PRECISIONS),
        "controller scalar type"
    ),
    key!(
        "decimate",
        "-",
        "required",
        Rule::AtLeast(1),
        "keep one trace row in this many periods"
    ),
    key!(
        "controller.law",
        "-",
        "required",
        Rule::Choice(LAWS),
        "control law"
    ),
    key!(
        "controller.lambda",
        "1/s",
        "required",
        Rule::Positive,
        "Λ diagonal, one a joint"
    ),
    key!(
        "controller.k",
        "-",
        "required",
        Rule::Positive,
        "K diagonal, one a joint"
    ),
    key!(
        "controller.rho",
        "N m",
        "required",
        Rule::NonNegative,
        "switching gain P diagonal, one a joint"
    ),
    key!(
        "controller.adaptation",
        "-",
        "required",
        Rule::NonNegative,
        "Γ diagonal, one a parameter"
    ),
    key!(
        "controller.gamma",
        "-",
        "required",
        Rule::NonNegative,
        "weight γ of the prediction error"
    ),
    key!(
        "controller.lambda_f",
        "rad/s",
        "required",
        Rule::Positive,
        "filter cut-off λf"
    ),
    key!(
        "controller.p",
        "-",
        "required",
        Rule::Any,
        "surface exponent [z1, z2]: odd, 1/2 < z1/z2 < 1 (or [1, 1])"
    ),
    key!(
        "controller.r",
        "-",
        "required",
        Rule::Any,
        "exponent [z1, z2] of K S^r: odd, 0 < z1/z2 < 1 (or [1, 1])"
    ),
    key!(
        "controller.a_hat0",
        "-",
        "required",
        Rule::Magnitude(1e6),
        "initial estimate Â(0), one a parameter (or controller.a_hat0_scale)"
    ),
    key!(
        "controller.a_hat0_scale",
        "-",
        "none",
        Rule::Range(-10.0, 10.0),
        "Â(0) as this multiple of the arm's true parameters, instead of controller.a_hat0"
    ),
    key!(
        "controller.error_floor",
        "rad",
        "required",
        Rule::Range(1e-30, 1.0),
        "singularity guard floor ε on |e|"
    ),
    key!(
        "controller.boundary_layer",
        "rad/s",
        "off",
        Rule::Positive,
        "boundary-layer widths, one a joint (sat instead of sgn)"
    ),
    key!(
        "controller.projection_lower",
        "-",
        "off",
        Rule::Magnitude(1e6),
        "projection box lower bounds, one a parameter (with projection_upper)"
    ),
    key!(
        "controller.projection_upper",
        "-",
        "off",
        Rule::Magnitude(1e6),
        "projection box upper bounds, one a parameter (≥ lower)"
    ),
    key!(
        "controller.torque_limit",
        "N m",
        "off",
        Rule::Positive,
        "controller torque limits, one a joint"
    ),
    key!(
        "arm.model",
        "-",
        "required",
        Rule::Choice(MODELS),
        "which arm"
    ),
    key!(
        "arm.urdf",
        "-",
        "required",
        Rule::Text,
        "urdf: the URDF file (relative to the scenario file's folder)"
    ),
    key!(
        "arm.joints",
        "-",
        "movable joints",
        Rule::Text,
        "urdf: the controlled joints' names, base out (a list; default every movable joint that mimics none)"
    ),
    key!(
        "arm.locked",
        "rad or m",
        "0",
        Rule::Magnitude(INPUT_LIMIT),
        "urdf: a table, joint name = position of an uncontrolled movable joint (within its URDF limits)"
    ),
    key!(
        "arm.gravity",
        "m/s²",
        "[0, 0, -9.81]",
        Rule::Magnitude(1e3),
        "urdf: gravity in the URDF root link's frame (three numbers)"
    ),
    key!(
        "arm.friction",
        "-",
        "false",
        Rule::Flag,
        "urdf: the controller's model estimates viscous and Coulomb friction a joint (12 parameters a joint, else 10)"
    ),
    key!(
        "arm.parameter_set",
        "-",
        "full",
        Rule::Choice(PARAMETER_SETS),
        "urdf: the parameters the controller estimates: every body's ten (full) or the base set, the combinations motion identifies (fewer; Gautier 1990)"
    ),
    key!(
        "arm.m1",
        "kg",
        "required",
        Rule::Positive,
        "two-link: mass of link 1"
    ),
    key!(
        "arm.m2",
        "kg",
        "required",
        Rule::Positive,
        "two-link: mass of link 2"
    ),
    key!(
        "arm.l1",
        "m",
        "required",
        Rule::Positive,
        "two-link: length of link 1"
    ),
    key!(
        "arm.l2",
        "m",
        "required",
        Rule::Positive,
        "two-link: length of link 2"
    ),
    key!(
        "arm.lc1",
        "m",
        "required",
        Rule::NonNegative,
        "two-link: joint 1 to centre of mass 1 (≤ l1)"
    ),
    key!(
        "arm.lc2",
        "m",
        "required",
        Rule::NonNegative,
        "two-link: joint 2 to centre of mass 2 (≤ l2)"
    ),
    key!(
        "arm.i1",
        "kg m²",
        "required",
        Rule::NonNegative,
        "two-link: inertia of link 1 about its centre of mass"
    ),
    key!(
        "arm.i2",
        "kg m²",
        "required",
        Rule::NonNegative,
        "two-link: inertia of link 2 about its centre of mass"
    ),
    key!(
        "arm.v1",
        "N m s",
        "required",
        Rule::NonNegative,
        "two-link: viscous friction of joint 1"
    ),
    key!(
        "arm.v2",
        "N m s",
        "required",
        Rule::NonNegative,
        "two-link: viscous friction of joint 2"
    ),
    key!(
        "arm.g",
        "m/s²",
        "required",
        Rule::Range(0.0, tsmc_proto::geometry::MAX_GRAVITY as f64),
        "gravity, along −y"
    ),
    key!(
        "arm.links.mass",
        "kg",
        "required",
        Rule::Positive,
        "planar: mass of the link (1 to 6 links)"
    ),
    key!(
        "arm.links.length",
        "m",
        "required",
        Rule::PositiveAtMost(tsmc_proto::geometry::MAX_LENGTH as f64),
        "planar: length of the link"
    ),
    key!(
        "arm.links.com",
        "m",
        "required",
        Rule::NonNegative,
        "planar: joint to centre of mass along the link (≤ length)"
    ),
    key!(
        "arm.links.inertia",
        "kg m²",
        "required",
        Rule::NonNegative,
        "planar: inertia about the centre of mass"
    ),
    key!(
        "arm.links.friction",
        "N m s",
        "required",
        Rule::NonNegative,
        "planar: viscous friction of the joint"
    ),
    key!(
        "initial.q",
        "rad",
        "required",
        Rule::Magnitude(INPUT_LIMIT),
        "Θ(0), one a joint"
    ),
    key!(
        "initial.qd",
        "rad/s",
        "required",
        Rule::Magnitude(INPUT_LIMIT),
        "Θ̇(0), one a joint"
    ),
    key!(
        "reference.offset",
        "rad",
        "required",
        Rule::Magnitude(INPUT_LIMIT),
        "offsets, one a joint"
    ),
    key!(
        "reference.kind",
        "-",
        "\"sines\"",
        Rule::Choice(REFERENCE_KINDS),
        "sines (amplitude, omega, phase) or fourier (base_period, harmonics, sine, cosine)"
    ),
    key!(
        "reference.amplitude",
        "rad",
        "required (sines)",
        Rule::Magnitude(INPUT_LIMIT),
        "amplitudes, one row of two a joint"
    ),
    key!(
        "reference.omega",
        "rad/s",
        "required (sines)",
        Rule::Magnitude(MAX_OMEGA),
        "angular frequencies, one row of two a joint"
    ),
    key!(
        "reference.phase",
        "rad",
        "required (sines)",
        Rule::Magnitude(1e6),
        "phases, one row of two a joint"
    ),
    key!(
        "reference.base_period",
        "s",
        "required (fourier)",
        Rule::Range(1e-3, 1e6),
        "the Fourier series' period T (ω_f = 2π/T)"
    ),
    key!(
        "reference.harmonics",
        "-",
        "required (fourier)",
        Rule::AtLeast(1),
        "harmonic numbers n_ij, one row of two a joint (frequency n_ij·ω_f)"
    ),
    key!(
        "reference.sine",
        "rad",
        "required (fourier)",
        Rule::Magnitude(INPUT_LIMIT),
        "coefficients of sin(n_ij ω_f t), one row of two a joint"
    ),
    key!(
        "reference.cosine",
        "rad",
        "required (fourier)",
        Rule::Magnitude(INPUT_LIMIT),
        "coefficients of cos(n_ij ω_f t), one row of two a joint"
    ),
    key!(
        "limits.q_min",
        "rad",
        "no limits",
        Rule::Magnitude(INPUT_LIMIT),
        "lowest position a joint (optimise-reference, excitation)"
    ),
    key!(
        "limits.q_max",
        "rad",
        "no limits",
        Rule::Magnitude(INPUT_LIMIT),
        "highest position a joint, above q_min"
    ),
    key!(
        "limits.qd_max",
        "rad/s",
        "no limits",
        Rule::Positive,
        "largest reference speed a joint"
    ),
    key!(
        "limits.qdd_max",
        "rad/s²",
        "no limits",
        Rule::Positive,
        "largest reference acceleration a joint"
    ),
    key!(
        "limits.torque_max",
        "N m",
        "no limits",
        Rule::Positive,
        "largest inverse-dynamics torque along the reference a joint (true parameters)"
    ),
    key!(
        "plant.max_substep",
        "s",
        "required",
        Rule::Positive,
        "longest integration substep"
    ),
    key!(
        "plant.disturbance.amplitude",
        "N m",
        "off",
        Rule::Magnitude(1e6),
        "disturbance amplitudes, one a joint"
    ),
    key!(
        "plant.disturbance.omega",
        "rad/s",
        "2 + i for joint i from 0",
        Rule::Magnitude(1e6),
        "disturbance angular frequencies, one a joint"
    ),
    key!(
        "plant.disturbance.phase",
        "rad",
        "0",
        Rule::Magnitude(1e6),
        "disturbance phases, one a joint"
    ),
    key!(
        "plant.coulomb",
        "N m",
        "0",
        Rule::NonNegative,
        "Coulomb friction levels, one a joint"
    ),
    key!(
        "plant.coulomb_velocity",
        "rad/s",
        "0.01",
        Rule::Positive,
        "Coulomb smoothing velocity"
    ),
    key!(
        "plant.payload.time",
        "s",
        "off",
        Rule::NonNegative,
        "when the tip payload is added"
    ),
    key!(
        "plant.payload.mass",
        "kg",
        "off",
        Rule::NonNegative,
        "tip payload mass"
    ),
    key!(
        "plant.torque_limit",
        "N m",
        "off",
        Rule::Positive,
        "actuator torque limits, one a joint"
    ),
    key!(
        "sensor.encoder_counts",
        "1/rev",
        "0 (off)",
        Rule::Any,
        "encoder counts a revolution"
    ),
    key!(
        "sensor.position_noise",
        "rad",
        "0",
        Rule::Range(0.0, MAX_NOISE),
        "standard deviation of position noise"
    ),
    key!(
        "sensor.velocity_noise",
        "rad/s",
        "0",
        Rule::Range(0.0, MAX_NOISE),
        "standard deviation of velocity noise"
    ),
    key!("sensor.seed", "-", "0", Rule::Any, "noise seed"),
    key!(
        "link.baud",
        "bit/s",
        "921600",
        Rule::Any,
        "emulated UART baud rate (0: instantaneous wire)"
    ),
    key!(
        "link.bits_per_byte",
        "-",
        "10",
        Rule::Range(1.0, 64.0),
        "bits on the wire a byte (10 for 8N1)"
    ),
    key!(
        "link.latency",
        "s",
        "50e-6",
        Rule::Range(0.0, 3600.0),
        "one-way latency after the last bit"
    ),
    key!(
        "link.jitter",
        "s",
        "0",
        Rule::Range(0.0, 3600.0),
        "extra one-way delay, uniform in [0, jitter]"
    ),
    key!(
        "link.compute",
        "s",
        "20e-6",
        Rule::Range(0.0, 3600.0),
        "node compute time, measurement to command"
    ),
    key!(
        "link.drop",
        "-",
        "0",
        Rule::Range(0.0, 1.0),
        "probability that a frame is lost"
    ),
    key!(
        "link.corrupt",
        "-",
        "0",
        Rule::Range(0.0, 1.0),
        "probability that a frame has 1–3 bytes corrupted"
    ),
    key!(
        "link.duplicate",
        "-",
        "0",
        Rule::Range(0.0, 1.0),
        "probability that a frame is sent twice"
    ),
    key!(
        "link.delay",
        "-",
        "0",
        Rule::Range(0.0, 1.0),
        "probability that a frame is held back by delay_time"
    ),
    key!(
        "link.delay_time",
        "s",
        "2e-3",
        Rule::Range(0.0, 3600.0),
        "how long a delayed frame is held back"
    ),
    key!(
        "link.outage_start",
        "s",
        "0",
        Rule::NonNegative,
        "start of a link cut"
    ),
    key!(
        "link.outage_length",
        "s",
        "0 (none)",
        Rule::NonNegative,
        "length of the link cut"
    ),
    key!(
        "link.watchdog_periods",
        "periods",
        "10",
        Rule::AtLeast(1),
        "node watchdog: trip after this many missed measurements"
    ),
    key!(
        "link.drive_timeout_periods",
        "periods",
        "20",
        Rule::Any,
        "drive's own timeout to zero torque (0: hold forever)"
    ),
    key!(
        "link.telemetry_every",
        "measurements",
        "10",
        Rule::Any,
        "a Telemetry frame every this many (0: never)"
    ),
    key!(
        "link.late_policy",
        "-",
        "\"drop\"",
        Rule::Choice(POLICIES),
        "a command after its deadline: drop it (hold the torque) or apply it on arrival"
    ),
    key!(
        "link.node_step",
        "-",
        "\"event\"",
        Rule::Choice(NODE_STEPS),
        "node steps each measurement on arrival (event) or the newest at its own periodic tick (timer)"
    ),
    key!("link.seed", "-", "1", Rule::Any, "fault and jitter seed"),
];

/// An override (`--set KEY=VALUE`, Python's `with_`, `set`) checked against its row
/// before it is applied, so that the error names the key as the user wrote it and the
/// rule, not a line of the re-serialised scenario: an unknown key is refused with the
/// nearest known one; a value of the wrong kind (text for a number, a number for a
/// choice, a table for a value) with the rule; every entry of a list by its index
/// (`controller.k[1]`), including a non-finite one. A key that names a table
/// (`controller`, `arm.links[0]`) is taken whole, for the scenario's validation. What
/// only the whole scenario can tell (list lengths, cross-checks) is validation's.
pub fn check_override(key: &str, value: &toml::Value) -> Result<(), ScenarioError> {
    let key = key.trim();
    let Some(row) = find(key) else {
        let plain = strip_indices(key);
        let prefix = format!("{plain}.");
        if KEYS.iter().any(|k| k.key.starts_with(&prefix)) {
            return Ok(());
        }
        // an entry of a key whose value is itself a table (`arm.locked.<joint>`): the
        // scenario's validation knows its entries
        let mut up = plain.as_str();
        while let Some((parent, _)) = up.rsplit_once('.') {
            if find(parent).is_some() {
                return Ok(());
            }
            up = parent;
        }
        let nearest = KEYS
            .iter()
            .map(|k| (strsim::levenshtein(k.key, &plain), k.key))
            .min()
            .map(|(_, k)| k)
            .unwrap_or("");
        return Err(ScenarioError::field(
            key,
            format!("is not a scenario key (the nearest is `{nearest}`; `tsmc-hil keys` lists them all)"),
        ));
    };
    if let (true, toml::Value::Table(entries)) = (TABLE_VALUED.contains(&row.key), value) {
        for (name, v) in entries {
            check_entry(&format!("{key}.{name}"), row.rule, row.unit, v)?;
        }
        return Ok(());
    }
    check_entry(key, row.rule, row.unit, value)
}

/// The keys whose value is a table of named entries (`arm.locked = { joint = 0.5 }`),
/// each entry checked by the key's rule and named `key.entry`; a table given for any
/// other key is refused.
pub const TABLE_VALUED: &[&str] = &["arm.locked"];

/// The line (from 1) of `text` (TOML) that sets `field` (`arm.m1`, `controller.k[1]`,
/// `arm.links[2].mass`), for an error in the user's own file: the `key =` line inside
/// its table (`[arm]`, the `k`-th `[[arm.links]]`) or as a dotted key; `None` when it
/// cannot be told (the message then names the key only).
pub fn line_of(text: &str, field: &str) -> Option<usize> {
    // `arm.links[2].mass` → table `arm.links`, its entry 2, key `mass`; indices into a
    // list value (`controller.k[1]`) are the value's own, not a table's
    let plain = |s: &str| s.split('[').next().unwrap_or(s).to_owned();
    let (table, entry, key) = match field.rsplit_once("].") {
        Some((head, key)) => {
            let (t, i) = head.split_once('[')?;
            (t.to_owned(), i.parse::<usize>().ok(), plain(key))
        }
        None => match field.rsplit_once('.') {
            Some((t, k)) => (t.to_owned(), None, plain(k)),
            None => (String::new(), None, plain(field)),
        },
    };
    let sets = |line: &str, k: &str| {
        line.trim_start()
            .strip_prefix(k)
            .is_some_and(|rest| rest.trim_start().starts_with('='))
    };
    let (mut current, mut seen) = (String::new(), 0usize);
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|h| h.split_once("]]")) {
            current = h.0.trim().to_owned();
            if current == table {
                seen += 1;
            }
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|h| h.split_once(']')) {
            current = h.0.trim().to_owned();
            continue;
        }
        let in_table = current == table && entry.is_none_or(|i| seen == i + 1);
        if (in_table && sets(line, &key))
            || (current.is_empty() && !table.is_empty() && sets(line, &format!("{table}.{key}")))
        {
            return Some(n + 1);
        }
    }
    None
}

/// A whole scenario tree (a dict from Python, JSON) checked key by key as
/// [`check_override`] checks one: an unknown key named where it is, with the nearest
/// known one, a value of the wrong kind with its key's rule, a list entry by its index;
/// a list of tables (`arm.links`) by entry (`arm.links[1].mass`). What only the whole
/// scenario can tell is validation's.
pub fn check_tree(table: &toml::Table) -> Result<(), ScenarioError> {
    fn walk(prefix: &str, table: &toml::Table) -> Result<(), ScenarioError> {
        for (k, v) in table {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) if find(&path).is_none() => walk(&path, t)?,
                toml::Value::Array(items)
                    if find(&path).is_none()
                        && !items.is_empty()
                        && items.iter().all(|x| x.is_table()) =>
                {
                    for (i, item) in items.iter().enumerate() {
                        if let toml::Value::Table(t) = item {
                            walk(&format!("{path}[{i}]"), t)?;
                        }
                    }
                }
                _ => check_override(&path, v)?,
            }
        }
        Ok(())
    }
    walk("", table)
}

/// One value (or, for a list, each entry by its index) against `rule`.
fn check_entry(at: &str, rule: Rule, unit: &str, value: &toml::Value) -> Result<(), ScenarioError> {
    use toml::Value as V;
    let bad = |what: String| Err(ScenarioError::field(at, format!("{what} given, {rule}")));
    match (rule, value) {
        (_, V::Array(items)) => {
            for (i, item) in items.iter().enumerate() {
                check_entry(&format!("{at}[{i}]"), rule, unit, item)?;
            }
            Ok(())
        }
        (_, V::Table(_)) => bad("a table".into()),
        (Rule::Flag, V::Boolean(_)) | (Rule::Text, V::String(_)) => Ok(()),
        (Rule::Choice(names), V::String(s)) if names.contains(&s.as_str()) => Ok(()),
        (Rule::Flag | Rule::Text | Rule::Choice(_), v) => bad(describe(v)),
        (Rule::AtLeast(_) | Rule::Any, V::Integer(i)) => {
            // (every whole-number key is unsigned)
            if rule.allows(*i as f64) && *i >= 0 {
                Ok(())
            } else {
                Err(ScenarioError::value(at, *i as f64, unit, rule))
            }
        }
        (Rule::AtLeast(_) | Rule::Any, v) => bad(describe(v)),
        (_, V::Integer(i)) if rule.allows(*i as f64) => Ok(()),
        (_, V::Float(x)) if rule.allows(*x) => Ok(()),
        (_, V::Integer(i)) => Err(ScenarioError::value(at, *i as f64, unit, rule)),
        (_, V::Float(x)) => Err(ScenarioError::value(at, *x, unit, rule)),
        (_, v) => bad(describe(v)),
    }
}

/// A deserialiser's complaint about key `key` in the user's words: the rule of its row
/// and what was given (`invalid type: sequence, expected f64` becomes "must be > 0 and
/// finite (a list given)"), so that no Rust type name reaches the user. Without a row
/// (a table key) the complaint as it is.
pub fn explain(key: &str, complaint: &str) -> String {
    let Some(row) = find(key) else {
        return complaint.to_owned();
    };
    let given = complaint
        .strip_prefix("invalid type: ")
        .or_else(|| complaint.strip_prefix("invalid value: "))
        .and_then(|r| r.split(", expected").next())
        .map(|g| {
            let g = g.replace('`', "");
            if g == "sequence" {
                "a list".to_owned()
            } else if g == "map" {
                "a table".to_owned()
            } else if let Some(x) = g.strip_prefix("string ") {
                format!("the text {x}")
            } else if let Some(x) = g
                .strip_prefix("integer ")
                .or_else(|| g.strip_prefix("floating point "))
                .or_else(|| g.strip_prefix("boolean "))
            {
                x.to_owned()
            } else {
                g
            }
        });
    match given {
        Some(g) => format!("{g} given, {}", row.rule),
        None => format!("{complaint} ({})", row.rule),
    }
}

/// A value as the user would recognise it in an error.
fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the text \"{s}\""),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(x) => number(*x),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Array(_) => "a list".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

/// The row of `key` (`arm.links[2].mass` finds `arm.links.mass`).
pub fn find(key: &str) -> Option<&'static Key> {
    let plain: String = strip_indices(key);
    KEYS.iter().find(|k| k.key == plain)
}

fn strip_indices(key: &str) -> String {
    let mut out = String::with_capacity(key.len());
    let mut depth = 0;
    for c in key.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => out.push(c),
            _ => {}
        }
    }
    out
}

/// The table as text, for `tsmc-hil keys`.
pub fn table() -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{:<30} {:<13} {:<10} {:<40} what",
        "key", "unit", "default", "allowed"
    );
    for k in KEYS {
        let _ = writeln!(
            o,
            "{:<30} {:<13} {:<10} {:<40} {}",
            k.key,
            k.unit,
            k.default,
            k.rule.to_string(),
            k.doc
        );
    }
    let _ = writeln!(
        o,
        "\nPer-joint keys take one number for all joints or a list of one a joint; errors \
         name the entry (controller.k[1]).\nLimits of a run: at most {MAX_SUBSTEPS:e} \
         integration substeps in all and {MAX_SUBSTEPS_PER_PERIOD:e} a period, an \
         in-memory trace of at most {} GiB (raise decimate).",
        MAX_TRACE_BYTES / (1024.0 * 1024.0 * 1024.0)
    );
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A whole tree is checked key by key: the shipped scenarios pass; an unknown key,
    /// a wrong kind and a bad entry of a list of tables are named where they are.
    #[test]
    fn a_tree_is_checked_key_by_key() {
        check_tree(&toml::from_str(crate::scenario::SECTION4).unwrap()).unwrap();
        let three: toml::Table =
            toml::from_str(include_str!("../../../scenarios/three_link.toml")).unwrap();
        check_tree(&three).unwrap();
        let refused = |text: &str| check_tree(&toml::from_str(text).unwrap()).unwrap_err();
        let e = refused("[arm]\nmass2 = 1.0");
        assert_eq!(e.field.as_deref(), Some("arm.mass2"), "{e}");
        assert!(e.message.contains("nearest is `arm.m2`"), "{e}");
        let e = refused("duration = \"60\"");
        assert_eq!(e.field.as_deref(), Some("duration"), "{e}");
        let e = refused("[[arm.links]]\nmass = 1.0\n[[arm.links]]\nmass = -1.0");
        assert_eq!(e.field.as_deref(), Some("arm.links[1].mass"), "{e}");
    }

    #[test]
    fn lookup_strips_indices() {
        assert_eq!(find("arm.links[3].mass").map(|k| k.unit), Some("kg"));
        assert_eq!(find("controller.k[1]").map(|k| k.key), Some("controller.k"));
        assert!(find("controller.kk").is_none());
    }

    /// A table-valued key takes a table, each entry by its rule and named; a table for
    /// another key is still refused (the file check had refused every `arm.locked`).
    #[test]
    fn a_table_valued_key_checks_its_entries() {
        let table = |text: &str| toml::from_str::<toml::Table>(text).unwrap();
        let t = table("a = { panda_joint4 = -1.0, panda_joint5 = 0 }");
        assert!(check_override("arm.locked", &t["a"]).is_ok());
        let bad = table("a = { panda_joint4 = \"x\" }");
        let e = check_override("arm.locked", &bad["a"]).unwrap_err();
        assert!(e.to_string().contains("arm.locked.panda_joint4"), "{e}");
        let far = table("a = { j = 1e7 }");
        let e = check_override("arm.locked", &far["a"]).unwrap_err();
        assert!(e.to_string().contains("arm.locked.j"), "{e}");
        let e = check_override("duration", &t["a"]).unwrap_err();
        assert!(e.to_string().contains("a table given"), "{e}");
        // and a whole file with one
        let file = table("[arm]\nmodel = \"urdf\"\nlocked = { panda_joint4 = -1.0 }\n");
        assert!(check_tree(&file).is_ok());
    }

    #[test]
    fn rules() {
        assert!(!Rule::Positive.allows(0.0));
        assert!(!Rule::Positive.allows(f64::NAN));
        assert!(!Rule::Positive.allows(f64::INFINITY));
        assert!(Rule::NonNegative.allows(0.0));
        assert!(!Rule::Range(0.0, 1.0).allows(1.5));
        assert!(!Rule::Range(0.0, 1.0).allows(f64::NAN));
        assert!(Rule::PositiveAtMost(1.0).allows(1.0));
        assert!(!Rule::PositiveAtMost(1.0).allows(1.0001));
        assert!(!Rule::AtLeast(1).allows(0.0));
        assert!(Rule::Magnitude(1e6).allows(-1e6));
        assert!(!Rule::Magnitude(1e6).allows(-1.1e6));
    }
}
