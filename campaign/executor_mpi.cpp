// MPI manager/worker (campaign-notes §5.1, architecture 3): rank 0 owns the database and hands
// jobs to idle worker ranks one at a time (dynamic scheduling); a worker runs its job as a child
// process exactly like the local pool and sends the outcome back. Messages are JSON text.
#include <mpi.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include <fmt/core.h>

#include "campaign/executor.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace {

enum Tag : int { kTask = 1, kStop = 2, kStarted = 3, kResult = 4, kCancel = 5 };

void send_text(const std::string& s, int dest, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

std::string recv_text(const MPI_Status& probe) {
  int n = 0;
  MPI_Get_count(&probe, MPI_CHAR, &n);
  std::string s(static_cast<std::size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return s;
}

void ensure_init() {
  int init = 0;
  MPI_Initialized(&init);
  if (!init) {
    MPI_Init(nullptr, nullptr);
    // Finalize at exit so every rank leaves cleanly after the manager stops the workers.
    std::atexit([] {
      int fin = 0;
      MPI_Finalized(&fin);
      if (!fin) MPI_Finalize();
    });
  }
}

class MpiExecutor final : public Executor {
 public:
  MpiExecutor() {
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    if (size_ < 2) throw Error("MPI campaign needs at least 2 ranks (rank 0 manages, the others run cases)");
    for (int r = size_ - 1; r >= 1; --r) idle_.push_back(r);
  }
  ~MpiExecutor() override {
    // Workers still busy (abort, error) finish their job first; then everyone stops.
    std::vector<Started> s;
    std::vector<Outcome> f;
    while (busy() > 0) wait_events(1.0, s, f);
    for (int r = 1; r < size_; ++r) send_text("", r, kStop);
  }
  int slots() const override { return size_ - 1; }
  int busy() const override { return size_ - 1 - static_cast<int>(idle_.size()); }
  int ranks() const override { return size_; }

  void submit(const Job& job) override {
    const int r = idle_.back();
    idle_.pop_back();
    send_text(to_json(job).dump(), r, kTask);
  }

  void wait_events(double max_s, std::vector<Started>& started, std::vector<Outcome>& finished) override {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(max_s);
    auto nap = std::chrono::microseconds(50);
    for (;;) {
      int flag = 0;
      MPI_Status st;
      bool any = false;
      while (MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), flag) {
        const auto text = recv_text(st);
        const auto j = nlohmann::json::parse(text);
        if (st.MPI_TAG == kStarted) {
          started.push_back({j.at("id"), j.at("attempt_id"), j.at("pid"), j.at("pid_start_ticks"), j.at("host"), st.MPI_SOURCE});
        } else if (st.MPI_TAG == kResult) {
          finished.push_back(outcome_from_json(j));
          idle_.push_back(st.MPI_SOURCE);
        }
        any = true;
      }
      if (any || busy() == 0 || std::chrono::steady_clock::now() >= deadline) return;
      std::this_thread::sleep_for(nap);
      nap = std::min(nap * 2, std::chrono::microseconds(5000));
    }
  }

  void cancel_all() override {
    for (int r = 1; r < size_; ++r)
      if (std::find(idle_.begin(), idle_.end(), r) == idle_.end()) send_text("", r, kCancel);
  }

 private:
  int size_ = 0;
  std::vector<int> idle_;
};

}  // namespace

bool mpi_launched() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK");
}

int mpi_rank() {
  ensure_init();
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int mpi_size() {
  ensure_init();
  int n = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

int mpi_local_size() {
  const char* s = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  return s ? std::max(1, std::atoi(s)) : 1;
}

std::unique_ptr<Executor> make_mpi_executor() {
  ensure_init();
  return std::make_unique<MpiExecutor>();
}

void mpi_worker_loop() {
  ensure_init();
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  for (;;) {
    MPI_Status st;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    const auto text = recv_text(st);
    if (st.MPI_TAG == kStop) return;
    if (st.MPI_TAG != kTask) continue;  // a late cancel for a job that already finished
    const Job job = job_from_json(nlohmann::json::parse(text));
    Outcome o;
    try {
      auto child = start_job(job);
      const auto ticks = process_start_ticks(child.pid());
      send_text(nlohmann::json{{"id", job.id}, {"attempt_id", job.attempt_id}, {"pid", child.pid()}, {"pid_start_ticks", ticks},
                               {"host", hostname()}}.dump(),
                0, kStarted);
      auto nap = std::chrono::microseconds(100);
      for (;;) {
        if (auto e = child.poll()) {
          o = classify(job, &*e);
          o.pid = child.pid();
          o.pid_start_ticks = ticks;
          break;
        }
        int flag = 0;
        MPI_Status cs;
        MPI_Iprobe(0, kCancel, MPI_COMM_WORLD, &flag, &cs);
        if (flag) {
          recv_text(cs);
          child.kill_group(SIGTERM);
        }
        std::this_thread::sleep_for(nap);
        nap = std::min(nap * 2, std::chrono::microseconds(10000));
      }
    } catch (const std::exception& e) {
      o.id = job.id;
      o.attempt_id = job.attempt_id;
      o.host = hostname();
      o.status = AttemptStatus::Failed;
      o.reason = e.what();
    }
    o.worker = rank;
    send_text(to_json(o).dump(), 0, kResult);
  }
}

}  // namespace lpbf::campaign
