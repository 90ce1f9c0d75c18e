//! The live terminal view of `inclino run`: the two dials as on the instrument, numeric pitch
//! and roll, the sample rate, the filter's flags and confidence. `q` (or Esc, Ctrl-C) quits.
use std::time::{Duration, Instant};

use anyhow::Result;
use inclino_core::servo_dial::DialParams;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use ratatui::layout::{Constraint, Direction, Layout};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Line as CLine};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::DefaultTerminal;

/// What the view shows.
pub struct ViewState<'a> {
    /// Source name.
    pub source: &'a str,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Roll, degrees.
    pub roll_deg: f64,
    /// Pointer angles of the two dials (servo degrees).
    pub pitch_pointer: f64,
    /// Roll pointer.
    pub roll_pointer: f64,
    /// Samples per second over the last second.
    pub rate_hz: f64,
    /// Filter flags.
    pub initialising: bool,
    /// At rest.
    pub at_rest: bool,
    /// Accelerometer rejected.
    pub accel_rejected: bool,
    /// 1σ of pitch and roll, degrees.
    pub sigma_deg: (f64, f64),
    /// The filter's speed estimate, m/s (the `vehicle` filter).
    pub speed_estimate_m_s: Option<f64>,
    /// Device time, s.
    pub t_s: f64,
    /// The tilt alarm sounds.
    pub alarm: bool,
    /// The peaks since the last reset: roll left/right, pitch down/up, °.
    pub peaks_deg: ((f64, f64), (f64, f64)),
}

/// What a key asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewAction {
    /// Nothing.
    None,
    /// Quit (q, Esc, Ctrl-C).
    Quit,
    /// Take the current roll and pitch as level (l).
    LevelHere,
    /// Forget the peaks (r).
    ResetPeaks,
}

/// The terminal, in raw mode on the alternate screen while it lives.
pub struct LiveView {
    terminal: DefaultTerminal,
    last_draw: Instant,
    /// The pitch and the roll dial.
    params: [DialParams; 2],
}

impl LiveView {
    /// Take over the terminal.
    pub fn start(params: [DialParams; 2]) -> Self {
        Self {
            terminal: ratatui::init(),
            last_draw: Instant::now() - Duration::from_secs(1),
            params,
        }
    }

    /// Handle keys and redraw (at most 20 times a second).
    pub fn frame(&mut self, s: &ViewState) -> Result<ViewAction> {
        let mut action = ViewAction::None;
        while event::poll(Duration::ZERO)? {
            if let Event::Key(k) = event::read()? {
                if k.kind != KeyEventKind::Press {
                    continue;
                }
                if matches!(k.code, KeyCode::Char('q') | KeyCode::Esc)
                    || (k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL))
                {
                    return Ok(ViewAction::Quit);
                }
                match k.code {
                    KeyCode::Char('l') => action = ViewAction::LevelHere,
                    KeyCode::Char('r') => action = ViewAction::ResetPeaks,
                    _ => {}
                }
            }
        }
        if self.last_draw.elapsed() < Duration::from_millis(50) {
            return Ok(action);
        }
        self.last_draw = Instant::now();
        let params = self.params;
        self.terminal.draw(|f| {
            let rows = Layout::default()
                .direction(Direction::Vertical)
                .constraints([Constraint::Min(10), Constraint::Length(5)])
                .split(f.area());
            let cols = Layout::default()
                .direction(Direction::Horizontal)
                .constraints([Constraint::Percentage(50), Constraint::Percentage(50)])
                .split(rows[0]);
            for (i, (name, pointer, value)) in [
                ("PITCH", s.pitch_pointer, s.pitch_deg),
                ("ROLL", s.roll_pointer, s.roll_deg),
            ]
            .into_iter()
            .enumerate()
            {
                let p = params[i];
                let canvas = Canvas::default()
                    .block(
                        Block::default()
                            .borders(Borders::ALL)
                            .title(format!(" {name} {value:+.2}° ")),
                    )
                    .marker(Marker::Braille)
                    .x_bounds([-1.2, 1.2])
                    .y_bounds([-0.2, 1.2])
                    .paint(move |ctx| {
                        let at = |a: f64, r: f64| {
                            let th = (180.0 - a * 180.0 / p.range_deg).to_radians();
                            (r * th.cos(), r * th.sin())
                        };
                        for k in 0..=36 {
                            let (x1, y1) = at(f64::from(k) * 5.0, 1.0);
                            let (x2, y2) = at(f64::from(k + 1).min(36.0) * 5.0, 1.0);
                            ctx.draw(&CLine {
                                x1,
                                y1,
                                x2,
                                y2,
                                color: Color::Gray,
                            });
                        }
                        let (lo, hi) = p.tilt_range_deg();
                        let mut t = (lo / 10.0).ceil() * 10.0;
                        while t <= hi + 1e-9 {
                            let a = p.pointer_deg(t);
                            let (x1, y1) = at(a, 1.0);
                            let (x2, y2) = at(a, 0.88);
                            ctx.draw(&CLine {
                                x1,
                                y1,
                                x2,
                                y2,
                                color: Color::White,
                            });
                            let (xt, yt) = at(a, 0.75);
                            ctx.print(xt, yt, format!("{}", t as i64));
                            t += 10.0;
                        }
                        let (xp, yp) = at(pointer, 0.95);
                        ctx.draw(&CLine {
                            x1: 0.0,
                            y1: 0.0,
                            x2: xp,
                            y2: yp,
                            color: Color::Red,
                        });
                    });
                f.render_widget(canvas, cols[i]);
            }
            let mut flags = Vec::new();
            if s.alarm {
                flags.push("TILT ALARM");
            }
            if s.initialising {
                flags.push("initialising");
            }
            if s.at_rest {
                flags.push("at rest");
            }
            if s.accel_rejected {
                flags.push("accelerometer rejected");
            }
            let text = vec![
                Line::from(format!(
                    "{}   t = {:.1} s   {:.1} samples/s   1σ pitch {:.2}° roll {:.2}°",
                    s.source, s.t_s, s.rate_hz, s.sigma_deg.0, s.sigma_deg.1
                )),
                Line::from(format!(
                    "peaks: roll L {:.1}° R {:.1}°, pitch down {:.1}° up {:.1}°",
                    -s.peaks_deg.0 .0, s.peaks_deg.0 .1, -s.peaks_deg.1 .0, s.peaks_deg.1 .1
                )),
                Line::from(format!(
                    "flags: {}{}    l: level here  r: reset peaks  q: quit",
                    if flags.is_empty() {
                        "-".into()
                    } else {
                        flags.join(", ")
                    },
                    s.speed_estimate_m_s
                        .map(|v| format!("   speed (estimated) {v:.1} m/s"))
                        .unwrap_or_default()
                )),
            ];
            f.render_widget(
                Paragraph::new(text)
                    .style(Style::default())
                    .block(Block::default().borders(Borders::ALL).title(" inclino ")),
                rows[1],
            );
        })?;
        Ok(action)
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        ratatui::restore();
    }
}
