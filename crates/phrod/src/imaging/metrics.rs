//! Image quality of a rebuilt frame against its target: PSNR and SSIM (intensities in [0, 1]).

use super::gray::Gray;

/// Peak signal-to-noise ratio, $10 \log_{10}(1 / \mathrm{MSE})$ in dB (peak 1), capped at
/// 100 dB (identical images), over the whole image.
pub fn psnr_db(a: &Gray, b: &Gray) -> f64 {
    psnr_db_over(a, b, &vec![true; a.pixels.len()])
}

/// [`psnr_db`] over the pixels where `mask` is true (the scanned field): the MSE is the mean
/// over those pixels only. No pixel scores 0 dB: nothing was imaged.
pub fn psnr_db_over(a: &Gray, b: &Gray, mask: &[bool]) -> f64 {
    let (sum, n) = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .zip(mask)
        .filter(|(_, inside)| **inside)
        .fold((0.0, 0usize), |(s, n), ((x, y), _)| {
            (s + (x - y).powi(2), n + 1)
        });
    if n == 0 {
        return 0.0;
    }
    let mse = sum / n as f64;
    (10.0 * (1.0 / mse.max(1e-10)).log10()).min(100.0)
}

/// The 11-tap Gaussian window of standard deviation 1.5 pixels, normalized.
fn window() -> [f64; 11] {
    let mut w = [0.0; 11];
    for (i, v) in w.iter_mut().enumerate() {
        let d = i as f64 - 5.0;
        *v = (-d * d / (2.0 * 1.5 * 1.5)).exp();
    }
    let s: f64 = w.iter().sum();
    w.map(|v| v / s)
}

/// The separable Gaussian mean of `f` over every full 11 x 11 window ("valid" region).
fn filter(f: &[f64], width: usize, height: usize) -> (Vec<f64>, usize, usize) {
    let w = window();
    let (ow, oh) = (width - 10, height - 10);
    let mut rows = vec![0.0; ow * height];
    for y in 0..height {
        for x in 0..ow {
            rows[y * ow + x] = (0..11).map(|k| w[k] * f[y * width + x + k]).sum();
        }
    }
    let mut out = vec![0.0; ow * oh];
    for y in 0..oh {
        for x in 0..ow {
            out[y * ow + x] = (0..11).map(|k| w[k] * rows[(y + k) * ow + x]).sum();
        }
    }
    (out, ow, oh)
}

/// Mean structural similarity (Wang, Bovik, Sheikh, Simoncelli, IEEE Trans. Image Processing
/// 13(4), 2004): over every 11 x 11 Gaussian window (sigma 1.5),
/// $\frac{(2\mu_a\mu_b + C_1)(2\sigma_{ab} + C_2)}{(\mu_a^2 + \mu_b^2 + C_1)(\sigma_a^2 + \sigma_b^2 + C_2)}$
/// with $C_1 = 0.01^2$, $C_2 = 0.03^2$ (peak 1), averaged. Images smaller than 11 pixels on
/// a side use one window over the whole image.
pub fn ssim(a: &Gray, b: &Gray) -> f64 {
    ssim_over(a, b, &vec![true; a.pixels.len()])
}

/// [`ssim`] averaged over the windows centred on a pixel where `mask` is true (the scanned
/// field); an image smaller than a window uses one window over the masked pixels. No pixel
/// scores 0: nothing was imaged.
pub fn ssim_over(a: &Gray, b: &Gray, mask: &[bool]) -> f64 {
    let (c1, c2) = (0.01_f64.powi(2), 0.03_f64.powi(2));
    let index = |ma: f64, mb: f64, va: f64, vb: f64, cov: f64| {
        (2.0 * ma * mb + c1) * (2.0 * cov + c2) / ((ma * ma + mb * mb + c1) * (va + vb + c2))
    };
    let (w, h) = (a.width, a.height);
    if w < 11 || h < 11 {
        let inside: Vec<(f64, f64)> = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .zip(mask)
            .filter(|(_, m)| **m)
            .map(|((x, y), _)| (*x, *y))
            .collect();
        if inside.is_empty() {
            return 0.0;
        }
        let n = inside.len() as f64;
        let ma = inside.iter().map(|p| p.0).sum::<f64>() / n;
        let mb = inside.iter().map(|p| p.1).sum::<f64>() / n;
        let (mut va, mut vb, mut cov) = (0.0, 0.0, 0.0);
        for (x, y) in &inside {
            va += (x - ma).powi(2) / n;
            vb += (y - mb).powi(2) / n;
            cov += (x - ma) * (y - mb) / n;
        }
        return index(ma, mb, va, vb, cov);
    }
    let prod = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
        a.pixels
            .iter()
            .zip(&b.pixels)
            .map(|(x, y)| f(*x, *y))
            .collect()
    };
    let (mu_a, ow, oh) = filter(&a.pixels, w, h);
    let (mu_b, _, _) = filter(&b.pixels, w, h);
    let (aa, _, _) = filter(&prod(&|x, _| x * x), w, h);
    let (bb, _, _) = filter(&prod(&|_, y| y * y), w, h);
    let (ab, _, _) = filter(&prod(&|x, y| x * y), w, h);
    let (mut total, mut windows) = (0.0, 0usize);
    for i in 0..ow * oh {
        // window i covers columns x..x+11 and rows y..y+11: its centre is (x + 5, y + 5)
        let (x, y) = (i % ow, i / ow);
        if !mask[(y + 5) * w + x + 5] {
            continue;
        }
        let (ma, mb) = (mu_a[i], mu_b[i]);
        total += index(ma, mb, aa[i] - ma * ma, bb[i] - mb * mb, ab[i] - ma * mb);
        windows += 1;
    }
    if windows == 0 {
        return 0.0;
    }
    total / windows as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: usize, shift: usize) -> Gray {
        let mut g = Gray::new(n, n);
        for y in 0..n {
            for x in 0..n {
                g.pixels[y * n + x] = (((x + shift) / 4 + y / 4) % 2) as f64;
            }
        }
        g
    }

    /// Over a mask, by hand: a 4 x 4 frame whose masked 2 x 2 centre differs by 0.1, 0.2,
    /// 0.0, 0.1 has MSE (0.01 + 0.04 + 0 + 0.01) / 4 = 0.015 and PSNR 10 log10(1/0.015) =
    /// 18.239 dB, whatever the unmasked pixels hold; over the whole frame the same errors with
    /// twelve exact pixels give 0.06 / 16 and 24.26 dB. SSIM over the mask is the one-window
    /// index of the four pairs (0.5, 0.6), (0.3, 0.5), (0.6, 0.6), (0.6, 0.7): means 0.5 and
    /// 0.6, variances 0.015 and 0.005, covariance 0.0075.
    #[test]
    fn scores_over_a_mask_are_the_hand_computed_ones() {
        let mut a = Gray::new(4, 4);
        let mut b = Gray::new(4, 4);
        let mut mask = vec![false; 16];
        let centre = [5, 6, 9, 10];
        for (k, (x, y)) in [(0.5, 0.6), (0.3, 0.5), (0.6, 0.6), (0.6, 0.7)]
            .into_iter()
            .enumerate()
        {
            a.pixels[centre[k]] = x;
            b.pixels[centre[k]] = y;
            mask[centre[k]] = true;
        }
        let expected = 10.0 * (1.0f64 / 0.015).log10();
        assert!((psnr_db_over(&a, &b, &mask) - expected).abs() < 1e-12);
        assert!((psnr_db(&a, &b) - 10.0 * (16.0f64 / 0.06).log10()).abs() < 1e-12);
        let (ma, mb) = (0.5, 0.6);
        let (va, vb, cov) = (0.015, 0.005, 0.0075);
        let (c1, c2) = (1e-4, 9e-4);
        let index =
            (2.0 * ma * mb + c1) * (2.0 * cov + c2) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
        assert!((ssim_over(&a, &b, &mask) - index).abs() < 1e-12);
        // the unmasked pixels do not count
        a.pixels[0] = 1.0;
        assert!((psnr_db_over(&a, &b, &mask) - expected).abs() < 1e-12);
        // nothing scanned scores the minimum
        assert_eq!(psnr_db_over(&a, &b, &[false; 16]), 0.0);
        assert_eq!(ssim_over(&a, &b, &[false; 16]), 0.0);
    }

    #[test]
    fn identical_images_score_the_maximum() {
        let a = checker(32, 0);
        assert_eq!(psnr_db(&a, &a), 100.0);
        assert!((ssim(&a, &a) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn psnr_of_a_uniform_offset_is_its_closed_form_and_ssim_falls_with_misregistration() {
        let a = checker(32, 0);
        let mut b = a.clone();
        for p in &mut b.pixels {
            *p += 0.1;
        }
        // MSE = 0.01: 20 dB
        assert!((psnr_db(&a, &b) - 20.0).abs() < 1e-9);
        let (s1, s2) = (ssim(&a, &checker(32, 1)), ssim(&a, &checker(32, 2)));
        assert!(1.0 > s1 && s1 > s2, "{s1} {s2}");
        // a half-period shift inverts the pattern: strongly negative correlation
        assert!(ssim(&a, &checker(32, 4)) < -0.5);
    }
}
