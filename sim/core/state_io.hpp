// StateIO: one archive type that either writes a trial's state into a byte string or reads
// it back, so that every stateful class describes its state once, in one persist(io)
// method, for both directions (the checkpoint and the resume can never drift apart).
//
// Every item is stored as (tag, byte count, bytes). Reading checks the tag and, for
// fixed-size items, the count: a checkpoint that does not match the code or the settings
// it is loaded into is refused with the item's name instead of loading garbage.
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace fdpi::sim {

// a checkpoint that cannot be loaded (mismatch, truncation, corruption)
struct StateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class StateIO {
 public:
  // a writer that collects bytes
  StateIO() = default;
  // a reader over bytes (kept by the caller for the reader's lifetime)
  explicit StateIO(std::string_view bytes) : loading_(true), in_(bytes) {}

  bool loading() const { return loading_; }
  const std::string& bytes() const { return out_; }
  // readers: true once every byte has been consumed
  bool at_end() const { return pos_ == in_.size(); }

  // n bytes at p, exactly n expected when reading
  void raw(std::string_view tag, void* p, size_t n) {
    if (!loading_) {
      put_header(tag, n);
      out_.append(static_cast<const char*>(p), n);
      return;
    }
    const uint64_t stored = get_header(tag);
    if (stored != n)
      throw StateError("checkpoint item '" + std::string(tag) + "' holds " + std::to_string(stored) +
                       " bytes where " + std::to_string(n) + " are expected (settings or code differ)");
    take(p, n);
  }

  template <typename T>
    requires std::is_trivially_copyable_v<T>
  void val(std::string_view tag, T& v) {
    raw(tag, &v, sizeof v);
  }

  // a vector of trivially copyable values; `fixed`: its length must match when reading
  template <typename V>
  void vec(std::string_view tag, V& v, bool fixed = true) {
    using T = typename V::value_type;
    static_assert(std::is_trivially_copyable_v<T>);
    if (!loading_) {
      raw(tag, v.data(), v.size() * sizeof(T));
      return;
    }
    if (!fixed) {
      const size_t save = pos_;
      const uint64_t stored = get_header(tag);
      pos_ = save;
      if (stored % sizeof(T) != 0) throw StateError("checkpoint item '" + std::string(tag) + "' is malformed");
      v.resize(stored / sizeof(T));
    }
    raw(tag, v.data(), v.size() * sizeof(T));
  }

  // an Eigen dense object of fixed shape (parameters, moments)
  template <typename E>
  void dense(std::string_view tag, E& m) {
    using T = typename E::Scalar;
    raw(tag, m.data(), size_t(m.size()) * sizeof(T));
  }

  // a string of any length
  void str(std::string_view tag, std::string& s) {
    if (!loading_) {
      raw(tag, s.data(), s.size());
      return;
    }
    const size_t save = pos_;
    const uint64_t n = get_header(tag);
    pos_ = save;
    s.resize(n);
    raw(tag, s.data(), n);
  }

 private:
  void put_header(std::string_view tag, uint64_t n) {
    const uint8_t len = uint8_t(tag.size() < 255 ? tag.size() : 255);
    out_.push_back(char(len));
    out_.append(tag.data(), len);
    out_.append(reinterpret_cast<const char*>(&n), sizeof n);
  }
  uint64_t get_header(std::string_view tag) {
    uint8_t len = 0;
    take(&len, 1);
    if (pos_ + len > in_.size()) throw StateError("checkpoint ends inside item '" + std::string(tag) + "'");
    const std::string_view found = in_.substr(pos_, len);
    pos_ += len;
    if (found != tag.substr(0, len))
      throw StateError("checkpoint item '" + std::string(found) + "' found where '" + std::string(tag) +
                       "' is expected (written by another version or for another algorithm)");
    uint64_t n = 0;
    take(&n, sizeof n);
    return n;
  }
  void take(void* p, size_t n) {
    if (pos_ + n > in_.size()) throw StateError("checkpoint is truncated");
    if (n) std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
  }

  bool loading_ = false;
  std::string out_;
  std::string_view in_;
  size_t pos_ = 0;
};

}  // namespace fdpi::sim
