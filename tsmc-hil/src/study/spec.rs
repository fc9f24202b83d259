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
use super::sweep::{cell, header, record, write_keyed_rows, Axis, SweepRow};
use crate::run::LinkKind;
use crate::scenario::{Scenario, ScenarioError};
use crate::Error;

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
        crate::run::Target::of(link)?;
        // every varied key is a key of the scenario (a typo would fail every run)
        for key in design.keys() {
            if crate::scenario::keys::find(&key).is_none() {
                return Err(ScenarioError::field(
                    &key,
                    "not a scenario key (tsmc-hil keys lists them)",
                )
                .into());
            }
        }
        // every value of a grid's axes is one the key's rule accepts (a bad one would
        // only fail its runs): refused before any run, naming the key and the entry
        if let Some(axes) = design.axes() {
            for a in axes {
                for (i, v) in a.values.iter().enumerate() {
                    let mut o = overrides.clone();
                    o.push(super::sweep::setting(&a.key, *v));
                    if let Err(e) = scenario.with(&o) {
                        return Err(ScenarioError::field(
                            &a.key,
                            format!("the axis's value {i} is refused: {}", e.message),
                        )
                        .into());
                    }
                }
            }
        }
        Ok(Study {
            scenario: scenario.to_toml()?,
            overrides,
            joints: scenario.arm.joints(),
            design,
            link,
        })
    }

    /// Reads a study file (see the module's documentation).
    pub fn load(path: &Path) -> Result<Study, Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::new(format!("{}: {e}", path.display())))?;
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

    /// A row as the fields of `sweep.csv`.
    pub fn record(&self, row: &SweepRow) -> Vec<String> {
        record(self.design.keys().len(), self.joints, row)
    }

    /// Rows (in index order) as the text of `sweep.csv`: the same bytes as the CLI's.
    pub fn csv(&self, rows: &[SweepRow], path: &Path) -> Result<(), Error> {
        write_keyed_rows(path, &self.design.keys(), self.joints, rows)
    }
}
