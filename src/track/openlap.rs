//! OpenLAP / OpenTRACK logged-data CSV (Michael Chalkiopoulos, OpenLAP Lap
//! Time Simulator): a header block (`Name`, `Config` closed/open, `Mirror`,
//! `Export Frequency`), then the channel row `Distance,Speed,Yaw
//! Velocity,Lateral Acceleration,Elevation,Banking,Grip Factor,Sector`, a
//! units row, and samples at a fixed time rate.
//!
//! Curvature is `kappa = r / v` (yaw rate over speed, the default) or
//! `kappa = a_y / v^2` ([`CurvatureSource::LateralAccel`]). The samples are
//! uniform in time, so on a 1 m distance grid the estimate is the
//! kernel-weighted ratio `kappa(s) = sum K r_i / sum K v_i` (resp. `sum K
//! a_i / sum K v_i^2`): every sample weighs by the distance it covers, which
//! keeps standstill samples (v = 0) from producing spikes, and the Gaussian
//! kernel (sigma = [`CURVATURE_SIGMA_M`]) filters the logger noise the way
//! OpenTRACK's 0.1 s filter does. `Mirror = On` flips the sign of the
//! curvature (OpenTRACK's mirror option). Elevation is smoothed and
//! differentiated for the grade.

use super::numeric::{whittaker, whittaker_lambda};
use super::{CurvatureSource, Station, Track, checks};
use crate::InputError;
use crate::signal::{self, SpikeRule};

/// Distance grid of the imported track [m].
pub const GRID_M: f64 = 1.0;
/// Gaussian kernel width for curvature [m].
pub const CURVATURE_SIGMA_M: f64 = 3.0;
/// Half-power wavelength of the elevation smoothing [m] (logged elevation
/// is often quantised to whole metres).
pub const ELEVATION_CUTOFF_M: f64 = 60.0;
/// Speeds below this count as this for the curvature denominator [m/s].
pub const SPEED_FLOOR_MPS: f64 = 2.0;

/// One logged sample, in SI units (m, m/s, rad/s, m/s^2, m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// File row (1-based line).
    pub row: usize,
    pub s: f64,
    pub v: f64,
    pub r: f64,
    pub ay: f64,
    pub z: f64,
    pub bank: f64,
    pub grip: f64,
    pub sector: i64,
}

/// A parsed OpenLAP log: its header and samples (also read by the replay
/// reader, `crate::replay::simple::read_openlap`).
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    pub name: String,
    pub closed: bool,
    pub mirror: bool,
    /// `Export Frequency` [Hz], when the header gives it.
    pub frequency_hz: Option<f64>,
    pub samples: Vec<Sample>,
    /// Each channel's unit scale to SI, in column order.
    pub scale: [f64; 8],
}

fn unit_scale(file: &str, row: usize, col: &str, unit: &str) -> Result<f64, InputError> {
    let u = unit.trim().to_ascii_lowercase();
    let scale = match (col, u.as_str()) {
        ("Distance", "m") | ("Distance", "") => 1.0,
        ("Distance", "km") => 1000.0,
        ("Speed", "km/h") | ("Speed", "kph") => 1.0 / 3.6,
        ("Speed", "m/s") => 1.0,
        ("Speed", "mph") => 0.44704,
        ("Yaw Velocity", "deg/s") => std::f64::consts::PI / 180.0,
        ("Yaw Velocity", "rad/s") => 1.0,
        ("Lateral Acceleration", "g") => crate::G_MPS2,
        ("Lateral Acceleration", "m/s^2") | ("Lateral Acceleration", "m/s2") => 1.0,
        ("Elevation", "m") | ("Elevation", "") => 1.0,
        ("Elevation", "ft") => 0.3048,
        ("Banking", "deg") | ("Banking", "") => std::f64::consts::PI / 180.0,
        ("Banking", "rad") => 1.0,
        ("Grip Factor", _) | ("Sector", _) => 1.0,
        _ => {
            return Err(InputError::new(
                file,
                format!("row {row}"),
                format!("unit `{unit}` of `{col}` is not supported"),
            ));
        }
    };
    Ok(scale)
}

/// Physical rates of the logged channels (SI units), for the single-sample
/// spike test ([`crate::signal`]). Speed: 15 g, beyond any car's braking
/// (F1 peaks near 6 g); yaw acceleration: 30 rad/s^2, well beyond
/// `mu g (L/2) / k^2` (about 18 rad/s^2 for mu = 2, half a 2.6 m wheelbase,
/// a 1.2 m yaw radius of gyration); lateral jerk: 50 g/s (the shipped Paul
/// Ricard log's largest one-sample excursion is 15 g/s); elevation: 100 m/s
/// with a 5 m floor (logs quantise elevation to whole metres).
pub const SPIKE_RULES: [SpikeRule; 4] = [
    SpikeRule {
        channel: "Speed",
        max_rate_per_s: 15.0 * crate::G_MPS2,
        min_jump: 1.0,
    },
    SpikeRule {
        channel: "Yaw Velocity",
        max_rate_per_s: 30.0,
        min_jump: 0.2,
    },
    SpikeRule {
        channel: "Lateral Acceleration",
        max_rate_per_s: 50.0 * crate::G_MPS2,
        min_jump: 2.0,
    },
    SpikeRule {
        channel: "Elevation",
        max_rate_per_s: 100.0,
        min_jump: 5.0,
    },
];

/// Largest logged speed accepted [m/s] (540 km/h).
pub const MAX_SPEED_MPS: f64 = 150.0;
/// Largest logged yaw rate accepted [rad/s] (a car spinning at 570 deg/s).
pub const MAX_YAW_RATE_RADPS: f64 = 10.0;
/// Largest logged lateral acceleration accepted [m/s^2] (10 g).
pub const MAX_LATERAL_MPS2: f64 = 10.0 * crate::G_MPS2;
/// Logged elevation range accepted [m] (as the TOML format's).
pub const ELEVATION_RANGE_M: (f64, f64) = (-1000.0, 9000.0);
/// Largest logged banking accepted [deg] (as the TOML format's).
pub const MAX_BANKING_DEG: f64 = 45.0;

/// A sample changed by `--despike`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Repair {
    pub channel: &'static str,
    /// File row (1-based line).
    pub row: usize,
    /// As logged and as repaired, in the file's unit.
    pub from: f64,
    pub to: f64,
}

/// Import an OpenLAP logged-data CSV; single-sample spikes are errors.
pub fn import(file: &str, text: &str, source: CurvatureSource) -> Result<Track, InputError> {
    import_with(file, text, source, false).map(|(t, _)| t)
}

/// One header value that must be one of `allowed` (case-insensitive).
fn header_choice(
    file: &str,
    row: usize,
    key: &str,
    value: Option<&&str>,
    allowed: &[&str],
) -> Result<usize, InputError> {
    let v = value.copied().unwrap_or("");
    allowed
        .iter()
        .position(|a| a.eq_ignore_ascii_case(v))
        .ok_or_else(|| {
            InputError::new(
                file,
                format!("row {row}"),
                format!(
                    "{key} must be {}; found `{}`",
                    allowed
                        .iter()
                        .map(|a| format!("`{a}`"))
                        .collect::<Vec<_>>()
                        .join(" or "),
                    crate::error::quote(v)
                ),
            )
        })
}

/// The channels of an OpenLAP CSV, in order.
const COLS: [&str; 8] = [
    "Distance",
    "Speed",
    "Yaw Velocity",
    "Lateral Acceleration",
    "Elevation",
    "Banking",
    "Grip Factor",
    "Sector",
];

/// The key rows above the channel row, and where the channel row is.
struct Header {
    name: Option<String>,
    closed: Option<bool>,
    mirror: bool,
    frequency_hz: Option<f64>,
    /// Index of the `Distance,Speed,...` row.
    channel_row: usize,
}

/// Read the key rows (`Name`, `Config`, `Mirror`, `Export Frequency`) up to
/// the channel row.
fn parse_header(file: &str, lines: &[&str]) -> Result<Header, InputError> {
    let mut name = None;
    let mut closed = None;
    let mut mirror = false;
    let mut frequency_hz = None;
    let mut header_row = None;
    for (k, line) in lines.iter().enumerate() {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        match f.first().copied() {
            Some("Name") => name = f.get(1).map(|s| s.to_string()),
            Some("Config") => {
                closed =
                    Some(header_choice(file, k + 1, "Config", f.get(1), &["Closed", "Open"])? == 0)
            }
            Some("Mirror") => {
                mirror = header_choice(file, k + 1, "Mirror", f.get(1), &["On", "Off"])? == 0
            }
            Some("Export Frequency") => {
                let v = f.get(1).copied().unwrap_or("");
                let hz = v.parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0);
                if hz.is_none()
                    || f.get(2)
                        .is_some_and(|u| !u.is_empty() && !u.eq_ignore_ascii_case("hz"))
                {
                    return Err(InputError::new(
                        file,
                        format!("row {}", k + 1),
                        format!(
                            "Export Frequency must be a finite number > 0 in Hz; found `{}`",
                            crate::error::quote(&f[1..].join(","))
                        ),
                    ));
                }
                frequency_hz = hz;
            }
            Some("Distance") => {
                header_row = Some(k);
                break;
            }
            _ => {}
        }
    }
    let Some(channel_row) = header_row else {
        return Err(InputError::new(
            file,
            "header",
            "no channel row `Distance,Speed,Yaw Velocity,...` found",
        ));
    };
    Ok(Header {
        name,
        closed,
        mirror,
        frequency_hz,
        channel_row,
    })
}

/// One data row's sample in SI units (`scale` per channel): numbers,
/// finite, speed not negative, grip in range, distance not decreasing
/// from `last_s`.
fn sample_row(
    file: &str,
    row: usize,
    f: &[&str],
    scale: &[f64; 8],
    last_s: Option<f64>,
) -> Result<Sample, InputError> {
    let mut v = [0.0f64; 8];
    for c in 0..8 {
        let cell = f.get(c).copied().unwrap_or("");
        let x: f64 = if cell.is_empty() && c >= 5 {
            // Optional channels default to flat, full grip, one sector.
            [0.0, 1.0, 1.0][c - 5]
        } else {
            cell.parse().map_err(|_| {
                InputError::new(
                    file,
                    format!("row {row}"),
                    format!(
                        "column `{}`: `{}` is not a number",
                        COLS[c],
                        crate::error::quote(cell)
                    ),
                )
            })?
        };
        if !x.is_finite() {
            return Err(InputError::new(
                file,
                format!("row {row}"),
                format!("column `{}`: {x} is not finite", COLS[c]),
            ));
        }
        v[c] = x * scale[c];
    }
    if v[1] < 0.0 {
        return Err(InputError::new(
            file,
            format!("row {row}"),
            format!(
                "column `Speed`: {} is negative; allowed: >= 0",
                crate::error::quote(f[1])
            ),
        ));
    }
    if !(0.1..=3.0).contains(&v[6]) {
        return Err(InputError::new(
            file,
            format!("row {row}"),
            format!(
                "column `Grip Factor`: {} is out of range; allowed: [0.1, 3]",
                crate::error::quote(f[6])
            ),
        ));
    }
    if let Some(last) = last_s
        && v[0] < last
    {
        return Err(InputError::new(
            file,
            format!("row {row}"),
            format!(
                "column `Distance`: {} is less than on the row before; distance must not decrease",
                crate::error::quote(f[0])
            ),
        ));
    }
    Ok(Sample {
        row,
        s: v[0],
        v: v[1],
        r: v[2],
        ay: v[3],
        z: v[4],
        bank: v[5],
        grip: v[6],
        sector: v[7].round() as i64,
    })
}

/// Parse an OpenLAP logged-data CSV into its header and samples (SI
/// units), with every cell checked; the channels' physical rates are not
/// (see [`import_with`]).
pub fn parse(file: &str, text: &str) -> Result<Logged, InputError> {
    let lines: Vec<&str> = text.lines().collect();
    let head = parse_header(file, &lines)?;
    let h = head.channel_row;
    let hdr: Vec<&str> = lines[h].split(',').map(str::trim).collect();
    for (c, want) in COLS.iter().enumerate() {
        if hdr.get(c) != Some(want) {
            return Err(InputError::new(
                file,
                format!("row {}", h + 1),
                format!(
                    "column {} must be `{want}`; expected channels: {}",
                    c + 1,
                    COLS.join(",")
                ),
            ));
        }
    }
    let units: Vec<&str> = lines
        .get(h + 1)
        .map(|l| l.split(',').map(str::trim).collect())
        .unwrap_or_default();
    let mut scale = [1.0f64; 8];
    for c in 0..8 {
        scale[c] = unit_scale(file, h + 2, COLS[c], units.get(c).copied().unwrap_or(""))?;
    }
    let mut samples: Vec<Sample> = Vec::new();
    for (k, line) in lines.iter().enumerate().skip(h + 2) {
        let row = k + 1;
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.iter().all(|s| s.is_empty()) {
            continue;
        }
        let sample = sample_row(file, row, &f, &scale, samples.last().map(|s| s.s))?;
        if samples.len() >= checks::MAX_TRACK_POINTS {
            checks::check_points(file, samples.len() + 1)?;
        }
        samples.push(sample);
    }
    if samples.len() < 3 {
        return Err(InputError::new(
            file,
            "rows",
            format!("{} samples; a track needs at least 3", samples.len()),
        ));
    }
    Ok(Logged {
        name: head.name.unwrap_or_else(|| "OpenLAP track".to_string()),
        closed: head.closed.unwrap_or(true),
        mirror: head.mirror,
        frequency_hz: head.frequency_hz,
        samples,
        scale,
    })
}

/// Curvature on the grid `j ds` (`count` points) from the samples at
/// distances `pos`: a Gaussian-weighted ratio (kernel
/// [`CURVATURE_SIGMA_M`]) of yaw rate to speed or of lateral acceleration
/// to speed squared, `sign` -1 for a mirrored log; NaN where no sample is
/// within reach.
#[allow(clippy::too_many_arguments)]
fn kernel_curvature(
    samples: &[Sample],
    pos: &[f64],
    source: CurvatureSource,
    closed: bool,
    length: f64,
    ds: f64,
    count: usize,
    sign: f64,
) -> Vec<f64> {
    let sigma = CURVATURE_SIGMA_M;
    let reach = 3.0 * sigma;
    // Index range of samples within `reach` of `s` (with wrap-around for
    // closed laps handled by evaluating the shifted copies).
    let mut kappa = vec![0.0; count];
    for (j, kap) in kappa.iter_mut().enumerate() {
        let s = j as f64 * ds;
        let (mut num, mut den, mut wsum) = (0.0, 0.0, 0.0);
        let shifts: &[f64] = if closed { &[-1.0, 0.0, 1.0] } else { &[0.0] };
        for &sh in shifts {
            let centre = s - sh * length;
            let a = pos.partition_point(|&p| p < centre - reach);
            let b = pos.partition_point(|&p| p <= centre + reach);
            for i in a..b {
                let d = pos[i] - centre;
                let w = (-0.5 * (d / sigma).powi(2)).exp();
                let p = &samples[i];
                match source {
                    CurvatureSource::YawRate => {
                        num += w * p.r;
                        den += w * p.v;
                    }
                    CurvatureSource::LateralAccel => {
                        num += w * p.ay;
                        den += w * p.v * p.v;
                    }
                }
                wsum += w;
            }
        }
        let floor = match source {
            CurvatureSource::YawRate => SPEED_FLOOR_MPS,
            CurvatureSource::LateralAccel => SPEED_FLOOR_MPS * SPEED_FLOOR_MPS,
        };
        *kap = if wsum > 0.0 {
            sign * num / den.max(wsum * floor)
        } else {
            f64::NAN
        };
    }
    kappa
}

/// A channel `get` at distance `s`, linear between the samples at `pos`.
fn interp_at(samples: &[Sample], pos: &[f64], get: &dyn Fn(&Sample) -> f64, s: f64) -> f64 {
    let i = pos.partition_point(|&p| p <= s);
    if i == 0 {
        return get(&samples[0]);
    }
    if i >= pos.len() {
        return get(&samples[pos.len() - 1]);
    }
    let (p0, p1) = (pos[i - 1], pos[i]);
    let f = if p1 > p0 { (s - p0) / (p1 - p0) } else { 0.0 };
    get(&samples[i - 1]) + f * (get(&samples[i]) - get(&samples[i - 1]))
}

/// A channel of the samples at a distance: `interp(get, s)`.
type Interp<'a> = dyn Fn(&dyn Fn(&Sample) -> f64, f64) -> f64 + 'a;

/// Each station's elevation (`z` on the grid `ds`), grade (central
/// differences; one-sided at a closed lap's wrap, where a log's elevation
/// need not close), banking and grip.
fn set_road(t: &mut Track, z: &[f64], ds: f64, closed: bool, interp: &Interp) {
    let n = t.stations.len();
    for j in 0..n {
        let st: &mut Station = &mut t.stations[j];
        let s = st.s_m;
        st.z_m = z[j];
        let (a, b) = if closed {
            ((j + n - 1) % n, (j + 1) % n)
        } else {
            (j.saturating_sub(1), (j + 1).min(n - 1))
        };
        let span = if closed {
            2.0 * ds
        } else {
            (b - a) as f64 * ds
        };
        let mut dz = z[b] - z[a];
        if closed && n > 2 && (j == 0 || j == n - 1) {
            // Wrap: the lap's elevation need not close exactly in a log.
            dz = if j == 0 {
                z[1] - z[0]
            } else {
                z[n - 1] - z[n - 2]
            };
            st.grade = dz / ds;
        } else {
            st.grade = if span > 0.0 { dz / span } else { 0.0 };
        }
        st.banking_rad = interp(&|p| p.bank, s);
        st.grip_factor = interp(&|p| p.grip, s);
    }
}

/// Import an OpenLAP logged-data CSV. With `despike`, single-sample
/// spikes are repaired by a median filter and listed; without, the first
/// is an error naming its row.
pub fn import_with(
    file: &str,
    text: &str,
    source: CurvatureSource,
    despike: bool,
) -> Result<(Track, Vec<Repair>), InputError> {
    let Logged {
        name,
        closed,
        mirror,
        frequency_hz,
        mut samples,
        scale,
    } = parse(file, text)?;
    let repairs = check_channels(file, &mut samples, frequency_hz, &scale, despike)?;
    let s0 = samples[0].s;
    let s_end = samples[samples.len() - 1].s - s0;
    let pos_axis = distance_axis(&samples, s0);
    let mut steps: Vec<f64> = pos_axis
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    steps.sort_by(f64::total_cmp);
    let typical = steps.get(steps.len() / 2).copied().unwrap_or(0.0);
    // A closed lap's last sample lies one sample short of the line.
    let length = if closed { s_end + typical } else { s_end };
    checks::check_length(file, "column `Distance`", length)?;
    if length < 3.0 * GRID_M {
        return Err(InputError::new(
            file,
            "rows",
            format!("the distance covered is {length:.3} m; a track needs at least 3 m"),
        ));
    }
    let nseg = (length / GRID_M).round().max(3.0) as usize;
    let ds = length / nseg as f64;
    let count = if closed { nseg } else { nseg + 1 };
    let sign = if mirror { -1.0 } else { 1.0 };
    let pos = pos_axis;
    let mut kappa = kernel_curvature(&samples, &pos, source, closed, length, ds, count, sign);
    // Grid points no sample reached (gaps wider than the kernel): linear
    // interpolation between known neighbours.
    fill_gaps(&mut kappa);
    // Elevation, banking, grip, sectors by linear interpolation in distance.
    let interp = |get: &dyn Fn(&Sample) -> f64, s: f64| interp_at(&samples, &pos, get, s);
    let zr: Vec<f64> = (0..count)
        .map(|j| interp(&|p| p.z, j as f64 * ds))
        .collect();
    let z = whittaker(&zr, whittaker_lambda(ELEVATION_CUTOFF_M, ds), closed);
    let mut t = Track::from_curvature(&name, closed, ds, &kappa);
    t.length_m = length;
    t.source = file.to_string();
    close_drawing(&mut t);
    set_road(&mut t, &z, ds, closed, &interp);
    // Sector boundaries where the sector number changes.
    t.sectors_m = samples
        .windows(2)
        .zip(pos.windows(2))
        .filter(|(w, _)| w[1].sector != w[0].sector)
        .map(|(_, p)| p[1])
        .filter(|&s| s > 0.0 && s < length)
        .collect();
    if !closed {
        t.start_speed_mps = samples[0].v;
    } else {
        // `Closed` must describe a lap: a whole turn (or a figure-eight
        // whose drawn map crosses itself at a bridge). Crossings of the
        // drawn map are not errors here: it is integrated from the yaw
        // rate, so its drift is no fault of the log.
        let turns = checks::turns(&t.stations, t.length_m, true);
        let pts: Vec<[f64; 2]> = t.stations.iter().map(|s| [s.x_m, s.y_m]).collect();
        let bridges = checks::crossings(file, &pts, true)?.bridges;
        checks::check_closed_turning(file, "Config", turns, bridges, false).map_err(|mut e| {
            e.message = format!("`Closed` is {}", e.message);
            e
        })?;
    }
    Ok((t, repairs))
}

/// The sample interval [s]: from `Export Frequency`, else (older exports
/// without it) from the distance covered over the sum of the speeds, since
/// the samples are uniform in time: `dt = (s_end - s_0) / sum v`.
fn sample_interval(samples: &[Sample], frequency_hz: Option<f64>) -> Option<f64> {
    if let Some(hz) = frequency_hz {
        return Some(1.0 / hz);
    }
    let span = samples[samples.len() - 1].s - samples[0].s;
    let sum: f64 = samples.iter().map(|p| p.v).sum();
    (span > 0.0 && sum > 0.0).then(|| span / sum)
}

/// The channels' plausibility: the log must move; single-sample spikes
/// beyond [`SPIKE_RULES`] are errors, or with `despike` repaired (returned);
/// then every value must lie in its physical range.
fn check_channels(
    file: &str,
    samples: &mut [Sample],
    frequency_hz: Option<f64>,
    scale: &[f64; 8],
    despike: bool,
) -> Result<Vec<Repair>, InputError> {
    if samples.iter().all(|p| p.v == 0.0) {
        return Err(InputError::new(
            file,
            "column `Speed`",
            "every speed is zero: the log never moves, so it describes no track",
        ));
    }
    let mut repairs = Vec::new();
    if let Some(dt) = sample_interval(samples, frequency_hz) {
        type Field = fn(&mut Sample) -> &mut f64;
        let fields: [(Field, usize); 4] = [
            (|p| &mut p.v, 1),
            (|p| &mut p.r, 2),
            (|p| &mut p.ay, 3),
            (|p| &mut p.z, 4),
        ];
        for (rule, (field, col)) in SPIKE_RULES.iter().zip(fields) {
            let mut x: Vec<f64> = samples.iter_mut().map(|p| *field(p)).collect();
            let spikes = signal::find_spikes(&x, dt, rule);
            if let Some(sp) = spikes.first().filter(|_| !despike) {
                let unit = scale[col];
                return Err(InputError::new(
                    file,
                    format!("row {}", samples[sp.index].row),
                    format!(
                        "column `{}`: {} is a single-sample spike: it jumps {} from both \
                         neighbours, more than the {} the channel can change in one sample \
                         ({} per s at {:.4} s per sample); pass --despike to repair spikes \
                         with a median filter",
                        rule.channel,
                        show(sp.value / unit),
                        show(sp.jump / unit),
                        show(rule.threshold(dt) / unit),
                        show(rule.max_rate_per_s / unit),
                        dt
                    ),
                ));
            }
            signal::despike(&mut x, dt, rule);
            for sp in &spikes {
                repairs.push(Repair {
                    channel: rule.channel,
                    row: samples[sp.index].row,
                    from: sp.value / scale[col],
                    to: sp.repaired / scale[col],
                });
            }
            for (p, v) in samples.iter_mut().zip(x) {
                *field(p) = v;
            }
        }
    }
    type Range = (&'static str, usize, f64, f64, fn(&Sample) -> f64);
    let ranges: [Range; 5] = [
        ("Speed", 1, 0.0, MAX_SPEED_MPS, |p| p.v),
        (
            "Yaw Velocity",
            2,
            -MAX_YAW_RATE_RADPS,
            MAX_YAW_RATE_RADPS,
            |p| p.r,
        ),
        (
            "Lateral Acceleration",
            3,
            -MAX_LATERAL_MPS2,
            MAX_LATERAL_MPS2,
            |p| p.ay,
        ),
        (
            "Elevation",
            4,
            ELEVATION_RANGE_M.0,
            ELEVATION_RANGE_M.1,
            |p| p.z,
        ),
        (
            "Banking",
            5,
            -MAX_BANKING_DEG.to_radians(),
            MAX_BANKING_DEG.to_radians(),
            |p| p.bank,
        ),
    ];
    for (name, col, lo, hi, get) in ranges {
        if let Some(p) = samples.iter().find(|p| !(lo..=hi).contains(&get(p))) {
            let u = scale[col];
            return Err(InputError::new(
                file,
                format!("row {}", p.row),
                format!(
                    "column `{name}`: {} is out of range; allowed: [{}, {}] in the file's unit",
                    show(get(p) / u),
                    show(lo / u),
                    show(hi / u)
                ),
            ));
        }
    }
    Ok(repairs)
}

/// A number for a message: plain when moderate, scientific otherwise.
fn show(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) {
        format!("{x:.3e}")
    } else {
        format!("{}", (x * 1000.0).round() / 1000.0)
    }
}

/// Distance of each sample from the first [m]: `integral v dt` on the
/// uniform time base (trapezoidal), scaled to the logged distance covered.
/// The logged `Distance` channel is rounded (whole metres, or 1 m steps of
/// a km column) and in the shipped Paul Ricard log runs up to ~20 % ahead
/// of speed x time through corners, which would bend the lap by 10 % more
/// than a full turn; speed, yaw rate and lateral acceleration are sampled
/// together, so their own time base keeps `kappa` consistent with the
/// distance it is integrated over. Falls back to the logged distance when
/// the car never moves.
fn distance_axis(samples: &[Sample], s0: f64) -> Vec<f64> {
    let span = samples[samples.len() - 1].s - s0;
    let mut cum = Vec::with_capacity(samples.len());
    let mut acc = 0.0;
    for (i, p) in samples.iter().enumerate() {
        if i > 0 {
            acc += 0.5 * (samples[i - 1].v + p.v);
        }
        cum.push(acc);
    }
    if acc > 0.0 && span > 0.0 {
        cum.iter().map(|c| c / acc * span).collect()
    } else {
        samples.iter().map(|p| p.s - s0).collect()
    }
}

fn fill_gaps(v: &mut [f64]) {
    let known: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_finite()).collect();
    if known.is_empty() {
        v.iter_mut().for_each(|x| *x = 0.0);
        return;
    }
    for i in 0..v.len() {
        if v[i].is_finite() {
            continue;
        }
        let k = known.partition_point(|&j| j < i);
        v[i] = match (k.checked_sub(1).map(|p| known[p]), known.get(k)) {
            (Some(a), Some(&b)) => v[a] + (v[b] - v[a]) * (i - a) as f64 / (b - a) as f64,
            (Some(a), None) => v[a],
            (None, Some(&b)) => v[b],
            (None, None) => 0.0,
        };
    }
}

/// A logged lap's integrated heading and position do not close exactly:
/// spread the heading error (to the nearest whole turn) and the position
/// error linearly along the lap so the drawn map closes. Curvature, which
/// the solver uses, is left as logged.
fn close_drawing(t: &mut Track) {
    if !t.closed || t.stations.len() < 3 {
        return;
    }
    let n = t.stations.len();
    let ds = t.length_m / n as f64;
    let turn: f64 = t.stations.iter().map(|s| s.curvature_per_m * ds).sum();
    let target = (turn / (2.0 * std::f64::consts::PI)).round() * 2.0 * std::f64::consts::PI;
    let dk = (target - turn) / t.length_m;
    let (mut x, mut y, mut psi) = (0.0f64, 0.0f64, 0.0f64);
    let mut xy = Vec::with_capacity(n);
    for st in t.stations.iter_mut() {
        st.heading_rad = psi;
        xy.push((x, y));
        let k = st.curvature_per_m + dk;
        let mid = psi + 0.5 * k * ds;
        x += ds * mid.cos();
        y += ds * mid.sin();
        psi += k * ds;
    }
    for (st, (px, py)) in t.stations.iter_mut().zip(xy) {
        let f = st.s_m / t.length_m;
        st.x_m = px - f * x;
        st.y_m = py - f * y;
    }
}
