// vecenv_dump: the C++ side of the Python module's bit-identity test. Steps a VecEnv (linked
// from the same libraries as fdpi, not the module's) with recorded actions and writes what it
// returns, raw, in step order:
//   the first observations after reset()                  num_envs x obs_dim float32
//   then per step: observations                           num_envs x obs_dim float32
//                  terminal observations (0 where not done) num_envs x obs_dim float32
//                  rewards, costs                         num_envs float32 each
//                  terminated, truncated, goal_met        num_envs uint8 each
// usage: vecenv_dump ENV_ID NUM_ENVS SEED THREADS ACTIONS_FILE OUT_FILE
//   ACTIONS_FILE: steps x num_envs x act_dim float32, raw
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "sim/core/vec_env.hpp"

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: vecenv_dump ENV_ID NUM_ENVS SEED THREADS ACTIONS_FILE OUT_FILE\n");
    return 2;
  }
  try {
    const int n = std::stoi(argv[2]);
    fdpi::sim::VecEnv v(argv[1], n, std::stoull(argv[3]), std::stoi(argv[4]));
    const int od = v.spec().obs_dim, ad = v.spec().act_dim;
    std::ifstream in(argv[5], std::ios::binary);
    std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t per_step = size_t(n) * ad * sizeof(float);
    if (!in.eof() && !in.good()) throw std::runtime_error(std::string("cannot read ") + argv[5]);
    if (raw.empty() || raw.size() % per_step != 0)
      throw std::runtime_error(std::string(argv[5]) + ": not a whole number of steps of " + std::to_string(per_step) + " bytes");
    const size_t steps = raw.size() / per_step;
    std::ofstream out(argv[6], std::ios::binary);
    auto put = [&](const void* p, size_t bytes) { out.write(static_cast<const char*>(p), std::streamsize(bytes)); };
    v.reset();
    put(v.obs(), sizeof(float) * n * od);
    std::vector<float> final_obs(size_t(n) * od);
    std::vector<unsigned char> te(n), tr(n), g(n);
    for (size_t t = 0; t < steps; ++t) {
      v.step(reinterpret_cast<const float*>(raw.data() + t * per_step));
      for (int i = 0; i < n; ++i) {
        te[i] = v.terminated(i), tr[i] = v.truncated(i), g[i] = v.goal_met(i);
        for (int j = 0; j < od; ++j) final_obs[size_t(i) * od + j] = v.done(i) ? v.final_obs()[size_t(i) * od + j] : 0.f;
      }
      put(v.obs(), sizeof(float) * n * od);
      put(final_obs.data(), sizeof(float) * n * od);
      put(v.rewards(), sizeof(float) * n);
      put(v.costs(), sizeof(float) * n);
      put(te.data(), n), put(tr.data(), n), put(g.data(), n);
    }
    if (!out) throw std::runtime_error(std::string("cannot write ") + argv[6]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vecenv_dump: %s\n", e.what());
    return 1;
  }
  return 0;
}
