//! The figure data of `summary.json` (under `figures`, by kind): one typed struct per figure
//! kind. Non-finite numbers are written as `null`; [`crate::report::json_string`] sorts the
//! keys.

use crate::report::stats::Band;
use serde::Serialize;
use std::collections::BTreeMap;

/// One figure's data, serialised as the struct it holds.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum FigureData {
    /// `learning_curve`, `compare_curve`.
    Curves(CurveData),
    Pareto(ParetoData),
    Context(ContextData),
    CpgTrace(CpgTraceData),
    GaitPattern(GaitPatternData),
}

/// The statistic and central band over repeats at one point.
#[derive(Debug, Clone, Serialize)]
pub struct BandData {
    pub stat: f64,
    pub lo: f64,
    pub hi: f64,
    /// Repeats with a value.
    pub n: usize,
}

impl From<&Band> for BandData {
    fn from(b: &Band) -> Self {
        BandData {
            stat: b.stat,
            lo: b.lo,
            hi: b.hi,
            n: b.n,
        }
    }
}

/// `learning_curve` / `compare_curve`.
#[derive(Debug, Clone, Serialize)]
pub struct CurveData {
    pub stat: &'static str,
    pub band: f64,
    pub x: &'static str,
    pub y: String,
    pub series: Vec<CurveSeriesData>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CurveSeriesData {
    pub study: String,
    pub optimizer: &'static str,
    pub points: Vec<CurvePoint>,
}

/// The band at one trial (1-based).
#[derive(Debug, Clone, Serialize)]
pub struct CurvePoint {
    pub trial: usize,
    pub stat: f64,
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
}

/// `pareto_front`.
#[derive(Debug, Clone, Serialize)]
pub struct ParetoData {
    pub objectives: Vec<ObjectiveData>,
    pub series: Vec<ParetoSeries>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ObjectiveData {
    pub text: String,
    pub sense: &'static str,
}

/// One study's (or "combined") front over all repeats, and per repeat.
#[derive(Debug, Clone, Serialize)]
pub struct ParetoSeries {
    pub study: String,
    pub front: Vec<FrontTrial>,
    pub hypervolume: Option<f64>,
    pub repeats: Vec<RepeatFront>,
}

#[derive(Debug, Clone, Serialize)]
pub struct FrontTrial {
    pub objectives: Vec<f64>,
    pub params: BTreeMap<String, f64>,
    pub repeat: usize,
    pub trial: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct RepeatFront {
    pub repeat: usize,
    /// The front's objective vectors (raw values).
    pub front: Vec<Vec<f64>>,
    pub hypervolume: Option<f64>,
}

/// `context_generalisation`.
#[derive(Debug, Clone, Serialize)]
pub struct ContextData {
    pub stat: &'static str,
    pub band: f64,
    pub dims: Vec<String>,
    /// The first objective's text.
    pub y: Option<String>,
    pub series: Vec<ContextSeries>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ContextSeries {
    pub study: String,
    pub points: Vec<ContextPoint>,
}

/// The policy at one test context: the band of its first objective over repeats (`null`
/// when every repeat failed there) and the failures.
#[derive(Debug, Clone, Serialize)]
pub struct ContextPoint {
    pub context: Vec<f64>,
    pub value: Option<BandData>,
    pub failed: usize,
}

/// `cpg_trace`.
#[derive(Debug, Clone, Serialize)]
pub struct CpgTraceData {
    pub study: String,
    pub leg: &'static str,
    pub params: BTreeMap<String, f64>,
    pub duty: f64,
    pub period_s: f64,
    pub samples: usize,
}

/// `gait_pattern`.
#[derive(Debug, Clone, Serialize)]
pub struct GaitPatternData {
    pub panels: Vec<GaitPanelData>,
}

#[derive(Debug, Clone, Serialize)]
pub struct GaitPanelData {
    pub gait: String,
    pub study: String,
    pub params: BTreeMap<String, f64>,
    pub duty: f64,
    /// Per leg, the lift-off phase in gait cycles (`null`: the leg never lifts).
    pub lift_off_cycle: Vec<Option<f64>>,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn non_finite_numbers_are_written_as_null() {
        let point = ContextPoint {
            context: vec![1.0],
            value: Some(BandData {
                stat: f64::NAN,
                lo: f64::NEG_INFINITY,
                hi: 2.0,
                n: 0,
            }),
            failed: 3,
        };
        let text = crate::report::json_string(&FigureData::Context(ContextData {
            stat: "median",
            band: 0.65,
            dims: vec!["x".into()],
            y: None,
            series: vec![ContextSeries {
                study: "s".into(),
                points: vec![point],
            }],
        }))
        .unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let value = &v["series"][0]["points"][0]["value"];
        assert!(value["stat"].is_null() && value["lo"].is_null());
        assert_eq!(value["hi"], 2.0);
        assert!(v["y"].is_null());
    }
}
