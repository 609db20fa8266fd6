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
// Appends meta (a JSON object) with "data": the base64 of bytes, as compact JSON text.
void append_object_with_data(std::string& out, const nlohmann::json& meta,
                             const std::string& bytes);
// How many characters append_object_with_data adds, to reserve a response once.
size_t object_with_data_size(const nlohmann::json& meta, size_t bytes);
// Replaces the value of every "data" member of text (compact or spaced JSON) by "#k" and
// returns the values, k = 0, 1, ...; a value with an escape in it is left in place.
std::vector<std::string> lift_data_members(std::string& text);

// The `type` of a problem body: urn:camdepth:problem:<slug>.
std::string problem_type(const std::string& slug);

// The header that lowers a request's deadline, in milliseconds from its arrival.
constexpr const char* kDeadlineHeader = "X-Deadline-Ms";

}  // namespace camdepth::proto
