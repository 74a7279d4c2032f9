/* A test driver for one robodyn kernel's generated C, without Python: appended to the text of
   robodyn.kernels.build.c_source (the kernel, its vector block and the batch driver, compiled
   without RD_WITH_PYTHON) and built as a program for the target (aarch64 under qemu-user, or
   the host), linked with robodyn's shared driver (robodyn.kernels.build.shim_source, compiled
   without RD_WITH_PYTHON as a second translation unit). It drives the kernel through its entry
   table, as robodyn does: rd_t_batch and rd_t_single of the shared driver on rd_kernel_table()
   (RD_NIN, rd_in_size, ... it sees in the same translation unit as the kernel).

   usage: driver MODE IN OUT [THREADS] [STEPS]
   IN  holds int64 n, then for each input k: n * rd_in_size[k] doubles (sample after sample).
   OUT starts with three doubles: RD_NIN, RD_NOUT, RD_W (the lanes of the vector block), then:
     MODE "batch": one rd_batch of all n samples (contiguous inputs) on THREADS threads (default
                   1): its status and first failing sample (-1: none), then each output's
                   n * rd_out_size[k] doubles.
     MODE "cases": for every m = 1..n a batch of the first m samples (every remainder after
                   whole blocks; status, first failing sample, outputs), then the n samples with strided inputs
                   (2 * size + 1 doubles per sample: every other sample off the vector
                   alignment) from a misaligned base, into misaligned outputs; then input 0
                   broadcast (stride 0: the values of sample n / 2), the others contiguous;
                   then n single calls (rd_single: the scalar path), each status and outputs.
     MODE "libm":  sin and cos of every double of the inputs from this target's libm (the
                   reference of the vector sin/cos), interleaved.
     MODE "rk4":   (a closed-loop right-hand side built with the staged RK4 loop of
                   robodyn.kernels.rollout, and RD_T_RK4 defined) STEPS steps of n runs on
                   THREADS threads by rd_rollout_rk4: run r from input 0's row r, its stage
                   input (input 1's row r) held, the parameters input 2's row 0; then the states
                   (n, STEPS + 1, rd_out_size[0]), the torques (n, STEPS + 1, rd_out_size[1])
                   and each run's stop step (-1: none), as doubles.
   Exits 0 when all went well, 1 on a usage or I/O error (with a message on stderr). */
#include <stdio.h>

/* the shared driver's entries (its other translation unit) */
int rd_t_batch(const rd_table* t, long long n, const double* const* in, const long long* stride,
               double* const* out, int n_threads, long long* first_bad);
int rd_t_single(const rd_table* t, const double* const* in, double* const* out);
#define rd_batch(n, in, stride, out, threads, bad) rd_t_batch(rd_kernel_table(), n, in, stride, out, threads, bad)
#define rd_single(in, out) rd_t_single(rd_kernel_table(), in, out)

static void* rd_t_alloc(long long n) {
  void* p = malloc((size_t)(n > 0 ? n : 1) * sizeof(double) + 64);
  if (!p) { fprintf(stderr, "driver: out of memory\n"); exit(1); }
  return p;
}

/* a buffer for n doubles that starts off = 0 or 1 double after a 64-byte boundary */
static double* rd_t_at(void* base, int off) {
  unsigned long long a = ((unsigned long long)base + 63) / 64 * 64;
  return (double*)a + off;
}

static FILE* rd_t_out;

static void rd_t_write(const double* x, long long n) {
  if ((long long)fwrite(x, sizeof(double), (size_t)n, rd_t_out) != n) {
    fprintf(stderr, "driver: write failed\n"); exit(1);
  }
}

static void rd_t_status(int status, long long bad) { double s[2]; s[0] = status; s[1] = (double)bad; rd_t_write(s, 2); }

/* one rd_batch of n samples, input k at in[k] + i * stride[k]; writes status, first failing
   sample and outputs */
static void rd_d_batch(long long n, const double* const* in, const long long* stride, int off_out, int threads) {
  void* mem[RD_NOUT];
  double* out[RD_NOUT];
  long long bad = -1;
  int k, status;
  for (k = 0; k < RD_NOUT; ++k) {
    long long i, m = n * rd_out_size[k];
    mem[k] = rd_t_alloc(m + 1);
    out[k] = rd_t_at(mem[k], off_out);
    for (i = 0; i < m; ++i) out[k][i] = -12345.0; /* every entry must be written */
  }
  status = rd_batch(n, in, stride, out, threads, &bad);
  rd_t_status(status, status ? bad : -1);
  for (k = 0; k < RD_NOUT; ++k) { rd_t_write(out[k], n * rd_out_size[k]); free(mem[k]); }
}

int main(int argc, char** argv) {
  FILE* f;
  long long n, k, i, j;
  const char* mode;
  double* x[RD_NIN];
  double head[3] = {RD_NIN, RD_NOUT, RD_W};
  int threads;
  if (argc < 4 || argc > 6) { fprintf(stderr, "usage: driver batch|cases|libm|rk4 IN OUT [THREADS] [STEPS]\n"); return 1; }
  mode = argv[1];
  threads = argc > 4 ? atoi(argv[4]) : 1;
  f = fopen(argv[2], "rb");
  if (!f || fread(&n, sizeof n, 1, f) != 1 || n < 1) { fprintf(stderr, "driver: cannot read %s\n", argv[2]); return 1; }
  for (k = 0; k < RD_NIN; ++k) {
    x[k] = (double*)rd_t_alloc(n * rd_in_size[k]);
    if ((long long)fread(x[k], sizeof(double), (size_t)(n * rd_in_size[k]), f) != n * rd_in_size[k]) {
      fprintf(stderr, "driver: %s is too short\n", argv[2]); return 1;
    }
  }
  fclose(f);
  rd_t_out = fopen(argv[3], "wb");
  if (!rd_t_out) { fprintf(stderr, "driver: cannot write %s\n", argv[3]); return 1; }
  rd_t_write(head, 3);
  if (!strcmp(mode, "libm")) {
    for (k = 0; k < RD_NIN; ++k)
      for (i = 0; i < n * rd_in_size[k]; ++i) {
        volatile double v = x[k][i]; /* no constant folding: this target's libm at run time */
        double sc[2];
        sc[0] = sin(v); sc[1] = cos(v);
        rd_t_write(sc, 2);
      }
  } else if (!strcmp(mode, "batch") || !strcmp(mode, "cases")) {
    const double* in[RD_NIN];
    long long stride[RD_NIN];
    for (k = 0; k < RD_NIN; ++k) { in[k] = x[k]; stride[k] = rd_in_size[k]; }
    if (!strcmp(mode, "batch")) {
      rd_d_batch(n, in, stride, 0, threads);
    } else {
      void* mem[RD_NIN];
      for (j = 1; j <= n; ++j) rd_d_batch(j, in, stride, 0, 1);
      /* strided, misaligned inputs into misaligned outputs */
      for (k = 0; k < RD_NIN; ++k) {
        double* s;
        stride[k] = 2 * rd_in_size[k] + 1;
        mem[k] = rd_t_alloc(n * stride[k] + 1);
        s = rd_t_at(mem[k], 1);
        for (i = 0; i < n * stride[k]; ++i) s[i] = 1e300; /* the gaps: never read */
        for (i = 0; i < n; ++i) memcpy(s + i * stride[k], x[k] + i * rd_in_size[k], sizeof(double) * rd_in_size[k]);
        in[k] = s;
      }
      rd_d_batch(n, in, stride, 1, 1);
      for (k = 0; k < RD_NIN; ++k) { free(mem[k]); in[k] = x[k]; stride[k] = rd_in_size[k]; }
      /* input 0 broadcast */
      in[0] = x[0] + (n / 2) * rd_in_size[0];
      stride[0] = 0;
      rd_d_batch(n, in, stride, 0, 1);
      /* single calls: the scalar path */
      for (i = 0; i < n; ++i) {
        const double* one_in[RD_NIN];
        double* one_out[RD_NOUT];
        void* om[RD_NOUT];
        for (k = 0; k < RD_NIN; ++k) one_in[k] = x[k] + i * rd_in_size[k];
        for (k = 0; k < RD_NOUT; ++k) { om[k] = rd_t_alloc(rd_out_size[k]); one_out[k] = rd_t_at(om[k], 0); }
        rd_t_status(rd_single(one_in, one_out), -1);
        for (k = 0; k < RD_NOUT; ++k) { rd_t_write(one_out[k], rd_out_size[k]); free(om[k]); }
      }
    }
#ifdef RD_T_RK4
  } else if (!strcmp(mode, "rk4") && argc == 6) {
    /* one state array (n, steps + 1, nx): segment 0 holds the whole state, 1 and 2 are empty */
    const long long nx = rd_out_size[0], nu = rd_out_size[1], steps = atoll(argv[5]);
    double *X = (double*)rd_t_alloc(n * (steps + 1) * nx), *TAU = (double*)rd_t_alloc(n * (steps + 1) * nu);
    double* seg_ptr[4];
    long long seg_info[12] = {0}, *done = (long long*)rd_t_alloc(n);
    int status;
    if (rd_in_size[0] != nx || steps < 1) { fprintf(stderr, "driver: not a right-hand side, or no steps\n"); return 1; }
    for (i = 0; i < n * (steps + 1) * nx; ++i) X[i] = 1e300;  /* rows never written stay so */
    for (i = 0; i < n * (steps + 1) * nu; ++i) TAU[i] = 1e300;
    for (i = 0; i < n; ++i) { memcpy(X + i * (steps + 1) * nx, x[0] + i * nx, sizeof(double) * nx); done[i] = -1; }
    seg_ptr[0] = X; seg_ptr[1] = X; seg_ptr[2] = X; seg_ptr[3] = TAU;
    seg_info[0] = (steps + 1) * nx; seg_info[1] = nx; seg_info[2] = nx;
    seg_info[9] = (steps + 1) * nu; seg_info[10] = nu; seg_info[11] = nu;
    status = rd_rollout_rk4(n, 0, steps, 1, seg_ptr, seg_info, x[1], rd_in_size[1], 0, rd_in_size[1], x[2], done, threads);
    if (status) { fprintf(stderr, "driver: rd_rollout_rk4 returned %d\n", status); return 1; }
    rd_t_write(X, n * (steps + 1) * nx);
    rd_t_write(TAU, n * (steps + 1) * nu);
    for (i = 0; i < n; ++i) { double d = (double)done[i]; rd_t_write(&d, 1); }
    free(X); free(TAU); free(done);
#endif
  } else {
    fprintf(stderr, "driver: unknown mode %s\n", mode);
    return 1;
  }
  if (fclose(rd_t_out)) { fprintf(stderr, "driver: write failed\n"); return 1; }
  for (k = 0; k < RD_NIN; ++k) free(x[k]);
  return 0;
}
