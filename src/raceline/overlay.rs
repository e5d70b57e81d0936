//! Two racing lines of one corridor compared node by node, for display
//! (the trainer's line overlay): how far, and to which side, one line runs
//! from the other.
//!
//! Lines of one corridor are offsets `alpha_i` along the same node normals
//! `n_i` of the reference, `r_i = p_i + alpha_i n_i`, so at node `i` the two
//! lines' points are exactly `b_i - a_i` apart along `n_i`: the lateral
//! offset of line `b` from line `a` measured across the track (positive to
//! the left). It is the distance between the lines themselves to first order
//! in the angle between them and the reference (at 10 deg, 1.5 % short).

use crate::track::corridor::Corridor;

/// The offset at one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetPoint {
    /// Distance along the corridor's reference [m].
    pub s_m: f64,
    /// Where line `b` is at this node [m].
    pub x_m: f64,
    pub y_m: f64,
    /// `b - a` along the node normal [m], positive when `b` is left of `a`.
    pub offset_m: f64,
}

/// Line `b` against line `a`, node by node.
#[derive(Debug, Clone, PartialEq)]
pub struct LineOffset {
    pub points: Vec<OffsetPoint>,
    /// Index into `points` of the largest `|b - a|`.
    pub max_index: usize,
    /// Largest `|b - a|` [m].
    pub max_abs_m: f64,
    /// Mean `|b - a|` over the nodes [m].
    pub mean_abs_m: f64,
}

impl LineOffset {
    /// The node of the largest offset.
    pub fn max_point(&self) -> OffsetPoint {
        self.points[self.max_index]
    }
}

/// The offset of line `b` from line `a`, both given as node offsets in
/// corridor `c` (as [`super::RacingLine::offsets_m`]); `None` unless both
/// have one finite offset per node.
pub fn offset_between(c: &Corridor, a: &[f64], b: &[f64]) -> Option<LineOffset> {
    let n = c.len();
    if n == 0 || a.len() != n || b.len() != n || !a.iter().chain(b).all(|x| x.is_finite()) {
        return None;
    }
    let rb = c.points(b);
    let points: Vec<OffsetPoint> = (0..n)
        .map(|i| OffsetPoint {
            s_m: c.reference[i].s_m,
            x_m: rb[i][0],
            y_m: rb[i][1],
            offset_m: b[i] - a[i],
        })
        .collect();
    let (max_index, max_abs_m) =
        points
            .iter()
            .map(|p| p.offset_m.abs())
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (i, d)| if d > best.1 { (i, d) } else { best },
            );
    let mean_abs_m = points.iter().map(|p| p.offset_m.abs()).sum::<f64>() / n as f64;
    Some(LineOffset {
        points,
        max_index,
        max_abs_m,
        mean_abs_m,
    })
}
