#pragma once
// What the commands of camdepth-client share: the connection, the camera of the command line,
// writing the server's files, and the exit codes.
#include <filesystem>
#include <memory>
#include <vector>

#include "cli/command_line.h"
#include "client/camera_info.h"
#include "client/client.h"

namespace camdepth::cli {

// 0 every image done; 1 the server refused or failed at least one; 2 usage or bad local input;
// 3 no connection to the server; 4 an output could not be written.
constexpr int kServerError = 1, kBadInput = 2, kNoConnection = 3, kWriteError = 4;

// --server, --ca-file, --timeout (and --token-file) of every command.
std::vector<Option> connection_options(bool with_token);
// The camera (--f/--fx/--fy/--cx/--cy or --camera-info) and what to ask the server for
// (--outputs, --format, --deadline-ms): the options predict and stream share.
std::vector<Option> request_options();
// The PredictOptions those give.
PredictOptions predict_options(const Args& a);
// A client for connection_options; a bad URL or token file is a UsageError.
std::unique_ptr<Client> connect(const Args& a);
// The exit code of a failed call: no response is 3, an answer refusing it 1.
int status_exit(const Status& s);
// --camera-info FILE, or --f/--fx/--fy/--cx/--cy; a calibration file's comes with the image
// size it is for.
CalibratedCamera camera(const Args& a);
// Writes the server's files as they came, without re-encoding: DIR/<output>.<format>.
bool write_outputs(const PredictResult& r, const std::filesystem::path& dir);

Command stream_command();  // camdepth-client stream (client/stream.cpp)

}  // namespace camdepth::cli
