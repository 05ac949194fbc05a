//! `[daq]`: the board of `tiller run` — the calibration of its measurements (logged
//! only) and the range and safe value of its outputs.

use super::{Doc, Table};
use crate::error::CliError;

/// The parsed `[daq]` table (every key optional).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DaqSpec {
    /// `adc_gain`, `adc_offset`: the measurement maps gain·y + offset (ny each; the
    /// helicopter's ψ = 54.545 °/V · V, θ = 65 °/V · V + 40°), logged as `cal_i`.
    pub calibration: Option<(Vec<f64>, Vec<f64>)>,
    /// `u_min`: the outputs' lower bounds (nu).
    pub u_min: Option<Vec<f64>>,
    /// `u_max`: upper bounds (nu).
    pub u_max: Option<Vec<f64>>,
    /// `u_safe`: the output sent on any stop (nu; default zero).
    pub u_safe: Vec<f64>,
}

/// `[daq]` for ny measurements and nu controls; a missing table is the defaults.
pub fn parse(doc: &Doc, ny: usize, nu: usize) -> Result<DaqSpec, CliError> {
    let Some(raw) = doc.table("daq")? else {
        return Ok(DaqSpec {
            u_safe: vec![0.0; nu],
            ..DaqSpec::default()
        });
    };
    let t = Table::new(doc, "daq", raw);
    t.only(&["adc_gain", "adc_offset", "u_min", "u_max", "u_safe"])?;
    let sized = |k: &str, n: usize, what: &str| -> Result<Option<Vec<f64>>, CliError> {
        match t.vector(k)? {
            None => Ok(None),
            Some(v) if v.len() == n => Ok(Some(v)),
            Some(v) => Err(t.err(
                k,
                format!("{} entries, one per {what}: {n} expected", v.len()),
            )),
        }
    };
    let gain = sized("adc_gain", ny, "measurement")?;
    let offset = sized("adc_offset", ny, "measurement")?;
    let calibration = match (gain, offset) {
        (None, None) => None,
        (g, o) => Some((g.unwrap_or(vec![1.0; ny]), o.unwrap_or(vec![0.0; ny]))),
    };
    let u_min = sized("u_min", nu, "control")?;
    let u_max = sized("u_max", nu, "control")?;
    if let (Some(lo), Some(hi)) = (&u_min, &u_max)
        && let Some(i) = (0..nu).find(|&i| lo[i] > hi[i])
    {
        return Err(t.err(
            "u_min",
            format!("[{i}] = {} is above u_max[{i}] = {}", lo[i], hi[i]),
        ));
    }
    let u_safe = sized("u_safe", nu, "control")?.unwrap_or(vec![0.0; nu]);
    Ok(DaqSpec {
        calibration,
        u_min,
        u_max,
        u_safe,
    })
}
