//! Refine while planning (issue 14, `plan { refine = k }`): spend `k` extra executions of the
//! chosen primitives, add what they did to g's data, refit and replan.
//!
//! Each round executes the current plan once, chained from the maze's start as it will run
//! open loop, so the steps it adds are the ones the plan depends on, measured in the
//! conditions that matter (a step that starts from a walking robot, not a settled one). The
//! executor is the caller's (the simulator, or a real robot), so this module stays free of
//! the simulator.

use super::{
    plan_risk_aware, LearnedPrimitives, PlanError, PrimitiveData, PrimitiveFitError, RiskOptions,
    RiskPlan, StepOutcome,
};
use crate::gp::GpConfig;
use crate::spec::{Maze, PlanSpec, Pose2};

#[derive(Debug, thiserror::Error)]
pub enum RefineError<E: std::error::Error + 'static> {
    #[error(transparent)]
    Fit(#[from] PrimitiveFitError),
    #[error("planning: {0}")]
    Plan(#[from] PlanError),
    #[error("executing the plan: {0}")]
    Execute(#[source] E),
    #[error("the executor returned {got} poses for a plan of {steps} steps (need steps + 1)")]
    Poses { got: usize, steps: usize },
}

/// The refined model and plan, with the plan of every round (round 0 = before refining).
#[derive(Debug, Clone)]
pub struct Refined {
    pub model: LearnedPrimitives,
    pub data: PrimitiveData,
    pub plan: RiskPlan,
    pub rounds: Vec<RiskPlan>,
}

/// The displacement from `a` to `b` in `a`'s frame (heading change unwrapped).
pub fn relative_step(a: Pose2, b: Pose2) -> StepOutcome {
    let (s, c) = a.heading.sin_cos();
    let (ex, ey) = (b.x - a.x, b.y - a.y);
    StepOutcome {
        dx: c * ex + s * ey,
        dy: -s * ex + c * ey,
        dheading: b.heading - a.heading,
    }
}

/// Fits g on `data`, plans, and `k` times: executes the plan (`execute(steps)` returns the
/// executed poses, the start first), adds its steps to the data, refits and replans (round
/// `r` plans with seed `seed + r`). `k = 0` is fit-and-plan.
#[allow(clippy::too_many_arguments)]
pub fn plan_refined<E, F>(
    data: &PrimitiveData,
    gp: &GpConfig,
    maze: &Maze,
    spec: &PlanSpec,
    seed: u64,
    options: &RiskOptions,
    k: usize,
    mut execute: F,
) -> Result<Refined, RefineError<E>>
where
    E: std::error::Error + 'static,
    F: FnMut(&[Vec<f64>]) -> Result<Vec<Pose2>, E>,
{
    let mut data = data.clone();
    let mut model = LearnedPrimitives::fit(&data, gp)?;
    let mut plan = plan_risk_aware(&model, maze, spec, seed, options)?;
    let mut rounds = vec![plan.clone()];
    for round in 1..=k {
        let steps = plan.plan.steps.clone();
        let poses = execute(&steps).map_err(RefineError::Execute)?;
        if poses.len() != steps.len() + 1 {
            return Err(RefineError::Poses {
                got: poses.len(),
                steps: steps.len(),
            });
        }
        data.extend(
            steps
                .iter()
                .zip(poses.windows(2))
                .map(|(theta, w)| (theta.clone(), relative_step(w[0], w[1]))),
        );
        model = LearnedPrimitives::fit(&data, gp)?;
        plan = plan_risk_aware(&model, maze, spec, seed.wrapping_add(round as u64), options)?;
        rounds.push(plan.clone());
    }
    Ok(Refined {
        model,
        data,
        plan,
        rounds,
    })
}
