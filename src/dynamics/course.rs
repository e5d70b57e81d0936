//! Paths for the path-following manoeuvres: the ISO 3888-1 double lane
//! change (and its first half as a single lane change), a constant-radius
//! circle, and a straight line.
//!
//! ISO 3888-1:2018 (*Passenger cars — Test track for a severe lane-change
//! manoeuvre — Part 1: Double lane-change*), track for a car of width `w`:
//!
//! ```text
//!  section   1      2        3       4        5 + 6
//!  length    15 m   30 m     25 m    25 m     30 m
//!  lane      1.1w+0.25       1.2w+0.25        1.3w+0.25
//!  centre    0      ->       3.5 m   ->       0
//! ```
//!
//! The lanes are the gates; the driver follows their centre line joined
//! by quintic transitions `y = Y (10 s^3 - 15 s^4 + 6 s^5)` (zero slope and
//! curvature at both ends). The offset of 3.5 m is taken between the lane
//! centre lines. Lane changes go to the left (+y).

use std::f64::consts::PI;

/// One gated lane: `x` from `x0_m` to `x1_m` with its centre and width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    pub x0_m: f64,
    pub x1_m: f64,
    pub centre_m: f64,
    pub width_m: f64,
}

/// A lateral transition of the centre line from `y0` to `y1` between `x0` and `x1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Transition {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

/// A lane-change course: gates and the centre line through them.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneCourse {
    pub gates: Vec<Gate>,
    transitions: Vec<Transition>,
    /// Where the course ends [m].
    pub end_x_m: f64,
}

/// Lateral offset of the ISO 3888-1 lanes [m].
pub const ISO3888_OFFSET_M: f64 = 3.5;

impl LaneCourse {
    /// The ISO 3888-1 double lane change for a car `width_m` wide.
    pub fn iso3888_double(width_m: f64) -> LaneCourse {
        let y = ISO3888_OFFSET_M;
        LaneCourse {
            gates: vec![
                gate(0.0, 15.0, 0.0, 1.1 * width_m + 0.25),
                gate(45.0, 70.0, y, 1.2 * width_m + 0.25),
                gate(95.0, 125.0, 0.0, 1.3 * width_m + 0.25),
            ],
            transitions: vec![
                Transition {
                    x0: 15.0,
                    x1: 45.0,
                    y0: 0.0,
                    y1: y,
                },
                Transition {
                    x0: 70.0,
                    x1: 95.0,
                    y0: y,
                    y1: 0.0,
                },
            ],
            end_x_m: 125.0,
        }
    }

    /// A single lane change: the first three sections of ISO 3888-1 (15 m
    /// lane, 30 m transition, 25 m lane 3.5 m to the left), then the new
    /// lane continues.
    pub fn iso3888_single(width_m: f64) -> LaneCourse {
        let mut c = LaneCourse::iso3888_double(width_m);
        c.gates.truncate(2);
        c.transitions.truncate(1);
        c.end_x_m = 70.0;
        c
    }

    /// Centre line `y(x)` and its slope.
    pub fn centre(&self, x: f64) -> (f64, f64) {
        let (y, slope, _) = self.centre_d2(x);
        (y, slope)
    }

    /// Centre line `y(x)` with its first and second derivatives.
    pub fn centre_d2(&self, x: f64) -> (f64, f64, f64) {
        let mut y = self.transitions.first().map(|t| t.y0).unwrap_or(0.0);
        for t in &self.transitions {
            if x >= t.x1 {
                y = t.y1;
            } else if x > t.x0 {
                let len = t.x1 - t.x0;
                let s = (x - t.x0) / len;
                let dy = t.y1 - t.y0;
                let y = t.y0 + dy * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                let d1 = dy * 30.0 * s * s * (1.0 - s) * (1.0 - s) / len;
                let d2 = dy * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (len * len);
                return (y, d1, d2);
            } else {
                break;
            }
        }
        (y, 0.0, 0.0)
    }
}

fn gate(x0: f64, x1: f64, centre: f64, width: f64) -> Gate {
    Gate {
        x0_m: x0,
        x1_m: x1,
        centre_m: centre,
        width_m: width,
    }
}

/// A path to follow.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    Straight,
    Lanes(LaneCourse),
    /// A left-hand circle of this radius from the origin, heading +x.
    Circle {
        radius_m: f64,
    },
}

/// Where the car is relative to a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPosition {
    /// Distance along the path [m].
    pub s_m: f64,
    /// Lateral deviation [m], positive = left of the path.
    pub deviation_m: f64,
    /// The path's heading at that point [rad].
    pub heading_rad: f64,
}

impl Path {
    /// Position of the point `(x, y)` relative to the path; `heading` (the
    /// car's) resolves which lap of a circle it is on.
    #[inline(always)]
    pub fn locate(&self, x: f64, y: f64, heading: f64) -> PathPosition {
        match self {
            Path::Straight => PathPosition {
                s_m: x,
                deviation_m: y,
                heading_rad: 0.0,
            },
            Path::Lanes(c) => {
                let (yc, slope) = c.centre(x);
                PathPosition {
                    s_m: x,
                    deviation_m: (y - yc) / (1.0 + slope * slope).sqrt(),
                    heading_rad: slope.atan(),
                }
            }
            Path::Circle { radius_m } => {
                let r = *radius_m;
                let theta = x.atan2(r - y);
                let turns = ((heading - theta) / (2.0 * PI)).round();
                let theta = theta + 2.0 * PI * turns;
                PathPosition {
                    s_m: r * theta,
                    deviation_m: r - x.hypot(r - y),
                    heading_rad: theta,
                }
            }
        }
    }

    /// The point `preview_m` ahead along the path of the car at `(x, y)`.
    pub fn preview(&self, x: f64, y: f64, heading: f64, preview_m: f64) -> (f64, f64) {
        match self {
            Path::Straight => (x + preview_m, 0.0),
            Path::Lanes(c) => {
                let xp = x + preview_m;
                (xp, c.centre(xp).0)
            }
            Path::Circle { radius_m } => {
                let r = *radius_m;
                let at = self.locate(x, y, heading);
                let theta = (at.s_m + preview_m) / r;
                (r * theta.sin(), r - r * theta.cos())
            }
        }
    }

    /// The path's own curvature at distance `s` [1/m] (for lanes `s` is `x`).
    pub fn curvature(&self, s_m: f64) -> f64 {
        match self {
            Path::Straight => 0.0,
            Path::Circle { radius_m } => 1.0 / radius_m,
            Path::Lanes(c) => {
                let (_, d1, d2) = c.centre_d2(s_m);
                d2 / (1.0 + d1 * d1).powf(1.5)
            }
        }
    }
}

/// How far the car's footprint (between the axles, `a` ahead of and `b`
/// behind the CG, `width` wide) at `(x, y, psi)` reaches outside the gate
/// it is in [m] (0 inside, or outside every gate).
pub fn gate_excess(gates: &[Gate], x: f64, y: f64, psi: f64, a: f64, b: f64, width: f64) -> f64 {
    let (sin_p, cos_p) = psi.sin_cos();
    let mut worst: f64 = 0.0;
    for (cx, cy) in [
        (a, width / 2.0),
        (a, -width / 2.0),
        (-b, width / 2.0),
        (-b, -width / 2.0),
    ] {
        let px = x + cx * cos_p - cy * sin_p;
        let py = y + cx * sin_p + cy * cos_p;
        for g in gates {
            if px >= g.x0_m && px <= g.x1_m {
                let excess = (py - g.centre_m).abs() - g.width_m / 2.0;
                worst = worst.max(excess);
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso3888_centre_line_joins_the_lanes_smoothly() {
        let c = LaneCourse::iso3888_double(1.8);
        assert_eq!(c.centre(10.0), (0.0, 0.0));
        assert!((c.centre(50.0).0 - 3.5).abs() < 1e-12);
        assert!((c.centre(30.0).0 - 1.75).abs() < 1e-12);
        assert!(c.centre(110.0).0.abs() < 1e-12);
        // Slope continuous at the ends and largest mid-transition (15/8 Y/len).
        assert!(c.centre(15.0 + 1e-9).1.abs() < 1e-6);
        assert!((c.centre(30.0).1 - 15.0 / 8.0 * 3.5 / 30.0).abs() < 1e-12);
        assert!((c.gates[2].width_m - (1.3 * 1.8 + 0.25)).abs() < 1e-12);
    }

    #[test]
    fn circle_locates_points_and_laps() {
        let p = Path::Circle { radius_m: 50.0 };
        let at = p.locate(50.0, 50.0, PI / 2.0);
        assert!((at.s_m - 50.0 * PI / 2.0).abs() < 1e-9);
        assert!(at.deviation_m.abs() < 1e-9);
        // Inside the circle is left of a left-hand path.
        assert!(p.locate(0.0, 1.0, 0.0).deviation_m > 0.99);
        // One lap on: same point, s grows by the circumference.
        let lap = p.locate(0.0, 0.0, 2.0 * PI);
        assert!((lap.s_m - 2.0 * PI * 50.0).abs() < 1e-9);
    }
}
