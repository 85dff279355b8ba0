//! `planecal fk`: the ball centres a URDF computes at a CSV's readings.

use std::path::PathBuf;

use anyhow::anyhow;

use super::Failure;
use super::model::write_atomic;
use planecal::identify::data::check_limits;
use planecal::recording::contacts_csv;
use planecal::robot::Chain;

#[derive(Debug, clap::Args)]
pub struct FkArgs {
    /// The robot (calibrated or nominal URDF).
    #[arg(long, value_name = "PATH")]
    pub urdf: PathBuf,
    /// Contacts as CSV (`plate,<joint names>`, radians; the calibrate format).
    #[arg(long, value_name = "CSV")]
    pub contacts: PathBuf,
    /// Output CSV: plate, index (per plate), line, x_m, y_m, z_m (base frame).
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    #[arg(long, default_value = "base_link")]
    pub base_link: String,
    #[arg(long, default_value = "probe_tip")]
    pub tip_link: String,
}

pub fn main(args: &FkArgs) -> Result<u8, Failure> {
    let (n, wrote) = run(args)?;
    eprintln!("{n} contacts; wrote {}", wrote.display());
    Ok(0)
}

/// (contacts, the file written).
fn run(args: &FkArgs) -> Result<(usize, PathBuf), Failure> {
    let (chain, _) = Chain::from_urdf_file(&args.urdf, &args.base_link, &args.tip_link)
        .map_err(|e| Failure::Input(e.into()))?;
    let src = args.contacts.display().to_string();
    let text = std::fs::read_to_string(&args.contacts)
        .map_err(|e| Failure::Input(anyhow!("{src}: cannot read: {e}")))?;
    let plates = contacts_csv::plate_names(&text, &src).map_err(|e| Failure::Input(e.into()))?;
    let rows = contacts_csv::parse_contacts(&text, &src, &plates, &chain.joint_names())
        .map_err(|e| Failure::Input(e.into()))?;
    let mut out = String::from(
        "# ball centres computed by planecal fk (base frame, m)\nplate,index,line,x_m,y_m,z_m\n",
    );
    let mut per_plate = vec![0usize; plates.len()];
    for c in &rows {
        check_limits(&chain, &c.q, &format!("{src}:{}", c.line))
            .map_err(|e| Failure::Input(e.into()))?;
        let p = chain.tip_pose(&c.q).translation.vector;
        out += &format!(
            "{},{},{},{},{},{}\n",
            plates[c.plate], per_plate[c.plate], c.line, p.x, p.y, p.z
        );
        per_plate[c.plate] += 1;
    }
    write_atomic(&args.out, out.as_bytes())?;
    Ok((rows.len(), args.out.clone()))
}
