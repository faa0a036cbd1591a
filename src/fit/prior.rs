//! The learned pose prior: a Gaussian mixture over the 22 joint angles
//! after the root (spine to knees, `dof::SPINE..NUM_DOFS`), learned from the
//! tuning part of the bundled motion capture (`examples/pose_prior.rs`,
//! `learn`), shipped as `data/pose_prior.tsv` and compiled in.
//!
//! In the energy it is SMPLify's approximation of the mixture's negative
//! log-density: the best component's, `min_k 0.5 |x - mu_k|^2_{P_k} + c_k`
//! with `c_k = -ln w_k + 0.5 ln det S_k`, a full-covariance quadratic
//! around the pose's nearest mode. Everything is fixed-size and computed at
//! load (each component's precision and the inverse of its covariance's
//! Cholesky factor), so a fit evaluates it without allocating.
//!
//! The file: `#` comments, then `dofs 22`, `components K`, and per
//! component a `weight w` line, a `mean` line of 22 values and 22 `cov`
//! lines (the covariance's rows), fields separated by tabs.

use crate::body::skeleton::dof;
use crate::body::NUM_DOFS;
use nalgebra::{SMatrix, SVector};
use std::fmt::Write as _;
use std::sync::OnceLock;

/// How many angles the prior covers, and where they start in `q`.
pub const DIM: usize = NUM_DOFS - dof::SPINE;
pub const FIRST: usize = dof::SPINE;

/// The angles the shipped prior leaves free: the hips' flexion and the
/// knees. The clips' figures walk and stand on bent knees (stance knees
/// at 20-40 degrees, where people stand at 5-15: the retargeted rigs'
/// crouch), and a prior over them bent our scripted walkers' knees and
/// moved their ankles in depth (71 -> 150 mm). The hand-made prior
/// (`posture::Posture::neutral`) still holds these four.
pub const LEGS_FLEXION: [usize; 4] = [dof::L_HIP, dof::R_HIP, dof::L_KNEE, dof::R_KNEE];

pub type Angles = SVector<f64, DIM>;
pub type Cov = SMatrix<f64, DIM, DIM>;

/// The angles of `q` the prior covers.
pub fn angles(q: &[f64; NUM_DOFS]) -> Angles {
    Angles::from_column_slice(&q[FIRST..])
}

/// One Gaussian of the mixture, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Component {
    pub weight: f64,
    pub mean: Angles,
    pub cov: Cov,
    /// Inverse of the covariance's lower Cholesky factor: the Mahalanobis
    /// distance is |inv_chol (x - mean)|.
    inv_chol: Cov,
    precision: Cov,
    /// -ln w + 0.5 ln det S.
    constant: f64,
}

impl Component {
    /// None when `cov` is not positive definite or `weight` not positive.
    pub fn new(weight: f64, mean: Angles, cov: Cov) -> Option<Component> {
        let chol = cov.cholesky()?;
        let l = chol.l();
        let inv_chol = l.try_inverse()?;
        let log_det = 2.0 * (0..DIM).map(|i| l[(i, i)].ln()).sum::<f64>();
        (weight > 0.0 && log_det.is_finite()).then(|| Component {
            weight,
            mean,
            cov,
            precision: inv_chol.transpose() * inv_chol,
            inv_chol,
            constant: -weight.ln() + 0.5 * log_det,
        })
    }

    /// The component's negative log-density at `x` less the normalising
    /// constant common to all components: 0.5 Mahalanobis^2 + c_k.
    pub(crate) fn cost(&self, x: &Angles) -> f64 {
        self.half_maha(x) + self.constant
    }

    /// Half the squared Mahalanobis distance of `x`.
    fn half_maha(&self, x: &Angles) -> f64 {
        let d = x - self.mean;
        // Lower triangular times vector, by hand: nalgebra's product would
        // also multiply the zeros above the diagonal.
        let mut s = 0.0;
        for i in 0..DIM {
            let mut y = 0.0;
            for j in 0..=i {
                y += self.inv_chol[(i, j)] * d[j];
            }
            s += y * y;
        }
        0.5 * s
    }
}

/// A Gaussian mixture over the prior's angles.
#[derive(Debug, Clone)]
pub struct Mixture {
    pub components: Vec<Component>,
    /// The smallest component constant: subtracted so the cost is 0 at the
    /// likeliest mode's mean.
    floor: f64,
}

#[derive(Debug, thiserror::Error)]
#[error("pose prior, line {line}: {what}")]
pub struct PriorError {
    pub line: usize,
    pub what: String,
}

impl Mixture {
    pub fn new(components: Vec<Component>) -> Mixture {
        let floor = (components.iter())
            .map(|c| c.constant)
            .fold(f64::INFINITY, f64::min);
        Mixture { components, floor }
    }

    /// The prior shipped in `data/pose_prior.tsv`, less the legs' flexion
    /// (its marginal over the other angles: see `LEGS_FLEXION`).
    pub fn learned() -> &'static Mixture {
        static PRIOR: OnceLock<Mixture> = OnceLock::new();
        PRIOR.get_or_init(|| {
            let m = Mixture::parse(include_str!("../../data/pose_prior.tsv"))
                .unwrap_or_else(|e| panic!("data/pose_prior.tsv: {e}"));
            m.marginal(|d| !LEGS_FLEXION.contains(&d))
        })
    }

    /// The mixture's marginal over the angles `keep` selects (DOF indices):
    /// every other angle made free (no covariance with the rest, a variance
    /// of 1e6 rad^2, the same in every component, so the components' order
    /// of cost is the marginal's).
    pub fn marginal(&self, keep: impl Fn(usize) -> bool) -> Mixture {
        let comps = (self.components.iter())
            .map(|c| {
                let mut cov = c.cov;
                for i in (0..DIM).filter(|&i| !keep(FIRST + i)) {
                    cov.row_mut(i).fill(0.0);
                    cov.column_mut(i).fill(0.0);
                    cov[(i, i)] = 1e6;
                }
                Component::new(c.weight, c.mean, cov).expect("a marginal stays positive definite")
            })
            .collect();
        Mixture::new(comps)
    }

    /// The best component of `x` and its cost (0.5 Mahalanobis^2 + c_k,
    /// less the smallest c_k).
    pub fn best(&self, x: &Angles) -> (usize, f64) {
        let mut best = (0, f64::INFINITY);
        for (k, c) in self.components.iter().enumerate() {
            let e = c.cost(x);
            if e < best.1 {
                best = (k, e);
            }
        }
        (best.0, best.1 - self.floor)
    }

    /// Component `k`'s precision (the inverse covariance).
    pub fn precision(&self, k: usize) -> &Cov {
        &self.components[k].precision
    }

    /// The mixture's log-density at `x` (log-sum-exp over the components).
    pub fn log_density(&self, x: &Angles) -> f64 {
        let norm = 0.5 * DIM as f64 * std::f64::consts::TAU.ln();
        log_sum_exp(self.components.iter().map(|c| -c.cost(x))) - norm
    }

    pub fn write(&self, comments: &[String]) -> String {
        let mut s = String::new();
        for c in comments {
            let _ = writeln!(s, "# {c}");
        }
        let _ = writeln!(s, "dofs\t{DIM}\ncomponents\t{}", self.components.len());
        let row = |s: &mut String, name: &str, v: &mut dyn Iterator<Item = f64>| {
            s.push_str(name);
            v.for_each(|x| {
                let _ = write!(s, "\t{x:.6e}");
            });
            s.push('\n');
        };
        for c in &self.components {
            let _ = writeln!(s, "weight\t{:.6e}", c.weight);
            row(&mut s, "mean", &mut c.mean.iter().copied());
            for i in 0..DIM {
                row(&mut s, "cov", &mut c.cov.row(i).iter().copied());
            }
        }
        s
    }

    pub fn parse(text: &str) -> Result<Mixture, PriorError> {
        let mut lines = (text.lines().enumerate())
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let mut last = 0;
        let mut read = |lines: &mut dyn Iterator<Item = (usize, &str)>,
                        key: &str,
                        n: usize|
         -> Result<(usize, Vec<f64>), PriorError> {
            let (line, l) = lines.next().ok_or_else(|| PriorError {
                line: last + 1,
                what: format!("ends where a \"{key}\" line should be"),
            })?;
            last = line;
            let err = |what: String| PriorError { line, what };
            let mut f = l.split('\t');
            if f.next() != Some(key) {
                return Err(err(format!("expected a \"{key}\" line, found \"{l}\"")));
            }
            let v = (f.map(|x| x.trim().parse::<f64>()))
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|e| err(format!("\"{key}\": {e}")))?;
            if v.len() != n || v.iter().any(|x| !x.is_finite()) {
                return Err(err(format!(
                    "\"{key}\" needs {n} finite numbers, has {v:?}"
                )));
            }
            Ok((line, v))
        };
        let mut next = |key: &str, n: usize| read(&mut lines, key, n);
        let (line, dofs) = next("dofs", 1)?;
        if dofs[0] != DIM as f64 {
            return Err(PriorError {
                line,
                what: format!("the prior covers {DIM} angles, the file {}", dofs[0]),
            });
        }
        let (line, k) = next("components", 1)?;
        if k[0] < 1.0 || k[0].fract() != 0.0 {
            return Err(PriorError {
                line,
                what: format!("needs a whole number of components, not {}", k[0]),
            });
        }
        let mut components = Vec::new();
        for _ in 0..k[0] as usize {
            let (line, w) = next("weight", 1)?;
            let (_, mean) = next("mean", DIM)?;
            let mut cov = Cov::zeros();
            for i in 0..DIM {
                let (_, r) = next("cov", DIM)?;
                cov.row_mut(i).copy_from_slice(&r);
            }
            let err = |what: &str| PriorError {
                line,
                what: what.into(),
            };
            if (cov - cov.transpose()).abs().max() > 1e-9 * cov.abs().max() {
                return Err(err("the component's covariance is not symmetric"));
            }
            let c = Component::new(w[0], Angles::from_column_slice(&mean), cov);
            components.push(c.ok_or_else(|| {
                err("a component needs a positive weight and a positive definite covariance")
            })?);
        }
        if let Some((line, l)) = lines.next() {
            return Err(PriorError {
                line,
                what: format!("\"{l}\" after the last of {} components", k[0]),
            });
        }
        let last = line_of_end(text);
        let total: f64 = components.iter().map(|c| c.weight).sum();
        if (total - 1.0).abs() > 1e-4 {
            return Err(PriorError {
                line: last,
                what: format!("the weights sum to {total}, not 1"),
            });
        }
        Ok(Mixture::new(components))
    }
}

/// ln(sum(exp(v))) without overflow (shifted by the largest term);
/// -inf for no terms.
pub fn log_sum_exp(v: impl Iterator<Item = f64> + Clone) -> f64 {
    let top = v.clone().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY {
        return top;
    }
    top + v.map(|t| (t - top).exp()).sum::<f64>().ln()
}

/// The number of the file's last line.
fn line_of_end(text: &str) -> usize {
    text.lines().count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_sum_exp_neither_overflows_nor_loses_the_small_terms() {
        let big = log_sum_exp([1000.0, 1000.0].into_iter());
        assert!((big - (1000.0 + 2f64.ln())).abs() < 1e-12, "{big}");
        let mixed = log_sum_exp([0.0, (3f64).ln()].into_iter());
        assert!((mixed - 4f64.ln()).abs() < 1e-12, "{mixed}");
        assert_eq!(log_sum_exp(std::iter::empty()), f64::NEG_INFINITY);
    }

    fn two() -> Mixture {
        let a = Component::new(0.7, Angles::zeros(), Cov::identity() * 0.04).unwrap();
        let mut m = Angles::zeros();
        m[3] = 1.0;
        let mut cov = Cov::identity() * 0.09;
        (cov[(3, 4)], cov[(4, 3)]) = (0.05, 0.05);
        let b = Component::new(0.3, m, cov).unwrap();
        Mixture::new(vec![a, b])
    }

    #[test]
    fn best_component_and_its_cost() {
        let m = two();
        assert_eq!(m.best(&Angles::zeros()), (0, 0.0));
        let mut x = Angles::zeros();
        x[3] = 1.0;
        let (k, e) = m.best(&x);
        assert_eq!(k, 1);
        // c_b - c_a: -ln 0.3 + 0.5 ln det S_b - (-ln 0.7 + 0.5 ln 0.04^22),
        // det S_b = 0.09^20 (0.09^2 - 0.05^2).
        let det_b = 20.0 * 0.09f64.ln() + (0.09f64 * 0.09 - 0.05 * 0.05).ln();
        let want = (0.7f64 / 0.3).ln() + 0.5 * (det_b - 22.0 * 0.04f64.ln());
        assert!((e - want).abs() < 1e-9, "{e} vs {want}");
        // The precision is the covariance's inverse.
        let p = m.precision(1) * m.components[1].cov;
        assert!((p - Cov::identity()).abs().max() < 1e-9);
        // Density: near a mean beats far from both.
        let mut far = Angles::zeros();
        far[0] = 2.0;
        assert!(m.log_density(&Angles::zeros()) > m.log_density(&far) + 10.0);
    }

    #[test]
    fn written_mixtures_read_back_and_bad_files_are_named() {
        let m = two();
        let text = m.write(&["test".into()]);
        let back = Mixture::parse(&text).unwrap();
        let mut x = Angles::zeros();
        x[4] = 0.7;
        assert!((back.best(&x).1 - m.best(&x).1).abs() < 1e-4);
        let err = Mixture::parse(&text.replacen("dofs\t22", "dofs\t21", 1)).unwrap_err();
        assert!(err.to_string().contains("22 angles"), "{err}");
        let cut: String = text.lines().take(30).collect::<Vec<_>>().join("\n");
        let err = Mixture::parse(&cut).unwrap_err();
        assert!(err.to_string().contains("ends where a \"cov\""), "{err}");
        let bad = text.replacen("weight\t7", "weight\t-7", 1);
        let err = Mixture::parse(&bad).unwrap_err();
        assert!(err.to_string().contains("positive weight"), "{err}");
        let word = text.replacen("mean\t", "mean\tx\t", 1);
        assert!(Mixture::parse(&word)
            .unwrap_err()
            .to_string()
            .contains("\"mean\""));
        for v in ["NaN", "1e400"] {
            let bad = text.replacen("mean\t0.000000e0", &format!("mean\t{v}"), 1);
            assert_ne!(bad, text);
            let e = Mixture::parse(&bad).unwrap_err().to_string();
            assert!(e.contains("22 finite numbers"), "{v}: {e}");
        }
        let e = Mixture::parse(&format!("{text}weight\t1\n")).unwrap_err();
        assert!(
            e.to_string().contains("after the last of 2 components"),
            "{e}"
        );
        let e = Mixture::parse(&text.replacen("weight\t3", "weight\t4", 1)).unwrap_err();
        assert!(e.to_string().contains("the weights sum to 1.1"), "{e}");
        // Component b's (3, 4) entry made unlike its (4, 3).
        let i = text.rfind("5.000000e-2").unwrap();
        let skew = format!("{}6.000000e-2{}", &text[..i], &text[i + 11..]);
        let e = Mixture::parse(&skew).unwrap_err();
        assert!(e.to_string().contains("not symmetric"), "{e}");
    }

    /// Angles of every 10th frame of a held-out clip, by inverse kinematics.
    fn held_out_angles(id: &str) -> Vec<Angles> {
        use crate::body::BodyDims;
        use crate::fit::ik;
        use crate::sim::clips::CLIPS;
        let clip = (CLIPS.iter())
            .find(|c| c.id == id && c.part == crate::sim::Part::Held)
            .unwrap();
        let dims = BodyDims::from_stature(1.75);
        let m = clip.motion(1.75).with_body(&dims);
        let skel = ik::mocap_skeleton(dims);
        (m.frames.iter().step_by(10))
            .map(|f| {
                let mut q = ik::initial(&skel, f);
                ik::solve(&skel, f, &mut q, 80);
                angles(&q)
            })
            .collect()
    }

    #[test]
    fn the_shipped_prior_prefers_real_held_out_poses_to_arbitrary_ones() {
        use crate::body::skeleton::LIMITS;
        use rand::{Rng, SeedableRng};
        let m = Mixture::learned();
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        // Poses drawn uniformly inside the joint limits.
        let arbitrary: Vec<f64> = (0..200)
            .map(|_| {
                let x = Angles::from_fn(|i, _| {
                    let (lo, hi) = LIMITS[FIRST + i];
                    rng.random_range(lo..hi)
                });
                m.log_density(&x)
            })
            .collect();
        let arbitrary = median(arbitrary);
        for id in ["02_03", "05_06", "13_39"] {
            let real = median(
                held_out_angles(id)
                    .iter()
                    .map(|x| m.log_density(x))
                    .collect(),
            );
            assert!(
                real > arbitrary + 50.0,
                "{id}: {real} vs arbitrary {arbitrary}"
            );
        }
        // The neutral standing pose is likely too.
        let stand = m.log_density(&Angles::zeros());
        assert!(stand > arbitrary + 50.0, "standing {stand}");
    }

    #[test]
    fn the_shipped_prior_loads() {
        let m = Mixture::learned();
        assert!(m.components.len() >= 2);
        let w: f64 = m.components.iter().map(|c| c.weight).sum();
        assert!((w - 1.0).abs() < 1e-4, "weights sum to {w}");
    }
}
