//! Trial runners: a settled [`Hexapod`] cloned per trial, single trials and maze sequences.

use crate::cpg::{Cpg, CpgConfig, CpgParams};
use crate::eval::TrialFailure;
use crate::spec;

use super::metrics::{Metrics, PoseSample, Recorder};
use super::robot::RobotModel;
use super::terrain::{mm_to_sim, sim_to_mm, TerrainSetup};
use super::transition::{Recentre, Transition, RECENTRE_SECONDS};
use super::world::{Controller, LegSetpoint, Stepping, World};
use super::SimError;

/// Everything physical about a trial except the controller.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialSetup {
    pub model: RobotModel,
    pub terrain: TerrainSetup,
    pub stepping: Stepping,
    /// A fall is a [`TrialFailure::Fell`] (else it is only reported as `fell = 1`).
    pub fail_on_fall: bool,
}

impl TrialSetup {
    /// The setup a spec's `robot hexapod { ... }` overrides describe, on flat ground with
    /// `walls`: `dt`, `substeps` and `fail_on_fall` set the stepping and the fall policy, every
    /// other name is a [`RobotModel`] constant (unknown names are errors).
    pub fn from_overrides(
        overrides: &std::collections::BTreeMap<String, f64>,
        walls: Vec<spec::Segment>,
    ) -> Result<Self, SimError> {
        let mut model_overrides = std::collections::BTreeMap::new();
        let mut stepping = Stepping::default();
        let mut fail_on_fall = false;
        for (name, &value) in overrides {
            match name.as_str() {
                "dt" => stepping.dt = value,
                "substeps" if (1.0..=64.0).contains(&value) => {
                    stepping.substeps = value.round() as usize
                }
                "substeps" => {
                    return Err(SimError::BadOverride {
                        name: name.clone(),
                        value,
                    })
                }
                "fail_on_fall" => fail_on_fall = value != 0.0,
                _ => {
                    model_overrides.insert(name.clone(), value);
                }
            }
        }
        Ok(TrialSetup {
            model: RobotModel::with_overrides(&model_overrides)?,
            terrain: TerrainSetup { slope: 0.0, walls },
            stepping,
            fail_on_fall,
        })
    }

    /// Flat ground, default model and stepping.
    pub fn flat() -> Self {
        TrialSetup::default()
    }
    /// An incline of `slope` radians (uphill = +x).
    pub fn incline(slope: f64) -> Self {
        TrialSetup {
            terrain: TerrainSetup {
                slope,
                walls: Vec::new(),
            },
            ..TrialSetup::default()
        }
    }
}

/// The outcome of one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    pub metrics: Metrics,
    /// Body poses at 60 Hz in the start frame (real mm, rad), from t = 0.
    pub trajectory: Vec<PoseSample>,
    /// Fraction of steps the chassis is carried by its legs: at least one foot on the ground
    /// (contact gap ≤ 0.02 mm real) and the chassis off it, i.e. neither airborne nor sitting.
    pub feet_down_fraction: f64,
    /// Fraction of steps with at least three feet on the ground (static support).
    pub three_feet_fraction: f64,
    /// Mean number of feet on the ground.
    pub mean_feet_down: f64,
    pub max_tilt_deg: f64,
    pub wall_contacts: usize,
}

/// The outcome of a sequence of controllers run back to back (maze execution).
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceResult {
    /// Body poses at 60 Hz in the WORLD frame (real mm, rad; heading = start heading + change).
    pub trajectory: Vec<PoseSample>,
    pub wall_contacts: usize,
    /// The poses between steps (world frame, real mm, rad): the settled start, then the pose
    /// after each step and its transition ([`Transition`]); never empty.
    pub step_poses: Vec<spec::Pose2>,
    pub fell: bool,
}

impl SequenceResult {
    /// The settled body's pose the first step starts from: the requested start moved by
    /// settling (about 1 mm forward for the default model). A step's displacement is measured
    /// from here, as a single trial's is from its settled start.
    pub fn start_pose(&self) -> spec::Pose2 {
        self.step_poses[0]
    }

    /// The pose after the last step and its transition (the start when there are none).
    pub fn end_pose(&self) -> spec::Pose2 {
        self.step_poses[self.step_poses.len() - 1]
    }
}

/// Settling posture and time: legs fully down (the CPG's stance hold at amplitude 1), stride
/// centred; long enough to come to rest. Settling lower would launch the body at the start of
/// every full-amplitude trial (extending 3 m/s under a 2000 N limit is a hop); lowering the
/// body for smaller amplitudes is only a gentle drop.
pub(super) const SETTLE_SETPOINT: LegSetpoint = LegSetpoint {
    vertical: 1.0,
    horizontal: 0.5,
};
const SETTLE_RAMP_SECONDS: f64 = 0.3;
const SETTLE_HOLD_SECONDS: f64 = 0.3;

fn to_failure(error: SimError) -> TrialFailure {
    match error {
        SimError::Diverged(why) => TrialFailure::Diverged(why),
        other => TrialFailure::Crashed(other.to_string()),
    }
}

/// A robot settled on its terrain, cloned for every trial (building and settling once).
#[derive(Clone)]
pub struct Hexapod {
    pub setup: TrialSetup,
    settled: World,
}

impl Hexapod {
    /// Builds and settles the robot at the origin facing +x.
    pub fn new(setup: &TrialSetup) -> Result<Hexapod, SimError> {
        Hexapod::new_at(setup, (0.0, 0.0, 0.0))
    }

    /// Builds and settles the robot at `(x, y)` sim metres facing `yaw`.
    pub fn new_at(setup: &TrialSetup, start: (f64, f64, f64)) -> Result<Hexapod, SimError> {
        let mut world = World::new(&setup.model, &setup.terrain, setup.stepping, start)?;
        world.settle(SETTLE_SETPOINT, SETTLE_RAMP_SECONDS, SETTLE_HOLD_SECONDS)?;
        Ok(Hexapod {
            setup: setup.clone(),
            settled: world,
        })
    }

    /// A fresh copy of the settled world.
    pub fn world(&self) -> World {
        self.settled.clone()
    }

    /// Runs `controller` for `seconds` from the settled state.
    pub fn run(
        &self,
        controller: &mut dyn Controller,
        seconds: f64,
    ) -> Result<TrialResult, TrialFailure> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(TrialFailure::Crashed(format!(
                "trial length {seconds} s is not a non-negative number"
            )));
        }
        let mut world = self.world();
        let start = world.body_state().map_err(to_failure)?;
        let mut recorder = Recorder::new(start.x, start.y, start.yaw, 0.0, true);
        recorder.record(0.0, &start, None);
        run_steps(&mut world, controller, seconds, &mut recorder)?;
        let model = &self.setup.model;
        let metrics = recorder.metrics(model.total_mass(), model.gravity, seconds);
        if let Some(metric) = metrics.first_non_finite() {
            return Err(TrialFailure::NonFinite {
                metric: metric.to_string(),
            });
        }
        if self.setup.fail_on_fall && metrics.fell > 0.5 {
            return Err(TrialFailure::Fell);
        }
        Ok(TrialResult {
            metrics,
            feet_down_fraction: recorder.feet_down_fraction(),
            three_feet_fraction: recorder.three_feet_fraction(),
            mean_feet_down: recorder.mean_feet_down(),
            max_tilt_deg: recorder.max_tilt,
            wall_contacts: recorder.wall_contacts,
            trajectory: recorder.trajectory,
        })
    }
}

/// Steps `world` under `controller` for `seconds` (rounded to whole steps), recording.
fn run_steps(
    world: &mut World,
    controller: &mut dyn Controller,
    seconds: f64,
    recorder: &mut Recorder,
) -> Result<(), TrialFailure> {
    let dt = world.stepping.dt;
    let steps = (seconds / dt).round() as usize;
    for _ in 0..steps {
        // The command for a step is the controller's output at the step's start.
        let setpoints = controller.setpoints();
        controller.advance(dt);
        let report = world.step(&setpoints).map_err(to_failure)?;
        let state = world.body_state().map_err(to_failure)?;
        recorder.record(dt, &state, Some(&report));
    }
    Ok(())
}

/// Runs `controller` in a world freshly built and settled from `setup` (no caching: prefer a
/// [`Hexapod`] when running many trials).
pub fn simulate_controller(
    setup: &TrialSetup,
    controller: &mut dyn Controller,
    seconds: f64,
) -> Result<TrialResult, TrialFailure> {
    Hexapod::new(setup)
        .map_err(to_failure)?
        .run(controller, seconds)
}

/// Where the robot built at `start` (real mm, world frame) stands once settled, the pose
/// [`SequenceResult::start_pose`] of a sequence from there: plans start from it.
pub fn settled_pose(setup: &TrialSetup, start: spec::Pose2) -> Result<spec::Pose2, TrialFailure> {
    Ok(
        simulate_controller_sequence(setup, start, &mut [], 0.0, Transition::Continue)?
            .start_pose(),
    )
}

/// Runs the controllers one after the other, `seconds_each`, each followed by `transition`,
/// the robot's state carrying over; the robot is built at `start` (real mm, world frame) and
/// settled, and starts standing at [`SequenceResult::start_pose`].
pub fn simulate_controller_sequence(
    setup: &TrialSetup,
    start: spec::Pose2,
    controllers: &mut [&mut dyn Controller],
    seconds_each: f64,
    transition: Transition,
) -> Result<SequenceResult, TrialFailure> {
    if !(start.x.is_finite() && start.y.is_finite() && start.heading.is_finite()) {
        return Err(TrialFailure::Crashed("start pose is not finite".into()));
    }
    let hexapod = Hexapod::new_at(
        setup,
        (mm_to_sim(start.x), mm_to_sim(start.y), start.heading),
    )
    .map_err(to_failure)?;
    let mut world = hexapod.world();
    let state = world.body_state().map_err(to_failure)?;
    let start_pose = spec::Pose2 {
        x: sim_to_mm(state.x),
        y: sim_to_mm(state.y),
        heading: state.yaw,
    };
    let mut recorder = Recorder::new(state.x, state.y, state.yaw, state.yaw, false);
    recorder.record(0.0, &state, None);
    let mut step_poses = vec![start_pose];
    for controller in controllers.iter_mut() {
        run_steps(&mut world, &mut **controller, seconds_each, &mut recorder)?;
        if transition == Transition::Recentre {
            let mut recentre = Recentre::new(controller.setpoints());
            run_steps(&mut world, &mut recentre, RECENTRE_SECONDS, &mut recorder)?;
        }
        let state = world.body_state().map_err(to_failure)?;
        step_poses.push(spec::Pose2 {
            x: sim_to_mm(state.x),
            y: sim_to_mm(state.y),
            heading: recorder.heading(),
        });
    }
    if setup.fail_on_fall && recorder.fell() {
        return Err(TrialFailure::Fell);
    }
    Ok(SequenceResult {
        step_poses,
        wall_contacts: recorder.wall_contacts,
        fell: recorder.fell(),
        trajectory: recorder.trajectory,
    })
}

/// The CPG settings the built-in hexapod runs: the defaults, except that the left/right biases
/// are 1. The original code's 0.925 left bias corrected an imbalance of its V-REP model; this
/// model is symmetric (a tripod with equal amplitudes walks straight), so a bias would only
/// make it veer.
pub fn cpg_config() -> CpgConfig {
    CpgConfig {
        left_bias: 1.0,
        right_bias: 1.0,
        ..CpgConfig::default()
    }
}

/// The CPG as a [`Controller`], warmed up onto its limit cycle.
#[derive(Debug, Clone)]
pub struct CpgController {
    pub cpg: Cpg,
}

impl CpgController {
    pub fn new(params: &CpgParams) -> Self {
        let mut cpg = Cpg::new(*params, &cpg_config(), None);
        cpg.warm_up();
        CpgController { cpg }
    }
}

impl Controller for CpgController {
    fn advance(&mut self, seconds: f64) {
        self.cpg.advance(seconds);
    }
    fn setpoints(&self) -> [LegSetpoint; 6] {
        self.cpg.commands().map(|c| LegSetpoint {
            vertical: c.vertical,
            horizontal: c.horizontal,
        })
    }
}

impl Hexapod {
    /// Runs the CPG with `params` for `seconds` from the settled state.
    pub fn simulate(&self, params: &CpgParams, seconds: f64) -> Result<TrialResult, TrialFailure> {
        self.run(&mut CpgController::new(params), seconds)
    }
}

/// One trial of the CPG with `params` on a freshly built and settled robot.
pub fn simulate(
    setup: &TrialSetup,
    params: &CpgParams,
    seconds: f64,
) -> Result<TrialResult, TrialFailure> {
    simulate_controller(setup, &mut CpgController::new(params), seconds)
}

/// Runs one CPG per step, `seconds_each`, each followed by `transition`, from `start` (real
/// mm, world frame); the robot's state carries over, each step's CPG starts warmed up on its
/// own limit cycle.
pub fn simulate_sequence(
    setup: &TrialSetup,
    start: spec::Pose2,
    steps: &[CpgParams],
    seconds_each: f64,
    transition: Transition,
) -> Result<SequenceResult, TrialFailure> {
    let mut controllers: Vec<CpgController> = steps.iter().map(CpgController::new).collect();
    let mut refs: Vec<&mut dyn Controller> = controllers
        .iter_mut()
        .map(|c| c as &mut dyn Controller)
        .collect();
    simulate_controller_sequence(setup, start, &mut refs, seconds_each, transition)
}
