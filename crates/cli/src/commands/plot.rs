//! `dribble plot`, and the learning curves of a protocol folder.

use anyhow::{bail, Result};
use dribble_learn::protocol::BIN;
use dribble_learn::{read_log, Protocol, RunDir, Variant};
use std::path::{Path, PathBuf};

use crate::cli::PlotArgs;
use crate::plot::{learning_curves, Curves};
use crate::Finish;

/// Writes `curves_5d`, `curves_1d` and `curves_both` (PNG and SVG) for the runs of `p`
/// under `out`.
pub fn protocol_curves(out: &Path, p: &Protocol) -> Result<()> {
    let mut all = Vec::new();
    for v in p.variants() {
        let logs = p
            .jobs()
            .iter()
            .filter(|j| j.variant == v)
            .map(|j| j.dir(out).read_log())
            .collect::<Result<Vec<_>, _>>()?;
        all.push(Curves::from_logs(v.label(), &logs, BIN));
    }
    write_curves(out, &all, BIN)
}

fn write_curves(out: &Path, curves: &[Curves], bin: usize) -> Result<()> {
    for c in curves {
        let code = if c.label == Variant::D5.label() {
            "5d"
        } else {
            "1d"
        };
        learning_curves(
            &out.join(format!("curves_{code}")),
            &format!("{}: win % per {bin}-episode bin", c.label),
            std::slice::from_ref(c),
        )
        .map_err(anyhow::Error::msg)?;
    }
    if curves.len() > 1 {
        learning_curves(
            &out.join("curves_both"),
            &format!("5-D CMAC versus 1-D CMACs: win % per {bin}-episode bin"),
            curves,
        )
        .map_err(anyhow::Error::msg)?;
    }
    Ok(())
}

/// `dribble plot --from DIR`: the curves of every run folder under `DIR/runs/5d` and
/// `DIR/runs/1d`.
fn from_folder(dir: &Path, bin: usize) -> Result<()> {
    let mut curves = Vec::new();
    for v in Variant::ALL {
        let vdir = dir.join("runs").join(v.code());
        if !vdir.is_dir() {
            continue;
        }
        let mut runs: Vec<PathBuf> = std::fs::read_dir(&vdir)
            .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", vdir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| RunDir::new(p).log_path().exists())
            .collect();
        runs.sort();
        let logs = runs
            .iter()
            .map(|p| RunDir::new(p).read_log())
            .collect::<Result<Vec<_>, _>>()?;
        if !logs.is_empty() {
            curves.push(Curves::from_logs(v.label(), &logs, bin));
        }
    }
    if curves.is_empty() {
        bail!(
            "{}: no runs/5d or runs/1d with log.csv files",
            dir.display()
        );
    }
    write_curves(dir, &curves, bin)?;
    println!("wrote the curves under {}", dir.display());
    Ok(())
}

/// Runs `dribble plot`.
pub fn run(a: &PlotArgs) -> Result<Finish> {
    if a.bin == 0 {
        bail!("--bin must be at least 1");
    }
    if let Some(dir) = &a.from {
        from_folder(dir, a.bin)?;
        return Ok(Finish::Done);
    }
    if a.logs.is_empty() {
        bail!("give --logs FILE... or --from FOLDER");
    }
    let mut logs = Vec::new();
    for l in &a.logs {
        let rows = read_log(l)?;
        if rows.is_empty() {
            bail!("{}: no episodes", l.display());
        }
        logs.push(rows);
    }
    let c = Curves::from_logs(&a.title, &logs, a.bin);
    learning_curves(&a.out, &a.title, &[c]).map_err(anyhow::Error::msg)?;
    println!("wrote {0}.png and {0}.svg", a.out.display());
    Ok(Finish::Done)
}
