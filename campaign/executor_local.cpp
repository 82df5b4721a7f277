// Local pool: up to `jobs` children at once, polled with short sleeps (no SIGCHLD handler, so
// nothing interferes with MPI progress threads or other libraries' handlers).
#include <signal.h>

#include <chrono>
#include <thread>

#include "campaign/executor.hpp"

namespace lpbf::campaign {

namespace {

class LocalExecutor final : public Executor {
 public:
  explicit LocalExecutor(int jobs) : slots_(jobs), free_(static_cast<std::size_t>(jobs)) {
    for (int i = 0; i < jobs; ++i) free_[static_cast<std::size_t>(i)] = jobs - i;
  }
  ~LocalExecutor() override {
    for (auto& r : running_) r.child.kill_group(SIGKILL);
    for (auto& r : running_) r.child.wait();
  }
  int slots() const override { return slots_; }
  int busy() const override { return static_cast<int>(running_.size()); }

  void submit(const Job& job) override {
    const int slot = free_.back();
    free_.pop_back();
    try {
      auto child = start_job(job);
      const auto ticks = process_start_ticks(child.pid());
      started_.push_back({job.id, job.attempt_id, child.pid(), ticks, host_, slot});
      running_.push_back({job, std::move(child), slot, ticks});
    } catch (const std::exception& e) {
      Outcome o;
      o.id = job.id;
      o.attempt_id = job.attempt_id;
      o.status = AttemptStatus::Failed;
      o.reason = e.what();
      o.host = host_;
      o.worker = slot;
      failed_to_start_.push_back(std::move(o));
      free_.push_back(slot);
    }
  }

  void wait_events(double max_s, std::vector<Started>& started, std::vector<Outcome>& finished) override {
    started.insert(started.end(), started_.begin(), started_.end());
    started_.clear();
    finished.insert(finished.end(), failed_to_start_.begin(), failed_to_start_.end());
    const bool had_events = !started.empty() || !failed_to_start_.empty();
    failed_to_start_.clear();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(max_s);
    auto nap = std::chrono::microseconds(100);
    for (;;) {
      bool any = false;
      for (std::size_t i = 0; i < running_.size();) {
        auto& r = running_[i];
        if (auto e = r.child.poll()) {
          Outcome o = classify(r.job, &*e);
          o.worker = r.slot;
          o.pid = r.child.pid();
          o.pid_start_ticks = r.ticks;
          finished.push_back(std::move(o));
          free_.push_back(r.slot);
          running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(i));
          any = true;
        } else {
          ++i;
        }
      }
      if (any || had_events || running_.empty() || std::chrono::steady_clock::now() >= deadline) return;
      std::this_thread::sleep_for(nap);
      nap = std::min(nap * 2, std::chrono::microseconds(10000));
    }
  }

  void cancel_all() override {
    for (auto& r : running_) r.child.kill_group(SIGTERM);
  }

 private:
  struct Running {
    Job job;
    Child child;
    int slot;
    unsigned long long ticks;
  };
  int slots_;
  std::vector<int> free_;
  std::vector<Running> running_;
  std::vector<Started> started_;
  std::vector<Outcome> failed_to_start_;
  std::string host_ = hostname();
};

}  // namespace

std::unique_ptr<Executor> make_local_executor(int jobs) { return std::make_unique<LocalExecutor>(jobs); }

}  // namespace lpbf::campaign
