//! Troubleshooter overlay: complaints on the left (detected ones marked),
//! the diagnosis on the right: ranked remedies with their simulated change
//! in lap time and balance, advice for what is not simulated.

use super::fmt_delta;
use crate::doctor::{Phase, Remedy};
use crate::sim::PhaseBalance;
use crate::tui::app::App;
use crate::tui::troubleshooter::{DoctorState, Focus};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, List, ListItem, ListState, Paragraph, Wrap};

pub fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Straight => "straight",
        Phase::Braking => "braking",
        Phase::Entry => "entry",
        Phase::Mid => "mid",
        Phase::Exit => "exit",
    }
}

fn num(v: f64) -> String {
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// The balance change of one phase (braking and straight map to entry,
/// where the quasi-steady lap shows them).
pub fn phase_delta(b: &PhaseBalance, p: Phase) -> f64 {
    match p {
        Phase::Straight | Phase::Braking | Phase::Entry => b.entry,
        Phase::Mid => b.mid,
        Phase::Exit => b.exit,
    }
}

/// One remedy as a list line: parameter, new value, lap-time change and
/// the balance change in the complaint's phase.
pub fn remedy_line(rank: usize, r: &Remedy, phase: Phase) -> String {
    let key = r.parameter.strip_prefix("setup.").unwrap_or(&r.parameter);
    match (r.modelled, r.new_value) {
        (true, Some(new)) => {
            let mut s = format!("{rank:>2}. {key} → {}", num(new));
            if let Some(d) = r.lap_time_delta_s {
                s.push_str(&format!("  {} s", fmt_delta(d)));
            }
            if let Some(b) = r.balance_delta_deg {
                s.push_str(&format!(
                    "  {} {:+.2}°",
                    phase_name(phase),
                    phase_delta(&b, phase)
                ));
            }
            s
        }
        _ => format!("{rank:>2}. ~ {key} (advice)"),
    }
}

/// The detail lines of the selected remedy.
pub fn remedy_detail(r: &Remedy) -> Vec<String> {
    let mut out = Vec::new();
    if let (true, Some(new)) = (r.modelled, r.new_value) {
        let old = r.old_value.map_or("-".to_string(), num);
        let step = r
            .step
            .map_or(String::new(), |s| format!(" (step {})", num(s)));
        out.push(format!(
            "{} {old} → {} {}{step}",
            r.parameter,
            num(new),
            r.unit
        ));
        if let Some(d) = r.lap_time_delta_s {
            out.push(format!("lap time {} s", fmt_delta(d)));
        }
        if let Some(b) = r.balance_delta_deg {
            out.push(format!(
                "balance entry {:+.2} mid {:+.2} exit {:+.2} deg",
                b.entry, b.mid, b.exit
            ));
        }
    } else {
        out.push(format!("{} (not simulated)", r.parameter));
    }
    out.push(r.advice.clone());
    out
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let th = app.theme;
    let rect = area;
    f.render_widget(Clear, rect);
    let block = Block::bordered().title(format!(
        " troubleshooter: {} on {} ",
        app.lap.car_name, app.lap.track_name
    ));
    let inner = block.inner(rect);
    f.render_widget(block, rect);
    let d = &app.doctor;
    if d.complaints.is_empty() {
        f.render_widget(
            Paragraph::new(vec![
                Line::from("The troubleshooter's knowledge base has no complaints in this build."),
                Line::styled("Esc closes this panel.", th.dim()),
            ])
            .wrap(Wrap { trim: true }),
            inner,
        );
        return;
    }
    let [left, right] =
        Layout::horizontal([Constraint::Percentage(38), Constraint::Percentage(62)]).areas(inner);

    let focus_style = |on: bool| if on { th.highlight() } else { th.bold() };
    let items: Vec<ListItem> = d
        .complaints
        .iter()
        .map(|c| {
            let det = if d.detected.contains(&c.id) { "!" } else { " " };
            ListItem::new(Line::from(format!(
                "{det}{:<8} {}",
                phase_name(c.phase),
                c.title
            )))
        })
        .collect();
    let mut st = ListState::default().with_selected(Some(d.sel));
    f.render_stateful_widget(
        List::new(items)
            .block(Block::bordered().title(" complaint (! = detected on this lap) "))
            .highlight_style(focus_style(d.focus == Focus::Complaints)),
        left,
        &mut st,
    );

    let rblock = Block::bordered().title(" remedies, best first ");
    let rin = rblock.inner(right);
    f.render_widget(rblock, right);
    match &d.state {
        DoctorState::Idle => f.render_widget(
            Paragraph::new(vec![
                Line::from("Select a complaint and press Enter to diagnose it:"),
                Line::from("every modelled remedy is simulated on this car, track and setup."),
            ])
            .wrap(Wrap { trim: true }),
            rin,
        ),
        DoctorState::Working {
            complaint,
            since_frame,
        } => {
            const SPIN: [&str; 4] = ["|", "/", "-", "\\"];
            let k = (app.frame.saturating_sub(*since_frame) / 4) as usize % 4;
            f.render_widget(
                Paragraph::new(Line::from(vec![
                    Span::styled(format!("{} working: ", SPIN[k]), th.bold()),
                    Span::raw(format!("simulating the remedies for {complaint} ...")),
                ])),
                rin,
            );
        }
        DoctorState::Failed(e) => f.render_widget(
            Paragraph::new(vec![
                Line::from("The troubleshooter could not diagnose this:"),
                Line::from(e.clone()),
            ])
            .wrap(Wrap { trim: true }),
            rin,
        ),
        DoctorState::Done(diag) => {
            if diag.remedies.is_empty() {
                f.render_widget(
                    Paragraph::new(format!("No remedies for {}.", diag.complaint)),
                    rin,
                );
                return;
            }
            let [list, detail] =
                Layout::vertical([Constraint::Min(3), Constraint::Length(7)]).areas(rin);
            let items: Vec<ListItem> = diag
                .remedies
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let style = if r.modelled {
                        ratatui::style::Style::default()
                    } else {
                        th.dim()
                    };
                    ListItem::new(Line::styled(remedy_line(i + 1, r, diag.phase), style))
                })
                .collect();
            let mut st = ListState::default().with_selected(Some(d.remedy_sel));
            f.render_stateful_widget(
                List::new(items).highlight_style(focus_style(d.focus == Focus::Remedies)),
                list,
                &mut st,
            );
            if let Some(r) = d.selected_remedy() {
                let mut lines: Vec<Line> = remedy_detail(r).into_iter().map(Line::from).collect();
                if d.applied.as_deref() == Some(r.parameter.as_str()) {
                    lines.push(Line::styled(
                        "applied: the setup panel shows it, the reference lap is kept",
                        th.bold(),
                    ));
                } else if r.modelled && r.new_value.is_some() {
                    lines.push(Line::styled("a or Enter applies this change", th.dim()));
                }
                f.render_widget(
                    Paragraph::new(lines)
                        .wrap(Wrap { trim: true })
                        .block(Block::new().title(format!(" phase {} ", phase_name(diag.phase)))),
                    detail,
                );
            }
        }
    }
}
