//! Learning-curve plots in the style of the study's Figs. 3 and 6: the win percentage per
//! 500-episode bin, the mean of the runs with their min–max band, and the share of
//! episodes that reached the cycle limit as a dashed line; PNG and SVG.

use dribble_learn::protocol::bin_percent;
use dribble_learn::EpisodeRow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// One variant's curves: per run, the win % and the timeout % of each bin.
#[derive(Debug, Clone)]
pub struct Curves {
    /// Label, e.g. `5-D CMAC`.
    pub label: String,
    /// Per run, win % per bin.
    pub runs: Vec<Vec<f64>>,
    /// Per run, timeout % per bin.
    pub timeouts: Vec<Vec<f64>>,
    /// Episodes per bin.
    pub bin: usize,
}

impl Curves {
    /// The curves of the runs whose logs are `logs`.
    pub fn from_logs(label: &str, logs: &[Vec<EpisodeRow>], bin: usize) -> Curves {
        Curves {
            label: label.to_string(),
            runs: logs
                .iter()
                .map(|r| bin_percent(r, bin, EpisodeRow::won))
                .collect(),
            timeouts: logs
                .iter()
                .map(|r| bin_percent(r, bin, EpisodeRow::timed_out))
                .collect(),
            bin,
        }
    }

    /// Per bin: the mean timeout % over the runs.
    pub fn timeout_means(&self) -> Vec<f64> {
        let bins = self.timeouts.iter().map(Vec::len).min().unwrap_or(0);
        (0..bins)
            .map(|b| self.timeouts.iter().map(|r| r[b]).sum::<f64>() / self.timeouts.len() as f64)
            .collect()
    }

    /// Per bin: (mean, min, max) over the runs.
    pub fn summary(&self) -> Vec<(f64, f64, f64)> {
        let bins = self.runs.iter().map(Vec::len).min().unwrap_or(0);
        (0..bins)
            .map(|b| {
                let v: Vec<f64> = self.runs.iter().map(|r| r[b]).collect();
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let min = v.iter().copied().fold(f64::INFINITY, f64::min);
                let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (mean, min, max)
            })
            .collect()
    }
}

static FONT: Once = Once::new();

/// Registers the embedded font for the PNG backend (once per process).
pub fn register_font() {
    FONT.call_once(|| {
        // The PNG backend needs glyphs: an embedded font keeps the binary self-contained.
        let _ =
            plotters::style::register_font("sans-serif", FontStyle::Normal, ttf_noto_sans::REGULAR);
    });
}

const COLOURS: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    curves: &[Curves],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let bins = curves
        .iter()
        .map(|c| c.summary().len())
        .max()
        .unwrap_or(0)
        .max(1);
    let bin = curves.first().map_or(500, |c| c.bin);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(52)
        .build_cartesian_2d(0f64..(bins * bin) as f64, 0f64..100f64)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("training episode")
        .y_desc(format!("% of each {bin}-episode bin"))
        .label_style(("sans-serif", 14))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(e)?;
    let single = curves.len() == 1;
    for (ci, c) in curves.iter().enumerate() {
        let colour = COLOURS[ci % COLOURS.len()];
        let s = c.summary();
        let x0 = |b: usize| (b * c.bin) as f64;
        if single {
            // Histogram bars of the mean, as the study's figures, with the min–max range.
            chart
                .draw_series(s.iter().enumerate().map(|(b, &(m, _, _))| {
                    Rectangle::new([(x0(b), 0.0), (x0(b + 1), m)], colour.mix(0.55).filled())
                }))
                .map_err(e)?
                .label(format!("{} (mean of {} runs)", c.label, c.runs.len()))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.mix(0.55).filled())
                });
            chart
                .draw_series(s.iter().enumerate().map(|(b, &(_, lo, hi))| {
                    let xm = (x0(b) + x0(b + 1)) / 2.0;
                    PathElement::new(vec![(xm, lo), (xm, hi)], BLACK.mix(0.7).stroke_width(1))
                }))
                .map_err(e)?
                .label("min–max over runs")
                .legend(|(x, y)| PathElement::new(vec![(x + 7, y - 6), (x + 7, y + 6)], BLACK));
        } else {
            let mid = |b: usize| (x0(b) + x0(b + 1)) / 2.0;
            let mut band: Vec<(f64, f64)> = s
                .iter()
                .enumerate()
                .map(|(b, &(_, _, hi))| (mid(b), hi))
                .collect();
            band.extend(
                s.iter()
                    .enumerate()
                    .rev()
                    .map(|(b, &(_, lo, _))| (mid(b), lo)),
            );
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    colour.mix(0.2).filled(),
                )))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(
                    s.iter().enumerate().map(|(b, &(m, _, _))| (mid(b), m)),
                    colour.stroke_width(2),
                ))
                .map_err(e)?
                .label(format!(
                    "{} (mean, min–max band, {} runs)",
                    c.label,
                    c.runs.len()
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                });
        }
        let t = c.timeout_means();
        if t.iter().any(|&v| v > 0.0) {
            let mid = |b: usize| (x0(b) + x0(b + 1)) / 2.0;
            let dark = RGBColor(colour.0 / 2, colour.1 / 2, colour.2 / 2);
            chart
                .draw_series(DashedLineSeries::new(
                    t.iter().enumerate().map(|(b, &v)| (mid(b), v)),
                    6,
                    4,
                    dark.stroke_width(2),
                ))
                .map_err(e)?
                .label(format!("{}: timeouts (600 cycles), % of episodes", c.label))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 6, y)], dark.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg` with the given curves (one variant: bars of the
/// mean with min–max whiskers; several: mean lines with min–max bands); the two are drawn
/// in parallel (rayon).
pub fn learning_curves(stem: &Path, title: &str, curves: &[Curves]) -> Result<(), String> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let (png_done, svg_done) = rayon::join(
        || {
            let root = BitMapBackend::new(&png, (900, 520)).into_drawing_area();
            draw(&root, title, curves).map_err(|m| format!("{}: {m}", png.display()))
        },
        || {
            let root = SVGBackend::new(&svg, (900, 520)).into_drawing_area();
            draw(&root, title, curves).map_err(|m| format!("{}: {m}", svg.display()))
        },
    );
    png_done.and(svg_done)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(outcome: &str) -> EpisodeRow {
        EpisodeRow {
            episode: 0,
            outcome: outcome.into(),
            cycles: 1,
            decisions: 1,
            hold: 1,
            d30_5: 0,
            d330_5: 0,
            d0_5: 0,
            d0_10: 0,
            ..EpisodeRow::default()
        }
    }

    #[test]
    fn bins_count_wins_and_timeouts() {
        let w: Vec<EpisodeRow> = ["win", "timeout", "win", "win", "timeout", "adv_possession"]
            .iter()
            .map(|o| row(o))
            .collect();
        let c = Curves::from_logs("x", std::slice::from_ref(&w), 2);
        assert_eq!(c.runs[0], vec![50.0, 100.0, 0.0]);
        assert_eq!(c.timeout_means(), vec![50.0, 0.0, 50.0]);
        assert_eq!(
            Curves::from_logs("x", std::slice::from_ref(&w), 4).runs[0],
            vec![75.0, 0.0]
        );
        assert_eq!(
            Curves::from_logs("x", &[w[..5].to_vec()], 4).runs[0],
            vec![75.0]
        );
    }

    #[test]
    fn summary_is_mean_min_max() {
        let c = Curves {
            label: "x".into(),
            runs: vec![vec![10.0, 20.0], vec![30.0, 40.0, 99.0]],
            timeouts: vec![vec![0.0, 2.0], vec![4.0, 6.0]],
            bin: 500,
        };
        assert_eq!(c.summary(), vec![(20.0, 10.0, 30.0), (30.0, 20.0, 40.0)]);
    }

    #[test]
    fn writes_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("curve");
        let a = Curves {
            label: "5-D".into(),
            runs: vec![vec![10.0, 40.0, 50.0], vec![20.0, 30.0, 60.0]],
            timeouts: vec![vec![5.0, 9.0, 1.0], vec![7.0, 3.0, 0.0]],
            bin: 500,
        };
        learning_curves(&stem, "test", std::slice::from_ref(&a)).unwrap();
        let png = std::fs::read(stem.with_extension("png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("5-D") && svg.contains("timeouts"));
        let mut b = a.clone();
        b.label = "1-D".into();
        learning_curves(&stem, "both", &[a, b]).unwrap();
    }
}
