// Writing a run folder while its trial runs (`fdpi run`): status.json, the trial's lock, the
// final parameters, and the durable run (progress.csv rows, the checkpoints, the trainers'
// safe-point hook), with the progress-row writers of the trainer families.
#pragma once
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "rl/algo/settings.hpp"
#include "rl/nn/mlp.hpp"
#include "rl/train/checkpoint.hpp"
#include "rl/train/off_policy.hpp"
#include "rl/train/on_policy.hpp"

namespace fdpi::suite {

std::string host_name();

// status.json, written atomically: status, message, pid, host, start time, last update
struct Status {
  std::filesystem::path dir;
  std::string started;
  explicit Status(std::filesystem::path d);
  void write(const std::string& status, const std::string& msg) const;  // a failed write is a warning
};

// an exclusive lock on DIR/.lock for the trial's lifetime (released by the kernel when the
// process dies, kill -9 included): the test of "is this trial still running"; -1 when held
int lock_run_dir(const std::filesystem::path& dir);

// checkpoint.bin: the final parameters (name, count, float32 values per vector)
void write_params(const std::filesystem::path& dir,
                  const std::vector<std::pair<std::string, rl::nn::ParamVec<float>*>>& params);

// One trial's durable run: the progress file, the checkpoint store and the safe-point hook
// that writes checkpoints (at evaluations, every checkpoint_every seconds, on a signal).
class Durable {
 public:
  // `stop`: set (by a signal handler) when the trial is to checkpoint and stop
  Durable(const std::filesystem::path& dir, const rl::Settings& s, rl::Trainer& t, const volatile std::sig_atomic_t& stop)
      : dir_(dir), s_(s), trainer_(t), store_(dir / "state"), stop_(stop) {}
  ~Durable();

  // load the newest checkpoint (if any) into the trainer and open progress.csv where it left off
  void open(bool resume);
  bool resumed() const { return resumed_; }

  // the rows the checkpoint counted must all be in progress.csv (checked before anything changes)
  void check_progress(uint64_t csv_bytes) const;
  std::FILE* csv() const { return csv_; }

  void checkpoint();

  // the trainers' safe-point hook
  rl::SafePoint hook();

  const rl::CheckpointStats& stats() const { return store_.stats(); }

  // one progress row: the fixed columns, then the metrics; the header (fixed names, then the
  // metric names) before the first row of the file
  void row(const std::string& fixed_header, const std::string& fixed, const std::vector<std::pair<std::string, double>>& metrics);

 private:
  std::filesystem::path dir_;
  const rl::Settings& s_;
  rl::Trainer& trainer_;
  rl::TrialStore store_;
  const volatile std::sig_atomic_t& stop_;
  void write(const std::string& text);
  std::FILE* csv_ = nullptr;
  bool header_ = false, resumed_ = false, columns_checked_ = false;
  std::chrono::steady_clock::time_point last_;
};

// the evaluated trainers' progress rows (the FDPI off-policy family, FCSRL), with a progress
// bar on a terminal
struct EvalWriter {
  Durable& d;
  bool tty;
  long total;
  bool nav;  // navigation envs add the freeze instruments (the evaluation's speed)
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  long last_bar = 0, steps = 0;
  void row(const rl::EvalRow& r);
  void tick(long s);
};

// the on-policy family's progress rows (one per epoch)
void on_policy_row(Durable& d, const rl::EpochRow& r, bool nav);

}  // namespace fdpi::suite
