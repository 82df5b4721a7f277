#include "campaign/writer_lock.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/job.hpp"
#include "campaign/process.hpp"
#include "campaign/store/database.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;

namespace {

// Locks this process holds, by lock file: a nested taker shares the descriptor (a second
// descriptor's lock would conflict with the first one's).
struct Held {
  int fd = -1;
  int refs = 0;
};
std::mutex g_mutex;
std::map<std::string, Held> g_held;

// An open-file-description lock: tied to this descriptor only (closing another descriptor of
// the file does not drop it, unlike a classic POSIX lock) and testable without taking it.
struct flock whole_file(short type) {
  struct flock fl {};
  fl.l_type = type;
  fl.l_whence = SEEK_SET;
  return fl;
}

std::optional<LockHolder> read_holder(int fd) {
  char buf[512] = {};
  const auto n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return std::nullopt;
  try {
    const auto j = nlohmann::json::parse(std::string(buf, static_cast<std::size_t>(n)));
    LockHolder h;
    h.pid = j.at("pid").get<pid_t>();
    h.start_ticks = j.at("start_ticks").get<unsigned long long>();
    h.host = j.at("host").get<std::string>();
    h.since_utc = j.at("since_utc").get<std::string>();
    return h;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool same_file(int fd, const fs::path& path) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

[[noreturn]] void refuse(const std::string& db, const fs::path& file, int fd) {
  // The holder writes its record just after taking the lock: give it a moment.
  std::optional<LockHolder> h;
  for (int i = 0; i < 50 && !(h = read_holder(fd)); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ::close(fd);
  throw Error(fmt::format("{}: another manager is writing this database ({}; lock {}); wait for it to finish, or stop it "
                          "and run again (the campaign resumes)",
                          db, h ? describe(*h) : "holder unknown", file.string()));
}

// Open and lock the file at `file`; retried when a releasing holder unlinked the file we locked.
int acquire(const std::string& db, const fs::path& file) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int err = errno;
      throw Error(fmt::format("{}: cannot create the database's writer lock {} ({}); the directory {} must be writable",
                              db, file.string(), std::strerror(err), file.parent_path().string()));
    }
    auto fl = whole_file(F_WRLCK);
    if (::fcntl(fd, F_OFD_SETLK, &fl) != 0) {
      const int err = errno;
      if (err == EAGAIN || err == EACCES) refuse(db, file, fd);
      ::close(fd);
      throw Error(fmt::format("{}: cannot lock {}: {}", db, file.string(), std::strerror(err)));
    }
    if (same_file(fd, file)) return fd;
    ::close(fd);
  }
  throw Error(fmt::format("{}: cannot take the writer lock {} (it keeps being replaced)", db, file.string()));
}

void write_record(int fd) {
  const pid_t me = ::getpid();
  const auto rec = nlohmann::json{{"pid", me}, {"start_ticks", process_start_ticks(me)}, {"host", hostname()}, {"since_utc", utc_now()}}
                       .dump() + "\n";
  // The record only informs messages; a failed write leaves the lock itself intact.
  if (::ftruncate(fd, 0) == 0 && ::pwrite(fd, rec.data(), rec.size(), 0) < 0) return;
}

}  // namespace

std::string describe(const LockHolder& h) { return fmt::format("pid {} on {}, since {}", h.pid, h.host, h.since_utc); }

fs::path writer_lock_file(const std::string& db_path) {
  // Resolve the name itself too: a symlink to a database not created yet still names its target.
  fs::path p = fs::absolute(db_path);
  std::error_code ec;
  for (int i = 0; i < 40 && fs::is_symlink(p, ec); ++i) {
    const auto target = fs::read_symlink(p, ec);
    if (ec) break;
    p = target.is_absolute() ? target : p.parent_path() / target;
  }
  const auto real = fs::weakly_canonical(p, ec);
  return (ec ? p.lexically_normal() : real).string() + ".lock";
}

WriterLock::WriterLock(const std::string& db_path) : key_(writer_lock_file(db_path).string()) {
  require_writable_directory(db_path);  // the lock file is the first thing a writer creates there
  // `--db results/new/x.db` names a directory that the campaign creates, as it does the work dir.
  std::error_code ec;
  fs::create_directories(fs::path(key_).parent_path(), ec);
  std::lock_guard<std::mutex> g(g_mutex);
  auto& h = g_held[key_];
  if (h.refs == 0) {
    try {
      h.fd = acquire(db_path, key_);
    } catch (...) {
      g_held.erase(key_);
      throw;
    }
    write_record(h.fd);
  }
  ++h.refs;
}

WriterLock::~WriterLock() {
  std::lock_guard<std::mutex> g(g_mutex);
  auto it = g_held.find(key_);
  if (it == g_held.end() || --it->second.refs > 0) return;
  // Unlinked before it is released: a taker that opened this file meanwhile sees it replaced
  // (acquire's same_file check) instead of locking a file nobody else can find.
  ::unlink(key_.c_str());
  ::close(it->second.fd);
  g_held.erase(it);
}

LockProbe probe_writer_lock(const std::string& db_path) {
  LockProbe p;
  const auto file = writer_lock_file(db_path);
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return p;
  auto fl = whole_file(F_WRLCK);
  if (::fcntl(fd, F_OFD_GETLK, &fl) == 0) {
    p.state = fl.l_type == F_UNLCK ? LockProbe::State::Free : LockProbe::State::Held;
    p.holder = read_holder(fd);
  }
  ::close(fd);
  return p;
}

}  // namespace lpbf::campaign
