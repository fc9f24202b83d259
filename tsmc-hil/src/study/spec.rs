//! A study as one value: the scenario (as TOML text), the overrides, the design and the
//! link. Any run of it is a pure function of the study and the run's index, so the
//! value travels (as JSON) to a shard, a Dask or Ray worker, and gives the same row of
//! `sweep.csv` there.
//!
//! A study file (TOML):
//!
//! ```toml
//! scenario = "section4.toml"    # beside the study file; absent: the shipped Section 4
//! link = "ideal"                # or "uart"
//! set = ["duration = 10"]       # overrides, as --set
//!
//! [[vary]]                      # a grid: one table an axis, first axis slowest ...
//! key = "controller.rho"
//! values = [0.05, 0.1, 0.2]
//!
//! [monte_carlo]                 # ... or a Monte-Carlo sample (not both)
//! runs = 1000
//! seed = 1
//! sample = ["arm.m2=relative:±20%", "plant.coulomb=uniform:0:0.2"]
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::design::Design;
use super::sweep::{cell, header, record, write_keyed_rows, Axis, Shard, SweepOutcome, SweepRow};
use crate::run::LinkKind;
use crate::scenario::{Scenario, ScenarioError};
use crate::Error;

/// How a study is run into its file: which share, whether it finishes an interrupted
/// run, and each run's wall-clock limit.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Durable {
    /// Only the runs with index mod N = K (`sweep.part-K-of-N.csv`).
    pub shard: Option<Shard>,
    /// Keep the rows already in the file and run the rest.
    pub resume: bool,
    /// A run past this wall time is recorded `timed_out`.
    pub limit: Option<std::time::Duration>,
}

/// A study: what to run and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The scenario, as TOML text.
    pub scenario: String,
    /// Overrides applied to it before each run's values (`key=value`).
    pub overrides: Vec<String>,
    /// The runs.
    pub design: Design,
    /// The link of every run.
    pub link: LinkKind,
    /// Joints of the arm (columns a joint in the rows).
    pub joints: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    scenario: Option<String>,
    #[serde(default)]
    link: Option<String>,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    vary: Vec<Axis>,
    monte_carlo: Option<MonteCarloTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MonteCarloTable {
    runs: usize,
    #[serde(default = "one")]
    seed: u64,
    sample: Vec<String>,
}

fn one() -> u64 {
    1
}

impl Study {
    /// A grid over `axes` of `scenario` (validated with its overrides).
    pub fn grid(scenario: &Scenario, axes: Vec<Axis>, link: LinkKind) -> Result<Study, Error> {
        if axes.is_empty() || axes.iter().any(|a| a.values.is_empty()) {
            return Err(
                ScenarioError::field("vary", "a grid needs at least one axis with values").into(),
            );
        }
        let runs: usize = axes.iter().map(|a| a.values.len()).product();
        if runs > super::sweep::MAX_RUNS {
            return Err(ScenarioError::field(
                "vary",
                format!("{runs} runs, at most {} supported", super::sweep::MAX_RUNS),
            )
            .into());
        }
        Design::check_axes(&axes)?;
        Self::make(scenario, Vec::new(), Design::grid(axes), link)
    }

    /// A Monte-Carlo sample of `runs` runs of `scenario` over `specs` (`KEY=DIST`).
    pub fn monte_carlo(
        scenario: &Scenario,
        specs: &[String],
        runs: usize,
        seed: u64,
        link: LinkKind,
    ) -> Result<Study, Error> {
        let design = Design::monte_carlo(specs, runs, seed, &scenario.to_table()?)?;
        Self::make(scenario, Vec::new(), design, link)
    }

    fn make(
        scenario: &Scenario,
        overrides: Vec<String>,
        design: Design,
        link: LinkKind,
    ) -> Result<Study, Error> {
        let study = Study {
            scenario: scenario.to_toml()?,
            overrides,
            joints: scenario.arm.joints(),
            design,
            link,
        };
        study.check()?;
        Ok(study)
    }

    /// The study with `overrides` applied after its own (the CLI's flags after a study
    /// file's `set`, a law imposed on every run), checked as a new study is.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Study, Error> {
        let mut o = self.overrides.clone();
        o.extend(overrides.iter().cloned());
        let scenario = Scenario::parse(&self.scenario, &o)?;
        let study = Study {
            scenario: self.scenario.clone(),
            overrides: o,
            joints: scenario.arm.joints(),
            design: self.design.clone(),
            link: self.link,
        };
        study.check()?;
        Ok(study)
    }

    /// The scenario every run starts from (the study's overrides applied).
    pub fn base(&self) -> Result<Scenario, Error> {
        Ok(Scenario::parse(&self.scenario, &self.overrides)?)
    }

    /// The rules of a study: a link the runs can use, every varied key a key of the
    /// scenario (a typo would fail every run), every value of a grid's axes one the
    /// key's rule accepts (a bad one would only fail its runs) — refused before any
    /// run, naming the key and the entry. Every constructor applies them; a study read
    /// back from JSON (a worker's copy) is checked with this.
    pub fn check(&self) -> Result<(), Error> {
        crate::run::Target::of(self.link)?;
        let scenario = self.base()?;
        for key in self.design.keys() {
            if crate::scenario::keys::find(&key).is_none() {
                return Err(ScenarioError::field(
                    &key,
                    "not a scenario key (tsmc-hil keys lists them)",
                )
                .into());
            }
        }
        if let Some(axes) = self.design.axes() {
            for a in axes {
                for (i, v) in a.values.iter().enumerate() {
                    if let Err(e) = scenario.with(&[super::sweep::setting(&a.key, *v)]) {
                        return Err(ScenarioError::field(
                            &a.key,
                            format!("the axis's value {i} is refused: {}", e.message),
                        )
                        .into());
                    }
                }
            }
        }
        Ok(())
    }

    /// Reads a study file (see the module's documentation).
    pub fn load(path: &Path) -> Result<Study, Error> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ScenarioError::unreadable(path, &e))?;
        let f: StudyFile = toml::from_str(&text)
            .map_err(|e| ScenarioError::new(format!("study {}: {e}", path.display())))?;
        let scenario = match &f.scenario {
            None => Scenario::section4(),
            Some(p) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(p);
                Scenario::load(Some(&p), &[])?
            }
        };
        let scenario = scenario.with(&f.set)?;
        let link: LinkKind = f.link.as_deref().unwrap_or("ideal").parse()?;
        match (f.vary.is_empty(), f.monte_carlo) {
            (false, None) => Self::grid(&scenario, f.vary, link),
            (true, Some(m)) => Self::monte_carlo(&scenario, &m.sample, m.runs, m.seed, link),
            (false, Some(_)) => Err(ScenarioError::new(
                "a study is a grid ([[vary]]) or a Monte-Carlo sample ([monte_carlo]), not both",
            )
            .into()),
            (true, None) => Err(ScenarioError::new(
                "a study needs [[vary]] axes or a [monte_carlo] table",
            )
            .into()),
        }
    }

    /// Runs.
    pub fn runs(&self) -> usize {
        self.design.runs()
    }

    /// The columns of its rows (those of `sweep.csv`).
    pub fn header(&self) -> Vec<String> {
        header(&self.design.keys(), self.joints)
    }

    /// Run `index` (`< runs()`), made here: never panics, a failed run is a row with its
    /// status and reason.
    pub fn row(&self, index: usize) -> SweepRow {
        cell(
            &self.scenario,
            &self.overrides,
            &self.design,
            self.link,
            index,
            self.design.point(index),
            None,
        )
    }

    /// Runs the study (its share `how.shard`, if any) into `csv` durably, in parallel
    /// on all cores: each row appended and flushed as its run finishes, a sidecar
    /// `<csv stem>.json` saying which study it is and whether it is `running`,
    /// `complete` or `interrupted`; an interrupt keeps every finished row;
    /// `how.resume` keeps the rows already in `csv` (the sidecar must name the same
    /// study) and runs only the missing ones. When complete, the file is in index
    /// order: the same bytes as an uninterrupted run. `on_row` sees each new row as it
    /// finishes.
    pub fn run_into(
        &self,
        csv: &Path,
        how: &Durable,
        progress: &dyn crate::run::Progress,
        on_row: &(dyn Fn(&SweepRow) + Sync),
    ) -> Result<SweepOutcome, Error> {
        super::sweep::sweep_to(
            csv,
            &self.scenario,
            &self.overrides,
            &self.design,
            self.link,
            how,
            progress,
            on_row,
        )
    }

    /// A row as the fields of `sweep.csv`.
    pub fn record(&self, row: &SweepRow) -> Vec<String> {
        record(self.design.keys().len(), self.joints, row)
    }

    /// Rows (in index order) as the text of `sweep.csv`: the same bytes as the CLI's.
    pub fn csv(&self, rows: &[SweepRow], path: &Path) -> Result<(), Error> {
        write_keyed_rows(path, &self.design.keys(), self.joints, rows)
    }
}
