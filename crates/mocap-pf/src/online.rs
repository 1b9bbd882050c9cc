//! Online tracking from a live stereo pair: what a robot runs on its camera images.
//!
//! [`FrameStep`] is the per-frame work after the image pipeline: the blob stage on the
//! two skin masks (with the filter's last estimate fed back as the parts' expected
//! positions, extrapolated at constant velocity, if enabled), then one filter step
//! with the edge cue on both gradient maps, the region cue if the filter uses it, and
//! the triangulated blobs. The evaluation ([`crate::eval::track_prepared`]) and
//! [`OnlineTracker`] share it.
//!
//! [`OnlineTracker`] adds the image pipeline ([`crate::image::Pipeline`], both views in
//! parallel): give it the left and right images of each frame, get the estimate.

use crate::blobs::{StereoBlobParams, StereoBlobTracker};
use crate::cues::MapRef;
use crate::error::Result;
use crate::filter::{Estimate, FilterParams, Observation, ParticleFilter, ViewObservation};
use crate::image::{FloatImage, GrayImage, Pipeline, PipelineParams, RgbImage};
use crate::model::{CameraView, ModelWorkspace, UpperBody};
use nalgebra::Point3;
use oac_core::StereoRig;
use std::time::Instant;

/// What one [`FrameStep::step`] produced.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameOutput {
    /// The filter's estimate.
    pub estimate: Estimate,
    /// The blob stage's triangulated left hand, right hand and head (`None`: not
    /// observed this frame).
    pub blobs: [Option<Point3<f64>>; 3],
    /// Left hand, right hand and head of the estimate ([`UpperBody::entities`],
    /// [`crate::model::ENTITY_POINTS`]).
    pub entities: [Point3<f64>; 3],
    /// Wall time of the blob stage (s).
    pub blobs_s: f64,
    /// Wall time of the filter step (s).
    pub filter_s: f64,
}

/// The blob stage and the filter, frame by frame (module docs).
#[derive(Debug, Clone)]
pub struct FrameStep {
    filter: ParticleFilter,
    blobs: StereoBlobTracker,
    feedback: bool,
    last: [Option<[Point3<f64>; 3]>; 2],
    fg: [Vec<f32>; 2],
    ws: ModelWorkspace,
}

impl FrameStep {
    /// A filter for `body` with `params`, spread over its prior (no initial pose), and
    /// the blob stage for `rig`; `feedback` feeds the estimate back to the blob stage.
    ///
    /// # Errors
    /// Invalid filter or blob settings.
    pub fn new(
        body: UpperBody,
        rig: StereoRig,
        params: FilterParams,
        blobs: StereoBlobParams,
        feedback: bool,
        seed: u64,
    ) -> Result<Self> {
        let ws = body.new_workspace();
        let mut filter = ParticleFilter::new(body, params, seed)?;
        filter.initialise();
        Ok(Self {
            filter,
            blobs: StereoBlobTracker::new(rig, blobs)?,
            feedback,
            last: [None, None],
            fg: Default::default(),
            ws,
        })
    }

    /// The filter.
    pub fn filter(&self) -> &ParticleFilter {
        &self.filter
    }

    /// The blob stage (its tracks, stereo pairs and the parts' identities), e.g. to
    /// inspect why a part is not observed.
    pub fn blobs(&self) -> &StereoBlobTracker {
        &self.blobs
    }

    /// One frame from the image pipeline's outputs of both views (`size`: the images'
    /// width and height).
    ///
    /// # Errors
    /// Maps of the wrong size; blob-stage and filter errors.
    pub fn step(
        &mut self,
        views: &[CameraView; 2],
        gradient: [&FloatImage; 2],
        foreground: [&GrayImage; 2],
        skin: [&GrayImage; 2],
        size: (usize, usize),
    ) -> Result<FrameOutput> {
        let (w, h) = size;
        let region = self.filter.params().cue_set.region;
        if region {
            for (out, mask) in self.fg.iter_mut().zip(foreground) {
                out.clear();
                out.extend(mask.as_slice().iter().map(|&v| f32::from(v) / 255.0));
            }
        }
        let mut v = Vec::with_capacity(2);
        for (i, view) in views.iter().enumerate() {
            v.push(ViewObservation {
                view,
                gradient: MapRef::new(gradient[i].as_slice(), w, h)?,
                foreground: if region {
                    Some(MapRef::new(&self.fg[i], w, h)?)
                } else {
                    None
                },
            });
        }
        let t = Instant::now();
        if self.feedback {
            let expected = match self.last {
                [Some(now), Some(before)] => [0, 1, 2].map(|i| Some(now[i] + (now[i] - before[i]))),
                [Some(now), None] => now.map(Some),
                _ => [None; 3],
            };
            self.blobs.set_expected(expected)?;
        }
        let c = self.blobs.update_with_foreground(
            skin[0].as_slice(),
            skin[1].as_slice(),
            Some(foreground[0].as_slice()),
            w,
            h,
        )?;
        let blobs_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let estimate = self.filter.step(&Observation {
            views: &v,
            entities: c,
        })?;
        let filter_s = t.elapsed().as_secs_f64();
        self.filter.body().pose(&estimate.mean, &mut self.ws)?;
        let entities = self.filter.body().entities(&self.ws)?;
        self.last = [Some(entities), self.last[0]];
        Ok(FrameOutput {
            estimate,
            blobs: c,
            entities,
            blobs_s,
            filter_s,
        })
    }
}

/// The whole tracker on live images (module docs).
#[derive(Debug, Clone)]
pub struct OnlineTracker {
    views: [CameraView; 2],
    pipes: [Pipeline; 2],
    step: FrameStep,
    size: (usize, usize),
}

impl OnlineTracker {
    /// A tracker for `body` seen by `rig` (see [`FrameStep::new`]).
    ///
    /// # Errors
    /// Invalid settings or cameras.
    pub fn new(
        body: UpperBody,
        rig: StereoRig,
        params: FilterParams,
        blobs: StereoBlobParams,
        feedback: bool,
        seed: u64,
    ) -> Result<Self> {
        let views = [
            CameraView::new(rig.left(), 0.1)?,
            CameraView::new(rig.right(), 0.1)?,
        ];
        let size = (rig.left().width() as usize, rig.left().height() as usize);
        Ok(Self {
            views,
            pipes: [
                Pipeline::new(PipelineParams::default())?,
                Pipeline::new(PipelineParams::default())?,
            ],
            step: FrameStep::new(body, rig, params, blobs, feedback, seed)?,
            size,
        })
    }

    /// The filter.
    pub fn filter(&self) -> &ParticleFilter {
        self.step.filter()
    }

    /// The blob stage ([`FrameStep::blobs`]).
    pub fn blobs(&self) -> &StereoBlobTracker {
        self.step.blobs()
    }

    /// Tracks one frame given the left and right images.
    ///
    /// # Errors
    /// Images of another size than the cameras'; pipeline, blob and filter errors.
    pub fn track(&mut self, left: &RgbImage, right: &RgbImage) -> Result<FrameOutput> {
        let [pl, pr] = &mut self.pipes;
        let (a, b) = rayon::join(|| pl.process(left), || pr.process(right));
        a?;
        b?;
        let [pl, pr] = &self.pipes;
        self.step.step(
            &self.views,
            [pl.gradient_map(), pr.gradient_map()],
            [pl.foreground(), pr.foreground()],
            [pl.skin(), pr.skin()],
            self.size,
        )
    }
}
