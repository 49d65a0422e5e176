//! Scenario TOML (thermatt-cli's `scenario.rs`): parse, resolve the epoch, build the plates, the attitude and the
//! flux context, and evaluate the forward fluxes, exactly as `thermatt geometry` / `thermatt flux` do.
//!
//! Invariants: no panic; every `Ok` epoch geometry, flux context and flux sample is finite (fluxes also ≥ 0).
#![no_main]

use libfuzzer_sys::fuzz_target;
use thermatt::flux::{absorbed, AlbedoModel, FluxSample};
use thermatt_cli::scenario::Scenario;
use thermatt_fuzz::finite;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(scenario) = Scenario::parse(text) else {
        return;
    };
    let _ = scenario.planet();
    let _ = scenario.solar_constant_w_m2();
    let plates = scenario.plates::<f64>();
    if let Ok(plates) = &plates {
        for p in plates {
            let n = p.plate.normal_body();
            for v in [n.x, n.y, n.z, p.plate.absorptivity(), p.plate.emissivity()] {
                finite(v, "plate");
            }
        }
    }
    let _ = scenario.plates::<f32>();
    let attitude = scenario.attitude::<f64>();
    let Ok(epoch) = scenario.resolve_epoch() else {
        return;
    };
    let g = &epoch.geometry;
    for (v, what) in [
        (g.radius_m, "radius"),
        (g.altitude_m, "altitude"),
        (g.gamma_s_rad, "gamma_s"),
        (g.theta0_rad, "theta0"),
        (g.solar_flux_w_m2, "S"),
        (g.sun_distance_au, "L"),
    ] {
        finite(v, what);
    }
    for v in g.b_matrix.iter().chain(g.sun_eq.iter()).chain(g.sun_orb.iter()) {
        finite(*v, "geometry vector");
    }
    for model in [AlbedoModel::Dissertation, AlbedoModel::Quadrature] {
        let Ok(ctx) = epoch.flux_context::<f64>(model) else {
            continue;
        };
        let info = ctx.info();
        finite(info.f2, "f2");
        finite(info.f3, "f3");
        if let (Ok(plates), Ok(Some(att))) = (&plates, &attitude) {
            let p: Vec<_> = plates.iter().map(|p| p.plate).collect();
            let mut out = vec![FluxSample::<f64>::default(); p.len()];
            if absorbed(&ctx, &p, att, &mut out).is_ok() {
                for s in &out {
                    finite(s.absorbed_w_m2, "absorbed flux");
                    assert!(s.absorbed_w_m2 >= 0.0, "negative absorbed flux {}", s.absorbed_w_m2);
                    for d in s.gradient_w_m2_per_rad {
                        finite(d, "flux gradient");
                    }
                }
            }
        }
    }
    let _ = epoch.flux_context::<f32>(AlbedoModel::Dissertation);
});
