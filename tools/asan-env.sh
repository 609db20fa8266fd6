# Sourced by the scripts that run AddressSanitizer builds (tools/run-tests.sh, tools/fuzz.sh):
# the options every such run needs, in one place.
#
# LeakSanitizer in GCC 12's and LLVM 14's runtimes (this machine's) takes a dynamic TLS block
# that happens to start 16 bytes into a page for a glibc-2.19 one, reads a bogus range from it
# and its tracer crashes at exit ("Tracer caught signal 11"), failing a clean run at random
# (google/sanitizers#1322; fixed in LLVM 17 and GCC 14). Not intercepting __tls_get_addr avoids
# it; LeakSanitizer then does not scan dynamic TLS, which only PoCL's and LLVM's own
# dlopen'ed modules use here.
export ASAN_OPTIONS=intercept_tls_get_addr=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}
export LSAN_OPTIONS=suppressions=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}
