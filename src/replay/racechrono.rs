//! RaceChrono CSV v3: a banner line (`This file is created using
//! RaceChrono ...`), `Format,3`, key/value rows (`Session title`, `Session
//! type`, `Track name`, `Driver name`, `Created,dd/mm/yyyy,hh:mm`, `Note`),
//! a blank row, then three header rows: channel names, units, sources
//! (`100: gps`, `calc`, `200: acc`, `300: canbus` ...). Names repeat across
//! sources (`speed` from the GPS and from OBD), so a channel is named
//! `name (source)` and, per quantity, the GPS or calculated source is
//! preferred. Rows are sparse: a blank cell is no sample. Time is
//! `elapsed_time` [s] (else the Unix `timestamp` from the first row);
//! laps follow the `lap_number` column.

use super::simple::{lines_with_offsets, numeric_columns, split_line};
use super::{Format, Q, RawChannel, RawLog};
use crate::InputError;

/// The preamble's key/value rows into `raw.meta`; returns the index of
/// the channel-name row (or `lines.len()` when there is none).
fn read_preamble(lines: &[(usize, &str)], raw: &mut RawLog) -> usize {
    let mut k = 0;
    while k < lines.len() {
        let l = lines[k].1;
        let c = split_line(l, b',');
        let first = c.first().map(String::as_str).unwrap_or("");
        if first == "timestamp" || c.iter().any(|x| x == "elapsed_time") {
            break;
        }
        let val = c.get(1).cloned().unwrap_or_default();
        if l.starts_with("This file is created using") {
            raw.meta.logger = l
                .trim_start_matches("This file is created using")
                .split('(')
                .next()
                .unwrap_or("RaceChrono")
                .trim()
                .trim_end_matches('.')
                .to_string();
        }
        match first {
            "Session title" => raw.meta.session = val,
            "Track name" => raw.meta.venue = val,
            "Driver name" => raw.meta.driver = val,
            "Created" => {
                raw.meta.date = val;
                raw.meta.time = c.get(2).cloned().unwrap_or_default();
            }
            "Note" => raw.meta.comment = val,
            _ => {}
        }
        k += 1;
    }
    k
}

/// The quantities apex reads from a RaceChrono log, by channel name.
const WANTED: &[(&str, Q)] = &[
    ("speed", Q::Speed),
    ("lateral_acc", Q::LatAccel),
    ("longitudinal_acc", Q::LongAccel),
    ("latitude", Q::Latitude),
    ("longitude", Q::Longitude),
    ("distance_traveled", Q::Distance),
    ("lap_number", Q::LapNumber),
    ("rpm", Q::Rpm),
    ("engine_rpm", Q::Rpm),
    ("throttle_pos", Q::Throttle),
    ("accelerator_pos", Q::Throttle),
    ("brake_pos", Q::Brake),
    ("steering_angle", Q::Steering),
    ("gear", Q::Gear),
];

/// For each of [`WANTED`], the column that gives it: the GPS source
/// first, then a calculated one, then any.
fn preferred_columns(
    names: &[String],
    sources: &[String],
    cols: &[(Vec<f64>, Vec<f64>)],
    time_col: usize,
) -> Vec<Option<(usize, usize)>> {
    let wanted = WANTED;
    let rank = |src: &str| -> usize {
        let s = src.to_ascii_lowercase();
        if s.contains("gps") {
            0
        } else if s.contains("calc") {
            1
        } else if s.is_empty() {
            2
        } else {
            3
        }
    };
    let mut best: Vec<Option<(usize, usize)>> = vec![None; wanted.len()];
    for (i, n) in names.iter().enumerate() {
        if i == time_col || cols[i].0.is_empty() {
            continue;
        }
        if let Some(w) = wanted.iter().position(|(name, _)| name == n) {
            let r = rank(sources.get(i).map(String::as_str).unwrap_or(""));
            if best[w].is_none_or(|(_, br)| r < br) {
                best[w] = Some((i, r));
            }
        }
    }
    best
}

/// Read a RaceChrono v3 CSV export.
pub fn read(file: &str, text: &str) -> Result<RawLog, InputError> {
    let lines = lines_with_offsets(text);
    let mut raw = RawLog::new(Format::RaceChrono);
    raw.meta.logger = "RaceChrono".into();
    let k = read_preamble(&lines, &mut raw);
    if k + 2 >= lines.len() {
        return Err(InputError::new(
            file,
            "header",
            "no channel rows (`timestamp,...`, units, sources) after the preamble",
        ));
    }
    let names = split_line(lines[k].1, b',');
    let units = split_line(lines[k + 1].1, b',');
    let sources = split_line(lines[k + 2].1, b',');
    let (time_col, scale) = match names.iter().position(|n| n == "elapsed_time") {
        Some(i) => (i, 1.0),
        None => (
            names.iter().position(|n| n == "timestamp").ok_or_else(|| {
                InputError::new(
                    file,
                    format!("row {}", k + 1),
                    "no `elapsed_time` or `timestamp` column",
                )
            })?,
            1.0,
        ),
    };
    let off = lines.get(k + 3).map(|l| l.0).unwrap_or(text.len());
    let cols = numeric_columns(
        file,
        &text[off..],
        b',',
        &names,
        time_col,
        scale,
        false,
        k + 4,
    )?;
    let t0 = cols
        .iter()
        .filter_map(|c| c.0.first())
        .copied()
        .fold(f64::INFINITY, f64::min);
    let best = preferred_columns(&names, &sources, &cols, time_col);
    let wanted = WANTED;
    for (i, (t, v)) in cols.into_iter().enumerate() {
        if i == time_col || t.is_empty() {
            continue;
        }
        let src = sources.get(i).cloned().unwrap_or_default();
        let name = if src.is_empty() {
            names[i].clone()
        } else {
            format!("{} ({src})", names[i])
        };
        let t: Vec<f64> = t.into_iter().map(|x| x - t0).collect();
        let mut c = RawChannel::timed(&name, units.get(i).map(String::as_str).unwrap_or(""), t, v);
        if let Some(w) = best.iter().position(|b| b.is_some_and(|(bi, _)| bi == i)) {
            c.q = Some(wanted[w].1);
            // `lap_number` is blank before the first timed lap: lap 0 there.
            if wanted[w].1 == Q::LapNumber && c.t_s.first().is_some_and(|&t| t > 0.5) {
                c.t_s.insert(0, 0.0);
                c.v.insert(0, 0.0);
            }
            if wanted[w].1 == Q::LapNumber || wanted[w].1 == Q::Gear {
                c.unit.clear();
            }
        }
        raw.channels.push(c);
    }
    Ok(raw)
}
