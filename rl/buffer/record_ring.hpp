// What a replay ring shows the checkpoint's append-only replay log: fixed-size records,
// the slot of the g-th write is g mod capacity, and a count of writes so far. The log
// stores each write once (records appended since the previous checkpoint), so a 2e6-entry
// buffer is never rewritten whole.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>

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
};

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
