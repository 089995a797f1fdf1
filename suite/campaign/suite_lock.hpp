// The campaign folder's lock (`fdpi suite run`) and the wait for trials of a suite that ended.
#pragma once
#include <filesystem>
#include <string>

namespace fdpi::suite {

// The campaign folder's lock: an flock on DIR/.suite.lock, which the kernel releases when the
// suite dies (kill -9 included). Close-on-exec, so that no trial inherits it and outlives the
// suite holding it. The file names its holder (pid, host, start), for the message of a refused
// second campaign and for the note when a rerun takes over from a suite that is gone.
// UsageError when another live suite holds it. Returns the descriptor.
int take_suite_lock(const std::filesystem::path& path, const std::string& what);

// held for the suite's lifetime; on every way out but a kill, the holder's line is cleared
// (so that only a suite that died leaves one for the next run to report)
struct SuiteLock {
  int fd;
  SuiteLock(const std::filesystem::path& path, const std::string& what) : fd(take_suite_lock(path, what)) {}
  ~SuiteLock();
  SuiteLock(const SuiteLock&) = delete;
  SuiteLock& operator=(const SuiteLock&) = delete;
};

// A trial still marked running when its campaign starts: after `kill -9` of a suite, its
// trials receive SIGTERM (their parent-death signal), write a checkpoint and stop, which takes
// a moment. Wait for that (up to `seconds`) instead of refusing the rerun.
bool wait_until_stopped(const std::filesystem::path& dir, double seconds);

}  // namespace fdpi::suite
