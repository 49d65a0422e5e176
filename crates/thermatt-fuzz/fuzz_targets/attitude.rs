//! The attitude solver (`thermatt::attitude::solve` and `solve_faithful`) with arbitrary flux vectors and
//! geometries, in f64 and f32: an epoch context from an arbitrary Sun direction, radius and environment, or from
//! arbitrary Keplerian elements, position and Sun date; 1–16 plates with arbitrary normals and coatings;
//! measured fluxes that are arbitrary, or the model's at an arbitrary true attitude with arbitrary perturbations.
//!
//! Invariants: no panic (errors are fine); every field of an `Ok` solution is finite and the attitude reduced;
//! the best descent ran at most `max_iterations`; at most the configured number of descents ran, each within the
//! iteration bound; the evaluation at the solution is finite.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::init::MAX_INIT_STARTS;
use thermatt::attitude::{solve, solve_faithful, PlateModel, Policy, Problem, RestartConfig};
use thermatt::epoch::EpochGeometry;
use thermatt::flux::{absorbed, AlbedoModel, EpochContext, FluxEnvironment, FluxSample, PlanetIr, Plate};
use thermatt::frames::Attitude;
use thermatt::nalgebra::{convert, RealField, Vector3};
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunModel};
use thermatt_fuzz::{check_solution, f64_of, finite, Num};

#[derive(Debug, Arbitrary)]
enum Geometry {
    /// Sun direction in the orbital frame, orbit radius and an arbitrary environment.
    Orbital {
        sun: [Num; 3],
        radius_m: Num,
        rbar_m: Num,
        albedo: Num,
        solar: Num,
        ir: u8,
        c: [Num; 2],
    },
    /// Keplerian elements, argument of latitude and days since the vernal equinox, on a Table 4.2 planet.
    Kepler {
        planet: u8,
        hp: Num,
        ha: Num,
        raan: Num,
        inc: Num,
        argp: Num,
        u: Num,
        days: Num,
    },
}

#[derive(Debug, Arbitrary)]
enum Measured {
    Arbitrary(Vec<Num>),
    /// The model at `truth`, each flux scaled by (1 + scale) and offset; some replaced by `override`.
    Model {
        truth: [Num; 3],
        scale: Vec<Num>,
        offset: Vec<Num>,
        replace: Option<(u8, Num)>,
    },
}

#[derive(Debug, Arbitrary)]
struct Input {
    geometry: Geometry,
    quadrature: bool,
    single: bool,
    plates: Vec<([Num; 3], Num, Num)>,
    cubesat: bool,
    measured: Measured,
    restarts: u8,
    smart: Option<u8>,
    faithful_only: bool,
    max_iterations: u8,
    faithful_steps: bool,
    prune: bool,
    starts: Vec<[Num; 3]>,
    seed: u64,
}

fn environment(g: &Geometry, quadrature: bool) -> Option<(FluxEnvironment, Vector3<f64>, f64)> {
    let model = if quadrature {
        AlbedoModel::Quadrature
    } else {
        AlbedoModel::Dissertation
    };
    match g {
        Geometry::Orbital {
            sun,
            radius_m,
            rbar_m,
            albedo,
            solar,
            ir,
            c,
        } => {
            let planet = Planet::Earth.constants();
            let mut env = FluxEnvironment::for_planet(&planet, solar.get(0.0, 15_000.0)).with_albedo_model(model);
            env.reflecting_radius_m = rbar_m.get(1e5, 1e7);
            env.albedo = albedo.get(-0.1, 1.1);
            env.ir = match ir % 3 {
                0 => PlanetIr::Uniform,
                1 => PlanetIr::Insolation,
                _ => PlanetIr::Mixed {
                    night_w_m2: c[0].get(-10.0, 100.0),
                    day_w_m2: c[1].get(-10.0, 500.0),
                },
            };
            let s = Vector3::new(sun[0].get(-1.0, 1.0), sun[1].get(-1.0, 1.0), sun[2].get(-1.0, 1.0));
            Some((env, s, radius_m.get(1e5, 1e9)))
        }
        Geometry::Kepler {
            planet,
            hp,
            ha,
            raan,
            inc,
            argp,
            u,
            days,
        } => {
            let planet = Planet::ALL[usize::from(*planet) % Planet::ALL.len()];
            let constants = planet.constants();
            let el = OrbitElements::from_km_deg(
                hp.get(-100.0, 50_000.0),
                ha.get(-100.0, 50_000.0),
                raan.get(-360.0, 360.0),
                inc.get(-10.0, 190.0),
                argp.get(-360.0, 360.0),
            );
            let orbit = KeplerOrbit::new(el, &constants)
                .ok()?
                .state_at_arg_latitude(u.get(-7.0, 7.0))
                .ok()?;
            let sun = SunModel::Equinox {
                days_since_vernal_equinox: days.get(-1000.0, 1000.0),
            }
            .geometry(planet)
            .ok()?;
            let g = EpochGeometry::new(
                planet,
                &orbit,
                &sun,
                SOLAR_CONSTANT_DISSERTATION_W_M2,
                FluxDistance::Mean,
            )
            .ok()?;
            for v in [g.radius_m, g.gamma_s_rad, g.theta0_rad, g.solar_flux_w_m2] {
                finite(v, "epoch geometry");
            }
            let env = FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2).with_albedo_model(model);
            // Through the equatorial frame, as the estimator does.
            let ctx = EpochContext::<f64>::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m).ok()?;
            let _ = ctx;
            Some((env, g.sun_orb, g.radius_m))
        }
    }
}

fn run<T: RealField + Copy>(input: &Input) {
    let Some((env, sun_orb, radius)) = environment(&input.geometry, input.quadrature) else {
        return;
    };
    let Ok(ctx) = EpochContext::<T>::from_orbital_sun(&env, &sun_orb, radius) else {
        return;
    };
    let plates: Vec<Plate<T>> = if input.cubesat {
        thermatt::flux::cubesat6::<T>().to_vec()
    } else {
        input
            .plates
            .iter()
            .take(16)
            .filter_map(|(n, a, e)| {
                let n = Vector3::new(
                    convert(n[0].get(-1.0, 1.0)),
                    convert(n[1].get(-1.0, 1.0)),
                    convert(n[2].get(-1.0, 1.0)),
                );
                Plate::new(n, convert(a.get(-0.1, 1.1)), convert(e.get(-0.1, 1.1))).ok()
            })
            .collect()
    };
    if plates.is_empty() {
        return;
    }
    let measured: Vec<T> = match &input.measured {
        Measured::Arbitrary(v) => v.iter().take(16).map(|x| convert(x.get(-10.0, 3000.0))).collect(),
        Measured::Model {
            truth,
            scale,
            offset,
            replace,
        } => {
            let Ok(a) = Attitude::<T>::new(
                convert(truth[0].get(-4.0, 4.0)),
                convert(truth[1].get(-4.0, 4.0)),
                convert(truth[2].get(-4.0, 4.0)),
            ) else {
                return;
            };
            let mut out = vec![FluxSample::<T>::default(); plates.len()];
            if absorbed(&ctx, &plates, &a, &mut out).is_err() {
                return;
            }
            let mut q: Vec<T> = out
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let k = scale.get(i).map_or(0.0, |x| x.get(-0.2, 0.2));
                    let o = offset.get(i).map_or(0.0, |x| x.get(-20.0, 20.0));
                    s.absorbed_w_m2 * convert(1.0 + k) + convert(o)
                })
                .collect();
            if let Some((i, v)) = replace {
                let n = q.len();
                if let Some(slot) = q.get_mut(usize::from(*i) % n) {
                    *slot = convert(v.get(-10.0, 3000.0));
                }
            }
            q
        }
    };
    let model = PlateModel::new(&ctx, &plates);
    let Ok(problem) = Problem::new(&model, &measured) else {
        return;
    };
    let mut cfg = RestartConfig::<T> {
        restarts: usize::from(input.restarts % 9),
        ..RestartConfig::default()
    };
    cfg.descent.max_iterations = usize::from(input.max_iterations % 120);
    cfg.descent.faithful_steps = input.faithful_steps;
    if !input.prune {
        cfg.prune_ratio = None;
    }
    let k = input.smart.map(|k| usize::from(k % 5));
    if let Some(k) = k {
        cfg.policy = Policy::Smart { restarts: k };
    }
    let starts: Vec<Attitude<T>> = input
        .starts
        .iter()
        .take(3)
        .filter_map(|s| {
            Attitude::new(
                convert(s[0].get(-4.0, 4.0)),
                convert(s[1].get(-4.0, 4.0)),
                convert(s[2].get(-4.0, 4.0)),
            )
            .ok()
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(input.seed);
    let faithful = input.faithful_only || k.is_none();
    let result = if input.faithful_only {
        solve_faithful(&problem, &cfg, &starts, &mut rng)
    } else {
        solve(&problem, &cfg, &starts, &mut rng)
    };
    let Ok(sol) = result else {
        return;
    };
    let max_descents = if faithful {
        starts.len() + cfg.restarts
    } else {
        MAX_INIT_STARTS + cfg.init.jitter_starts + starts.len() + k.unwrap_or(0) + cfg.restarts
    };
    check_solution(&sol, &cfg, max_descents);
    if let Ok(ev) = problem.evaluate(&sol.attitude) {
        finite(f64_of(ev.cost), "cost at the solution");
        for r in ev.residual.iter().take(ev.count) {
            finite(f64_of(*r), "residual at the solution");
        }
    }
}

fuzz_target!(|input: Input| {
    if input.single {
        run::<f32>(&input);
    } else {
        run::<f64>(&input);
    }
});
