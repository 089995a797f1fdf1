// Durable trial state in a run folder (`state/`):
//   checkpoint.bin        the newest checkpoint: "FDPICKP1", payload size, payload, CRC-32
//   checkpoint.prev.bin   the one before it, used when the newest is damaged
//   replay.<gen>.log      the replay records, append-only: chunks of consecutive writes
//                         ("RPLC", first write index, count, record size, CRC-32, records)
// A checkpoint is written to a temporary file, fsync'ed and renamed over the previous one
// (which becomes checkpoint.prev.bin), so a kill at any instant leaves a whole checkpoint.
// Before it, the records written to the replay since the last checkpoint are appended to
// the log and fsync'ed; the checkpoint stores the log's length, and a resume truncates the
// log to it (a kill during an append leaves a tail that no checkpoint refers to). When the
// log holds more than twice the ring's capacity (a buffer smaller than the trial), the
// next checkpoint starts a new generation holding only the ring's current contents.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "rl/buffer/record_ring.hpp"
#include "sim/core/state_io.hpp"

namespace fdpi::rl {

struct CheckpointStats {
  double seconds = 0;        // wall time of the last save() or restore
  uint64_t ckpt_bytes = 0;   // size of checkpoint.bin
  uint64_t log_bytes = 0;    // size of the replay log
  uint64_t appended = 0;     // records appended by the last save()
};

class TrialStore {
 public:
  explicit TrialStore(std::filesystem::path state_dir);

  const std::filesystem::path& dir() const { return dir_; }
  bool has_checkpoint() const;

  // the newest checkpoint whose checksum holds; `note` says when the previous one had to
  // be used and why. nullopt when there is none; StateError when checkpoints exist but
  // none is usable.
  std::optional<std::string> load(std::string& note);

  // write a checkpoint: append the ring's new records (if any) to the log, then the
  // payload that fill() writes after the store's own log position
  void save(RecordRing* ring, const std::function<void(sim::StateIO&)>& fill);

  // after load(): read the store's log position from the payload reader (the first items)
  void read_position(sim::StateIO& io);
  // ... and, once the trainer has read its own state, the ring's records from the log
  void restore_ring(RecordRing& ring);

  const CheckpointStats& stats() const { return stats_; }

 private:
  std::filesystem::path log_path(uint64_t gen) const;
  void append_log(RecordRing& ring);
  void compact_log(RecordRing& ring);
  std::filesystem::path dir_;
  uint64_t gen_ = 0, log_bytes_ = 0, logged_ = 0;  // log generation, its length, writes in it up to
  uint64_t cur_gen_ = 0, prev_gen_ = 0;            // generations of checkpoint.bin and .prev.bin
  bool loaded_prev_ = false;
  CheckpointStats stats_;
};

// writes `bytes` to `path` atomically: temporary file, fsync, rename, fsync of the folder;
// errors (disk full, permissions) throw std::runtime_error naming the file
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes);

}  // namespace fdpi::rl
