//! A small radix-2 FFT and the high-frequency power share built on it (for the chattering
//! index). Deterministic: the same input gives the same bits.

/// In-place iterative radix-2 FFT of `re + i·im` (lengths a power of two).
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    debug_assert!(n.is_power_of_two() && im.len() == n);
    // Bit-reversal permutation.
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -std::f64::consts::TAU / len as f64;
        let half = len / 2;
        // Twiddles computed directly (not by recurrence) so rounding does not accumulate.
        let tw: Vec<(f64, f64)> = (0..half).map(|k| (ang * k as f64).sin_cos()).collect();
        for start in (0..n).step_by(len) {
            for (k, &(s, c)) in tw.iter().enumerate() {
                let (a, b) = (start + k, start + k + half);
                let (xr, xi) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                re[b] = re[a] - xr;
                im[b] = im[a] - xi;
                re[a] += xr;
                im[a] += xi;
            }
        }
        len <<= 1;
    }
}

/// Power of `u` (sampled every `dt`) above and in total, after removing the mean and applying a
/// Hann window, from the one-sided periodogram of the signal zero-padded to a power of two.
///
/// Returns `(power_above_cutoff, total_power)` as mean squares of the mean-removed signal
/// (the Hann window's power loss, 3/8, is compensated), so `sqrt` of the first is the RMS of the
/// content above `cutoff_hz`.
pub(crate) fn band_power(u: &[f64], dt: f64, cutoff_hz: f64) -> (f64, f64) {
    let n = u.len();
    if n < 4 {
        return (0.0, 0.0);
    }
    let mean = u.iter().sum::<f64>() / n as f64;
    let size = n.next_power_of_two();
    let mut re = vec![0.0; size];
    let mut im = vec![0.0; size];
    let denom = (n - 1) as f64;
    for (k, (slot, &x)) in re.iter_mut().zip(u).enumerate() {
        let w = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / denom).cos();
        *slot = (x - mean) * w;
    }
    fft(&mut re, &mut im);
    let df = 1.0 / (size as f64 * dt);
    let (mut above, mut total) = (0.0, 0.0);
    // Bins 1 .. size/2 (one-sided; DC is ~0 after mean removal).
    for k in 1..=size / 2 {
        let p = re[k] * re[k] + im[k] * im[k];
        let p = if k == size / 2 { p } else { 2.0 * p };
        total += p;
        if k as f64 * df > cutoff_hz {
            above += p;
        }
    }
    // Parseval: Σ_k |X_k|² = size Σ x², one-sided sum counts each pair once; normalise to the
    // mean square over the n real samples and undo the window's 3/8 power loss.
    let scale = 1.0 / (size as f64 * n as f64 * 0.375);
    (above * scale, total * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_matches_a_direct_dft() {
        let n = 16;
        let x: Vec<f64> = (0..n).map(|k| ((k * 7 % 5) as f64) - 1.3).collect();
        let (mut re, mut im) = (x.clone(), vec![0.0; n]);
        fft(&mut re, &mut im);
        for f in 0..n {
            let (mut r, mut i) = (0.0, 0.0);
            for (k, v) in x.iter().enumerate() {
                let a = -std::f64::consts::TAU * (f * k) as f64 / n as f64;
                r += v * a.cos();
                i += v * a.sin();
            }
            assert!((re[f] - r).abs() < 1e-9 && (im[f] - i).abs() < 1e-9);
        }
    }

    #[test]
    fn two_tones_split_at_the_cutoff() {
        let dt = 1e-3;
        let u: Vec<f64> = (0..20_000)
            .map(|k| {
                let t = k as f64 * dt;
                3.0 * (std::f64::consts::TAU * 2.0 * t).sin()
                    + 1.0 * (std::f64::consts::TAU * 200.0 * t).sin()
            })
            .collect();
        let (above, total) = band_power(&u, dt, 50.0);
        // Mean squares: 4.5 and 0.5.
        assert!((total - 5.0).abs() < 0.05, "{total}");
        assert!((above - 0.5).abs() < 0.01, "{above}");
    }
}
