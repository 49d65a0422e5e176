/*
 * C tests of the thermatt C ABI: dissertation cases replayed from C, and every status code's path.
 * The measured fluxes are the golden values of fixtures/dissertation/fluxes.toml (an independent Python model).
 * Built by crates/thermatt-ffi/tests/c/run.sh with -std=c99 -Wall -Wextra -Werror -pedantic and sanitizers.
 */
#include "thermatt.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int failures = 0;
static int checks = 0;

#define CHECK(cond)                                                              \
    do {                                                                         \
        ++checks;                                                                \
        if (!(cond)) {                                                           \
            ++failures;                                                          \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                        \
    } while (0)

#define CHECK_STATUS(call, expected)                                                           \
    do {                                                                                       \
        thermatt_status s_ = (call);                                                           \
        ++checks;                                                                              \
        if (s_ != (expected)) {                                                                \
            ++failures;                                                                        \
            fprintf(stderr, "%s:%d: %s returned %d (%s), expected %d\n", __FILE__, __LINE__, #call, \
                    (int)s_, thermatt_status_str((uint32_t)s_), (int)(expected));              \
        }                                                                                      \
    } while (0)

static unsigned char storage[THERMATT_CONTEXT_SIZE] THERMATT_CONTEXT_ALIGNED;
THERMATT_STATIC_ASSERT_STORAGE(storage);

static thermatt_context *fresh(void) {
    thermatt_context *ctx = NULL;
    CHECK_STATUS(thermatt_context_init(storage, sizeof storage, &ctx), THERMATT_STATUS_OK);
    CHECK(ctx != NULL);
    return ctx;
}

static double rotation_deg(const double a[4], const double b[4]) {
    double dot = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    if (dot > 1.0) dot = 1.0;
    return 2.0 * acos(dot) * 180.0 / 3.14159265358979323846;
}

/* Quaternion of the dissertation's angles, body -> orbital, via the matrix A = Rx(roll) Rz(pitch) Ry(yaw). */
static void quaternion_of(double pitch_deg, double yaw_deg, double roll_deg, double q[4]) {
    const double d = 3.14159265358979323846 / 180.0;
    double t = pitch_deg * d, p = yaw_deg * d, g = roll_deg * d;
    double a[3][3], r[3][3];
    int i, j;
    a[0][0] = cos(t) * cos(p); a[0][1] = sin(t); a[0][2] = -cos(t) * sin(p);
    a[1][0] = sin(p) * sin(g) - sin(t) * cos(p) * cos(g); a[1][1] = cos(t) * cos(g);
    a[1][2] = cos(p) * sin(g) + sin(t) * sin(p) * cos(g);
    a[2][0] = sin(p) * cos(g) + sin(t) * cos(p) * sin(g); a[2][1] = -cos(t) * sin(g);
    a[2][2] = cos(p) * cos(g) - sin(t) * sin(p) * sin(g);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) r[i][j] = a[j][i]; /* R = A^T */
    q[0] = 0.5 * sqrt(fmax(0.0, 1.0 + r[0][0] + r[1][1] + r[2][2]));
    q[1] = 0.5 * sqrt(fmax(0.0, 1.0 + r[0][0] - r[1][1] - r[2][2]));
    q[2] = 0.5 * sqrt(fmax(0.0, 1.0 - r[0][0] + r[1][1] - r[2][2]));
    q[3] = 0.5 * sqrt(fmax(0.0, 1.0 - r[0][0] - r[1][1] + r[2][2]));
    q[1] = copysign(q[1], r[2][1] - r[1][2]);
    q[2] = copysign(q[2], r[0][2] - r[2][0]);
    q[3] = copysign(q[3], r[1][0] - r[0][1]);
}

static void replay(const char *name, const thermatt_kepler *k, double u_deg, double days, const double fluxes[6],
                   double pitch, double yaw, double roll, bool lit) {
    thermatt_context *ctx = fresh();
    thermatt_solve_options opts = thermatt_solve_options_default();
    thermatt_result r;
    double q_true[4];
    opts.restarts = 200;
    CHECK_STATUS(thermatt_set_orbit_kepler(ctx, k), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_arg_latitude(ctx, u_deg), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_sun_equinox(ctx, days), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_sensors_preset(ctx, THERMATT_PRESET_CUBESAT6), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_push_fluxes(ctx, fluxes, 6), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_solve(ctx, &opts), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_get_result(ctx, &r), THERMATT_STATUS_OK);
    CHECK(r.sensor_count == 6);
    CHECK(r.yaw_observable == lit);
    CHECK(r.in_shadow == !lit);
    if (lit) {
        quaternion_of(pitch, yaw, roll, q_true);
        /* 0.01 deg: issue 4's replay tolerance; the golden fluxes agree with ours to 1e-10 W/m^2. */
        CHECK(rotation_deg(r.quaternion_wxyz, q_true) < 0.01);
    } else {
        CHECK(fabs(r.pitch_deg - pitch) < 0.01 && fabs(r.roll_deg - roll) < 0.01 && r.yaw_deg == 0.0);
        /* Yaw is held in shadow: no sigma for it. */
        CHECK(r.confidence.sigma_deg[1] == 0.0);
    }
    /* Unweighted: the bound and verdict use sigma estimated from the residual. */
    CHECK(r.confidence.assessed && !r.confidence.weighted && r.confidence.has_bound);
    CHECK(r.confidence.likelihood_ratios[0] == 1.0);
    CHECK(r.cost_w2_m4 >= 0.0 && r.cost_w2_m4 < 1e-6);
    printf("case %s: (%.4f, %.4f, %.4f) deg, J = %.3g, %u descents\n", name, r.pitch_deg, r.yaw_deg, r.roll_deg,
           r.cost_w2_m4, r.restarts);
}

/* Issue 12: the weighted fit, its bound and the verdict. Case 2.1's golden fluxes with a deterministic +-1 %
 * perturbation (the size of the 1 % noise model), so the truth basin is right and the rival (146 deg away,
 * J = 4e5 W^2/m^4 noise-free) is implausible. */
static void weighted(const thermatt_kepler *k, const double q21[6]) {
    thermatt_context *ctx = fresh();
    thermatt_solve_options opts = thermatt_solve_options_default();
    thermatt_result r;
    double q[6], q_true[4];
    const double dq[6] = {0.01, -0.01, 0.005, -0.005, 0.01, -0.01};
    unsigned i;
    const thermatt_confidence *c = &r.confidence;
    opts.restarts = 200;
    for (i = 0; i < 6; ++i) q[i] = q21[i] * (1.0 + dq[i]);
    CHECK_STATUS(thermatt_set_orbit_kepler(ctx, k), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_arg_latitude(ctx, 81.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_sun_equinox(ctx, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_sensors_preset(ctx, THERMATT_PRESET_CUBESAT6), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_push_fluxes(ctx, q, 6), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.01, 0.5, THERMATT_LOSS_LEAST_SQUARES, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_solve(ctx, &opts), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_get_result(ctx, &r), THERMATT_STATUS_OK);
    CHECK(c->assessed && c->weighted && c->has_bound);
    CHECK(c->confident && c->doubt == (uint32_t)THERMATT_DOUBT_NONE && c->plausible_rivals == 0);
    for (i = 0; i < 3; ++i) CHECK(c->sigma_deg[i] > 0.0 && c->sigma_deg[i] < 5.0);
    CHECK(c->total_sigma_deg > 0.0 && c->condition >= 1.0 && c->weak_sigma_deg <= c->total_sigma_deg);
    CHECK(fabs(c->weak_axis_body[0] * c->weak_axis_body[0] + c->weak_axis_body[1] * c->weak_axis_body[1] +
               c->weak_axis_body[2] * c->weak_axis_body[2] - 1.0) < 1e-9);
    CHECK(r.candidate_count >= 1 && c->likelihood_ratios[0] == 1.0);
    for (i = 1; i < r.candidate_count; ++i) CHECK(c->likelihood_ratios[i] < 1e-3 && c->weighted_costs[i] > c->weighted_costs[0]);
    quaternion_of(50.0, 50.0, 50.0, q_true);
    /* The error must be inside 5 predicted sigma (the confident-wrong criterion). */
    CHECK(rotation_deg(r.quaternion_wxyz, q_true) < 5.0 * c->total_sigma_deg);
    printf("case 2.1 weighted: sigma (%.3f, %.3f, %.3f) deg, total %.3f deg, condition %.1f, J_w/dof %.2f, error %.3f deg\n",
           c->sigma_deg[0], c->sigma_deg[1], c->sigma_deg[2], c->total_sigma_deg, c->condition, c->cost_per_dof,
           rotation_deg(r.quaternion_wxyz, q_true));

    /* The noise model understating the noise tenfold: the fit is flagged poor, never confident. */
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.001, 0.05, THERMATT_LOSS_LEAST_SQUARES, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_solve(ctx, &opts), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_get_result(ctx, &r), THERMATT_STATUS_OK);
    CHECK(!c->confident && c->doubt == (uint32_t)THERMATT_DOUBT_POOR_FIT && c->cost_per_dof > 4.0);

    /* Huber runs and reports a weighted verdict. */
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.01, 0.5, THERMATT_LOSS_HUBER, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_solve(ctx, &opts), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_get_result(ctx, &r), THERMATT_STATUS_OK);
    CHECK(c->assessed && c->weighted && c->has_bound);

    /* Back to the unweighted fit: sigma from the residual. */
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.0, 0.0, THERMATT_LOSS_LEAST_SQUARES, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_solve(ctx, &opts), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_get_result(ctx, &r), THERMATT_STATUS_OK);
    CHECK(c->assessed && !c->weighted && c->sigma_hat_w_m2 > 0.0);

    /* Status paths of the setter. */
    CHECK_STATUS(thermatt_set_noise_model(NULL, 0.01, 0.5, 0u, 0.0), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_set_noise_model(ctx, -0.01, 0.5, 0u, 0.0), THERMATT_STATUS_OUT_OF_RANGE);
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.01, 0.0, 0u, 0.0), THERMATT_STATUS_OUT_OF_RANGE);
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.01, 0.5, 1u, -1.0), THERMATT_STATUS_OUT_OF_RANGE);
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.0, 0.0, 2u, 0.0), THERMATT_STATUS_OUT_OF_RANGE);
    CHECK_STATUS(thermatt_set_noise_model(ctx, nan(""), 0.5, 0u, 0.0), THERMATT_STATUS_NON_FINITE);
    CHECK_STATUS(thermatt_set_noise_model(ctx, 0.01, 0.5, 7u, 0.0), THERMATT_STATUS_UNKNOWN_VALUE);
}

static void status_paths(void) {
    thermatt_context *ctx = NULL;
    thermatt_result r;
    thermatt_kepler k = {500.0, 500.0, 30.0, 20.0, 0.0};
    thermatt_kepler bad = {600.0, 400.0, 30.0, 20.0, 0.0};
    thermatt_sensor zero = {{0.0, 0.0, 0.0}, 0.9, 0.9};
    thermatt_sensor hot = {{1.0, 0.0, 0.0}, 1.5, 0.9};
    thermatt_sensor plane[3] = {{{1, 0, 0}, 0.9, 0.9}, {{0, 1, 0}, 0.9, 0.9}, {{-1, 0, 0}, 0.9, 0.9}};
    double six[6] = {1, 2, 3, 4, 5, 6};
    double nan6[6] = {1, 2, 3, 4, 5, 6};
    double neg6[6] = {1, 2, 3, 4, -5, 6};
    static unsigned char big[THERMATT_CONTEXT_SIZE + 16] THERMATT_CONTEXT_ALIGNED;
    unsigned i;
    nan6[2] = nan("");

    /* init: NULLs, size, alignment; nothing written on failure */
    CHECK_STATUS(thermatt_context_init(NULL, sizeof storage, &ctx), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_context_init(storage, sizeof storage, NULL), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_context_init(storage, 8, &ctx), THERMATT_STATUS_STORAGE_TOO_SMALL);
    CHECK_STATUS(thermatt_context_init(big + 1, THERMATT_CONTEXT_SIZE, &ctx), THERMATT_STATUS_STORAGE_MISALIGNED);
    CHECK(ctx == NULL);
    CHECK(thermatt_context_size() == THERMATT_CONTEXT_SIZE);

    /* uninitialised storage */
    memset(big, 0, sizeof big);
    CHECK_STATUS(thermatt_set_sun_equinox((thermatt_context *)(void *)big, 0.0), THERMATT_STATUS_NOT_INITIALISED);

    ctx = fresh();
    /* NULL arguments */
    CHECK_STATUS(thermatt_set_orbit_kepler(NULL, &k), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_set_orbit_kepler(ctx, NULL), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_set_orbit_tle(ctx, NULL, "2"), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_set_utc(ctx, NULL), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_set_sensors(ctx, NULL, 3), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_push_fluxes(ctx, NULL, 6), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_solve(NULL, NULL), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_get_result(ctx, NULL), THERMATT_STATUS_NULL_POINTER);
    CHECK_STATUS(thermatt_get_result(NULL, &r), THERMATT_STATUS_NULL_POINTER);

    /* wrong order */
    CHECK_STATUS(thermatt_push_fluxes(ctx, six, 6), THERMATT_STATUS_WRONG_ORDER);
    CHECK_STATUS(thermatt_solve(ctx, NULL), THERMATT_STATUS_WRONG_ORDER);
    r.pitch_deg = 123.0;
    CHECK_STATUS(thermatt_get_result(ctx, &r), THERMATT_STATUS_NO_RESULT);
    CHECK(r.pitch_deg == 123.0);

    /* bad values */
    CHECK_STATUS(thermatt_set_orbit_kepler(ctx, &bad), THERMATT_STATUS_BAD_ORBIT);
    bad.raan_deg = nan("");
    CHECK_STATUS(thermatt_set_orbit_kepler(ctx, &bad), THERMATT_STATUS_NON_FINITE);
    CHECK_STATUS(thermatt_set_arg_latitude(ctx, INFINITY), THERMATT_STATUS_NON_FINITE);
    CHECK_STATUS(thermatt_set_sun_equinox(ctx, nan("")), THERMATT_STATUS_NON_FINITE);
    CHECK_STATUS(thermatt_set_utc(ctx, "2026-13-45T99:00:00Z"), THERMATT_STATUS_BAD_TIME);
    CHECK_STATUS(thermatt_set_orbit_tle(ctx, "1 garbage", "2 garbage"), THERMATT_STATUS_BAD_TLE);
    CHECK_STATUS(thermatt_set_sensors_preset(ctx, 42u), THERMATT_STATUS_UNKNOWN_VALUE);
    CHECK_STATUS(thermatt_set_sensors(ctx, &zero, 1), THERMATT_STATUS_OUT_OF_RANGE);
    CHECK_STATUS(thermatt_set_sensors(ctx, &hot, 1), THERMATT_STATUS_OUT_OF_RANGE);
    CHECK_STATUS(thermatt_set_sensors(ctx, plane, 0), THERMATT_STATUS_WRONG_SENSOR_COUNT);
    CHECK_STATUS(thermatt_set_sensors(ctx, plane, THERMATT_MAX_SENSORS + 1), THERMATT_STATUS_WRONG_SENSOR_COUNT);

    /* wrong sensor counts, NaN and negative fluxes */
    CHECK_STATUS(thermatt_set_sensors_preset(ctx, THERMATT_PRESET_CUBESAT6), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_push_fluxes(ctx, six, 5), THERMATT_STATUS_WRONG_SENSOR_COUNT);
    CHECK_STATUS(thermatt_push_fluxes(ctx, nan6, 6), THERMATT_STATUS_NON_FINITE);
    CHECK_STATUS(thermatt_push_fluxes(ctx, neg6, 6), THERMATT_STATUS_NEGATIVE_FLUX);

    /* normals that span a plane */
    CHECK_STATUS(thermatt_set_orbit_kepler(ctx, &k), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_arg_latitude(ctx, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_sun_equinox(ctx, 0.0), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_set_sensors(ctx, plane, 3), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_push_fluxes(ctx, six, 3), THERMATT_STATUS_OK);
    CHECK_STATUS(thermatt_solve(ctx, NULL), THERMATT_STATUS_SENSORS_DO_NOT_SPAN);

    /* every status has a distinct static description */
    for (i = 0; i <= (unsigned)THERMATT_STATUS_SELF_CHECK_FAILED; ++i) {
        const char *s = thermatt_status_str(i);
        CHECK(s != NULL && strlen(s) > 0);
        if (i > 0) CHECK(strcmp(s, thermatt_status_str(i - 1)) != 0);
    }
    CHECK(strcmp(thermatt_status_str(9999u), "unknown status code") == 0);
    CHECK(strcmp(thermatt_status_str((uint32_t)THERMATT_STATUS_SELF_CHECK_FAILED + 1u), "unknown status code") == 0);
}

int main(int argc, char **argv) {
    (void)argc;
    (void)argv;
    thermatt_kepler case1 = {500.0, 500.0, 30.0, 20.0, 0.0};
    thermatt_kepler case2 = {400.0, 600.0, 40.0, 50.0, 60.0};
    const double q11[6] = {480.04530407637316, 959.0643664905607, 202.97440373430646,
                           263.27174634399057, 491.13514250296885, 979.058855972016};
    const double q21[6] = {4.40682497490153, 25.87327353279583, 111.35223927903654,
                           578.8728566055066, 1148.7632243840987, 773.4668826664978};
    const double q22[6] = {0.0, 55.97708860947601, 83.035819697878,
                           173.3916924717155, 56.84480947792891, 33.324124438001625};
    replay("1.1", &case1, 0.0, 0.0, q11, 20.0, 70.0, 10.0, true);
    replay("2.1", &case2, 81.0, 0.0, q21, 50.0, 50.0, 50.0, true);
    replay("2.2", &case2, 147.0, 0.0, q22, 74.0, 27.0, 89.0, false);
    weighted(&case2, q21);
    status_paths();
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures == 0 ? 0 : 1;
}
