// camdepthd's config file: any text is a Config or a std::runtime_error naming the line.
#include <stdexcept>

#include "server/config.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    camdepth::server::Config c = camdepth::server::parse_config(text, "fuzz.conf");
    if (c.listen_port < 0 || c.listen_port > 65535) camdepth::fuzz::unexpected("port out of range");
    // The coherence checks, without opening the files named (the input could name /dev/zero).
    c.model.clear();
    c.token_file.clear();
    c.tls_certificate.clear();
    c.tls_key.clear();
    camdepth::server::check_config(c);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
