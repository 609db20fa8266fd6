#pragma once
// This process's resident memory, from /proc/self/status (Linux).
namespace camdepth::bench {

double resident_mib();       // VmRSS now
double peak_resident_mib();  // VmHWM: the high-water mark since start or the last reset
void reset_peak_resident();  // starts a new high-water mark at the current RSS

}  // namespace camdepth::bench
