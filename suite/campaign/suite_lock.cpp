#include "suite/campaign/suite_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include "suite/args.hpp"
#include "suite/run_folder.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

int take_suite_lock(const fs::path& path, const std::string& what) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open " + path.string() + ": " + std::strerror(errno));
  std::string holder;
  {
    char buf[512] = {0};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    if (n > 0) holder.assign(buf, size_t(n));
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
  }
  const long holder_pid = holder.rfind("pid ", 0) == 0 ? std::atol(holder.c_str() + 4) : 0;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    std::string msg = "fdpi suite run: another campaign is running in " + path.parent_path().string() + what;
    if (!holder.empty()) msg += " (" + holder + ")";
    if (holder_pid > 0 && ::kill(pid_t(holder_pid), 0) != 0 && errno == ESRCH)
      msg += "; that suite is gone, but a process it started still holds " + path.string() +
             " (`fuser " + path.string() + "` names it)";
    throw UsageError(msg);
  }
  if (holder_pid > 0 && holder_pid != long(getpid()) && ::kill(pid_t(holder_pid), 0) != 0 && errno == ESRCH)
    std::printf("taking over %s from suite pid %ld, which is gone (killed, or its machine stopped); "
                "its interrupted trials are resumed\n", path.filename().c_str(), holder_pid);
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::string mine = "pid ";
  mine += std::to_string(long(getpid()));
  mine += " on ";
  mine += host;
  mine += " since ";
  mine += utc_now();
  mine += '\n';
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, mine.data(), mine.size(), 0) != ssize_t(mine.size()))
    std::fprintf(stderr, "warning: cannot write the holder into %s: %s\n", path.c_str(), std::strerror(errno));
  return fd;
}


SuiteLock::~SuiteLock() {
  if (::ftruncate(fd, 0) != 0) std::fprintf(stderr, "warning: cannot clear the suite lock: %s\n", std::strerror(errno));
  ::close(fd);
}

bool wait_until_stopped(const fs::path& dir, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (run_dir_locked(dir)) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

}  // namespace fdpi::suite
