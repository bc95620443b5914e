#include "model/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "model/errors.hpp"

namespace motopt {

std::string read_input_file(const std::string& path, const std::string& what, std::size_t max_bytes) {
  const std::string cannot = "cannot open " + what + " (";
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(path, 0, "", cannot + (errno == ENOENT ? std::string("no such file") : std::strerror(errno)) + ")");
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, "", cannot + "it is a directory)");
  if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode)) throw InputError(path, 0, "", cannot + "not a regular file)");
  // O_NONBLOCK only for the open: a FIFO without a writer would block it. Reads then block as usual,
  // and a FIFO nobody holds open for writing reads as end of file.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(path, 0, "", cannot + std::strerror(errno) + ")");
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const ssize_t k = ::read(fd, buf, sizeof buf);
    if (k == 0) break;
    if (k < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      throw InputError(path, 0, "", "cannot read " + what + " (" + std::strerror(e) + ")");
    }
    text.append(buf, static_cast<std::size_t>(k));
    if (text.size() > max_bytes) {
      ::close(fd);
      throw InputError(path, 0, "", what + " larger than the limit of " + std::to_string(max_bytes >> 20) + " MiB");
    }
  }
  ::close(fd);
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw InputError(path, 0, "", what + " holds a NUL byte at offset " + std::to_string(nul) + " (binary, not text)");
  return text;
}

}  // namespace motopt
