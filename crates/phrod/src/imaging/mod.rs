//! The image a scan makes (docs/imaging.md): a detector samples a target where the tip
//! really is, at a pixel clock, over a frame; the frame is rebuilt on a grid twice, placing
//! each sample where the scanner is believed to be: on the commanded path (the "ideal"
//! reconstruction: the command mapped by one complex gain, the scale and rotation a perfect,
//! symmetric scanner would need), and on the path measured in a calibration frame (a look-up
//! table from time in the frame to position). Both are scored against the target.
//!
//! Optics are a fixed scale: a tip displacement p (m) lands at `magnification * p` in the
//! object plane, where the target fills the square field of view centered on the rest
//! position.

mod gray;
mod lissajous;
mod metrics;
mod target;

pub use gray::{Gray, ImageError, MAX_PIXELS};
pub use lissajous::{lissajous_fill_factor, lissajous_for_fill, LissajousPair};
pub use metrics::{psnr_db, psnr_db_over, ssim, ssim_over};
pub use target::Target;

use serde::Serialize;

/// What to image and how (`[imaging]`).
#[derive(Debug, Clone, PartialEq)]
pub struct ImagingSettings {
    /// The object.
    pub target: Target,
    /// Side of the square reconstruction grid, pixels.
    pub pixels: usize,
    /// Side of the square object-plane field the target covers, m (None: 1.05 times the
    /// largest extent of the calibration frame's path, both ways).
    pub field_of_view_m: Option<f64>,
    /// Object-plane displacement per tip displacement, 1.
    pub magnification: f64,
    /// Detector samples per second (None: one per time step).
    pub pixel_clock_hz: Option<f64>,
    /// Frame time, s.
    pub frame_s: f64,
    /// Start of the imaged frame, s (None: the run's last frame).
    pub frame_start_s: Option<f64>,
    /// Start of the calibration frame, s (None: the frame before the imaged one).
    pub calibration_start_s: Option<f64>,
}

/// The two frames of a run, resolved against its duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Windows {
    /// Start of the imaged frame, s.
    pub frame_start_s: f64,
    /// Start of the calibration frame, s.
    pub calibration_start_s: f64,
    /// Frame time, s.
    pub frame_s: f64,
    /// Detector sample rate, Hz.
    pub pixel_clock_hz: f64,
}

/// A setting that the run cannot honour.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("scenario field `imaging.{field}` {reason}, got {value}")]
pub struct WindowError {
    /// The field (after `imaging.`).
    pub field: &'static str,
    /// The value.
    pub value: String,
    /// What is expected.
    pub reason: String,
}

/// Most detector samples per frame (memory: 48 bytes each).
pub const MAX_SAMPLES: f64 = 2e7;

impl ImagingSettings {
    /// The frames of a run of `duration` (s) at step `dt` (s): both inside the run and at
    /// least two steps long, the clock at most 10^9 Hz and at most 2e7 samples per frame.
    pub fn windows(&self, duration: f64, dt: f64) -> Result<Windows, WindowError> {
        let err = |field, value: f64, reason: String| WindowError {
            field,
            value: value.to_string(),
            reason,
        };
        let frame = self.frame_s;
        if !(frame.is_finite() && frame >= 2.0 * dt && frame <= duration * (1.0 + 1e-12)) {
            return Err(err(
                "frame_s",
                frame,
                format!(
                    "must be at least two time steps ({} s) and at most time.duration_s ({duration} s)",
                    crate::message::significant(2.0 * dt, 5)
                ),
            ));
        }
        let start = self.frame_start_s.unwrap_or((duration - frame).max(0.0));
        if !(start.is_finite() && start >= 0.0 && start + frame <= duration * (1.0 + 1e-9)) {
            return Err(err(
                "frame_start_s",
                start,
                format!(
                    "must lie in [0, time.duration_s - frame_s] = [0, {}]",
                    duration - frame
                ),
            ));
        }
        let calibration = match self.calibration_start_s {
            Some(c) => c,
            None if start >= frame * (1.0 - 1e-9) => (start - frame).max(0.0),
            None => {
                return Err(err(
                    "calibration_start_s",
                    start - frame,
                    "(the frame before the imaged one, by default) must be >= 0: give it, or run longer".into(),
                ))
            }
        };
        if !(calibration.is_finite()
            && calibration >= 0.0
            && calibration + frame <= duration * (1.0 + 1e-9))
        {
            return Err(err(
                "calibration_start_s",
                calibration,
                format!(
                    "must lie in [0, time.duration_s - frame_s] = [0, {}]",
                    duration - frame
                ),
            ));
        }
        let clock = self.pixel_clock_hz.unwrap_or(1.0 / dt);
        if !(clock.is_finite() && clock > 0.0 && clock <= 1e9) {
            return Err(err("pixel_clock_hz", clock, "must lie in (0, 1e9]".into()));
        }
        if frame * clock > MAX_SAMPLES {
            return Err(err(
                "pixel_clock_hz",
                clock,
                format!(
                    "gives {:.3e} samples per frame, more than 2e7: lower it or shorten frame_s",
                    frame * clock
                ),
            ));
        }
        Ok(Windows {
            frame_start_s: start,
            calibration_start_s: calibration,
            frame_s: frame,
            pixel_clock_hz: clock,
        })
    }
}

/// The tip's path and the command over a stretch of the run, at every step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    /// Times, s, increasing.
    pub t: Vec<f64>,
    /// Tip displacement from rest (x, y), m.
    pub tip: Vec<[f64; 2]>,
    /// The command (voltages, V, or the reference, m) per axis.
    pub command: Vec<[f64; 2]>,
}

impl Track {
    /// Linear interpolation of (tip, command) at time t (clamped to the track's ends).
    fn at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let n = self.t.len();
        if n < 2 {
            return (self.tip[0], self.command[0]);
        }
        let i = self.t.partition_point(|&s| s <= t).clamp(1, n - 1);
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let lerp = |a: [f64; 2], b: [f64; 2]| [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])];
        (
            lerp(self.tip[i - 1], self.tip[i]),
            lerp(self.command[i - 1], self.command[i]),
        )
    }
}

/// Collects the two frames' tracks during a run.
#[derive(Debug, Clone)]
pub struct Acquisition {
    windows: Windows,
    dt: f64,
    /// The calibration frame.
    pub calibration: Track,
    /// The imaged frame.
    pub frame: Track,
}

impl Acquisition {
    /// An empty acquisition of `windows` in a run of step `dt`.
    pub fn new(windows: Windows, dt: f64) -> Self {
        Acquisition {
            windows,
            dt,
            calibration: Track::default(),
            frame: Track::default(),
        }
    }
    /// Whether the frame starting at `start` keeps the step at time `t` (within a step of it).
    fn covers(&self, start: f64, t: f64) -> bool {
        t >= start - 1.01 * self.dt && t <= start + self.windows.frame_s + 1.01 * self.dt
    }
    /// Whether a step at time `t` is kept: the run asks before it reconstructs the tip.
    pub fn wants(&self, t: f64) -> bool {
        self.covers(self.windows.calibration_start_s, t)
            || self.covers(self.windows.frame_start_s, t)
    }
    /// The step at time `t`: kept by each frame it lies within a step of.
    pub fn add(&mut self, t: f64, tip: [f64; 2], command: [f64; 2]) {
        let (cal, frame) = (
            self.covers(self.windows.calibration_start_s, t),
            self.covers(self.windows.frame_start_s, t),
        );
        for (keep, track) in [(cal, &mut self.calibration), (frame, &mut self.frame)] {
            if keep {
                track.t.push(t);
                track.tip.push(tip);
                track.command.push(command);
            }
        }
    }
    /// True once both frames hold at least two steps.
    pub fn complete(&self) -> bool {
        self.calibration.t.len() >= 2 && self.frame.t.len() >= 2
    }
}

/// The scores of one reconstruction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reconstruction {
    /// RMS distance between where the samples were placed and where they were taken, pixels.
    pub rms_position_error_px: f64,
    /// Largest such distance, pixels.
    pub max_position_error_px: f64,
    /// PSNR against the target over the scanned field (the padding outside it excluded), dB;
    /// 0 when no pixel was scanned.
    pub psnr_db: f64,
    /// Mean SSIM against the target over the windows centred in the scanned field; 0 when no
    /// pixel was scanned.
    pub ssim: f64,
}

/// What `summary.json` reports of the imaging.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImagingSummary {
    /// The target ("chart" or the file).
    pub target: String,
    /// Frame time, s.
    pub frame_s: f64,
    /// Start of the imaged frame, s.
    pub frame_start_s: f64,
    /// Start of the calibration frame, s.
    pub calibration_start_s: f64,
    /// Detector samples in the frame.
    pub samples: usize,
    /// Detector sample rate, Hz.
    pub pixel_clock_hz: f64,
    /// Grid side, pixels.
    pub pixels: usize,
    /// Side of the object-plane field, m.
    pub field_of_view_m: f64,
    /// Side of one pixel in the object plane, m.
    pub pixel_size_m: f64,
    /// Share of the scanned field's pixels (the pixels the path visits and the holes between
    /// its lines) that the tip really visits in the frame.
    pub fill_factor: f64,
    /// Share of the grid that the scanned field covers.
    pub field_share: f64,
    /// The complex gain of the ideal reconstruction: magnitude (m in the object plane per
    /// unit of command) and angle (rad).
    pub ideal_gain: [f64; 2],
    /// Samples placed on the commanded path.
    pub ideal: Reconstruction,
    /// Samples placed on the calibration frame's path.
    pub calibrated: Reconstruction,
}

/// Fewest pixels of a scanned field whose image scores mean something (an 8 x 8 patch).
pub const MIN_FIELD_PIXELS: usize = 64;

impl ImagingSummary {
    /// The pixels of the scanned field.
    pub fn field_pixels(&self) -> usize {
        (self.field_share * (self.pixels * self.pixels) as f64).round() as usize
    }

    /// A warning when the scanned field is too small for its scores to mean anything.
    pub fn warning(&self) -> Option<String> {
        let n = self.field_pixels();
        (n < MIN_FIELD_PIXELS).then(|| {
            format!(
                "the scanned field covers {n} of the grid's {} pixels (fewer than {MIN_FIELD_PIXELS}): its image and scores say little; drive the tip further or set a smaller imaging.field_of_view_m",
                self.pixels * self.pixels
            )
        })
    }
}

/// The pictures of an imaged frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameImages {
    /// The target on the grid.
    pub target: Gray,
    /// Rebuilt on the commanded path.
    pub ideal: Gray,
    /// Rebuilt on the calibrated path.
    pub calibrated: Gray,
    /// |ideal - target|.
    pub ideal_error: Gray,
    /// |calibrated - target|.
    pub calibrated_error: Gray,
}

/// Where samples land on the grid: the grid's side in pixels and the field's side in m.
#[derive(Debug, Clone, Copy)]
struct Grid {
    pixels: usize,
    fov: f64,
}

impl Grid {
    /// The pixel (column, row from the top) of object-plane point p, if inside the field.
    fn pixel(&self, p: [f64; 2]) -> Option<usize> {
        let n = self.pixels as f64;
        let cx = ((p[0] / self.fov + 0.5) * n).floor();
        let cy = ((0.5 - p[1] / self.fov) * n).floor();
        (cx >= 0.0 && cy >= 0.0 && cx < n && cy < n)
            .then(|| cy as usize * self.pixels + cx as usize)
    }

    /// The target averaged over each pixel (4 x 4 points per pixel: what a detector that
    /// samples densely inside a pixel averages to).
    fn target(&self, target: &Target) -> Gray {
        const SUB: usize = 4;
        let mut g = Gray::new(self.pixels, self.pixels);
        let n = self.pixels as f64;
        for r in 0..self.pixels {
            for c in 0..self.pixels {
                let mut sum = 0.0;
                for i in 0..SUB {
                    for j in 0..SUB {
                        let x = c as f64 + (i as f64 + 0.5) / SUB as f64;
                        let y = r as f64 + (j as f64 + 0.5) / SUB as f64;
                        sum += target.value(2.0 * x / n - 1.0, 1.0 - 2.0 * y / n);
                    }
                }
                g.pixels[r * self.pixels + c] = sum / (SUB * SUB) as f64;
            }
        }
        g
    }

    /// The mean of the samples that land in each pixel; pixels that none reaches take the
    /// value of the nearest one that some reach (breadth-first over the 4-neighbours).
    fn rebuild(&self, places: &[[f64; 2]], values: &[f64]) -> Gray {
        let n = self.pixels;
        let mut sum = vec![0.0; n * n];
        let mut hits = vec![0usize; n * n];
        for (p, v) in places.iter().zip(values) {
            if let Some(i) = self.pixel(*p) {
                sum[i] += v;
                hits[i] += 1;
            }
        }
        let mut g = Gray::new(n, n);
        let mut queue = std::collections::VecDeque::new();
        let mut done = vec![false; n * n];
        for i in 0..n * n {
            if hits[i] > 0 {
                g.pixels[i] = sum[i] / hits[i] as f64;
                done[i] = true;
                queue.push_back(i);
            }
        }
        while let Some(i) = queue.pop_front() {
            let (r, c) = (i / n, i % n);
            let mut visit = |j: usize| {
                if !done[j] {
                    done[j] = true;
                    g.pixels[j] = g.pixels[i];
                    queue.push_back(j);
                }
            };
            if r > 0 {
                visit(i - n);
            }
            if r + 1 < n {
                visit(i + n);
            }
            if c > 0 {
                visit(i - 1);
            }
            if c + 1 < n {
                visit(i + 1);
            }
        }
        g
    }
}

/// The scanned field: the pixels that the path visits, and those that lie between visited
/// pixels both along their row and along their column (the holes between the lines of a
/// spiral or a Lissajous figure).
fn scanned_field(visited: &[bool], n: usize) -> Vec<bool> {
    let span = |line: &dyn Fn(usize) -> usize| -> Option<(usize, usize)> {
        let first = (0..n).find(|&i| visited[line(i)])?;
        let last = (0..n).rev().find(|&i| visited[line(i)])?;
        Some((first, last))
    };
    let rows: Vec<Option<(usize, usize)>> = (0..n).map(|r| span(&|c| r * n + c)).collect();
    let cols: Vec<Option<(usize, usize)>> = (0..n).map(|c| span(&|r| r * n + c)).collect();
    (0..n * n)
        .map(|i| {
            let (r, c) = (i / n, i % n);
            visited[i]
                || matches!((rows[r], cols[c]), (Some((a, b)), Some((u, v))) if a <= c && c <= b && u <= r && r <= v)
        })
        .collect()
}

/// `image` with the pixels outside `field` set to 0.
fn masked(image: &Gray, field: &[bool]) -> Gray {
    Gray {
        width: image.width,
        height: image.height,
        pixels: image
            .pixels
            .iter()
            .zip(field)
            .map(|(v, inside)| if *inside { *v } else { 0.0 })
            .collect(),
    }
}

fn error_map(a: &Gray, b: &Gray) -> Gray {
    Gray {
        width: a.width,
        height: a.height,
        pixels: a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(x, y)| (x - y).abs())
            .collect(),
    }
}

/// Distances between placements and true positions, in pixels: (RMS, largest).
fn position_errors(placed: &[[f64; 2]], truth: &[[f64; 2]], pixel: f64) -> (f64, f64) {
    let d: Vec<f64> = placed
        .iter()
        .zip(truth)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) / pixel)
        .collect();
    let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len().max(1) as f64).sqrt();
    (rms, d.iter().fold(0.0, |m: f64, v| m.max(*v)))
}

impl ImagingSettings {
    /// Image the frame of `acq` (its calibration frame first): sample the target where the
    /// tip is, rebuild twice, score both.
    pub fn image(&self, acq: &Acquisition) -> (ImagingSummary, FrameImages) {
        let w = acq.windows;
        let m = self.magnification;
        // (a frame of a whole number of samples is not cut by the rounding of the product)
        let count = ((w.frame_s * w.pixel_clock_hz * (1.0 + 1e-12)).floor() as usize).max(1);
        let offsets: Vec<f64> = (0..count).map(|i| i as f64 / w.pixel_clock_hz).collect();
        let sample = |track: &Track, start: f64| -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
            offsets
                .iter()
                .map(|dt| {
                    let (p, c) = track.at(start + dt);
                    ([m * p[0], m * p[1]], c)
                })
                .unzip()
        };
        let (cal_path, cal_cmd) = sample(&acq.calibration, w.calibration_start_s);
        let (path, cmd) = sample(&acq.frame, w.frame_start_s);
        let fov = self.field_of_view_m.unwrap_or_else(|| {
            let extent = cal_path
                .iter()
                .fold(0.0_f64, |e, p| e.max(p[0].abs()).max(p[1].abs()));
            if extent > 0.0 {
                2.1 * extent
            } else {
                1e-6
            }
        });
        let grid = Grid {
            pixels: self.pixels,
            fov,
        };
        let pixel = fov / self.pixels as f64;
        // the detector: the target where the tip is
        let values: Vec<f64> = path
            .iter()
            .map(|p| self.target.value(2.0 * p[0] / fov, 2.0 * p[1] / fov))
            .collect();
        // the ideal placement: z = a c with the complex gain a fitted on the calibration frame
        let (mut num_re, mut num_im, mut den) = (0.0, 0.0, 0.0);
        for (p, c) in cal_path.iter().zip(&cal_cmd) {
            num_re += p[0] * c[0] + p[1] * c[1];
            num_im += p[1] * c[0] - p[0] * c[1];
            den += c[0] * c[0] + c[1] * c[1];
        }
        let (a_re, a_im) = if den > 0.0 {
            (num_re / den, num_im / den)
        } else {
            (0.0, 0.0)
        };
        let ideal_places: Vec<[f64; 2]> = cmd
            .iter()
            .map(|c| [a_re * c[0] - a_im * c[1], a_im * c[0] + a_re * c[1]])
            .collect();
        let mut visited = vec![false; self.pixels * self.pixels];
        for p in &path {
            if let Some(i) = grid.pixel(*p) {
                visited[i] = true;
            }
        }
        let field = scanned_field(&visited, self.pixels);
        let field_pixels = field.iter().filter(|v| **v).count();
        let fill_factor =
            visited.iter().filter(|v| **v).count() as f64 / field_pixels.max(1) as f64;
        // images and scores over the scanned field (black outside it)
        let target = masked(&grid.target(&self.target), &field);
        let score = |places: &[[f64; 2]]| {
            let image = masked(&grid.rebuild(places, &values), &field);
            let (rms, max) = position_errors(places, &path, pixel);
            let r = Reconstruction {
                rms_position_error_px: rms,
                max_position_error_px: max,
                psnr_db: psnr_db_over(&image, &target, &field),
                ssim: ssim_over(&image, &target, &field),
            };
            (r, image)
        };
        let (ideal, ideal_image) = score(&ideal_places);
        let (calibrated, calibrated_image) = score(&cal_path);
        let summary = ImagingSummary {
            target: self.target.name(),
            frame_s: w.frame_s,
            frame_start_s: w.frame_start_s,
            calibration_start_s: w.calibration_start_s,
            samples: count,
            pixel_clock_hz: w.pixel_clock_hz,
            pixels: self.pixels,
            field_of_view_m: fov,
            pixel_size_m: pixel,
            fill_factor,
            field_share: field_pixels as f64 / field.len() as f64,
            ideal_gain: [a_re.hypot(a_im), a_im.atan2(a_re)],
            ideal,
            calibrated,
        };
        let images = FrameImages {
            ideal_error: error_map(&ideal_image, &target),
            calibrated_error: error_map(&calibrated_image, &target),
            target,
            ideal: ideal_image,
            calibrated: calibrated_image,
        };
        (summary, images)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A raster over the field at `rows` lines, `per_row` samples each, taking `frame` s.
    fn raster(fov: f64, rows: usize, per_row: usize, shift: [f64; 2]) -> Track {
        let mut t = Track::default();
        let n = rows * per_row;
        for i in 0..n {
            let (r, c) = (i / per_row, i % per_row);
            let x = -0.5 * fov + (c as f64 + 0.5) * fov / per_row as f64;
            let y = 0.5 * fov - (r as f64 + 0.5) * fov / rows as f64;
            t.t.push(i as f64 * 1e-3);
            t.tip.push([x + shift[0], y + shift[1]]);
            // the command is the path without the shift: the ideal placement is off by it
            t.command.push([x, y]);
        }
        t
    }

    /// A pseudo-random picture of `n` x `n` pixels: on an `n` x `n` grid each of its pixels
    /// is one of the grid's, so a sample at a pixel's center is that pixel's mean.
    fn picture(n: usize) -> Target {
        let mut g = Gray::new(n, n);
        let mut seed: u64 = 12345;
        for p in &mut g.pixels {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *p = (seed >> 11) as f64 / (1u64 << 53) as f64;
        }
        Target::Image {
            name: "random".into(),
            image: g,
        }
    }

    fn settings(pixels: usize, fov: f64, frame: f64) -> ImagingSettings {
        ImagingSettings {
            target: picture(pixels),
            pixels,
            field_of_view_m: Some(fov),
            magnification: 1.0,
            pixel_clock_hz: Some(1e3),
            frame_s: frame,
            frame_start_s: Some(0.0),
            calibration_start_s: Some(0.0),
        }
    }

    /// A raster over the `n` x `n` pixel centers of a 1 mm field (one sample each, 1 ms
    /// apart) that runs `shift` pixels to the right of its command, imaged on itself.
    fn imaged_raster(n: usize, shift: f64) -> (ImagingSummary, FrameImages) {
        let fov = 1e-3;
        let track = raster(fov, n, n, [shift * fov / n as f64, 0.0]);
        let s = settings(n, fov, (n * n) as f64 * 1e-3);
        let acq = Acquisition {
            windows: s.windows(2.0, 1e-3).unwrap(),
            dt: 1e-3,
            calibration: track.clone(),
            frame: track,
        };
        s.image(&acq)
    }

    /// A raster that visits every pixel center once, taken where it was commanded: both
    /// reconstructions are the target (PSNR capped, SSIM 1) and the error maps are zero.
    #[test]
    fn a_perfect_raster_rebuilds_the_target_exactly() {
        let n = 32;
        let (sum, img) = imaged_raster(n, 0.0);
        assert_eq!(sum.samples, n * n);
        assert_eq!(sum.fill_factor, 1.0);
        assert!((sum.ideal_gain[0] - 1.0).abs() < 1e-12 && sum.ideal_gain[1].abs() < 1e-12);
        for r in [sum.ideal, sum.calibrated] {
            assert_eq!(r.psnr_db, 100.0);
            assert!((r.ssim - 1.0).abs() < 1e-12);
            assert!(r.rms_position_error_px < 1e-9);
        }
        // (the detector and the grid compute the same point by different round-off)
        assert!(img.ideal_error.pixels.iter().all(|v| *v < 1e-12));
    }

    /// The tip runs one pixel to the right of where it is commanded: the ideal reconstruction
    /// (on the command; the fitted gain cannot shift) is the target moved one pixel left, so
    /// its error map is |T(c + 1) - T(c)| away from the right edge, exactly; the calibrated one
    /// (on the measured path) is the target again (the first column, which the tip never
    /// visits, is outside the scanned field).
    #[test]
    fn a_known_offset_gives_the_expected_error_map() {
        let n = 32;
        let (sum, img) = imaged_raster(n, 1.0);
        let t = &img.target;
        // (column 0 is never visited: outside the scanned field, black in both)
        for r in 0..n {
            for c in 1..n - 1 {
                let expected = (t.at(c + 1, r) - t.at(c, r)).abs();
                let got = img.ideal_error.at(c, r);
                assert!(
                    (got - expected).abs() < 1e-12,
                    "({c}, {r}): {got} vs {expected}"
                );
            }
        }
        for r in 0..n {
            for c in 1..n {
                assert!(img.calibrated_error.at(c, r) < 1e-12);
            }
        }
        assert!(sum.calibrated.psnr_db > sum.ideal.psnr_db + 5.0);
        assert!(sum.ideal.psnr_db < 30.0);
        assert!(
            (sum.ideal.rms_position_error_px - 1.0).abs() < 0.02,
            "{}",
            sum.ideal.rms_position_error_px
        );
    }

    #[test]
    fn windows_outside_the_run_name_the_field() {
        let s = settings(16, 1e-3, 0.1);
        let e = s.windows(0.05, 1e-4).unwrap_err();
        assert_eq!(e.field, "frame_s");
        let mut late = s.clone();
        late.frame_start_s = Some(0.95);
        assert_eq!(late.windows(1.0, 1e-4).unwrap_err().field, "frame_start_s");
        let mut first = s.clone();
        first.frame_start_s = None;
        first.calibration_start_s = None;
        assert_eq!(
            first.windows(0.1, 1e-4).unwrap_err().field,
            "calibration_start_s"
        );
        let w = first.windows(0.2, 1e-4).unwrap();
        assert!((w.frame_start_s - 0.1).abs() < 1e-12 && w.calibration_start_s.abs() < 1e-12);
        assert!((w.pixel_clock_hz - 1e3).abs() < 1e-9);
    }
}
