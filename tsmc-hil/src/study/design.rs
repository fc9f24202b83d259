//! What a study runs: a grid of values (`--vary`) or a Monte-Carlo sample (`--sample`),
//! each run's values a pure function of the design and the run's index, so that any
//! subset of the runs can be made anywhere (a shard, a Dask task) and made again
//! identically.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::sweep::{grid, Axis, MAX_RUNS};
use crate::scenario::ScenarioError;

/// A sampling distribution of one scenario key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Dist {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal with mean `mean` and standard deviation `std`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
    },
    /// Uniform within `±percent %` of the scenario's own value at the key (a number).
    Relative {
        /// Half-width, in percent of the value (0 < percent < 100).
        percent: f64,
    },
}

impl Dist {
    /// Parses `uniform:a:b`, `normal:μ:σ` or `relative:±20%` (also `relative:20%`,
    /// `relative:+-20%`), naming `key` in an error.
    pub fn parse(key: &str, spec: &str) -> Result<Dist, ScenarioError> {
        let bad = |why: &str| {
            ScenarioError::field(
                key,
                format!(
                    "--sample `{key}={spec}`: {why} (expected uniform:a:b, normal:mean:std or relative:±P%)"
                ),
            )
        };
        let num = |s: &str| -> Result<f64, ScenarioError> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(&format!("`{s}` is not a finite number")))
        };
        let parts: Vec<&str> = spec.split(':').collect();
        match parts.as_slice() {
            ["uniform", a, b] => {
                let (low, high) = (num(a)?, num(b)?);
                if low > high {
                    return Err(bad("low > high"));
                }
                Ok(Dist::Uniform { low, high })
            }
            ["normal", m, s] => {
                let (mean, std) = (num(m)?, num(s)?);
                if std < 0.0 {
                    return Err(bad("std < 0"));
                }
                Ok(Dist::Normal { mean, std })
            }
            ["relative", p] => {
                let p = p.trim();
                let p = p
                    .strip_prefix('±')
                    .or_else(|| p.strip_prefix("+-"))
                    .unwrap_or(p);
                let p = p
                    .strip_suffix('%')
                    .ok_or_else(|| bad("the width ends in %"))?;
                let percent = num(p)?;
                if !(percent > 0.0 && percent < 100.0) {
                    return Err(bad("the width must be > 0 % and < 100 %"));
                }
                Ok(Dist::Relative { percent })
            }
            _ => Err(bad("unknown distribution")),
        }
    }

    /// One draw, `base` being the scenario's value at the key (for `relative`).
    fn draw(&self, rng: &mut ChaCha8Rng, base: f64) -> f64 {
        match *self {
            Dist::Uniform { low, high } => low + (high - low) * rng.random::<f64>(),
            // `std` validated ≥ 0 and finite: the constructor cannot fail; a NaN draw
            // (never made) would be refused by the scenario's validation, naming the key
            Dist::Normal { mean, std } => {
                Normal::new(mean, std).map_or(f64::NAN, |d| d.sample(rng))
            }
            Dist::Relative { percent } => {
                base * (1.0 + percent / 100.0 * (2.0 * rng.random::<f64>() - 1.0))
            }
        }
    }
}

/// One sampled key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sampled {
    /// The scenario key (a number in the scenario).
    pub key: String,
    /// Its distribution.
    pub dist: Dist,
    /// The scenario's own value at the key (the base of `relative`).
    pub base: f64,
}

/// The runs of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "design", rename_all = "kebab-case")]
pub enum Design {
    /// Every combination of the axes' values (first axis slowest).
    Grid {
        /// The axes.
        axes: Vec<Axis>,
    },
    /// `runs` draws of the sampled keys.
    MonteCarlo {
        /// The keys and their distributions.
        sample: Vec<Sampled>,
        /// Number of runs.
        runs: usize,
        /// The study's seed.
        seed: u64,
    },
}

impl Design {
    /// A grid.
    pub fn grid(axes: Vec<Axis>) -> Design {
        Design::Grid { axes }
    }

    /// A Monte-Carlo sample of `runs` runs over `specs` (`KEY=DIST`), the `relative`
    /// bases read from `scenario` (TOML text with the overrides applied).
    pub fn monte_carlo(
        specs: &[String],
        runs: usize,
        seed: u64,
        scenario: &toml::Table,
    ) -> Result<Design, ScenarioError> {
        if runs == 0 || runs > MAX_RUNS {
            return Err(ScenarioError::field(
                "--runs",
                format!("{runs} given, must be 1 to {MAX_RUNS}"),
            ));
        }
        let mut sample = Vec::new();
        for spec in specs {
            let (key, dist) = spec.split_once('=').ok_or_else(|| {
                ScenarioError::new(format!("--sample `{spec}`: expected KEY=DIST"))
            })?;
            let key = key.trim();
            let dist = Dist::parse(key, dist.trim())?;
            let base = lookup(scenario, key);
            if matches!(dist, Dist::Relative { .. }) && base.is_none() {
                return Err(ScenarioError::field(
                    key,
                    "relative sampling needs a number at this key in the scenario".to_owned(),
                ));
            }
            sample.push(Sampled {
                key: key.to_owned(),
                dist,
                base: base.unwrap_or(f64::NAN),
            });
        }
        if sample.is_empty() {
            return Err(ScenarioError::new("a Monte-Carlo study needs a --sample"));
        }
        once_each(sample.iter().map(|s| s.key.as_str()), "--sample")?;
        Ok(Design::MonteCarlo { sample, runs, seed })
    }

    /// `axes` vary each key at most once (a second axis on a key would replace the
    /// first's values in every run: refused, naming the key).
    pub fn check_axes(axes: &[Axis]) -> Result<(), ScenarioError> {
        once_each(axes.iter().map(|a| a.key.as_str()), "--vary")
    }

    /// The varied keys, in column order.
    pub fn keys(&self) -> Vec<String> {
        match self {
            Design::Grid { axes } => axes.iter().map(|a| a.key.clone()).collect(),
            Design::MonteCarlo { sample, .. } => sample.iter().map(|s| s.key.clone()).collect(),
        }
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        match self {
            Design::Grid { axes } => axes.iter().map(|a| a.values.len()).product(),
            Design::MonteCarlo { runs, .. } => *runs,
        }
    }

    /// The axes of a grid (for its plots).
    pub fn axes(&self) -> Option<&[Axis]> {
        match self {
            Design::Grid { axes } => Some(axes),
            Design::MonteCarlo { .. } => None,
        }
    }

    /// The values of run `index` (`index < runs()`), in key order: for a grid its
    /// point (first axis slowest), for a sample the draws of the ChaCha8 stream
    /// `index` of the study's seed — the same on every machine and in any order.
    pub fn point(&self, index: usize) -> Vec<f64> {
        match self {
            Design::Grid { axes } => {
                let mut rest = index;
                let mut v = vec![0.0; axes.len()];
                for (slot, a) in v.iter_mut().zip(axes).rev() {
                    let n = a.values.len().max(1);
                    *slot = a.values.get(rest % n).copied().unwrap_or(f64::NAN);
                    rest /= n;
                }
                v
            }
            Design::MonteCarlo { sample, seed, .. } => {
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                rng.set_stream(index as u64);
                sample
                    .iter()
                    .map(|s| s.dist.draw(&mut rng, s.base))
                    .collect()
            }
        }
    }

    /// Every point, in index order.
    pub fn points(&self) -> Vec<Vec<f64>> {
        match self {
            Design::Grid { axes } => grid(axes),
            Design::MonteCarlo { .. } => (0..self.runs()).map(|i| self.point(i)).collect(),
        }
    }

    /// The design as lines for the study's identity (its hash).
    pub fn describe(&self) -> Vec<String> {
        match self {
            Design::Grid { axes } => axes
                .iter()
                .map(|a| {
                    let v: Vec<String> = a.values.iter().map(|x| format!("{x:?}")).collect();
                    format!("{}={}", a.key, v.join(","))
                })
                .collect(),
            Design::MonteCarlo { sample, runs, seed } => {
                let mut d: Vec<String> = sample
                    .iter()
                    .map(|s| format!("{}~{:?}@{:?}", s.key, s.dist, s.base))
                    .collect();
                d.push(format!("runs={runs} seed={seed}"));
                d
            }
        }
    }
}

/// The number at the dotted `key` of a TOML tree, if there is one.
fn lookup(table: &toml::Table, key: &str) -> Option<f64> {
    let mut parts = key.split('.');
    let first = parts.next()?;
    let mut v = table.get(first)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Each key varied once: a second axis (or sample) on a key would overwrite the first's
/// value in every run, so the study's column would lie.
fn once_each<'a>(keys: impl Iterator<Item = &'a str>, what: &str) -> Result<(), ScenarioError> {
    let mut seen = std::collections::BTreeSet::new();
    for k in keys {
        if !seen.insert(k) {
            return Err(ScenarioError::field(
                k,
                format!("{what} names this key twice: give its values in one axis"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_are_mixed_radix_first_axis_slowest() {
        let axes = vec![
            Axis {
                key: "a".into(),
                values: vec![1.0, 2.0],
            },
            Axis {
                key: "b".into(),
                values: vec![10.0, 20.0, 30.0],
            },
        ];
        let d = Design::grid(axes.clone());
        assert_eq!(d.runs(), 6);
        for (i, p) in grid(&axes).into_iter().enumerate() {
            assert_eq!(d.point(i), p);
        }
    }

    #[test]
    fn samples_depend_on_seed_and_index_only() {
        let t: toml::Table = toml::from_str("[arm]\nm2 = 1.2").unwrap_or_default();
        let specs = vec![
            "arm.m2=relative:±20%".to_owned(),
            "x=uniform:0:1".to_owned(),
        ];
        let d = Design::monte_carlo(&specs, 1000, 7, &t).unwrap();
        let all = d.points();
        // any order, any subset: the same values
        assert_eq!(d.point(500), all[500]);
        assert_eq!(d.point(3), all[3]);
        for p in &all {
            assert!(p[0] >= 1.2 * 0.8 && p[0] <= 1.2 * 1.2, "{p:?}");
            assert!((0.0..=1.0).contains(&p[1]));
        }
        // the draws are spread: mean of 1000 uniform(0, 1) within 5 σ (σ = 0.0091)
        let mean: f64 = all.iter().map(|p| p[1]).sum::<f64>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.046, "{mean}");
        let other = Design::monte_carlo(&specs, 1000, 8, &t).unwrap();
        assert_ne!(other.point(0), d.point(0));
    }

    #[test]
    fn bad_specs_name_the_key() {
        let t = toml::Table::new();
        for (spec, _) in [
            ("arm.m2=relative:±20%", "no base"),
            ("arm.m2=uniform:2:1", "low > high"),
            ("arm.m2=normal:1:-1", "std < 0"),
            ("arm.m2=relative:150%", "too wide"),
            ("arm.m2=poisson:3", "unknown"),
            ("arm.m2=uniform:nan:1", "nan"),
        ] {
            let e = Design::monte_carlo(&[spec.to_owned()], 10, 1, &t).unwrap_err();
            assert_eq!(e.field.as_deref(), Some("arm.m2"), "{spec}: {e}");
        }
        assert!(Design::monte_carlo(&["x=uniform:0:1".into()], 0, 1, &t).is_err());
    }
}
