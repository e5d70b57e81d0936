//! Racelogic VBOX `.vbo`: a `File created on dd/mm/yyyy at hh:mm:ss` line,
//! then sections: `[header]` (one long channel name per line),
//! `[channel units]` (units of the channels after the built-in GPS ones),
//! `[comments]`, `[laptiming]` (`Start  long1 lat1 long2 lat2 ¬ name`, in
//! minutes), `[column names]` (short names, space separated) and `[data]`
//! (space separated rows). Time is `hhmmss.sss` UTC; latitude and
//! longitude are in minutes, longitude positive West.

use super::{Format, GeoLine, Q, RawChannel, RawLog};
use crate::InputError;

/// Built-in VBOX channels (by `[header]` name): their quantity and unit.
fn builtin(h: &str) -> Option<(Option<Q>, &'static str)> {
    Some(match h {
        "satellites" => (None, ""),
        "time" => (None, "s"),
        "latitude" => (Some(Q::Latitude), "deg"),
        "longitude" => (Some(Q::Longitude), "deg"),
        "velocity kmh" => (Some(Q::Speed), "km/h"),
        "velocity mph" => (Some(Q::Speed), "mph"),
        "velocity knots" => (Some(Q::Speed), "knots"),
        "velocity m/s" => (Some(Q::Speed), "m/s"),
        "heading" => (None, "deg"),
        "height" => (None, "m"),
        "vertical velocity kmh" => (None, "km/h"),
        "vertical velocity m/s" => (None, "m/s"),
        "sampleperiod" | "avifileindex" | "avisynctime" | "avitime" => (None, ""),
        _ => return None,
    })
}

/// `hhmmss.sss` to seconds of the day.
fn clock(x: f64) -> f64 {
    let h = (x / 10000.0).floor();
    let m = ((x - h * 10000.0) / 100.0).floor();
    h * 3600.0 + m * 60.0 + (x - h * 10000.0 - m * 100.0)
}

/// The sections of a `.vbo` file that hold data: header names, units,
/// column names and the data rows (line number, text).
struct Sections<'a> {
    header: Vec<String>,
    units: Vec<String>,
    columns: Vec<String>,
    rows: Vec<(usize, &'a str)>,
}

/// Split the file into its `[sections]`; the preamble's date, the comments
/// and the start/finish line go straight into `raw`.
fn sections<'a>(text: &'a str, raw: &mut RawLog) -> Sections<'a> {
    let mut section = String::new();
    let mut header: Vec<String> = Vec::new();
    let mut units: Vec<String> = Vec::new();
    let mut columns: Vec<String> = Vec::new();
    let mut rows: Vec<(usize, &str)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        if l.starts_with('[') && l.ends_with(']') {
            section = l[1..l.len() - 1].to_ascii_lowercase();
            continue;
        }
        match section.as_str() {
            "" => {
                if let Some(rest) = l.strip_prefix("File created on") {
                    let p: Vec<&str> = rest.split_whitespace().collect();
                    raw.meta.date = p.first().map(|s| s.to_string()).unwrap_or_default();
                    raw.meta.time = p.get(2).map(|s| s.to_string()).unwrap_or_default();
                }
            }
            "header" => header.push(l.to_ascii_lowercase()),
            "channel units" => units.push(l.to_string()),
            "comments" => {
                if !raw.meta.comment.is_empty() {
                    raw.meta.comment.push_str("; ");
                }
                raw.meta.comment.push_str(l);
            }
            "laptiming" => {
                let p: Vec<f64> = l
                    .split('¬')
                    .next()
                    .unwrap_or("")
                    .split_whitespace()
                    .skip(1)
                    .filter_map(|x| x.parse().ok())
                    .collect();
                if l.to_ascii_lowercase().starts_with("start") && p.len() >= 4 {
                    raw.sf_line = Some(GeoLine {
                        a: (p[1] / 60.0, -p[0] / 60.0),
                        b: (p[3] / 60.0, -p[2] / 60.0),
                    });
                }
            }
            "column names" => columns = l.split_whitespace().map(str::to_string).collect(),
            "data" => rows.push((i + 1, l)),
            _ => {}
        }
    }
    Sections {
        header,
        units,
        columns,
        rows,
    }
}

/// The data rows as numbers: the time of day (continued past midnight) and
/// one column per channel.
fn data_columns(
    file: &str,
    rows: Vec<(usize, &str)>,
    names: &[String],
    time_col: usize,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), InputError> {
    let n = names.len();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); n];
    let mut t: Vec<f64> = Vec::with_capacity(rows.len());
    let mut day = 0.0;
    for (line_no, l) in rows {
        let cells: Vec<&str> = l.split_whitespace().collect();
        if cells.len() < n {
            return Err(InputError::new(
                file,
                format!("line {line_no}"),
                format!("{} values; the header lists {n} channels", cells.len()),
            ));
        }
        let mut vals = Vec::with_capacity(n);
        for (k, c) in cells.iter().take(n).enumerate() {
            vals.push(c.parse::<f64>().map_err(|_| {
                InputError::new(
                    file,
                    format!("line {line_no}"),
                    format!("channel `{}`: `{c}` is not a number", names[k]),
                )
            })?);
        }
        let mut tc = clock(vals[time_col]) + day;
        if let Some(&prev) = t.last()
            && tc < prev - 43_200.0
        {
            day += 86_400.0; // past midnight UTC
            tc += 86_400.0;
        }
        t.push(tc);
        for (k, v) in vals.into_iter().enumerate() {
            cols[k].push(v);
        }
    }
    Ok((t, cols))
}

/// Read a Racelogic VBOX `.vbo` file.
pub fn read(file: &str, text: &str) -> Result<RawLog, InputError> {
    let mut raw = RawLog::new(Format::Vbox);
    raw.meta.logger = "Racelogic VBOX".into();
    let Sections {
        header,
        units,
        columns,
        rows,
    } = sections(text, &mut raw);
    if header.is_empty() && columns.is_empty() {
        return Err(InputError::new(
            file,
            "[header]",
            "no [header] or [column names] section",
        ));
    }
    let names: Vec<String> = if header.len() == columns.len() || columns.is_empty() {
        header.clone()
    } else {
        columns.iter().map(|c| c.to_ascii_lowercase()).collect()
    };
    let time_col = names
        .iter()
        .position(|h| h == "time")
        .ok_or_else(|| InputError::new(file, "[header]", "no `time` channel"))?;
    let (t, mut cols) = data_columns(file, rows, &names, time_col)?;
    let t0 = t.first().copied().unwrap_or(0.0);
    let t: Vec<f64> = t.iter().map(|x| x - t0).collect();
    let mut next_unit = 0;
    for (k, name) in names.iter().enumerate() {
        let (q, unit) = match builtin(name) {
            Some((q, u)) => (q, u.to_string()),
            None => {
                let u = units.get(next_unit).cloned().unwrap_or_default();
                next_unit += 1;
                (None, u)
            }
        };
        if k == time_col {
            continue;
        }
        let mut v = std::mem::take(&mut cols[k]);
        match name.as_str() {
            "latitude" => v.iter_mut().for_each(|x| *x /= 60.0),
            "longitude" => v.iter_mut().for_each(|x| *x = -*x / 60.0),
            _ => {}
        }
        let mut c = RawChannel::timed(name, &unit, t.clone(), v);
        c.q = q;
        raw.channels.push(c);
    }
    Ok(raw)
}
