//! Time-domain benchmarks (`cargo bench --bench dynamics`): the issue's
//! target is a 10 s two-track manoeuvre at 1 kHz (10 000 steps of 1 ms,
//! one sample each) in under 5 ms. The default integrator (CNAB2) makes one
//! model evaluation per step; `two_track_sine_10s_1khz_rk4` is the same run
//! with RK4's four, for comparison with the figures before the change.

use apex::car::CarSpec;
use apex::dynamics::manoeuvre::Plan;
use apex::dynamics::simulate::{initial_state, run_plan};
use apex::dynamics::{
    Control, Inputs, Integrator, Kind, Manoeuvre, ModelKind, ModelOptions, Params, TyreModel,
    two_track,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn plan(p: &Params, kind: Kind, kph: f64, duration: Option<f64>, control: Control) -> Plan {
    let mut m = Manoeuvre::new(kind, kph / 3.6);
    m.duration_s = duration;
    m.control = control;
    Plan::new(p, &m).unwrap()
}

fn bench(c: &mut Criterion) {
    let car = CarSpec::default_car().build().unwrap();
    let p = Params::new(&car, ModelOptions::default());
    // The target: 10 s of a 1 Hz sine at 100 km/h, two-track, MF tyres,
    // 1 ms steps, with the time history and the metrics.
    let sine = plan(&p, Kind::Sine, 100.0, Some(10.0), Control::None);
    assert_eq!(run_plan(&p, &sine).samples.len(), 10_001);
    c.bench_function("two_track_sine_10s_1khz", |b| {
        b.iter(|| run_plan(black_box(&p), black_box(&sine)))
    });
    let rk4 = Params::new(
        &car,
        ModelOptions {
            integrator: Integrator::Rk4,
            ..Default::default()
        },
    );
    c.bench_function("two_track_sine_10s_1khz_rk4", |b| {
        b.iter(|| run_plan(black_box(&rk4), black_box(&sine)))
    });
    let dlc = plan(&p, Kind::DoubleLaneChange, 120.0, None, Control::Esp);
    c.bench_function("two_track_double_lane_change_esp", |b| {
        b.iter(|| run_plan(black_box(&p), black_box(&dlc)))
    });
    let single = Params::new(
        &car,
        ModelOptions {
            model: ModelKind::SingleTrack,
            tyres: TyreModel::Linear,
            load_transfer: false,
            ..Default::default()
        },
    );
    let step = plan(&single, Kind::StepSteer, 100.0, Some(10.0), Control::None);
    c.bench_function("single_track_linear_step_10s_1khz", |b| {
        b.iter(|| run_plan(black_box(&single), black_box(&step)))
    });
    // One evaluation of the two-track model (CNAB2 makes one per step, RK4 four).
    let mut s = initial_state(&p, &sine);
    s.vy = 0.3;
    s.r = 0.2;
    s.ay_f = 4.0;
    let u = Inputs {
        steer_rad: 0.02,
        drive_n: 500.0,
        drive_front_share: 0.0,
        brake_n: 0.0,
        brake_front: 0.6,
        esp_nm: [0.0; 4],
    };
    c.bench_function("two_track_derivative", |b| {
        b.iter(|| two_track::derivative(black_box(&p), black_box(&s), black_box(&u)))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
