//! What receives a run's results as they are computed: samples, snapshots, progress, images
//! and warnings; a pair of observers is an observer (both are told, either may stop the run).

use crate::rod::Shape;
use crate::simulation::Sample;
use std::ops::ControlFlow;

/// Receives the results of a run as they are computed.
pub trait Observer {
    /// A trajectory sample. Return `Break` to stop the run.
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()>;
    /// A centerline snapshot.
    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()>;
    /// Progress: steps done of total, at simulated time `time` (s).
    fn on_progress(&mut self, _done: usize, _total: usize, _time: f64) {}
    /// Asked before every step: `false` ends the run with status `interrupted` (a user's stop
    /// request, such as Ctrl-C).
    fn keep_going(&self) -> bool {
        true
    }
    /// The pictures of the imaged frame (`[imaging]`), at the end of the run.
    fn on_images(&mut self, _images: &crate::imaging::FrameImages) {}
    /// A sentence on what makes the result unreliable, as soon as it is known (the time-step
    /// check's before the first step); the summary's `warnings` list them all.
    fn on_warning(&mut self, _warning: &str) {}
}

/// Both observers, in order: each is told everything; the run stops when either asks.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()> {
        let a = self.0.on_sample(sample);
        let b = self.1.on_sample(sample);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        let a = self.0.on_shape(time, shape);
        let b = self.1.on_shape(time, shape);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
    fn on_progress(&mut self, done: usize, total: usize, time: f64) {
        self.0.on_progress(done, total, time);
        self.1.on_progress(done, total, time);
    }
    fn keep_going(&self) -> bool {
        self.0.keep_going() && self.1.keep_going()
    }
    fn on_images(&mut self, images: &crate::imaging::FrameImages) {
        self.0.on_images(images);
        self.1.on_images(images);
    }
    fn on_warning(&mut self, warning: &str) {
        self.0.on_warning(warning);
        self.1.on_warning(warning);
    }
}

/// An observer borrowed: the caller keeps it for after the run.
impl<T: Observer + ?Sized> Observer for &mut T {
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()> {
        (**self).on_sample(sample)
    }
    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        (**self).on_shape(time, shape)
    }
    fn on_progress(&mut self, done: usize, total: usize, time: f64) {
        (**self).on_progress(done, total, time)
    }
    fn keep_going(&self) -> bool {
        (**self).keep_going()
    }
    fn on_images(&mut self, images: &crate::imaging::FrameImages) {
        (**self).on_images(images)
    }
    fn on_warning(&mut self, warning: &str) {
        (**self).on_warning(warning)
    }
}

/// An observer that keeps every sample in memory (snapshots are dropped).
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The samples, in time order.
    pub samples: Vec<Sample>,
}

impl Observer for Recorder {
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()> {
        self.samples.push(sample.clone());
        ControlFlow::Continue(())
    }
    fn on_shape(&mut self, _time: f64, _shape: &Shape) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}
