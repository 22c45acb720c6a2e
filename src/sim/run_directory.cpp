// A run directory's own files (run_directory.hpp).
#include "sim/run_directory.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fmt/format.h>
#include <iterator>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <tuple>

#include "io/run_files.hpp"
#include "core/warning_log.hpp"
#include "io/atomic_file.hpp"
#include "io/case_file.hpp"
#include "io/run_overrides.hpp"

namespace fs = std::filesystem;

namespace pfsph {

// The number K of a run's snapshot file snapshots/snap_KKKKKK.vtu (Run::write_snapshot's
// name), from the directory entry; none for another file.
std::optional<unsigned> snapshot_number(const fs::directory_entry& f) {
  const std::string name = f.path().filename().string();
  unsigned k = 0;
  if (!f.is_regular_file() || name.size() != 15 || std::sscanf(name.c_str(), "snap_%6u.vtu", &k) != 1)
    return std::nullopt;
  return k;
}

// The case's name as run.json in `dir` records it (its case.name); "" if unreadable.
std::string recorded_case_name(const std::string& dir) {
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(dir + "/run.json"));
    const nlohmann::json* n = nullptr;
    if (j.is_object() && j.contains("case") && j["case"].is_object() && j["case"].contains("case") &&
        j["case"]["case"].is_object() && j["case"]["case"].contains("name"))
      n = &j["case"]["case"]["name"];
    return n && n->is_string() ? n->get<std::string>() : "";
  } catch (const std::exception&) {
    return "";
  }
}

// run.json's status ("finished", "interrupted", ...) of the run in `dir`; "" if unreadable.
std::string previous_status(const std::string& dir) {
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(dir + "/run.json"));
    return j.is_object() && j.contains("status") && j["status"].is_string() ? j["status"].get<std::string>() : "";
  } catch (const std::exception&) {
    return "";
  }
}

// The refusal of a new run into `out` where an earlier run's run.json is (without --force).
std::string earlier_run_refusal(const std::string& out) {
  // (a run killed before its first checkpoint has nothing to continue from: the restart
  // would only say so)
  std::error_code ec;
  if (!fs::exists(fs::path(out) / "checkpoint.bin", ec) && !fs::exists(fs::path(out) / "checkpoint.prev.bin", ec))
    return fmt::format("{}: holds an earlier run (run.json) that left no checkpoint to continue from (it ended "
                       "before its first: `pfsph run --restart` cannot take it up); choose another --out, or pass "
                       "--force to start it again there",
                       out);
  return fmt::format("{}: holds an earlier run (run.json); continue it with `pfsph run --restart {}`, choose "
                     "another --out, or pass --force to overwrite",
                     out, out);
}

// What a run writes that is in `out` now (set_aside_earlier_run's files).
std::vector<std::string> run_files_present(const std::string& out) {
  std::vector<std::string> found;
  std::error_code ec;
  // (a folder of one of those names is not the run's: layout_refusal refuses it)
  for (const char* f : kRunDirectoryFiles)
    if (fs::exists(fs::path(out) / f, ec) && !fs::is_directory(fs::path(out) / f, ec)) found.emplace_back(f);
  const fs::path snaps = fs::path(out) / "snapshots";
  if (!fs::is_directory(snaps, ec)) return found;
  std::vector<std::string> snap_files;
  for (const auto& e : fs::directory_iterator(snaps, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.starts_with("snap_") && name.ends_with(".vtu")) snap_files.push_back("snapshots/" + name);
  }
  std::sort(snap_files.begin(), snap_files.end());
  if (fs::is_directory(snaps / "superseded", ec)) snap_files.emplace_back("snapshots/superseded");
  found.insert(found.end(), snap_files.begin(), snap_files.end());
  return found;
}

// The refusal of a new run into a directory that has no run.json but holds files the run
// writes (after prepare's "--out DIR: ", which names the directory).
std::string run_files_refusal(const std::vector<std::string>& found) {
  std::string names;
  const std::size_t shown = std::min<std::size_t>(found.size(), 3);
  for (std::size_t i = 0; i < shown; ++i) names += (i ? ", " : "") + found[i];
  if (found.size() > shown) names += fmt::format(" and {} more", found.size() - shown);
  return fmt::format("holds files the run would write over ({}), but no run.json: not a run pfsph can "
                     "tell is its own, so they may be yours; move them, choose another --out, or pass "
                     "--force to replace them",
                     names);
}

// An exclusive lock on a run directory (flock on DIR/.pfsph.lock), held while this process
// runs in it: a second run, restart or --force into a directory in use is refused instead of
// mixing two runs' files. The kernel drops it when the process ends, however it ends.
RunDirLock::RunDirLock(const std::string& dir) {
  const std::string path = dir + "/" + kRunLockFile;
  std::error_code ec;
  created_ = !fs::exists(path, ec);
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot create '{}': {}", path, std::strerror(errno)));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw CaseError(fmt::format("{}: another pfsph process is running in this directory; wait for "
                                  "it to end (or stop it), or choose another --out",
                                  dir));
    // (a file system without locks, e.g. some network mounts: the run goes on unguarded)
    warn(fmt::format("cannot lock '{}' ({}): nothing stops a second process from writing into {}", path,
                     std::strerror(err), dir));
  }
}
RunDirLock::~RunDirLock() {
  if (fd_ >= 0) ::close(fd_);
}

// A run directory's overrides.txt: its --set values in force now (io/run_overrides.hpp: the
// last segment; comments and restart markers left out). Every run writes it, empty without
// --set: missing or unreadable, the restart would go on with the case's values instead of the
// run's, so it is an error.
std::vector<std::string> read_overrides(const std::string& dir) {
  return read_override_segments(dir + "/overrides.txt", /*required=*/true).back().lines;
}

// NAME.tmp.PID of one of the run's files (io/atomic_file.hpp): what a process killed while
// writing leaves behind.
bool is_run_temp_file(const std::string& name) {
  const auto k = name.find(".tmp.");
  if (k == std::string::npos || k + 5 == name.size()) return false;
  if (!std::all_of(name.begin() + long(k) + 5, name.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
    return false;
  const std::string base = name.substr(0, k);
  if (base.starts_with("snap_") && base.ends_with(".vtu")) return true;
  return is_run_directory_file(base) && base != kRunLockFile;  // (the lock is not written through a temp file)
}

// Removes the temp files of killed writers in `out` and out/snapshots (the caller holds the
// directory's lock, so no live writer owns them).
void remove_stale_temp_files(const std::string& out) {
  for (const fs::path& dir : {fs::path(out), fs::path(out) / "snapshots"}) {
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> old;  // collected first: removing while iterating is unspecified
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && is_run_temp_file(e.path().filename().string())) old.push_back(e.path());
    for (const auto& f : old) fs::remove(f);
  }
}

// --force: an earlier run's files are moved aside until the new case is built, so that a
// case that does not build loses nothing (restore_earlier_run puts them back); once it is
// built, drop_earlier_run deletes them. Only the run's own files move: the top-level ones
// into DIR/.pfsph-replaced, the snapshots into DIR/snapshots/.pfsph-replaced (the same file
// system as each: snapshots/ may be a link to another disk).
constexpr const char* kReplaced = ".pfsph-replaced";
// The file pfsph writes into each such folder as it makes it: a folder of that name without it
// is the user's own (or any other program's), which pfsph never moves files into, restores
// from or deletes (--force refuses it, force_refusal).
constexpr const char* kSetAsideMarker = ".pfsph-set-aside";

fs::path replaced_dir(const std::string& out) { return fs::path(out) / kReplaced; }
fs::path replaced_snapshots_dir(const std::string& out) { return fs::path(out) / "snapshots" / kReplaced; }

// Whether `dir` is a folder pfsph made to set an earlier run aside in (its marker inside; a
// link is never one: pfsph makes a plain folder).
bool is_own_set_aside(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(fs::symlink_status(dir, ec)) && fs::is_regular_file(fs::symlink_status(dir / kSetAsideMarker, ec));
}

// Makes the set-aside folder `dir` with its marker; one of pfsph's own left by a drop that
// could not delete it is taken as it is. Anything else of that name is an error (never used).
void make_set_aside_folder(const fs::path& dir) {
  if (is_own_set_aside(dir)) return;
  if (!fs::create_directory(dir))
    throw CaseError(fmt::format("{} is there and is not a folder pfsph set aside: it is not used", dir.string()));
  try {
    write_file_atomic((dir / kSetAsideMarker).string(),
                      "pfsph: an earlier run's files, set aside by `pfsph run --force` until the new case is built\n");
  } catch (...) {
    std::error_code ec;
    fs::remove(dir, ec);  // (still empty: made just above)
    throw;
  }
}

// Sets aside what an earlier run wrote into `out` (and only that, kRunDirectoryFiles and its
// snapshots): with --force a new run must not leave the old one's later snapshots, its
// unstable_state.vtu or its checkpoints beside its own, where a `--restart` or a checkpoint
// fallback would pick up the old run's state. Files the user put there (e.g. analysis
// output) stay.
void set_aside_earlier_run(const std::string& out) {
  const fs::path aside = replaced_dir(out), snaps = fs::path(out) / "snapshots", snaps_aside = replaced_snapshots_dir(out);
  try {
    make_set_aside_folder(aside);
    remove_stale_temp_files(out);
    // (a folder of a file's name is not the run's: never moved, restore_earlier_run would
    // not put it back; NewRunDirectory::prepare refuses it under --force)
    for (const char* f : kRunDirectoryFiles)
      if (fs::exists(fs::path(out) / f) && !fs::is_directory(fs::path(out) / f)) fs::rename(fs::path(out) / f, aside / f);
    if (!fs::is_directory(snaps)) return;
    make_set_aside_folder(snaps_aside);
    std::vector<fs::path> old;  // collected first: renaming while iterating is unspecified
    for (const auto& e : fs::directory_iterator(snaps)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && name.starts_with("snap_") && name.ends_with(".vtu")) old.push_back(e.path());
    }
    for (const auto& f : old) fs::rename(f, snaps_aside / f.filename());
    if (fs::is_directory(snaps / "superseded")) fs::rename(snaps / "superseded", snaps_aside / "superseded");
  } catch (...) {
    // (a rename that fails part way: what moved goes back, and the error says why)
    try {
      restore_earlier_run(out);
    } catch (const std::exception& e) {
      throw std::runtime_error(fmt::format("the earlier run's files could not be set aside, nor all put back "
                                           "(some are in {} and {}): {}",
                                           aside.string(), snaps_aside.string(), e.what()));
    }
    throw;
  }
}

// Puts what set_aside_earlier_run moved back (over what the new run wrote in its place).
// Only pfsph's own set-aside folders (is_own_set_aside): a user's folder of that name stays.
void restore_earlier_run(const std::string& out) {
  const fs::path aside = replaced_dir(out), snaps = fs::path(out) / "snapshots", snaps_aside = replaced_snapshots_dir(out);
  const bool own_aside = is_own_set_aside(aside), own_snaps_aside = is_own_set_aside(snaps_aside);
  for (const auto& [from, to, own] : {std::tuple{aside, fs::path(out), own_aside}, std::tuple{snaps_aside, snaps, own_snaps_aside}}) {
    if (!own) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(from))
      if (e.is_regular_file() && e.path().filename() != kSetAsideMarker) files.push_back(e.path());
    for (const auto& f : files) fs::rename(f, to / f.filename());
  }
  // (the superseded snapshots of the earlier run: a folder, where the new run made none)
  if (own_snaps_aside && fs::is_directory(snaps_aside / "superseded") && !fs::exists(snaps / "superseded"))
    fs::rename(snaps_aside / "superseded", snaps / "superseded");
  if (own_snaps_aside) fs::remove_all(snaps_aside);
  if (own_aside) fs::remove_all(aside);
}

// (what cannot be deleted stays aside, out of the new run's way; a user's folder of that
// name is not pfsph's to delete)
void drop_earlier_run(const std::string& out) {
  std::error_code ec;
  if (is_own_set_aside(replaced_snapshots_dir(out))) fs::remove_all(replaced_snapshots_dir(out), ec);
  if (is_own_set_aside(replaced_dir(out))) fs::remove_all(replaced_dir(out), ec);
}

// An earlier run set aside by a --force that never finished its build (killed, or a second
// Ctrl-C; after a first the run puts it back itself): with no run.json beside it that run is
// the directory's, and goes back (true); with a run.json the new run had started, and it goes.
bool settle_interrupted_replacement(const std::string& out) {
  if (!is_own_set_aside(replaced_dir(out)) && !is_own_set_aside(replaced_snapshots_dir(out))) return false;
  if (fs::exists(fs::path(out) / "run.json")) {
    drop_earlier_run(out);
    return false;
  }
  restore_earlier_run(out);
  std::fprintf(stderr, "pfsph: %s: the run that an interrupted --force had set aside is put back\n", out.c_str());
  return true;
}

// Why a run cannot write its files in `out` ("" when it can): a folder (or a link to one) by
// the name of one of the run's files, or a snapshots that is not a folder. Said before the
// case is built, with or without --force (which replaces the run's files, not these).
std::string layout_refusal(const std::string& out, bool force) {
  std::error_code ec;
  for (const char* f : kRunDirectoryFiles)
    if (fs::is_directory(fs::path(out) / f, ec))
      return fmt::format("{} is a directory, where the run writes a file of that name: {}; move it away, or "
                         "choose another --out",
                         f, force ? "--force replaces the run's own files, not a directory"
                                  : "the run does not write over a directory");
  const fs::path snaps = fs::path(out) / "snapshots";
  if (fs::exists(fs::symlink_status(snaps, ec)) && !fs::is_directory(snaps, ec))
    return fmt::format("snapshots is not a directory, where the run keeps its snapshot folder: {}; move it away, "
                       "or choose another --out",
                       force ? "--force replaces the run's own files, not a file of that name"
                             : "the run does not write over a file, nor into a link that leads to none");
  return {};
}

// Why --force cannot replace the run's files in `out` ("" when it can): layout_refusal's
// folder or file, or a .pfsph-replaced that pfsph did not make.
std::string force_refusal(const std::string& out) {
  std::error_code ec;
  if (std::string why = layout_refusal(out, true); !why.empty()) return why;
  // (the folders --force sets the earlier run aside in, then deletes: one of those names that
  // pfsph did not make, without its marker, may hold the user's files)
  for (const auto& [aside, name] : {std::pair{replaced_dir(out), std::string(kReplaced)},
                                    std::pair{replaced_snapshots_dir(out), "snapshots/" + std::string(kReplaced)}})
    if (fs::exists(fs::symlink_status(aside, ec)) && !is_own_set_aside(aside))
      return fmt::format("{} is there, and pfsph did not make it (no {} in it): --force sets the earlier run's "
                         "files aside in a folder of that name and then deletes it, so it may be yours; move it "
                         "away or rename it, or choose another --out",
                         name, kSetAsideMarker);
  return {};
}

// The text of a run's file, "" when there is none.
std::string read_file_or_empty(const std::string& path) {
  return fs::exists(path) ? read_file(path) : std::string();
}

NewRunDirectory::NewRunDirectory(std::string out) : out_(std::move(out)), created_dir_(!fs::exists(out_)) {
  // (the folders create_directories will make: `out` and those above it that are missing)
  fs::path p = fs::path(out_);
  if (p.filename().empty()) p = p.parent_path();  // (a trailing '/')
  std::error_code ec;
  for (; created_dir_ && !p.empty() && !fs::exists(fs::symlink_status(p, ec)); p = p.parent_path()) {
    made_.push_back(p);
    if (p == p.parent_path()) break;
  }
}

// A directory the run created (and those above it it made), with nothing of value in it: its
// case.toml and overrides.txt copies, its lock file, an empty snapshots/. Each folder goes only
// when empty: anything else in it stays, and so does the folder.
void NewRunDirectory::remove_created() const {
  if (!created_dir_) return;
  std::error_code ec;
  for (const char* f : {"case.toml", "overrides.txt", kRunLockFile}) fs::remove(fs::path(out_) / f, ec);
  fs::remove(fs::path(out_) / "snapshots", ec);  // (only when empty)
  for (const fs::path& d : made_)
    if (!fs::remove(d, ec)) break;  // (not empty, or gone: the folders above it stay)
}

std::string NewRunDirectory::prepare(const std::string& case_path, const std::vector<std::string>& overrides,
                                     bool force, RunDirLock& lock) {
  const std::string& out = out_;
  std::string write_error;
  try {
    std::error_code made;
    if (!fs::create_directories(out, made) && !made) {
      // (made by another process since this one looked: not this run's to remove)
      created_dir_ = false;
      made_.clear();
    }
    if (made) {
      // (the part of the path that is a file, or the reason, not the library's text)
      fs::path p = fs::path(out);
      std::error_code ec;
      while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
      if (!p.empty() && !fs::is_directory(p, ec))
        throw CaseError(fmt::format("{} is a file, not a directory: choose another --out",
                                    p == fs::path(out) ? std::string("it") : p.string()));
      throw CaseError(fmt::format("cannot create the output directory: {}", made.message()));
    }
    lock = RunDirLock(out);
    lock_created_ = lock.created();
    // (read before --force clears the directory: the case may be DIR/case.toml itself)
    const std::string case_text = read_file(case_path);
    // A case.toml and an overrides.txt with no run.json are a run's own copies (those of a
    // run killed in its start, which a rerun replaces) only beside the .pfsph.lock that run
    // left: this process did not make it, and no refused or failed start leaves one it made.
    // Without it the pair may be the user's own files.
    const bool killed_start_pair = !lock_created_ && !fs::exists(out + "/run.json") &&
                                   fs::is_regular_file(out + "/case.toml") &&
                                   fs::is_regular_file(out + "/overrides.txt");
    // A case.toml without a run.json beside it is not a run's copy: the user's own
    // file, which the copy would replace.
    if (!force && !fs::exists(out + "/run.json") && !killed_start_pair &&
        fs::exists(out + "/case.toml") && read_file_or_empty(out + "/case.toml") != case_text)
      // (after the "--out DIR: " below, which names the directory)
      throw CaseError(fmt::format("case.toml is there, and is not {} (no run.json: not a run's copy): "
                                  "the run would write its copy of the case over it; move it, choose "
                                  "another --out, or pass --force",
                                  case_path));
    if (fs::is_regular_file(out + "/case.toml")) case_before_ = read_file(out + "/case.toml");
    if (fs::is_regular_file(out + "/overrides.txt")) overrides_before_ = read_file(out + "/overrides.txt");
    if (settle_interrupted_replacement(out) && !force) {
      std::error_code ec;
      if (lock_created_) fs::remove(fs::path(out) / kRunLockFile, ec);
      return earlier_run_refusal(out);  // (the refusal load_new_case gives, without the "--out DIR: ")
    }
    std::string ov;
    for (const auto& o : overrides) ov += o + "\n";
    // (a folder by a run file's name, a snapshots that is a file: refused now, not after the
    // build, when the write would fail)
    if (!force)
      if (const std::string why = layout_refusal(out, false); !why.empty()) throw CaseError(why);
    if (!force) {
      // Any other file the run writes, with no run.json beside it (load_new_case refused one
      // with it): the run would write over it, so it may be the user's. A case.toml and an
      // overrides.txt the same as the run's own copies lose nothing; the two together and
      // nothing else of a run's, beside a lock this process did not make, are what a run
      // killed in its start leaves (its copies, which a rerun replaces, as the case.toml
      // check above has it).
      std::vector<std::string> found;
      for (auto& f : run_files_present(out)) {
        if (f == "case.toml" && case_before_ == case_text) continue;
        if (f == "overrides.txt" && overrides_before_ == ov) continue;
        found.push_back(std::move(f));
      }
      const bool killed_start_copies =
          killed_start_pair &&
          std::all_of(found.begin(), found.end(), [](const std::string& f) { return f == "case.toml" || f == "overrides.txt"; });
      if (!found.empty() && !killed_start_copies) throw CaseError(run_files_refusal(found));
    }
    if (force) {
      // (before anything moves: such a folder would go with the earlier run's files)
      if (const std::string why = force_refusal(out); !why.empty()) throw CaseError(why);
      set_aside_ = true;  // (before: a set-aside that fails part way has restored itself)
      set_aside_earlier_run(out);
    }
    write_file_atomic(out + "/case.toml", case_text);
    write_file_atomic(out + "/overrides.txt", ov);
  } catch (const std::exception& e) {
    write_error = fmt::format("--out {}: {}", out, e.what());
    std::error_code ec;
    if (lock_created_) fs::remove(fs::path(out) / kRunLockFile, ec);
    remove_created();  // (a directory this run made, with nothing of value in it)
    if (set_aside_ && (is_own_set_aside(replaced_dir(out)) || is_own_set_aside(replaced_snapshots_dir(out)))) {
      try {
        restore_earlier_run(out);
      } catch (const std::exception& r) {
        write_error += fmt::format("; the earlier run's files are in {} and {}: {}", replaced_dir(out).string(),
                                   replaced_snapshots_dir(out).string(), r.what());
      }
    }
  }
  return write_error;
}

void NewRunDirectory::undo() const {
  const std::string& out = out_;
  std::error_code ec;
  if (created_dir_) {
    remove_created();
  } else {
    auto put_back = [&](const std::string& path, const std::optional<std::string>& before) {
      try {
        if (before) write_file_atomic(path, *before);
        else fs::remove(path, ec);
      } catch (const std::exception& e) {
        warn(fmt::format("could not restore {}: {}", path, e.what()));
      }
    };
    put_back(out + "/case.toml", case_before_);
    put_back(out + "/overrides.txt", overrides_before_);
    if (lock_created_) fs::remove(fs::path(out) / kRunLockFile, ec);
    if (set_aside_) {
      try {
        restore_earlier_run(out);
      } catch (const std::exception& e) {
        warn(fmt::format("the earlier run's files stay in {} and {}: {}", replaced_dir(out).string(),
                         replaced_snapshots_dir(out).string(), e.what()));
      }
    }
  }
}

}  // namespace pfsph
