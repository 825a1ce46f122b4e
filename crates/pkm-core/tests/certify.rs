//! Interval certification: soundness against very dense sampling on random and knife-edge
//! layouts, the reference cases, and agreement with random builds under a tolerance.

use pkm_core::certify::{certify, Certificate, CertifyOptions, FailureKind};
use pkm_core::check::{check, check_builds, CheckOptions};
use pkm_core::design::{optimize, DesignSpace, OptimizeOptions};
use pkm_core::evaluation::point_values;
use pkm_core::feasibility::{Constraint, Limits, Profile, Tolerance};
use pkm_core::kinematics::Pose;
use pkm_core::robot::{Geometry, DESIGN7_BOUNDS};
use pkm_core::trajectory::{builtin, dense, Path, Trajectory};
use pkm_core::Model;

/// A small deterministic generator (the tests must not depend on a seed the reader cannot see).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Every dense sample (`dt`) where a constraint is violated must lie in a failure of that
/// constraint; a certified layout must have none.
fn assert_sound(
    model: &Model,
    traj: &Trajectory,
    opts: &CheckOptions,
    cert: &Certificate,
    dt: f64,
) {
    let samples = dense(traj, dt).unwrap();
    let constraints = opts.limits.constraints();
    let mut violations = 0;
    for (t, s) in samples.times.iter().zip(&samples.states) {
        let p = point_values(model, s, &opts.load, &opts.statics, &opts.limits, true);
        for c in &constraints {
            let v = c.value(&opts.limits, &p, cert.det_ref);
            if v < 0.0 {
                violations += 1;
                // A loss of sign is reported at its crossing, and the whole stretch of (20)'s
                // failure beside it.
                let in_stretch = *c == Constraint::Singularity
                    && cert
                        .singularity_stretches
                        .iter()
                        .any(|s| s[0] - 1e-9 <= *t && *t <= s[1] + 1e-9);
                assert!(
                    in_stretch
                        || cert.failures.iter().any(|f| {
                            f.constraint == *c && f.t[0] - 1e-9 <= *t && *t <= f.t[1] + 1e-9
                        }),
                    "{} on {:?}: {c} violated at t = {t} ({v:e}) outside every failure: {:#?}",
                    traj.name(),
                    model.geometry().to_array(),
                    cert.failures
                );
            }
        }
    }
    if cert.certified {
        assert_eq!(violations, 0);
    }
}

#[test]
fn random_layouts_are_never_certified_where_dense_sampling_finds_a_violation() {
    let robot = Model::preset("cf1").unwrap();
    let mut rng = Lcg(7);
    let mut certified = 0;
    let mut violated = 0;
    let mut robust_checked = 0;
    for k in 0..48 {
        let x: Vec<f64> = DESIGN7_BOUNDS
            .iter()
            .map(|(lo, hi)| lo + (hi - lo) * rng.next())
            .collect();
        let g = DesignSpace::seven().geometry::<f64>(&x).unwrap();
        let Ok(model) = robot.with_geometry(g) else {
            continue;
        };
        let traj = builtin(["tr1", "tr5", "tr2"][k % 3]).unwrap();
        let profile = if k % 2 == 0 {
            Profile::Paper
        } else {
            Profile::Lab
        };
        let mut opts = CheckOptions::of(&model);
        opts.limits = Limits::profile(model.robot(), profile);
        let Ok(cert) = certify(&model, &traj, &CertifyOptions::new(opts.clone())) else {
            continue;
        };
        certified += usize::from(cert.certified);
        violated += usize::from(cert.violated());
        assert_sound(&model, &traj, &opts, &cert, 1e-3);
        if cert.certified && k % 4 == 0 {
            // Certified for every build within ±2 mm / ±1°: then so is each random build.
            let tol = Tolerance::new(2.0, 1.0).unwrap();
            let mut with_tol = CertifyOptions::new(opts.clone());
            with_tol.tolerance = Some(tol);
            with_tol.max_boxes = 100_000;
            let c = certify(&model, &traj, &with_tol).unwrap();
            let samples = dense(&traj, 0.002).unwrap();
            let builds = check_builds(&model, &traj, &samples, &opts, &tol, 16, 3).unwrap();
            if c.certified {
                robust_checked += 1;
                assert!(builds.robust, "certified under ±2 mm / ±1° but {builds:?}");
            }
            if !builds.robust {
                assert!(c.violated());
            }
        }
    }
    // The sample must hold both answers for the test to mean something.
    assert!(
        certified >= 4 && violated >= 4,
        "{certified} certified, {violated} violated"
    );
    assert!(robust_checked >= 1);
}

/// Out along x and back, turning at `t_turn` (between two 10 ms samples): limb lengths peak at
/// the turn, a kink the dense check's samples straddle.
fn out_and_back(t_turn: f64) -> Trajectory {
    let text = format!(
        "name = \"knife\"\n[start]\nx_m = -0.05\nz_m = 0.72\n\
         [[segment]]\nkind = \"line\"\nto_x_m = 0.05\nto_z_m = 0.72\nduration_s = {t_turn}\n\
         [[segment]]\nkind = \"line\"\nto_x_m = -0.05\nto_z_m = 0.72\nduration_s = 1.0\n"
    );
    Trajectory::Analytic(Path::from_toml_str(&text, "knife.toml").unwrap())
}

/// The limb (0-based) whose length grows fastest with xm, which peaks at the turn of
/// [`out_and_back`] (x = 0.05), and its length there.
fn knife_limb(model: &Model) -> (usize, f64) {
    let q = |x: f64| model.kinematics(&Pose::new(x, 0.72, 0.0, 0.0)).lengths;
    let (peak, before) = (q(0.05), q(0.05 - 0.1 / 1.005 * 0.005));
    let limb = (0..4)
        .max_by(|&a, &b| (peak[a] - before[a]).total_cmp(&(peak[b] - before[b])))
        .unwrap();
    assert!(
        peak[limb] - before[limb] > 5e-5,
        "the samples must miss the peak by > 0.05 mm"
    );
    (limb, peak[limb])
}

#[test]
fn knife_edge_strokes_between_two_dense_samples() {
    let model = Model::preset("cf1").unwrap();
    let traj = out_and_back(1.005);
    let (limb, peak) = knife_limb(&model);
    for (excess_mm, expect_certified) in [(0.01, false), (-0.01, true)] {
        let mut opts = CheckOptions::of(&model);
        opts.limits.max_length_m[limb] = peak - excess_mm * 1e-3;
        let samples = dense(&traj, 0.01).unwrap();
        let (report, _) = check(&model, &traj, &samples, &opts).unwrap();
        assert!(report.feasible, "the 10 ms check passes both");
        let cert = certify(&model, &traj, &CertifyOptions::new(opts.clone())).unwrap();
        assert_eq!(cert.certified, expect_certified, "{}", cert.summary());
        if !expect_certified {
            let f = &cert.failures[0];
            assert_eq!(cert.failures.len(), 1, "{}", cert.summary());
            assert_eq!(
                (f.kind, f.constraint),
                (FailureKind::Stroke, Constraint::StrokeMax(limb + 1))
            );
            assert!(
                f.t[0] < 1.005 && 1.005 < f.t[1] && f.t[1] - f.t[0] < 0.01,
                "{f:?}"
            );
            let w = f.witness.as_ref().unwrap();
            assert!(w.value_at_most < 0.0 && (w.t - 1.005).abs() < 0.005);
        }
        assert_sound(&model, &traj, &opts, &cert, 1e-5);
    }
}

#[test]
fn cf0_on_tr1_crosses_a_singularity_at_xm_zero() {
    let model = Model::preset("cf0").unwrap();
    let traj = builtin("tr1").unwrap();
    let cert = certify(
        &model,
        &traj,
        &CertifyOptions::new(CheckOptions::of(&model)),
    )
    .unwrap();
    assert!(!cert.certified);
    let f: Vec<_> = cert
        .failures
        .iter()
        .filter(|f| f.kind == FailureKind::Singularity)
        .collect();
    assert_eq!(f.len(), 1, "{}", cert.summary());
    // tr1 runs from xm = −0.048 at 0.02 m/s: xm = 0 at t = 2.4 s, where det Φx changes sign.
    let edge = if (f[0].t[0] - 2.4).abs() < (f[0].t[1] - 2.4).abs() {
        f[0].t[0]
    } else {
        f[0].t[1]
    };
    assert!((edge - 2.4).abs() < 1e-3, "{:?}", f[0].t);
    let json = serde_json::to_value(&cert).unwrap();
    assert_eq!(json["certified"], false);
    assert_eq!(json["failures"][0]["kind"], "singularity");
    assert!(json["boxes"].as_u64().unwrap() > 0 && json["seconds"].is_number());
}

fn optimized(name: &str) -> Model {
    let cf0 = Model::preset("cf0").unwrap();
    let traj = builtin(name).unwrap();
    let opts = OptimizeOptions::default().with_starts(16);
    let best = optimize(cf0.robot(), &traj, &DesignSpace::seven(), &opts, &|| {}).unwrap();
    assert!(best.usable() && best.check.feasible);
    cf0.with_geometry(best.geometry).unwrap()
}

#[test]
fn optimized_layouts_of_tr1_and_tr5_are_certified_and_a_tolerance_agrees_with_builds() {
    for name in ["tr1", "tr5"] {
        let model = optimized(name);
        let traj = builtin(name).unwrap();
        let check_opts = CheckOptions::of(&model);
        let cert = certify(&model, &traj, &CertifyOptions::new(check_opts.clone())).unwrap();
        assert!(cert.certified, "{name}: {}", cert.summary());
        assert_sound(&model, &traj, &check_opts, &cert, 1e-3);
        // ±1 mm / ±0.5°: the certificate and 64 random builds checked densely agree.
        let tol = Tolerance::new(1.0, 0.5).unwrap();
        let mut opts = CertifyOptions::new(check_opts.clone());
        opts.tolerance = Some(tol);
        let cert = certify(&model, &traj, &opts).unwrap();
        let samples = dense(&traj, 0.01).unwrap();
        let builds = check_builds(&model, &traj, &samples, &check_opts, &tol, 64, 1).unwrap();
        if cert.certified {
            assert!(
                builds.robust,
                "{name}: certified but a build fails: {builds:?}"
            );
        }
        if !builds.robust {
            assert!(
                cert.violated(),
                "{name}: a build fails, the certificate must say so"
            );
        }
    }
}

#[test]
fn a_tolerance_that_breaks_the_layout_has_a_violating_build_as_witness() {
    // The knife-edge layout 0.01 mm inside its stroke is certified alone, not with ±1 mm.
    let model = Model::preset("cf1").unwrap();
    let traj = out_and_back(1.005);
    let (limb, peak) = knife_limb(&model);
    let mut check_opts = CheckOptions::of(&model);
    check_opts.limits.max_length_m[limb] = peak + 0.01e-3;
    let mut opts = CertifyOptions::new(check_opts.clone());
    opts.tolerance = Some(Tolerance::new(1.0, 0.5).unwrap());
    let cert = certify(&model, &traj, &opts).unwrap();
    assert!(cert.violated(), "{}", cert.summary());
    let f = cert
        .failures
        .iter()
        .find(|f| f.kind == FailureKind::Stroke)
        .unwrap();
    let w = f.witness.as_ref().unwrap();
    assert!(w.deviation.iter().any(|d| *d != 0.0));
    // The witness build, checked at the witness instant, is out of its stroke.
    let nominal = model.geometry().to_array();
    let g = Geometry::from_array(std::array::from_fn(|i| nominal[i] + w.deviation[i]));
    let build = model.with_geometry(g).unwrap();
    let s = traj.state(w.t).unwrap();
    let p = point_values(
        &build,
        &s,
        &check_opts.load,
        &check_opts.statics,
        &check_opts.limits,
        false,
    );
    let v = f.constraint.value(&check_opts.limits, &p, cert.det_ref);
    assert!(
        v < 0.0 && v <= w.value_at_most + 1e-12,
        "{v} vs {}",
        w.value_at_most
    );
    // Random builds checked densely find failing builds too.
    let samples = dense(&traj, 0.001).unwrap();
    let tol = Tolerance::new(1.0, 0.5).unwrap();
    let builds = check_builds(&model, &traj, &samples, &check_opts, &tol, 64, 1).unwrap();
    assert!(!builds.robust);
}

#[test]
fn a_budget_too_small_is_undecided_never_certified() {
    let model = Model::preset("cf1").unwrap();
    let traj = builtin("tr1").unwrap();
    let mut opts = CertifyOptions::new(CheckOptions::of(&model));
    opts.max_boxes = 3;
    let cert = certify(&model, &traj, &opts).unwrap();
    assert!(!cert.certified && !cert.violated() && cert.budget_exhausted);
    assert_eq!(cert.verdict(), "undecided");
    assert!(cert
        .failures
        .iter()
        .all(|f| f.kind == FailureKind::Undecided));
    // Together the undecided intervals cover what was not proven: here from the 4th piece on.
    assert!((cert.failures.last().unwrap().t[1] - 10.0).abs() < 1e-12);
    opts.max_boxes = 0;
    match certify(&model, &traj, &opts).unwrap_err() {
        pkm_core::Error::Request(r) => {
            assert_eq!((r.field.as_str(), r.value.as_str()), ("boxes", "0"));
            assert!(r.reason.contains("between 1 and"), "{}", r.reason);
        }
        e => panic!("a request error naming the box budget, got {e}"),
    }
}

#[test]
fn a_recording_is_enclosed_tightly_between_its_rows() {
    use pkm_core::interval::Interval;
    use pkm_core::trajectory::Recorded;
    // zm constant, xm moving: the enclosure of zm over a whole row interval is (almost) a point.
    let poses = vec![
        Pose::new(0.0, 0.7, 0.0, 0.0),
        Pose::new(0.001, 0.7, 0.0, 0.0),
    ];
    let t = Trajectory::Recorded(Recorded::from_poses("two", 0.01, poses).unwrap());
    let s = t.state_at(Interval::new(0.0, 0.01)).unwrap();
    assert!(s.pose[1].width() < 1e-12, "{:?}", s.pose[1]);
    assert!(s.pose[0].lo() >= -1e-15 && s.pose[0].hi() <= 0.001 + 1e-15);
    // So a build tolerance is proven at once, not after millions of boxes.
    let model = Model::preset("cf1").unwrap();
    let mut opts = CertifyOptions::new(CheckOptions::of(&model));
    opts.tolerance = Some(Tolerance::new(1.0, 0.5).unwrap());
    let cert = certify(&model, &t, &opts).unwrap();
    assert!(cert.certified && cert.boxes <= 4, "{}", cert.summary());
}

#[test]
fn a_singularity_failure_is_located_at_each_crossing_within_a_millisecond() {
    for (name, expect) in [("tr1", 2.4), ("tr6", 11.7979)] {
        let m = Model::preset("cf0").unwrap();
        let traj = builtin(name).unwrap();
        let samples = dense(&traj, 0.01).unwrap();
        let (report, _) = check(&m, &traj, &samples, &CheckOptions::of(&m)).unwrap();
        let cert = certify(&m, &traj, &CertifyOptions::new(CheckOptions::of(&m))).unwrap();
        assert_eq!(cert.det_crossings.len(), report.crossings.len(), "{name}");
        let c = &cert.det_crossings[0];
        // The interval holds the check's refined crossing and the zero near `expect`, proven.
        assert!(c.proven && c.t[1] - c.t[0] <= 1.1e-3, "{name}: {:?}", c.t);
        assert!(c.t[0] <= report.crossings[0].t && report.crossings[0].t <= c.t[1]);
        assert!((0.5 * (c.t[0] + c.t[1]) - expect).abs() < 2e-3);
        assert_eq!(c.sign_before, -c.sign_after);
        let start = traj.state(0.0).unwrap();
        let e = m
            .evaluate(
                &start.pose,
                &start.velocity,
                &pkm_core::statics::ExternalLoad::none(),
                &pkm_core::statics::StaticsOptions::default(),
            )
            .unwrap();
        assert_eq!(cert.starting_sign as f64, e.det.signum());
        assert_eq!(c.sign_before, cert.starting_sign);
        // The singularity failure is that interval, with a proven witness at its wrong end.
        let f = cert
            .failures
            .iter()
            .find(|f| f.constraint == Constraint::Singularity)
            .unwrap();
        assert_eq!(f.t, c.t);
        let w = f.witness.as_ref().unwrap();
        assert!(w.value_at_most < 0.0 && (w.t == c.t[0] || w.t == c.t[1]));
        // The stretch of the wrong sign is kept apart, and reaches the crossing.
        assert!(cert
            .singularity_stretches
            .iter()
            .any(|s| (s[0] - c.t[1]).abs() < 0.02 || (s[1] - c.t[0]).abs() < 0.02));
    }
    // A layout without a crossing has none.
    let m = Model::preset("cf1").unwrap();
    let traj = builtin("tr1").unwrap();
    let cert = certify(&m, &traj, &CertifyOptions::new(CheckOptions::of(&m))).unwrap();
    assert!(cert.det_crossings.is_empty() && cert.singularity_stretches.is_empty());
    assert_eq!(cert.starting_sign, 1);
}
