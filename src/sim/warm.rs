//! Warm starts across laps: what each of a lap's searches ended on at each
//! station (cornering speed, traction and braking edges with their slopes,
//! each axle's capacity slip angle per kind of search, each axle's slip
//! angle), kept so that the next lap of the same course, after a small
//! change to the car (a setup step, a remedy), starts every search at the
//! same station from there instead of from the neighbouring station's
//! answer.
//!
//! Only the capacity and slip-angle searches are seeded. Seeding the
//! traction and braking edges and the cornering speed from the previous
//! lap was tried: those margins have several roots at knife-edge stations
//! and the lap moved by up to 1e-2 of its time (GT3, autocross, large
//! setup change). With the capacity and slip seeds alone, warm and cold
//! laps agree to 3.4e-10 of the lap time on every shipped car and track
//! after one setup step and after large changes (`tests/solver_warm.rs`),
//! but not always: the capacity of two tyres whose peaks lie far apart
//! can have two local maxima between them, and the troubleshooter's
//! remedy laps (GT3, club circuit, front bar 600 -> 90 N m/deg) moved by
//! 1.2e-5 of the lap time warm-started from the baseline. The saving is
//! small (4.5 % of a Spa lap's instructions, none on the club circuit),
//! so the trainer and the troubleshooter solve cold; the API stays for
//! measured use. A cold lap (no start) is bit for bit the lap without
//! this module: seeding does nothing then.

use crate::vehicle::Hints;

/// Kinds of search at a station, each with its own capacity slip angles
/// (the loads, hence the axles' peaks, differ between them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Search {
    /// The acceleration limit (traction edge and its feasibility check).
    Traction = 0,
    /// The braking edge.
    Braking = 1,
    /// The cornering limit and the coasting check.
    Corner = 2,
    /// The channels' operating point and slip solve.
    Channels = 3,
}

/// One station's starts, NaN where the previous lap had none (plain
/// floats: a lap's record is written once per search).
#[derive(Debug, Clone, Copy)]
pub(super) struct StationWarm {
    /// Each axle's capacity slip angle [rad], per kind of search.
    alpha: [[f64; 2]; 4],
    /// Each axle's slip angle in the channels [rad].
    slip: [f64; 2],
}

impl Default for StationWarm {
    fn default() -> Self {
        StationWarm {
            alpha: [[f64::NAN; 2]; 4],
            slip: [f64::NAN; 2],
        }
    }
}

/// A recorded float of an option (NaN for `None`).
#[inline]
fn put(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

/// A solved lap's per-station starts for the next lap of the same
/// [`Course`](super::Course) (returned by
/// [`Simulator::run_course`](super::Simulator::run_course)). A start from
/// another course is ignored (the lap is solved cold), so a stale start
/// cannot be applied to the wrong stations.
#[derive(Debug, Clone)]
pub struct WarmStart {
    course_id: u64,
    stations: Vec<StationWarm>,
}

impl WarmStart {
    /// Number of stations it holds.
    pub fn len(&self) -> usize {
        self.stations.len()
    }

    pub fn is_empty(&self) -> bool {
        self.stations.is_empty()
    }

    /// True when it was made on the course with identity `course_id`.
    pub(super) fn fits(&self, course_id: u64, n: usize) -> bool {
        self.course_id == course_id && self.stations.len() == n
    }
}

/// The hints of one solve, with the previous lap's per-station starts (if
/// any) and the record of this lap's.
pub(super) struct Hinted<'a> {
    pub h: Hints,
    prev: Option<&'a [StationWarm]>,
    next: Vec<StationWarm>,
}

impl<'a> Hinted<'a> {
    pub fn new(n: usize, prev: Option<&'a [StationWarm]>) -> Hinted<'a> {
        Hinted {
            h: Hints::default(),
            prev,
            next: vec![StationWarm::default(); n],
        }
    }

    /// `prev`'s stations when `warm` fits the course `(id, n)`.
    pub fn stations_of(warm: Option<&WarmStart>, id: u64, n: usize) -> Option<&[StationWarm]> {
        warm.filter(|w| w.fits(id, n))
            .map(|w| w.stations.as_slice())
    }

    /// Run search `s` at station `i` (`f` on the hints), started from the
    /// previous lap's end there and recorded for the next lap.
    #[inline(always)]
    pub fn at<T>(&mut self, i: usize, s: Search, f: impl FnOnce(&mut Hints) -> T) -> T {
        self.seed(i, s);
        let out = f(&mut self.h);
        self.keep(i, s);
        out
    }

    #[inline(always)]
    fn seed(&mut self, i: usize, s: Search) {
        let Some(p) = self.prev else { return };
        let w = &p[i];
        let some = |to: &mut [Option<f64>; 2], from: &[f64; 2]| {
            for (a, &b) in to.iter_mut().zip(from) {
                if !b.is_nan() {
                    *a = Some(b);
                }
            }
        };
        some(&mut self.h.alpha, &w.alpha[s as usize]);
        if s == Search::Channels {
            some(&mut self.h.slip, &w.slip);
        }
    }

    #[inline(always)]
    fn keep(&mut self, i: usize, s: Search) {
        let w = &mut self.next[i];
        w.alpha[s as usize] = self.h.alpha.map(put);
        if s == Search::Channels {
            w.slip = self.h.slip.map(put);
        }
    }

    /// This lap's starts, for the next lap of course `course_id`.
    pub fn finish(self, course_id: u64) -> (Hints, WarmStart) {
        (
            self.h,
            WarmStart {
                course_id,
                stations: self.next,
            },
        )
    }
}
