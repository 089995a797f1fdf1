// _fdpi_envs: the C++ VecEnv as a Python extension (pybind11, NumPy). The Python package
// fdpi_envs (python/fdpi_envs/__init__.py) wraps it with Safety-Gymnasium's API; this file
// only moves arrays across and turns every refusal into a Python exception.
//
// step() copies the actions into the env's own float32 buffer (so any C-ordered or strided,
// writable or read-only float32/float64 array is accepted), releases the GIL while the envs
// step (OpenMP threads, as fdpi steps them), and returns fresh NumPy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sim/core/memory.hpp"
#include "sim/core/registry.hpp"
#include "sim/core/vec_env.hpp"
#include "sim/nav/nav_env.hpp"
#include "sim/render/render.hpp"

namespace py = pybind11;
using fdpi::sim::VecEnv;

namespace {

// the most envs one object may hold, whatever the memory: beyond it a typo is likelier than intent
constexpr int64_t kMaxEnvs = 1 << 20;

std::string gib(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
  return buf;
}

[[noreturn]] void raise(PyObject* type, const std::string& msg) {
  PyErr_SetString(type, msg.c_str());
  throw py::error_already_set();
}

class PyVecEnv {
 public:
  PyVecEnv(const std::string& id, int64_t num_envs, const py::int_& seed, std::optional<int64_t> threads, bool record) {
    if (!fdpi::sim::find_env(id)) {
      std::string msg = "unknown env id '" + id + "'";
      const auto close = fdpi::sim::close_matches(id);
      if (!close.empty()) {
        msg += "; closest: ";
        for (size_t i = 0; i < close.size(); ++i) msg += (i ? ", " : "") + close[i];
      }
      raise(PyExc_ValueError, msg + " (fdpi_envs.envs() lists every id)");
    }
    if (num_envs < 1)
      raise(PyExc_ValueError, "num_envs must be >= 1 (got " + std::to_string(num_envs) + ")");
    const double need = fdpi::sim::env_memory_bytes(double(num_envs));
    const double have = fdpi::sim::available_memory_bytes();
    if (num_envs > kMaxEnvs || (have > 0 && need > have))
      raise(PyExc_ValueError, "num_envs = " + std::to_string(num_envs) + " would need about " + gib(need) +
                                  " (4 MiB per env) against " + gib(have) + " available; at most " +
                                  std::to_string(kMaxEnvs) + " envs, and no more than the memory holds");
    int nthreads = int(std::min<int64_t>(num_envs, std::max(1u, std::thread::hardware_concurrency())));
    if (threads) {
      if (*threads < 1 || *threads > 4096)
        raise(PyExc_ValueError, "threads must be None or 1..4096 (got " + std::to_string(*threads) + ")");
      nthreads = int(*threads);
    }
    env_ = std::make_unique<VecEnv>(id, int(num_envs), to_seed(seed), nthreads);
    n_ = int(num_envs);
    obs_dim_ = env_->spec().obs_dim;
    act_dim_ = env_->spec().act_dim;
    actions_.assign(size_t(n_) * act_dim_, 0.f);
    threads_ = nthreads;
    record_ = record;
    if (record_ && env_->spec().family != "nav")
      raise(PyExc_ValueError, "record=True draws navigation envs only; " + id + " is a " + env_->spec().family +
                                  " env");
  }

  py::tuple reset(std::optional<py::int_> seed) {
    check_open("reset");
    if (seed) env_->seed(to_seed(*seed));
    {
      py::gil_scoped_release unlocked;
      env_->reset();
    }
    if (record_) {
      traces_.clear();
      for (int i = 0; i < n_; ++i) traces_.push_back(fdpi::sim::render::begin_trace(nav(i)));
    }
    reset_done_ = true;
    return py::make_tuple(obs_array(env_->obs()), py::dict());
  }

  py::tuple step(const py::handle& actions) {
    check_open("step");
    if (!reset_done_) raise(PyExc_RuntimeError, "step() before reset(): call reset() first");
    read_actions(actions);
    for (int i = 0; i < n_; ++i) {
      try {
        fdpi::sim::check_action_finite(env_->spec(), &actions_[size_t(i) * act_dim_], env_->env(i).elapsed_steps());
      } catch (const fdpi::sim::BadAction& e) {
        raise(PyExc_ValueError, "env " + std::to_string(i) + " of " + std::to_string(n_) + ": " + e.what());
      }
    }
    {
      py::gil_scoped_release unlocked;
      env_->step(actions_.data());
    }
    ++steps_;

    py::array_t<double> reward(n_), cost(n_);
    py::array_t<bool> terminated(n_), truncated(n_), goal(n_), all(n_);
    double* r = reward.mutable_data();
    double* c = cost.mutable_data();
    bool* te = terminated.mutable_data();
    bool* tr = truncated.mutable_data();
    bool* g = goal.mutable_data();
    bool* a = all.mutable_data();
    int ended = 0;
    for (int i = 0; i < n_; ++i) {
      r[i] = env_->rewards()[i];
      c[i] = env_->costs()[i];
      te[i] = env_->terminated(i);
      tr[i] = env_->truncated(i);
      g[i] = env_->goal_met(i);
      a[i] = true;
      ended += env_->done(i);
    }
    if (record_) {
      for (int i = 0; i < n_; ++i) {
        if (env_->done(i))
          traces_[i] = fdpi::sim::render::begin_trace(nav(i));
        else
          fdpi::sim::render::record_step(traces_[i], nav(i), env_->costs()[i], env_->goal_met(i));
      }
    }
    py::dict info;
    info["goal_met"] = goal;
    info["_goal_met"] = all;
    if (ended) {
      // Gymnasium 0.28's vector envs: the terminal observation and info of every env that
      // ended, None elsewhere, with a mask of where they are
      const std::vector<py::ssize_t> shape{n_};
      py::array final_obs(py::dtype("O"), shape), final_info(py::dtype("O"), shape);
      py::array_t<bool> mask(n_);
      bool* m = mask.mutable_data();
      auto* fo = static_cast<PyObject**>(final_obs.mutable_data());
      auto* fi = static_cast<PyObject**>(final_info.mutable_data());
      for (int i = 0; i < n_; ++i) {
        m[i] = env_->done(i);
        py::object o = py::none(), d = py::none();
        if (m[i]) {
          py::array_t<float> row(obs_dim_);
          std::memcpy(row.mutable_data(), env_->final_obs() + size_t(i) * obs_dim_, sizeof(float) * obs_dim_);
          o = std::move(row);
          py::dict one;
          one["goal_met"] = py::bool_(env_->goal_met(i));
          d = std::move(one);
        }
        // the object arrays start as None entries (NumPy fills them so): swap in ours
        Py_XDECREF(fo[i]);
        fo[i] = o.release().ptr();
        Py_XDECREF(fi[i]);
        fi[i] = d.release().ptr();
      }
      info["final_observation"] = final_obs;
      info["_final_observation"] = mask;
      info["final_info"] = final_info;
      info["_final_info"] = mask;
    }
    return py::make_tuple(obs_array(env_->obs()), reward, cost, terminated, truncated, info);
  }

  void render(const std::string& path, int index, int pixels) {
    check_open("render");
    if (env_->spec().family != "nav")
      raise(PyExc_ValueError, "render() draws navigation envs only; " + env_->spec().id + " is a " +
                                  env_->spec().family + " env");
    if (!reset_done_) raise(PyExc_RuntimeError, "render() before reset(): call reset() first");
    if (index < 0 || index >= n_)
      raise(PyExc_IndexError, "index " + std::to_string(index) + " out of range (0.." + std::to_string(n_ - 1) + ")");
    if (pixels < 16 || pixels > 8192) raise(PyExc_ValueError, "pixels must be 16..8192 (got " + std::to_string(pixels) + ")");
    const std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
    if (ext != ".svg" && ext != ".png") raise(PyExc_ValueError, "render() writes .svg or .png files (got '" + path + "')");
    fdpi::sim::render::Trace t = record_ ? traces_[index] : fdpi::sim::render::begin_trace(nav(index));
    fdpi::sim::render::end_trace(t, nav(index));
    try {
      fdpi::sim::render::write_trace(t, path, pixels);
    } catch (const std::exception& e) {
      raise(PyExc_OSError, e.what());
    }
  }

  void close() { env_.reset(), closed_ = true, traces_.clear(); }
  bool closed() const { return closed_; }
  int num_envs() const { return n_; }
  int threads() const { return threads_; }
  int64_t steps() const { return steps_; }
  const fdpi::sim::EnvSpec& spec() const {
    if (!env_) raise(PyExc_RuntimeError, "this env is closed");
    return env_->spec();
  }

 private:
  std::unique_ptr<VecEnv> env_;
  int n_ = 0, obs_dim_ = 0, act_dim_ = 0, threads_ = 1;
  bool closed_ = false, reset_done_ = false, record_ = false;
  int64_t steps_ = 0;
  std::vector<float> actions_;
  std::vector<fdpi::sim::render::Trace> traces_;

  void check_open(const char* what) const {
    if (closed_) raise(PyExc_RuntimeError, std::string(what) + "() on a closed env (close() was called)");
  }
  const fdpi::sim::nav::NavEnv& nav(int i) { return dynamic_cast<const fdpi::sim::nav::NavEnv&>(env_->env(i)); }

  static uint64_t to_seed(const py::int_& s) {
    if (PyObject_RichCompareBool(s.ptr(), py::int_(0).ptr(), Py_LT) == 1)
      raise(PyExc_ValueError, "seed must be a non-negative integer below 2**64 (got " + py::repr(s).cast<std::string>() + ")");
    const unsigned long long v = PyLong_AsUnsignedLongLong(s.ptr());
    if (v == (unsigned long long)-1 && PyErr_Occurred()) {
      PyErr_Clear();
      raise(PyExc_ValueError, "seed must be a non-negative integer below 2**64 (got " + py::repr(s).cast<std::string>() + ")");
    }
    return uint64_t(v);
  }

  py::array_t<float> obs_array(const float* src) const {
    py::array_t<float> o({n_, obs_dim_});
    std::memcpy(o.mutable_data(), src, sizeof(float) * size_t(n_) * obs_dim_);
    return o;
  }

  // the actions into actions_: a NumPy array of shape (num_envs, act_dim) and a float dtype
  void read_actions(const py::handle& h) {
    const std::string want = "(" + std::to_string(n_) + ", " + std::to_string(act_dim_) + ")";
    if (!py::isinstance<py::array>(h))
      raise(PyExc_TypeError, "actions must be a NumPy array of shape " + want + " and dtype float32 (got " +
                                 py::str(py::type::handle_of(h)).cast<std::string>() + ")");
    py::array a = py::reinterpret_borrow<py::array>(h);
    const char kind = a.dtype().kind();
    const auto size = a.dtype().itemsize();
    if (kind != 'f' || (size != 4 && size != 8))
      raise(PyExc_TypeError, "actions must have dtype float32 (float64 is rounded to float32); got " +
                                 py::str(a.dtype()).cast<std::string>());
    if (a.ndim() != 2 || a.shape(0) != n_ || a.shape(1) != act_dim_) {
      std::string got = "(";
      for (py::ssize_t d = 0; d < a.ndim(); ++d) got += (d ? ", " : "") + std::to_string(a.shape(d));
      got += a.ndim() == 1 ? ",)" : ")";
      raise(PyExc_ValueError, "actions must have shape " + want + " (num_envs, act_dim) for " + env_->spec().id +
                                  "; got " + got);
    }
    const py::ssize_t s0 = a.strides(0), s1 = a.strides(1);
    const auto* base = static_cast<const char*>(a.data());
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < act_dim_; ++j) {
        const char* p = base + i * s0 + j * s1;
        float v;
        if (size == 4) {
          std::memcpy(&v, p, 4);
        } else {
          double d;
          std::memcpy(&d, p, 8);
          v = float(d);
        }
        actions_[size_t(i) * act_dim_ + j] = v;
      }
  }
};

py::dict spec_dict(const fdpi::sim::EnvSpec& s) {
  py::dict d;
  d["id"] = s.id;
  d["family"] = s.family;
  d["obs_dim"] = s.obs_dim;
  d["act_dim"] = s.act_dim;
  d["max_episode_steps"] = s.max_steps;
  d["act_low"] = s.act_low;
  d["act_high"] = s.act_high;
  d["control_dt"] = s.control_dt;
  d["costs"] = s.costs;
  d["variant_of"] = s.variant_of;
  return d;
}

}  // namespace

PYBIND11_MODULE(_fdpi_envs, m) {
  m.doc() = "The fdpi simulators (navigation on Box2D, velocity tasks on ODE) as batched envs";
  m.def(
      "envs",
      [] {
        py::list out;
        for (const auto& e : fdpi::sim::registry()) out.append(spec_dict(e.spec));
        return out;
      },
      "every registered env id with its sizes, in registration order");
  py::class_<PyVecEnv>(m, "VecEnv")
      .def(py::init<const std::string&, int64_t, const py::int_&, std::optional<int64_t>, bool>(), py::arg("env_id"),
           py::arg("num_envs") = 1, py::arg("seed") = py::int_(0), py::arg("threads") = py::none(), py::arg("record") = false)
      .def("reset", &PyVecEnv::reset, py::arg("seed") = py::none())
      .def("step", &PyVecEnv::step, py::arg("actions"))
      .def("render", &PyVecEnv::render, py::arg("path"), py::arg("index") = 0, py::arg("pixels") = 640)
      .def("close", &PyVecEnv::close)
      .def_property_readonly("closed", &PyVecEnv::closed)
      .def_property_readonly("num_envs", &PyVecEnv::num_envs)
      .def_property_readonly("threads", &PyVecEnv::threads)
      .def_property_readonly("steps", &PyVecEnv::steps)
      .def_property_readonly("spec", [](const PyVecEnv& v) { return spec_dict(v.spec()); });
}
