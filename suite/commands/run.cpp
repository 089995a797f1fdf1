// fdpi run: train one trial and write an OmniSafe-style run folder:
//   config.json   every setting, the seed, the binary's version
//   progress.csv  one row per evaluation (TotalEnvSteps, Metrics/EpRet, Metrics/EpCost, ...)
//   checkpoint.bin the final parameters (name, count, float32 values per vector)
//   status.json   running / finished / failed, with the reason
// fdpi algos: the algorithms with their settings and defaults.
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rl/algo/registry.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/off_policy.hpp"
#include "rl/train/on_policy.hpp"
#include "sim/core/registry.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"

namespace fdpi::suite {
using rl::Settings;
namespace {

std::string json_str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

void write_status(const std::filesystem::path& dir, const std::string& status, const std::string& msg) {
  std::ofstream f(dir / "status.json");
  f << "{\"status\": " << json_str(status) << ", \"message\": " << json_str(msg) << "}\n";
}

// a NaN/inf stopped the trial: everything written is kept, status failed, exit 3
int trial_failed(const std::filesystem::path& dir, const std::string& out, const rl::NonFinite& e) {
  write_status(dir, "failed", e.what());
  std::fprintf(stderr, "error: trial stopped: %s; run folder %s kept, marked failed\n", e.what(), out.c_str());
  return 3;
}

void write_checkpoint(const std::filesystem::path& dir,
                      const std::vector<std::pair<std::string, rl::nn::ParamVec<float>*>>& params) {
  std::ofstream f(dir / "checkpoint.bin", std::ios::binary);
  for (auto& [name, v] : params) {
    const uint64_t n = v->size(), len = name.size();
    f.write(reinterpret_cast<const char*>(&len), sizeof len);
    f.write(name.data(), std::streamsize(len));
    f.write(reinterpret_cast<const char*>(&n), sizeof n);
    f.write(reinterpret_cast<const char*>(v->data()), std::streamsize(n * sizeof(float)));
  }
}

// the on-policy family: one progress row per epoch (OmniSafe's metric names)
int run_on_policy(const std::string& algo, const std::string& env_id, const sim::EnvSpec& spec, const Settings& s,
                  uint64_t seed, const std::filesystem::path& dir, const std::string& out) {
  auto learner = rl::make_on_policy_algorithm(algo, spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
  rl::OnPolicyTrainer trainer(env_id, *learner, s, seed);
  std::ofstream csv(dir / "progress.csv");
  csv << "TotalEnvSteps,Train/Epoch,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,Train/Episodes,Value/reward,"
         "Value/cost,Time/Total,Time/FPS";
  for (const auto& k : learner->metric_names()) csv << "," << k;
  csv << "\n";
  std::printf("run %s on %s, seed %llu, %ld steps -> %s\n", algo.c_str(), env_id.c_str(), (unsigned long long)seed,
              long(s["steps"]), out.c_str());
  std::fflush(stdout);
  auto on_epoch = [&](const rl::EpochRow& r) {
    char line[512];
    std::snprintf(line, sizeof line, "%ld,%d,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.3f,%.1f", r.steps, r.epoch, r.ep_ret,
                  r.ep_cost, r.ep_len, r.episodes, r.value_r, r.value_c, r.time_total, r.fps);
    csv << line;
    for (const auto& [k, v] : r.metrics) {
      std::snprintf(line, sizeof line, ",%.6g", v);
      csv << line;
    }
    csv << "\n";
    csv.flush();
    std::printf("step %9ld  epoch %4d  EpRet %9.3f  EpCost %7.2f  EpLen %6.1f  fps %7.0f\n", r.steps, r.epoch,
                r.ep_ret, r.ep_cost, r.ep_len, r.fps);
    std::fflush(stdout);
  };
  try {
    trainer.run(on_epoch);
  } catch (const rl::NonFinite& e) {
    csv.flush();
    return trial_failed(dir, out, e);
  }
  write_checkpoint(dir, learner->parameters());
  write_status(dir, "finished", "");
  std::printf("finished: run folder %s\n", out.c_str());
  return 0;
}

// the evaluated trainers (the FDPI off-policy family, FCSRL): one progress row per
// evaluation; train(on_eval, on_tick) runs the trial and returns the parameters to save
template <typename Train>
int run_evaluated(const std::string& algo, const std::string& env_id, const Settings& s, uint64_t seed,
                  const std::filesystem::path& dir, const std::string& out, Train&& train) {
  std::ofstream csv(dir / "progress.csv");
  bool header = false;
  const bool tty = isatty(fileno(stdout));
  const long total = long(s["steps"]);
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("run %s on %s, seed %llu, %ld steps -> %s\n", algo.c_str(), env_id.c_str(), (unsigned long long)seed,
              total, out.c_str());
  std::fflush(stdout);
  auto on_eval = [&](const rl::EvalRow& r) {
    if (!header) {
      csv << "TotalEnvSteps,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,Train/EpRet,Train/EpCost,Time/Total,Time/FPS,"
             "Train/Updates,FeasibleRatio,DualActive,ViolationShare";
      for (const auto& [k, v] : r.metrics) csv << "," << k;
      csv << "\n";
      header = true;
    }
    char line[512];
    std::snprintf(line, sizeof line, "%ld,%.6g,%.6g,%.6g,%.6g,%.6g,%.3f,%.1f,%ld,%.6g,%.6g,%.6g", r.steps, r.ep_ret,
                  r.ep_cost, r.ep_len, r.train_ret, r.train_cost, r.time_total, r.fps, r.updates, r.feasible_ratio,
                  r.dual_active, r.violation_share);
    csv << line;
    for (const auto& [k, v] : r.metrics) {
      std::snprintf(line, sizeof line, ",%.6g", v);
      csv << line;
    }
    csv << "\n";
    csv.flush();
    if (tty) std::printf("\r\033[K");
    std::printf("step %9ld  EpRet %9.3f  EpCost %7.2f  EpLen %6.1f  fps %7.0f\n", r.steps, r.ep_ret, r.ep_cost, r.ep_len,
                r.fps);
    std::fflush(stdout);
  };
  long last_bar = 0;
  auto on_tick = [&](long steps) {
    if (!tty || steps - last_bar < 1000) return;
    last_bar = steps;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double frac = double(steps) / double(total);
    const double eta = frac > 0 ? secs * (1 - frac) / frac : 0;
    const int w = 30, filled = int(frac * w);
    std::printf("\r[%.*s%*s] %5.1f%%  %ld/%ld  ETA %4.0fs", filled, "##############################", w - filled, "",
                100 * frac, steps, total, eta);
    std::fflush(stdout);
  };
  try {
    write_checkpoint(dir, train(on_eval, on_tick));
  } catch (const rl::NonFinite& e) {
    csv.flush();
    return trial_failed(dir, out, e);
  }
  write_status(dir, "finished", "");
  if (tty) std::printf("\r\033[K");
  std::printf("finished: run folder %s\n", out.c_str());
  return 0;
}

Settings merged_settings(const std::string& algo) {
  Settings s = rl::algo_settings(algo);
  if (rl::is_fcsrl(algo))
    rl::declare_fcsrl_trainer_settings(s);
  else if (!rl::is_on_policy(algo))
    rl::declare_trainer_settings(s);
  if (algo == "sac-fdpi-paper") s.set("is_beta=1", algo);  // eq. (8): an undecayed product
  return s;
}

}  // namespace

int cmd_algos(const std::vector<std::string>& argv) {
  const Args args(argv, {}, {}, "fdpi algos");
  for (const auto& a : rl::algorithms()) {
    std::printf("%s: %s\n", a.id.c_str(), a.summary.c_str());
    const Settings s = merged_settings(a.id);
    for (const auto& [k, v] : s.values()) std::printf("    %-16s %-10g %s\n", k.c_str(), v, s.docs().at(k).c_str());
  }
  return 0;
}

int cmd_run(const std::vector<std::string>& argv) {
  // --set may repeat: collect those first
  std::vector<std::string> rest, sets;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--set") {
      if (i + 1 >= argv.size()) throw UsageError("fdpi run: --set needs key=value");
      sets.push_back(argv[++i]);
    } else if (argv[i].rfind("--set=", 0) == 0) {
      sets.push_back(argv[i].substr(6));
    } else {
      rest.push_back(argv[i]);
    }
  }
  const Args args(rest, {"algo", "env", "steps", "seed", "out"}, {}, "fdpi run");
  const std::string algo = args.required("algo"), env_id = args.required("env");
  Settings s;
  try {
    s = merged_settings(algo);
  } catch (const rl::UnknownSetting& e) {
    throw UsageError(std::string("fdpi run: ") + e.what());
  }
  const sim::RegistryEntry* entry = sim::find_env(env_id);
  if (!entry) sim::make_env(env_id);  // UnknownEnv with the close matches
  // spec §1: the FDPI trainer scales velocity-task rewards (the OmniSafe runs do not)
  if (s.has("reward_scale") && env_id.find("Velocity") != std::string::npos && env_id.find("Swimmer") == std::string::npos)
    s.set("reward_scale=0.01", algo);
  for (const auto& a : sets) {
    try {
      s.set(a, algo);
    } catch (const rl::UnknownSetting& e) {
      throw UsageError(std::string("fdpi run: ") + e.what());
    }
  }
  if (args.has("steps")) s.set("steps=" + std::to_string(args.integer("steps", 0, 1, 1000000000)), algo);
  const uint64_t seed = args.seed("seed", 0);
  if (rl::is_on_policy(algo)) {
    if (s["steps"] < 1 || s["steps_per_epoch"] < 1 || s["batch"] < 1 || s["update_iters"] < 1 || s["eval_every"] < 1 ||
        s["steps_per_epoch"] > s["steps"])
      throw UsageError("fdpi run: steps, steps_per_epoch, batch, update_iters and eval_every must be >= 1, and "
                       "steps_per_epoch <= steps");
  } else if (rl::is_fcsrl(algo)) {
    try {
      rl::Fcsrl<float>::validate(s);
    } catch (const rl::UnknownSetting& e) {
      throw UsageError(std::string("fdpi run: ") + e.what());
    }
    if (s["steps"] < 1 || s["eval_every"] < 1 || s["eval_episodes"] < 1 || s["num_envs"] < 1 || s["batch"] < 1 ||
        s["buffer"] < 1 || s["action_repeat"] < 1 || s["collect_per_step"] < 1 || s["warmup_episodes"] < 0)
      throw UsageError("fdpi run: steps, eval_every, eval_episodes, num_envs, batch, buffer, action_repeat and "
                       "collect_per_step must be >= 1, warmup_episodes >= 0");
  } else if (s["steps"] < 1 || s["eval_every"] < 1 || s["num_envs"] < 1 || s["batch"] < 1 || s["buffer"] < s["batch"]) {
    throw UsageError("fdpi run: steps, eval_every, num_envs and batch must be >= 1 and buffer >= batch");
  }
  // the default folder never overwrites an earlier run: runs/<algo>-<env>-s<seed>[-N]
  std::string out = args.str("out", "");
  if (out.empty()) {
    const std::string base = "runs/" + algo + "-" + env_id + "-s" + std::to_string(seed);
    out = base;
    for (int n = 2; std::filesystem::exists(std::filesystem::path(out) / "progress.csv"); ++n)
      out = base + "-" + std::to_string(n);
  }
  const std::filesystem::path dir(out);
  std::filesystem::create_directories(dir);
  if (std::filesystem::exists(dir / "progress.csv"))
    throw UsageError("fdpi run: " + out + " already holds a run (progress.csv); choose another --out");

  {
    std::ofstream f(dir / "config.json");
    f << "{\n  \"algo\": " << json_str(algo) << ",\n  \"env\": " << json_str(env_id) << ",\n  \"seed\": " << seed
      << ",\n  \"version\": " << json_str(FDPI_VERSION) << ",\n  \"settings\": {";
    bool first = true;
    for (const auto& [k, v] : s.values()) {
      f << (first ? "\n" : ",\n") << "    " << json_str(k) << ": " << v;
      first = false;
    }
    f << "\n  }\n}\n";
  }
  write_status(dir, "running", "");

  Eigen::setNbThreads(1);
  const sim::EnvSpec& spec = entry->spec;
  if (rl::is_on_policy(algo)) return run_on_policy(algo, env_id, spec, s, seed, dir, out);
  if (rl::is_fcsrl(algo)) {
    auto learner = rl::make_fcsrl(spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
    rl::FcsrlTrainer trainer(env_id, *learner, s, seed);
    return run_evaluated(algo, env_id, s, seed, dir, out, [&](auto& on_eval, auto& on_tick) {
      trainer.run(on_eval, on_tick);
      return learner->parameters();
    });
  }
  auto learner = rl::make_algorithm(algo, spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
  rl::OffPolicyTrainer trainer(env_id, *learner, s, seed);
  return run_evaluated(algo, env_id, s, seed, dir, out, [&](auto& on_eval, auto& on_tick) {
    trainer.run(on_eval, on_tick);
    return learner->parameters();
  });
}

}  // namespace fdpi::suite
