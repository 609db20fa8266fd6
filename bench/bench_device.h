#pragma once
// The device every benchmark runs on: CAMDEPTH_BENCH_DEVICE, else the engine's default choice.
#include "engine/device.h"

namespace camdepth::bench {
Device& device();
}
