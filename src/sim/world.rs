//! The rapier world of one robot on one terrain: building, settling, cloning, stepping with
//! motor set-points, and reading the robot's state (pose, contacts, motor work).
//!
//! Motors are rapier's implicit impulse-joint motors (`set_motor`, force-based), their position
//! set-point handed over a quarter of the way into the step at 2 substeps ([`aim_lead`], so the
//! implicit spring is on time on average over the substeps). The work a motor does is
//! reconstructed from the motor law it runs, `F = clamp(kp (target − x) + kd (v_target − v),
//! ±max)`: the positive increment of the commanded set-point times the mean of the law's
//! positive force at the step's start and end (design §3: this "set-point work" is the
//! energy measure that converges as dt shrinks; F × measured Δx did not).

use rapier3d::prelude::*;

use super::robot::{build_robot, RobotHandles, RobotModel, HORIZONTAL_AXIS, VERTICAL_AXIS};
use super::terrain::{build_terrain, gravity, TerrainHandles, TerrainSetup};
use super::SimError;

/// Largest gap (sim m) at which two shapes count as touching: 2 mm, 0.02 mm real, a little
/// above the contact solver's resting penetration tolerance.
const CONTACT_GAP: f64 = 0.002;

/// Motor set-points of one leg as fractions of travel: 0 retracted (spring rest), 1 fully
/// extended. Vertical extension pushes the foot down; horizontal extension pushes it backward.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegSetpoint {
    pub vertical: f64,
    pub horizontal: f64,
}

/// Something that produces leg set-points over time (the CPG, or a test profile).
pub trait Controller {
    /// Advances the controller's clock by `seconds`.
    fn advance(&mut self, seconds: f64);
    /// Current set-points, leg order FL, ML, BL, BR, MR, FR.
    fn setpoints(&self) -> [LegSetpoint; 6];
}

/// Time stepping: rapier step length and its solver substeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stepping {
    pub dt: f64,
    pub substeps: usize,
}

impl Default for Stepping {
    /// dt 1/480 s with 2 substeps, the robot model's step for every experiment (why, and its
    /// convergence: the `sim` module docs).
    fn default() -> Self {
        Stepping {
            dt: 1.0 / 480.0,
            substeps: 2,
        }
    }
}

/// The robot's planar pose and tilt, world frame, sim units (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Yaw of the body's x axis in the ground plane, (−π, π].
    pub yaw: f64,
    /// Angle between the body's up axis and the ground normal, radians.
    pub tilt: f64,
    pub speed: f64,
}

/// What one step reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// Positive motor work of this step, J (sim scale).
    pub work: f64,
    pub feet_down: usize,
    pub chassis_on_ground: bool,
    /// Walls newly touched this step.
    pub new_wall_contacts: usize,
}

/// Where in the step, as a fraction of dt, the position set-point handed to rapier's motors
/// lies: `(substeps − 1) / (2 · substeps)`, 1/4 at 2 substeps.
///
/// rapier's force-based motor is implicit Euler over each solver substep `h = dt / substeps`:
/// its spring pulls toward `target_pos + h · target_vel` at the substep's end, with
/// `target_pos` fixed over the whole step. Within the step the rate-limited set-point moves
/// linearly, so substep `k` (ending at `k h`) should aim at the set-point there; a fixed
/// `target_pos` at `c · h` into the step makes substep `k` aim `(c + 1 − k) h` ahead of it,
/// and `c = (substeps − 1) / 2` makes those timing errors average zero over the step. The
/// end-of-step set-point passed before aimed 1.5 h ahead on average (0.75 dt at 2 substeps),
/// a spring force `kp · v · 0.75 dt` that is first order in dt and was the largest single
/// source of the step-size errors of issue 11 (the `sim` module docs).
pub fn aim_lead(substeps: usize) -> f64 {
    let s = substeps.max(1) as f64;
    (s - 1.0) / (2.0 * s)
}

/// (increment, target, target velocity) of each leg's vertical and horizontal motor in one
/// step, m and m/s of extension.
type Moves = [[(f64, f64, f64); 2]; 6];

/// (extension, extension rate) of each leg's vertical and horizontal DOF, m and m/s.
type Extensions = [[(f64, f64); 2]; 6];

/// One robot in one terrain, ready to step.
pub struct World {
    pub model: RobotModel,
    pub stepping: Stepping,
    gravity: Vector,
    params: IntegrationParameters,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd_solver: CCDSolver,
    robot: RobotHandles,
    terrain: TerrainHandles,
    /// Rate-limited set-points (extension, m): `[leg][0 vertical, 1 horizontal]`.
    targets: [[f64; 2]; 6],
    wall_touching: Vec<bool>,
    /// Every leg's joint state now: the next step's start, for its motor work.
    extensions: Extensions,
    /// Simulated time since the world was built, s.
    pub time: f64,
}

impl Clone for World {
    /// A fresh pipeline (scratch space only) with every piece of simulation state copied.
    fn clone(&self) -> Self {
        World {
            model: self.model.clone(),
            stepping: self.stepping,
            gravity: self.gravity,
            params: self.params,
            pipeline: PhysicsPipeline::new(),
            islands: self.islands.clone(),
            broad_phase: self.broad_phase.clone(),
            narrow_phase: self.narrow_phase.clone(),
            bodies: self.bodies.clone(),
            colliders: self.colliders.clone(),
            impulse_joints: self.impulse_joints.clone(),
            multibody_joints: self.multibody_joints.clone(),
            soft_bodies: self.soft_bodies.clone(),
            ccd_solver: self.ccd_solver.clone(),
            robot: self.robot.clone(),
            terrain: self.terrain.clone(),
            targets: self.targets,
            wall_touching: self.wall_touching.clone(),
            extensions: self.extensions,
            time: self.time,
        }
    }
}

impl World {
    /// Builds the robot standing at `(x, y)` (sim m) facing `yaw`, legs at zero extension.
    pub fn new(
        model: &RobotModel,
        terrain: &TerrainSetup,
        stepping: Stepping,
        start: (f64, f64, f64),
    ) -> Result<World, SimError> {
        if !(stepping.dt.is_finite() && stepping.dt > 0.0 && stepping.dt <= 0.02) {
            return Err(SimError::BadStepping(stepping.dt));
        }
        if !terrain.slope.is_finite() || terrain.slope.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(SimError::BadSlope(terrain.slope));
        }
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut impulse_joints = ImpulseJointSet::new();
        let robot = build_robot(
            model,
            start,
            &mut bodies,
            &mut colliders,
            &mut impulse_joints,
        )?;
        let terrain_handles = build_terrain(terrain, model.friction, &mut colliders);
        let params = IntegrationParameters {
            dt: stepping.dt as f32,
            num_solver_iterations: stepping.substeps.max(1),
            // rapier keeps a pair's contacts unrecomputed while its relative pose drifts less
            // than 5 cm (its default for a 1-m length unit): as much as a leg's vertical travel,
            // so a stepping foot's contact distance went stale and feet-down was misread.
            contact_recycling: false,
            // Friction solved in the stabilisation pass of each substep too, not only in the
            // relax pass: rapier leaves it out by default for tall stacks, which this robot is
            // not, and with it 3 of 64 convergence cases failed instead of 5 at the same cost
            // (with the previous horizontal kd of 2e3; the `sim` module docs).
            friction_in_bias_pass: true,
            ..IntegrationParameters::default()
        };
        let wall_touching = vec![false; terrain_handles.walls.len()];
        let mut world = World {
            model: model.clone(),
            stepping,
            gravity: gravity(terrain.slope, model.gravity),
            params,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints,
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd_solver: CCDSolver::new(),
            robot,
            terrain: terrain_handles,
            targets: [[0.0; 2]; 6],
            wall_touching,
            extensions: [[(0.0, 0.0); 2]; 6],
            time: 0.0,
        };
        world.extensions = world.leg_extensions()?;
        Ok(world)
    }

    /// Moves every leg from zero extension to `setpoint` along a linear ramp of `ramp`
    /// seconds (slow, so the body is raised without being launched), then holds it for `hold`
    /// seconds so the robot comes to rest.
    pub fn settle(&mut self, setpoint: LegSetpoint, ramp: f64, hold: f64) -> Result<(), SimError> {
        let dt = self.stepping.dt;
        let ramp_steps = (ramp / dt).round().max(1.0) as usize;
        for i in 1..=ramp_steps {
            let u = i as f64 / ramp_steps as f64;
            let point = LegSetpoint {
                vertical: setpoint.vertical * u,
                horizontal: setpoint.horizontal * u,
            };
            self.step(&[point; 6])?;
        }
        for _ in 0..(hold / dt).round() as usize {
            self.step(&[setpoint; 6])?;
        }
        Ok(())
    }

    /// One rapier step toward `commands` (fractions of travel, clamped to [0, 1]; NaN → 0).
    pub fn step(&mut self, commands: &[LegSetpoint; 6]) -> Result<StepReport, SimError> {
        let moves = self.set_motors(commands)?;
        let dt = self.stepping.dt;
        self.pipeline.step(
            self.gravity,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd_solver,
            &(),
            &(),
        );
        self.time += dt;
        let after = self.leg_extensions()?;
        let work = self.motor_work(&moves, &after);
        self.extensions = after;
        let state = self.body_state()?;
        if state.speed > 1e3 {
            return Err(SimError::Diverged(format!(
                "chassis speed {:.3e} m/s",
                state.speed
            )));
        }
        let (feet_down, chassis_on_ground, new_wall_contacts) = self.contacts();
        Ok(StepReport {
            work,
            feet_down,
            chassis_on_ground,
            new_wall_contacts,
        })
    }

    /// Rate-limits `commands` (fractions of travel, clamped to [0, 1]; NaN → 0) into each
    /// motor's target and target velocity; returns (increment, target, target velocity) per
    /// leg and motor, for the work after the step.
    fn set_motors(&mut self, commands: &[LegSetpoint; 6]) -> Result<Moves, SimError> {
        let dt = self.stepping.dt;
        let lead = aim_lead(self.stepping.substeps);
        let m = &self.model;
        let mut moves = [[(0.0, 0.0, 0.0); 2]; 6];
        for (leg, command) in commands.iter().enumerate() {
            let axes = [
                (
                    VERTICAL_AXIS,
                    command.vertical,
                    m.vertical_travel,
                    m.vertical_kp,
                    m.vertical_kd,
                ),
                (
                    HORIZONTAL_AXIS,
                    command.horizontal,
                    m.horizontal_travel,
                    m.horizontal_kp,
                    m.horizontal_kd,
                ),
            ];
            let data = &mut self
                .impulse_joints
                .get_mut(self.robot.joints[leg], false)
                .ok_or(SimError::Build("leg joint missing"))?
                .data;
            for (k, (axis, fraction, travel, kp, kd)) in axes.into_iter().enumerate() {
                let fraction = if fraction.is_finite() {
                    fraction.clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let desired = fraction * travel;
                let previous = self.targets[leg][k];
                let target = if desired > previous {
                    desired.min(previous + m.extend_rate * dt)
                } else {
                    desired.max(previous - m.retract_rate * dt)
                };
                let target_vel = (target - previous) / dt;
                moves[leg][k] = (target - previous, target, target_vel);
                self.targets[leg][k] = target;
                // The set-point rapier's spring aims from (see [`aim_lead`]).
                let aim = previous + lead * (target - previous);
                data.set_motor(axis, -aim as f32, -target_vel as f32, kp as f32, kd as f32);
            }
        }
        Ok(moves)
    }

    /// Feet down, chassis on the ground, and walls newly touched, from the narrow phase.
    fn contacts(&mut self) -> (usize, bool, usize) {
        let ground = self.terrain.ground;
        // Touching = a contact point within CONTACT_GAP. rapier's solver contacts include
        // speculative ones up to its prediction distance (2 cm here, 0.2 mm real), which
        // would count a swing foot just above the ground as down.
        let touching = |a: ColliderHandle, b: ColliderHandle| {
            self.narrow_phase.contact_pair(a, b).is_some_and(|pair| {
                pair.manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|p| (p.dist as f64) <= CONTACT_GAP))
            })
        };
        let feet_down = self
            .robot
            .feet
            .iter()
            .filter(|&&foot| touching(foot, ground))
            .count();
        let chassis_on_ground = touching(self.robot.chassis_collider, ground);
        let mut new_wall_contacts = 0;
        for (i, &wall) in self.terrain.walls.iter().enumerate() {
            let now = touching(self.robot.chassis_collider, wall)
                || self.robot.feet.iter().any(|&foot| touching(foot, wall));
            if now && !self.wall_touching[i] {
                new_wall_contacts += 1;
            }
            self.wall_touching[i] = now;
        }
        (feet_down, chassis_on_ground, new_wall_contacts)
    }

    /// Positive work of the step's set-point increments, `Δtarget × F⁺` with `F⁺` the mean of
    /// the motor law's positive force at the step's start (the joint state before the step,
    /// `self.extensions`, and the set-point where the ramp starts) and at its end (`after`,
    /// the set-point reached).
    ///
    /// Within a step the set-point moves at the constant rate `Δtarget / dt`, so the work of the
    /// step is exactly `Δtarget` times the mean of `F⁺` over it; the trapezoidal mean is second
    /// order in dt where the end-of-step force alone (the rule until issue 11's last change) is
    /// first order: at four-two's (60, π, 0.2, 0.2) corner the energy read 1152 / 1203 / 1228 /
    /// 1239 / 1244 J from 1/480 to 1/7680 s with the end force, 1230 / 1247 / 1251 / 1251 /
    /// 1250 J with the mean (the `sim` module docs).
    fn motor_work(&self, moves: &Moves, after: &Extensions) -> f64 {
        let m = &self.model;
        let before = &self.extensions;
        let gains = [
            (m.vertical_kp, m.vertical_kd, m.vertical_max_force),
            (m.horizontal_kp, m.horizontal_kd, m.horizontal_max_force),
        ];
        let mut work = 0.0;
        for (leg, leg_moves) in moves.iter().enumerate() {
            for (k, (&(increment, target, target_vel), &(kp, kd, max_force))) in
                leg_moves.iter().zip(gains.iter()).enumerate()
            {
                if increment <= 0.0 {
                    continue;
                }
                let law = |set_point: f64, (pos, vel): (f64, f64)| {
                    (kp * (set_point - pos) + kd * (target_vel - vel))
                        .clamp(-max_force, max_force)
                        .max(0.0)
                };
                let start = law(target - increment, before[leg][k]);
                let end = law(target, after[leg][k]);
                work += 0.5 * (start + end) * increment;
            }
        }
        work
    }

    /// [`World::leg_extension`] of every leg.
    fn leg_extensions(&self) -> Result<Extensions, SimError> {
        let mut all = [[(0.0, 0.0); 2]; 6];
        for (leg, slot) in all.iter_mut().enumerate() {
            *slot = self.leg_extension(leg)?;
        }
        Ok(all)
    }

    /// Extension (m) and extension rate (m/s) of leg `leg`'s vertical and horizontal DOFs.
    fn leg_extension(&self, leg: usize) -> Result<[(f64, f64); 2], SimError> {
        let chassis = self
            .bodies
            .get(self.robot.chassis)
            .ok_or(SimError::Build("chassis missing"))?;
        let leg_body = self
            .bodies
            .get(self.robot.legs[leg])
            .ok_or(SimError::Build("leg missing"))?;
        // The joint coordinate is the leg body's origin relative to the anchor, chassis frame;
        // extension is the negative coordinate (the foot moves −z and −x as the motors extend).
        let inverse = chassis.rotation().inverse();
        let offset = leg_body.translation() - chassis.translation();
        let local = inverse * offset - self.model.anchor(leg);
        let local_vel =
            inverse * (leg_body.linvel() - chassis.linvel() - chassis.angvel().cross(offset));
        Ok([
            (-(local.z as f64), -(local_vel.z as f64)),
            (-(local.x as f64), -(local_vel.x as f64)),
        ])
    }

    /// The chassis pose; an error when it is not finite.
    pub fn body_state(&self) -> Result<BodyState, SimError> {
        let body = self
            .bodies
            .get(self.robot.chassis)
            .ok_or(SimError::Build("chassis missing"))?;
        let p = body.translation();
        let q = body.rotation();
        let v = body.linvel();
        let x_axis = *q * Vector::X;
        let z_axis = *q * Vector::Z;
        let finite = p.is_finite() && q.is_finite() && v.is_finite();
        if !finite {
            return Err(SimError::Diverged("chassis state is not finite".into()));
        }
        Ok(BodyState {
            x: p.x as f64,
            y: p.y as f64,
            z: p.z as f64,
            yaw: (x_axis.y as f64).atan2(x_axis.x as f64),
            tilt: (z_axis.z as f64).clamp(-1.0, 1.0).acos(),
            speed: v.length() as f64,
        })
    }
}
