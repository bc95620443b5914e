// motopt: the command users run. A static executable that holds SIGINT and SIGTERM from its first
// instruction (its entry point on x86-64, else the start of main), then becomes motopt-core
// (beside it) with the signals still held: the core installs its handlers and releases them, so a
// stop asked at any moment after start, even before the core's shared libraries are loaded, ends
// the command with exit status 130.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>

#if defined(__x86_64__)
// The process's entry point (linked with -e motopt_entry): SIGINT and SIGTERM are held by the very
// first instructions, rt_sigprocmask(SIG_BLOCK, {SIGINT, SIGTERM}, NULL, 8), before the C library
// starts (its start-up takes about a millisecond); then the C library's own _start. Registers are
// as the kernel left them (rdx = 0: no function for atexit), and the stack is untouched.
extern "C" const unsigned long motopt_entry_mask = (1ul << (SIGINT - 1)) | (1ul << (SIGTERM - 1));
__asm__(
    ".globl motopt_entry\n"
    "motopt_entry:\n"
    "  mov $14, %eax\n"
    "  xor %edi, %edi\n"
    "  lea motopt_entry_mask(%rip), %rsi\n"
    "  xor %edx, %edx\n"
    "  mov $8, %r10d\n"
    "  syscall\n"
    "  xor %edx, %edx\n"
    "  jmp _start\n");
#endif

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
