#pragma once
// The sd_notify protocol, spoken directly (one datagram to $NOTIFY_SOCKET) so that camdepthd
// needs no libsystemd. Every call is a no-op outside a Type=notify service.
#include <chrono>
#include <optional>
#include <string>

namespace camdepth::server::systemd {

bool notify(const std::string& state);  // e.g. "READY=1"; false if not sent
// Half of $WATCHDOG_USEC, the interval to send WATCHDOG=1 at; none when no watchdog is set.
std::optional<std::chrono::microseconds> watchdog_interval();

}  // namespace camdepth::server::systemd
