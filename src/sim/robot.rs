//! The hexapod model: every physical constant in one [`RobotModel`] (with its reason), the
//! named overrides a spec may apply, and the construction of the rapier bodies and joints.
//!
//! Geometry is at the paper's ×100 scale (metres in the simulation = 10 mm on the real robot).
//! Frame: x forward, y left, z up; the chassis is a free rigid body and each leg is ONE body
//! that never rotates, on ONE impulse joint to it with translations only (vertical, horizontal
//! and, front and back, a lateral spring), so the robot is 7 bodies (7 bodies beat 13 on cost
//! at equal accuracy; why impulse joints and not a multibody, and why the legs do not
//! rotate: the `sim` module docs).

use rapier3d::prelude::*;
use std::collections::BTreeMap;

use super::SimError;

/// Scale of the simulated robot relative to the real one (paper §III-C).
pub const SCALE: f64 = 100.0;

/// Every constant of the simulated robot. Lengths in metres, masses in kg, forces in N, all at
/// the ×100 simulation scale. Override by name with [`RobotModel::with_overrides`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// Chassis box 13 × 9.6 × 8 mm real (paper §III-A).
    pub body_length: f64,
    pub body_width: f64,
    pub body_height: f64,
    /// 170 kg chassis + 6 × 5 kg legs = 200 kg, the real 200 mg robot at ×100 (design §3).
    pub body_mass: f64,
    pub leg_mass: f64,
    /// Vertical travel 0.6 mm real (paper §III-B).
    pub vertical_travel: f64,
    /// Horizontal stride 2 mm real (paper §III-B).
    pub horizontal_travel: f64,
    /// Hip spacing along x: front and back legs sit this far from the middle pair.
    pub leg_spacing: f64,
    /// Foot sphere radius; small enough to act as a point contact.
    pub foot_radius: f64,
    /// How far a fully retracted foot reaches below the chassis (0.3 mm real): keeps the belly
    /// off the ground when every leg is retracted (amplitude 0), even after the drop from full
    /// extension; the swing lift is the vertical travel itself, so this does not change gaits.
    pub foot_clearance: f64,
    /// Coulomb friction, foot and chassis against ground and walls (silicon on a flat substrate;
    /// 0.8 holds a standing robot to 38.7°, above the paper's 30° incline range).
    pub friction: f64,
    /// Vertical motor: kp 5e4 N/m, kd 700 N·s/m, 2000 N ≈ 1.2 × the weight, so one tripod can
    /// lift the robot but not throw it. The stiffness is the step-size convergence's (issue 11,
    /// the `sim` module docs): design §3's 1e6 / 1e4 loaded and unloaded a foot within a step or
    /// two and failed 29 of 64 convergence cases on speed, dx, dy or heading, 5e4 fails 8 (5 in
    /// all with the set-point aim of `world::aim_lead`); 5e4 / 700 had the fewest failures of
    /// the kd scan 500–1000. A tripod's three legs sag 13 mm under the weight (of 60 mm
    /// travel); the body's bounce on them is damped at a ratio of about 0.2.
    pub vertical_kp: f64,
    pub vertical_kd: f64,
    pub vertical_max_force: f64,
    /// Horizontal motor: compliant (design §3: kp 2e4, 1000 N) so stance feet on two sides with
    /// different strides do not fight each other through the rigid chassis. kd 500 N·s/m
    /// (design §3: 2e3) is the step-size convergence's (issue 11, the `sim` module docs): on a
    /// 5-kg leg, kd 2e3 relaxes the leg's horizontal velocity in m/kd = 2.5 ms, 2.4 solver
    /// substeps at 1/480 × 2, which rapier's implicit motor integrates to first order only;
    /// at kd 500 that takes 10 ms, and the leg's mode is damped at a ratio of 0.79 (the
    /// vertical motor's: 0.70). kd 500 had the fewest convergence failures (0 of 64) of the
    /// scan 400–2000 with the trapezoidal motor work (`world`): 450, 550 and 632 (critical
    /// damping) fail 1 each, 400 and 800 3 and 2, 2e3 7 (3 with the end-of-step work).
    pub horizontal_kp: f64,
    pub horizontal_kd: f64,
    pub horizontal_max_force: f64,
    /// Set-point rate limits (m/s): the inchworm motors extend at a finite rate, the springs
    /// retract fast (design §3: 3 m/s extending, 10 m/s retracting).
    pub extend_rate: f64,
    pub retract_rate: f64,
    /// Lateral leg compliance (a spring, not a motor): the leg linkage bends sideways, which
    /// lets a stance foot follow the arc of a turning body instead of slipping. Without it,
    /// turning came only from solver slip and was dt-dependent (design §3; figures in the
    /// `sim` module docs).
    /// A passive implicit joint spring (N/m) and DOF damping (N·s/m); 0 stiffness locks it.
    pub lateral_stiffness: f64,
    pub lateral_damping: f64,
    /// Gravity, m/s² (scale-independent: the paper scaled lengths, not g).
    pub gravity: f64,
}

impl Default for RobotModel {
    fn default() -> Self {
        RobotModel {
            body_length: 1.3,
            body_width: 0.96,
            body_height: 0.8,
            body_mass: 170.0,
            leg_mass: 5.0,
            vertical_travel: 0.06,
            horizontal_travel: 0.2,
            leg_spacing: 0.45,
            foot_radius: 0.03,
            foot_clearance: 0.03,
            friction: 0.8,
            vertical_kp: 5e4,
            vertical_kd: 700.0,
            vertical_max_force: 2000.0,
            horizontal_kp: 2e4,
            horizontal_kd: 500.0,
            horizontal_max_force: 1000.0,
            extend_rate: 3.0,
            retract_rate: 10.0,
            lateral_stiffness: 2e4,
            lateral_damping: 2e3,
            gravity: 9.81,
        }
    }
}

/// Override names, in the order of [`RobotModel`]'s fields.
pub const OVERRIDE_NAMES: [&str; 22] = [
    "body_length",
    "body_width",
    "body_height",
    "body_mass",
    "leg_mass",
    "vertical_travel",
    "horizontal_travel",
    "leg_spacing",
    "foot_radius",
    "foot_clearance",
    "friction",
    "vertical_kp",
    "vertical_kd",
    "vertical_max_force",
    "horizontal_kp",
    "horizontal_kd",
    "horizontal_max_force",
    "extend_rate",
    "retract_rate",
    "lateral_stiffness",
    "lateral_damping",
    "gravity",
];

impl RobotModel {
    fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "body_length" => &mut self.body_length,
            "body_width" => &mut self.body_width,
            "body_height" => &mut self.body_height,
            "body_mass" => &mut self.body_mass,
            "leg_mass" => &mut self.leg_mass,
            "vertical_travel" => &mut self.vertical_travel,
            "horizontal_travel" => &mut self.horizontal_travel,
            "leg_spacing" => &mut self.leg_spacing,
            "foot_radius" => &mut self.foot_radius,
            "foot_clearance" => &mut self.foot_clearance,
            "friction" => &mut self.friction,
            "vertical_kp" => &mut self.vertical_kp,
            "vertical_kd" => &mut self.vertical_kd,
            "vertical_max_force" => &mut self.vertical_max_force,
            "horizontal_kp" => &mut self.horizontal_kp,
            "horizontal_kd" => &mut self.horizontal_kd,
            "horizontal_max_force" => &mut self.horizontal_max_force,
            "extend_rate" => &mut self.extend_rate,
            "retract_rate" => &mut self.retract_rate,
            "lateral_stiffness" => &mut self.lateral_stiffness,
            "lateral_damping" => &mut self.lateral_damping,
            "gravity" => &mut self.gravity,
            _ => return None,
        })
    }

    /// The default model with `overrides` applied (values in the field's unit, sim scale).
    /// Unknown names and non-finite or negative values are errors.
    pub fn with_overrides(overrides: &BTreeMap<String, f64>) -> Result<Self, SimError> {
        let mut model = RobotModel::default();
        for (name, &value) in overrides {
            let slot = model
                .field_mut(name)
                .ok_or_else(|| SimError::UnknownOverride(name.clone()))?;
            if !value.is_finite() || value < 0.0 {
                return Err(SimError::BadOverride {
                    name: name.clone(),
                    value,
                });
            }
            *slot = value;
        }
        Ok(model)
    }

    /// Whether legs get the lateral spring DOF (a zero stiffness locks it instead).
    ///
    /// Only the front and back legs get it: when the body yaws about its centre a stance foot
    /// must move sideways by `x_hip × Δyaw`, which is zero for the middle legs (x = 0).
    pub fn has_lateral_dof(&self, leg: usize) -> bool {
        self.lateral_stiffness > 0.0 && self.hip(leg)[0] != 0.0
    }

    /// Joint origin of leg `i` in the chassis frame: half a stride forward of the hip, so the
    /// stride is centred on it, at the belly plane.
    pub fn anchor(&self, leg: usize) -> Vector {
        let [hx, hy] = self.hip(leg);
        Vector::new(
            (hx + 0.5 * self.horizontal_travel) as f32,
            hy as f32,
            (-0.5 * self.body_height) as f32,
        )
    }

    /// Total mass (kg, sim scale).
    pub fn total_mass(&self) -> f64 {
        self.body_mass + 6.0 * self.leg_mass
    }

    /// Hip anchor of leg `i` (order FL, ML, BL, BR, MR, FR) in the chassis frame: at the belly
    /// plane, just outside the side walls.
    pub fn hip(&self, leg: usize) -> [f64; 2] {
        let x = match leg {
            0 | 5 => self.leg_spacing,
            1 | 4 => 0.0,
            _ => -self.leg_spacing,
        };
        let side = if leg < 3 { 1.0 } else { -1.0 };
        [x, side * (0.5 * self.body_width + self.foot_radius + 0.01)]
    }
}

/// Collision groups: the robot's colliders only ever meet the terrain's (ground and walls),
/// so the chassis–foot and foot–foot pairs, which never touch (the feet hang outside the side
/// walls), are never tested nor given speculative contacts (each a constraint to solve).
pub const ROBOT_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
pub const TERRAIN_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);

/// Handles of the built robot.
#[derive(Debug, Clone)]
pub struct RobotHandles {
    pub chassis: RigidBodyHandle,
    pub chassis_collider: ColliderHandle,
    pub legs: [RigidBodyHandle; 6],
    pub feet: [ColliderHandle; 6],
    pub joints: [ImpulseJointHandle; 6],
}

/// Joint coordinate axes: the joint frame's x is the stride direction (foot moves −x when the
/// horizontal motor extends), z is vertical (foot moves −z when the vertical motor extends).
pub const HORIZONTAL_AXIS: JointAxis = JointAxis::LinX;
pub const LATERAL_AXIS: JointAxis = JointAxis::LinY;
pub const VERTICAL_AXIS: JointAxis = JointAxis::LinZ;

/// Leg `leg`'s joint to the chassis at `anchor`: the vertical and horizontal motors, and the
/// lateral spring on the front and back legs (locked on the middle ones). Only translations:
/// the leg body cannot rotate at all ([`build_robot`]), so the joint needs no angular rows.
///
/// The joint's frames sit at the foot's lowest point, `foot_clearance` below the leg body's
/// origin and below `anchor` (so the joint coordinate, and every set-point, is unchanged).
/// rapier applies a free axis's force to the first body at the second frame's origin, so the
/// chassis feels the foot's forces at the contact point, with the lever arm a rigid leg
/// would give it.
fn leg_joint(model: &RobotModel, leg: usize, anchor: Vector) -> GenericJoint {
    let f = |v: f64| v as f32;
    let mut locked = JointAxesMask::empty();
    if !model.has_lateral_dof(leg) {
        locked |= JointAxesMask::LIN_Y;
    }
    let foot = Vector::new(0.0, 0.0, -(model.foot_clearance as f32));
    // No joint limits: the set-points never leave [0, travel] and the stiff motors hold the
    // legs there (no self-collision with the chassis).
    let mut joint = GenericJointBuilder::new(locked)
        .local_anchor1(anchor + foot)
        .local_anchor2(foot)
        .motor_model(HORIZONTAL_AXIS, MotorModel::ForceBased)
        .motor_model(VERTICAL_AXIS, MotorModel::ForceBased)
        .motor_position(
            HORIZONTAL_AXIS,
            0.0,
            f(model.horizontal_kp),
            f(model.horizontal_kd),
        )
        .motor_max_force(HORIZONTAL_AXIS, f(model.horizontal_max_force))
        .motor_position(
            VERTICAL_AXIS,
            0.0,
            f(model.vertical_kp),
            f(model.vertical_kd),
        )
        .motor_max_force(VERTICAL_AXIS, f(model.vertical_max_force));
    if model.has_lateral_dof(leg) {
        // The lateral spring: a motor held at zero, without a force cap.
        joint = joint
            .motor_model(LATERAL_AXIS, MotorModel::ForceBased)
            .motor_position(
                LATERAL_AXIS,
                0.0,
                f(model.lateral_stiffness),
                f(model.lateral_damping),
            );
    }
    joint.build()
}

/// Inserts the robot with its chassis above `(x, y)` (sim m), facing `yaw`, feet on the
/// ground, all legs at zero extension.
pub fn build_robot(
    model: &RobotModel,
    (x, y, yaw): (f64, f64, f64),
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    impulse_joints: &mut ImpulseJointSet,
) -> Result<RobotHandles, SimError> {
    let f = |v: f64| v as f32;
    let half_h = 0.5 * model.body_height;
    // Feet touch the ground at zero extension.
    let z0 = half_h + model.foot_clearance;
    let chassis_pose = Pose::from_parts(
        Vector::new(f(x), f(y), f(z0)),
        Rotation::from_rotation_z(f(yaw)),
    );
    let chassis = bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(chassis_pose)
            .can_sleep(false),
    );
    let chassis_collider = colliders.insert_with_parent(
        ColliderBuilder::cuboid(
            f(0.5 * model.body_length),
            f(0.5 * model.body_width),
            f(half_h),
        )
        .mass(f(model.body_mass))
        .friction(f(model.friction))
        .collision_groups(ROBOT_GROUPS),
        chassis,
        bodies,
    );
    let mut legs = Vec::with_capacity(6);
    let mut feet = Vec::with_capacity(6);
    let mut joints = Vec::with_capacity(6);
    for leg in 0..6 {
        // The joint origin sits half a stride forward of the hip so the stride is centred on it.
        let anchor = model.anchor(leg);
        let leg_body = bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(
                    chassis_pose * anchor,
                    chassis_pose.rotation,
                ))
                // A leg is a point mass that carries its foot: it never rotates, so its joint
                // has only the three translation rows (why: the `sim` module docs).
                .locked_axes(LockedAxes::ROTATION_LOCKED)
                .can_sleep(false),
        );
        // Foot sphere: its bottom is `foot_clearance` below the belly at zero extension.
        let foot = colliders.insert_with_parent(
            ColliderBuilder::ball(f(model.foot_radius))
                .translation(Vector::new(
                    0.0,
                    0.0,
                    f(model.foot_radius - model.foot_clearance),
                ))
                .mass(f(model.leg_mass))
                .friction(f(model.friction))
                .collision_groups(ROBOT_GROUPS),
            leg_body,
            bodies,
        );
        let joint = leg_joint(model, leg, anchor);
        let handle = impulse_joints.insert(chassis, leg_body, joint, true);
        legs.push(leg_body);
        feet.push(foot);
        joints.push(handle);
    }
    let to6 = |_: ()| SimError::Build("six legs");
    Ok(RobotHandles {
        chassis,
        chassis_collider,
        legs: legs.try_into().map_err(|_| to6(()))?,
        feet: feet.try_into().map_err(|_| to6(()))?,
        joints: joints.try_into().map_err(|_| to6(()))?,
    })
}
