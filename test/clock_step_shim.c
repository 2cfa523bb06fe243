/* A clock step of one process, for the reliability tests (test/reliability_graph.py).
 *
 * LD_PRELOAD this library and set TIFS_CLOCK_SHIFT_DIR: at start-up the process maps the 8-byte file
 * <dir>/<pid> (created here, zero), and every read of CLOCK_REALTIME (clock_gettime, gettimeofday, time)
 * from then on adds the signed nanoseconds stored in it. Writing a new value into the file from outside steps
 * the process's system clock at once, as an NTP step (chrony makestep, a GPS re-lock) does on a host: the
 * monotonic clocks are left alone, as the kernel leaves them.
 *
 * A real step moves the kernel's CLOCK_REALTIME too, so an absolute deadline a process computes from its
 * clock keeps its meaning. Here only the process's view moves, so the absolute CLOCK_REALTIME deadlines it
 * hands to the kernel (condition variables, semaphores, timed locks, clock_nanosleep; the DDS transports wait
 * on them) are moved back by the same amount before they reach it. Waits that began before the step keep
 * their deadline (on a host, a step back would lengthen them).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <semaphore.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

static volatile int64_t *shift_ns;
static int (*real_clock_gettime)(clockid_t, struct timespec *);

__attribute__((constructor)) static void clock_step_init(void) {
  real_clock_gettime = (int (*)(clockid_t, struct timespec *))dlsym(RTLD_NEXT, "clock_gettime");
  const char *dir = getenv("TIFS_CLOCK_SHIFT_DIR");
  if (!dir) return;
  char path[4096];
  snprintf(path, sizeof path, "%s/%d", dir, (int)getpid());
  int fd = open(path, O_RDWR | O_CREAT, 0644);
  if (fd < 0) return;
  if (ftruncate(fd, 8) != 0) {
    close(fd);
    return;
  }
  void *p = mmap(0, 8, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  if (p != MAP_FAILED) shift_ns = (volatile int64_t *)p;
}

static void shifted(struct timespec *ts) {
  int64_t s = shift_ns ? *shift_ns : 0;
  if (!s) return;
  int64_t ns = (int64_t)ts->tv_sec * 1000000000LL + ts->tv_nsec + s;
  ts->tv_sec = ns / 1000000000LL;
  ts->tv_nsec = ns % 1000000000LL;
}

int clock_gettime(clockid_t id, struct timespec *ts) {
  if (!real_clock_gettime)
    real_clock_gettime = (int (*)(clockid_t, struct timespec *))dlsym(RTLD_NEXT, "clock_gettime");
  int r = real_clock_gettime(id, ts);
  if (r == 0 && (id == CLOCK_REALTIME || id == CLOCK_REALTIME_COARSE)) shifted(ts);
  return r;
}

int gettimeofday(struct timeval *tv, void *tz) {
  struct timespec ts;
  (void)tz;
  int r = clock_gettime(CLOCK_REALTIME, &ts);
  if (r == 0) {
    tv->tv_sec = ts.tv_sec;
    tv->tv_usec = ts.tv_nsec / 1000;
  }
  return r;
}

time_t time(time_t *out) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  if (out) *out = ts.tv_sec;
  return ts.tv_sec;
}

/* absolute CLOCK_REALTIME deadlines, from this process's (stepped) view back to the kernel's */
static const struct timespec *unshift(const struct timespec *in, struct timespec *out) {
  int64_t s = shift_ns ? *shift_ns : 0;
  if (!s || !in) return in;
  int64_t ns = (int64_t)in->tv_sec * 1000000000LL + in->tv_nsec - s;
  if (ns < 0) ns = 0;
  out->tv_sec = ns / 1000000000LL;
  out->tv_nsec = ns % 1000000000LL;
  return out;
}

/* glibc keeps a condition variable's clock in bit 1 of __wrefs (0: CLOCK_REALTIME, 1: CLOCK_MONOTONIC) */
static int cond_is_realtime(pthread_cond_t *cond) { return (cond->__data.__wrefs & 2) == 0; }

int pthread_cond_timedwait(pthread_cond_t *cond, pthread_mutex_t *mutex, const struct timespec *abstime) {
  static int (*real)(pthread_cond_t *, pthread_mutex_t *, const struct timespec *);
  if (!real) real = dlvsym(RTLD_NEXT, "pthread_cond_timedwait", "GLIBC_2.3.2");
  if (!real) real = dlsym(RTLD_NEXT, "pthread_cond_timedwait");
  struct timespec t;
  return real(cond, mutex, cond_is_realtime(cond) ? unshift(abstime, &t) : abstime);
}

int pthread_cond_clockwait(pthread_cond_t *cond, pthread_mutex_t *mutex, clockid_t clk, const struct timespec *abstime) {
  static int (*real)(pthread_cond_t *, pthread_mutex_t *, clockid_t, const struct timespec *);
  if (!real) real = dlsym(RTLD_NEXT, "pthread_cond_clockwait");
  struct timespec t;
  return real(cond, mutex, clk, clk == CLOCK_REALTIME ? unshift(abstime, &t) : abstime);
}

int sem_timedwait(sem_t *sem, const struct timespec *abstime) {
  static int (*real)(sem_t *, const struct timespec *);
  if (!real) real = dlsym(RTLD_NEXT, "sem_timedwait");
  struct timespec t;
  return real(sem, unshift(abstime, &t));
}

int sem_clockwait(sem_t *sem, clockid_t clk, const struct timespec *abstime) {
  static int (*real)(sem_t *, clockid_t, const struct timespec *);
  if (!real) real = dlsym(RTLD_NEXT, "sem_clockwait");
  struct timespec t;
  return real(sem, clk, clk == CLOCK_REALTIME ? unshift(abstime, &t) : abstime);
}

int pthread_mutex_timedlock(pthread_mutex_t *mutex, const struct timespec *abstime) {
  static int (*real)(pthread_mutex_t *, const struct timespec *);
  if (!real) real = dlsym(RTLD_NEXT, "pthread_mutex_timedlock");
  struct timespec t;
  return real(mutex, unshift(abstime, &t));
}

int clock_nanosleep(clockid_t clk, int flags, const struct timespec *req, struct timespec *rem) {
  static int (*real)(clockid_t, int, const struct timespec *, struct timespec *);
  if (!real) real = dlsym(RTLD_NEXT, "clock_nanosleep");
  struct timespec t;
  int absolute = (flags & TIMER_ABSTIME) && (clk == CLOCK_REALTIME);
  return real(clk, flags, absolute ? unshift(req, &t) : req, rem);
}
