//! `robot hexapod { ... }`: model overrides and terrain (flat, incline, maze).

use super::*;

const TERRAINS: [&str; 3] = ["flat", "incline", "maze"];

/// How far from the origin a maze's walls, start and goal may lie, mm (5 m; the simulated
/// ground reaches 10 m).
const MAZE_EXTENT_MM: f64 = 5000.0;

impl Cx {
    pub(super) fn robot(
        &mut self,
        robot: Option<&ast::Statement>,
        ctx: &[String],
        used: &mut Vec<String>,
    ) -> RobotSpec {
        let mut spec = RobotSpec {
            model: "hexapod".into(),
            terrain: Terrain::Flat,
            overrides: BTreeMap::new(),
        };
        let Some(K::Robot { model, settings }) = robot.map(|s| &s.kind) else {
            return spec;
        };
        if model.name != "hexapod" {
            self.err(Error::UnknownName {
                what: "robot model",
                name: model.name.clone(),
                span: model.span.miette(),
                help: did_you_mean(&model.name, ["hexapod"]).or_else(|| {
                    Some("the built-in robot is 'hexapod'; use `evaluator command \"...\"` for others".into())
                }),
            });
        }
        let mut seen: BTreeMap<String, ast::Span> = BTreeMap::new();
        for s in settings {
            if !self.first_occurrence(&mut seen, "robot setting", &s.key) {
                continue;
            }
            if s.key.name == "terrain" {
                if let Some(t) = self.terrain(&s.value, ctx, used) {
                    spec.terrain = t;
                }
                continue;
            }
            let Some((_, d, u)) = HEXAPOD_OVERRIDES.iter().find(|(n, _, _)| *n == s.key.name)
            else {
                let known: Vec<&str> = std::iter::once("terrain")
                    .chain(HEXAPOD_OVERRIDES.iter().map(|(n, _, _)| *n))
                    .collect();
                self.err(Error::UnknownName {
                    what: "robot setting",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    help: did_you_mean(&s.key.name, known.iter().copied())
                        .or_else(|| Some(format!("settings: {}", known.join(", ")))),
                });
                continue;
            };
            let what = format!("robot setting '{}'", s.key.name);
            if let Some(q) = self.quantity_value(&s.value, &what) {
                if let Some((v, unit)) = self.quantity(q, &what, *d, *u) {
                    let v = v * unit.scale();
                    let (lo, hi, range) = hexapod_setting_range(&s.key.name).unwrap_or((
                        0.0,
                        f64::INFINITY,
                        "[0, ∞)",
                    ));
                    if s.key.name == "substeps" && v.fract() != 0.0 {
                        self.err(Error::NotInteger {
                            what,
                            value: fmt_num(v),
                            span: q.span.miette(),
                        });
                    } else if !(lo..=hi).contains(&v) {
                        self.err(Error::OutOfRange {
                            what,
                            value: fmt_num(v),
                            range: range.into(),
                            span: q.span.miette(),
                        });
                    } else {
                        spec.overrides.insert(s.key.name.clone(), v);
                    }
                }
            }
        }
        spec
    }

    pub(super) fn terrain(
        &mut self,
        v: &ast::Value,
        ctx: &[String],
        used: &mut Vec<String>,
    ) -> Option<Terrain> {
        match v {
            ast::Value::Maze(m) => self.maze(m).map(Terrain::Maze),
            ast::Value::Quantity(q) => {
                if let Some(id) = q.as_name() {
                    return self.named_terrain(&id);
                }
                if let (ast::ExprKind::Call(f, args), None) = (&q.expr.kind, &q.unit) {
                    return self.incline(q, f, args, ctx, used);
                }
                self.err(Error::WrongKind {
                    what: "terrain".into(),
                    expected: "flat, incline(...) or maze { ... }".into(),
                    found: "a number".into(),
                    span: q.span.miette(),
                });
                None
            }
            other => {
                self.err(Error::WrongKind {
                    what: "terrain".into(),
                    expected: "flat, incline(...) or maze { ... }".into(),
                    found: value_kind(other).into(),
                    span: other.span().miette(),
                });
                None
            }
        }
    }

    /// `terrain = flat` (any other bare name is an error).
    fn named_terrain(&mut self, id: &ast::Ident) -> Option<Terrain> {
        if id.name == "flat" {
            return Some(Terrain::Flat);
        }
        self.err(Error::UnknownName {
            what: "terrain",
            name: id.name.clone(),
            span: id.span.miette(),
            help: did_you_mean(&id.name, TERRAINS)
                .or_else(|| Some("terrains: flat, incline(ANGLE or CONTEXT), maze { ... }".into())),
        });
        None
    }

    /// `terrain = incline(ANGLE)` or `incline(CONTEXT)` (any other call is an error).
    fn incline(
        &mut self,
        q: &ast::Quantity,
        f: &ast::Ident,
        args: &[ast::Arg],
        ctx: &[String],
        used: &mut Vec<String>,
    ) -> Option<Terrain> {
        if f.name != "incline" {
            self.err(Error::UnknownName {
                what: "terrain",
                name: f.name.clone(),
                span: f.span.miette(),
                help: did_you_mean(&f.name, TERRAINS),
            });
            return None;
        }
        let [ast::Arg::Quantity(a)] = args else {
            self.err(Error::WrongCount {
                what: "incline()".into(),
                expected: "one angle or context name".into(),
                found: args.len(),
                span: q.span.miette(),
            });
            return None;
        };
        match a.as_name() {
            Some(id) if id.name != "pi" => self.incline_context(&id, ctx, used),
            _ => self.incline_angle(a),
        }
    }

    /// `incline(CONTEXT)`: the context must be declared; it is then used.
    fn incline_context(
        &mut self,
        id: &ast::Ident,
        ctx: &[String],
        used: &mut Vec<String>,
    ) -> Option<Terrain> {
        if ctx.contains(&id.name) {
            used.push(id.name.clone());
            return Some(Terrain::Incline(spec::Quantity::Context(id.name.clone())));
        }
        self.err(Error::UnknownName {
            what: "context",
            name: id.name.clone(),
            span: id.span.miette(),
            help: did_you_mean(&id.name, ctx.iter().map(String::as_str)).or_else(|| {
                Some(format!(
                    "declare it: `context {} in [0 deg, 30 deg] train [...]`",
                    id.name
                ))
            }),
        });
        None
    }

    /// `incline(ANGLE)`: an angle with its unit, strictly inside (-90 deg, 90 deg).
    fn incline_angle(&mut self, a: &ast::Quantity) -> Option<Terrain> {
        if a.unit.is_none() {
            self.err(Error::UnitMismatch {
                what: "an incline angle".into(),
                expected: Dim::Angle.describe().into(),
                found: "a plain number".into(),
                span: a.span.miette(),
                help: Some("write e.g. incline(12 deg)".into()),
            });
            return None;
        }
        let angle = self.quantity_as(a, "an incline angle", Unit::Rad)?;
        if angle.abs() >= std::f64::consts::FRAC_PI_2 {
            self.err(Error::OutOfRange {
                what: "the incline angle".into(),
                value: fmt_q(angle.to_degrees(), Unit::Deg),
                range: "(-90 deg, 90 deg)".into(),
                span: a.span.miette(),
            });
            return None;
        }
        Some(Terrain::Incline(spec::Quantity::Fixed(angle)))
    }

    pub(super) fn point2(&mut self, p: &ast::Point, what: &str) -> Option<Point2> {
        if p.coords.len() != 2 {
            self.err(Error::WrongCount {
                what: what.to_string(),
                expected: "2 coordinates (x, y)".into(),
                found: p.coords.len(),
                span: p.span.miette(),
            });
            return None;
        }
        let x = self.maze_coordinate(&p.coords[0], what);
        let y = self.maze_coordinate(&p.coords[1], what);
        Some(Point2 { x: x?, y: y? })
    }

    /// One coordinate of a maze point, mm: within [`MAZE_EXTENT_MM`] of the origin (E023),
    /// well inside the simulated ground (20 m across, centred on the origin), so the robot
    /// never walks off its edge and rapier's f32 positions keep micrometres.
    fn maze_coordinate(&mut self, q: &ast::Quantity, what: &str) -> Option<f64> {
        let v = self.quantity_as(q, what, Unit::Millimetre)?;
        if v.abs() <= MAZE_EXTENT_MM {
            return Some(v);
        }
        self.err(Error::OutOfRange {
            what: format!("a coordinate of {what}"),
            value: match v {
                v if v.abs() >= 1e9 => format!("{v:e} mm"),
                v => fmt_q(v, Unit::Millimetre),
            },
            range: format!("[-{MAZE_EXTENT_MM} mm, {MAZE_EXTENT_MM} mm]"),
            span: q.span.miette(),
        });
        None
    }

    pub(super) fn maze(&mut self, m: &ast::MazeAst) -> Option<Maze> {
        let walls = self.maze_walls(m);
        let start = self.maze_start(m);
        let goal = self.maze_goal(m);
        if let (Some(walls), Some(start), Some(first)) = (&walls, &start, m.starts.first()) {
            self.start_clear(walls, start, first.2);
        }
        Some(Maze {
            walls: walls?,
            start: start?,
            goal: goal?,
        })
    }

    /// The robot must fit at its start: every wall at least the footprint radius away (the
    /// planner refuses it otherwise, after the data run and the accuracy map).
    fn start_clear(&mut self, walls: &[Segment], start: &Pose2, span: ast::Span) {
        let at = Point2 {
            x: start.x,
            y: start.y,
        };
        let radius = crate::primitives::FOOTPRINT_RADIUS_MM;
        let nearest = walls
            .iter()
            .map(|w| crate::primitives::point_segment_distance(at, w.a, w.b))
            .fold(f64::INFINITY, f64::min);
        if nearest < radius {
            self.err(Error::Conflict {
                what: format!(
                    "the maze's start is {} mm from a wall, inside the robot's footprint \
                     ({radius} mm radius)",
                    fmt_num((nearest * 100.0).round() / 100.0)
                ),
                span: span.miette(),
                label: "the robot does not fit here".into(),
                help: Some(format!(
                    "move the start, or the wall, at least {radius} mm apart"
                )),
            });
        }
    }

    /// Every `wall a -> b -> ...` as segments; at least one wall.
    fn maze_walls(&mut self, m: &ast::MazeAst) -> Option<Vec<Segment>> {
        let mut ok = true;
        let mut walls = Vec::new();
        for (pts, _) in &m.walls {
            let pts: Vec<Option<Point2>> =
                pts.iter().map(|p| self.point2(p, "a wall point")).collect();
            for w in pts.windows(2) {
                match (w[0], w[1]) {
                    (Some(a), Some(b)) => walls.push(Segment { a, b }),
                    _ => ok = false,
                }
            }
        }
        if m.walls.is_empty() && !self.suppress_missing {
            self.err(Error::WrongCount {
                what: "a maze".into(),
                expected: "at least one wall".into(),
                found: 0,
                span: m.span.miette(),
            });
            ok = false;
        }
        ok.then_some(walls)
    }

    /// Exactly one `start (x, y, heading)` or `start (x, y) heading`; heading 0 by default.
    fn maze_start(&mut self, m: &ast::MazeAst) -> Option<Pose2> {
        let (p, heading, _) = self.exactly_one(&m.starts, |s| s.2, m.span, "start")?;
        let (xy, h) = if p.coords.len() == 3 && heading.is_none() {
            let x = self.maze_coordinate(&p.coords[0], "the start");
            let y = self.maze_coordinate(&p.coords[1], "the start");
            let h = self.quantity_as(&p.coords[2], "the start heading", Unit::Rad);
            (x.zip(y).map(|(x, y)| Point2 { x, y }), h)
        } else {
            let xy = self.point2(p, "the start");
            let h = match heading {
                Some(q) => self.quantity_as(q, "the start heading", Unit::Rad),
                None => Some(0.0),
            };
            (xy, h)
        };
        let heading_span = match (p.coords.get(2), heading) {
            (_, Some(q)) => q.span,
            (Some(q), None) => q.span,
            (None, None) => p.span,
        };
        let h = h.filter(|&h| self.start_heading_in_range(h, heading_span));
        xy.zip(h).map(|(p, h)| Pose2 {
            x: p.x,
            y: p.y,
            heading: h,
        })
    }

    /// A start heading beyond one turn either way is refused (E023): beyond a few turns a
    /// float no longer holds the angle's fraction of a turn (1e50° is no direction at all),
    /// and within one turn every direction can be written.
    fn start_heading_in_range(&mut self, h: f64, span: ast::Span) -> bool {
        let turn = std::f64::consts::TAU;
        if h.abs() <= turn * (1.0 + 1e-12) {
            return true;
        }
        self.err(Error::OutOfRange {
            what: "the start heading".into(),
            value: match h.to_degrees() {
                d if d.abs() >= 1e6 => format!("{d:e}°"),
                d => format!("{}°", fmt_num(d)),
            },
            range: "[-360°, 360°]".into(),
            span: span.miette(),
        });
        false
    }

    /// The one `start` or `goal` of a maze (else an error at the second one, or at the maze
    /// when there is none).
    fn exactly_one<'t, T>(
        &mut self,
        list: &'t [T],
        span: impl Fn(&T) -> ast::Span,
        maze: ast::Span,
        what: &str,
    ) -> Option<&'t T> {
        if let [one] = list {
            return Some(one);
        }
        self.err(Error::WrongCount {
            what: "a maze".into(),
            expected: format!("exactly one {what}"),
            found: list.len(),
            span: list.get(1).map_or(maze, span).miette(),
        });
        None
    }

    /// Exactly one `goal (x, y) radius R`, R > 0.
    fn maze_goal(&mut self, m: &ast::MazeAst) -> Option<Goal> {
        let (p, r, _) = self.exactly_one(&m.goals, |g| g.2, m.span, "goal")?;
        let center = self.point2(p, "the goal");
        let radius = self.quantity_as(r, "the goal radius", Unit::Millimetre)?;
        if radius <= 0.0 {
            self.err(Error::OutOfRange {
                what: "the goal radius".into(),
                value: fmt_q(radius, Unit::Millimetre),
                range: "(0 mm, ∞)".into(),
                span: r.span.miette(),
            });
            return None;
        }
        center.map(|center| Goal { center, radius })
    }
}
