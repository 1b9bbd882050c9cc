//! Criterion benches of the per-image pipeline of §IV (Fig. 3) on one 320×240 frame:
//! `mocap-pf/pipeline/<stage>/320x240` for each stage (smoothing, hsv, segmentation,
//! gradient, gradient_map) and `mocap-pf/pipeline/all/320x240` for `Pipeline::process`
//! (all stages, buffers reused). The paper runs the pipeline twice per stereo pair.
//! `mocap-pf/blobs/silhouette_disparity/r10_s3`: the disparity of a hand-sized blob pair
//! (discs of radius 10 px, 12.4 px apart) searched within 3 px, as the blob stage does
//! for each measured pair.
//!
//! The frame is deterministic: a gray background with seeded uniform noise (±12 per
//! channel, `ChaCha8Rng` seed 8), a blue shirt rectangle and three skin-coloured discs
//! (head and hands).

use criterion::{criterion_group, criterion_main, Criterion};
use mocap_pf::blobs::{silhouette_disparity, BlobExtractor, BlobParams};
use mocap_pf::image::{
    binary_gradient, gaussian_3x3, rgb_to_hsv, segment_skin_and_foreground, FloatImage,
    GradientMapFilter, GrayImage, HsvImage, Pipeline, PipelineParams, RgbImage,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const W: usize = 320;
const H: usize = 240;

fn frame(seed: u64) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let discs = [
        (160.0, 50.0, 18.0),
        (70.0, 150.0, 10.0),
        (250.0, 150.0, 10.0),
    ];
    RgbImage::from_fn(W, H, |x, y| {
        let (xf, yf) = (x as f64, y as f64);
        let base: [u8; 3] = if discs
            .iter()
            .any(|&(cx, cy, r)| (xf - cx).powi(2) + (yf - cy).powi(2) <= r * r)
        {
            [224, 172, 140]
        } else if (110..210).contains(&x) && (75..230).contains(&y) {
            [40, 60, 200]
        } else {
            [128, 128, 128]
        };
        base.map(|c| (i32::from(c) + rng.random_range(-12..=12)).clamp(0, 255) as u8)
    })
    .expect("320x240 is a valid size")
}

fn bench(c: &mut Criterion) {
    let rgb = frame(8);
    let params = PipelineParams::default();
    let mut group = c.benchmark_group("mocap-pf/pipeline");

    let mut smoothed = RgbImage::default();
    group.bench_function("smoothing/320x240", |b| {
        b.iter(|| gaussian_3x3(black_box(&rgb), &mut smoothed).expect("valid image"))
    });

    let mut hsv = HsvImage::default();
    group.bench_function("hsv/320x240", |b| {
        b.iter(|| rgb_to_hsv(black_box(&smoothed), &mut hsv).expect("valid image"))
    });

    let mut skin = GrayImage::default();
    let mut foreground = GrayImage::default();
    group.bench_function("segmentation/320x240", |b| {
        b.iter(|| {
            segment_skin_and_foreground(black_box(&hsv), &params, &mut skin, &mut foreground)
                .expect("valid image")
        })
    });

    let mut gradient = GrayImage::default();
    group.bench_function("gradient/320x240", |b| {
        b.iter(|| binary_gradient(black_box(&foreground), &mut gradient).expect("valid image"))
    });

    let mut filter = GradientMapFilter::new(params.gradient).expect("valid params");
    let mut map = FloatImage::default();
    group.bench_function("gradient_map/320x240", |b| {
        b.iter(|| {
            filter
                .apply(black_box(&gradient), &mut map)
                .expect("valid image")
        })
    });

    let mut pipeline = Pipeline::new(params).expect("valid params");
    group.bench_function("all/320x240", |b| {
        b.iter(|| pipeline.process(black_box(&rgb)).expect("valid image"))
    });
    group.finish();

    let disc = |cx: f64| -> Vec<u8> {
        (0..W * H)
            .map(|i| {
                let (x, y) = ((i % W) as f64 - cx, (i / W) as f64 - 120.0);
                u8::from(x * x + y * y <= 100.0)
            })
            .collect()
    };
    let mut ex = BlobExtractor::new();
    let mut blob = |cx: f64| {
        let b = ex
            .extract(&disc(cx), W, H, &BlobParams::default())
            .expect("valid mask")[0];
        (ex.labels().to_vec(), b.bbox, b.centroid.x)
    };
    let (left, left_box, xl) = blob(160.3);
    let (right, right_box, xr) = blob(147.9);
    c.bench_function("mocap-pf/blobs/silhouette_disparity/r10_s3", |b| {
        b.iter(|| {
            silhouette_disparity(
                black_box(&left),
                1,
                left_box,
                black_box(&right),
                1,
                right_box,
                W,
                H,
                xl - xr,
                3,
            )
            .expect("valid input")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
