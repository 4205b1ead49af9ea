//! A compact L-BFGS minimiser with a backtracking (Armijo) line search, for the GP's
//! hyperparameter fit (a handful of unconstrained parameters, cheap to store, costly to
//! evaluate, so the line search tries hard to accept the first step).

/// Stopping rules.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LbfgsOptions {
    pub max_iterations: usize,
    pub memory: usize,
    /// Stop when the largest gradient component falls below this.
    pub gradient_tolerance: f64,
    /// Stop when two accepted steps in a row lower `f` by less than
    /// `max(min_decrease, relative_decrease · |f|)`: for a negative log likelihood, a
    /// thousandth of a nat changes no prediction.
    pub min_decrease: f64,
    pub relative_decrease: f64,
}

impl Default for LbfgsOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            memory: 8,
            gradient_tolerance: 1e-4,
            min_decrease: 1e-3,
            relative_decrease: 1e-5,
        }
    }
}

/// Result of a minimisation.
#[derive(Debug, Clone)]
pub(crate) struct Minimum {
    pub x: Vec<f64>,
    pub value: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The last `memory` step pairs `(s, y)` and `1 / sᵀy`: the inverse Hessian estimate.
struct Curvature {
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    rho: Vec<f64>,
    memory: usize,
}

impl Curvature {
    fn new(memory: usize) -> Self {
        Curvature {
            s: Vec::new(),
            y: Vec::new(),
            rho: Vec::new(),
            memory,
        }
    }

    fn clear(&mut self) {
        self.s.clear();
        self.y.clear();
        self.rho.clear();
    }

    /// Keeps the pair if its curvature `sᵀy` is positive enough, dropping the oldest when full.
    fn push(&mut self, s: Vec<f64>, y: Vec<f64>) {
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&y, &y).max(1e-300) {
            if self.s.len() == self.memory {
                self.s.remove(0);
                self.y.remove(0);
                self.rho.remove(0);
            }
            self.rho.push(1.0 / sy);
            self.s.push(s);
            self.y.push(y);
        }
    }

    /// The two-loop recursion: `-H g`.
    fn direction(&self, g: &[f64]) -> Vec<f64> {
        let (s_hist, y_hist, rho_hist) = (&self.s, &self.y, &self.rho);
        let mut q = g.to_vec();
        let k = s_hist.len();
        let mut alphas = vec![0.0; k];
        for i in (0..k).rev() {
            alphas[i] = rho_hist[i] * dot(&s_hist[i], &q);
            for (qj, yj) in q.iter_mut().zip(&y_hist[i]) {
                *qj -= alphas[i] * yj;
            }
        }
        let gamma = if k > 0 {
            dot(&s_hist[k - 1], &y_hist[k - 1]) / dot(&y_hist[k - 1], &y_hist[k - 1])
        } else {
            // First step (or after a reset): at most unit length in the largest component.
            1.0 / g.iter().fold(1.0_f64, |m, v| m.max(v.abs()))
        };
        for qj in q.iter_mut() {
            *qj *= gamma;
        }
        for i in 0..k {
            let beta = rho_hist[i] * dot(&y_hist[i], &q);
            for (qj, sj) in q.iter_mut().zip(&s_hist[i]) {
                *qj += (alphas[i] - beta) * sj;
            }
        }
        q.iter().map(|v| -v).collect()
    }
}

/// Backtracking (Armijo) along `direction` from `x`, whose value is `fx` and directional
/// derivative `slope`, starting from the unit step capped at 5 units in any component. On
/// acceptance `trial` holds the new point, `g_trial` its gradient, and its value is
/// returned; `None` after 30 tries.
fn line_search<F>(
    f: &mut F,
    x: &[f64],
    fx: f64,
    direction: &[f64],
    slope: f64,
    trial: &mut [f64],
    g_trial: &mut [f64],
) -> Option<f64>
where
    F: FnMut(&[f64], &mut [f64]) -> Option<f64>,
{
    // Cap the step so one iteration never jumps further than 5 units in log-space.
    let max_component = direction.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut step = if max_component > 5.0 {
        5.0 / max_component
    } else {
        1.0
    };
    for _ in 0..30 {
        for j in 0..x.len() {
            trial[j] = x[j] + step * direction[j];
        }
        let ft =
            f(trial, g_trial).filter(|v| v.is_finite() && g_trial.iter().all(|g| g.is_finite()));
        match ft {
            Some(ft) if ft <= fx + 1e-4 * step * slope => return Some(ft),
            // Minimiser of the quadratic through f(x), f'(x) and f(trial), kept within
            // [0.1, 0.5] of the step so a poor model cannot stall or overshoot.
            Some(ft) => {
                let curvature = ft - fx - slope * step;
                let q = if curvature > 0.0 {
                    -slope * step * step / (2.0 * curvature)
                } else {
                    0.5 * step
                };
                step = q.clamp(0.1 * step, 0.5 * step);
            }
            None => step *= 0.25,
        }
    }
    None
}

/// Minimises `f`, which writes the gradient into its second argument and returns the value,
/// or `None` where it cannot be evaluated (treated as an infinitely bad point). Returns `None`
/// only when `f` fails at `x0`.
pub(crate) fn minimize<F>(mut f: F, x0: Vec<f64>, options: LbfgsOptions) -> Option<Minimum>
where
    F: FnMut(&[f64], &mut [f64]) -> Option<f64>,
{
    let p = x0.len();
    let mut x = x0;
    let mut g = vec![0.0; p];
    let mut fx = f(&x, &mut g).filter(|v| v.is_finite())?;
    if g.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut curvature = Curvature::new(options.memory);
    let mut trial = vec![0.0; p];
    let mut small_steps = 0;
    let mut g_trial = vec![0.0; p];

    for _ in 0..options.max_iterations {
        if g.iter().fold(0.0_f64, |m, v| m.max(v.abs())) < options.gradient_tolerance {
            break;
        }
        let mut direction = curvature.direction(&g);
        let mut slope = dot(&direction, &g);
        if slope >= 0.0 || !slope.is_finite() {
            // Not a descent direction: fall back to steepest descent and forget curvature.
            curvature.clear();
            let scale = 1.0 / g.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            direction = g.iter().map(|v| -v * scale).collect();
            slope = dot(&direction, &g);
        }
        let accepted = line_search(&mut f, &x, fx, &direction, slope, &mut trial, &mut g_trial);
        let Some(f_new) = accepted else { break };
        let s: Vec<f64> = (0..p).map(|j| trial[j] - x[j]).collect();
        let y: Vec<f64> = (0..p).map(|j| g_trial[j] - g[j]).collect();
        let decrease = fx - f_new;
        x.copy_from_slice(&trial);
        g.copy_from_slice(&g_trial);
        fx = f_new;
        curvature.push(s, y);
        if decrease
            <= options
                .min_decrease
                .max(options.relative_decrease * fx.abs())
        {
            small_steps += 1;
            if small_steps >= 2 {
                break;
            }
        } else {
            small_steps = 0;
        }
    }
    Some(Minimum { x, value: fx })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_rosenbrock() {
        let rosen = |x: &[f64], g: &mut [f64]| {
            let (a, b) = (x[0], x[1]);
            g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
            g[1] = 200.0 * (b - a * a);
            Some((1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2))
        };
        let options = LbfgsOptions {
            max_iterations: 200,
            min_decrease: 0.0,
            relative_decrease: 0.0,
            gradient_tolerance: 1e-8,
            ..LbfgsOptions::default()
        };
        let m = minimize(rosen, vec![-1.2, 1.0], options).unwrap();
        assert!(
            (m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4,
            "{:?}",
            m
        );
    }
}
