#pragma once
// The commands of camdepth, each declared beside its code, and the options several share.
#include "cli/command_line.h"

namespace camdepth::cli {

Command synth_command();  // camdepth synth
Command eval_command();   // camdepth eval
Command consistency_command();
Command compare_command();        // camdepth compare
Command depth_stats_command();    // camdepth depth-stats
Command plot_training_command();  // camdepth plot-training

inline Option data_option() {
  return {"data", "KIND:PATH",
          "the data set: generic:DIR[?prefix=P], nyu:DIR, kitti:DIR, tum:DIR, 2d3ds:DIR or "
          "synth:?QUERY (rendered on the fly)",
          true};
}
inline Option device_option() {
  return {"device", "D", "the OpenCL device: its index or part of its name (the best one)"};
}
inline Option cache_dir_option() {
  return {
      "cache-dir", "DIR",
      "the cache of built kernels ($XDG_CACHE_HOME/camdepth/kernels or ~/.cache/camdepth/kernels)"};
}
inline Option longest_side_option() {
  return {"longest-side", "N", "the network's input size: the image's longest side in pixels"};
}
inline Option limit_option() { return {"limit", "N", "only the first N frames"}; }
inline Option json_option() { return {"json", "FILE", "also write the results as JSON"}; }
inline Option markdown_option() { return {"markdown", "FILE", "also write the table as Markdown"}; }

}  // namespace camdepth::cli
