// A small durable journal: an append-only file of text records, one per line, made durable
// by fsync, replayed after a crash. The planner and the executor keep in one what they must
// not forget when they are SIGKILLed (docs/PROTOCOL.md): the requests they acknowledged and
// the final states they published.
//
// A record is a line of space-separated fields; Fields() builds one, Split() reads it back.
// Strings are percent-escaped and doubles written as hexadecimal floats, so every value
// round-trips exactly. A torn last line (a crash mid-write) is dropped on Load().
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace retarget::journal {

/// Where a component keeps its records. Not thread-safe: one owner calls it.
class Journal {
 public:
  virtual ~Journal() = default;
  /// Every durable record, oldest first (what survived the last crash).
  virtual std::vector<std::string> Load() = 0;
  /// Adds a record; durable only after the next Sync().
  virtual void Append(const std::string& record) = 0;
  /// Makes every appended record durable (fsync). Throws std::runtime_error on I/O failure.
  virtual void Sync() = 0;
  /// Atomically replaces the whole journal by `records` (compaction), durable on return.
  virtual void Rewrite(const std::vector<std::string>& records) = 0;
};

/// A journal in a file: appends with write(2), Sync() is fsync(2), Rewrite() writes a new
/// file, fsyncs it, renames it over the old one and fsyncs the folder.
class FileJournal final : public Journal {
 public:
  /// Opens (creating if absent) `path`; its folder is created if missing. Throws
  /// std::runtime_error naming the path when it cannot be opened.
  explicit FileJournal(std::string path);
  ~FileJournal() override;
  FileJournal(const FileJournal&) = delete;
  FileJournal& operator=(const FileJournal&) = delete;

  std::vector<std::string> Load() override;
  void Append(const std::string& record) override;
  void Sync() override;
  void Rewrite(const std::vector<std::string>& records) override;
  const std::string& path() const { return path_; }

 private:
  void Open();
  std::string path_;
  int fd_ = -1;
  std::string pending_;
};

/// A journal in memory, for deterministic tests: Crash() loses what was not synced, as a
/// SIGKILL loses what was not fsync'd.
class MemoryJournal final : public Journal {
 public:
  std::vector<std::string> Load() override { return durable_; }
  void Append(const std::string& record) override { pending_.push_back(record); }
  void Sync() override {
    durable_.insert(durable_.end(), pending_.begin(), pending_.end());
    pending_.clear();
    ++syncs_;
  }
  void Rewrite(const std::vector<std::string>& records) override {
    durable_ = records;
    pending_.clear();
  }
  /// Loses every record appended since the last Sync().
  void Crash() { pending_.clear(); }
  std::size_t size() const { return durable_.size(); }
  std::uint64_t syncs() const { return syncs_; }

 private:
  std::vector<std::string> durable_;
  std::vector<std::string> pending_;
  std::uint64_t syncs_ = 0;
};

/// Builds one record: Fields("A").Add(id).Add(angle).str().
class Fields {
 public:
  explicit Fields(std::string_view tag);
  Fields& Add(std::string_view text);   ///< escaped; may hold any byte
  Fields& Add(const char* text) { return Add(std::string_view(text)); }
  Fields& Add(const std::string& text) { return Add(std::string_view(text)); }
  Fields& Add(std::uint64_t value);
  Fields& Add(double value);            ///< exact (hexadecimal float)
  Fields& Add(bool value) { return Add(std::uint64_t{value ? 1u : 0u}); }
  const std::string& str() const { return text_; }

 private:
  std::string text_;
};

/// Reads a record built by Fields: field 0 is the tag. The getters throw std::runtime_error
/// on a missing or malformed field, so a damaged record is skipped as a whole by its reader.
class Record {
 public:
  explicit Record(const std::string& line);
  const std::string& tag() const { return fields_.at(0); }
  std::size_t size() const { return fields_.size(); }
  std::string Text(std::size_t i) const;
  std::uint64_t Unsigned(std::size_t i) const;
  double Number(std::size_t i) const;
  bool Flag(std::size_t i) const { return Unsigned(i) != 0; }

 private:
  const std::string& At(std::size_t i) const;
  std::vector<std::string> fields_;
};

/// The default folder of a process's durable state: $RETARGET_STATE_DIR if set, else
/// $XDG_STATE_HOME/retarget or ~/.local/state/retarget; then "domain-<id>/<process>".
std::string DefaultStateDir(int domain_id, const std::string& process);

}  // namespace retarget::journal
