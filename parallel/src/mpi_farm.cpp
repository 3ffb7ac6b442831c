// The MPI mode of run_tasks: rank 0 coordinates and works, every other rank asks for tasks and
// runs them as child processes. Only task indices and results travel: every rank holds the
// task list. Messages (all on MPI_COMM_WORLD):
//   worker -> 0  kRequest  one free slot wants a task
//   0 -> worker  kAssign   int: the task index, or -1 for "no more tasks"
//   worker -> 0  kResult   a packed TaskResult
//   0 -> worker  kCancel   the run was interrupted: stop your children, ask for nothing more
//   worker -> 0  kDone     no child running, no request unanswered, nothing more to ask
//   0 -> worker  kStop     every worker is done: leave the loop
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <optional>
#include <string>

#include "child_process.hpp"
#include "farm_internal.hpp"

#ifdef UPDRAFT_HAVE_MPI
#include <mpi.h>
#endif

namespace updraft::parallel::detail {

#ifndef UPDRAFT_HAVE_MPI

std::vector<TaskResult> run_tasks_mpi(const std::vector<Task>& tasks, const FarmOptions& options,
                                      const std::function<void(const TaskResult&)>& on_result) {
  return run_tasks_local(tasks, options, on_result);
}

#else

namespace {

enum Tag : int { kRequest = 1, kAssign, kResult, kCancel, kDone, kStop };

void finalize_mpi() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

// MPI is initialised on the first run and finalised at exit, so a program may run the farm more
// than once (MPI cannot be initialised again after MPI_Finalize).
void ensure_mpi() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) return;
  MPI_Init(nullptr, nullptr);
  std::atexit(finalize_mpi);
}

// TaskResult <-> bytes.
template <class T>
void put(std::string& buf, const T& v) {
  buf.append(reinterpret_cast<const char*>(&v), sizeof v);
}
void put_string(std::string& buf, const std::string& s) {
  put(buf, static_cast<std::uint64_t>(s.size()));
  buf.append(s);
}
std::string pack(const TaskResult& r) {
  std::string buf;
  put(buf, static_cast<std::uint64_t>(r.index));
  put(buf, static_cast<std::int32_t>(r.status));
  put(buf, static_cast<std::int32_t>(r.exit_code));
  put(buf, static_cast<std::int32_t>(r.signal));
  put(buf, r.wall_s);
  put(buf, static_cast<std::int32_t>(r.worker));
  put_string(buf, r.id);
  put_string(buf, r.host);
  put_string(buf, r.reason);
  return buf;
}
struct Reader {
  const std::string& buf;
  std::size_t at = 0;
  template <class T>
  T get() {
    if (at + sizeof(T) > buf.size())
      throw std::runtime_error("task farm: truncated result message");
    T v;
    std::memcpy(&v, buf.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string get_string() {
    const auto n = static_cast<std::size_t>(get<std::uint64_t>());
    if (at + n > buf.size()) throw std::runtime_error("task farm: truncated result message");
    std::string s = buf.substr(at, n);
    at += n;
    return s;
  }
};
TaskResult unpack(const std::string& buf) {
  Reader in{buf};
  TaskResult r;
  r.index = static_cast<std::size_t>(in.get<std::uint64_t>());
  r.status = static_cast<TaskStatus>(in.get<std::int32_t>());
  r.exit_code = in.get<std::int32_t>();
  r.signal = in.get<std::int32_t>();
  r.wall_s = in.get<double>();
  r.worker = in.get<std::int32_t>();
  r.id = in.get_string();
  r.host = in.get_string();
  r.reason = in.get_string();
  return r;
}

void send_int(int value, int dest, Tag tag) {
  MPI_Send(&value, 1, MPI_INT, dest, tag, MPI_COMM_WORLD);
}
int recv_int(int source, Tag tag) {
  int value = 0;
  MPI_Recv(&value, 1, MPI_INT, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return value;
}
void send_result(const TaskResult& r) {
  const std::string buf = pack(r);
  MPI_Send(buf.data(), static_cast<int>(buf.size()), MPI_BYTE, 0, kResult, MPI_COMM_WORLD);
}
TaskResult recv_result(const MPI_Status& probed) {
  int count = 0;
  MPI_Get_count(&probed, MPI_BYTE, &count);
  std::string buf(static_cast<std::size_t>(count), '\0');
  MPI_Recv(buf.data(), count, MPI_BYTE, probed.MPI_SOURCE, kResult, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return unpack(buf);
}

bool stop_polled(const FarmOptions& options) {
  return options.stop_requested && options.stop_requested();
}

std::vector<TaskResult> coordinate(const std::vector<Task>& tasks, const FarmOptions& options,
                                   const std::function<void(const TaskResult&)>& on_result,
                                   int size, int per_rank) {
  std::vector<std::optional<TaskResult> > results(tasks.size());
  auto record = [&](TaskResult r) {
    const std::size_t i = r.index;
    if (i >= results.size() || results[i]) return;  // not ours, or already known
    results[i] = std::move(r);
    if (on_result) on_result(*results[i]);
  };
  ChildSlots slots(per_rank, 0, options.task_timeout_s, options.kill_grace_s);
  std::size_t next = 0;
  std::size_t remote_running = 0;
  int workers_done = 0;
  bool stopping = false;
  while (true) {
    if (!stopping && stop_polled(options)) {
      stopping = true;
      slots.cancel_all();
      for (int r = 1; r < size; ++r) send_int(0, r, kCancel);
    }
    // The coordinator's own slots, then the workers' messages.
    while (!stopping && next < tasks.size() && slots.has_free_slot()) {
      if (auto failed = slots.start(next, tasks[next])) record(std::move(*failed));
      ++next;
    }
    int flag = 0;
    MPI_Status st;
    while (MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), flag) {
      switch (st.MPI_TAG) {
        case kRequest:
          recv_int(st.MPI_SOURCE, kRequest);
          if (!stopping && next < tasks.size()) {
            send_int(static_cast<int>(next++), st.MPI_SOURCE, kAssign);
            ++remote_running;
          } else {
            send_int(-1, st.MPI_SOURCE, kAssign);
          }
          break;
        case kResult:
          record(recv_result(st));
          if (remote_running > 0) --remote_running;
          break;
        case kDone:
          recv_int(st.MPI_SOURCE, kDone);
          ++workers_done;
          break;
        default:
          throw std::runtime_error("task farm: unexpected message tag " +
                                   std::to_string(st.MPI_TAG) + " from rank " +
                                   std::to_string(st.MPI_SOURCE));
      }
    }
    for (auto& r : slots.poll()) record(std::move(r));
    if (slots.running() == 0 && (stopping || next == tasks.size()) && workers_done == size - 1)
      break;
    sleep_a_tick();
  }
  for (int r = 1; r < size; ++r) send_int(0, r, kStop);
  std::vector<TaskResult> out;
  out.reserve(tasks.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (!results[i]) record(not_run(i, tasks[i]));
    out.push_back(std::move(*results[i]));
  }
  return out;
}

void work(const std::vector<Task>& tasks, const FarmOptions& options, int rank, int per_rank) {
  ChildSlots slots(per_rank, rank, options.task_timeout_s, options.kill_grace_s);
  int outstanding = 0;  // requests sent, not yet answered
  bool no_more = false, cancelled = false, done_sent = false, stop = false;
  while (!stop) {
    if (!cancelled && stop_polled(options)) {
      cancelled = true;
      slots.cancel_all();
    }
    while (!no_more && !cancelled && static_cast<int>(slots.running()) + outstanding < per_rank) {
      send_int(0, 0, kRequest);
      ++outstanding;
    }
    int flag = 0;
    MPI_Status st;
    while (MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), flag) {
      switch (st.MPI_TAG) {
        case kAssign: {
          const int index = recv_int(0, kAssign);
          --outstanding;
          if (index < 0 || static_cast<std::size_t>(index) >= tasks.size()) {
            no_more = true;
          } else if (cancelled) {
            TaskResult r = not_run(static_cast<std::size_t>(index), tasks[index]);
            r.worker = rank;
            send_result(r);
          } else if (auto failed = slots.start(static_cast<std::size_t>(index), tasks[index])) {
            send_result(*failed);
          }
          break;
        }
        case kCancel:
          recv_int(0, kCancel);
          cancelled = true;
          slots.cancel_all();
          break;
        case kStop:
          recv_int(0, kStop);
          stop = true;
          break;
        default:
          throw std::runtime_error("task farm: unexpected message tag " +
                                   std::to_string(st.MPI_TAG) + " on rank " + std::to_string(rank));
      }
    }
    for (auto& r : slots.poll()) send_result(r);
    if (!done_sent && (no_more || cancelled) && outstanding == 0 && slots.running() == 0) {
      send_int(0, 0, kDone);
      done_sent = true;
    }
    if (!stop) sleep_a_tick();
  }
}

}  // namespace

std::vector<TaskResult> run_tasks_mpi(const std::vector<Task>& tasks, const FarmOptions& options,
                                      const std::function<void(const TaskResult&)>& on_result) {
  ensure_mpi();
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const int per_rank = options.workers == 0 ? 1 : options.workers;
  try {
    if (rank == 0) return coordinate(tasks, options, on_result, size, per_rank);
    work(tasks, options, rank, per_rank);
    return {};
  } catch (const std::exception& e) {
    // The children are gone (the slots' destructor); the other ranks would wait forever.
    std::fprintf(stderr, "updraft: task farm on rank %d: %s\n", rank, e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  return {};
}

#endif

}  // namespace updraft::parallel::detail
