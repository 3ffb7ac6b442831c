// The task farm tests' child program: farm_child SLEEP_MS [ACTION [ARG]]
//   (none)             sleeps SLEEP_MS ms and exits 0
//   exit K             sleeps, then exits with code K
//   signal NAME        sleeps, then raises SIGNAME (ABRT, SEGV, KILL, ...)
//   ignore-term        ignores SIGTERM, then sleeps
//   grandchild FILE    starts a grandchild that sleeps SLEEP_MS ms and writes its pid to FILE,
//                      then sleeps SLEEP_MS ms itself
//   env NAME           exits 3 if the environment variable NAME is set, else 0 (after sleeping)
// It prints "farm_child <pid> started" first, so the tests can read the log files.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: farm_child SLEEP_MS [exit K | signal NAME | ignore-term | grandchild FILE "
                 "| env NAME]\n");
    return 2;
  }
  std::printf("farm_child %d started\n", static_cast<int>(getpid()));
  std::fflush(stdout);
  const auto sleep_ms = std::chrono::milliseconds(std::atol(argv[1]));
  const std::string action = argc > 2 ? argv[2] : "";
  const char* arg = argc > 3 ? argv[3] : "";
  if (action == "ignore-term") signal(SIGTERM, SIG_IGN);
  if (action == "grandchild") {
    const pid_t pid = fork();
    if (pid == 0) {
      std::this_thread::sleep_for(sleep_ms);
      _exit(0);
    }
    if (FILE* f = std::fopen(arg, "w")) {
      std::fprintf(f, "%d\n", static_cast<int>(pid));
      std::fclose(f);
    }
  }
  std::this_thread::sleep_for(sleep_ms);
  if (action == "exit") return std::atoi(arg);
  if (action == "env") return std::getenv(arg) != nullptr ? 3 : 0;
  if (action == "signal") {
    const rlimit no_core{0, 0};
    setrlimit(RLIMIT_CORE, &no_core);  // no core file from the crash
    for (int s = 1; s < NSIG; ++s) {
      const char* name = sigabbrev_np(s);
      if (name != nullptr && std::strcmp(name, arg) == 0) raise(s);
    }
    std::fprintf(stderr, "farm_child: no signal named %s\n", arg);
    return 2;
  }
  return 0;
}
