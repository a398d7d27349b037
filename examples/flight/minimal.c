/* The smallest flight caller: one init, one step. Linked with -Wl,--gc-sections, what is left
 * of liblyra_flight.a is what these two entry points can reach (flight/tests/c_abi.rs lists it
 * with nm and checks it against flight/ALLOWED_SYMBOLS). */
#include "lyra_flight.h"

static LyraFlightConfig config;
static LyraFlightState state;
static LyraFlightMeasurements measurements;
static LyraFlightCommands commands;

int main(void) {
    LyraFlightStatus status = lyra_flight_init(&config, &state);
    if (status.code == LYRA_FLIGHT_OK) {
        status = lyra_flight_step(&state, &measurements, 0.0, &commands);
    }
    return status.code;
}
