//! The heat map of a train × test matrix: one cell per (training adversary, test
//! adversary), coloured by the mean test win %, with the mean ± sd and the timeouts
//! written in it; PNG and SVG.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One matrix to draw (percent values).
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// Title.
    pub title: String,
    /// Row labels (trained on).
    pub rows: Vec<String>,
    /// Column labels (tested against).
    pub cols: Vec<String>,
    /// Per row, per column: (mean win %, sd, mean timeout %).
    pub cells: Vec<Vec<(f64, f64, f64)>>,
}

const CELL_W: i32 = 130;
const CELL_H: i32 = 64;
const LEFT: i32 = 150;
const TOP: i32 = 90;
const BAR: i32 = 90;

/// The colour of a win % (0: pale, 100: dark blue).
fn colour(win: f64) -> RGBColor {
    let t = (win / 100.0).clamp(0.0, 1.0);
    let lo = (247.0, 251.0, 255.0);
    let hi = (8.0, 48.0, 107.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(lo.0, hi.0), mix(lo.1, hi.1), mix(lo.2, hi.2))
}

fn size(h: &Heatmap) -> (u32, u32) {
    let w = LEFT + CELL_W * h.cols.len() as i32 + BAR + 20;
    let ht = TOP + CELL_H * h.rows.len() as i32 + 30;
    (w.max(420) as u32, ht as u32)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, h: &Heatmap) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let centre = Pos::new(HPos::Center, VPos::Center);
    let text = |s: &str, at: (i32, i32), size: u32, c: &RGBColor, pos: Pos| {
        root.draw(&Text::new(
            s.to_string(),
            at,
            ("sans-serif", size).into_font().color(c).pos(pos),
        ))
    };
    text(
        &h.title,
        (10, 18),
        18,
        &BLACK,
        Pos::new(HPos::Left, VPos::Center),
    )
    .map_err(e)?;
    let grid_w = CELL_W * h.cols.len() as i32;
    text(
        "tested against",
        (LEFT + grid_w / 2, 44),
        14,
        &BLACK,
        centre,
    )
    .map_err(e)?;
    text(
        "trained on",
        (12, TOP - 14),
        14,
        &BLACK,
        Pos::new(HPos::Left, VPos::Center),
    )
    .map_err(e)?;
    for (j, c) in h.cols.iter().enumerate() {
        let x = LEFT + CELL_W * j as i32 + CELL_W / 2;
        text(c, (x, TOP - 14), 14, &BLACK, centre).map_err(e)?;
    }
    for (i, r) in h.rows.iter().enumerate() {
        let y = TOP + CELL_H * i as i32;
        text(
            r,
            (LEFT - 10, y + CELL_H / 2),
            14,
            &BLACK,
            Pos::new(HPos::Right, VPos::Center),
        )
        .map_err(e)?;
        for (j, &(win, sd, timeouts)) in h.cells[i].iter().enumerate() {
            let x = LEFT + CELL_W * j as i32;
            let fill = colour(win);
            root.draw(&Rectangle::new(
                [(x, y), (x + CELL_W, y + CELL_H)],
                fill.filled(),
            ))
            .map_err(e)?;
            let border = if i == j {
                BLACK.stroke_width(3)
            } else {
                WHITE.stroke_width(1)
            };
            root.draw(&Rectangle::new(
                [(x, y), (x + CELL_W - 1, y + CELL_H - 1)],
                border,
            ))
            .map_err(e)?;
            let ink = if win > 55.0 { WHITE } else { BLACK };
            let mid = x + CELL_W / 2;
            text(
                &format!("{win:.1} ± {sd:.1}"),
                (mid, y + CELL_H / 2 - 9),
                15,
                &ink,
                centre,
            )
            .map_err(e)?;
            text(
                &format!("{timeouts:.1} % timeouts"),
                (mid, y + CELL_H / 2 + 12),
                12,
                &ink,
                centre,
            )
            .map_err(e)?;
        }
    }
    // The colour bar: 0 to 100 % test wins.
    let bx = LEFT + grid_w + 30;
    let bh = CELL_H * h.rows.len() as i32;
    let steps = 50;
    for k in 0..steps {
        let y0 = TOP + bh - bh * (k + 1) / steps;
        let y1 = TOP + bh - bh * k / steps;
        let win = 100.0 * (f64::from(k) + 0.5) / f64::from(steps);
        root.draw(&Rectangle::new(
            [(bx, y0), (bx + 16, y1)],
            colour(win).filled(),
        ))
        .map_err(e)?;
    }
    for (v, y) in [(100, TOP), (50, TOP + bh / 2), (0, TOP + bh)] {
        text(
            &format!("{v} %"),
            (bx + 22, y),
            12,
            &BLACK,
            Pos::new(HPos::Left, VPos::Center),
        )
        .map_err(e)?;
    }
    text(
        "test win",
        (bx - 4, TOP - 14),
        12,
        &BLACK,
        Pos::new(HPos::Left, VPos::Center),
    )
    .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg`.
///
/// # Errors
/// A file could not be written, or the matrix is not square in its labels.
pub fn write(stem: &Path, h: &Heatmap) -> Result<(), String> {
    if h.cells.len() != h.rows.len() || h.cells.iter().any(|r| r.len() != h.cols.len()) {
        return Err("the heat map's cells do not match its labels".into());
    }
    crate::plot::register_font();
    let dims = size(h);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, dims).into_drawing_area();
        draw(&root, h).map_err(|m| format!("{}: {m}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, dims).into_drawing_area();
        draw(&root, h).map_err(|m| format!("{}: {m}", svg.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_darken_with_the_win_rate() {
        assert_eq!(colour(0.0), RGBColor(247, 251, 255));
        assert_eq!(colour(100.0), RGBColor(8, 48, 107));
        assert_eq!(colour(150.0), colour(100.0));
        let (a, b) = (colour(30.0), colour(60.0));
        assert!(a.0 > b.0 && a.1 > b.1 && a.2 > b.2);
    }

    #[test]
    fn writes_png_and_svg_and_refuses_ragged_cells() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("m");
        let mut h = Heatmap {
            title: "5-D CMAC".into(),
            rows: vec!["study".into(), "faster".into()],
            cols: vec!["study".into(), "faster".into()],
            cells: vec![
                vec![(58.0, 1.0, 12.0), (40.0, 2.0, 3.0)],
                vec![(61.0, 0.5, 1.0), (49.5, 1.5, 0.0)],
            ],
        };
        write(&stem, &h).unwrap();
        let png = std::fs::read(stem.with_extension("png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("58.0 ± 1.0") && svg.contains("faster") && svg.contains("timeouts"));
        h.cells[1].pop();
        assert!(write(&stem, &h).is_err());
    }
}
