/*
 * C test of the temperature pipeline: the case-2 orbit pass (fixtures/passes/case2-orbit.toml) simulated by
 * `thermatt simulate-pass` into DIR/temperatures.csv and DIR/truth.csv, replayed through the C ABI:
 * thermocouple temperatures -> online IHCP -> attitude, estimated every 10 s. Checks the sunlit p95 rotation error
 * against the host end-to-end tolerance (issue 6: <= 3 deg), yaw flagged in shadow, and an open thermocouple
 * (NaN readings on one channel) excluded with its reason while estimation goes on.
 * Usage: test_pipeline DIR
 */
#include "thermatt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ROWS 6000
#define PI 3.14159265358979323846

static unsigned char ctx_storage[THERMATT_CONTEXT_SIZE] THERMATT_CONTEXT_ALIGNED;
static unsigned char pipe_storage[THERMATT_PIPELINE_SIZE] THERMATT_CONTEXT_ALIGNED;
THERMATT_STATIC_ASSERT_STORAGE(ctx_storage);

static double temps[MAX_ROWS][6];
static double times[MAX_ROWS];
static int shadow[MAX_ROWS];
static double truth_deg[MAX_ROWS][3];
static double errors[MAX_ROWS];

static int failures = 0, checks = 0;
#define CHECK(cond)                                                                  \
    do {                                                                             \
        ++checks;                                                                    \
        if (!(cond)) {                                                               \
            ++failures;                                                              \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                            \
    } while (0)

static int read_csv(const char *path, int want_truth) {
    char line[512];
    int n = 0;
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    while (fgets(line, sizeof line, f) && n < MAX_ROWS) {
        double v[11];
        if (line[0] == '#' || line[0] == 't') continue;
        if (want_truth) {
            if (sscanf(line, "%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4]) != 5) continue;
            truth_deg[n][0] = v[1];
            truth_deg[n][1] = v[2];
            truth_deg[n][2] = v[3];
            shadow[n] = (int)v[4];
        } else {
            if (sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6]) != 7)
                continue;
            times[n] = v[0];
            memcpy(temps[n], &v[1], sizeof temps[n]);
        }
        ++n;
    }
    fclose(f);
    return n;
}

static void quaternion_of(const double deg[3], double q[4]) {
    double t = deg[0] * PI / 180, p = deg[1] * PI / 180, g = deg[2] * PI / 180, a[3][3], r[3][3];
    int i, j;
    a[0][0] = cos(t) * cos(p); a[0][1] = sin(t); a[0][2] = -cos(t) * sin(p);
    a[1][0] = sin(p) * sin(g) - sin(t) * cos(p) * cos(g); a[1][1] = cos(t) * cos(g);
    a[1][2] = cos(p) * sin(g) + sin(t) * sin(p) * cos(g);
    a[2][0] = sin(p) * cos(g) + sin(t) * cos(p) * sin(g); a[2][1] = -cos(t) * sin(g);
    a[2][2] = cos(p) * cos(g) - sin(t) * sin(p) * sin(g);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) r[i][j] = a[j][i];
    q[0] = 0.5 * sqrt(fmax(0.0, 1.0 + r[0][0] + r[1][1] + r[2][2]));
    q[1] = copysign(0.5 * sqrt(fmax(0.0, 1.0 + r[0][0] - r[1][1] - r[2][2])), r[2][1] - r[1][2]);
    q[2] = copysign(0.5 * sqrt(fmax(0.0, 1.0 - r[0][0] + r[1][1] - r[2][2])), r[0][2] - r[2][0]);
    q[3] = copysign(0.5 * sqrt(fmax(0.0, 1.0 - r[0][0] - r[1][1] + r[2][2])), r[1][0] - r[0][1]);
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    char path[1024];
    int rows, truth_rows, k, n_sunlit = 0, n_shadow_flagged = 0, n_shadow = 0, excluded_nan = 0, estimates = 0;
    thermatt_context *ctx = NULL;
    thermatt_pipeline *pl = NULL;
    thermatt_kepler orbit = {400.0, 600.0, 40.0, 50.0, 60.0};
    thermatt_channel ch[6] = {{THERMATT_PLATE_DRTP1, {1, 0, 0}}, {THERMATT_PLATE_DRTP1, {0, 1, 0}},
                              {THERMATT_PLATE_DRTP1, {0, 0, 1}}, {THERMATT_PLATE_DRTP1, {-1, 0, 0}},
                              {THERMATT_PLATE_DRTP1, {0, -1, 0}}, {THERMATT_PLATE_DRTP1, {0, 0, -1}}};
    thermatt_pipeline_config cfg = thermatt_pipeline_config_default(1.0, 0.05);
    thermatt_result r;
    if (argc != 2) {
        fprintf(stderr, "usage: %s DIR\n", argv[0]);
        return 2;
    }
    snprintf(path, sizeof path, "%s/temperatures.csv", argv[1]);
    rows = read_csv(path, 0);
    snprintf(path, sizeof path, "%s/truth.csv", argv[1]);
    truth_rows = read_csv(path, 1);
    CHECK(rows > 1000 && rows == truth_rows);

    CHECK(thermatt_context_init(ctx_storage, sizeof ctx_storage, &ctx) == THERMATT_STATUS_OK);
    CHECK(thermatt_set_orbit_kepler(ctx, &orbit) == THERMATT_STATUS_OK);
    CHECK(thermatt_set_arg_latitude(ctx, 0.0) == THERMATT_STATUS_OK);
    CHECK(thermatt_set_sun_equinox(ctx, 0.0) == THERMATT_STATUS_OK);

    /* wrong order and bad arguments first */
    CHECK(thermatt_pipeline_init(pipe_storage, sizeof pipe_storage, ctx, ch, 2, &cfg, &pl) ==
          THERMATT_STATUS_WRONG_SENSOR_COUNT);
    CHECK(thermatt_pipeline_init(pipe_storage, 16, ctx, ch, 6, &cfg, &pl) == THERMATT_STATUS_STORAGE_TOO_SMALL);
    cfg.future_steps = 0;
    CHECK(thermatt_pipeline_init(pipe_storage, sizeof pipe_storage, ctx, ch, 6, &cfg, &pl) ==
          THERMATT_STATUS_OUT_OF_RANGE);
    cfg.future_steps = 10;
    ch[0].plate = 7;
    CHECK(thermatt_pipeline_init(pipe_storage, sizeof pipe_storage, ctx, ch, 6, &cfg, &pl) ==
          THERMATT_STATUS_UNKNOWN_VALUE);
    ch[0].plate = THERMATT_PLATE_DRTP1;
    CHECK(pl == NULL);
    CHECK(thermatt_pipeline_init(pipe_storage, sizeof pipe_storage, ctx, ch, 6, &cfg, &pl) == THERMATT_STATUS_OK);
    CHECK(thermatt_estimate(pl, NAN) == THERMATT_STATUS_NOT_READY);
    CHECK(thermatt_pipeline_get_result(pl, &r) == THERMATT_STATUS_NO_RESULT);
    CHECK(thermatt_push_temperatures(pl, 0.0, temps[0], 5) == THERMATT_STATUS_WRONG_SENSOR_COUNT);
    CHECK(thermatt_push_temperatures(pl, NAN, temps[0], 6) == THERMATT_STATUS_NON_FINITE);

    for (k = 0; k < rows; ++k) {
        double t[6];
        memcpy(t, temps[k], sizeof t);
        /* An open thermocouple on +Z (index 2) for 200 s mid-pass. */
        if (times[k] >= 3000.0 && times[k] < 3200.0) t[2] = NAN;
        CHECK(thermatt_push_temperatures(pl, times[k], t, 6) == THERMATT_STATUS_OK);
        if (k >= 60 && k % 10 == 0) {
            thermatt_status s = thermatt_estimate(pl, NAN);
            int row;
            double q_true[4], dot;
            if (s != THERMATT_STATUS_OK) {
                CHECK(s == THERMATT_STATUS_NOT_READY || s == THERMATT_STATUS_NOT_ENOUGH_SENSORS);
                continue;
            }
            CHECK(thermatt_pipeline_get_result(pl, &r) == THERMATT_STATUS_OK);
            CHECK(isfinite(r.pitch_deg) && isfinite(r.yaw_deg) && isfinite(r.roll_deg) && isfinite(r.cost_w2_m4));
            /* every estimate carries its verdict; a bound has a positive, finite total 1-sigma */
            CHECK(r.confidence.assessed && !r.confidence.weighted);
            CHECK(!r.confidence.has_bound || (isfinite(r.confidence.total_sigma_deg) && r.confidence.total_sigma_deg > 0.0));
            CHECK(!r.confidence.confident || r.confidence.has_bound);
            ++estimates;
            row = (int)floor(r.t_s + 0.5);
            if (row < 0 || row >= truth_rows) continue;
            if (times[k] >= 3010.0 && times[k] < 3200.0 && r.exclusions[2] == THERMATT_EXCLUSION_NON_FINITE) {
                ++excluded_nan;
            }
            if (shadow[row]) {
                ++n_shadow;
                if (!r.yaw_observable) ++n_shadow_flagged;
                continue;
            }
            quaternion_of(truth_deg[row], q_true);
            dot = fabs(q_true[0] * r.quaternion_wxyz[0] + q_true[1] * r.quaternion_wxyz[1] +
                       q_true[2] * r.quaternion_wxyz[2] + q_true[3] * r.quaternion_wxyz[3]);
            errors[n_sunlit++] = 2.0 * acos(fmin(1.0, dot)) * 180.0 / PI;
        }
    }
    qsort(errors, (size_t)n_sunlit, sizeof errors[0], cmp);
    {
        double p95 = n_sunlit ? errors[(int)(0.95 * (n_sunlit - 1))] : 1e9;
        printf("pipeline: %d estimates, %d sunlit (p50 %.2f deg, p95 %.2f deg), %d shadow (%d yaw-flagged), "
               "open thermocouple excluded in %d estimates\n",
               estimates, n_sunlit, n_sunlit ? errors[n_sunlit / 2] : 0.0, p95, n_shadow, n_shadow_flagged,
               excluded_nan);
        /* Issue 6's end-to-end target on this pass (the host run gives 2.7 deg). */
        CHECK(n_sunlit > 200 && p95 <= 3.0);
    }
    CHECK(n_shadow > 50 && n_shadow_flagged == n_shadow);
    CHECK(excluded_nan >= 15);
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures == 0 ? 0 : 1;
}
