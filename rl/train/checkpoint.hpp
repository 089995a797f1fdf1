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
//   replay.actions        every write's compact record since the trial began (its actions
//                         and log-weights), append-only: "RPLA" chunks (first write index,
//                         count, compact and full record sizes, CRC-32 of the compact
//                         records, CRC-32 of the full ones, compact records). About 4 % of
//                         the replay log. A trial folder moved without its replay.*.log
//                         resumes by re-simulating the envs from these actions; each chunk
//                         of rebuilt records must match the CRC-32 of the records the trial
//                         wrote, or the resume is refused. Kept only while it covers every
//                         write (dropped if the ring overwrote writes between two checkpoints).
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
  uint64_t actions_bytes = 0;  // size of replay.actions (0: none)
  uint64_t resimulated = 0;    // records rebuilt by re-simulation in the last restore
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
  // ... and, once the trainer has read its own state, the ring's records from the log;
  // when the log is missing or damaged, by re-simulating the envs from replay.actions
  // (resim: the trainer's; empty: no rebuild). With `write` the rebuilt records become a
  // new log generation, and a trial resumed from a checkpoint older than the actions log
  // gets one (when its ring still holds every write); without, nothing in the folder changes.
  void restore_ring(RecordRing& ring, const Resimulator& resim = {}, bool write = true);
  // what restore_ring had to do besides reading the log (empty: nothing)
  const std::string& restore_note() const { return note_; }

  const CheckpointStats& stats() const { return stats_; }

 private:
  std::filesystem::path log_path(uint64_t gen) const;
  std::filesystem::path actions_path() const { return dir_ / "replay.actions"; }
  void append_log(RecordRing& ring);
  void compact_log(RecordRing& ring);
  bool read_log(RecordRing& ring, std::string& why);
  void append_actions(RecordRing& ring);
  void rebuild(RecordRing& ring, const Resimulator& resim);
  enum class Actions { unknown, on, off };  // unknown: a new trial, or a checkpoint without the log
  Actions actions_ = Actions::unknown;
  uint64_t act_bytes_ = 0, act_logged_ = 0;  // replay.actions' length and the writes it covers
  std::string note_;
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
