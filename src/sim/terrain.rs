//! Terrain: the ground plane, an incline (by rotating gravity, so the ground stays the z = 0
//! plane and "up the slope" is +x), and maze walls as vertical boxes.

use rapier3d::prelude::*;

use crate::spec;

use super::robot::{SCALE, TERRAIN_GROUPS};

/// The terrain of one trial, resolved to numbers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TerrainSetup {
    /// Incline angle, radians; the robot faces up the slope (+x). Negative walks downhill.
    pub slope: f64,
    /// Maze walls at real scale (mm), world frame.
    pub walls: Vec<spec::Segment>,
}

/// Wall height and thickness at sim scale (m): taller than the robot, 1 mm real thick.
const WALL_HEIGHT: f64 = 2.0;
const WALL_THICKNESS: f64 = 0.1;

/// Handles of the built terrain.
#[derive(Debug, Clone)]
pub struct TerrainHandles {
    pub ground: ColliderHandle,
    pub walls: Vec<ColliderHandle>,
}

/// Gravity vector (sim frame) for an incline of `slope` radians whose uphill direction is +x.
pub fn gravity(slope: f64, g: f64) -> Vector {
    Vector::new((-g * slope.sin()) as f32, 0.0, (-g * slope.cos()) as f32)
}

/// Inserts the ground and the walls as fixed colliders.
pub fn build_terrain(
    terrain: &TerrainSetup,
    friction: f64,
    colliders: &mut ColliderSet,
) -> TerrainHandles {
    let ground = colliders.insert(
        ColliderBuilder::cuboid(1000.0, 1000.0, 1.0)
            .translation(Vector::new(0.0, 0.0, -1.0))
            .friction(friction as f32)
            .collision_groups(TERRAIN_GROUPS),
    );
    let walls = terrain
        .walls
        .iter()
        .filter_map(|segment| {
            let (ax, ay) = (mm_to_sim(segment.a.x), mm_to_sim(segment.a.y));
            let (bx, by) = (mm_to_sim(segment.b.x), mm_to_sim(segment.b.y));
            let (dx, dy) = (bx - ax, by - ay);
            let length = dx.hypot(dy);
            if !length.is_finite() || length <= 0.0 {
                return None;
            }
            let angle = dy.atan2(dx);
            let collider = ColliderBuilder::cuboid(
                (0.5 * length + 0.5 * WALL_THICKNESS) as f32,
                (0.5 * WALL_THICKNESS) as f32,
                (0.5 * WALL_HEIGHT) as f32,
            )
            .position(Pose::from_parts(
                Vector::new(
                    (0.5 * (ax + bx)) as f32,
                    (0.5 * (ay + by)) as f32,
                    (0.5 * WALL_HEIGHT) as f32,
                ),
                Rotation::from_rotation_z(angle as f32),
            ))
            .friction(friction as f32)
            .collision_groups(TERRAIN_GROUPS);
            Some(colliders.insert(collider))
        })
        .collect();
    TerrainHandles { ground, walls }
}

/// Real millimetres → sim metres (1 real mm is 100 sim mm).
pub fn mm_to_sim(mm: f64) -> f64 {
    mm * SCALE / 1000.0
}

/// Sim metres → real millimetres.
pub fn sim_to_mm(metres: f64) -> f64 {
    metres * 1000.0 / SCALE
}
