#pragma once
// Pieces of the HTTP contract (proto/openapi.yaml) that the daemon and the client library
// both speak: base64 for images and maps in JSON, the JSON form of intrinsics, problem types.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/camera.h"

namespace camdepth::proto {

std::string base64_encode(const std::string& bytes);
// Standard alphabet, padding optional, whitespace ignored; nullopt for anything else.
std::optional<std::string> base64_decode(const std::string& text);

nlohmann::json intrinsics_json(const Intrinsics& k);

// The `type` of a problem body: urn:camdepth:problem:<slug>.
std::string problem_type(const std::string& slug);

// The header that lowers a request's deadline, in milliseconds from its arrival.
constexpr const char* kDeadlineHeader = "X-Deadline-Ms";

}  // namespace camdepth::proto
