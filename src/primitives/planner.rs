//! Random-shooting maze planner over chained primitives (paper §VI-G), with a local
//! refinement of the best candidate.
//!
//! A candidate is a sequence of `spec.steps` parameter vectors drawn uniformly from the model's
//! bounds. Its steps are predicted and composed one by one from the maze's start; each step's
//! arc must keep the clearance from every wall. Every clear prefix of a candidate is itself a
//! plan ("up to `steps` primitives"): a candidate stops at the first prefix whose predicted
//! position is inside the goal region (early termination, so the shortest such prefix is
//! kept) or at its first step that would touch a wall. A prefix scores
//! `distance to the goal centre + uncertainty_weight · position sd`, the distance measured
//! round the walls (a geodesic field, see `field.rs`; Euclidean when
//! `PlanOptions::geodesic_cell_mm` is `None`), so that walking round a wall's end beats
//! stopping in front of the wall; the best-scoring clear prefix over all candidates wins (ties:
//! lowest candidate index), then random local perturbation rounds try to improve it. The
//! reported `predicted_goal_distance_mm` is always the straight distance.
//!
//! Determinism: candidates are drawn sequentially from `ChaCha8Rng::seed_from_u64(seed)`, then
//! scored in parallel (rayon) into an indexed vector; refinement uses its own seeded stream.

use super::field::GoalField;
use super::geometry::{arc_sagitta, path_clear, position_sd, propagate, step_arc, PoseCov};
use super::{PrimitiveModel, StepPrediction, FOOTPRINT_RADIUS_MM};
use crate::spec::{Maze, PlanSpec, Point2, Pose2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

/// Planner settings beyond the spec's `steps` and `candidates`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Minimum distance between the predicted body centre path and any wall (mm).
    pub clearance_mm: f64,
    /// Weight of the predicted position sd (mm per mm) in the score.
    pub uncertainty_weight: f64,
    /// Polyline segments per step arc for the wall check.
    pub arc_segments: usize,
    /// Local perturbation rounds on the best candidate (0: none).
    pub refine_rounds: usize,
    /// Cell size (mm) of the geodesic distance-to-goal field used in the score; `None`
    /// scores the straight distance (the paper's "expected error").
    pub geodesic_cell_mm: Option<f64>,
    /// Where candidate steps are drawn from: `None` uniformly from the bounds; else each
    /// step is one of these θ (e.g. the training trials' parameters, where a learned model
    /// knows what it predicts) drawn uniformly, plus Gaussian noise of
    /// `proposal_jitter` × each parameter's range, clamped to the bounds.
    pub proposals: Option<Vec<Vec<f64>>>,
    pub proposal_jitter: f64,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            clearance_mm: FOOTPRINT_RADIUS_MM,
            uncertainty_weight: 0.1,
            arc_segments: 4,
            refine_rounds: 200,
            geodesic_cell_mm: Some(2.5),
            proposals: None,
            proposal_jitter: 0.05,
        }
    }
}

/// A planned sequence of primitives and its predicted outcome.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    /// θ per step, display units.
    pub steps: Vec<Vec<f64>>,
    /// Predicted poses, the start first (`steps.len() + 1`).
    pub predicted: Vec<Pose2>,
    /// Predicted position sd (mm) of each pose, see [`super::position_sd`].
    pub predicted_sd_mm: Vec<f64>,
    /// The sampled arcs of all steps (what the wall check saw), for figures.
    pub path: Vec<Point2>,
    /// Distance from the final predicted position to the goal centre (mm).
    pub predicted_goal_distance_mm: f64,
    /// The same distance for the best raw shooting candidate, before refinement (mm).
    pub shooting_goal_distance_mm: f64,
    /// The final predicted position is inside the goal region.
    pub reached_goal: bool,
    /// The score minimised (mm): distance to the goal centre (round the walls by default)
    /// plus the uncertainty penalty.
    pub score: f64,
    pub candidates_tried: usize,
    /// Candidates whose whole sequence (up to early termination) stayed clear of the walls.
    pub candidates_clear: usize,
    /// Candidates with a clear prefix ending inside the goal region.
    pub candidates_reached_goal: usize,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("a plan needs at least one step")]
    NoSteps,
    #[error("a plan needs at least one candidate")]
    NoCandidates,
    #[error("the model has {dim} parameters but {bounds} bounds")]
    BoundsArity { dim: usize, bounds: usize },
    #[error("parameter {index} has invalid bounds [{lo}, {hi}]")]
    BadBounds { index: usize, lo: f64, hi: f64 },
    #[error("the start is within {clearance_mm} mm of a wall")]
    StartBlocked { clearance_mm: f64 },
    #[error("none of {tried} candidates has a first step clear of the walls")]
    NoClearPath { tried: usize },
    #[error("the model predicted no finite step for any of {tried} samples")]
    NonFiniteModel { tried: usize },
    #[error("invalid planner option: {0}")]
    BadOption(String),
}

/// The outcome of one candidate: its best clear prefix.
#[derive(Debug, Clone, PartialEq)]
struct Scored {
    len: usize,
    score: f64,
    distance: f64,
    fully_clear: bool,
}

/// Checks the model's bounds; returns them.
pub(crate) fn checked_bounds<M: PrimitiveModel + ?Sized>(
    model: &M,
) -> Result<Vec<(f64, f64)>, PlanError> {
    let bounds = model.bounds().to_vec();
    if bounds.len() != model.dim() || bounds.is_empty() {
        return Err(PlanError::BoundsArity {
            dim: model.dim(),
            bounds: bounds.len(),
        });
    }
    for (index, &(lo, hi)) in bounds.iter().enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PlanError::BadBounds { index, lo, hi });
        }
    }
    Ok(bounds)
}

pub(crate) fn uniform_theta(rng: &mut ChaCha8Rng, bounds: &[(f64, f64)]) -> Vec<f64> {
    bounds
        .iter()
        .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
        .collect()
}

/// One candidate step: uniform in the bounds, or one of `proposals` drawn uniformly plus
/// Gaussian noise of `jitter` × each parameter's range, clamped to the bounds.
pub(crate) fn draw_candidate(
    rng: &mut ChaCha8Rng,
    bounds: &[(f64, f64)],
    proposals: Option<&[Vec<f64>]>,
    jitter: f64,
) -> Vec<f64> {
    match proposals {
        None => uniform_theta(rng, bounds),
        Some(p) => {
            let centre = &p[rng.random_range(0..p.len())];
            centre
                .iter()
                .zip(bounds)
                .map(|(&v, &(lo, hi))| {
                    let z: f64 = rng.sample(StandardNormal);
                    (v + z * jitter * (hi - lo)).clamp(lo, hi)
                })
                .collect()
        }
    }
}

/// A candidate's progress through the maze.
struct Walk {
    pose: Pose2,
    cov: PoseCov,
    best: Option<Scored>,
    fully_clear: bool,
    done: bool,
}

impl Walk {
    fn new(start: Pose2) -> Self {
        Self {
            pose: start,
            cov: [[0.0; 3]; 3],
            best: None,
            fully_clear: true,
            done: false,
        }
    }
}

struct Evaluator<'a, M: ?Sized> {
    model: &'a M,
    maze: &'a Maze,
    options: &'a PlanOptions,
    field: Option<GoalField>,
}

impl<M: PrimitiveModel + ?Sized> Evaluator<'_, M> {
    /// Refines the best candidate ([`refine_steps`]); accepted steps are clear by
    /// construction. Refinement works on the whole candidate, so a better plan may also use
    /// more of its steps than the best prefix did; the plan keeps the best prefix at the end.
    fn refine(
        &self,
        best_thetas: Vec<Vec<f64>>,
        best_scored: Scored,
        bounds: &[(f64, f64)],
        seed: u64,
    ) -> (Vec<Vec<f64>>, Scored) {
        let (mut thetas, scored) = refine_steps(
            best_thetas,
            best_scored,
            bounds,
            self.options.refine_rounds,
            seed,
            |trial| {
                self.evaluate(trial).map(|s| Scored {
                    fully_clear: true,
                    ..s
                })
            },
            |a, b| a.score < b.score,
        );
        thetas.truncate(scored.len);
        (thetas, scored)
    }

    fn step_clear(&self, pose: Pose2, step: &StepPrediction) -> bool {
        let arc = step_arc(pose, step, self.options.arc_segments);
        let margin = self.options.clearance_mm + arc_sagitta(step, self.options.arc_segments);
        path_clear(&arc, &self.maze.walls, margin)
    }

    fn score(&self, pose: Pose2, cov: &PoseCov) -> (f64, f64) {
        let goal = self.maze.goal.center;
        let distance = (pose.x - goal.x).hypot(pose.y - goal.y);
        let to_goal = match &self.field {
            Some(field) => field.distance(
                Point2 {
                    x: pose.x,
                    y: pose.y,
                },
                distance,
            ),
            None => distance,
        };
        (
            distance,
            to_goal + self.options.uncertainty_weight * position_sd(cov),
        )
    }

    /// Advances a candidate's walk by its step `k` (predicted as `step`).
    fn advance(&self, walk: &mut Walk, k: usize, step: &StepPrediction) {
        if walk.done {
            return;
        }
        if !step.is_valid() || !self.step_clear(walk.pose, step) {
            walk.fully_clear = false;
            walk.done = true;
            return;
        }
        (walk.pose, walk.cov) = propagate(walk.pose, &walk.cov, step);
        let (distance, score) = self.score(walk.pose, &walk.cov);
        if !score.is_finite() {
            walk.fully_clear = false;
            walk.done = true;
            return;
        }
        if walk.best.as_ref().is_none_or(|b| score < b.score) {
            walk.best = Some(Scored {
                len: k + 1,
                score,
                distance,
                fully_clear: true,
            });
        }
        if distance <= self.maze.goal.radius {
            walk.done = true;
        }
    }

    fn finish(walk: Walk) -> Option<Scored> {
        let fully_clear = walk.fully_clear;
        walk.best.map(|b| Scored { fully_clear, ..b })
    }

    /// One candidate, all its steps predicted in one batch.
    fn evaluate(&self, thetas: &[Vec<f64>]) -> Option<Scored> {
        let steps = self.model.predict_batch(thetas);
        let mut walk = Walk::new(self.maze.start);
        for (k, step) in steps.iter().enumerate() {
            self.advance(&mut walk, k, step);
        }
        Self::finish(walk)
    }

    /// All candidates, step by step: at step `k` the still-walking candidates' parameters are
    /// predicted in fixed-size batches (in parallel; the batching does not depend on the
    /// thread count, so results are deterministic).
    #[allow(clippy::needless_range_loop)] // k indexes each candidate's steps, not `candidates`
    fn evaluate_all(&self, candidates: &[Vec<Vec<f64>>], steps: usize) -> Vec<Option<Scored>>
    where
        M: Sync,
    {
        const BATCH: usize = 256;
        let mut walks: Vec<Walk> = candidates
            .iter()
            .map(|_| Walk::new(self.maze.start))
            .collect();
        for k in 0..steps {
            let walking: Vec<usize> = (0..walks.len()).filter(|&i| !walks[i].done).collect();
            if walking.is_empty() {
                break;
            }
            let thetas: Vec<Vec<f64>> = walking.iter().map(|&i| candidates[i][k].clone()).collect();
            let predictions: Vec<StepPrediction> = thetas
                .par_chunks(BATCH)
                .flat_map_iter(|chunk| self.model.predict_batch(chunk))
                .collect();
            for (&i, step) in walking.iter().zip(&predictions) {
                self.advance(&mut walks[i], k, step);
            }
        }
        walks.into_iter().map(Self::finish).collect()
    }

    fn build(
        &self,
        thetas: &[Vec<f64>],
        scored: &Scored,
        shooting_distance: f64,
        tried: usize,
        clear: usize,
        reached: usize,
    ) -> Plan {
        let mut pose = self.maze.start;
        let mut cov = [[0.0; 3]; 3];
        let mut predicted = vec![pose];
        let mut predicted_sd_mm = vec![0.0];
        let mut path = vec![Point2 {
            x: pose.x,
            y: pose.y,
        }];
        for step in self.model.predict_batch(&thetas[..scored.len]) {
            path.extend(
                step_arc(pose, &step, self.options.arc_segments)
                    .into_iter()
                    .skip(1),
            );
            (pose, cov) = propagate(pose, &cov, &step);
            predicted.push(pose);
            predicted_sd_mm.push(position_sd(&cov));
        }
        Plan {
            steps: thetas[..scored.len].to_vec(),
            predicted,
            predicted_sd_mm,
            path,
            predicted_goal_distance_mm: scored.distance,
            shooting_goal_distance_mm: shooting_distance,
            reached_goal: scored.distance <= self.maze.goal.radius,
            score: scored.score,
            candidates_tried: tried,
            candidates_clear: clear,
            candidates_reached_goal: reached,
        }
    }
}

/// [`plan_with`] with default [`PlanOptions`].
pub fn plan<M: PrimitiveModel + ?Sized>(
    model: &M,
    maze: &Maze,
    spec: &PlanSpec,
    seed: u64,
) -> Result<Plan, PlanError> {
    plan_with(model, maze, spec, seed, &PlanOptions::default())
}

/// Plans a path through `maze` with up to `spec.steps` primitives from `spec.candidates`
/// random sequences (see the module docs).
pub fn plan_with<M: PrimitiveModel + ?Sized>(
    model: &M,
    maze: &Maze,
    spec: &PlanSpec,
    seed: u64,
    options: &PlanOptions,
) -> Result<Plan, PlanError> {
    if !(options.uncertainty_weight.is_finite() && options.uncertainty_weight >= 0.0) {
        return Err(PlanError::BadOption(format!(
            "uncertainty weight {}",
            options.uncertainty_weight
        )));
    }
    let bounds = check_plan_inputs(
        model,
        maze,
        spec,
        options.clearance_mm,
        options.proposals.as_deref(),
        options.proposal_jitter,
    )?;
    let candidates = draw_candidates(
        seed,
        spec,
        &bounds,
        options.proposals.as_deref(),
        options.proposal_jitter,
    );
    let field = match options.geodesic_cell_mm {
        Some(cell) if !(cell.is_finite() && cell > 0.0) => {
            return Err(PlanError::BadOption(format!("geodesic cell {cell} mm")));
        }
        Some(cell) => GoalField::new(maze, options.clearance_mm, cell),
        None => None,
    };
    let evaluator = Evaluator {
        model,
        maze,
        options,
        field,
    };
    let scored = evaluator.evaluate_all(&candidates, spec.steps);
    let clear = scored
        .iter()
        .filter(|s| s.as_ref().is_some_and(|s| s.fully_clear))
        .count();
    let reached = scored
        .iter()
        .filter(|s| s.as_ref().is_some_and(|s| s.distance <= maze.goal.radius))
        .count();
    let mut best: Option<(usize, &Scored)> = None;
    for (i, s) in scored.iter().enumerate() {
        if let Some(s) = s {
            if best.is_none_or(|(_, b)| s.score < b.score) {
                best = Some((i, s));
            }
        }
    }
    let Some((best_index, best_scored)) = best else {
        return Err(PlanError::NoClearPath {
            tried: spec.candidates,
        });
    };
    let shooting_distance = best_scored.distance;
    let (best_thetas, best_scored) = evaluator.refine(
        candidates[best_index].clone(),
        best_scored.clone(),
        &bounds,
        seed,
    );
    Ok(evaluator.build(
        &best_thetas,
        &best_scored,
        shooting_distance,
        spec.candidates,
        clear,
        reached,
    ))
}

/// The checks every planner makes: steps and candidates, the clearance, the proposals and
/// their jitter, and a start clear of the walls. Returns the model's bounds.
pub(crate) fn check_plan_inputs<M: PrimitiveModel + ?Sized>(
    model: &M,
    maze: &Maze,
    spec: &PlanSpec,
    clearance_mm: f64,
    proposals: Option<&[Vec<f64>]>,
    jitter: f64,
) -> Result<Vec<(f64, f64)>, PlanError> {
    if spec.steps == 0 {
        return Err(PlanError::NoSteps);
    }
    if spec.candidates == 0 {
        return Err(PlanError::NoCandidates);
    }
    if !(clearance_mm.is_finite() && clearance_mm >= 0.0) {
        return Err(PlanError::BadOption(format!("clearance {clearance_mm} mm")));
    }
    let bounds = checked_bounds(model)?;
    let start = Point2 {
        x: maze.start.x,
        y: maze.start.y,
    };
    if !path_clear(&[start], &maze.walls, clearance_mm) {
        return Err(PlanError::StartBlocked { clearance_mm });
    }
    if let Some(p) = proposals {
        if p.is_empty() || p.iter().any(|t| t.len() != bounds.len()) {
            return Err(PlanError::BadOption(
                "proposals must be non-empty, one value per parameter".into(),
            ));
        }
        if !(jitter.is_finite() && jitter >= 0.0) {
            return Err(PlanError::BadOption(format!("proposal jitter {jitter}")));
        }
    }
    Ok(bounds)
}

/// The random-shooting candidates: `spec.candidates` sequences of `spec.steps` parameter
/// vectors, drawn from `seed` (uniform in the bounds, or around the proposals).
pub(crate) fn draw_candidates(
    seed: u64,
    spec: &PlanSpec,
    bounds: &[(f64, f64)],
    proposals: Option<&[Vec<f64>]>,
    jitter: f64,
) -> Vec<Vec<Vec<f64>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..spec.candidates)
        .map(|_| {
            (0..spec.steps)
                .map(|_| draw_candidate(&mut rng, bounds, proposals, jitter))
                .collect()
        })
        .collect()
}

/// Local refinement shared by the planners: `rounds` Gaussian perturbations ([`perturb`]) of
/// the best steps so far, shrinking from 10% to 1% of each parameter's range; `score` rates a
/// trial (`None`: rejected) and it is kept when `better(trial, best)`.
pub(crate) fn refine_steps<S>(
    mut best: Vec<Vec<f64>>,
    mut best_score: S,
    bounds: &[(f64, f64)],
    rounds: usize,
    seed: u64,
    mut score: impl FnMut(&[Vec<f64>]) -> Option<S>,
    better: impl Fn(&S, &S) -> bool,
) -> (Vec<Vec<f64>>, S) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005E_ED0F_9A7E_u64);
    for round in 0..rounds {
        let fraction = 0.1 - 0.09 * round as f64 / rounds.max(1) as f64;
        let trial = perturb(&best, bounds, round, fraction, &mut rng);
        if let Some(s) = score(&trial) {
            if better(&s, &best_score) {
                best = trial;
                best_score = s;
            }
        }
    }
    (best, best_score)
}

/// One local-refinement proposal: Gaussian perturbations of `fraction` of each parameter's
/// range; even rounds perturb every step, odd rounds one step drawn at random (in many
/// dimensions a joint perturbation rarely improves). Shared by both planners so that they
/// draw from `rng` in the same order.
pub(crate) fn perturb(
    thetas: &[Vec<f64>],
    bounds: &[(f64, f64)],
    round: usize,
    fraction: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<f64>> {
    let only = (round % 2 == 1).then(|| rng.random_range(0..thetas.len()));
    thetas
        .iter()
        .enumerate()
        .map(|(k, theta)| {
            if only.is_some_and(|j| j != k) {
                return theta.clone();
            }
            theta
                .iter()
                .zip(bounds)
                .map(|(&v, &(lo, hi))| {
                    let z: f64 = rng.sample(StandardNormal);
                    (v + z * fraction * (hi - lo)).clamp(lo, hi)
                })
                .collect()
        })
        .collect()
}
