//! Fitting a GP: hyperparameters by multi-start L-BFGS on the log marginal likelihood, plus
//! the lengthscale prior's log density when there is one ([`Gp::fit`]),
//! or given ([`Gp::condition`], [`Gp::condition_keeping_scale`]), and the posterior's
//! factors assembled once (`α`, `L⁻¹`) for `predict.rs`.

use super::training::{log_theta, prepare, LogBounds, Prepared};
use super::{lbfgs, linalg, Gp, GpConfig, GpError, Hyperparameters};
use crate::spec::KernelKind;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Hyperparameters given by a caller: finite, positive, one lengthscale per input dimension.
fn check_hyperparameters(h: &Hyperparameters, dims: usize, what: &str) -> Result<(), GpError> {
    let positive = |v: &f64| v.is_finite() && *v > 0.0;
    if !(h.lengthscales.iter().all(positive)
        && positive(&h.signal_variance)
        && positive(&h.noise_variance))
    {
        return Err(GpError::BadConfig(format!(
            "{what} must be finite and positive"
        )));
    }
    if h.lengthscales.len() != dims {
        return Err(GpError::DimensionMismatch {
            expected: dims,
            got: h.lengthscales.len(),
        });
    }
    Ok(())
}

fn check_interval(b: (f64, f64), what: &str) -> Result<(), GpError> {
    if b.0.is_finite() && b.1.is_finite() && b.0 > 0.0 && b.0 < b.1 {
        Ok(())
    } else {
        Err(GpError::BadConfig(format!(
            "{what} bounds must satisfy 0 < lo < hi"
        )))
    }
}

/// The random starts draw the noise variance log-uniformly from here (or the lower bound, if
/// higher) to 0.1: a lower noise bound lets the fit reach smaller values without spending its
/// starts on them.
const START_NOISE_MIN: f64 = 1e-6;

/// The log-range a random start draws a variance from: the typical range within the bounds,
/// or the whole bounds when the two do not overlap (bounds are checked to satisfy lo < hi).
fn log_start_range(typical: (f64, f64), bounds: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = (typical.0.max(bounds.0), typical.1.min(bounds.1));
    if lo < hi {
        (lo.ln(), hi.ln())
    } else {
        (bounds.0.ln(), bounds.1.ln())
    }
}

/// Training points from this index on are noise-free (see [`Gp::condition_keeping_scale`]).
#[derive(Debug, Clone, Copy)]
struct Exact(usize);

impl Exact {
    /// Every point has the fitted observation noise.
    const NONE: Exact = Exact(usize::MAX);
}

impl Gp {
    /// Fits a GP. `x`: n points of dimension d in ORIGINAL coordinates; `bounds`: the box
    /// used to scale inputs to the unit cube; `y`: n finite values (standardised internally).
    pub fn fit(
        x: &[Vec<f64>],
        y: &[f64],
        bounds: &[(f64, f64)],
        config: &GpConfig,
    ) -> Result<Gp, GpError> {
        check_interval(config.noise_bounds, "noise")?;
        check_interval(config.lengthscale_bounds, "lengthscale")?;
        check_interval(config.signal_bounds, "signal")?;
        if let Some(h) = &config.initial {
            check_hyperparameters(h, bounds.len(), "initial hyperparameters")?;
        }
        let prepared = prepare(x, y, bounds, config.kernel)?;
        let training = &prepared.training;
        let d = training.d;

        let (ll, lh) = config.lengthscale_bounds;
        let (sl, sh) = config.signal_bounds;
        let (nl, nh) = config.noise_bounds;
        let mut lo = vec![ll.ln(); d];
        let mut hi = vec![lh.ln(); d];
        lo.extend([sl.ln(), nl.ln()]);
        hi.extend([sh.ln(), nh.ln()]);
        let log_bounds = LogBounds { lo, hi };

        let first: Vec<f64> = match &config.initial {
            Some(h) => log_theta(h),
            None => {
                let l0 = match config.lengthscale_prior {
                    Some(prior) => prior.log_mode(),
                    None => (0.5f64 * (d as f64).sqrt().max(1.0) * 0.5).ln(),
                };
                let mut t = vec![l0.clamp(ll.ln(), lh.ln()); d];
                t.extend([1.0f64.ln(), 1e-3f64.ln()]);
                t
            }
        };
        let mut starts = vec![first];
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        for _ in 0..config.restarts {
            // Around the prior's mode when there is a prior, else over typical lengthscales.
            let (a, b) = match config.lengthscale_prior {
                Some(prior) => (prior.log_mode() - 1.5, prior.log_mode() + 1.5),
                None => (0.05f64.ln(), 2.0f64.ln()),
            };
            let (a, b) = (a.max(ll.ln()), b.min(lh.ln()));
            let mut t: Vec<f64> = (0..d)
                .map(|_| if a < b { rng.random_range(a..b) } else { a })
                .collect();
            let (a, b) = log_start_range((0.3, 3.0), (sl, sh));
            t.push(rng.random_range(a..b));
            let (a, b) = log_start_range((START_NOISE_MIN, 0.1), (nl, nh));
            t.push(rng.random_range(a..b));
            starts.push(t);
        }

        let options = lbfgs::LbfgsOptions {
            max_iterations: config.max_iterations,
            ..lbfgs::LbfgsOptions::default()
        };
        let evaluations = AtomicUsize::new(0);
        let objective = |z: &[f64], g: &mut [f64]| {
            evaluations.fetch_add(1, Ordering::Relaxed);
            let theta = log_bounds.theta(z);
            let mut e = training.evaluate(&theta)?;
            if let Some(prior) = config.lengthscale_prior {
                for (t, gj) in theta[..d].iter().zip(e.gradient.iter_mut()) {
                    let (lp, dlp) = prior.log_density(*t);
                    e.lml += lp;
                    *gj += dlp;
                }
            }
            let jac = log_bounds.jacobian(z);
            for ((gi, ei), ji) in g.iter_mut().zip(&e.gradient).zip(&jac) {
                *gi = -ei * ji;
            }
            Some(-e.lml)
        };
        // The starts are independent: they run on the threads of the pool the caller is in
        // (a run's `--jobs` pool), and the best is chosen in start order, so the fit is the
        // same whatever the number of threads.
        let minima: Vec<Option<lbfgs::Minimum>> = starts
            .par_iter()
            .map(|start| lbfgs::minimize(objective, log_bounds.z(start), options))
            .collect();
        let mut best: Option<lbfgs::Minimum> = None;
        for m in minima.into_iter().flatten() {
            if best.as_ref().is_none_or(|b| m.value < b.value) {
                best = Some(m);
            }
        }
        let best = best.ok_or(GpError::NotPositiveDefinite)?;
        let theta = log_bounds.theta(&best.x);
        let mut gp = Self::assemble(prepared, theta, Exact::NONE)?;
        gp.evaluations = evaluations.into_inner();
        Ok(gp)
    }

    /// Conditions a GP on `x`, `y` with the given hyperparameters, without fitting them: one
    /// Cholesky instead of the tens of likelihood evaluations of [`Gp::fit`]. BO uses it
    /// between hyperparameter refits, as Limbo (the paper's library) does with `hp_period`.
    pub fn condition(
        x: &[Vec<f64>],
        y: &[f64],
        bounds: &[(f64, f64)],
        kernel: KernelKind,
        hyper: &Hyperparameters,
    ) -> Result<Gp, GpError> {
        check_hyperparameters(hyper, bounds.len(), "hyperparameters")?;
        let prepared = prepare(x, y, bounds, kernel)?;
        Self::assemble(prepared, log_theta(hyper), Exact::NONE)
    }

    /// [`Gp::condition`] with this GP's kernel, hyperparameters and output standardisation
    /// (`bounds`: the box it was fitted on), the points from index `exact_from` on taken as
    /// exact values of the latent function (no observation noise, a 1e-6 · signal floor).
    /// Batch proposals condition on believed values this way (`opt::batch`): they must not
    /// move the prior mean and scale, and must remove the latent variance where they are.
    pub fn condition_keeping_scale(
        &self,
        x: &[Vec<f64>],
        y: &[f64],
        bounds: &[(f64, f64)],
        exact_from: usize,
    ) -> Result<Gp, GpError> {
        let mut prepared = prepare(x, y, bounds, self.kind)?;
        let n = prepared.training.n;
        prepared.training.y =
            DVector::from_iterator(n, y.iter().map(|v| (v - self.y_mean) / self.y_std));
        (prepared.y_mean, prepared.y_std) = (self.y_mean, self.y_std);
        Self::assemble(prepared, log_theta(&self.hyper), Exact(exact_from))
    }

    /// The posterior of `prepared` at log-hyperparameters `theta`: `α`, `L⁻¹` and the
    /// likelihood, with the points from `exact` on taken as noise-free.
    fn assemble(prepared: Prepared, theta: Vec<f64>, exact: Exact) -> Result<Gp, GpError> {
        let Prepared {
            training,
            scale,
            inputs,
            y_mean,
            y_std,
        } = prepared;
        let (n, d) = (training.n, training.d);
        let signal = theta[d].exp();
        let (mut k, _, _) = training.kernel_matrix(&theta);
        let noise = theta[d + 1].exp();
        for i in exact.0..n {
            k[(i, i)] = signal + noise.min(1e-6 * signal);
        }
        let (chol, _) =
            linalg::Cholesky::with_jitter(&k, signal).ok_or(GpError::NotPositiveDefinite)?;
        let alpha = chol.solve(training.y.as_slice());
        let lml = -0.5 * linalg::dot(training.y.as_slice(), &alpha)
            - chol.log_det_half()
            - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
        let chol_inv = DMatrix::from_column_slice(n, n, &chol.inverse_factor_columns());
        let hyper = Hyperparameters {
            lengthscales: theta[..d].iter().map(|t| t.exp()).collect(),
            signal_variance: signal,
            noise_variance: theta[d + 1].exp(),
        };
        let inv_l2 = hyper.lengthscales.iter().map(|l| 1.0 / (l * l)).collect();
        let padded = n.div_ceil(4) * 4;
        let mut inputs_by_dimension = vec![0.0; d * padded];
        for i in 0..n {
            for j in 0..d {
                inputs_by_dimension[j * padded + i] = inputs[i * d + j];
            }
        }
        Ok(Gp {
            kind: training.kind,
            hyper,
            scale,
            inputs,
            inputs_by_dimension,
            n,
            d,
            y_mean,
            y_std,
            inv_l2,
            alpha: DVector::from_vec(alpha),
            chol_inv,
            lml,
            evaluations: 0,
        })
    }
}
