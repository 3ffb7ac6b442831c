#pragma once
// Shared by the libFuzzer harnesses: an input either loads or is refused with the reader's own
// error type and a one-line message; anything else (another exception, a multi-line or empty
// message) is a finding and aborts, whatever NDEBUG says.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

namespace updraft::fuzz {

// Aborts with `what` on stderr (libFuzzer then saves the input as a crash).
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::abort();
}

// A refusal's message must be one non-empty line.
inline void check_one_line(const char* type, const std::exception& e) {
  const std::string what = e.what();
  if (what.empty() || what.find('\n') != std::string::npos) {
    finding(std::string(type) + " message is not one line: '" + what + "'");
  }
}

}  // namespace updraft::fuzz
