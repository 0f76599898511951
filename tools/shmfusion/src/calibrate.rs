//! `shmfusion calibrate accel|gyro|mag --input PATH`: the calibration fits of §6.3 from
//! per-position means or raw recordings, printed as the configuration's TOML block.

use std::path::PathBuf;
use std::process::ExitCode;

use nalgebra::Matrix3;
use shmfusion_analysis::calibration::toml_block::CalibrationBlock;
use shmfusion_analysis::calibration::{accel, gyro, mag};

use crate::analysis_input::{bad_input, emit, Input};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SensorKind {
    /// Input `position,ux,uy,uz`, positions 1–8 as in Table 6.3.
    Accel,
    /// Input `stage,axis,rate_dps,position,u` (stage `rate` or `static`; optional `about`).
    Gyro,
    /// Input `orientation,angle_deg,ux,uy,uz` (orientation `a` or `b` as in Fig. 6.20).
    Mag,
}

#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Which sensor the input belongs to.
    #[arg(value_enum)]
    pub sensor: SensorKind,
    /// CSV with a header: per-position means, or raw rows (averaged per position).
    #[arg(long)]
    pub input: PathBuf,
    /// Nominal scale the driver uses to turn codes into SI units [default: accel 16384/9.80665
    /// LSB per m/s², gyro 131·180/π LSB per rad/s, mag 10.9 LSB per µT (HMC5883L gain 1)].
    #[arg(long)]
    pub lsb_per_unit: Option<f64>,
    /// Gravity at the calibration site (m/s²; the default is the dissertation's).
    #[arg(long, default_value_t = accel::SEED_GRAVITY)]
    pub g: f64,
    /// Horizontal field at the site (nT), for mag (the default is the dissertation's).
    #[arg(long, default_value_t = mag::SEED_FIELD_NT.0, allow_negative_numbers = true)]
    pub bh_nt: f64,
    /// Vertical field at the site (nT, sign as in eq. 6.9), for mag.
    #[arg(long, default_value_t = mag::SEED_FIELD_NT.1, allow_negative_numbers = true)]
    pub bv_nt: f64,
}

const COMMAND: &str = "calibrate";

pub fn run(args: CalibrateArgs) -> ExitCode {
    match calibrate(&args) {
        Ok(block) => emit(COMMAND, &block),
        Err(e) => bad_input(COMMAND, e),
    }
}

fn calibrate(args: &CalibrateArgs) -> Result<String, String> {
    let lsb_per_unit = args.lsb_per_unit.unwrap_or(match args.sensor {
        SensorKind::Accel => 16384.0 / 9.80665,
        SensorKind::Gyro => 131.0 * 180.0 / std::f64::consts::PI,
        SensorKind::Mag => 1090.0 / 100.0,
    });
    if !(lsb_per_unit.is_finite() && lsb_per_unit > 0.0) {
        return Err(format!(
            "--lsb-per-unit: expected a scale > 0, got {lsb_per_unit}"
        ));
    }
    if !(args.g.is_finite() && args.g > 0.0) {
        return Err(format!("--g: expected gravity > 0 m/s², got {}", args.g));
    }
    let input = Input::open(&args.input, "reading")?;
    let source = input.source.clone();
    let block = match args.sensor {
        SensorKind::Accel => {
            let means = accel::read_positions(&source, input.reader).map_err(|e| e.to_string())?;
            let fit = accel::fit(&means, args.g).map_err(|e| format!("{source}: {e}"))?;
            CalibrationBlock {
                sensor: "accel",
                model: "U = K·a + U0 (eq. 6.2/6.3); applied as a = K⁻¹(U − U0)",
                notes: vec![
                    format!(
                        "fit: eq. 6.4 from 8 positions of {source}, g = {} m/s²",
                        args.g
                    ),
                    format!(
                        "check: |K⁻¹(U − U0) − g·e| ≤ {:.4} m/s² over the 8 positions",
                        fit.max_residual
                    ),
                    format!("K⁻¹ (m/s² per LSB) = {}", rows(&fit.k_inv)),
                ],
                lsb_per_unit,
                unit: "m/s²",
                k: fit.model.k,
                u0: fit.model.u0,
                b: None,
            }
        }
        SensorKind::Gyro => {
            let data = gyro::read(&source, input.reader).map_err(|e| e.to_string())?;
            let fit = gyro::fit(&data, args.g, &source).map_err(|e| e.to_string())?;
            let mut notes = vec![format!(
                "fit: rate table (least squares, every point paired with its rate) and static \
                 positions of {source}, g = {} m/s²",
                args.g
            )];
            notes.push(format!("k in LSB per °/s = {}", rows(&fit.k_dps)));
            notes.extend(fit.notes.iter().cloned());
            CalibrationBlock {
                sensor: "gyro",
                model: "U = K·ω + U0 + B·a (eq. 6.7)",
                notes,
                lsb_per_unit,
                unit: "rad/s",
                k: fit.k_dps * (180.0 / std::f64::consts::PI),
                u0: fit.u0,
                b: Some(fit.b),
            }
        }
        SensorKind::Mag => {
            let data = mag::read(&source, input.reader).map_err(|e| e.to_string())?;
            let fit =
                mag::fit(&data, args.bh_nt, args.bv_nt, &source).map_err(|e| e.to_string())?;
            CalibrationBlock {
                sensor: "mag",
                model: "U = K·T + U0 (eq. 6.8/6.15); applied as T = K⁻¹(U − U0)",
                notes: vec![
                    format!(
                        "fit: eqs. 6.10–6.14 from {source}, B_h = {} nT, B_v = {} nT",
                        args.bh_nt, args.bv_nt
                    ),
                    format!(
                        "check: |K⁻¹(U − U0) − T| ≤ {:.0} nT over orientation a, ≤ {:.0} nT over orientation b",
                        fit.max_residual_nt[0], fit.max_residual_nt[1]
                    ),
                ],
                lsb_per_unit,
                unit: "µT",
                k: fit.model.k * 1000.0,
                u0: fit.model.u0,
                b: None,
            }
        }
    };
    input.progress.finish_and_clear();
    Ok(block.render())
}

/// A matrix on one comment line.
fn rows(m: &Matrix3<f64>) -> String {
    let rows: Vec<String> = m
        .row_iter()
        .map(|r| format!("[{:.9e}, {:.9e}, {:.9e}]", r[0], r[1], r[2]))
        .collect();
    format!("[{}]", rows.join(", "))
}
