#pragma once
// A run directory's own files, as `pfsph run` and a restart handle them: the lock that keeps a
// second process out, the numbers of its snapshot files, the status and overrides an earlier
// run left, the temp files of killed writers, an earlier run's files that --force sets
// aside until the new case is built, and a new run's directory as it is prepared before the
// build and put back when the build does not end in a run.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pfsph {

// The number K of a run's snapshot file snapshots/snap_KKKKKK.vtu (Run::write_snapshot's
// name), from the directory entry; none for another file.
std::optional<unsigned> snapshot_number(const std::filesystem::directory_entry& f);

// run.json's status ("finished", "interrupted", ...) of the run in `dir`; "" if unreadable.
std::string previous_status(const std::string& dir);
// The case's name as run.json in `dir` records it (case.case.name); "" if unreadable. A case
// file without [case] name is named after its stem when a run starts, which the restart's
// DIR/case.toml does not give: the restart takes the name from here.
std::string recorded_case_name(const std::string& dir);

// The refusal of a new run into `out` where an earlier run's run.json is (without --force).
std::string earlier_run_refusal(const std::string& out);

// What a run writes that is in `out` now, by name ("series.csv", "snapshots/snap_000000.vtu",
// "snapshots/superseded", ...): what set_aside_earlier_run would move (and --force then
// delete) but for a folder of a file's name, which the run cannot write over (its write fails);
// in the order of kRunDirectoryFiles, then the snapshots sorted. The lock and the temp files
// of killed writers are not among them.
std::vector<std::string> run_files_present(const std::string& out);

// The refusal of a new run into a directory that has no run.json but holds `found`
// (run_files_present, without --force): the run would write over them. Without the directory's
// name: prepare's "--out DIR: " gives it.
std::string run_files_refusal(const std::vector<std::string>& found);

// An exclusive lock on a run directory (flock on DIR/.pfsph.lock), held while this process
// runs in it: a second run, restart or --force into a directory in use is refused instead of
// mixing two runs' files. The kernel drops it when the process ends, however it ends.
class RunDirLock {
 public:
  RunDirLock() = default;
  explicit RunDirLock(const std::string& dir);
  RunDirLock(RunDirLock&& o) noexcept : fd_(std::exchange(o.fd_, -1)), created_(o.created_) {}
  RunDirLock& operator=(RunDirLock&& o) noexcept {
    std::swap(fd_, o.fd_);
    std::swap(created_, o.created_);
    return *this;
  }
  RunDirLock(const RunDirLock&) = delete;
  RunDirLock& operator=(const RunDirLock&) = delete;
  ~RunDirLock();
  // Whether this lock created DIR/.pfsph.lock (it was not there): a command refused after
  // taking it removes the file, leaving the directory as it was.
  bool created() const { return created_; }

 private:
  int fd_ = -1;
  bool created_ = false;
};

// A run directory's overrides.txt: its --set values in force now (io/run_overrides.hpp: the
// last segment; comments and restart markers left out). Every run writes it, empty without
// --set: missing or unreadable, the restart would go on with the case's values instead of the
// run's, so it is an error.
std::vector<std::string> read_overrides(const std::string& dir);

// NAME.tmp.PID of one of the run's files (io/atomic_file.hpp): what a process killed while
// writing leaves behind.
bool is_run_temp_file(const std::string& name);

// Removes the temp files of killed writers in `out` and out/snapshots (the caller holds the
// directory's lock, so no live writer owns them).
void remove_stale_temp_files(const std::string& out);

// --force: an earlier run's files are moved aside until the new case is built, so that a
// case that does not build loses nothing (restore_earlier_run puts them back); once it is
// built, drop_earlier_run deletes them. Only the run's own files move: the top-level ones
// into DIR/.pfsph-replaced, the snapshots into DIR/snapshots/.pfsph-replaced (the same file
// system as each: snapshots/ may be a link to another disk).
std::filesystem::path replaced_dir(const std::string& out);
std::filesystem::path replaced_snapshots_dir(const std::string& out);
void set_aside_earlier_run(const std::string& out);
// Puts what set_aside_earlier_run moved back (over what the new run wrote in its place).
void restore_earlier_run(const std::string& out);
// (what cannot be deleted stays aside, out of the new run's way)
void drop_earlier_run(const std::string& out);

// An earlier run set aside by a --force that never finished its build (killed, or a second
// Ctrl-C; after a first the run puts it back itself): with no run.json beside it that run is
// the directory's, and goes back (true); with a run.json the new run had started, and it goes.
bool settle_interrupted_replacement(const std::string& out);

// Why a run cannot write its files in `out` ("" when it can): a directory (or a link to one) by
// the name of one of them (kRunDirectoryFiles), or a snapshots that is not a directory (a file,
// a dangling link). The text says what --force does when `force`. prepare refuses it before
// the case is built.
std::string layout_refusal(const std::string& out, bool force);

// Why --force cannot replace the run's files in `out` ("" when it can): a directory by the name
// of one of them (it would be set aside and deleted with them; restore_earlier_run puts back
// only files), a snapshots that is not a directory (the run could not write its snapshots), or
// a .pfsph-replaced pfsph did not make (without its marker: the user's, never used or deleted).
std::string force_refusal(const std::string& out);

// The text of a run's file, "" when there is none.
std::string read_file_or_empty(const std::string& path);

// A new run's directory (pfsph run CASE.toml --out DIR [--force]) as the root prepares it
// before the case is built, and puts it back when the build does not end in a run (bad input
// the build finds, a signal during a --force run's build): what DIR/case.toml and
// DIR/overrides.txt held before the run wrote its copies (the case run may be DIR/case.toml
// itself), and whether --force set an earlier run aside (set_aside_earlier_run).
class NewRunDirectory {
 public:
  // (on every rank, after each has looked at `out`: whether the run creates it)
  explicit NewRunDirectory(std::string out);
  // The root's part: creates and locks the directory (into `lock`), refuses a case.toml there
  // that is not a run's copy and (without `force`) any other file the run writes
  // (run_files_present; a case.toml or overrides.txt the same as the run's is not refused) and
  // a directory by a run file's name or a snapshots that is a file (layout_refusal), settles an interrupted --force, sets an earlier run aside under
  // `force` (refused by force_refusal: a directory by a run file's name) and writes the run's case.toml and overrides.txt. Returns "" or the error
  // ("--out DIR: ...", or earlier_run_refusal), the earlier run then put back and a lock file
  // it created removed.
  std::string prepare(const std::string& case_path, const std::vector<std::string>& overrides, bool force,
                      RunDirLock& lock);
  // The root puts the directory back as it was: removed if the run created it (with the folders
  // above it that it made; each only when it holds nothing but the run's copies), else its
  // case.toml and overrides.txt as they were, the earlier run's files back and the lock file
  // removed if the run created it (warnings for what cannot be).
  void undo() const;
  // Whether --force set an earlier run aside (the root's): drop_earlier_run once it is built.
  bool set_aside() const { return set_aside_; }

 private:
  // (the run's copies, its lock file and an empty snapshots/ removed, then the folders it made)
  void remove_created() const;

  std::string out_;
  bool created_dir_;
  std::vector<std::filesystem::path> made_;  // (the folders it creates, `out` first, then those above)
  std::optional<std::string> case_before_, overrides_before_;
  bool set_aside_ = false;  // (--force: the earlier run's files moved aside, see set_aside_earlier_run)
  bool lock_created_ = false;  // (prepare's lock made DIR/.pfsph.lock)
};

}  // namespace pfsph
