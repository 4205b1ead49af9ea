//! The tree of values: strings, settings, quantities with units, points, ranges, lists,
//! intervals and the maze block.

use super::*;

pub(super) fn build_string(pair: &Pair<'_, Rule>, off: usize) -> StringLit {
    let raw = pair.as_str();
    let body = &raw[1..raw.len().saturating_sub(1).max(1)];
    let mut value = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => value.push('\n'),
                Some('t') => value.push('\t'),
                Some(other) => value.push(other),
                None => {}
            }
        } else {
            value.push(c);
        }
    }
    StringLit {
        value,
        span: sp(pair, off),
    }
}

pub(super) fn build_settings(pair: Pair<'_, Rule>, off: usize) -> B<Vec<Setting>> {
    let mut out = Vec::new();
    for s in pair.into_inner() {
        let span = sp(&s, off);
        let mut si = s.into_inner();
        let key = ident(&next(&mut si, off)?, off);
        let value = build_value(next(&mut si, off)?, off)?;
        out.push(Setting { key, value, span });
    }
    Ok(out)
}

pub(super) fn build_value(pair: Pair<'_, Rule>, off: usize) -> B<Value> {
    let p = next(&mut pair.into_inner(), off)?;
    Ok(match p.as_rule() {
        Rule::maze => Value::Maze(build_maze(p, off)?),
        Rule::string => Value::Str(build_string(&p, off)),
        Rule::point => Value::Point(build_point(p, off)?),
        _ => Value::Quantity(build_quantity(p, off)?),
    })
}

pub(super) fn build_item_value(pair: Pair<'_, Rule>, off: usize) -> B<ItemValue> {
    let p = next(&mut pair.into_inner(), off)?;
    Ok(match p.as_rule() {
        Rule::point => ItemValue::Point(build_point(p, off)?),
        _ => ItemValue::Quantity(build_quantity(p, off)?),
    })
}

pub(super) fn build_values(pair: Pair<'_, Rule>, off: usize) -> B<Values> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let p = next(&mut inner, off)?;
    if p.as_rule() == Rule::list {
        let lspan = sp(&p, off);
        let mut items = Vec::new();
        for i in p.into_inner() {
            items.push(build_item_value(i, off)?);
        }
        return Ok(Values::List(items, lspan));
    }
    let q = build_quantity(p, off)?;
    Ok(match inner.next() {
        Some(tail) => Values::Interval(build_interval(q, tail, span, off)?),
        None => Values::One(q),
    })
}

/// An interval from its first quantity and its `.. hi [step s]` tail.
pub(super) fn build_interval(
    lo: Quantity,
    tail: Pair<'_, Rule>,
    span: ast::Span,
    off: usize,
) -> B<Interval> {
    let mut inner = tail.into_inner();
    let hi = build_quantity(next(&mut inner, off)?, off)?;
    let step = match inner.next() {
        Some(_kw) => Some(build_quantity(next(&mut inner, off)?, off)?),
        None => None,
    };
    Ok(Interval { lo, hi, step, span })
}

pub(super) fn build_range(pair: Pair<'_, Rule>, off: usize) -> B<RangeAst> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let lo = build_quantity(next(&mut inner, off)?, off)?;
    let hi = build_quantity(next(&mut inner, off)?, off)?;
    Ok(RangeAst { lo, hi, span })
}

pub(super) fn build_point(pair: Pair<'_, Rule>, off: usize) -> B<Point> {
    let span = sp(&pair, off);
    let mut coords = Vec::new();
    for q in pair.into_inner() {
        coords.push(build_quantity(q, off)?);
    }
    Ok(Point { coords, span })
}

pub(super) fn build_quantity(pair: Pair<'_, Rule>, off: usize) -> B<Quantity> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let expr = build_expr(next(&mut inner, off)?, off)?;
    let unit = inner.next().map(|u| UnitAst {
        symbol: u.as_str().to_string(),
        span: sp(&u, off),
    });
    Ok(Quantity { expr, unit, span })
}

pub(super) fn build_maze(pair: Pair<'_, Rule>, off: usize) -> B<MazeAst> {
    let span = sp(&pair, off);
    let mut maze = MazeAst {
        walls: Vec::new(),
        starts: Vec::new(),
        goals: Vec::new(),
        span,
    };
    for item in pair.into_inner() {
        let ispan = sp(&item, off);
        let rule = item.as_rule();
        let mut ii = item.into_inner();
        match rule {
            Rule::maze_wall => {
                let _kw = next(&mut ii, off)?;
                let mut pts = Vec::new();
                for p in ii {
                    pts.push(build_point(p, off)?);
                }
                maze.walls.push((pts, ispan));
            }
            Rule::maze_start => {
                let _kw = next(&mut ii, off)?;
                let p = build_point(next(&mut ii, off)?, off)?;
                let heading = match ii.next() {
                    Some(_kw) => Some(build_quantity(next(&mut ii, off)?, off)?),
                    None => None,
                };
                maze.starts.push((p, heading, ispan));
            }
            Rule::maze_goal => {
                let _kw = next(&mut ii, off)?;
                let p = build_point(next(&mut ii, off)?, off)?;
                let _kw = next(&mut ii, off)?;
                let r = build_quantity(next(&mut ii, off)?, off)?;
                maze.goals.push((p, r, ispan));
            }
            _ => {}
        }
    }
    Ok(maze)
}
