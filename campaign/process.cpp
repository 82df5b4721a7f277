#include "campaign/process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/core.h>

#include "solver/base/error.hpp"

extern char** environ;

namespace lpbf::campaign {

namespace fs = std::filesystem;

namespace {

struct FileActions {
  posix_spawn_file_actions_t fa;
  FileActions() { posix_spawn_file_actions_init(&fa); }
  ~FileActions() { posix_spawn_file_actions_destroy(&fa); }
};

struct Attr {
  posix_spawnattr_t a;
  Attr() { posix_spawnattr_init(&a); }
  ~Attr() { posix_spawnattr_destroy(&a); }
};

double seconds(const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); }

}  // namespace

std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : std::string{};
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const auto p = (fs::path(dir.empty() ? "." : dir) / name).string();
    if (access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

Child Child::spawn(const SpawnSpec& spec) {
  if (spec.argv.empty()) throw Error("spawn: empty command");
  const std::string program = find_program(spec.argv[0]);
  if (program.empty()) throw Error(fmt::format("solver program '{}' not found or not executable", spec.argv[0]));

  FileActions fa;
  posix_spawn_file_actions_addopen(&fa.fa, 0, "/dev/null", O_RDONLY, 0);
  const auto out = spec.stdout_file.empty() ? std::string("/dev/null") : spec.stdout_file.string();
  const auto err = spec.stderr_file.empty() ? std::string("/dev/null") : spec.stderr_file.string();
  posix_spawn_file_actions_addopen(&fa.fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa.fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!spec.cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa.fa, spec.cwd.c_str());

  Attr attr;
  // Own process group: a timeout or cancel kills the solver and anything it started.
  // Default signal dispositions and an empty mask: neither the manager's handlers nor its
  // ignored SIGPIPE are inherited (a solver writing to a closed pipe should stop as usual).
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setpgroup(&attr.a, 0);
  posix_spawnattr_setsigmask(&attr.a, &none);
  posix_spawnattr_setsigdefault(&attr.a, &all);
  posix_spawnattr_setflags(&attr.a, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

  std::vector<char*> argv, envp;
  for (const auto& a : spec.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  for (const auto& e : spec.env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);

  Child c;
  c.start_ = std::chrono::steady_clock::now();
  const int rc = posix_spawn(&c.pid_, program.c_str(), &fa.fa, &attr.a, argv.data(), spec.env.empty() ? environ : envp.data());
  if (rc != 0) throw Error(fmt::format("cannot start '{}': {}", program, std::strerror(rc)));
  c.timeout_s_ = spec.timeout_s;
  c.grace_s_ = spec.grace_s;
  return c;
}

void Child::kill_group(int sig) const {
  if (pid_ > 0) ::kill(-pid_, sig);
}

std::optional<ExitInfo> Child::poll() {
  int status = 0;
  rusage ru{};
  const pid_t r = wait4(pid_, &status, WNOHANG, &ru);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (r == pid_) {
    ExitInfo e;
    e.wall_s = elapsed;
    e.user_s = seconds(ru.ru_utime);
    e.sys_s = seconds(ru.ru_stime);
    e.max_rss_kB = ru.ru_maxrss;
    if (WIFEXITED(status)) e.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) e.term_signal = WTERMSIG(status);
    e.timed_out = term_sent_;
    // Leftover grandchildren of a finished or killed solver must not linger.
    ::kill(-pid_, SIGKILL);
    return e;
  }
  if (r < 0 && errno != EINTR) throw Error(fmt::format("wait4({}): {}", pid_, std::strerror(errno)));
  if (timeout_s_ > 0.0 && elapsed > timeout_s_ && !term_sent_) {
    kill_group(SIGTERM);
    term_sent_ = true;
  }
  if (term_sent_ && !kill_sent_ && elapsed > timeout_s_ + grace_s_) {
    kill_group(SIGKILL);
    kill_sent_ = true;
  }
  return std::nullopt;
}

ExitInfo Child::wait() {
  // Short sleeps that lengthen: a millisecond-solver is reaped within ~1 ms, a long one costs nothing.
  auto nap = std::chrono::microseconds(200);
  for (;;) {
    if (auto e = poll()) return *e;
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(20000));
  }
}

std::vector<std::string> child_environment(const std::vector<std::pair<std::string, std::string>>& set) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string_view kv(*e);
    const auto name = kv.substr(0, kv.find('='));
    if (name.starts_with("OMPI_") || name.starts_with("PMIX_") || name.starts_with("PMI_")) continue;
    bool replaced = false;
    for (const auto& [k, v] : set) replaced |= name == k;
    if (!replaced) env.emplace_back(kv);
  }
  for (const auto& [k, v] : set) env.push_back(k + "=" + v);
  // Solvers side by side (--jobs N) share the cores: OpenMP threads that spin at barriers
  // (libgomp's default) take them from the neighbours. The user's own setting wins.
  const bool user_set = std::getenv("OMP_WAIT_POLICY") != nullptr ||
                        std::any_of(set.begin(), set.end(), [](const auto& kv) { return kv.first == "OMP_WAIT_POLICY"; });
  if (!user_set) env.emplace_back("OMP_WAIT_POLICY=passive");
  return env;
}

std::string capture_output(const std::vector<std::string>& argv, double timeout_s) {
  char tmpl[] = "/tmp/lpbf-capture-XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) throw Error(fmt::format("cannot create a temporary file: {}", std::strerror(errno)));
  close(fd);
  SpawnSpec spec;
  spec.argv = argv;
  spec.stdout_file = tmpl;
  spec.timeout_s = timeout_s;
  spec.grace_s = 1.0;
  ExitInfo e;
  try {
    e = Child::spawn(spec).wait();
  } catch (...) {
    unlink(tmpl);
    throw;
  }
  std::ifstream in(tmpl);
  std::stringstream ss;
  ss << in.rdbuf();
  unlink(tmpl);
  if (e.exit_code != 0)
    throw Error(fmt::format("'{} {}' failed ({})", argv[0], argv.size() > 1 ? argv[1] : "",
                            e.term_signal ? fmt::format("signal {}", e.term_signal) : fmt::format("exit code {}", e.exit_code)));
  return ss.str();
}

std::string file_tail(const fs::path& file, std::size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(in.tellg());
  const auto from = size > max_bytes ? size - max_bytes : 0;
  in.seekg(static_cast<std::streamoff>(from));
  std::string s(size - from, '\0');
  in.read(s.data(), static_cast<std::streamsize>(s.size()));
  return s;
}

unsigned long long process_start_ticks(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string stat;
  if (!std::getline(in, stat)) return 0;
  // Field 2 (comm) may contain spaces; count fields after its closing parenthesis.
  const auto close = stat.rfind(')');
  if (close == std::string::npos) return 0;
  std::stringstream ss(stat.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && ss >> field; ++i)
    if (i == 22) return std::stoull(field);
  return 0;
}

bool process_alive(pid_t pid, unsigned long long start_ticks) {
  return pid > 0 && start_ticks != 0 && process_start_ticks(pid) == start_ticks;
}

}  // namespace lpbf::campaign
