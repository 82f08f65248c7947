// The scripted demo (--demo, what ./run.sh runs without a display): a few short scripted
// runs that show what the workbench is for, each writing a picture or a sound into the
// output folder, and a listing with one line per output.
// Thread: main.
#pragma once

#include "cli.h"

namespace sb::app {

// Runs the demo's steps one after another; 0 when every output was written.
int run_demo(const Options& options);

}  // namespace sb::app
