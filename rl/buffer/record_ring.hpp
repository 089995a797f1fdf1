// What a replay ring shows the checkpoint's append-only replay log: fixed-size records,
// the slot of the g-th write is g mod capacity, and a count of writes so far. The log
// stores each write once (records appended since the previous checkpoint), so a 2e6-entry
// buffer is never rewritten whole. A ring may also give a compact form of each record
// (the actions log, for rebuilding the replay by re-simulation).
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>

namespace fdpi::rl {

class RecordRing {
 public:
  virtual ~RecordRing() = default;
  virtual size_t capacity() const = 0;
  // slot writes since the buffer was created
  virtual uint64_t written() const = 0;
  virtual size_t record_bytes() const = 0;
  // copy slot's record out of / into the ring (unpack restores the slot's derived state too)
  virtual void pack(size_t slot, char* out) const = 0;
  virtual void unpack(size_t slot, const char* in) = 0;
  // The part of a record that the envs cannot give back (the actions and what the
  // policies attached to them): with it, re-simulating the envs rebuilds the whole record.
  // 0: the ring has no such form (its records are kept in the replay log only).
  virtual size_t compact_bytes() const { return 0; }
  virtual void pack_compact(size_t /*slot*/, char* /*out*/) const {}
};

// Rebuilds full records from compact ones by re-simulating the envs from the trial's
// start: given the compact records of writes 0 .. n-1 (n × compact_bytes), calls
// out(g, record) for every write g in order. Throws sim::StateError when it cannot.
using Resimulator = std::function<void(uint64_t n, const char* compact,
                                       const std::function<void(uint64_t g, const char* record)>& out)>;

// writes / reads consecutive fields of one record
struct RecordWriter {
  char* p;
  template <typename T>
  void put(const T* v, size_t n) {
    std::memcpy(p, v, n * sizeof(T));
    p += n * sizeof(T);
  }
};
struct RecordReader {
  const char* p;
  template <typename T>
  void get(T* v, size_t n) {
    std::memcpy(v, p, n * sizeof(T));
    p += n * sizeof(T);
  }
};

}  // namespace fdpi::rl
