//! Base parameters: the combinations of a model's parameters that motion identifies
//! (Gautier, "Numerical calculation of the base inertial parameters of robots", ICRA
//! 1990; Gautier & Khalil 1990), found numerically from the regressor alone.
//!
//! The regressor `Y` is stacked at `K` random states into `W` (`K·n × Q`). A
//! Householder QR of `W`, column by column in the parameters' order, leaves `|R_kk|`
//! at rounding level exactly where column `k` lies in the span of the columns before
//! it; those parameters are *dependent*, the others *independent* (the base set). Then
//! `W_dep = W_ind β` (least squares, exact up to rounding), so
//!
//! ```text
//! Y A = Y_ind (A_ind + β A_dep) = Y_b A_b,
//! ```
//!
//! `Y_b` is a selection of `Y`'s columns and `A_b = A_ind + β A_dep`. A dependent
//! parameter whose column of `β` is zero does not enter the dynamics at all (the mass of
//! the first body of an arm whose first joint is vertical, for instance); the others are
//! identified only in the combinations `β` names.

use nalgebra::DMatrix;

/// The base parameter set of a model, in its parameters' names.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseSet {
    /// Every parameter's name, in the model's order.
    pub names: Vec<String>,
    /// The independent parameters (the base set), by index.
    pub independent: Vec<usize>,
    /// The dependent ones, by index.
    pub dependent: Vec<usize>,
    /// `β` (`independent × dependent`): `A_b = A_ind + β A_dep`.
    pub beta: DMatrix<f64>,
}

/// `|R_kk|` below this times the largest `|R_jj|` marks a dependent column: the
/// rounding of a QR of `W` is `~ε·‖W‖` (`1e-16` relative) and the weakest independent
/// column of the arms here sits above `1e-6`; `1e-10` lies between with margin both ways.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// `β` entries below this (relative to 1) are rounding and reported as 0.
const BETA_ZERO: f64 = 1e-9;

impl BaseSet {
    /// From `W` (the regressor stacked at random states) and the parameters' names.
    pub fn from_stacked(w: &DMatrix<f64>, names: Vec<String>) -> BaseSet {
        let q = w.ncols();
        let r = w.clone().qr().r();
        let diag: Vec<f64> = (0..q.min(r.nrows())).map(|k| r[(k, k)].abs()).collect();
        let largest = diag.iter().cloned().fold(0.0, f64::max);
        let (independent, dependent): (Vec<usize>, Vec<usize>) =
            (0..q).partition(|&k| diag.get(k).is_some_and(|d| *d > RANK_TOLERANCE * largest));
        let w_ind = w.select_columns(independent.iter());
        let w_dep = w.select_columns(dependent.iter());
        let mut beta = if dependent.is_empty() {
            DMatrix::zeros(independent.len(), 0)
        } else {
            // W_ind has full column rank by construction
            least_squares(&w_ind, &w_dep)
        };
        beta.apply(|x| {
            if x.abs() < BETA_ZERO {
                *x = 0.0
            }
        });
        BaseSet {
            names,
            independent,
            dependent,
            beta,
        }
    }

    /// The base parameter values `A_b = A_ind + β A_dep` of a full parameter vector.
    pub fn values(&self, a: &[f64]) -> Vec<f64> {
        let a_ind = nalgebra::DVector::from_iterator(
            self.independent.len(),
            self.independent
                .iter()
                .map(|&k| a.get(k).copied().unwrap_or(0.0)),
        );
        let a_dep = nalgebra::DVector::from_iterator(
            self.dependent.len(),
            self.dependent
                .iter()
                .map(|&k| a.get(k).copied().unwrap_or(0.0)),
        );
        (a_ind + &self.beta * a_dep).iter().copied().collect()
    }

    /// Each base parameter as the combination it stands for, in the parameters' names
    /// (`panda_link2.Izz + 0.0064·panda_link3.m + …`).
    pub fn combinations(&self) -> Vec<String> {
        self.independent
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let mut s = self.names[k].clone();
                for (j, &d) in self.dependent.iter().enumerate() {
                    let b = self.beta[(i, j)];
                    if b != 0.0 {
                        let sign = if b < 0.0 { " − " } else { " + " };
                        let coef = fmt_coef(b.abs());
                        let times = if coef == "1" {
                            String::new()
                        } else {
                            format!("{coef}·")
                        };
                        s.push_str(&format!("{sign}{times}{}", self.names[d]));
                    }
                }
                s
            })
            .collect()
    }

    /// Each base parameter's short name: its independent parameter's name where it is
    /// that parameter alone (`panda_link7.mcx`), `base:` and the name where dependent
    /// ones are folded into it (`base:panda_link2.Izz`; [`BaseSet::combinations`] gives
    /// the whole combination).
    pub fn short_names(&self) -> Vec<String> {
        self.independent
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let alone = self.beta.row(i).iter().all(|b| *b == 0.0);
                let name = &self.names[k];
                if alone {
                    name.clone()
                } else {
                    format!("base:{name}")
                }
            })
            .collect()
    }

    /// The dependent parameters that enter no base parameter: no motion identifies them
    /// and they change nothing in the dynamics.
    pub fn without_effect(&self) -> Vec<&str> {
        self.dependent
            .iter()
            .enumerate()
            .filter(|(j, _)| self.beta.column(*j).iter().all(|b| *b == 0.0))
            .map(|(_, &k)| self.names[k].as_str())
            .collect()
    }
}

/// A coefficient as a person writes it: up to six significant digits, no trailing zeros.
fn fmt_coef(x: f64) -> String {
    if (x - 1.0).abs() < BETA_ZERO {
        return "1".into();
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_owned()
}

/// `argmin ‖A x − B‖` for a full-column-rank `A`, by its QR.
fn least_squares(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let qr = a.clone().qr();
    let qtb = qr.q().transpose() * b;
    qr.r()
        .solve_upper_triangular(&qtb)
        .unwrap_or_else(|| DMatrix::zeros(a.ncols(), b.ncols()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Column 2 is twice column 0 plus column 1, column 3 is zero: both dependent, with
    /// `β` the coefficients.
    #[test]
    fn finds_dependencies() {
        let w = DMatrix::from_fn(20, 4, |i, j| {
            let (x, y) = ((i as f64 * 0.37).sin(), (i as f64 * 1.1).cos());
            match j {
                0 => x,
                1 => y,
                2 => 2.0 * x + y,
                _ => 0.0,
            }
        });
        let names = ["a", "b", "c", "d"].map(String::from).to_vec();
        let b = BaseSet::from_stacked(&w, names);
        assert_eq!(b.independent, [0, 1]);
        assert_eq!(b.dependent, [2, 3]);
        // β exact to rounding: 2, 1 for c and 0, 0 for d
        assert!((b.beta[(0, 0)] - 2.0).abs() < 1e-12 && (b.beta[(1, 0)] - 1.0).abs() < 1e-12);
        assert_eq!(b.without_effect(), ["d"]);
        assert_eq!(b.combinations(), ["a + 2·c", "b + c"]);
        assert_eq!(b.short_names(), ["base:a", "base:b"]);
        assert_eq!(b.values(&[1.0, 1.0, 1.0, 5.0]), [3.0, 2.0]);
    }
}
