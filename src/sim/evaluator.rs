//! [`HexapodEvaluator`]: the built-in robot as an [`Evaluator`]. Maps a spec's parameter and
//! context names onto the CPG and the terrain, caches one settled robot per incline, and
//! reports the metrics of [`super::metrics`].
//!
//! Parameters (display values × `unit.scale()` → canonical): `freq` (rad/s), `phase` (rad),
//! `amp_l`, `amp_r`, `amp` (both sides; 0..1 of travel), and for a free gait the six leg-phase
//! parameters it names (rad). A parameter a trial does not give keeps its default
//! ([`DEFAULT_FREQ`], phase 0, amplitude 1: a straight tripod-like walk at 4 Hz).
//! Contexts: `slope` (angle; sets the incline when the terrain is `incline(slope)`),
//! `target`, `target_x`, `target_y` (passed through: they do not change the physics).
//! Robot overrides: every [`super::RobotModel`] field by name, plus `dt` (s), `substeps` and
//! `fail_on_fall` (1 = a fall is a failed trial).

use std::collections::BTreeMap;

use crate::cpg::CpgParams;
use crate::eval::{Evaluator, TrialFailure, TrialInput, TrialOutput};
use crate::spec;

use super::terrain::mm_to_sim;
use super::trial::{Hexapod, TrialSetup};
use super::SimError;

/// Default oscillator rate: 4 Hz, rad/s.
pub const DEFAULT_FREQ: f64 = 4.0 * std::f64::consts::TAU;

/// What a parameter name drives.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Freq,
    Phase,
    AmpLeft,
    AmpRight,
    AmpBoth,
    LegPhase(usize),
}

#[derive(Debug, Clone, PartialEq)]
enum Slope {
    Fixed(f64),
    Context { name: String, scale: f64 },
}

/// The built-in simulated hexapod.
pub struct HexapodEvaluator {
    base: TrialSetup,
    start: (f64, f64, f64),
    slope: Slope,
    leg_phases: [f64; 6],
    params: Vec<(String, Target, f64)>,
    trial_seconds: f64,
    /// Settled robots by incline (radians, bit pattern), built on first use.
    cache: BTreeMap<u64, Hexapod>,
}

impl HexapodEvaluator {
    /// Resolves names and units; unknown parameter, context or override names are errors.
    pub fn new(
        robot: &spec::RobotSpec,
        gait: &spec::Gait,
        trial_seconds: f64,
        params: &[spec::Param],
        context: Option<&spec::ContextSpec>,
    ) -> Result<Self, SimError> {
        if robot.model != "hexapod" {
            return Err(SimError::UnknownModel(robot.model.clone()));
        }
        if !(trial_seconds.is_finite() && trial_seconds > 0.0) {
            return Err(SimError::BadTrialLength(trial_seconds));
        }
        let (leg_phases, free_names) = match gait {
            spec::Gait::Table { phases, .. } => (*phases, None),
            spec::Gait::Free { phase_params, .. } => ([0.0; 6], Some(phase_params)),
        };
        let mut resolved = Vec::with_capacity(params.len());
        for param in params {
            let target = match param.name.as_str() {
                "freq" => Target::Freq,
                "phase" => Target::Phase,
                "amp_l" => Target::AmpLeft,
                "amp_r" => Target::AmpRight,
                "amp" => Target::AmpBoth,
                other => match free_names.and_then(|n| n.iter().position(|p| p == other)) {
                    Some(leg) => Target::LegPhase(leg),
                    None => return Err(SimError::UnknownParam(other.to_string())),
                },
            };
            resolved.push((param.name.clone(), target, param.unit.scale()));
        }
        let mut walls = Vec::new();
        let mut start = (0.0, 0.0, 0.0);
        let mut slope = Slope::Fixed(0.0);
        match &robot.terrain {
            spec::Terrain::Flat => {}
            spec::Terrain::Incline(spec::Quantity::Fixed(angle)) => slope = Slope::Fixed(*angle),
            spec::Terrain::Incline(spec::Quantity::Context(name)) => {
                let dim = context
                    .and_then(|c| c.dims.iter().find(|d| &d.name == name))
                    .ok_or_else(|| SimError::UnknownContext(name.clone()))?;
                slope = Slope::Context {
                    name: name.clone(),
                    scale: dim.unit.scale(),
                };
            }
            spec::Terrain::Maze(maze) => {
                walls = maze.walls.clone();
                start = (
                    mm_to_sim(maze.start.x),
                    mm_to_sim(maze.start.y),
                    maze.start.heading,
                );
            }
        }
        if let Some(context) = context {
            for dim in &context.dims {
                let known = matches!(
                    dim.name.as_str(),
                    "slope" | "target" | "target_x" | "target_y"
                ) || matches!(&slope, Slope::Context { name, .. } if name == &dim.name);
                if !known {
                    return Err(SimError::UnknownContext(dim.name.clone()));
                }
            }
        }
        // `slope` as a context always sets the incline, even if the terrain was written flat.
        if let (Slope::Fixed(_), Some(dim)) = (
            &slope,
            context.and_then(|c| c.dims.iter().find(|d| d.name == "slope")),
        ) {
            slope = Slope::Context {
                name: dim.name.clone(),
                scale: dim.unit.scale(),
            };
        }
        Ok(HexapodEvaluator {
            base: TrialSetup::from_overrides(&robot.overrides, walls)?,
            start,
            slope,
            leg_phases,
            params: resolved,
            trial_seconds,
            cache: BTreeMap::new(),
        })
    }

    /// CPG parameters of a trial (canonical units).
    pub fn cpg_params(&self, input: &TrialInput) -> Result<CpgParams, TrialFailure> {
        let mut p = CpgParams::symmetric(DEFAULT_FREQ, 0.0, 1.0, self.leg_phases);
        for (name, target, scale) in &self.params {
            let Some(&display) = input.params.get(name) else {
                continue;
            };
            let value = display * scale;
            if !value.is_finite() {
                return Err(TrialFailure::Reported(format!(
                    "parameter '{name}' = {display} is not finite"
                )));
            }
            match target {
                Target::Freq => p.freq = value,
                Target::Phase => p.phase = value,
                Target::AmpLeft => p.amp_left = value,
                Target::AmpRight => p.amp_right = value,
                Target::AmpBoth => {
                    p.amp_left = value;
                    p.amp_right = value;
                }
                Target::LegPhase(leg) => p.leg_phases[*leg] = value,
            }
        }
        Ok(p)
    }

    /// Incline of a trial, radians.
    fn slope(&self, input: &TrialInput) -> Result<f64, TrialFailure> {
        match &self.slope {
            Slope::Fixed(angle) => Ok(*angle),
            Slope::Context { name, scale } => {
                let display = input.context.get(name).copied().ok_or_else(|| {
                    TrialFailure::Reported(format!("context '{name}' missing from the trial"))
                })?;
                let angle = display * scale;
                if angle.is_finite() {
                    Ok(angle)
                } else {
                    Err(TrialFailure::Reported(format!(
                        "context '{name}' = {display} is not finite"
                    )))
                }
            }
        }
    }

    /// Runs a trial and returns its full result (trajectory included).
    pub fn run(&mut self, input: &TrialInput) -> Result<super::TrialResult, TrialFailure> {
        let params = self.cpg_params(input)?;
        let slope = self.slope(input)?;
        let key = slope.to_bits();
        if !self.cache.contains_key(&key) {
            let mut setup = self.base.clone();
            setup.terrain.slope = slope;
            let hexapod = Hexapod::new_at(&setup, self.start).map_err(|e| match e {
                SimError::Diverged(why) => TrialFailure::Diverged(why),
                other => TrialFailure::Crashed(other.to_string()),
            })?;
            self.cache.insert(key, hexapod);
        }
        let hexapod = self
            .cache
            .get(&key)
            .ok_or_else(|| TrialFailure::Crashed("settled robot cache".into()))?;
        hexapod.simulate(&params, self.trial_seconds)
    }
}

impl Evaluator for HexapodEvaluator {
    fn evaluate(&mut self, input: &TrialInput) -> Result<TrialOutput, TrialFailure> {
        let result = self.run(input)?;
        Ok(TrialOutput {
            metrics: result.metrics.to_values(),
        })
    }
}
