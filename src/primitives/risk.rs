//! Risk-aware shooting planner (issue 14): a candidate sequence of primitives is scored by
//! the probability that, executed open loop, it ends inside the goal and clears every wall.
//!
//! Uncertainty is propagated through the chained primitives by sampling: each of `particles`
//! particles draws every step from the model's predictive distribution (mean ± sd per output,
//! independent Gaussians; heading change included, so heading errors swing later steps), and
//! walks the sampled arcs from the start. A particle fails at its first sampled arc that comes
//! within the clearance of a wall. The standard normal draws are the same for every
//! candidate (common random numbers), so candidates are compared on the same luck and the
//! result is a deterministic function of the seed.
//!
//! Every prefix of a candidate is a plan. A prefix of `L` steps is ranked by, in order:
//! 1. the chance constraint: the fraction of particles that touched a wall within its `L`
//!    steps is at most [`RiskOptions::risk`];
//! 2. more particles inside the goal (and clear) after step `L`: the success probability;
//! 3. fewer steps (among equally likely sequences, the shorter one);
//! 4. a lower expected distance to the goal round the walls (the geodesic field of
//!    `field.rs`; a failed particle counts as the field's largest value), which orders the
//!    candidates that nobody reaches, so that the search still makes progress.
//!
//! With proposals and no jitter (a library of trials' θ) a beam search runs beside the
//! shooting: from the start, the best [`RiskOptions::beam_width`] prefixes are each extended by
//! every library entry, one step at a time, ranked as above (`beam_search`; its width is cut
//! so it walks no more particle steps than the shooting does). Random shooting rarely strings
//! together the seven or eight right steps of a long maze, and the beam follows the geodesic
//! cost step by step. The better of the two (by the ranking above) is refined locally: with
//! a library by swapping one step for another library entry per round, so every step stays one
//! the model has seen; else by perturbation (as [`super::plan_with`] does).
//! The reported probabilities are re-estimated for the chosen plan on
//! [`RiskOptions::evaluation_particles`] fresh particles (a separate stream), so they are not
//! biased upwards by the selection.

use super::field::GoalField;
use super::geometry::{arc_sagitta, compose, path_clear, position_sd, propagate, step_arc};
use super::planner::{check_plan_inputs, draw_candidates};
use super::{Plan, PlanError, PrimitiveModel, StepPrediction, FOOTPRINT_RADIUS_MM};
use crate::spec::{Maze, PlanSpec, Point2, Pose2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use std::cmp::Ordering;

/// Risk-aware planner settings (the spec's `plan { steps, candidates }` give the rest).
#[derive(Debug, Clone, PartialEq)]
pub struct RiskOptions {
    /// Acceptable probability of touching a wall (chance constraint), in [0, 1]. Default
    /// 0.05; 1 turns the constraint off (pure success probability).
    pub risk: f64,
    /// Particles per candidate during the search. Default 32.
    pub particles: usize,
    /// Fresh particles for the chosen plan's reported probabilities. Default 2000.
    pub evaluation_particles: usize,
    /// Minimum distance between a particle's body centre path and any wall (mm).
    pub clearance_mm: f64,
    /// Polyline segments per step arc for the wall check.
    pub arc_segments: usize,
    /// Local perturbation rounds on the best candidate (0: none).
    pub refine_rounds: usize,
    /// With a library (proposals without jitter): the width of the beam search that extends
    /// the best prefixes one library step at a time (0: none). Default 16.
    pub beam_width: usize,
    /// Cell size (mm) of the geodesic distance field used to order unlikely candidates.
    pub geodesic_cell_mm: f64,
    /// Candidate steps drawn round these θ (jittered), else uniformly; see
    /// [`super::PlanOptions::proposals`].
    pub proposals: Option<Vec<Vec<f64>>>,
    /// Jitter of a proposed step, a fraction of each parameter's range. 0 with proposals: the
    /// steps are the proposals themselves (a library), and the refinement swaps library
    /// entries instead of perturbing steps off them.
    pub proposal_jitter: f64,
}

impl Default for RiskOptions {
    fn default() -> Self {
        Self {
            risk: 0.05,
            particles: 32,
            evaluation_particles: 2000,
            clearance_mm: FOOTPRINT_RADIUS_MM,
            arc_segments: 4,
            refine_rounds: 200,
            beam_width: 16,
            geodesic_cell_mm: 2.5,
            proposals: None,
            proposal_jitter: 0.05,
        }
    }
}

/// A risk-aware plan: the plan (mean path, propagated sd, for figures and execution) and its
/// predicted probabilities.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RiskPlan {
    pub plan: Plan,
    /// P(ends inside the goal and touches no wall), on fresh particles.
    pub success_probability: f64,
    /// P(touches no wall).
    pub clear_probability: f64,
    /// P(ends inside the goal), walls ignored.
    pub goal_probability: f64,
    /// The success probability the search saw (on its own particles; optimistic).
    pub search_success_probability: f64,
    /// The risk level the plan was made for, and whether the chosen plan meets it.
    pub risk: f64,
    pub meets_risk: bool,
    pub particles: usize,
    pub evaluation_particles: usize,
}

/// The value of one prefix (see the module docs), larger is better via [`Value::better`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Value {
    len: usize,
    feasible: bool,
    success: usize,
    cost: f64,
}

impl Value {
    fn cmp_key(&self, other: &Self) -> Ordering {
        let by_len = if self.success > 0 {
            other.len.cmp(&self.len)
        } else {
            Ordering::Equal
        };
        self.feasible
            .cmp(&other.feasible)
            .then(self.success.cmp(&other.success))
            .then(by_len)
            .then(other.cost.total_cmp(&self.cost))
    }

    fn better(&self, other: &Self) -> bool {
        self.cmp_key(other) == Ordering::Greater
    }
}

/// Particle outcomes of one candidate's prefixes.
struct Tally {
    /// Per prefix length `L = 1..`: (particles alive, alive and inside the goal, mean cost).
    prefixes: Vec<(usize, usize, f64)>,
    /// Particles that ended each prefix inside the goal, walls ignored.
    in_goal_ignoring_walls: Vec<usize>,
}

struct Scorer<'a, M: ?Sized> {
    model: &'a M,
    maze: &'a Maze,
    options: &'a RiskOptions,
    field: Option<GoalField>,
    /// Cost of a failed particle.
    fail_cost: f64,
}

impl<'a, M: PrimitiveModel + ?Sized> Scorer<'a, M> {
    fn new(model: &'a M, maze: &'a Maze, options: &'a RiskOptions) -> Self {
        let field = GoalField::new(maze, options.clearance_mm, options.geodesic_cell_mm);
        let start_cost = {
            let goal = maze.goal.center;
            (maze.start.x - goal.x).hypot(maze.start.y - goal.y)
        };
        let mut scorer = Scorer {
            model,
            maze,
            options,
            field,
            fail_cost: f64::INFINITY,
        };
        // A failed particle costs more than any position that stays clear.
        scorer.fail_cost = 2.0 * scorer.to_goal(maze.start).max(start_cost) + 1000.0;
        scorer
    }

    fn to_goal(&self, p: Pose2) -> f64 {
        let goal = self.maze.goal.center;
        let d = (p.x - goal.x).hypot(p.y - goal.y);
        match &self.field {
            Some(f) => f.distance(Point2 { x: p.x, y: p.y }, d),
            None => d,
        }
    }

    fn in_goal(&self, p: Pose2) -> bool {
        let goal = self.maze.goal.center;
        (p.x - goal.x).hypot(p.y - goal.y) <= self.maze.goal.radius
    }

    fn arc_clear(&self, pose: Pose2, step: &StepPrediction) -> bool {
        let arc = step_arc(pose, step, self.options.arc_segments);
        let margin = self.options.clearance_mm + arc_sagitta(step, self.options.arc_segments);
        path_clear(&arc, &self.maze.walls, margin)
    }

    /// Walks every particle through `steps` (predictions of one candidate) with the normal
    /// draws `z[particle][step]`.
    fn tally(&self, steps: &[StepPrediction], z: &[Vec<[f64; 3]>]) -> Tally {
        let n = z.len();
        let mut poses = vec![self.maze.start; n];
        let mut free = vec![self.maze.start; n];
        let mut alive = vec![true; n];
        let mut prefixes = Vec::with_capacity(steps.len());
        let mut in_goal_ignoring_walls = Vec::with_capacity(steps.len());
        for (k, step) in steps.iter().enumerate() {
            if !step.is_valid() {
                break;
            }
            let (sx, sy, sh) = (
                step.var_dx.sqrt(),
                step.var_dy.sqrt(),
                step.var_dheading.sqrt(),
            );
            let mut alive_n = 0;
            let mut success = 0;
            let mut goal_n = 0;
            let mut cost = 0.0;
            for s in 0..n {
                let [a, b, c] = z[s][k];
                let sample = StepPrediction {
                    dx: step.dx + sx * a,
                    dy: step.dy + sy * b,
                    dheading: step.dheading + sh * c,
                    ..StepPrediction::default()
                };
                free[s] = compose(free[s], &sample);
                if self.in_goal(free[s]) {
                    goal_n += 1;
                }
                if alive[s] {
                    if self.arc_clear(poses[s], &sample) {
                        poses[s] = compose(poses[s], &sample);
                    } else {
                        alive[s] = false;
                    }
                }
                if alive[s] {
                    alive_n += 1;
                    if self.in_goal(poses[s]) {
                        success += 1;
                    }
                    cost += self.to_goal(poses[s]).min(self.fail_cost);
                } else {
                    cost += self.fail_cost;
                }
            }
            prefixes.push((alive_n, success, cost / n.max(1) as f64));
            in_goal_ignoring_walls.push(goal_n);
        }
        Tally {
            prefixes,
            in_goal_ignoring_walls,
        }
    }

    /// The best prefix of a candidate under the particles `z`.
    fn best_prefix(&self, thetas: &[Vec<f64>], z: &[Vec<[f64; 3]>]) -> Option<Value> {
        let steps = self.model.predict_batch(thetas);
        self.prefix_values(&steps, z)
            .into_iter()
            .fold(None, |best: Option<Value>, v| match best {
                Some(b) if !v.better(&b) => Some(b),
                _ => Some(v),
            })
    }

    /// The value of every prefix of the predicted `steps` under the particles `z`.
    fn prefix_values(&self, steps: &[StepPrediction], z: &[Vec<[f64; 3]>]) -> Vec<Value> {
        let tally = self.tally(steps, z);
        let n = z.len().max(1);
        let allowed = (self.options.risk * n as f64 + 1e-9).floor() as usize;
        tally
            .prefixes
            .iter()
            .enumerate()
            .map(|(k, &(alive, success, cost))| Value {
                len: k + 1,
                feasible: n - alive.min(n) <= allowed,
                success,
                cost,
            })
            .collect()
    }
}

/// Standard normal draws `[particle][step]`, one triple per (particle, step).
fn normals(rng: &mut ChaCha8Rng, particles: usize, steps: usize) -> Vec<Vec<[f64; 3]>> {
    (0..particles)
        .map(|_| {
            (0..steps)
                .map(|_| {
                    [
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                    ]
                })
                .collect()
        })
        .collect()
}

fn check_options(options: &RiskOptions) -> Result<(), PlanError> {
    let bad = |what: String| Err(PlanError::BadOption(what));
    if !(options.risk.is_finite() && (0.0..=1.0).contains(&options.risk)) {
        return bad(format!("risk {} (must be in [0, 1])", options.risk));
    }
    if options.particles == 0 || options.evaluation_particles == 0 {
        return bad("particles must be at least 1".into());
    }
    if !(options.clearance_mm.is_finite() && options.clearance_mm >= 0.0) {
        return bad(format!("clearance {} mm", options.clearance_mm));
    }
    if !(options.geodesic_cell_mm.is_finite() && options.geodesic_cell_mm > 0.0) {
        return bad(format!("geodesic cell {} mm", options.geodesic_cell_mm));
    }
    if !(options.proposal_jitter.is_finite() && options.proposal_jitter >= 0.0) {
        return bad(format!("proposal jitter {}", options.proposal_jitter));
    }
    Ok(())
}

/// Plans up to `spec.steps` primitives from `spec.candidates` random sequences, maximising
/// the probability of reaching the goal without touching a wall (module docs).
pub fn plan_risk_aware<M: PrimitiveModel + ?Sized>(
    model: &M,
    maze: &Maze,
    spec: &PlanSpec,
    seed: u64,
    options: &RiskOptions,
) -> Result<RiskPlan, PlanError> {
    check_options(options)?;
    let proposals = options.proposals.as_deref();
    let bounds = check_plan_inputs(
        model,
        maze,
        spec,
        options.clearance_mm,
        proposals,
        options.proposal_jitter,
    )?;
    let candidates = draw_candidates(seed, spec, &bounds, proposals, options.proposal_jitter);
    let scorer = Scorer::new(model, maze, options);
    let mut noise_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0C0F_FEE0_5EED_u64);
    let z = normals(&mut noise_rng, options.particles, spec.steps);
    let search = best_candidate(&scorer, &candidates, &z)?;
    let (mut start_thetas, mut start_value) = (candidates[search.index].clone(), search.value);
    if let (Some(library), 0.0) = (proposals, options.proposal_jitter) {
        let budget = spec.candidates.saturating_mul(spec.steps);
        if let Some((thetas, value)) = beam_search(&scorer, library, spec.steps, budget, &z) {
            if value.better(&start_value) {
                (start_thetas, start_value) = (thetas, value);
            }
        }
    }
    let (best_thetas, best_value) = refine(&scorer, &bounds, start_thetas, start_value, &z, seed);

    // Fresh particles for the reported probabilities.
    let mut eval_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0E7A_1CA7_E5EE_u64);
    let z_eval = normals(
        &mut eval_rng,
        options.evaluation_particles,
        best_thetas.len(),
    );
    let steps = model.predict_batch(&best_thetas);
    let tally = scorer.tally(&steps, &z_eval);
    let n = options.evaluation_particles as f64;
    let (alive, success, _) = tally.prefixes.last().copied().unwrap_or((0, 0, 0.0));
    let in_goal = tally.in_goal_ignoring_walls.last().copied().unwrap_or(0);
    let plan = mean_plan(
        maze,
        &best_thetas,
        &steps,
        options.arc_segments,
        spec.candidates,
        search.clear,
        search.reached,
    );
    Ok(RiskPlan {
        plan,
        success_probability: success as f64 / n,
        clear_probability: alive as f64 / n,
        goal_probability: in_goal as f64 / n,
        search_success_probability: best_value.success as f64 / options.particles as f64,
        risk: options.risk,
        meets_risk: 1.0 - alive as f64 / n <= options.risk,
        particles: options.particles,
        evaluation_particles: options.evaluation_particles,
    })
}

/// The best candidate under the search particles, and how many were clear or reached the goal.
struct Search {
    index: usize,
    value: Value,
    clear: usize,
    reached: usize,
}

fn best_candidate<M: PrimitiveModel + ?Sized>(
    scorer: &Scorer<'_, M>,
    candidates: &[Vec<Vec<f64>>],
    z: &[Vec<[f64; 3]>],
) -> Result<Search, PlanError> {
    let values: Vec<Option<Value>> = candidates
        .par_iter()
        .map(|c| scorer.best_prefix(c, z))
        .collect();
    let mut best: Option<(usize, Value)> = None;
    for (i, v) in values.iter().enumerate() {
        if let Some(v) = v {
            if best.is_none_or(|(_, b)| v.better(&b)) {
                best = Some((i, *v));
            }
        }
    }
    let Some((index, value)) = best else {
        return Err(PlanError::NonFiniteModel {
            tried: candidates.len(),
        });
    };
    let count = |keep: fn(&Value) -> bool| {
        values
            .iter()
            .filter(|v| v.is_some_and(|v| keep(&v)))
            .count()
    };
    Ok(Search {
        index,
        value,
        clear: count(|v| v.feasible),
        reached: count(|v| v.success > 0),
    })
}

/// Beam search over a library of steps: from the start, every prefix in the beam is extended
/// by every library entry, and the [`RiskOptions::beam_width`] best extensions (by
/// [`Value`], ties in library order) are kept, to `depth` steps. Random shooting rarely
/// strings together the seven or eight right steps a long maze needs; the beam follows the
/// geodesic cost to the goal step by step. Its width is cut so that it walks at most
/// `budget` particle steps per particle (the shooting walks `candidates × steps`), and no
/// beam runs when even a width of 1 would walk more. Returns the best prefix seen, valued by
/// [`Scorer::best_prefix`] as the shooting candidates are.
fn beam_search<M: PrimitiveModel + ?Sized>(
    scorer: &Scorer<'_, M>,
    library: &[Vec<f64>],
    depth: usize,
    budget: usize,
    z: &[Vec<[f64; 3]>],
) -> Option<(Vec<Vec<f64>>, Value)> {
    // One beam member costs library × (1 + 2 + … + depth) steps walked.
    let per_member = library
        .len()
        .saturating_mul(depth.saturating_mul(depth + 1) / 2);
    let width = scorer
        .options
        .beam_width
        .min(budget.checked_div(per_member).unwrap_or(0));
    if width == 0 || library.is_empty() || depth == 0 {
        return None;
    }
    let predicted = scorer.model.predict_batch(library);
    let mut beam: Vec<Vec<usize>> = vec![Vec::new()];
    let mut best: Option<(Vec<usize>, Value)> = None;
    for _ in 0..depth {
        let extensions: Vec<Vec<usize>> = beam
            .iter()
            .flat_map(|prefix| {
                (0..library.len()).map(move |i| {
                    let mut next = prefix.clone();
                    next.push(i);
                    next
                })
            })
            .collect();
        let values: Vec<Option<Value>> = extensions
            .par_iter()
            .map(|seq| {
                let steps: Vec<StepPrediction> = seq.iter().map(|&i| predicted[i]).collect();
                scorer.prefix_values(&steps, z).last().copied()
            })
            .collect();
        let mut ranked: Vec<(usize, Value)> = values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.map(|v| (i, v)))
            .collect();
        // Best first; a stable sort keeps ties in the order they were generated.
        ranked.sort_by(|a, b| b.1.cmp_key(&a.1));
        if let Some(&(i, v)) = ranked.first() {
            if best.as_ref().is_none_or(|(_, b)| v.better(b)) {
                best = Some((extensions[i].clone(), v));
            }
        }
        beam = ranked
            .iter()
            .take(width)
            .map(|&(i, _)| extensions[i].clone())
            .collect();
        if beam.is_empty() {
            break;
        }
    }
    let (seq, _) = best?;
    let thetas: Vec<Vec<f64>> = seq.iter().map(|&i| library[i].clone()).collect();
    let value = scorer.best_prefix(&thetas, z)?;
    Some((thetas, value))
}

/// Local refinement ([`super::planner::refine_steps`]) under the search particles; returns
/// the steps cut to the best prefix, and its value.
fn refine<M: PrimitiveModel + ?Sized>(
    scorer: &Scorer<'_, M>,
    bounds: &[(f64, f64)],
    best_thetas: Vec<Vec<f64>>,
    best_value: Value,
    z: &[Vec<[f64; 3]>],
    seed: u64,
) -> (Vec<Vec<f64>>, Value) {
    if let (Some(library), 0.0) = (&scorer.options.proposals, scorer.options.proposal_jitter) {
        return refine_in_library(scorer, library, best_thetas, best_value, z, seed);
    }
    let (mut thetas, value) = super::planner::refine_steps(
        best_thetas,
        best_value,
        bounds,
        scorer.options.refine_rounds,
        seed,
        |trial| scorer.best_prefix(trial, z),
        |a, b| a.better(b),
    );
    thetas.truncate(value.len);
    (thetas, value)
}

/// Local refinement that stays in the library of proposed steps (proposals without jitter):
/// each round replaces one step, drawn at random, of the best sequence so far by a random
/// library entry, and keeps the change when its best prefix is better. A step may be
/// replaced beyond the best prefix, so a sequence can grow. Returns the steps cut to the best
/// prefix, and its value.
fn refine_in_library<M: PrimitiveModel + ?Sized>(
    scorer: &Scorer<'_, M>,
    library: &[Vec<f64>],
    mut best: Vec<Vec<f64>>,
    mut best_value: Value,
    z: &[Vec<[f64; 3]>],
    seed: u64,
) -> (Vec<Vec<f64>>, Value) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0011_B7A7_E5EE_u64);
    if !library.is_empty() && !best.is_empty() {
        for _ in 0..scorer.options.refine_rounds {
            let mut trial = best.clone();
            let k = rng.random_range(0..trial.len());
            trial[k] = library[rng.random_range(0..library.len())].clone();
            if let Some(v) = scorer.best_prefix(&trial, z) {
                if v.better(&best_value) {
                    best = trial;
                    best_value = v;
                }
            }
        }
    }
    best.truncate(best_value.len);
    (best, best_value)
}

/// The chosen steps' mean path with first-order propagated sd (for figures and execution).
fn mean_plan(
    maze: &Maze,
    thetas: &[Vec<f64>],
    steps: &[StepPrediction],
    arc_segments: usize,
    tried: usize,
    clear: usize,
    reached: usize,
) -> Plan {
    let mut pose = maze.start;
    let mut cov = [[0.0; 3]; 3];
    let mut predicted = vec![pose];
    let mut predicted_sd_mm = vec![0.0];
    let mut path = vec![Point2 {
        x: pose.x,
        y: pose.y,
    }];
    for step in steps {
        path.extend(step_arc(pose, step, arc_segments).into_iter().skip(1));
        (pose, cov) = propagate(pose, &cov, step);
        predicted.push(pose);
        predicted_sd_mm.push(position_sd(&cov));
    }
    let goal = maze.goal.center;
    let distance = (pose.x - goal.x).hypot(pose.y - goal.y);
    Plan {
        steps: thetas.to_vec(),
        predicted,
        predicted_sd_mm,
        path,
        predicted_goal_distance_mm: distance,
        shooting_goal_distance_mm: distance,
        reached_goal: distance <= maze.goal.radius,
        score: 0.0,
        candidates_tried: tried,
        candidates_clear: clear,
        candidates_reached_goal: reached,
    }
}
