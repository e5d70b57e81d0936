//! A track prepared for the solver at one step, built once and driven any
//! number of times (the trainer re-simulates one track after every setup
//! step, the troubleshooter once per remedy), and the cache that keeps it
//! for callers that hold a [`Track`] and a step.
//!
//! Resampling (the mean curvature over each step, positions, grades) costs
//! about as much as a sixth of a lap; a [`Course`] is immutable and keeps a
//! copy of the track it came from, so [`Course::matches`] compares the
//! whole track (every station, name, sectors) and a cached course can never
//! answer for a track that has changed since.

use crate::Error;
use crate::track::Track;
use crate::vehicle::Conditions;
/// A track resampled at a step, with each station's road conditions and
/// segment lengths: what the passes read. Build it with [`Course::new`].
#[derive(Debug, Clone)]
pub struct Course {
    /// The track it was built from (for [`Course::matches`]; `None` for a
    /// one-lap course, which matches nothing).
    source: Option<Track>,
    step_m: f64,
    pub(super) tr: Track,
    pub(super) conds: Vec<Conditions>,
    /// Length of the segment from station `i` to the next [m] (0 after the
    /// last station of an open course).
    pub(super) ds: Vec<f64>,
}

impl Course {
    /// `track` resampled at `step_m`. Refuses a step that would give more
    /// than the solver's bounded station count, and a course of fewer than
    /// two stations.
    pub fn new(track: &Track, step_m: f64) -> Result<Course, Error> {
        Course::build(track, step_m, true)
    }

    /// [`Course::new`] without the copy of `track` that
    /// [`Course::matches`] needs: for a single lap.
    pub(super) fn one_lap(track: &Track, step_m: f64) -> Result<Course, Error> {
        Course::build(track, step_m, false)
    }

    fn build(track: &Track, step_m: f64, keep_source: bool) -> Result<Course, Error> {
        // Bounded work: refuse more than `MAX_STATIONS` stations before
        // resampling allocates them.
        crate::track::checks::check_station_count("--step-m", "value", track.length_m, step_m)?;
        let tr = track.resampled(step_m);
        let st = &tr.stations;
        let n = st.len();
        if n < 2 {
            return Err(Error::Sim(format!(
                "{}: track has fewer than 2 stations",
                track.source
            )));
        }
        let conds: Vec<Conditions> = st.iter().map(Conditions::at).collect();
        let ds = (0..n)
            .map(|i| {
                if i + 1 < n {
                    st[i + 1].s_m - st[i].s_m
                } else if tr.closed {
                    tr.length_m - st[i].s_m
                } else {
                    0.0
                }
            })
            .collect();
        Ok(Course {
            source: keep_source.then(|| track.clone()),
            step_m,
            tr,
            conds,
            ds,
        })
    }

    /// True when this course is `track` at `step_m` (the whole track
    /// compared, and the step bit for bit).
    pub fn matches(&self, track: &Track, step_m: f64) -> bool {
        self.step_m.to_bits() == step_m.to_bits() && self.source.as_ref() == Some(track)
    }

    /// The resampled track (one station per solver station).
    pub fn stations_track(&self) -> &Track {
        &self.tr
    }

    pub fn step_m(&self) -> f64 {
        self.step_m
    }

    /// Number of stations.
    pub fn len(&self) -> usize {
        self.tr.stations.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tr.stations.is_empty()
    }
}

/// The last course built, for callers that hold a track and a step (the
/// trainer, whose track and step can change between laps): rebuilt only
/// when the track or the step differs from the cached one's.
#[derive(Debug, Clone, Default)]
pub struct CourseCache {
    course: Option<Course>,
}

impl CourseCache {
    /// The course of `track` at `step_m`, built now unless the cached one
    /// [matches](Course::matches).
    pub fn get(&mut self, track: &Track, step_m: f64) -> Result<&Course, Error> {
        if !self
            .course
            .as_ref()
            .is_some_and(|c| c.matches(track, step_m))
        {
            self.course = None;
            self.course = Some(Course::new(track, step_m)?);
        }
        Ok(self.course.as_ref().expect("just built"))
    }
}
