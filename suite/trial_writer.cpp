#include "suite/trial_writer.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "suite/run_folder.hpp"
#include "suite/version.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

std::string host_name() {
  char h[256] = {0};
  if (gethostname(h, sizeof h - 1) != 0) return "unknown";
  return h;
}


Status::Status(fs::path d) : dir(std::move(d)), started(utc_now()) {}

void Status::write(const std::string& status, const std::string& msg) const {
  nlohmann::json j = {{"status", status},       {"message", msg},      {"pid", long(getpid())},
                      {"host", host_name()},    {"started", started}, {"updated", utc_now()},
                      {"commit", commit()}};
  try {
    rl::write_file_atomic(dir / "status.json", j.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: %s\n", e.what());
  }
}

int lock_run_dir(const fs::path& dir) {
  const fs::path p = dir / ".lock";
  const int fd = ::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + p.string() + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void write_params(const fs::path& dir, const std::vector<std::pair<std::string, rl::nn::ParamVec<float>*>>& params) {
  std::string b;
  for (auto& [name, v] : params) {
    const uint64_t n = v->size(), len = name.size();
    b.append(reinterpret_cast<const char*>(&len), sizeof len);
    b.append(name);
    b.append(reinterpret_cast<const char*>(&n), sizeof n);
    b.append(reinterpret_cast<const char*>(v->data()), n * sizeof(float));
  }
  rl::write_file_atomic(dir / "checkpoint.bin", b);
}

Durable::~Durable() {
  if (csv_) std::fclose(csv_);
}

void Durable::open(bool resume) {
  uint64_t csv_bytes = 0;
  if (resume) {
    std::string note;
    auto payload = store_.load(note);
    if (!note.empty()) std::fprintf(stderr, "warning: %s\n", note.c_str());
    if (payload) {
      sim::StateIO r(*payload);
      store_.read_position(r);
      r.val("csv.bytes", csv_bytes);
      check_progress(csv_bytes);
      trainer_.persist(r);
      if (rl::RecordRing* ring = trainer_.replay()) {
        store_.restore_ring(*ring, trainer_.resimulator());
        if (!store_.restore_note().empty()) {
          // a rebuilt replay (or a new actions log) is part of the trial's history
          char secs[32];
          std::snprintf(secs, sizeof secs, "%.1f", store_.stats().seconds);
          const std::string line = store_.restore_note() + " (" + secs + " s)";
          std::printf("%s\n", line.c_str());
          std::fflush(stdout);
          std::ofstream(dir_ / "resumes.log", std::ios::app) << "  replay: " << line << "\n";
        }
      }
      if (!r.at_end()) throw sim::StateError("checkpoint has data the code does not read (another version?)");
      resumed_ = true;
    } else {
      std::printf("no checkpoint in %s yet: the trial starts again from step 0\n", (dir_ / "state").c_str());
    }
  }
  const fs::path p = dir_ / "progress.csv";
  if (fs::exists(p)) fs::resize_file(p, csv_bytes);  // rows after the checkpoint are written again
  csv_ = std::fopen(p.c_str(), "ab");
  if (!csv_) throw std::runtime_error("cannot open " + p.string() + ": " + std::strerror(errno));
  header_ = csv_bytes > 0;
  last_ = std::chrono::steady_clock::now();
}

void Durable::check_progress(uint64_t csv_bytes) const {
  const fs::path p = dir_ / "progress.csv";
  const uint64_t have = fs::exists(p) ? fs::file_size(p) : 0;
  if (have < csv_bytes)
    throw sim::StateError(p.string() + " holds " + std::to_string(have) + " bytes, but the checkpoint was written "
                          "when it held " + std::to_string(csv_bytes) + ": rows the trial had written are missing "
                          "(a folder copied while its trial ran, progress.csv before state/checkpoint.bin?); put "
                          "back the whole progress.csv of that checkpoint");
}

void Durable::checkpoint() {
  if (std::fflush(csv_) != 0 || ::fsync(fileno(csv_)) != 0)
    throw std::runtime_error("cannot write " + (dir_ / "progress.csv").string() + ": " + std::strerror(errno));
  uint64_t csv_bytes = uint64_t(std::ftell(csv_));
  store_.save(trainer_.replay(), [&](sim::StateIO& w) {
    w.val("csv.bytes", csv_bytes);
    trainer_.persist(w);
  });
  last_ = std::chrono::steady_clock::now();
}

rl::SafePoint Durable::hook() {
  return [this](bool evaluated) {
    const bool stop = stop_ != 0;
    const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count();
    const double every = s_["checkpoint_every"];
    if (stop || (evaluated && s_.flag("checkpoint_at_eval")) || (every > 0 && since >= every)) checkpoint();
    return stop;
  };
}

void Durable::row(const std::string& fixed_header, const std::string& fixed, const std::vector<std::pair<std::string, double>>& metrics) {
  std::string h = fixed_header;
  for (const auto& [k, v] : metrics) h += "," + k;
  if (!header_) {
    write(h + "\n");
    header_ = true;
    columns_checked_ = true;
  } else if (!columns_checked_) {
    // a resumed trial: the rows this binary writes must have the columns of the file's header
    std::ifstream f(dir_ / "progress.csv");
    std::string have;
    std::getline(f, have);
    if (have != h)
      throw std::runtime_error((dir_ / "progress.csv").string() + " has the columns\n  " + have +
                               "\nbut this binary writes\n  " + h +
                               "\n(a binary of another version); resume the trial with the binary that started it");
    columns_checked_ = true;
  }
  std::string line = fixed;
  for (const auto& [k, v] : metrics) line.append(",").append(exact(v));
  write(line + "\n");
  std::fflush(csv_);
}

void Durable::write(const std::string& text) {
  if (std::fputs(text.c_str(), csv_) < 0)
    throw std::runtime_error("cannot write " + (dir_ / "progress.csv").string() + ": " + std::strerror(errno));
}

void EvalWriter::row(const rl::EvalRow& r) {
  steps = r.steps;
  char times[64];
  std::snprintf(times, sizeof times, "%.3f,%.1f", r.time_total, r.fps);
  std::string line = std::to_string(r.steps) + "," + exact(r.ep_ret) + "," + exact(r.ep_cost) + "," +
                     exact(r.ep_len) + "," + exact(r.train_ret) + "," + exact(r.train_cost) + "," + times + "," +
                     std::to_string(r.updates) + "," + exact(r.feasible_ratio) + "," + exact(r.dual_active) + "," +
                     exact(r.violation_share);
  if (nav) line.append(",").append(exact(r.speed)).append(",").append(exact(r.still_share));
  d.row(std::string("TotalEnvSteps,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,Train/EpRet,Train/EpCost,Time/Total,"
                    "Time/FPS,Train/Updates,FeasibleRatio,DualActive,ViolationShare") +
            (nav ? ",Metrics/Speed,Metrics/StillShare" : ""),
        line, r.metrics);
  if (tty) std::printf("\r\033[K");
  std::printf("step %9ld  EpRet %9.3f  EpCost %7.2f  EpLen %6.1f  fps %7.0f\n", r.steps, r.ep_ret, r.ep_cost, r.ep_len,
              r.fps);
  std::fflush(stdout);
}

void EvalWriter::tick(long s) {
  steps = s;
  if (!tty || s - last_bar < 1000) return;
  last_bar = s;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double frac = double(s) / double(total);
  const double eta = frac > 0 ? secs * (1 - frac) / frac : 0;
  const int w = 30, filled = int(frac * w);
  std::printf("\r[%.*s%*s] %5.1f%%  %ld/%ld  ETA %4.0fs", filled, "##############################", w - filled, "",
              100 * frac, s, total, eta);
  std::fflush(stdout);
}

void on_policy_row(Durable& d, const rl::EpochRow& r, bool nav) {
  char times[64];
  std::snprintf(times, sizeof times, "%.3f,%.1f", r.time_total, r.fps);
  std::string line = std::to_string(r.steps) + "," + std::to_string(r.epoch) + "," + exact(r.ep_ret) + "," +
                     exact(r.ep_cost) + "," + exact(r.ep_len) + "," + std::to_string(r.episodes) + "," +
                     exact(r.value_r) + "," + exact(r.value_c) + "," + times;
  if (nav) line.append(",").append(exact(r.speed)).append(",").append(exact(r.still_share));
  // navigation envs add the freeze instruments: the rollout policy's speed
  d.row(std::string("TotalEnvSteps,Train/Epoch,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,Train/Episodes,"
                    "Value/reward,Value/cost,Time/Total,Time/FPS") +
            (nav ? ",Metrics/Speed,Metrics/StillShare" : ""),
        line, r.metrics);
  std::printf("step %9ld  epoch %4d  EpRet %9.3f  EpCost %7.2f  EpLen %6.1f  fps %7.0f\n", r.steps, r.epoch, r.ep_ret,
              r.ep_cost, r.ep_len, r.fps);
  std::fflush(stdout);
}

}  // namespace fdpi::suite
