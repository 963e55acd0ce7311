// LD_PRELOAD shim for the fault tests (test_faults.cpp): makes writes to one file fail on
// demand, as a damaged file or a failing device would, without root or a special file system.
//
// GRANCYL_FAIL_WRITES=<control file>. While the control file exists and holds
// "<errno> <count> <path suffix> [<delay ms>]", the next <count> calls of write/pwrite/pwrite64
// on a file whose path ends in <path suffix> fail with <errno> (count < 0: every call), each
// after <delay ms> (a slow device; it holds the writer where a test needs it). The count left is
// written back; at 0 the control file is removed. Without the variable, or without the file,
// every write goes through untouched.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static __thread int inside;

static ssize_t real_write(int fd, const void* buf, size_t n) {
  static ssize_t (*fn)(int, const void*, size_t);
  if (!fn) fn = (ssize_t(*)(int, const void*, size_t))dlsym(RTLD_NEXT, "write");
  return fn(fd, buf, n);
}

// 0: let the write through; else the errno to fail it with.
static int should_fail(int fd) {
  long delay_ms = 0;
  const char* ctl = getenv("GRANCYL_FAIL_WRITES");
  if (!ctl || inside || access(ctl, F_OK) != 0) return 0;
  inside = 1;
  int fail = 0;
  char link[64], path[4096];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t len = readlink(link, path, sizeof path - 1);
  if (len > 0) {
    path[len] = '\0';
    pthread_mutex_lock(&mu);
    char text[4200] = {0};
    const int c = open(ctl, O_RDONLY | O_CLOEXEC);
    if (c >= 0) {
      const ssize_t got = read(c, text, sizeof text - 1);
      close(c);
      int err = 0;
      long count = 0;
      char suffix[4096] = {0};
      const size_t plen = strlen(path);
      long delay = 0;
      if (got > 0 && sscanf(text, "%d %ld %4095s %ld", &err, &count, suffix, &delay) >= 3 &&
          err > 0 && count != 0) {
        const size_t slen = strlen(suffix);
        if (plen >= slen && strcmp(path + plen - slen, suffix) == 0) {
          fail = err;
          delay_ms = delay;
          if (count > 0) {
            --count;
            if (count == 0) {
              unlink(ctl);
            } else {
              const int w = open(ctl, O_WRONLY | O_TRUNC | O_CLOEXEC);
              if (w >= 0) {
                char out[4200];
                const int n = snprintf(out, sizeof out, "%d %ld %s\n", err, count, suffix);
                if (n > 0) (void)real_write(w, out, (size_t)n);
                close(w);
              }
            }
          }
        }
      }
    }
    pthread_mutex_unlock(&mu);
  }
  inside = 0;
  if (fail && delay_ms > 0) usleep((useconds_t)(delay_ms * 1000));
  return fail;
}

ssize_t write(int fd, const void* buf, size_t n) {
  const int err = should_fail(fd);
  if (err) {
    errno = err;
    return -1;
  }
  return real_write(fd, buf, n);
}

ssize_t pwrite(int fd, const void* buf, size_t n, off_t off) {
  static ssize_t (*fn)(int, const void*, size_t, off_t);
  if (!fn) fn = (ssize_t(*)(int, const void*, size_t, off_t))dlsym(RTLD_NEXT, "pwrite");
  const int err = should_fail(fd);
  if (err) {
    errno = err;
    return -1;
  }
  return fn(fd, buf, n, off);
}

ssize_t pwrite64(int fd, const void* buf, size_t n, off64_t off) {
  static ssize_t (*fn)(int, const void*, size_t, off64_t);
  if (!fn) fn = (ssize_t(*)(int, const void*, size_t, off64_t))dlsym(RTLD_NEXT, "pwrite64");
  const int err = should_fail(fd);
  if (err) {
    errno = err;
    return -1;
  }
  return fn(fd, buf, n, off);
}
