#include "rl/train/checkpoint.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace fdpi::rl {
namespace fs = std::filesystem;
namespace {

constexpr char kMagic[8] = {'F', 'D', 'P', 'I', 'C', 'K', 'P', '1'};
constexpr char kChunk[4] = {'R', 'P', 'L', 'C'};
constexpr size_t kChunkHeader = 4 + 8 + 8 + 4 + 4;
constexpr char kActChunk[4] = {'R', 'P', 'L', 'A'};
constexpr size_t kActHeader = 4 + 8 + 8 + 4 + 4 + 4 + 4;
constexpr size_t kChunkRecords = 8192;  // records per appended chunk (bounded scratch)

uint32_t crc(const char* p, size_t n) {
  uLong c = crc32(0L, Z_NULL, 0);
  while (n > 0) {  // zlib takes uInt lengths
    const uInt k = uInt(n > (1u << 30) ? (1u << 30) : n);
    c = crc32(c, reinterpret_cast<const Bytef*>(p), k);
    p += k;
    n -= k;
  }
  return uint32_t(c);
}

[[noreturn]] void io_error(const std::string& what, const fs::path& p) {
  throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(errno));
}

void write_all(int fd, const char* p, size_t n, const fs::path& path) {
  while (n > 0) {
    const ssize_t k = ::write(fd, p, n);
    if (k < 0) {
      if (errno == EINTR) continue;
      io_error("cannot write", path);
    }
    p += k;
    n -= size_t(k);
  }
}

void fsync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return s;
}

// the payload of a checkpoint file, or an empty optional with the reason
std::optional<std::string> parse_checkpoint(const std::string& file, std::string& why) {
  if (file.size() < sizeof kMagic + 8 + 4) {
    why = "truncated (" + std::to_string(file.size()) + " bytes)";
    return std::nullopt;
  }
  if (std::memcmp(file.data(), kMagic, sizeof kMagic) != 0) {
    why = "not an fdpi checkpoint";
    return std::nullopt;
  }
  uint64_t n = 0;
  std::memcpy(&n, file.data() + sizeof kMagic, 8);
  if (file.size() != sizeof kMagic + 8 + n + 4) {
    why = "truncated or padded (" + std::to_string(file.size()) + " bytes, header says " +
          std::to_string(sizeof kMagic + 8 + n + 4) + ")";
    return std::nullopt;
  }
  uint32_t stored = 0;
  std::memcpy(&stored, file.data() + sizeof kMagic + 8 + n, 4);
  if (crc(file.data() + sizeof kMagic + 8, n) != stored) {
    why = "checksum mismatch";
    return std::nullopt;
  }
  return file.substr(sizeof kMagic + 8, n);
}

}  // namespace

// bytes into a new file at tmp, fsync'ed; removed again on failure
void write_synced(const fs::path& tmp, const std::string& bytes) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) io_error("cannot create", tmp);
  try {
    write_all(fd, bytes.data(), bytes.size(), tmp);
    if (::fsync(fd) != 0) io_error("cannot sync", tmp);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
}

void write_file_atomic(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".tmp";
  write_synced(tmp, bytes);
  if (::rename(tmp.c_str(), path.c_str()) != 0) io_error("cannot rename onto", path);
  fsync_dir(path.parent_path().empty() ? fs::path(".") : path.parent_path());
}

TrialStore::TrialStore(fs::path state_dir) : dir_(std::move(state_dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("cannot create the checkpoint folder " + dir_.string() + ": " + ec.message());
}

fs::path TrialStore::log_path(uint64_t gen) const { return dir_ / ("replay." + std::to_string(gen) + ".log"); }

bool TrialStore::has_checkpoint() const {
  return fs::exists(dir_ / "checkpoint.bin") || fs::exists(dir_ / "checkpoint.prev.bin");
}

std::optional<std::string> TrialStore::load(std::string& note) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string reasons;
  bool any = false;
  for (const char* name : {"checkpoint.bin", "checkpoint.prev.bin"}) {
    const fs::path p = dir_ / name;
    if (!fs::exists(p)) continue;
    any = true;
    std::string why;
    auto payload = parse_checkpoint(read_file(p), why);
    if (payload) {
      loaded_prev_ = std::string(name) == "checkpoint.prev.bin";
      if (!reasons.empty()) {
        note = reasons + "; resuming from the previous checkpoint, " + p.string();
        // keep the damaged file for inspection, out of the rotation
        std::error_code ec;
        fs::rename(dir_ / "checkpoint.bin", dir_ / "checkpoint.damaged.bin", ec);
      }
      stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      stats_.ckpt_bytes = payload->size();
      return payload;
    }
    reasons += (reasons.empty() ? "" : "; ") + p.string() + " is damaged: " + why;
  }
  if (any) throw sim::StateError("no usable checkpoint in " + dir_.string() + ": " + reasons);
  return std::nullopt;
}

void TrialStore::read_position(sim::StateIO& io) {
  uint64_t pos[4] = {gen_, log_bytes_, logged_, 0};
  io.val("store.position", pos);
  gen_ = pos[0], log_bytes_ = pos[1], logged_ = pos[2];
  // pos[3]: replay.actions' length + 1, 0 where the checkpoint kept none (or predates it)
  actions_ = pos[3] > 0 ? Actions::on : Actions::unknown;
  act_bytes_ = pos[3] > 0 ? pos[3] - 1 : 0;
  act_logged_ = pos[3] > 0 ? logged_ : 0;
  cur_gen_ = gen_;
  prev_gen_ = loaded_prev_ ? gen_ : 0;  // unknown for an intact checkpoint.prev.bin: keep its log
}

void TrialStore::append_log(RecordRing& ring) {
  const uint64_t written = ring.written(), cap = ring.capacity();
  if (written == logged_) return;
  // only the newest `capacity` writes are still in the ring (older ones were overwritten,
  // and a restore would overwrite them again)
  uint64_t first = logged_;
  if (written - first > cap) first = written - cap;
  const fs::path p = log_path(gen_);
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd < 0) io_error("cannot open the replay log", p);
  try {
    if (::ftruncate(fd, off_t(log_bytes_)) != 0 || ::lseek(fd, off_t(log_bytes_), SEEK_SET) < 0)
      io_error("cannot position the replay log", p);
    const size_t rb = ring.record_bytes();
    std::vector<char> buf;
    for (uint64_t g = first; g < written;) {
      const uint64_t n = std::min<uint64_t>(kChunkRecords, written - g);
      buf.resize(kChunkHeader + n * rb);
      char* data = buf.data() + kChunkHeader;
      for (uint64_t k = 0; k < n; ++k) ring.pack(size_t((g + k) % cap), data + k * rb);
      const uint32_t rb32 = uint32_t(rb), c = crc(data, n * rb);
      std::memcpy(buf.data(), kChunk, 4);
      std::memcpy(buf.data() + 4, &g, 8);
      std::memcpy(buf.data() + 12, &n, 8);
      std::memcpy(buf.data() + 20, &rb32, 4);
      std::memcpy(buf.data() + 24, &c, 4);
      write_all(fd, buf.data(), buf.size(), p);
      log_bytes_ += buf.size();
      g += n;
    }
    if (::fsync(fd) != 0) io_error("cannot sync the replay log", p);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  stats_.appended = written - first;
  logged_ = written;
}

void TrialStore::compact_log(RecordRing& ring) {
  // a new generation holding the ring's current contents only
  ++gen_;
  log_bytes_ = 0;
  const uint64_t written = ring.written();
  logged_ = written > ring.capacity() ? written - ring.capacity() : 0;
  std::error_code ec;
  fs::remove(log_path(gen_), ec);
  append_log(ring);
}

void TrialStore::save(RecordRing* ring, const std::function<void(sim::StateIO&)>& fill) {
  const auto t0 = std::chrono::steady_clock::now();
  stats_.appended = 0;
  if (ring) {
    append_actions(*ring);
    const uint64_t rec = ring->record_bytes() + 1;  // (+1: the chunk headers, generously)
    if (log_bytes_ > 2 * ring->capacity() * rec + 4096) compact_log(*ring);
    else append_log(*ring);
  }
  sim::StateIO io;
  uint64_t pos[4] = {gen_, log_bytes_, logged_, actions_ == Actions::on ? act_bytes_ + 1 : 0};
  io.val("store.position", pos);
  fill(io);
  const std::string& payload = io.bytes();
  std::string file;
  file.reserve(sizeof kMagic + 8 + payload.size() + 4);
  file.append(kMagic, sizeof kMagic);
  const uint64_t n = payload.size();
  file.append(reinterpret_cast<const char*>(&n), 8);
  file.append(payload);
  const uint32_t c = crc(payload.data(), payload.size());
  file.append(reinterpret_cast<const char*>(&c), 4);

  // the new checkpoint is whole on disk before the current one moves aside
  const fs::path cur = dir_ / "checkpoint.bin", prev = dir_ / "checkpoint.prev.bin", tmp = dir_ / "checkpoint.tmp";
  write_synced(tmp, file);
  if (fs::exists(cur)) {
    if (::rename(cur.c_str(), prev.c_str()) != 0) io_error("cannot rename", cur);
    prev_gen_ = cur_gen_;
  }
  if (::rename(tmp.c_str(), cur.c_str()) != 0) io_error("cannot rename onto", cur);
  fsync_dir(dir_);
  cur_gen_ = gen_;
  // log generations that neither checkpoint refers to
  for (uint64_t g = 0; g < std::min(prev_gen_, gen_); ++g) {
    std::error_code ec;
    fs::remove(log_path(g), ec);
  }
  stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.ckpt_bytes = file.size();
  stats_.log_bytes = log_bytes_;
  stats_.actions_bytes = actions_ == Actions::on ? act_bytes_ : 0;
}

// the compact records of writes [first, last) of the ring, as RPLA chunks, to fd
static void write_action_chunks(int fd, const RecordRing& ring, uint64_t first, uint64_t last, const fs::path& p,
                                uint64_t& bytes) {
  const size_t rb = ring.record_bytes(), cb = ring.compact_bytes(), cap = ring.capacity();
  std::vector<char> buf, full(kChunkRecords * rb);
  for (uint64_t g = first; g < last;) {
    const uint64_t n = std::min<uint64_t>(kChunkRecords, last - g);
    buf.resize(kActHeader + n * cb);
    char* data = buf.data() + kActHeader;
    for (uint64_t k = 0; k < n; ++k) {
      ring.pack_compact(size_t((g + k) % cap), data + k * cb);
      ring.pack(size_t((g + k) % cap), full.data() + k * rb);
    }
    const uint32_t cb32 = uint32_t(cb), rb32 = uint32_t(rb), cc = crc(data, n * cb), cf = crc(full.data(), n * rb);
    std::memcpy(buf.data(), kActChunk, 4);
    std::memcpy(buf.data() + 4, &g, 8);
    std::memcpy(buf.data() + 12, &n, 8);
    std::memcpy(buf.data() + 20, &cb32, 4);
    std::memcpy(buf.data() + 24, &rb32, 4);
    std::memcpy(buf.data() + 28, &cc, 4);
    std::memcpy(buf.data() + 32, &cf, 4);
    write_all(fd, buf.data(), buf.size(), p);
    bytes += buf.size();
    g += n;
  }
}

void TrialStore::append_actions(RecordRing& ring) {
  if (actions_ == Actions::off || ring.compact_bytes() == 0) return;
  const uint64_t written = ring.written();
  const fs::path p = actions_path();
  if (actions_ == Actions::unknown) {
    // a new trial (restore_ring settles the unknown state of a resumed one first)
    if (act_logged_ != 0 || written > ring.capacity()) {
      actions_ = Actions::off;
      return;
    }
    actions_ = Actions::on;
    act_bytes_ = 0;
  }
  if (written - act_logged_ > ring.capacity()) {
    // writes overwritten before they were logged: the log can no longer cover every write
    actions_ = Actions::off;
    std::error_code ec;
    fs::remove(p, ec);
    return;
  }
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd < 0) io_error("cannot open the actions log", p);
  try {
    if (::ftruncate(fd, off_t(act_bytes_)) != 0 || ::lseek(fd, off_t(act_bytes_), SEEK_SET) < 0)
      io_error("cannot position the actions log", p);
    write_action_chunks(fd, ring, act_logged_, written, p, act_bytes_);
    if (::fsync(fd) != 0) io_error("cannot sync the actions log", p);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  act_logged_ = written;
}

bool TrialStore::read_log(RecordRing& ring, std::string& why) {
  const fs::path p = log_path(gen_);
  if (logged_ == 0 && log_bytes_ == 0) return true;
  std::error_code ec;
  const uint64_t size = fs::exists(p) ? fs::file_size(p, ec) : 0;
  if (size < log_bytes_) {
    why = "replay log " + p.string() + " holds " + std::to_string(size) + " bytes, the checkpoint needs " +
          std::to_string(log_bytes_);
    return false;
  }
  if (size > log_bytes_) fs::resize_file(p, log_bytes_);  // a tail from an interrupted append
  std::ifstream f(p, std::ios::binary);
  const size_t rb = ring.record_bytes(), cap = ring.capacity();
  std::vector<char> buf;
  uint64_t at = 0, next = 0;
  while (at < log_bytes_) {
    char h[kChunkHeader];
    if (!f.read(h, kChunkHeader) || std::memcmp(h, kChunk, 4) != 0) {
      why = "replay log " + p.string() + " is damaged at byte " + std::to_string(at);
      return false;
    }
    uint64_t g = 0, n = 0;
    uint32_t rb32 = 0, c = 0;
    std::memcpy(&g, h + 4, 8);
    std::memcpy(&n, h + 12, 8);
    std::memcpy(&rb32, h + 20, 4);
    std::memcpy(&c, h + 24, 4);
    if (rb32 != rb) {
      why = "replay log " + p.string() + " has records of another size";
      return false;
    }
    if (at + kChunkHeader + n * rb > log_bytes_ || g < next) {
      why = "replay log " + p.string() + " is damaged at byte " + std::to_string(at);
      return false;
    }
    buf.resize(n * rb);
    if (!f.read(buf.data(), std::streamsize(buf.size())) || crc(buf.data(), buf.size()) != c) {
      why = "replay log " + p.string() + ": checksum mismatch in the chunk at byte " + std::to_string(at);
      return false;
    }
    for (uint64_t k = 0; k < n; ++k) ring.unpack(size_t((g + k) % cap), buf.data() + k * rb);
    next = g + n;
    at += kChunkHeader + n * rb;
  }
  if (next != logged_) {
    why = "replay log " + p.string() + " ends at write " + std::to_string(next) + ", the checkpoint says " +
          std::to_string(logged_);
    return false;
  }
  return true;
}

void TrialStore::rebuild(RecordRing& ring, const Resimulator& resim) {
  const fs::path p = actions_path();
  std::error_code ec;
  const uint64_t size = fs::exists(p) ? fs::file_size(p, ec) : 0;
  if (size < act_bytes_)
    throw sim::StateError("actions log " + p.string() + " holds " + std::to_string(size) + " bytes, the checkpoint needs " +
                          std::to_string(act_bytes_));
  std::ifstream f(p, std::ios::binary);
  const size_t rb = ring.record_bytes(), cb = ring.compact_bytes(), cap = ring.capacity();
  struct Chunk {
    uint64_t first, n;
    uint32_t crc_full;
  };
  std::vector<Chunk> chunks;
  std::vector<char> compact;
  compact.reserve(size_t(act_bytes_));
  uint64_t at = 0, next = 0;
  while (at < act_bytes_) {
    char h[kActHeader];
    if (!f.read(h, kActHeader) || std::memcmp(h, kActChunk, 4) != 0)
      throw sim::StateError("actions log " + p.string() + " is damaged at byte " + std::to_string(at));
    uint64_t g = 0, n = 0;
    uint32_t cb32 = 0, rb32 = 0, cc = 0, cf = 0;
    std::memcpy(&g, h + 4, 8);
    std::memcpy(&n, h + 12, 8);
    std::memcpy(&cb32, h + 20, 4);
    std::memcpy(&rb32, h + 24, 4);
    std::memcpy(&cc, h + 28, 4);
    std::memcpy(&cf, h + 32, 4);
    if (cb32 != cb || rb32 != rb)
      throw sim::StateError("actions log " + p.string() + " has records of another size (" + std::to_string(cb32) +
                            " / " + std::to_string(rb32) + " bytes, the trial's are " + std::to_string(cb) + " / " +
                            std::to_string(rb) + ")");
    if (g != next || at + kActHeader + n * cb > act_bytes_)
      throw sim::StateError("actions log " + p.string() + " is damaged at byte " + std::to_string(at));
    const size_t old = compact.size();
    compact.resize(old + n * cb);
    if (!f.read(compact.data() + old, std::streamsize(n * cb)) || crc(compact.data() + old, n * cb) != cc)
      throw sim::StateError("actions log " + p.string() + ": checksum mismatch in the chunk at byte " + std::to_string(at));
    chunks.push_back({g, n, cf});
    next = g + n;
    at += kActHeader + n * cb;
  }
  const uint64_t written = ring.written();
  if (next != written)
    throw sim::StateError("actions log " + p.string() + " ends at write " + std::to_string(next) +
                          ", the checkpoint's replay holds " + std::to_string(written));
  // re-simulate, checking each chunk of rebuilt records against the CRC of the originals
  size_t ci = 0;
  uint64_t expect = 0, in_chunk = 0;
  uLong c = crc32(0L, Z_NULL, 0);
  const uLong c0 = c;
  resim(written, compact.data(), [&](uint64_t g, const char* rec) {
    if (g != expect || ci >= chunks.size())
      throw sim::StateError("re-simulation gave write " + std::to_string(g) + " where " + std::to_string(expect) +
                            " was due");
    c = crc32(c, reinterpret_cast<const Bytef*>(rec), uInt(rb));
    if (g + cap >= written) ring.unpack(size_t(g % cap), rec);  // the writes still in the ring
    ++expect;
    if (++in_chunk == chunks[ci].n) {
      if (uint32_t(c) != chunks[ci].crc_full)
        throw sim::StateError("re-simulating the envs does not give back the replay's writes " +
                              std::to_string(chunks[ci].first) + " to " +
                              std::to_string(chunks[ci].first + chunks[ci].n - 1) + " (CRC-32 mismatch): the envs "
                              "or the records differ from the binary (or the CPU) that wrote them; copy the trial "
                              "with its replay.*.log to resume it");
      ++ci;
      in_chunk = 0;
      c = c0;
    }
  });
  if (expect != written)
    throw sim::StateError("re-simulation stopped at write " + std::to_string(expect) + " of " + std::to_string(written));
  stats_.resimulated = written;
}

void TrialStore::restore_ring(RecordRing& ring, const Resimulator& resim, bool write) {
  const auto t0 = std::chrono::steady_clock::now();
  note_.clear();
  stats_.resimulated = 0;
  if (ring.written() != logged_)
    throw sim::StateError("checkpoint: the replay holds " + std::to_string(ring.written()) +
                          " writes but its log position says " + std::to_string(logged_));
  std::string why;
  if (!read_log(ring, why)) {
    // a checkpoint written just before its actions log was started (the resume that
    // started it stopped before its first checkpoint): the log's chunks up to the
    // checkpoint's write count
    if (actions_ == Actions::unknown && ring.compact_bytes() > 0 && fs::exists(actions_path())) {
      std::ifstream f(actions_path(), std::ios::binary);
      uint64_t at = 0, next = 0, n = 0;
      char h[kActHeader];
      while (next < ring.written() && f.read(h, kActHeader) && std::memcmp(h, kActChunk, 4) == 0) {
        std::memcpy(&n, h + 12, 8);
        next += n;
        at += kActHeader + n * ring.compact_bytes();
        f.seekg(std::streamoff(at));
      }
      if (next == ring.written()) {
        actions_ = Actions::on;
        act_bytes_ = at;
        act_logged_ = next;
      }
    }
    const bool can = resim && actions_ == Actions::on && ring.compact_bytes() > 0;
    if (!can)
      throw sim::StateError(why + (ring.compact_bytes() == 0 || !resim
                                       ? std::string()
                                       : "; and the checkpoint has no actions log (" + actions_path().string() +
                                             ") to rebuild it from"));
    rebuild(ring, resim);
    note_ = why + ": the replay's " + std::to_string(ring.written()) + " writes were rebuilt by re-simulating the envs "
            "from " + actions_path().string() + " (every chunk's CRC-32 matches the original records)";
    if (write) compact_log(ring);  // a new generation the next checkpoint refers to
  } else if (write && ring.compact_bytes() > 0) {
    std::string was;
    if (actions_ == Actions::on) {
      // the actions log the checkpoint counts on must be there (appending to a missing or
      // shorter one would leave a hole in it)
      std::error_code ec;
      const fs::path p = actions_path();
      if (!fs::exists(p) || fs::file_size(p, ec) < act_bytes_) {
        actions_ = Actions::unknown;
        was = " (the checkpoint's was missing or short)";
      }
    }
    // a checkpoint from before the actions log (or one whose log is gone): start one from
    // the replay if the ring still holds every write
    if (actions_ == Actions::unknown && ring.written() <= ring.capacity()) {
      const fs::path p = actions_path();
      const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) io_error("cannot create the actions log", p);
      act_bytes_ = 0;
      try {
        write_action_chunks(fd, ring, 0, ring.written(), p, act_bytes_);
        if (::fsync(fd) != 0) io_error("cannot sync the actions log", p);
      } catch (...) {
        ::close(fd);
        throw;
      }
      ::close(fd);
      actions_ = Actions::on;
      act_logged_ = ring.written();
      note_ = "started " + p.string() + " from the replay log (" + std::to_string(ring.written()) + " writes)" + was;
    } else if (actions_ == Actions::unknown) {
      actions_ = Actions::off;
    }
  }
  stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.log_bytes = log_bytes_;
  stats_.actions_bytes = actions_ == Actions::on ? act_bytes_ : 0;
}

}  // namespace fdpi::rl
