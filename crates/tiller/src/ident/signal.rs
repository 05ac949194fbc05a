//! Excitation signals: PRBS from maximum-length shift registers, random binary signals,
//! Schroeder-phased multisines.

use crate::error::IdentError;
use crate::rng::Rng;

/// Feedback taps of a maximum-length register of order n = 2…31: the exponents t < n of
/// a primitive polynomial xⁿ + Σ xᵗ + 1 over GF(2) (a primitive polynomial of each degree;
/// the tests prove each one primitive).
const TAPS: [&[u32]; 30] = [
    &[1],          // 2
    &[2],          // 3
    &[3],          // 4
    &[3],          // 5
    &[5],          // 6
    &[6],          // 7
    &[6, 5, 4],    // 8
    &[5],          // 9
    &[7],          // 10
    &[9],          // 11
    &[6, 4, 1],    // 12
    &[4, 3, 1],    // 13
    &[5, 3, 1],    // 14
    &[14],         // 15
    &[15, 13, 4],  // 16
    &[14],         // 17
    &[11],         // 18
    &[6, 2, 1],    // 19
    &[17],         // 20
    &[19],         // 21
    &[21],         // 22
    &[18],         // 23
    &[23, 22, 17], // 24
    &[22],         // 25
    &[6, 2, 1],    // 26
    &[5, 2, 1],    // 27
    &[25],         // 28
    &[27],         // 29
    &[6, 4, 1],    // 30
    &[28],         // 31
];

/// The exponents of the feedback polynomial of a PRBS of `order` (without n and 0).
pub fn prbs_taps(order: u32) -> Option<&'static [u32]> {
    (2..=31)
        .contains(&order)
        .then(|| TAPS[(order - 2) as usize])
}

/// A pseudo-random binary sequence: the maximum-length sequence of a shift register of
/// `order` n (2…31, period 2ⁿ − 1 bits), each bit held `hold` samples, `lo` for a 0 bit
/// and `hi` for a 1 bit, `samples` long (whole or partial periods).
///
/// The bits a(k) follow a(k + n) = a(k) ⊕ ⊕_t a(k + t) over the taps t of
/// [`prbs_taps`], from a(0) = … = a(n − 1) = 1. Over one period there are 2ⁿ⁻¹ ones and
/// 2ⁿ⁻¹ − 1 zeros, and the ±1 sequence's periodic autocorrelation is 2ⁿ − 1 at lag 0 and
/// −1 at every other lag: as white as a binary signal of that period can be.
///
/// ```
/// use tiller::ident::signal::prbs;
/// let u = prbs(3, 1, (-1.0, 1.0), 14)?;
/// assert_eq!(&u[..7], &u[7..]); // period 2³ − 1 = 7
/// assert_eq!(u.iter().filter(|&&v| v > 0.0).count(), 8);
/// # Ok::<(), tiller::IdentError>(())
/// ```
pub fn prbs(
    order: u32,
    hold: usize,
    levels: (f64, f64),
    samples: usize,
) -> Result<Vec<f64>, IdentError> {
    let taps = prbs_taps(order).ok_or(IdentError::Range {
        name: "order",
        value: order as f64,
        range: "the integers 2..=31",
    })?;
    check_hold_levels(hold, levels)?;
    let n = order;
    let mask: u32 = taps.iter().fold(1u32, |m, &t| m | (1 << t));
    let mut s: u32 = (1u32 << n) - 1;
    let mut out = Vec::with_capacity(samples);
    while out.len() < samples {
        let bit = s & 1;
        let next = (s & mask).count_ones() & 1;
        s = (s >> 1) | (next << (n - 1));
        let v = if bit == 1 { levels.1 } else { levels.0 };
        for _ in 0..hold.min(samples - out.len()) {
            out.push(v);
        }
    }
    Ok(out)
}

/// Samples in one period of [`prbs`]: (2ⁿ − 1)·hold.
pub fn prbs_period(order: u32, hold: usize) -> usize {
    ((1usize << order) - 1) * hold
}

fn check_hold_levels(hold: usize, levels: (f64, f64)) -> Result<(), IdentError> {
    if hold == 0 {
        return Err(IdentError::Range {
            name: "hold",
            value: 0.0,
            range: "the integers >= 1",
        });
    }
    for v in [levels.0, levels.1] {
        if !v.is_finite() {
            return Err(IdentError::Range {
                name: "level",
                value: v,
                range: "the finite numbers",
            });
        }
    }
    if levels.0 >= levels.1 {
        return Err(IdentError::Range {
            name: "low level",
            value: levels.0,
            range: "the numbers below the high level",
        });
    }
    Ok(())
}

/// A random binary signal (MATLAB's `idinput(…, 'rbs')`): each block of `hold` samples
/// takes `lo` or `hi` with probability ½, from tiller's seeded generator.
pub fn random_binary(
    hold: usize,
    levels: (f64, f64),
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>, IdentError> {
    check_hold_levels(hold, levels)?;
    let mut r = Rng::new(seed);
    let mut out = Vec::with_capacity(samples);
    while out.len() < samples {
        let v = if r.next_u64() >> 63 == 1 {
            levels.1
        } else {
            levels.0
        };
        for _ in 0..hold.min(samples - out.len()) {
            out.push(v);
        }
    }
    Ok(out)
}

/// A periodic multisine of `period` samples: Σ_h cos(2π h k / period + φ_h) over the
/// harmonics h (each in 1…period/2), with Schroeder's phases φ_h = −π i (i − 1)/F for the
/// i-th of the F harmonics (a low crest factor), scaled so that its peak over a period is
/// `amplitude`; `samples` long.
pub fn multisine(
    period: usize,
    harmonics: &[usize],
    amplitude: f64,
    samples: usize,
) -> Result<Vec<f64>, IdentError> {
    if harmonics.is_empty() {
        return Err(IdentError::Structure(
            "a multisine needs at least one harmonic".into(),
        ));
    }
    if let Some(&h) = harmonics.iter().find(|&&h| h == 0 || 2 * h > period) {
        return Err(IdentError::Range {
            name: "harmonic",
            value: h as f64,
            range: "1..=period/2",
        });
    }
    if !(amplitude > 0.0 && amplitude.is_finite()) {
        return Err(IdentError::Range {
            name: "amplitude",
            value: amplitude,
            range: "(0, inf)",
        });
    }
    let f = harmonics.len() as f64;
    let one: Vec<f64> = (0..period)
        .map(|k| {
            harmonics
                .iter()
                .enumerate()
                .map(|(i, &h)| {
                    let phi = -std::f64::consts::PI * (i as f64 + 1.0) * i as f64 / f;
                    (2.0 * std::f64::consts::PI * (h * k) as f64 / period as f64 + phi).cos()
                })
                .sum()
        })
        .collect();
    let peak = one.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Ok((0..samples)
        .map(|k| amplitude * one[k % period] / peak)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (a · b) mod p over GF(2), polynomials as bit masks of degree < deg p.
    fn mulmod(a: u64, b: u64, p: u64, deg: u32) -> u64 {
        let (mut a, mut b, mut r) = (a, b, 0u64);
        while b != 0 {
            if b & 1 == 1 {
                r ^= a;
            }
            b >>= 1;
            a <<= 1;
            if a >> deg & 1 == 1 {
                a ^= p;
            }
        }
        r
    }

    fn powmod(mut e: u64, p: u64, deg: u32) -> u64 {
        let (mut base, mut r) = (2u64, 1u64);
        while e > 0 {
            if e & 1 == 1 {
                r = mulmod(r, base, p, deg);
            }
            base = mulmod(base, base, p, deg);
            e >>= 1;
        }
        r
    }

    #[test]
    fn every_feedback_polynomial_is_primitive() {
        // x has order 2ⁿ − 1 modulo p: x^(2ⁿ−1) = 1 and x^((2ⁿ−1)/q) ≠ 1 for each prime q.
        for n in 2..=31u32 {
            let p = prbs_taps(n)
                .unwrap()
                .iter()
                .fold((1u64 << n) | 1, |m, &t| m | (1 << t));
            let ord = (1u64 << n) - 1;
            assert_eq!(powmod(ord, p, n), 1, "order {n}");
            let (mut m, mut q) = (ord, 2u64);
            while q * q <= m {
                if m % q == 0 {
                    assert_ne!(powmod(ord / q, p, n), 1, "order {n}, factor {q}");
                    while m % q == 0 {
                        m /= q;
                    }
                }
                q += 1;
            }
            if m > 1 && m != ord {
                assert_ne!(powmod(ord / m, p, n), 1, "order {n}, factor {m}");
            }
        }
    }
}
