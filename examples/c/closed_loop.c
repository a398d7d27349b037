/* A closed loop in plain C over lyra's native API (ffi/include/lyra.h): the default controller
 * (quaternion law) and the default plant (rigid body with three wheels, starting 90 deg off),
 * sampled at 0.1 s for 600 s. Prints the final state; exits 1 if the loop did not converge.
 *
 *   cc -O2 -I ffi/include examples/c/closed_loop.c -L target/release -llyra_ffi -lm -o closed_loop
 *   LD_LIBRARY_PATH=target/release ./closed_loop
 */
#include <math.h>
#include <stdio.h>

#include "lyra.h"

static int check(LyraStatus s, const char *what) {
    if (s != LYRA_OK) {
        fprintf(stderr, "%s failed (%d): %s\n", what, (int)s, lyra_last_error());
        return 1;
    }
    return 0;
}

int main(void) {
    LyraControllerConfig cc = lyra_controller_default_config();
    LyraPlantConfig pc = lyra_plant_default_config();
    LyraController *ctrl = NULL;
    LyraPlant *plant = NULL;
    if (check(lyra_controller_create(&cc, &ctrl), "lyra_controller_create")) return 2;
    if (check(lyra_plant_create(&pc, &plant), "lyra_plant_create")) return 2;

    /* A bad configuration is refused with a message naming the field. */
    LyraControllerConfig bad = cc;
    bad.k_w = -1.0;
    LyraController *never = NULL;
    if (lyra_controller_create(&bad, &never) != LYRA_INVALID_ARGUMENT || never != NULL) return 3;
    printf("refused: %s\n", lyra_last_error());

    LyraBodyState state = pc.initial;
    LyraControllerOutput out;
    double first_error = -1.0;
    for (int k = 0; k < 6000; ++k) {
        if (check(lyra_controller_step(ctrl, &state, NULL, NULL, NULL, NULL, &out), "lyra_controller_step")) return 2;
        if (k == 0) first_error = out.err_angle;
        if (k == 100) /* t = 10 s, mid-slew: the test compares this line with lyra run */
            printf("t10 %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", state.q[0], state.q[1],
                   state.q[2], state.q[3], state.w[0], state.w[1], state.w[2], state.h[0], state.h[1], state.h[2]);
        if (check(lyra_plant_step(plant, 0.1, out.hdot, NULL, &state), "lyra_plant_step")) return 2;
    }
    if (check(lyra_controller_step(ctrl, &state, NULL, NULL, NULL, NULL, &out), "lyra_controller_step")) return 2;
    printf("lyra %s: error %.6f rad -> %.3e rad after 600 s\n", lyra_version(), first_error, out.err_angle);
    printf("final q %.17g %.17g %.17g %.17g\n", state.q[0], state.q[1], state.q[2], state.q[3]);
    printf("final w %.17g %.17g %.17g\n", state.w[0], state.w[1], state.w[2]);
    printf("final h %.17g %.17g %.17g\n", state.h[0], state.h[1], state.h[2]);
    lyra_controller_destroy(ctrl);
    lyra_plant_destroy(plant);
    return (first_error > 1.5 && out.err_angle < 1e-3) ? 0 : 1;
}
