/* A flight loop in C: lyra-flight's step (liblyra_flight.a) commanding lyra's C plant
 * (liblyra_ffi.so, ffi/include/lyra.h), one control sample per period, as `lyra run` flies the
 * same scenario. `lyra flight-config SCENARIO --out DIR` writes the two configuration files
 * this is compiled with (examples/flight/run.sh does it all).
 *
 * Writes OUT.csv with `lyra run`'s columns t, q_*, w_*, h_* and h_wheel_* at its rows
 * (every `[output] every`-th sample and the last). The wheels are along the body axes, so each
 * wheel's momentum is a component of h, and the plant takes the commanded Ḣ whole. */
#include <stdio.h>
#include "lyra.h"
#include "lyra_flight.h"

void lyra_example_config(LyraFlightConfig *c);
void lyra_example_plant(LyraPlantConfig *p);
extern const double lyra_example_period;
extern const unsigned long lyra_example_samples;
extern const unsigned long lyra_example_every;

/* Caller-owned memory: the library keeps nothing of its own. */
static LyraFlightState state;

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
    LyraBodyState body;
    FILE *out;
    unsigned long k;
    int i;

    if (argc != 2) {
        fprintf(stderr, "usage: %s OUT.csv\n", argv[0]);
        return 2;
    }
    lyra_example_config(&config);
    status = lyra_flight_init(&config, &state);
    if (status.code != LYRA_FLIGHT_OK) {
        fprintf(stderr, "lyra_flight_init: code %d at %s[%d]\n", status.code, status.field,
                status.index);
        return 2;
    }
    lyra_example_plant(&plant_config);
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
    body = plant_config.initial;
    for (k = 0; k <= lyra_example_samples; k++) {
        double t = (double)k * lyra_example_period;
        for (i = 0; i < 4; i++) measured.q[i] = body.q[i];
        for (i = 0; i < 3; i++) {
            measured.w[i] = body.w[i];
            measured.wheel_momentum[i] = body.h[i];
        }
        status = lyra_flight_step(&state, &measured, t, &commands);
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
