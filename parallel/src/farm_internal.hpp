#pragma once
// Internal to updraft_parallel: the pieces run_tasks is made of (task_farm.cpp, mpi_farm.cpp).

#include <cstddef>
#include <functional>
#include <vector>

#include "updraft/parallel/task_farm.hpp"

namespace updraft::parallel::detail {

// Throws std::invalid_argument for a task without a program or a repeated id.
void check_tasks(const std::vector<Task>& tasks);
// The result of a task that a stop kept from running.
TaskResult not_run(std::size_t index, const Task& task);
// The event loops' wait between polls (10 ms).
void sleep_a_tick();

std::vector<TaskResult> run_tasks_local(const std::vector<Task>& tasks, const FarmOptions& options,
                                        const std::function<void(const TaskResult&)>& on_result);
// Only called when built with MPI (UPDRAFT_HAVE_MPI); collective over MPI_COMM_WORLD.
std::vector<TaskResult> run_tasks_mpi(const std::vector<Task>& tasks, const FarmOptions& options,
                                      const std::function<void(const TaskResult&)>& on_result);

}  // namespace updraft::parallel::detail
