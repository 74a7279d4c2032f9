/* The compiled RK4 loop of one simulation alone, without Python: for instruction counts
   (valgrind --tool=callgrind, at ROBODYN_CPU_LEVEL=x86-64-v3: valgrind has no AVX-512) and
   CPU-time comparisons of libraries in one process.

   Built and run by `bench_simulate.py --loop` (which writes the case file and finds the
   libraries). By hand:
     cc -O2 -o rk4_loop rk4_loop.c -ldl -Wl,--no-as-needed -lpythonX.Y    (the libraries
       reference Python's C API for their Python entries; nothing of it runs here)
     ./rk4_loop CASE REPEATS LIB...
   CASE: "n_steps n_w w... n_p p... x0..." (n_x = 2 n doubles of x0, n = 7 for the Panda).
   Prints, per library, the median and the minimum CPU time of the calling thread over
   REPEATS interleaved calls of rd_rollout_rk4 (one run, one thread) and the largest
   difference of its final state from the first library's. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef int (*roll_t)(long long, long long, long long, int, double* const*, const long long*, const double*,
                      long long, long long, long long, const double*, long long*, int);

static double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int by_value(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return x < y ? -1 : x > y;
}

int main(int argc, char** argv) {
  enum { MAX_LIBS = 16, MAX_REP = 1000, MAX_N = 64 };
  roll_t fn[MAX_LIBS];
  double W[3 * MAX_N], P[4 * MAX_N + 1], x0[2 * MAX_N], *t[MAX_LIBS], *end[MAX_LIBS];
  long long n_steps, done;
  int n_w, n_p, n_x = 0, rep, n_libs, i, l, r;
  FILE* f;
  if (argc < 4) { fprintf(stderr, "usage: %s CASE REPEATS LIB...\n", argv[0]); return 2; }
  rep = atoi(argv[2]);
  n_libs = argc - 3;
  if (rep < 1 || rep > MAX_REP || n_libs > MAX_LIBS) { fprintf(stderr, "1-1000 repeats, at most 16 libraries\n"); return 2; }
  f = fopen(argv[1], "r");
  if (!f || fscanf(f, "%lld %d", &n_steps, &n_w) != 2 || n_w > 3 * MAX_N) { fprintf(stderr, "bad case file\n"); return 2; }
  for (i = 0; i < n_w; ++i) if (fscanf(f, "%lf", &W[i]) != 1) return 2;
  if (fscanf(f, "%d", &n_p) != 1 || n_p > 4 * MAX_N + 1) return 2;
  for (i = 0; i < n_p; ++i) if (fscanf(f, "%lf", &P[i]) != 1) return 2;
  while (n_x < 2 * MAX_N && fscanf(f, "%lf", &x0[n_x]) == 1) ++n_x;
  fclose(f);
  {
    const long long n = n_x / 2, rows = n_steps + 1;
    double* Q = malloc(sizeof(double) * (size_t)(rows * n));
    double* QD = malloc(sizeof(double) * (size_t)(rows * n));
    double* TAU = malloc(sizeof(double) * (size_t)(rows * n));
    double Z[1];
    double* seg[4] = {Q, QD, Z, TAU};
    long long info[12] = {rows * n, n, n, rows * n, n, n, 0, 0, 0, rows * n, n, n};
    if (!Q || !QD || !TAU) return 3;
    for (l = 0; l < n_libs; ++l) {
      void* h = dlopen(argv[3 + l], RTLD_NOW | RTLD_LOCAL);
      if (!h || !(fn[l] = (roll_t)dlsym(h, "rd_rollout_rk4"))) { fprintf(stderr, "%s: %s\n", argv[3 + l], dlerror()); return 3; }
      t[l] = malloc(sizeof(double) * (size_t)rep);
      end[l] = malloc(sizeof(double) * (size_t)n_x);
    }
    for (r = -1; r < rep; ++r)  /* r = -1: a warm-up call of each */
      for (l = 0; l < n_libs; ++l) {
        double c0;
        memcpy(Q, x0, sizeof(double) * (size_t)n);
        memcpy(QD, x0 + n, sizeof(double) * (size_t)n);
        done = -1;
        c0 = cpu_now();
        if (fn[l](1, 0, n_steps, 1, seg, info, W, 0, 0, n_w, P, &done, 1) || done >= 0) {
          fprintf(stderr, "%s: the run failed (step %lld)\n", argv[3 + l], done);
          return 4;
        }
        if (r >= 0) t[l][r] = cpu_now() - c0;
        memcpy(end[l], Q + n_steps * n, sizeof(double) * (size_t)n);
        memcpy(end[l] + n, QD + n_steps * n, sizeof(double) * (size_t)n);
      }
    for (l = 0; l < n_libs; ++l) {
      double d = 0;
      for (i = 0; i < n_x; ++i) {
        double e = end[l][i] - end[0][i];
        if (e < 0) e = -e;
        if (e > d) d = e;
      }
      qsort(t[l], (size_t)rep, sizeof(double), by_value);
      printf("%s\t%.3f ms median\t%.3f ms min\t%.2f us per step\tmax |x_end - first| %.1e\n", argv[3 + l],
             t[l][rep / 2] * 1e3, t[l][0] * 1e3, t[l][rep / 2] / (double)n_steps * 1e6, d);
    }
  }
  return 0;
}
