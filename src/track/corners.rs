//! Corners from curvature alone; [`crate::sim::Lap::detect_corners`] uses
//! the same runs and adds speeds and phases. A corner is a run of stations with
//! `|kappa| > CORNER_CURVATURE_PER_M` (radius below 250 m) of one sign; runs
//! of the same direction closer than 20 m merge; runs shorter than 10 m or
//! turning less than 10 degrees are dropped.

use super::Station;

/// Curvature above which a station belongs to a corner [1/m] (radius below 250 m).
pub const CORNER_CURVATURE_PER_M: f64 = 1.0 / 250.0;

/// A corner as a station index range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerRun {
    pub start_idx: usize,
    pub end_idx: usize,
    /// +1 left, -1 right.
    pub sign: i32,
    /// Smallest radius in the run [m].
    pub min_radius_m: f64,
}

/// Find the corners of a station sequence (see the module doc).
pub fn find_corners(stations: &[Station]) -> Vec<CornerRun> {
    let s: Vec<f64> = stations.iter().map(|p| p.s_m).collect();
    let k: Vec<f64> = stations.iter().map(|p| p.curvature_per_m).collect();
    find_corner_runs(&s, &k)
}

/// [`find_corners`] on plain distance and curvature arrays.
pub fn find_corner_runs(s_m: &[f64], kappa: &[f64]) -> Vec<CornerRun> {
    let n = s_m.len().min(kappa.len());
    if n < 3 {
        return Vec::new();
    }
    let sign = |k: f64| {
        if k > CORNER_CURVATURE_PER_M {
            1
        } else if k < -CORNER_CURVATURE_PER_M {
            -1
        } else {
            0
        }
    };
    let mut runs: Vec<(usize, usize, i32)> = Vec::new();
    let mut i = 0;
    while i < n {
        let sg = sign(kappa[i]);
        if sg == 0 {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < n && sign(kappa[i + 1]) == sg {
            i += 1;
        }
        runs.push((start, i, sg));
        i += 1;
    }
    let mut merged: Vec<(usize, usize, i32)> = Vec::new();
    for r in runs {
        if let Some(last) = merged.last_mut()
            && last.2 == r.2
            && s_m[r.0] - s_m[last.1] < 20.0
        {
            last.1 = r.1;
            continue;
        }
        merged.push(r);
    }
    merged.retain(|&(a, b, _)| {
        let len = s_m[b] - s_m[a];
        let turn: f64 = (a..b)
            .map(|j| 0.5 * (kappa[j] + kappa[j + 1]) * (s_m[j + 1] - s_m[j]))
            .sum::<f64>()
            .abs();
        len >= 10.0 && turn.to_degrees() >= 10.0
    });
    merged
        .into_iter()
        .map(|(a, b, sg)| CornerRun {
            start_idx: a,
            end_idx: b,
            sign: sg,
            min_radius_m: (a..=b)
                .map(|j| 1.0 / kappa[j].abs().max(1e-9))
                .fold(f64::INFINITY, f64::min),
        })
        .collect()
}
