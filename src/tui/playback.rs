//! Playback of a lap on a real clock: position in lap time, speed factor,
//! pause and loop. Pure state; the App feeds it elapsed wall time.

/// Playback speed factors selectable with `+` / `-`.
pub const SPEEDS: &[f64] = &[0.25, 0.5, 1.0, 2.0, 4.0, 8.0];

#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    /// Position in lap time [s].
    pub t_s: f64,
    /// Index into [`SPEEDS`].
    pub speed_idx: usize,
    pub paused: bool,
    pub looping: bool,
}

impl Default for Playback {
    fn default() -> Self {
        Playback {
            t_s: 0.0,
            speed_idx: 2,
            paused: false,
            looping: true,
        }
    }
}

impl Playback {
    pub fn speed(&self) -> f64 {
        SPEEDS[self.speed_idx.min(SPEEDS.len() - 1)]
    }

    pub fn faster(&mut self) {
        self.speed_idx = (self.speed_idx + 1).min(SPEEDS.len() - 1);
    }

    pub fn slower(&mut self) {
        self.speed_idx = self.speed_idx.saturating_sub(1);
    }

    /// Advance by `dt_s` of wall time: `t += dt * speed`. At the end of the
    /// lap it wraps when looping, otherwise it stops and pauses there.
    pub fn advance(&mut self, dt_s: f64, lap_time_s: f64) {
        if self.paused || dt_s.is_nan() || dt_s <= 0.0 || lap_time_s.is_nan() || lap_time_s <= 0.0 {
            return;
        }
        self.t_s += dt_s * self.speed();
        if self.t_s >= lap_time_s {
            if self.looping {
                self.t_s = self.t_s.rem_euclid(lap_time_s);
            } else {
                self.t_s = lap_time_s;
                self.paused = true;
            }
        }
    }

    /// Move by `dt_s` of lap time (scrub), clamped to the lap or wrapped
    /// when looping.
    pub fn scrub(&mut self, dt_s: f64, lap_time_s: f64) {
        if lap_time_s.is_nan() || lap_time_s <= 0.0 {
            return;
        }
        let t = self.t_s + dt_s;
        self.t_s = if self.looping {
            t.rem_euclid(lap_time_s)
        } else {
            t.clamp(0.0, lap_time_s)
        };
    }

    pub fn label(&self) -> String {
        let s = self.speed();
        let speed = if s < 1.0 {
            format!("{s}x")
        } else {
            format!("{}x", s as i64)
        };
        format!(
            "{} {speed}{}",
            if self.paused { "paused" } else { "playing" },
            if self.looping { " loop" } else { "" }
        )
    }
}
