#include "child_process.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <system_error>
#include <thread>

extern char** environ;

namespace updraft::parallel::detail {
namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string format_seconds(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

// Closes a file descriptor on scope exit.
struct FdGuard {
  int fd = -1;
  ~FdGuard() {
    if (fd >= 0) ::close(fd);
  }
};

bool is_mpi_variable(std::string_view entry) {
  for (std::string_view prefix :
       {"OMPI_", "PMIX_", "PMI_", "HYDRA_", "HYDI_", "MPI_LOCALRANKID=", "MPI_LOCALNRANKS="}) {
    if (entry.substr(0, prefix.size()) == prefix) return true;
  }
  return false;
}

}  // namespace

std::string signal_name(int signal) {
  if (const char* abbrev = sigabbrev_np(signal)) return std::string("SIG") + abbrev;
  return "signal " + std::to_string(signal);
}

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "localhost";
  return buf;
}

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

std::vector<std::string> child_environment() {
  std::vector<std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    if (!is_mpi_variable(*e)) env.emplace_back(*e);
  }
  return env;
}

ChildSlots::ChildSlots(int slots, int worker, double timeout_s, double kill_grace_s)
    : slots_(static_cast<std::size_t>(std::max(1, slots))),
      worker_(worker),
      timeout_s_(timeout_s),
      kill_grace_s_(kill_grace_s),
      host_(host_name()),
      env_(child_environment()) {}

ChildSlots::~ChildSlots() { kill_and_reap_all(); }

bool ChildSlots::has_free_slot() const { return running_count_ < slots_.size(); }

std::optional<TaskResult> ChildSlots::start(std::size_t index, const Task& task) {
  std::size_t slot = 0;
  while (slot < slots_.size() && slots_[slot]) ++slot;
  if (slot == slots_.size()) throw std::logic_error("ChildSlots::start without a free slot");

  TaskResult failed;
  failed.index = index;
  failed.id = task.id;
  failed.status = TaskStatus::kFailed;
  failed.exit_code = 127;
  failed.worker = worker_ >= 0 ? worker_ : static_cast<int>(slot);
  failed.host = host_;

  // The output: the log file (its folder created), or /dev/null.
  FdGuard out;
  if (!task.log_file.empty()) {
    std::error_code ec;
    if (task.log_file.has_parent_path())
      std::filesystem::create_directories(task.log_file.parent_path(), ec);
    out.fd = ::open(task.log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out.fd < 0) {
      failed.reason =
          "cannot write the log file " + task.log_file.string() + ": " + std::strerror(errno);
      return failed;
    }
  } else {
    out.fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  }
  FdGuard in;
  in.fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (out.fd < 0 || in.fd < 0) {
    failed.reason = std::string("cannot open /dev/null: ") + std::strerror(errno);
    return failed;
  }

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in.fd, STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out.fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out.fd, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // Its own process group (pgid = its pid), default dispositions of the signals a launcher may
  // catch or ignore, and an empty signal mask.
  posix_spawnattr_setpgroup(&attr, 0);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGCHLD, SIGUSR1, SIGUSR2})
    sigaddset(&defaults, s);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  sigset_t empty;
  sigemptyset(&empty);
  posix_spawnattr_setsigmask(&attr, &empty);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);

  std::vector<char*> argv;
  for (const auto& a : task.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (const auto& e : env_) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);

  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, &attr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    failed.reason = "cannot start " + task.argv[0] + ": " + std::strerror(rc);
    return failed;
  }
  Child child;
  child.pid = pid;
  child.index = index;
  child.id = task.id;
  child.started = Clock::now();
  slots_[slot] = std::move(child);
  ++running_count_;
  return std::nullopt;
}

std::vector<TaskResult> ChildSlots::poll() {
  std::vector<TaskResult> done;
  for (std::size_t slot = 0; slot < slots_.size(); ++slot) {
    if (!slots_[slot]) continue;
    Child& c = *slots_[slot];
    int status = 0;
    const pid_t r = ::waitpid(c.pid, &status, WNOHANG);
    if (r == 0) {
      // Still running: the timeout, then the kill escalation.
      const double elapsed = seconds_since(c.started);
      if (!c.term_sent && std::isfinite(timeout_s_) && elapsed > timeout_s_) {
        c.timed_out = true;
        c.term_sent = Clock::now();
        ::kill(-c.pid, SIGTERM);
      }
      if (c.term_sent && !c.killed && seconds_since(*c.term_sent) >= kill_grace_s_) {
        c.killed = true;
        ::kill(-c.pid, SIGKILL);
      }
      continue;
    }
    if (r < 0 && errno == EINTR) continue;
    TaskResult res;
    res.index = c.index;
    res.id = c.id;
    res.wall_s = seconds_since(c.started);
    res.worker = worker_ >= 0 ? worker_ : static_cast<int>(slot);
    res.host = host_;
    if (r < 0) {
      res.status = TaskStatus::kFailed;
      res.reason = std::string("lost the child: ") + std::strerror(errno);
    } else if (WIFEXITED(status)) {
      res.exit_code = WEXITSTATUS(status);
      res.status = res.exit_code == 0 ? TaskStatus::kSucceeded : TaskStatus::kFailed;
      if (res.exit_code != 0) res.reason = "exit code " + std::to_string(res.exit_code);
    } else if (WIFSIGNALED(status)) {
      res.signal = WTERMSIG(status);
      res.status = TaskStatus::kCrashed;
      res.reason = signal_name(res.signal);
    }
    // What the farm did to it decides over how it ended.
    if (c.timed_out) {
      res.status = TaskStatus::kTimedOut;
      res.reason = "timed out after " + format_seconds(timeout_s_) + " s";
    } else if (c.cancelled) {
      res.status = TaskStatus::kCancelled;
      res.reason = "stopped: the run was interrupted";
    }
    // Whatever the child left in its process group goes with it (the group id cannot be reused
    // while any member lives).
    if (c.timed_out || c.cancelled) ::kill(-c.pid, SIGKILL);
    slots_[slot].reset();
    --running_count_;
    done.push_back(std::move(res));
  }
  return done;
}

void ChildSlots::cancel_all() {
  for (auto& s : slots_) {
    if (!s || s->cancelled || s->timed_out) continue;
    s->cancelled = true;
    s->term_sent = Clock::now();
    ::kill(-s->pid, SIGTERM);
  }
}

void ChildSlots::kill_and_reap_all() noexcept {
  for (auto& s : slots_) {
    if (!s) continue;
    ::kill(-s->pid, SIGKILL);
    int status = 0;
    while (::waitpid(s->pid, &status, 0) < 0 && errno == EINTR) {
    }
    s.reset();
  }
  running_count_ = 0;
}

}  // namespace updraft::parallel::detail
