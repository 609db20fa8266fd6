#pragma once
// Subcommands of camdepth that live in their own files.
#include "tools/camdepth/args.h"

namespace camdepth::cli {

int synth(const Args& a);  // camdepth synth
int eval(const Args& a);   // camdepth eval
int consistency(const Args& a);
int compare(const Args& a);        // camdepth compare
int depth_stats(const Args& a);    // camdepth depth-stats
int plot_training(const Args& a);  // camdepth plot-training

}  // namespace camdepth::cli
