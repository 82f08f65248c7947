// The servo rates a run may ask for (--servo-rate, a session recording's servo_rate_hz):
// those a device may report (servo_loop.cpp), from 1 Hz. A rate of inf Hz made every
// tick's period 0; one of 1e300 Hz asked for 1.7e298 ticks a frame.
#pragma once

namespace sb::app {

constexpr double SERVO_RATE_MIN_HZ = 1, SERVO_RATE_MAX_HZ = 100000;
constexpr const char* SERVO_RATE_RANGE = "the servo rate must be from 1 to 100000 Hz";
inline bool servo_rate_ok(double hz) { return hz >= SERVO_RATE_MIN_HZ && hz <= SERVO_RATE_MAX_HZ; }

}  // namespace sb::app
