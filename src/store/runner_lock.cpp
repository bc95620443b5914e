#include "store/runner_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "model/errors.hpp"

namespace motopt::store {

RunnerLock::RunnerLock(const std::string& db_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const fs::path dir = fs::path(db_path).parent_path(); !dir.empty()) {
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
      throw InputError(db_path + ": cannot create its folder " + dir.string() + ": " +
                       (ec ? ec.message() : std::string("not a directory")));
  }
  if (fs::is_directory(db_path, ec)) throw InputError(db_path + ": is a directory, not a results database");
  fd_ = ::open(db_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOCTTY, 0644);
  if (fd_ < 0) throw InputError(db_path + ": cannot open the results database: " + std::strerror(errno));
  struct stat st {};
  if (fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw InputError(db_path + ": not a regular file, not a results database");
  }
  // flock() locks are independent of SQLite's fcntl() locks on Linux (local file systems): readers
  // are not blocked, only a second runner.
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd_);
    if (e == EWOULDBLOCK) throw InputError(db_path + ": another motopt run is writing this database");
    throw InputError(db_path + ": cannot lock the results database: " + std::strerror(e));
  }
}

RunnerLock::~RunnerLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace motopt::store
