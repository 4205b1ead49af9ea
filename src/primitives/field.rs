//! A geodesic distance-to-goal field over the maze, so that the planner's score rewards
//! progress around walls rather than towards the goal through them.
//!
//! With a plain Euclidean score, a candidate that walks straight at the goal and stops in
//! front of the wall scores better than one that walks round the wall's end; random shooting
//! with mostly short steps then gets stuck in that local minimum. The field is Dijkstra on a
//! square grid (8-connected, steps of one cell or one diagonal) over the cells that keep the
//! clearance from every wall, seeded with the cells inside the goal region at their distance to
//! the goal centre; no grid move crosses a wall. Near the goal, in open space, it equals the
//! distance to the goal centre up to the grid's octile error (≤ 8%).

use super::geometry::{path_clear, segments_intersect};
use crate::spec::{Maze, Point2, Segment};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Most cells per axis (keeps the field small whatever the maze's extent).
const MAX_CELLS_PER_AXIS: usize = 400;

pub(crate) struct GoalField {
    origin: Point2,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Geodesic distance to the goal centre per cell (row-major, y outer); ∞ when blocked or
    /// cut off.
    value: Vec<f64>,
    /// Largest finite value (fallback penalty base).
    max_finite: f64,
}

#[derive(PartialEq)]
struct Entry(f64, usize);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    // Min-heap on the distance; ties by index for determinism.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl GoalField {
    /// `None` when the maze has no walls (the Euclidean distance is then exact) or a bad cell.
    pub(crate) fn new(maze: &Maze, clearance_mm: f64, cell_mm: f64) -> Option<Self> {
        if maze.walls.is_empty() || !(cell_mm.is_finite() && cell_mm > 0.0) {
            return None;
        }
        let mut xs: Vec<f64> = vec![maze.start.x, maze.goal.center.x];
        let mut ys: Vec<f64> = vec![maze.start.y, maze.goal.center.y];
        for w in &maze.walls {
            xs.extend([w.a.x, w.b.x]);
            ys.extend([w.a.y, w.b.y]);
        }
        let (min_x, max_x) = bounds(&xs)?;
        let (min_y, max_y) = bounds(&ys)?;
        let extent = (max_x - min_x).max(max_y - min_y);
        let cell = cell_mm.max(extent / MAX_CELLS_PER_AXIS as f64);
        let nx = ((max_x - min_x) / cell).ceil() as usize + 1;
        let ny = ((max_y - min_y) / cell).ceil() as usize + 1;
        let origin = Point2 { x: min_x, y: min_y };
        let centre_of = |i: usize| Point2 {
            x: origin.x + (i % nx) as f64 * cell,
            y: origin.y + (i / nx) as f64 * cell,
        };
        let free: Vec<bool> = (0..nx * ny)
            .map(|i| path_clear(&[centre_of(i)], &maze.walls, clearance_mm))
            .collect();
        let mut value = vec![f64::INFINITY; nx * ny];
        let mut heap = BinaryHeap::new();
        let goal = maze.goal.center;
        for i in 0..nx * ny {
            let c = centre_of(i);
            let d = (c.x - goal.x).hypot(c.y - goal.y);
            if free[i] && d <= maze.goal.radius.max(cell) {
                value[i] = d;
                heap.push(Entry(d, i));
            }
        }
        let moves: [(isize, isize, f64); 8] = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, std::f64::consts::SQRT_2),
            (1, -1, std::f64::consts::SQRT_2),
            (-1, 1, std::f64::consts::SQRT_2),
            (-1, -1, std::f64::consts::SQRT_2),
        ];
        while let Some(Entry(d, i)) = heap.pop() {
            if d > value[i] {
                continue;
            }
            let (ix, iy) = ((i % nx) as isize, (i / nx) as isize);
            for &(mx, my, len) in &moves {
                let (jx, jy) = (ix + mx, iy + my);
                if jx < 0 || jy < 0 || jx >= nx as isize || jy >= ny as isize {
                    continue;
                }
                let j = jy as usize * nx + jx as usize;
                let nd = d + len * cell;
                if !free[j] || nd >= value[j] {
                    continue;
                }
                let step = Segment {
                    a: centre_of(i),
                    b: centre_of(j),
                };
                if maze.walls.iter().any(|w| segments_intersect(&step, w)) {
                    continue;
                }
                value[j] = nd;
                heap.push(Entry(nd, j));
            }
        }
        let max_finite = value
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        Some(Self {
            origin,
            cell,
            nx,
            ny,
            value,
            max_finite,
        })
    }

    /// Geodesic distance from `p` to the goal centre: the best of the four surrounding cells'
    /// values plus the straight distance to that cell. Where no surrounding cell reaches the
    /// goal, the Euclidean distance plus the field's largest value (worse than any connected
    /// position).
    pub(crate) fn distance(&self, p: Point2, euclidean: f64) -> f64 {
        let fx = (p.x - self.origin.x) / self.cell;
        let fy = (p.y - self.origin.y) / self.cell;
        let mut best = f64::INFINITY;
        if fx.is_finite() && fy.is_finite() {
            let (x0, y0) = (fx.floor(), fy.floor());
            for (cx, cy) in [
                (x0, y0),
                (x0 + 1.0, y0),
                (x0, y0 + 1.0),
                (x0 + 1.0, y0 + 1.0),
            ] {
                if cx < 0.0 || cy < 0.0 || cx >= self.nx as f64 || cy >= self.ny as f64 {
                    continue;
                }
                let v = self.value[cy as usize * self.nx + cx as usize];
                if v.is_finite() {
                    let c = Point2 {
                        x: self.origin.x + cx * self.cell,
                        y: self.origin.y + cy * self.cell,
                    };
                    best = best.min(v + (p.x - c.x).hypot(p.y - c.y));
                }
            }
        }
        if best.is_finite() {
            best
        } else {
            euclidean + self.max_finite
        }
    }
}

fn bounds(v: &[f64]) -> Option<(f64, f64)> {
    if v.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some((lo, hi))
}
