/* A flight loop in C: lyra-flight's step (liblyra_flight.a) commanding lyra's C plant
 * (liblyra_ffi.so, ffi/include/lyra.h), one control sample per period, as `lyra run` flies the
 * same scenario. `lyra flight-config SCENARIO --out DIR` writes the two configuration files
 * this is compiled with (examples/flight/run.sh does it all).
 *
 * Writes OUT.csv with `lyra run`'s columns t, q_*, w_*, h_* and h_wheel_* at its rows
 * (every `[output] every`-th sample and the last). The wheels are along the body axes, so each
 * wheel's momentum is a component of h, and the plant takes the commanded Ḣ whole.
 *
 * `flight_loop OUT.csv mekf` flies on the library's MEKF instead of the true state: each step
 * brings a gyro sample (the plant's rate) and, every other step, a star-tracker sample of the
 * attitude one period earlier, arriving late. Compiled with -DLYRA_STEP_COST and run under
 * valgrind's callgrind, every 10th step's instructions are dumped alone
 * (scripts/flight-step-instructions.sh). */
#include <stdio.h>
#include <string.h>
#include "lyra.h"
#include "lyra_flight.h"
#ifdef LYRA_STEP_COST
#include <valgrind/callgrind.h>
#endif

void lyra_example_config(LyraFlightConfig *c);
void lyra_example_plant(LyraPlantConfig *p);
extern const double lyra_example_period;
extern const unsigned long lyra_example_samples;
extern const unsigned long lyra_example_every;

/* Caller-owned memory: the library keeps nothing of its own. */
static LyraFlightState state;

/* The MEKF's noise model and start: a 0.005°/√h gyro, its start at the true attitude. */
static void use_mekf(LyraFlightConfig *c, const LyraBodyState *initial) {
    int i;
    c->estimator.kind = LYRA_FLIGHT_KNOWLEDGE_MEKF;
    c->estimator.arw = 1.45e-6;
    c->estimator.rrw = 1e-9;
    for (i = 0; i < 4; i++) c->estimator.q0[i] = initial->q[i];
    c->estimator.attitude_sigma = 1e-4;
    c->estimator.bias_sigma = 1e-6;
}

static void row(FILE *out, double t, const LyraBodyState *s) {
    int i;
    fprintf(out, "%.17g", t);
    for (i = 0; i < 4; i++) fprintf(out, ",%.17g", s->q[i]);
    for (i = 0; i < 3; i++) fprintf(out, ",%.17g", s->w[i]);
    for (i = 0; i < 3; i++) fprintf(out, ",%.17g", s->h[i]);
    for (i = 0; i < 3; i++) fprintf(out, ",%.17g", s->h[i]);
    fputc('\n', out);
}

int main(int argc, char **argv) {
    LyraFlightConfig config;
    LyraPlantConfig plant_config = lyra_plant_default_config();
    LyraPlant *plant = NULL;
    LyraFlightMeasurements measured = {0};
    LyraFlightCommands commands;
    LyraFlightStatus status;
    LyraBodyState body, before;
    FILE *out;
    unsigned long k;
    int i, mekf;

    if (argc < 2 || argc > 3 || (argc == 3 && strcmp(argv[2], "mekf") != 0)) {
        fprintf(stderr, "usage: %s OUT.csv [mekf]\n", argv[0]);
        return 2;
    }
    mekf = argc == 3;
    lyra_example_config(&config);
    lyra_example_plant(&plant_config);
    if (mekf) use_mekf(&config, &plant_config.initial);
    status = lyra_flight_init(&config, &state);
    if (status.code != LYRA_FLIGHT_OK) {
        fprintf(stderr, "lyra_flight_init: code %d at %s[%d]\n", status.code, status.field,
                status.index);
        return 2;
    }
    if (lyra_plant_create(&plant_config, &plant) != LYRA_OK) {
        fprintf(stderr, "lyra_plant_create: %s\n", lyra_last_error());
        return 2;
    }
    out = fopen(argv[1], "w");
    if (out == NULL) {
        perror(argv[1]);
        return 1;
    }
    fprintf(out, "t,q_w,q_x,q_y,q_z,w_x,w_y,w_z,h_x,h_y,h_z,h_wheel_1,h_wheel_2,h_wheel_3\n");
    body = before = plant_config.initial;
    for (k = 0; k <= lyra_example_samples; k++) {
        double t = (double)k * lyra_example_period;
        for (i = 0; i < 4; i++) measured.q[i] = body.q[i];
        for (i = 0; i < 3; i++) {
            measured.w[i] = body.w[i];
            measured.wheel_momentum[i] = body.h[i];
        }
        if (mekf && k > 0) {
            measured.gyro_count = 1;
            measured.gyro[0].t = t;
            for (i = 0; i < 3; i++) measured.gyro[0].rate[i] = body.w[i];
            measured.tracker_count = k % 2;
            measured.trackers[0].valid = 1;
            measured.trackers[0].epoch = t - lyra_example_period;
            measured.trackers[0].arrival = t;
            for (i = 0; i < 4; i++) measured.trackers[0].q[i] = before.q[i];
            for (i = 0; i < 9; i++) measured.trackers[0].covariance[i] = i % 4 == 0 ? 6.25e-10 : 0.0;
        }
        before = body;
#ifdef LYRA_STEP_COST
        if (k % 10 == 0) CALLGRIND_ZERO_STATS;
#endif
        status = lyra_flight_step(&state, &measured, t, &commands);
#ifdef LYRA_STEP_COST
        if (k % 10 == 0) CALLGRIND_DUMP_STATS;
#endif
        if (status.code != LYRA_FLIGHT_OK) {
            fprintf(stderr, "lyra_flight_step at t = %g: code %d at %s[%d]\n", t, status.code,
                    status.field, status.index);
            return 1;
        }
        if (k % lyra_example_every == 0 || k == lyra_example_samples) row(out, t, &body);
        if (k == lyra_example_samples) break;
        if (lyra_plant_step(plant, lyra_example_period, commands.hdot, NULL, &body) != LYRA_OK) {
            fprintf(stderr, "lyra_plant_step at t = %g: %s\n", t, lyra_last_error());
            return 1;
        }
    }
    lyra_plant_destroy(plant);
    return fclose(out) == 0 ? 0 : 1;
}
