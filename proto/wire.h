#pragma once
// Pieces of the HTTP contract (proto/openapi.yaml) that the daemon and the client library
// both speak: base64 for images and maps in JSON, the JSON form of intrinsics, problem types.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/camera.h"

namespace camdepth::proto {

std::string base64_encode(const std::string& bytes);
// Standard alphabet, padding optional, whitespace ignored; nullopt for anything else.
std::optional<std::string> base64_decode(const std::string& text);

nlohmann::json intrinsics_json(const Intrinsics& k);

// Responses carry megabytes of base64 in the "data" members of their outputs; nlohmann copies
// and escapes (or lexes) them byte by byte, which cost more than the inference. The daemon
// writes those members itself and the client lifts them out before parsing the rest.
//
// meta (a JSON object) with "data": base64 appended, as compact JSON text.
std::string object_with_data(const nlohmann::json& meta, const std::string& base64);
// Replaces the value of every "data" member of text (compact or spaced JSON) by "#k" and
// returns the values, k = 0, 1, ...; a value with an escape in it is left in place.
std::vector<std::string> lift_data_members(std::string& text);

// The `type` of a problem body: urn:camdepth:problem:<slug>.
std::string problem_type(const std::string& slug);

// The header that lowers a request's deadline, in milliseconds from its arrival.
constexpr const char* kDeadlineHeader = "X-Deadline-Ms";

}  // namespace camdepth::proto
