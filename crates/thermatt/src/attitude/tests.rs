//! Solver tests on a synthetic, smooth two-vector model (the physical model is tested in host-tests).
//!
//! The model: q_m = S (1 + N_m·s)²/4 + E (1 + N_m·d)/2, with s and d two fixed, non-parallel orbital-frame unit
//! vectors (a "Sun" and a "nadir"). Two non-parallel vectors fix a rotation; for opposite faces the sum gives
//! (N·s)² and the difference S N·s + E N·d, so the truth is an isolated zero of J. The square makes it nonlinear.

use super::descent::{gauss_newton_step, vector_step};
use super::*;
use crate::frames::Attitude;
use nalgebra::{RealField, Vector3};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

pub(super) struct TwoVector<T: RealField + Copy> {
    pub(super) normals: [Vector3<T>; 6],
    pub(super) count: usize,
    pub(super) sun: Vector3<T>,
    pub(super) nadir: Vector3<T>,
    pub(super) yaw_observable: bool,
}

impl<T: RealField + Copy> TwoVector<T> {
    pub(super) fn cube() -> Self {
        let o = T::zero();
        let l = T::one();
        TwoVector {
            normals: [
                Vector3::new(l, o, o),
                Vector3::new(o, l, o),
                Vector3::new(o, o, l),
                Vector3::new(-l, o, o),
                Vector3::new(o, -l, o),
                Vector3::new(o, o, -l),
            ],
            count: 6,
            sun: Vector3::new(nalgebra::convert(0.6), nalgebra::convert(0.0), nalgebra::convert(0.8)),
            nadir: Vector3::new(o, -l, o),
            yaw_observable: true,
        }
    }
}

impl<T: RealField + Copy> FluxModel<T> for TwoVector<T> {
    fn sensor_count(&self) -> usize {
        self.count
    }

    fn evaluate(&self, att: &Attitude<T>, flux: &mut [T], jac: &mut [[T; 3]]) -> Result<(), AttitudeError> {
        let at = att.matrix_a().transpose();
        let da = att.matrix_a_partials();
        let s_w: T = nalgebra::convert(1000.0);
        let e_w: T = nalgebra::convert(200.0);
        let quarter: T = nalgebra::convert(0.25);
        let half: T = nalgebra::convert(0.5);
        for m in 0..self.count {
            let nc = self.normals[m];
            let n = at * nc;
            let (a, b) = (T::one() + n.dot(&self.sun), T::one() + n.dot(&self.nadir));
            flux[m] = s_w * a * a * quarter + e_w * b * half;
            // dq/dN = S (1 + N·s)/2 · s + E/2 · d
            let dq_dn = self.sun * (s_w * a * half) + self.nadir * (e_w * half);
            for k in 0..3 {
                jac[m][k] = dq_dn.dot(&(da[k].transpose() * nc));
            }
        }
        Ok(())
    }

    fn normal(&self, sensor: usize) -> Option<Vector3<T>> {
        self.normals.get(sensor).copied()
    }

    fn observability(&self) -> Observability {
        Observability {
            yaw_observable: self.yaw_observable,
            planet_negligible: false,
        }
    }
}

pub(super) fn measure<T: RealField + Copy>(model: &TwoVector<T>, truth: &Attitude<T>) -> [T; 6] {
    let mut q = [T::zero(); 6];
    let mut j = [[T::zero(); 3]; 6];
    model.evaluate(truth, &mut q, &mut j).unwrap();
    q
}

#[test]
fn vector_step_equals_gauss_newton_when_all_p_nonzero() {
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let at = Attitude::from_degrees(25.0, 60.0, 18.0).unwrap();
    let ev = problem.evaluate(&at).unwrap();
    for p in [Vector3::new(1.0, 2.0, -3.0), ev.gradient, Vector3::new(-1e-3, 5.0, 0.2)] {
        let v = vector_step(&ev, &p, [true; 3]).unwrap();
        let gn = gauss_newton_step(&ev, [true; 3]).unwrap();
        // Both solve the same 3×3 normal equations, once rescaled by diag(p); the difference is rounding,
        // amplified by cond(D) ≲ 1e6 here.
        assert!(
            (v - gn).norm() <= 1e-9 * gn.norm().max(1e-12),
            "p = {p:?}: {v:?} vs {gn:?}"
        );
    }
    // With a zero component the vector step cannot move that angle and differs from Gauss–Newton.
    let v0 = vector_step(&ev, &Vector3::new(1.0, 0.0, 1.0), [true; 3]);
    assert!(v0.is_none() || v0.unwrap().y == 0.0);
}

#[test]
fn descent_converges_from_near_truth() {
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(-40.0, 0.0, 110.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let start = Attitude::from_degrees(-30.0, 15.0, 95.0).unwrap();
    let d = descend(&problem, &start, &DescentConfig::default()).unwrap();
    assert!(restarts::converged(d.stop), "{:?}", d.stop);
    // Noise-free data: the minimum is the truth; Gauss–Newton converges quadratically to rounding level.
    assert!(
        d.attitude.rotation_angle_to(&truth) < 1e-8,
        "{} {}",
        d.attitude.rotation_angle_to(&truth),
        d.cost
    );
    assert!(d.cost < 1e-12);
    assert!(d.iterations <= 20);
}

#[test]
fn descent_in_f32_converges() {
    let model = TwoVector::<f32>::cube();
    let truth = Attitude::from_degrees(45.5f32, -63.0, 7.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let start = Attitude::from_degrees(30.0f32, -50.0, 20.0).unwrap();
    let d = descend(&problem, &start, &DescentConfig::default()).unwrap();
    // f32 flux ~1e3 W/m² carries ~1e-4 W/m² rounding; with Jacobian entries ~1e3 W/m²/rad that is ~1e-7 rad,
    // and the stopping rule ε_r = 3.5e-5 rad bounds the last step: 1e-4 rad ≈ 0.006° is a safe bound.
    assert!(
        d.attitude.rotation_angle_to(&truth) < 1e-4,
        "{}",
        d.attitude.rotation_angle_to(&truth)
    );
}

#[test]
fn restarts_find_truth_and_are_reproducible() {
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(80.0, 180.0, 50.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig {
        restarts: 50,
        ..RestartConfig::default()
    };
    let a = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(7)).unwrap();
    let b = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(7)).unwrap();
    assert!(a.attitude.rotation_angle_to(&truth) < 1e-8);
    assert_eq!(a.attitude, b.attitude, "same seed must give bit-identical results");
    assert_eq!(a.cost.to_bits(), b.cost.to_bits());
    assert_eq!(a.restarts, 50);
    assert!(a.candidate_count >= 1);
    // The best candidate is the solution, and candidates are sorted by cost.
    let mut prev = f64::NEG_INFINITY;
    for c in a.candidates() {
        assert!(c.cost >= prev);
        prev = c.cost;
    }
    assert_eq!(a.candidates().next().unwrap().cost, a.cost);
    assert!(a.determined.iter().all(|&d| d));
}

#[test]
fn held_yaw_is_reported_and_kept_at_zero() {
    let mut model = TwoVector::<f64>::cube();
    model.yaw_observable = false;
    let truth = Attitude::from_degrees(74.0, 0.0, 89.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig {
        restarts: 20,
        ..RestartConfig::default()
    };
    let s = solve(
        &problem,
        &cfg,
        &[Attitude::from_degrees(10.0, 40.0, 20.0).unwrap()],
        &mut Xoshiro256PlusPlus::seed_from_u64(1),
    )
    .unwrap();
    assert_eq!(s.determined, [true, false, true]);
    assert_eq!(s.attitude.yaw, 0.0);
    assert!(s.attitude.rotation_angle_to(&truth) < 1e-7);
}

#[test]
fn ambiguity_flag_sees_equal_minima() {
    // Only the nadir term with a symmetric layout: every yaw fits equally, so distinct minima tie.
    let mut model = TwoVector::<f64>::cube();
    model.sun = model.nadir;
    let truth = Attitude::from_degrees(10.0, 30.0, -20.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig {
        restarts: 30,
        ..RestartConfig::default()
    };
    let s = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
    assert!(s.ambiguous);
    assert!(s.candidate_count >= 2);
}

#[test]
fn bad_inputs_get_typed_errors() {
    let model = TwoVector::<f64>::cube();
    let q = measure(&model, &Attitude::new(0.0, 0.0, 0.0).unwrap());
    assert!(matches!(
        Problem::new(&model, &q[..5]),
        Err(AttitudeError::MeasurementCount {
            measurements: 5,
            sensors: 6
        })
    ));
    let mut bad = q;
    bad[2] = f64::NAN;
    assert!(matches!(
        Problem::new(&model, &bad),
        Err(AttitudeError::NonFiniteFlux { sensor: 2, .. })
    ));
    bad[2] = -1.0;
    assert!(matches!(
        Problem::new(&model, &bad),
        Err(AttitudeError::NegativeFlux { sensor: 2, value_w_m2 }) if value_w_m2 == -1.0
    ));
    let mut two = TwoVector::<f64>::cube();
    two.count = 2;
    assert!(matches!(
        Problem::new(&two, &q[..2]),
        Err(AttitudeError::TooFewSensors { count: 2 })
    ));
    // Normals ±X, ±Y only: they span a plane.
    let mut flat = TwoVector::<f64>::cube();
    flat.normals[2] = Vector3::new(1.0, 0.0, 0.0);
    flat.normals[5] = Vector3::new(0.0, 1.0, 0.0);
    assert!(matches!(
        Problem::new(&flat, &q),
        Err(AttitudeError::NormalsDoNotSpan { .. })
    ));
    let ok = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig {
        restarts: 0,
        ..RestartConfig::default()
    };
    assert!(matches!(
        solve(&ok, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(0)),
        Err(AttitudeError::NoStarts)
    ));
}

#[test]
fn flat_model_stops_without_panicking() {
    // A model whose Jacobian vanishes everywhere: D is singular and no step can lower J.
    struct Flat;
    impl FluxModel<f64> for Flat {
        fn sensor_count(&self) -> usize {
            3
        }
        fn evaluate(&self, _: &Attitude<f64>, q: &mut [f64], j: &mut [[f64; 3]]) -> Result<(), AttitudeError> {
            q.fill(1.0);
            j.fill([0.0; 3]);
            Ok(())
        }
        fn normal(&self, _: usize) -> Option<Vector3<f64>> {
            None
        }
    }
    let p = Problem::new(&Flat, &[2.0, 2.0, 2.0]).unwrap();
    let d = descend(&p, &Attitude::new(0.1, 0.2, 0.3).unwrap(), &DescentConfig::default()).unwrap();
    assert_eq!(d.stop, StopReason::GradientSmall);
    assert_eq!(d.cost, 3.0);
}
