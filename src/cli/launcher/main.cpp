// motopt: the command users run. A static executable that holds SIGINT and SIGTERM from its first
// instruction, then becomes motopt-core (beside it) with the signals still held: the core installs
// its handlers and releases them, so a stop asked at any moment after start, even before the
// core's shared libraries are loaded, ends the command with exit status 130.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>

int main(int, char** argv) {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  sigprocmask(SIG_BLOCK, &stop, nullptr);

  char core[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", core, sizeof core - 16);
  if (n <= 0) {
    std::fprintf(stderr, "motopt: internal error: cannot find its own executable: %s\n", std::strerror(errno));
    return 1;
  }
  core[n] = '\0';
  char* slash = std::strrchr(core, '/');
  std::strcpy(slash ? slash + 1 : core, "motopt-core");
  execv(core, argv);
  std::fprintf(stderr, "motopt: internal error: cannot start %s: %s\n", core, std::strerror(errno));
  return 1;
}
