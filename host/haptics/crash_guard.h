// Fail safe on crashes: when the process is about to die (a fatal signal, or
// std::terminate after an exception escaped a noexcept plugin method), command zero force
// through every open device that offers sb.device.emergency_stop.v1, then let the
// process die as it would have.
//
// The open devices sit in a fixed-size table of atomics (no allocation, no locks), so the
// handlers may walk it from any thread at any moment. Devices are registered right after
// open() and unregistered right before close(). The handlers:
//   - SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT: zero every device, write one line to
//     stderr (write(2)), restore the disposition that was there before (the default
//     action, or a sanitizer's reporter) and raise the signal again;
//   - std::terminate: zero every device, then the previous terminate handler (the
//     runtime's prints the exception and aborts; SIGABRT zeroes again, harmlessly).
// A handler needs a stack to run on: the thread that installs the handlers and every
// servo thread (the loop's own, and a device's own from its first tick) get an alternate
// signal stack, so a stack overflow there is still handled.
// Limits: a stack overflow on any other thread (render, workers, a driver's helper
// threads) dies without the handler; so does one on a device thread when all
// THREAD_STACKS slots are held by live threads; SIGKILL cannot be caught. Devices
// without the interface keep their last force until the driver notices.
#pragma once

#include <shadowbench/device.h>

namespace sb::haptics {

// At most this many devices are open at once (one is the norm; a swap briefly has two).
constexpr int MAX_GUARDED_DEVICES = 8;

// [main] Installs the signal and terminate handlers; idempotent. Also gives the calling
// thread an alternate signal stack, so a stack overflow there is still handled.
void install_crash_handlers();

// [any thread, async-signal-safe, no allocation] Gives the calling thread an alternate
// signal stack from a fixed pool unless it has one already; true when it has one. A slot
// whose thread has exited is taken back when the pool runs out.
bool ensure_alt_signal_stack() noexcept;
// [the thread that called ensure_alt_signal_stack, before it exits] Gives its slot back.
void release_alt_signal_stack() noexcept;

// [main, after device->open()] Remembers the device's emergency stop. False when it has
// none (nothing to call) or the table is full.
bool guard_device(IDevice* device);
// [main, before device->close()] Forgets it; after this returns no handler calls it.
void unguard_device(IDevice* device);

// [any, async-signal-safe] Calls emergency_stop() on every guarded device; returns how
// many. What the handlers do; tests call it directly.
int emergency_stop_all() noexcept;

}  // namespace sb::haptics
