//! `tsmc._tsmc`: the Python extension module of the `tsmc` package.
//!
//! Conversions only: every call is one of `tsmc-hil`'s library API ([`tsmc_hil::Scenario`],
//! [`tsmc_hil::simulate`], [`tsmc_hil::dynamic`]); arrays leave as numpy arrays that own
//! the Rust buffers (no copy); errors become the exceptions of `tsmc.errors`, with the
//! field. The Python layer (`python/tsmc`) adds the dataclass of a result, pandas and
//! matplotlib conveniences, and the adapters.

use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tsmc_hil::dynamic::StepOutput;
use tsmc_hil::{Error, LinkKind, Precision};

/// A library error as the exception of `tsmc.errors` that matches its kind.
fn raise(py: Python<'_>, e: Error) -> PyErr {
    let class = match (&e, e.io_kind()) {
        (Error::Urdf(_), _) => urdf_class(e.io_kind()),
        (_, Some(std::io::ErrorKind::NotFound)) => "TsmcFileNotFoundError",
        (_, Some(std::io::ErrorKind::PermissionDenied)) => "TsmcPermissionError",
        (_, Some(_)) => "OutputError",
        (e, None) => kind_class(e),
    };
    let made = py
        .import("tsmc.errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1((e.to_string(), e.field())));
    match made {
        Ok(exc) => PyErr::from_value(exc),
        Err(import) => import,
    }
}

/// The exception class of an error that is not about reading or writing a file.
fn kind_class(e: &Error) -> &'static str {
    match e {
        Error::Scenario(_) => "ScenarioError",
        Error::Input { .. } => "InputError",
        Error::Link(_) => "LinkError",
        Error::Firmware(_) => "FirmwareError",
        Error::Output(_) | Error::Io { .. } => "OutputError",
        Error::Urdf(_) => "UrdfError",
        _ => "TsmcError",
    }
}

/// The exception class of a URDF error: its own, for a file that could not be read.
fn urdf_class(io: Option<std::io::ErrorKind>) -> &'static str {
    match io {
        Some(std::io::ErrorKind::NotFound) => "UrdfNotFoundError",
        Some(std::io::ErrorKind::PermissionDenied) => "UrdfPermissionError",
        Some(_) => "UrdfReadError",
        None => "UrdfError",
    }
}

/// A scenario error as the exception of `tsmc.errors`.
fn raise_scenario(py: Python<'_>, e: tsmc_hil::ScenarioError) -> PyErr {
    raise(py, Error::Scenario(e))
}

/// A validated scenario (the Python class `tsmc.Scenario` wraps it).
#[pyclass(module = "tsmc._tsmc", frozen)]
#[derive(Clone)]
struct Scenario(tsmc_hil::Scenario);

#[pymethods]
impl Scenario {
    /// The shipped Section 4 scenario.
    #[staticmethod]
    fn section4() -> Scenario {
        Scenario(tsmc_hil::Scenario::section4())
    }

    /// Reads a TOML file.
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Scenario> {
        tsmc_hil::Scenario::load(Some(&path), &[])
            .map(Scenario)
            .map_err(|e| raise_scenario(py, e))
    }

    /// Parses TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Scenario> {
        tsmc_hil::Scenario::parse(text, &[])
            .map(Scenario)
            .map_err(|e| raise_scenario(py, e))
    }

    /// Parses JSON text of the same tree.
    #[staticmethod]
    #[pyo3(signature = (text, overrides = Vec::new()))]
    fn from_json(py: Python<'_>, text: &str, overrides: Vec<String>) -> PyResult<Scenario> {
        tsmc_hil::Scenario::from_json(text, &overrides)
            .map(Scenario)
            .map_err(|e| raise_scenario(py, e))
    }

    /// The scenario as TOML text.
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        self.0.to_toml().map_err(|e| raise_scenario(py, e))
    }

    /// The scenario as JSON text.
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        self.0.to_json().map_err(|e| raise_scenario(py, e))
    }

    /// A copy with `key=value` overrides applied (the CLI's `--set`, TOML values).
    fn with_overrides(&self, py: Python<'_>, overrides: Vec<String>) -> PyResult<Scenario> {
        self.0
            .with(&overrides)
            .map(Scenario)
            .map_err(|e| raise_scenario(py, e))
    }

    /// A copy with `(key, JSON value)` pairs set.
    fn with_json_values(
        &self,
        py: Python<'_>,
        values: Vec<(String, String)>,
    ) -> PyResult<Scenario> {
        let parsed = values
            .into_iter()
            .map(|(k, v)| {
                serde_json::from_str(&v)
                    .map(|v| (k.clone(), v))
                    .map_err(|e| tsmc_hil::ScenarioError::field(&k, format!("{v}: {e}")))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| raise_scenario(py, e))?;
        self.0
            .with_values(&parsed)
            .map(Scenario)
            .map_err(|e| raise_scenario(py, e))
    }

    /// Joints of the arm.
    #[getter]
    fn joints(&self) -> usize {
        self.0.arm.joints()
    }

    /// Parameters of the controller's model.
    #[getter]
    fn parameters(&self) -> usize {
        self.0.arm.parameters()
    }

    /// The name.
    #[getter]
    fn name(&self) -> String {
        self.0.name.clone()
    }

    fn __eq__(&self, other: &Scenario) -> bool {
        self.0 == other.0
    }
}

/// Runs `scenario` through `link` (`"ideal"` or `"emulated"`), without the GIL;
/// returns the trace columns as numpy arrays and `summary.json` as text.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, scenario: &Scenario, link: &str) -> PyResult<Bound<'py, PyDict>> {
    let kind: LinkKind = link.parse().map_err(|e| raise(py, e))?;
    let s = scenario.0.clone();
    let run = py
        .detach(move || tsmc_hil::simulate(&s, kind))
        .map_err(|e| raise(py, e))?;
    let summary = serde_json::to_string(&run.summary)
        .map_err(|e| raise(py, Error::Output(format!("summary: {e}"))))?;
    let tr = run.trace();
    let (n, j, q) = (tr.rows, tr.joints, tr.parameters);
    let d = PyDict::new(py);
    let by_joint = |v: Vec<f64>| v.into_pyarray(py).reshape([n, j]);
    d.set_item("t", tr.t.into_pyarray(py))?;
    d.set_item("q", by_joint(tr.q)?)?;
    d.set_item("qd", by_joint(tr.qd)?)?;
    d.set_item("q_des", by_joint(tr.q_des)?)?;
    d.set_item("qd_des", by_joint(tr.qd_des)?)?;
    d.set_item("e", by_joint(tr.e)?)?;
    d.set_item("tau", by_joint(tr.tau)?)?;
    d.set_item("s", by_joint(tr.s)?)?;
    d.set_item("e_f", tr.e_f.into_pyarray(py))?;
    d.set_item("a_hat", tr.a_hat.into_pyarray(py).reshape([n, q])?)?;
    d.set_item("summary_json", summary)?;
    Ok(d)
}

/// A vector argument as the caller gave it: a list, a tuple or a numpy array of numbers
/// of any float or integer dtype, strided views included (`X[:, k]`, as
/// `control.input_output_response` passes them). A contiguous `float64` array is read in
/// place; anything else is converted (numpy's cast) or copied once. What is not a 1-D
/// array of numbers is kept as the reason, and refused by [`slice`] as an `InputError`
/// naming the argument.
struct Vector<'py>(Result<Values<'py>, String>);

/// The numbers of a [`Vector`].
enum Values<'py> {
    /// A contiguous `float64` array, read in place.
    InPlace(PyArrayLike1<'py, f64, AllowTypeChange>),
    /// A strided view, copied.
    Copied(Vec<f64>),
}

impl<'a, 'py> FromPyObject<'a, 'py> for Vector<'py> {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Vector(
            match obj.extract::<PyArrayLike1<'py, f64, AllowTypeChange>>() {
                Ok(a) if a.as_slice().is_ok() => Ok(Values::InPlace(a)),
                Ok(a) => Ok(Values::Copied(a.as_array().to_vec())),
                Err(_) => Err(describe(&obj)),
            },
        ))
    }
}

/// What a refused vector argument was, for its error: its type, and a numpy array's
/// shape and dtype.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let kind = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match (obj.getattr("shape"), obj.getattr("dtype")) {
        (Ok(shape), Ok(dtype)) => format!("a {kind} of shape {shape} and dtype {dtype}"),
        _ => format!("a {kind}"),
    }
}

/// The numbers of argument `name`, or an `InputError` naming it.
fn slice<'a>(name: &str, x: &'a Vector<'_>) -> PyResult<&'a [f64]> {
    match &x.0 {
        // (contiguous: checked when it was taken, and a read-only borrow keeps it so)
        Ok(Values::InPlace(a)) => a
            .as_slice()
            .map_err(|_| not_a_vector(name, "a non-contiguous array")),
        Ok(Values::Copied(v)) => Ok(v),
        Err(what) => Err(not_a_vector(name, what)),
    }
}

/// `InputError` for argument `name`, which was `what`.
fn not_a_vector(name: &str, what: &str) -> PyErr {
    Python::attach(|py| {
        raise(
            py,
            Error::Input {
                field: name.to_owned(),
                message: format!(
                    "`{name}`: expected a 1-D array of numbers (a list, tuple or numpy array), \
                     got {what}"
                ),
            },
        )
    })
}

/// The parts of one controller step (`tsmc_core::Output`): each array is made when it
/// is read, so that taking `ctl.last` costs one small object, not nine arrays.
#[pyclass(module = "tsmc._tsmc", name = "StepOutput", frozen)]
struct PyStepOutput(StepOutput);

#[pymethods]
impl PyStepOutput {
    /// The torque to apply, `T` of (5) (N m).
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.torque)
    }
    /// `T̂ = Y Â`, the equivalent (model) torque.
    #[getter]
    fn equivalent<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.equivalent)
    }
    /// `−K S^r`.
    #[getter]
    fn sliding<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.sliding)
    }
    /// `−P sgn(S)` (or `−P sat(S/φ)`).
    #[getter]
    fn switching<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.switching)
    }
    /// The tracking error `E = Θ − Θd`.
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.error)
    }
    /// The sliding variable `S`.
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.s)
    }
    /// The reference acceleration `Θ̈r` (after the guard).
    #[getter]
    fn qdd_r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.qdd_r)
    }
    /// The filtered prediction error `e_f`.
    #[getter]
    fn e_f(&self) -> f64 {
        self.0.e_f
    }
    /// The filtered power `y`.
    #[getter]
    fn y(&self) -> f64 {
        self.0.y
    }
    /// The step's flags: `first`, `guarded`, `saturated`, `projected`.
    #[getter]
    fn flags<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = PyDict::new(py);
        let o = &self.0.flags;
        f.set_item("first", o.first)?;
        f.set_item("guarded", o.guarded)?;
        f.set_item("saturated", o.saturated)?;
        f.set_item("projected", o.projected)?;
        Ok(f)
    }
    fn __repr__(&self) -> String {
        format!(
            "StepOutput(torque={:?}, e_f={:e}, flags={:?})",
            self.0.torque, self.0.e_f, self.0.flags
        )
    }
}

/// The scenario's controller, stepped from Python.
#[pyclass(module = "tsmc._tsmc")]
struct Controller {
    inner: tsmc_hil::dynamic::Controller,
    last: Option<StepOutput>,
}

#[pymethods]
impl Controller {
    #[new]
    fn new(py: Python<'_>, scenario: &Scenario) -> PyResult<Controller> {
        Ok(Controller {
            inner: tsmc_hil::dynamic::Controller::new(&scenario.0).map_err(|e| raise(py, e))?,
            last: None,
        })
    }

    /// One step on the measurement at session time `t`, `dt` after the previous one,
    /// against the scenario's reference; the torque.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
        t: f64,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let out = self
            .inner
            .step(slice("q", &q)?, slice("qd", &qd)?, t, dt)
            .map_err(|e| raise(py, e))?;
        let torque = PyArray1::from_slice(py, &out.torque);
        self.last = Some(out);
        Ok(torque)
    }

    /// One step with the reference given; the torque.
    #[allow(clippy::too_many_arguments)] // the step's five vectors, `dt` and the token
    fn step_ref<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
        q_des: Vector<'py>,
        qd_des: Vector<'py>,
        qdd_des: Vector<'py>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let out = self
            .inner
            .step_ref(
                slice("q", &q)?,
                slice("qd", &qd)?,
                slice("q_des", &q_des)?,
                slice("qd_des", &qd_des)?,
                slice("qdd_des", &qdd_des)?,
                dt,
            )
            .map_err(|e| raise(py, e))?;
        let torque = PyArray1::from_slice(py, &out.torque);
        self.last = Some(out);
        Ok(torque)
    }

    /// The parts of the last step that succeeded (None before the first).
    #[getter]
    fn last(&self) -> Option<PyStepOutput> {
        self.last.clone().map(PyStepOutput)
    }

    /// `Θd`, `Θ̇d`, `Θ̈d` of the scenario's reference at `t`.
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
        Ok(self
            .inner
            .reference(t)
            .map_err(|e| raise(py, e))?
            .into_iter()
            .map(|v| v.into_pyarray(py))
            .collect())
    }

    /// The estimates `Â`.
    #[getter]
    fn a_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.a_hat().into_pyarray(py)
    }

    /// Back to `Â(0)` with the filters empty.
    fn reset(&mut self) {
        self.inner.reset();
        self.last = None;
    }

    /// The model's torque regressor `Y(q, qd, qd_r, qdd_r)`, joints × parameters.
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
        qd_r: Vector<'py>,
        qdd_r: Vector<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let y = self
            .inner
            .regressor(
                slice("q", &q)?,
                slice("qd", &qd)?,
                slice("qd_r", &qd_r)?,
                slice("qdd_r", &qdd_r)?,
            )
            .map_err(|e| raise(py, e))?;
        let (rows, cols) = y.shape();
        // nalgebra is column-major: its buffer is the transpose in C order
        let t = y.transpose();
        t.as_slice().to_vec().into_pyarray(py).reshape([rows, cols])
    }

    /// Joints.
    #[getter]
    fn joints(&self) -> usize {
        self.inner.joints()
    }

    /// Parameters.
    #[getter]
    fn parameters(&self) -> usize {
        self.inner.parameters()
    }

    /// `"f32"` or `"f64"`.
    #[getter]
    fn precision(&self) -> &'static str {
        match self.inner.precision() {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The scenario's simulated arm, stepped from Python.
#[pyclass(module = "tsmc._tsmc")]
struct Plant(tsmc_hil::dynamic::Plant);

/// A `DMatrix` as a C-ordered numpy array.
fn matrix<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let (rows, cols) = m.shape();
    m.transpose()
        .as_slice()
        .to_vec()
        .into_pyarray(py)
        .reshape([rows, cols])
}

#[pymethods]
impl Plant {
    #[new]
    fn new(py: Python<'_>, scenario: &Scenario) -> PyResult<Plant> {
        tsmc_hil::dynamic::Plant::new(&scenario.0)
            .map(Plant)
            .map_err(|e| raise(py, e))
    }

    /// Applies `tau` for `dt` seconds.
    fn step(&mut self, py: Python<'_>, tau: Vector<'_>, dt: f64) -> PyResult<()> {
        self.0
            .step(slice("tau", &tau)?, dt)
            .map_err(|e| raise(py, e))
    }

    /// Sets the torque held from now on.
    fn apply(&mut self, py: Python<'_>, tau: Vector<'_>) -> PyResult<()> {
        self.0.apply(slice("tau", &tau)?).map_err(|e| raise(py, e))
    }

    /// Integrates to time `t` (at most 1 s ahead) under the held torque.
    fn advance_to(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        self.0.advance_to(t).map_err(|e| raise(py, e))
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.0.time()
    }

    /// The true `(q, qd)`.
    #[getter]
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let [q, qd] = self.0.state();
        (q.into_pyarray(py), qd.into_pyarray(py))
    }

    /// A measurement `(q, qd)` through the scenario's sensor.
    fn measure<'py>(
        &mut self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let [q, qd] = self.0.measure();
        (q.into_pyarray(py), qd.into_pyarray(py))
    }

    /// The torque being applied.
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.torque().into_pyarray(py)
    }

    /// Total mechanical energy (J).
    #[getter]
    fn energy(&self) -> f64 {
        self.0.energy()
    }

    /// `M(q)`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let q = slice("q", &q)?;
        let zeros = vec![0.0; q.len()];
        let t = self.0.terms(q, &zeros).map_err(|e| raise(py, e))?;
        matrix(py, &t.mass_matrix)
    }

    /// `C(q, qd)`.
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let t = self
            .0
            .terms(slice("q", &q)?, slice("qd", &qd)?)
            .map_err(|e| raise(py, e))?;
        matrix(py, &t.coriolis)
    }

    /// `G(q)`.
    fn gravity<'py>(&self, py: Python<'py>, q: Vector<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = slice("q", &q)?;
        let zeros = vec![0.0; q.len()];
        let t = self.0.terms(q, &zeros).map_err(|e| raise(py, e))?;
        Ok(t.gravity.into_pyarray(py))
    }

    /// The modelled viscous friction `F(qd)`.
    fn friction<'py>(
        &self,
        py: Python<'py>,
        qd: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let qd = slice("qd", &qd)?;
        let zeros = vec![0.0; qd.len()];
        let t = self.0.terms(&zeros, qd).map_err(|e| raise(py, e))?;
        Ok(t.friction.into_pyarray(py))
    }

    /// The true parameter vector `A` of the controller's model.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.parameters().into_pyarray(py)
    }

    /// Joints.
    #[getter]
    fn joints(&self) -> usize {
        self.0.joints()
    }
}

/// A study (grid or Monte-Carlo) of a scenario: the runs are a pure function of it and
/// their index (the Python class `tsmc.study.Study` wraps it).
#[pyclass(module = "tsmc._tsmc", frozen)]
struct Study(tsmc_hil::study::Study);

#[pymethods]
impl Study {
    /// A grid: `axes` as `(key, values)` pairs, first axis slowest.
    #[staticmethod]
    fn grid(
        py: Python<'_>,
        scenario: &Scenario,
        axes: Vec<(String, Vec<f64>)>,
        link: &str,
    ) -> PyResult<Study> {
        let kind: LinkKind = link.parse().map_err(|e| raise(py, e))?;
        let axes = axes
            .into_iter()
            .map(|(key, values)| tsmc_hil::study::sweep::Axis { key, values })
            .collect();
        tsmc_hil::study::Study::grid(&scenario.0, axes, kind)
            .map(Study)
            .map_err(|e| raise(py, e))
    }

    /// A Monte-Carlo sample: `sample` as `KEY=DIST` strings.
    #[staticmethod]
    fn monte_carlo(
        py: Python<'_>,
        scenario: &Scenario,
        sample: Vec<String>,
        runs: usize,
        seed: u64,
        link: &str,
    ) -> PyResult<Study> {
        let kind: LinkKind = link.parse().map_err(|e| raise(py, e))?;
        tsmc_hil::study::Study::monte_carlo(&scenario.0, &sample, runs, seed, kind)
            .map(Study)
            .map_err(|e| raise(py, e))
    }

    /// Reads a study file.
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Study> {
        tsmc_hil::study::Study::load(&path)
            .map(Study)
            .map_err(|e| raise(py, e))
    }

    /// From its JSON (what `to_json` gives).
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Study> {
        let study: tsmc_hil::study::Study = serde_json::from_str(text).map_err(|e| {
            raise(
                py,
                Error::Input {
                    field: "study".into(),
                    message: e.to_string(),
                },
            )
        })?;
        // checked as every other way of making one is: a study is never taken on trust
        study.check().map_err(|e| raise(py, e))?;
        Ok(Study(study))
    }

    /// As JSON: what travels to the workers.
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        serde_json::to_string(&self.0).map_err(|e| raise(py, Error::Output(format!("study: {e}"))))
    }

    /// Runs.
    #[getter]
    fn runs(&self) -> usize {
        self.0.runs()
    }

    /// The varied keys.
    #[getter]
    fn keys(&self) -> Vec<String> {
        self.0.design.keys()
    }

    /// Runs the study into the folder `out` as `tsmc-hil sweep` does (the same
    /// files, bytes and exit status: `tsmc_hil::command::sweep`): durable, resumable,
    /// sharded (`shard` as `"K/N"`), once a law of `laws` (names) or with the study's
    /// own. Returns the report and the exit status; the GIL is released meanwhile.
    #[pyo3(signature = (out, laws, shard, resume, cell_limit, plots))]
    #[allow(clippy::too_many_arguments)]
    fn sweep_into(
        &self,
        py: Python<'_>,
        out: std::path::PathBuf,
        laws: Vec<String>,
        shard: Option<String>,
        resume: bool,
        cell_limit: Option<f64>,
        plots: bool,
    ) -> PyResult<(String, u8)> {
        let laws = laws
            .iter()
            .map(|l| l.parse::<tsmc_hil::Law>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| raise(py, e))?;
        let shard = shard
            .as_deref()
            .map(tsmc_hil::study::sweep::Shard::parse)
            .transpose()
            .map_err(|e| raise_scenario(py, e))?;
        let limit = tsmc_hil::study::sweep::cell_limit(cell_limit, "cell_limit")
            .map_err(|e| raise_scenario(py, e))?;
        let plan = tsmc_hil::command::SweepPlan {
            study: self.0.clone(),
            laws,
            how: tsmc_hil::study::Durable {
                shard,
                resume,
                limit,
            },
            plots,
        };
        let done = py
            .detach(|| tsmc_hil::command::sweep(&plan, &out, &tsmc_hil::NoProgress))
            .map_err(|e| raise(py, e))?;
        Ok((done.text, done.exit))
    }

    /// The values of run `index`.
    fn point(&self, py: Python<'_>, index: usize) -> PyResult<Vec<f64>> {
        if index >= self.0.runs() {
            return Err(raise(
                py,
                Error::Input {
                    field: "index".into(),
                    message: format!("{index} given, the study has {} runs", self.0.runs()),
                },
            ));
        }
        Ok(self.0.design.point(index))
    }

    /// The columns of the rows (those of `sweep.csv`).
    fn header(&self) -> Vec<String> {
        self.0.header()
    }

    /// The runs `indices`, made here without the GIL (one after another, or on every
    /// core with `parallel`); each as the fields of a `sweep.csv` row.
    fn rows(
        &self,
        py: Python<'_>,
        indices: Vec<usize>,
        parallel: bool,
    ) -> PyResult<Vec<Vec<String>>> {
        let runs = self.0.runs();
        if let Some(bad) = indices.iter().find(|&&i| i >= runs) {
            return Err(raise(
                py,
                Error::Input {
                    field: "indices".into(),
                    message: format!("{bad} given, the study has {runs} runs"),
                },
            ));
        }
        let study = &self.0;
        Ok(py.detach(|| {
            let one = |i: &usize| study.record(&study.row(*i));
            if parallel {
                use rayon::prelude::*;
                indices.par_iter().map(one).collect()
            } else {
                indices.iter().map(one).collect()
            }
        }))
    }
}

/// Every scenario key: `(key, unit, default, rule, doc)`.
#[pyfunction]
fn keys() -> Vec<(String, String, String, String, String)> {
    tsmc_hil::scenario::keys::KEYS
        .iter()
        .map(|k| {
            (
                k.key.to_owned(),
                k.unit.to_owned(),
                k.default.to_owned(),
                k.rule.to_string(),
                k.doc.to_owned(),
            )
        })
        .collect()
}

/// A URDF arm's model: the controller's regressors and the plant's dynamics.
#[pyclass(module = "tsmc._tsmc", frozen)]
struct Model(tsmc_hil::dynamic::Model);

#[pymethods]
impl Model {
    #[staticmethod]
    #[pyo3(signature = (path, joints=None, locked=None, friction=false, gravity=[0.0, 0.0, -9.81]))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        joints: Option<Vec<String>>,
        locked: Option<std::collections::BTreeMap<String, f64>>,
        friction: bool,
        gravity: [f64; 3],
    ) -> PyResult<Model> {
        tsmc_hil::dynamic::Model::from_urdf(
            &path,
            joints.as_deref(),
            &locked.unwrap_or_default(),
            friction,
            gravity,
        )
        .map(Model)
        .map_err(|e| raise(py, e))
    }

    #[getter]
    fn n(&self) -> usize {
        self.0.joints()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.0.chain().joint_names.clone()
    }

    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.0.parameter_names()
    }

    fn parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.parameters().into_pyarray(py)
    }

    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
        qd_r: Vector<'py>,
        qdd_r: Vector<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let (q, qd, qd_r, qdd_r) = (
            slice("q", &q)?,
            slice("qd", &qd)?,
            slice("qd_r", &qd_r)?,
            slice("qdd_r", &qdd_r)?,
        );
        let y = self
            .0
            .regressor([q, qd, qd_r, qdd_r])
            .map_err(|e| raise(py, e))?;
        matrix(py, &y)
    }

    fn energy_regressor<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.0
            .energy_regressor(slice("q", &q)?, slice("qd", &qd)?)
            .map(|h| h.into_pyarray(py))
            .map_err(|e| raise(py, e))
    }

    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let m = self
            .0
            .mass_matrix(slice("q", &q)?)
            .map_err(|e| raise(py, e))?;
        matrix(py, &m)
    }

    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let c = self
            .0
            .coriolis(slice("q", &q)?, slice("qd", &qd)?)
            .map_err(|e| raise(py, e))?;
        matrix(py, &c)
    }

    fn gravity<'py>(&self, py: Python<'py>, q: Vector<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.0
            .gravity(slice("q", &q)?)
            .map(|g| g.into_pyarray(py))
            .map_err(|e| raise(py, e))
    }

    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Vector<'py>,
        qd: Vector<'py>,
        tau: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.0
            .forward_dynamics(slice("q", &q)?, slice("qd", &qd)?, slice("tau", &tau)?)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| raise(py, e))
    }

    /// `(independent names, dependent names, beta, base values, combinations, without effect)`.
    #[allow(clippy::type_complexity)]
    fn base_parameters<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Vec<String>,
        Vec<String>,
        Bound<'py, numpy::PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Vec<String>,
        Vec<String>,
    )> {
        let b = self.0.base_parameters();
        let name = |k: &usize| b.names[*k].clone();
        Ok((
            b.independent.iter().map(name).collect(),
            b.dependent.iter().map(name).collect(),
            matrix(py, &b.beta)?,
            b.values(&self.0.parameters()).into_pyarray(py),
            b.combinations(),
            b.without_effect().iter().map(|s| s.to_string()).collect(),
        ))
    }
}

/// The extension module.
#[pymodule]
fn _tsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_class::<Controller>()?;
    m.add_class::<PyStepOutput>()?;
    m.add_class::<Plant>()?;
    m.add_class::<Study>()?;
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(keys, m)?)?;
    m.add("SECTION4_TOML", tsmc_hil::scenario::SECTION4)?;
    // where the steady-state metrics (RMS, near-zero share) start (s): one number, the
    // library's
    m.add("STEADY_FROM", tsmc_hil::run::metrics::STEADY_FROM)?;
    Ok(())
}
