#pragma once
// One `motopt run` per results database, by the file's identity (inode), not its path.
#include <string>

namespace motopt::store {

class RunnerLock {
 public:
  /// Creates the database's folder and an empty file when missing, then holds an exclusive
  /// flock() on the file itself until destroyed: a symlink, a hard link or another spelling of the
  /// path is the same lock. The descriptor is O_CLOEXEC (worker processes do not hold it). Throws
  /// InputError naming the file when its folder or the file cannot be made or opened, when it is a
  /// directory, or when another runner holds it.
  ///
  /// Destroy it after the Database of the same file: closing any descriptor of a file drops every
  /// POSIX (fcntl) lock the process holds on it, SQLite's included.
  explicit RunnerLock(const std::string& db_path);
  ~RunnerLock();
  RunnerLock(const RunnerLock&) = delete;
  RunnerLock& operator=(const RunnerLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace motopt::store
