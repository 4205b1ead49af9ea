//! The maze stage: θ of the data experiment → the CPG of one executed step.

use super::*;

/// θ (display units, the data experiment's parameter order) → the CPG of one step.
pub(super) struct StepMapper {
    pub(super) evaluator: HexapodEvaluator,
    pub(super) names: Vec<String>,
    pub(super) robot: RobotSpec,
    pub(super) gait: Gait,
    pub(super) experiment: Experiment,
}

impl StepMapper {
    pub(super) fn new(experiment: &Experiment, gait: usize) -> Result<Self, MazeError> {
        let EvaluatorSpec::Hexapod(robot) = &experiment.evaluator else {
            return Err(MazeError::Unsupported(format!(
                "the data experiment '{}' does not run the built-in hexapod",
                experiment.name
            )));
        };
        let gait = experiment
            .gaits
            .get(gait)
            .cloned()
            .ok_or_else(|| MazeError::Unsupported("the data experiment has no gait".into()))?;
        let evaluator = Self::evaluator_for(robot, &gait, experiment)?;
        Ok(StepMapper {
            evaluator,
            names: experiment.params.iter().map(|p| p.name.clone()).collect(),
            robot: robot.clone(),
            gait,
            experiment: experiment.clone(),
        })
    }

    pub(super) fn evaluator_for(
        robot: &RobotSpec,
        gait: &Gait,
        experiment: &Experiment,
    ) -> Result<HexapodEvaluator, MazeError> {
        HexapodEvaluator::new(
            robot,
            gait,
            experiment.trial_seconds,
            &experiment.params,
            experiment.context.as_ref(),
        )
        .map_err(|e| MazeError::Sim(e.to_string()))
    }

    /// A fresh evaluator of the data experiment (flat ground, its trial length).
    pub(super) fn flat_evaluator(&self) -> Result<HexapodEvaluator, MazeError> {
        Self::evaluator_for(&self.robot, &self.gait, &self.experiment)
    }

    pub(super) fn values(&self, theta: &[f64]) -> Values {
        self.names
            .iter()
            .cloned()
            .zip(theta.iter().copied())
            .collect()
    }

    pub(super) fn cpg(&self, theta: &[f64]) -> Result<crate::cpg::CpgParams, MazeError> {
        let input = TrialInput {
            trial: 0,
            params: self.values(theta),
            context: Values::new(),
        };
        self.evaluator
            .cpg_params(&input)
            .map_err(|e| MazeError::Sim(e.to_string()))
    }
}
