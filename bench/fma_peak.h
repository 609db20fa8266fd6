#pragma once
// The host's FP32 fused multiply-add peak, measured: the yardstick for "fraction of peak".
namespace camdepth::bench {

// GFLOP/s (one FMA = 2 FLOP) of `threads` threads each running independent chains of the
// widest vector FMA the CPU has (AVX-512, else AVX2, else scalar); the best of ten tries.
double measure_fma_peak(int threads);
// Which instruction set measure_fma_peak used.
const char* fma_peak_isa();

}  // namespace camdepth::bench
