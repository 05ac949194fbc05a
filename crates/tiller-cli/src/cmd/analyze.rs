//! `tiller analyze FILE`: domain, sizes, poles, zeros, DC gain, ranks, stability.

use super::Output;
use crate::error::CliError;
use crate::output as out;
use serde_json::json;
use std::fmt::Write;
use std::path::Path;
use tiller::analysis::{ctrb_rank, damping, obsv_rank};

/// Runs the command.
pub fn run(path: &Path) -> Result<Output, CliError> {
    let (doc, sys) = super::load_model(path)?;
    let num = |e| CliError::at(&doc.file, "model", e);
    let poles = sys.poles().map_err(num)?;
    let dc = sys.dcgain();
    let normal_rank = sys.normal_rank().map_err(num)?;
    // A rank-deficient square model has no isolated zeros: reported as none, with the
    // rank, as python-control does, rather than as a failure.
    let zeros = if sys.m() == sys.p() {
        match sys.zeros() {
            Err(tiller::ModelError::RankDeficient { .. }) => Some(vec![]),
            z => Some(z.map_err(num)?),
        }
    } else {
        None
    };
    let size = sys.m().min(sys.p());
    let cr = ctrb_rank(&sys, None).map_err(num)?;
    let or = obsv_rank(&sys, None).map_err(num)?;
    let stable = sys.is_stable().map_err(num)?;
    let damp = damping(&sys).map_err(num)?;
    let domain = sys.domain();
    let json = json!({
        "domain": if domain.is_discrete() { "discrete" } else { "continuous" },
        "ts": domain.ts().map_or(serde_json::Value::Null, out::num),
        "n": sys.n(),
        "m": sys.m(),
        "p": sys.p(),
        "poles": out::complexes(&poles),
        "zeros": zeros.as_ref().map_or(serde_json::Value::Null, |z| out::complexes(z)),
        "dcgain": dc.as_ref().map_or(serde_json::Value::Null, |g| out::mat(g.as_ref())),
        "normal_rank": normal_rank,
        "ctrb_rank": cr,
        "obsv_rank": or,
        "stable": stable,
        "damping": damp.iter().map(|d| json!({"pole": out::complex(d.pole), "wn": out::num(d.wn), "zeta": out::num(d.zeta)})).collect::<Vec<_>>(),
        // The delays (seconds, or samples when discrete); poles, zeros, DC gain and ranks
        // are the rational part's, which the delays leave unchanged.
        "input_delay": out::vec(sys.input_delay()),
        "output_delay": out::vec(sys.output_delay()),
        "state_names": sys.state_names(),
        "input_names": sys.input_names(),
        "output_names": sys.output_names(),
    });
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{}: {} model, n = {}, m = {}, p = {}",
        doc.file,
        domain,
        sys.n(),
        sys.m(),
        sys.p()
    );
    let _ = writeln!(
        t,
        "stable: {}   ctrb rank: {} / {}   obsv rank: {} / {}",
        if stable { "yes" } else { "no" },
        cr,
        sys.n(),
        or,
        sys.n()
    );
    if sys.has_delay() {
        let _ = writeln!(
            t,
            "delays: {} (poles, zeros and DC gain below are the rational part's)",
            super::convert::delay_text(&sys)
        );
    }
    let _ = writeln!(t, "\n{:>28}  {:>10}  {:>10}", "pole", "wn (rad/s)", "zeta");
    for d in &damp {
        let _ = writeln!(
            t,
            "{:>28}  {:>10}  {:>10}",
            out::fmt_complex(d.pole),
            out::fmt_num(d.wn),
            out::fmt_num(d.zeta)
        );
    }
    match &zeros {
        Some(z) if !z.is_empty() => {
            let _ = writeln!(
                t,
                "\nzeros: {}",
                z.iter()
                    .map(|&x| out::fmt_complex(x))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        Some(_) if normal_rank < size => {
            let _ = writeln!(
                t,
                "\nzeros: none (normal rank {normal_rank} < min(p, m) = {size}: the transfer matrix is singular everywhere)"
            );
        }
        Some(_) => {
            let _ = writeln!(t, "\nzeros: none");
        }
        None => {}
    }
    match &dc {
        Ok(g) => {
            t.push('\n');
            t.push_str(&out::section("DC gain", g.as_ref()));
        }
        Err(e) => {
            let _ = writeln!(t, "\nDC gain: {e}");
        }
    }
    Ok(Output { json, text: t })
}
