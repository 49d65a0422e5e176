/* Minimal Cortex-M4F program that links libthermatt_ffi.a (thumbv7em-none-eabihf): proves the archive resolves
 * against newlib/nosys with the hard-float ABI. Not run; linked by crates/thermatt-ffi/tests/c/run.sh. */
#include "thermatt.h"

static unsigned char storage[THERMATT_CONTEXT_SIZE] THERMATT_CONTEXT_ALIGNED;
THERMATT_STATIC_ASSERT_STORAGE(storage);

int main(void) {
    thermatt_context *ctx = 0;
    thermatt_kepler k = {500.0, 500.0, 30.0, 20.0, 0.0};
    const double q[6] = {480.0, 959.1, 203.0, 263.3, 491.1, 979.1};
    thermatt_solve_options o = thermatt_solve_options_default();
    thermatt_result r;
    o.restarts = 10;
    if (thermatt_context_init(storage, sizeof storage, &ctx) != THERMATT_STATUS_OK) return 1;
    (void)thermatt_set_orbit_kepler(ctx, &k);
    (void)thermatt_set_arg_latitude(ctx, 0.0);
    (void)thermatt_set_sun_equinox(ctx, 0.0);
    (void)thermatt_set_sensors_preset(ctx, THERMATT_PRESET_CUBESAT6);
    (void)thermatt_push_fluxes(ctx, q, 6);
    (void)thermatt_solve(ctx, &o);
    return thermatt_get_result(ctx, &r) == THERMATT_STATUS_OK ? 0 : 2;
}
