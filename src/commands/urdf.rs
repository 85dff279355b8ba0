//! `planecal urdf from-dh`: a URDF from a DH table, checked before writing.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Subcommand;

use super::Failure;
use super::model::write_atomic;
use planecal::robot::Chain;
use planecal::robot::dh::DhTable;

#[derive(Debug, clap::Args)]
pub struct UrdfArgs {
    #[command(subcommand)]
    pub action: UrdfAction,
}

#[derive(Debug, Subcommand)]
pub enum UrdfAction {
    /// Write a URDF from a Denavit-Hartenberg table (standard or modified DH,
    /// joint offsets, revolute/prismatic joints, limits, a tool transform and
    /// a probe tip); the result is checked against FK computed straight from
    /// the table before it is written.
    FromDh {
        /// The DH table (TOML; see robots/puma560_dh.toml).
        #[arg(value_name = "DH.toml")]
        table: PathBuf,
        /// Output URDF.
        #[arg(long, value_name = "PATH")]
        out: PathBuf,
    },
}

/// Largest FK difference (m, rad) between the written URDF and the table's
/// own formulas at the check configurations.
const CHECK: f64 = 1e-9;

pub fn main(args: &UrdfArgs) -> Result<u8, Failure> {
    eprintln!("wrote {}", run(args)?.display());
    Ok(0)
}

fn run(args: &UrdfArgs) -> Result<PathBuf, Failure> {
    let UrdfAction::FromDh { table, out } = &args.action;
    let src = table.display().to_string();
    let text = std::fs::read_to_string(table)
        .map_err(|e| Failure::Input(anyhow!("{src}: cannot read: {e}")))?;
    let dh = DhTable::from_str(&text, &src).map_err(|e| Failure::Input(e.into()))?;
    let urdf = dh.to_urdf(&src);
    let tip = if dh.probe.is_some() {
        "probe_tip"
    } else {
        "tool0"
    };
    let chain = Chain::from_urdf_str(&urdf, "the generated URDF", "base_link", tip)
        .map_err(|e| Failure::Run(e.into()))?;
    // The URDF must reproduce the table: FK at spread configurations.
    for k in 0..20 {
        let q: Vec<f64> = chain
            .movable_joints()
            .enumerate()
            .map(|(i, j)| {
                let u = (((k * 7 + i * 13) % 19) as f64 / 9.0) - 1.0;
                match j.limit {
                    Some(l) => 0.5 * (l.lower + l.upper) + 0.5 * u * (l.upper - l.lower),
                    None => u * std::f64::consts::PI,
                }
            })
            .collect();
        let (a, b) = (chain.tip_pose(&q), dh.tip(&q));
        let err = (a.translation.vector - b.translation.vector).norm();
        let ang = a.rotation.angle_to(&b.rotation);
        if err > CHECK || ang > CHECK {
            return Err(Failure::Run(anyhow!(
                "{src}: the generated URDF's FK differs from the DH formulas by {err:e} m / {ang:e} rad (a bug: please report it)"
            )));
        }
    }
    write_atomic(out, urdf.as_bytes())?;
    Ok(out.clone())
}
