//! Planar geometry for primitive chaining: pose composition, first-order covariance
//! propagation, a step's arc, and exact segment–segment clearance against maze walls.
//!
//! Conventions: positions in mm, headings in radians counter-clockwise from +x, a step's
//! `(dx, dy, dheading)` in the robot's frame at the step's start (x forward, y to the left).
//! Headings are not wrapped, so a chained path's heading shows its cumulative turning.

use super::StepPrediction;
use crate::spec::{Point2, Pose2, Segment};

/// Pose covariance over `(x, y, heading)`: mm², mm·rad, rad².
pub type PoseCov = [[f64; 3]; 3];

/// Applies one step to a pose: the step's `(dx, dy)` rotated by the current heading is added
/// to the position, and the heading grows by `dheading`.
pub fn compose(pose: Pose2, step: &StepPrediction) -> Pose2 {
    let (s, c) = pose.heading.sin_cos();
    Pose2 {
        x: pose.x + c * step.dx - s * step.dy,
        y: pose.y + s * step.dx + c * step.dy,
        heading: pose.heading + step.dheading,
    }
}

/// One step of first-order (EKF-style) covariance propagation.
///
/// With state `p = (x, y, h)` and the step `s = (dx, dy, dh)` in the robot frame, the composed
/// pose is `f(p, s) = (x + R(h)·(dx, dy), h + dh)`; then
/// `P' = Jp · P · Jpᵀ + Js · S · Jsᵀ` with `S = diag(var_dx, var_dy, var_dheading)` (the
/// model's outputs are treated as independent). `Js` rotates the step's covariance into the
/// world frame; `Jp` additionally carries the heading uncertainty accumulated so far into
/// position uncertainty (the lever arm of the step), which is what makes long chains grow
/// their spread faster than a plain sum of rotated step covariances.
pub fn propagate(pose: Pose2, cov: &PoseCov, step: &StepPrediction) -> (Pose2, PoseCov) {
    let (s, c) = pose.heading.sin_cos();
    // ∂(x', y')/∂h
    let dxh = -s * step.dx - c * step.dy;
    let dyh = c * step.dx - s * step.dy;
    let jp = [[1.0, 0.0, dxh], [0.0, 1.0, dyh], [0.0, 0.0, 1.0]];
    let js = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
    let step_var = [
        step.var_dx.max(0.0),
        step.var_dy.max(0.0),
        step.var_dheading.max(0.0),
    ];
    let mut next = [[0.0; 3]; 3];
    for (i, row) in next.iter_mut().enumerate() {
        for (j, out) in row.iter_mut().enumerate() {
            let mut acc = 0.0;
            for k in 0..3 {
                for l in 0..3 {
                    acc += jp[i][k] * cov[k][l] * jp[j][l];
                }
                acc += js[i][k] * step_var[k] * js[j][k];
            }
            *out = acc;
        }
    }
    (compose(pose, step), next)
}

/// Position standard deviation of a pose covariance: `sqrt(var_x + var_y)`, the RMS radial
/// position error (mm).
pub fn position_sd(cov: &PoseCov) -> f64 {
    (cov[0][0] + cov[1][1]).max(0.0).sqrt()
}

/// A chain of steps from a start pose, with propagated uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedChain {
    /// `steps + 1` poses, the start first.
    pub poses: Vec<Pose2>,
    /// Covariance of each pose (zero at the start).
    pub covariances: Vec<PoseCov>,
    /// [`position_sd`] of each pose, mm.
    pub sd_mm: Vec<f64>,
}

/// Chains `steps` from `start` with [`propagate`].
pub fn chain(start: Pose2, steps: &[StepPrediction]) -> PredictedChain {
    let mut poses = vec![start];
    let mut covariances = vec![[[0.0; 3]; 3]];
    let mut pose = start;
    let mut cov = [[0.0; 3]; 3];
    for step in steps {
        (pose, cov) = propagate(pose, &cov, step);
        poses.push(pose);
        covariances.push(cov);
    }
    let sd_mm = covariances.iter().map(position_sd).collect();
    PredictedChain {
        poses,
        covariances,
        sd_mm,
    }
}

/// Heading change wrapped to (−π, π], used for a step's arc shape only.
fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * (a / two_pi).round();
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// `(sin a / a, (1 − cos a) / a)`, stable near 0.
fn arc_factors(a: f64) -> (f64, f64) {
    if a.abs() < 1e-6 {
        (1.0 - a * a / 6.0, a / 2.0)
    } else {
        (a.sin() / a, (1.0 - a.cos()) / a)
    }
}

/// The step's motion approximated as the circular arc through its start and end positions
/// that turns by its heading change (wrapped to (−π, π]), sampled at `segments + 1` evenly
/// spaced points (start and end included).
///
/// The robot actually walks a curve, not the chord; a circular arc is the simplest curve that
/// matches the observed end point and heading change. Its tangent at the start makes an angle
/// of `dheading / 2` with the chord. The sampled polyline lies inside the arc by at most
/// [`arc_sagitta`]; the planner adds that to the clearance so the check stays conservative.
pub fn step_arc(pose: Pose2, step: &StepPrediction, segments: usize) -> Vec<Point2> {
    let segments = segments.max(1);
    let end = compose(pose, step);
    let chord = step.dx.hypot(step.dy);
    let turn = wrap_angle(step.dheading);
    let mut points = Vec::with_capacity(segments + 1);
    points.push(Point2 {
        x: pose.x,
        y: pose.y,
    });
    if chord > 0.0 {
        // Arc length from the chord: L = c · (θ/2) / sin(θ/2).
        let half = turn / 2.0;
        let length = if half.abs() < 1e-6 {
            chord
        } else {
            chord * half / half.sin()
        };
        let start_dir = pose.heading + step.dy.atan2(step.dx) - half;
        let (s, c) = start_dir.sin_cos();
        for i in 1..segments {
            let t = i as f64 / segments as f64;
            let (f, g) = arc_factors(t * turn);
            let (lx, ly) = (length * t * f, length * t * g);
            points.push(Point2 {
                x: pose.x + c * lx - s * ly,
                y: pose.y + s * lx + c * ly,
            });
        }
    }
    points.push(Point2 { x: end.x, y: end.y });
    points
}

/// Largest distance between the arc of [`step_arc`] and its sampled polyline (mm).
pub fn arc_sagitta(step: &StepPrediction, segments: usize) -> f64 {
    let segments = segments.max(1) as f64;
    let turn = wrap_angle(step.dheading).abs();
    let chord = step.dx.hypot(step.dy);
    if turn < 1e-9 || chord == 0.0 {
        return 0.0;
    }
    let radius = chord / (2.0 * (turn / 2.0).sin());
    radius * (1.0 - (turn / (2.0 * segments)).cos())
}

fn sub(a: Point2, b: Point2) -> (f64, f64) {
    (a.x - b.x, a.y - b.y)
}

fn cross(o: Point2, a: Point2, b: Point2) -> f64 {
    let (ax, ay) = sub(a, o);
    let (bx, by) = sub(b, o);
    ax * by - ay * bx
}

/// Distance from `p` to the segment `a–b` (a point when `a == b`).
pub fn point_segment_distance(p: Point2, a: Point2, b: Point2) -> f64 {
    let (abx, aby) = sub(b, a);
    let (apx, apy) = sub(p, a);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        ((apx * abx + apy * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (apx - t * abx).hypot(apy - t * aby)
}

/// `q` lies within the bounding box of `a–b` (used only when the three are collinear).
fn on_segment(a: Point2, b: Point2, q: Point2) -> bool {
    q.x >= a.x.min(b.x) && q.x <= a.x.max(b.x) && q.y >= a.y.min(b.y) && q.y <= a.y.max(b.y)
}

/// Whether two closed segments share a point (proper crossing, touching, collinear overlap).
pub fn segments_intersect(p: &Segment, q: &Segment) -> bool {
    let d1 = cross(q.a, q.b, p.a);
    let d2 = cross(q.a, q.b, p.b);
    let d3 = cross(p.a, p.b, q.a);
    let d4 = cross(p.a, p.b, q.b);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(q.a, q.b, p.a))
        || (d2 == 0.0 && on_segment(q.a, q.b, p.b))
        || (d3 == 0.0 && on_segment(p.a, p.b, q.a))
        || (d4 == 0.0 && on_segment(p.a, p.b, q.b))
}

/// Exact distance between two closed segments: 0 when they intersect or touch, otherwise the
/// smallest end-point-to-segment distance (in the plane the closest pair of two disjoint
/// segments always involves an end point, parallel segments included).
pub fn segment_distance(p: &Segment, q: &Segment) -> f64 {
    if segments_intersect(p, q) {
        return 0.0;
    }
    point_segment_distance(p.a, q.a, q.b)
        .min(point_segment_distance(p.b, q.a, q.b))
        .min(point_segment_distance(q.a, p.a, p.b))
        .min(point_segment_distance(q.b, p.a, p.b))
}

/// Whether the polyline `path` keeps at least `clearance_mm` from every wall.
///
/// Every consecutive pair of points is a segment checked exactly against every wall with
/// [`segment_distance`]; a single point is checked as a degenerate segment. A path that
/// touches a wall (distance 0) is never clear, even with zero clearance. An empty path or a
/// non-finite point is not clear.
pub fn path_clear(path: &[Point2], walls: &[Segment], clearance_mm: f64) -> bool {
    if path.is_empty() || path.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
        return false;
    }
    let pieces: Vec<Segment> = if path.len() == 1 {
        vec![Segment {
            a: path[0],
            b: path[0],
        }]
    } else {
        path.windows(2)
            .map(|w| Segment { a: w[0], b: w[1] })
            .collect()
    };
    pieces.iter().all(|piece| {
        walls.iter().all(|wall| {
            let d = segment_distance(piece, wall);
            d > 0.0 && d >= clearance_mm
        })
    })
}
