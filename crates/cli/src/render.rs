//! Rendering one episode: a self-contained HTML animation, a static strip of four
//! moments (SVG and PNG, like the study's Figs. 4 and 5) and an rcssserver game log.

use dribble_task::{DribbleAction, EpisodeRecord, Outcome};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;
use soccer_sim::{PlayerType, ServerParams};
use std::path::Path;

use rcss_client::rcg;

/// What to render.
#[derive(Debug, Clone)]
pub struct Episode<'a> {
    /// The per-cycle record.
    pub record: &'a EpisodeRecord,
    /// How it ended, if it did.
    pub outcome: Option<Outcome>,
    /// A title line (e.g. the test configuration and the weights file).
    pub title: String,
    /// Half the training field's side, m (10 for the study's field).
    pub half_side: f64,
}

#[derive(Serialize)]
struct JsFrame {
    c: u32,
    b: [f64; 2],
    d: [f64; 3],
    o: [f64; 3],
    a: Option<&'static str>,
}

fn r4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// One pose per cycle, starting with the start state (cycle 0), and the macro-action in
/// force at each.
fn poses(ep: &Episode<'_>) -> Vec<JsFrame> {
    let rec = ep.record;
    let mut out = Vec::with_capacity(rec.frames.len() + 1);
    if let (Some(d), Some(o)) = (rec.start_dribbler, rec.start_adversary) {
        out.push(JsFrame {
            c: 0,
            b: [r4(rec.start_ball.x), r4(rec.start_ball.y)],
            d: [r4(d.pos.x), r4(d.pos.y), r4(d.body_deg)],
            o: [r4(o.pos.x), r4(o.pos.y), r4(o.body_deg)],
            a: None,
        });
    }
    let mut current: Option<DribbleAction> = None;
    for f in &rec.frames {
        if let Some(a) = f.decision {
            current = Some(a);
        }
        out.push(JsFrame {
            c: f.cycle,
            b: [r4(f.ball_pos.x), r4(f.ball_pos.y)],
            d: [
                r4(f.dribbler.pos.x),
                r4(f.dribbler.pos.y),
                r4(f.dribbler.body_deg),
            ],
            o: [
                r4(f.adversary.pos.x),
                r4(f.adversary.pos.y),
                r4(f.adversary.body_deg),
            ],
            a: current.map(DribbleAction::name),
        });
    }
    out
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A self-contained HTML page (no external files or scripts) that animates the episode:
/// the training field (the study's 20 m × 20 m or another), both players with their body direction, the ball, the
/// macro-action in force and the outcome.
pub fn html(ep: &Episode<'_>) -> String {
    let frames = serde_json::to_string(&poses(ep)).expect("frames serialise");
    let outcome = ep.outcome.map_or("(not finished)", Outcome::code);
    let title = escape_html(&ep.title);
    HTML_TEMPLATE
        .replace("__TITLE__", &title)
        .replace("__OUTCOME__", outcome)
        .replace("__HALF__", &ep.half_side.to_string())
        .replace("__FRAMES__", &frames)
}

const HTML_TEMPLATE: &str = r##"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>dribble: __TITLE__</title>
<style>
body{font-family:sans-serif;margin:16px;color:#222}
#c{border:1px solid #999;background:#3a8d3a}
#bar{margin:8px 0}
#info{font-family:monospace;white-space:pre}
</style></head><body>
<h3>__TITLE__</h3>
<canvas id="c" width="640" height="640"></canvas>
<div id="bar"><button id="play">pause</button>
<input id="slider" type="range" min="0" value="0" style="width:480px">
<select id="speed"><option value="1">1×</option><option value="2" selected>2×</option><option value="5">5×</option></select></div>
<div id="info"></div>
<p>Dribbler (blue) against the adversary (red); the line from a player shows its body direction.
+x to the right line (the one to cross), +y down. Outcome: <b>__OUTCOME__</b>.</p>
<script>
const F = __FRAMES__;
const OUTCOME = "__OUTCOME__";
const cv = document.getElementById('c'), g = cv.getContext('2d');
const slider = document.getElementById('slider'), info = document.getElementById('info');
slider.max = F.length - 1;
const H = __HALF__, M = H + 2, S = cv.width / (2 * M);   // half the field's side, metres shown each side of the centre, pixels per metre
const X = x => (x + M) * S, Y = y => (y + M) * S;
function player(p, colour) {
  g.fillStyle = colour; g.beginPath(); g.arc(X(p[0]), Y(p[1]), 0.3 * S, 0, 2 * Math.PI); g.fill();
  const a = p[2] * Math.PI / 180;
  g.strokeStyle = colour; g.lineWidth = 2; g.beginPath(); g.moveTo(X(p[0]), Y(p[1]));
  g.lineTo(X(p[0] + Math.cos(a)), Y(p[1] + Math.sin(a))); g.stroke();
  g.strokeStyle = 'rgba(255,255,255,0.35)'; g.lineWidth = 1; g.beginPath();
  g.arc(X(p[0]), Y(p[1]), 1.085 * S, 0, 2 * Math.PI); g.stroke();
}
function trail(k, i, colour) {
  g.strokeStyle = colour; g.lineWidth = 1; g.beginPath();
  for (let j = 0; j <= i; j++) { const p = F[j][k]; j ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1])); }
  g.stroke();
}
function draw(i) {
  const f = F[i];
  g.fillStyle = '#3a8d3a'; g.fillRect(0, 0, cv.width, cv.height);
  g.strokeStyle = 'white'; g.lineWidth = 2; g.strokeRect(X(-H), Y(-H), 2 * H * S, 2 * H * S);
  g.strokeStyle = '#ffeb3b'; g.beginPath(); g.moveTo(X(H), Y(-H)); g.lineTo(X(H), Y(H)); g.stroke();
  trail('b', i, 'rgba(0,0,0,0.4)'); trail('d', i, 'rgba(40,80,255,0.5)'); trail('o', i, 'rgba(255,60,60,0.5)');
  player(f.d, '#2850ff'); player(f.o, '#ff3030');
  g.fillStyle = 'white'; g.beginPath(); g.arc(X(f.b[0]), Y(f.b[1]), Math.max(0.085 * S, 3), 0, 2 * Math.PI); g.fill();
  g.strokeStyle = 'black'; g.lineWidth = 1; g.stroke();
  const last = i === F.length - 1;
  info.textContent = `cycle ${f.c} / ${F[F.length - 1].c}   macro-action: ${f.a || '-'}` + (last ? `   outcome: ${OUTCOME}` : '');
  slider.value = i;
}
let i = 0, playing = true;
document.getElementById('play').onclick = e => { playing = !playing; e.target.textContent = playing ? 'pause' : 'play'; };
slider.oninput = () => { i = +slider.value; draw(i); };
setInterval(() => {
  if (!playing) return;
  i = Math.min(i + +document.getElementById('speed').value, F.length - 1); draw(i);
  if (i === F.length - 1) { playing = false; document.getElementById('play').textContent = 'play'; i = -1; }
}, 100);
draw(0);
</script></body></html>
"##;

fn draw_strip<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ep: &Episode<'_>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let f = poses(ep);
    if f.is_empty() {
        return Err("the episode record has no frames".into());
    }
    root.fill(&WHITE).map_err(e)?;
    let (w, h) = root.dim_in_pixel();
    let (title_area, body) = root.split_vertically(40);
    title_area
        .titled(&ep.title, ("sans-serif", 18))
        .map_err(e)?;
    let panels = body.split_evenly((1, 4));
    let last = f.len() - 1;
    let moments = [0, last / 3, 2 * last / 3, last];
    let pw = w as f64 / 4.0;
    // The view (on the study's field): x in [-11, 13] (the race beyond the right line),
    // y in [-11, 11].
    let half = ep.half_side;
    let scale = ((pw - 16.0) / (2.0 * half + 4.0))
        .min((h as f64 - 110.0) / (2.0 * half + 2.0))
        .max(1.0);
    let side = (2.0 * half + 2.0) * scale;
    let green = RGBColor(58, 141, 58);
    for (panel, &m) in panels.iter().zip(&moments) {
        let ox = 8.0;
        let oy = 8.0;
        let px = |p: [f64; 2]| -> (i32, i32) {
            (
                (ox + (p[0] + half + 1.0) * scale) as i32,
                (oy + (p[1] + half + 1.0) * scale) as i32,
            )
        };
        panel
            .draw(&Rectangle::new(
                [px([-half - 1.0, -half - 1.0]), px([half + 1.0, half + 1.0])],
                green.filled(),
            ))
            .map_err(e)?;
        panel
            .draw(&Rectangle::new(
                [px([-half, -half]), px([half, half])],
                WHITE.stroke_width(2),
            ))
            .map_err(e)?;
        panel
            .draw(&PathElement::new(
                vec![px([half, -half]), px([half, half])],
                RGBColor(255, 235, 59).stroke_width(2),
            ))
            .map_err(e)?;
        for (key, colour) in [
            (0usize, BLACK.mix(0.5)),
            (1, RGBColor(40, 80, 255).mix(0.6)),
            (2, RGBColor(255, 60, 60).mix(0.6)),
        ] {
            let pts: Vec<(i32, i32)> = f[..=m]
                .iter()
                .map(|fr| match key {
                    0 => px(fr.b),
                    1 => px([fr.d[0], fr.d[1]]),
                    _ => px([fr.o[0], fr.o[1]]),
                })
                .collect();
            panel
                .draw(&PathElement::new(pts, colour.stroke_width(1)))
                .map_err(e)?;
        }
        let fr = &f[m];
        for (p, colour) in [(fr.d, RGBColor(40, 80, 255)), (fr.o, RGBColor(255, 60, 60))] {
            let c = px([p[0], p[1]]);
            panel
                .draw(&Circle::new(
                    c,
                    (0.3 * scale).max(3.0) as i32,
                    colour.filled(),
                ))
                .map_err(e)?;
            let a = p[2].to_radians();
            panel
                .draw(&PathElement::new(
                    vec![c, px([p[0] + 1.2 * a.cos(), p[1] + 1.2 * a.sin()])],
                    colour.stroke_width(2),
                ))
                .map_err(e)?;
        }
        panel
            .draw(&Circle::new(px(fr.b), 3, WHITE.filled()))
            .map_err(e)?;
        panel
            .draw(&Circle::new(px(fr.b), 3, BLACK.stroke_width(1)))
            .map_err(e)?;
        let label = match (m == last, ep.outcome) {
            (true, Some(o)) => format!("cycle {}: {}", fr.c, o.code()),
            _ => format!("cycle {}: {}", fr.c, fr.a.unwrap_or("start")),
        };
        panel
            .draw(&Text::new(
                label,
                (ox as i32, (oy + side + 10.0) as i32),
                ("sans-serif", 15),
            ))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `<stem>.svg` and `<stem>.png`: four moments of the episode (start, one third,
/// two thirds, end) with the trails so far.
pub fn strip(ep: &Episode<'_>, stem: &Path) -> Result<(), String> {
    crate::plot::register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    {
        let root = SVGBackend::new(&svg, (1200, 380)).into_drawing_area();
        draw_strip(&root, ep).map_err(|m| format!("{}: {m}", svg.display()))?;
    }
    {
        let root = BitMapBackend::new(&png, (1200, 380)).into_drawing_area();
        draw_strip(&root, ep).map_err(|m| format!("{}: {m}", png.display()))?;
    }
    Ok(())
}

fn pairs<T: Serialize>(v: &T) -> Vec<(String, String)> {
    let j = serde_json::to_value(v).expect("serialisable parameters");
    j.as_object()
        .map(|m| {
            m.iter()
                .map(|(k, v)| {
                    let s = match v {
                        serde_json::Value::Bool(b) => if *b { "1" } else { "0" }.to_string(),
                        serde_json::Value::Number(n) => n
                            .as_f64()
                            .map_or_else(|| n.to_string(), soccer_sim::vision::fmt_g),
                        other => other.to_string(),
                    };
                    (k.clone(), s)
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The episode as an rcssserver game log (ULG5): the dribbler as `l 1`, the adversary as
/// `r 1`, one `show` per cycle from cycle 1 (the start state), the outcome as a `msg`.
pub fn rcg_log(ep: &Episode<'_>, params: &ServerParams, player_type: &PlayerType) -> String {
    let mut sp = pairs(params);
    sp.extend([
        ("goal_width".to_string(), "14.02".to_string()),
        ("coach".to_string(), "1".to_string()),
        ("game_log_version".to_string(), "5".to_string()),
        ("keepaway_length".to_string(), "20".to_string()),
        ("keepaway_width".to_string(), "20".to_string()),
    ]);
    sp.sort();
    let mut pt = pairs(player_type);
    pt.sort_by_key(|(k, _)| if k == "id" { String::new() } else { k.clone() });
    let mut w = rcg::Writer::new(&sp, &[], &pt);
    let rec = ep.record;
    let frame =
        |side: char, p: &soccer_sim::PlayerView, counts: [u64; 3], kicked: bool| rcg::PlayerFrame {
            side,
            unum: 1,
            kinematics: [p.pos.x, p.pos.y, p.vel.x, p.vel.y],
            body: p.body_deg,
            stamina: [p.stamina, p.effort, p.recovery, p.capacity],
            kick_dash_turn: counts,
            kicked,
        };
    let mut counts = [[0u64; 3]; 2];
    if let (Some(d), Some(o)) = (rec.start_dribbler, rec.start_adversary) {
        w.show(
            1,
            "play_on",
            ("Dribbler", "Adversary"),
            [rec.start_ball.x, rec.start_ball.y, 0.0, 0.0],
            &[
                frame('l', &d, counts[0], false),
                frame('r', &o, counts[1], false),
            ],
        );
    }
    for f in &rec.frames {
        let mut kicked = [false; 2];
        for (k, c) in [f.dribbler_command, f.adversary_command].iter().enumerate() {
            match c {
                Some(soccer_sim::Command::Kick { .. }) => {
                    counts[k][0] += 1;
                    kicked[k] = true;
                }
                Some(soccer_sim::Command::Dash { .. }) => counts[k][1] += 1,
                Some(soccer_sim::Command::Turn { .. }) => counts[k][2] += 1,
                None => {}
            }
        }
        let t = u64::from(f.cycle) + 1;
        if let Some(a) = f.decision {
            w.msg(t, &format!("decision {}", a.name()));
        }
        w.show(
            t,
            "play_on",
            ("Dribbler", "Adversary"),
            [f.ball_pos.x, f.ball_pos.y, f.ball_vel.x, f.ball_vel.y],
            &[
                frame('l', &f.dribbler, counts[0], kicked[0]),
                frame('r', &f.adversary, counts[1], kicked[1]),
            ],
        );
    }
    let end = rec.frames.last().map_or(1, |f| u64::from(f.cycle) + 1);
    w.msg(
        end,
        &format!("outcome {}", ep.outcome.map_or("none", Outcome::code)),
    );
    w.finish()
}
