#pragma once
// Where jobs run: a local pool of child processes, or MPI worker ranks that run them the same
// way (job.hpp). The manager only submits jobs and receives events; it never blocks on one job.
#include <memory>
#include <string>
#include <vector>

#include "campaign/job.hpp"

namespace lpbf::campaign {

struct Started {
  std::string id;
  std::int64_t attempt_id = 0;
  pid_t pid = 0;
  unsigned long long pid_start_ticks = 0;
  std::string host;
  int worker = 0;
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual int slots() const = 0;
  virtual int busy() const = 0;
  virtual int ranks() const { return 1; }
  virtual void submit(const Job& job) = 0;  // requires busy() < slots()
  // Wait up to `max_s` for something to happen; appends start and finish events.
  virtual void wait_events(double max_s, std::vector<Started>& started, std::vector<Outcome>& finished) = 0;
  virtual void cancel_all() = 0;            // SIGTERM every running job's process group
};

std::unique_ptr<Executor> make_local_executor(int jobs);

// MPI: rank 0 gets an executor over ranks 1..N-1; the destructor stops the workers.
bool mpi_launched();                        // started by mpirun/srun (environment says so)
std::unique_ptr<Executor> make_mpi_executor();
void mpi_worker_loop();                     // ranks > 0: run jobs until told to stop
int mpi_rank();
int mpi_size();
int mpi_local_size();                       // ranks on this node

}  // namespace lpbf::campaign
