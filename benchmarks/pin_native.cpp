// Pinocchio compiled natively (-O3 -march=native, header-only against the `pin` wheel's headers),
// and the machine's limits, for benchmarks/bench_dynamics.py.
//
//   pin_native MODEL_FILE SAMPLES_FILE ALGO REPEATS   -> one line: "ALGO <median ns per sample>"
//   pin_native MODEL_FILE SAMPLES_FILE check          -> tau, qdd of sample 0, M(q0) upper triangle
//   pin_native MODEL_FILE SAMPLES_FILE check_derivatives -> ∂τ/∂q, ∂τ/∂v, ∂q̈/∂q, ∂q̈/∂v of sample 0
//                                                        (row-major, one matrix a line; A as τ for ABA)
//   ALGO: rnea, crba, aba, rnea_derivatives (computeRNEADerivatives), aba_derivatives
//         (computeABADerivatives, with A as the torques, as the Python loop of the benchmark)
//   pin_native limits                                 -> FMA throughput and streaming bandwidth
//
// MODEL_FILE: one joint a line, "TYPE parent R(9, row-major) t(3) mass lever(3) I(9) [axis(3)]",
// exported from a Python pinocchio.Model (the benchmark's reduced model). SAMPLES_FILE: nv, N,
// then Q, V, A (N x nv each, float64, row-major), raw.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace pinocchio;

static Model read_model(const char* path) {
  Model model;
  std::ifstream in(path);
  std::string line;
  int k = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string type;
    long parent;
    double R[9], t[3], m, c[3], I[9], ax[3] = {0, 0, 1};
    s >> type >> parent;
    for (double& x : R) s >> x;
    for (double& x : t) s >> x;
    s >> m;
    for (double& x : c) s >> x;
    for (double& x : I) s >> x;
    if (type == "RevoluteUnaligned" || type == "PrismaticUnaligned") for (double& x : ax) s >> x;
    if (!s) { std::fprintf(stderr, "bad model line: %s\n", line.c_str()); std::exit(2); }
    Eigen::Matrix3d Rm;
    Rm << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    SE3 placement(Rm, Eigen::Vector3d(t[0], t[1], t[2]));
    std::string name = "j" + std::to_string(k++);
    JointIndex id;
    if (type == "RX") id = model.addJoint(parent, JointModelRX(), placement, name);
    else if (type == "RY") id = model.addJoint(parent, JointModelRY(), placement, name);
    else if (type == "RZ") id = model.addJoint(parent, JointModelRZ(), placement, name);
    else if (type == "PX") id = model.addJoint(parent, JointModelPX(), placement, name);
    else if (type == "PY") id = model.addJoint(parent, JointModelPY(), placement, name);
    else if (type == "PZ") id = model.addJoint(parent, JointModelPZ(), placement, name);
    else if (type == "RevoluteUnaligned")
      id = model.addJoint(parent, JointModelRevoluteUnaligned(Eigen::Vector3d(ax[0], ax[1], ax[2])), placement, name);
    else if (type == "PrismaticUnaligned")
      id = model.addJoint(parent, JointModelPrismaticUnaligned(Eigen::Vector3d(ax[0], ax[1], ax[2])), placement, name);
    else { std::fprintf(stderr, "joint type %s is not supported by the harness\n", type.c_str()); std::exit(2); }
    Eigen::Matrix3d Im;
    Im << I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8];
    model.appendBodyToJoint(id, Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), Im), SE3::Identity());
  }
  return model;
}

static std::vector<double> read_samples(const char* path, long& nv, long& n) {
  FILE* f = std::fopen(path, "rb");
  double head[2];
  if (!f || std::fread(head, sizeof(double), 2, f) != 2) { std::fprintf(stderr, "cannot read %s\n", path); std::exit(2); }
  nv = (long)head[0]; n = (long)head[1];
  std::vector<double> x(3 * nv * n);
  if (std::fread(x.data(), sizeof(double), x.size(), f) != x.size()) { std::fprintf(stderr, "short %s\n", path); std::exit(2); }
  std::fclose(f);
  return x;
}

// ---------------------------------------------------------------- machine limits
#if defined(__AVX512F__)
#define LANES 8
#elif defined(__AVX__)
#define LANES 4
#else
#define LANES 2
#endif
typedef double vd __attribute__((vector_size(LANES * 8)));

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// fused multiply-adds per ns: 16 independent chains (latency 4 x throughput 2 covered twice)
static double fma_per_ns() {
  vd acc[16], a, b;
  for (int l = 0; l < LANES; ++l) { a[l] = 0.999999; b[l] = 1e-7; }
  for (int i = 0; i < 16; ++i) acc[i] = a * (double)(i + 1);
  const long iters = 20000000;
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    double t0 = now();
    for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 16
      for (int i = 0; i < 16; ++i) acc[i] = acc[i] * a + b;
      __asm__ volatile("" : "+x"(a));  // keep the loop
    }
    best = std::min(best, now() - t0);
  }
  double sink = 0;
  for (int i = 0; i < 16; ++i) for (int l = 0; l < LANES; ++l) sink += acc[i][l];
  if (sink == 42.0) std::puts("");
  return 16.0 * iters / best / 1e9;  // vector FMA instructions per ns
}

// bytes per ns written to a buffer far larger than the caches (plain stores, read for ownership)
// and copied (read + write)
static void bandwidth(double& write_gbs, double& copy_gbs) {
  const size_t n = (size_t)1 << 25;  // 256 MiB of doubles
  std::vector<double> a(n, 1.0), b(n, 2.0);
  write_gbs = copy_gbs = 0;
  for (int rep = 0; rep < 5; ++rep) {
    double t0 = now();
    for (size_t i = 0; i < n; ++i) a[i] = (double)rep;
    double t1 = now();
    std::memcpy(b.data(), a.data(), n * sizeof(double));
    double t2 = now();
    write_gbs = std::max(write_gbs, n * 8.0 / (t1 - t0) / 1e9);
    copy_gbs = std::max(copy_gbs, 2 * n * 8.0 / (t2 - t1) / 1e9);
  }
  if (a[n / 2] + b[n / 3] == 42.0) std::puts("");
}

// ---------------------------------------------------------------- derivative algorithms
typedef Eigen::Map<const Eigen::VectorXd> CVec;

// The derivative rows: computeRNEADerivatives / computeABADerivatives over the samples, or the
// check of sample 0. Returns false when `algo` is not one of them.
static bool derivatives(const std::string& algo, const Model& model, Data& data, const double* Q, const double* V,
                        const double* A, long nv, long n, int repeats) {
  Eigen::MatrixXd dq = Eigen::MatrixXd::Zero(nv, nv), dv = dq, da = dq;
  if (algo == "check_derivatives") {
    computeRNEADerivatives(model, data, CVec(Q, nv), CVec(V, nv), CVec(A, nv), dq, dv, da);
    Eigen::MatrixXd rq = dq, rv = dv;
    computeABADerivatives(model, data, CVec(Q, nv), CVec(V, nv), CVec(A, nv), dq, dv, da);
    for (const Eigen::MatrixXd* m : {&rq, &rv, &dq, &dv}) {
      for (long i = 0; i < nv; ++i) for (long j = 0; j < nv; ++j) std::printf("%.17g ", (*m)(i, j));
      std::printf("\n");
    }
    return true;
  }
  if (algo != "rnea_derivatives" && algo != "aba_derivatives") return false;
  const bool rnea_d = algo == "rnea_derivatives";
  std::vector<double> times;
  double sink = 0;
  for (int r = 0; r < repeats; ++r) {
    double t0 = now();
    for (long k = 0; k < n; ++k) {
      if (rnea_d)
        computeRNEADerivatives(model, data, CVec(Q + k * nv, nv), CVec(V + k * nv, nv), CVec(A + k * nv, nv), dq, dv, da);
      else
        computeABADerivatives(model, data, CVec(Q + k * nv, nv), CVec(V + k * nv, nv), CVec(A + k * nv, nv), dq, dv, da);
      sink += dq(0, 0);
    }
    times.push_back((now() - t0) / n);
  }
  std::sort(times.begin(), times.end());
  std::printf("%s %.3f %g\n", algo.c_str(), times[times.size() / 2] * 1e9, sink * 0);
  return true;
}

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "limits") {
    double w, c;
    bandwidth(w, c);
    std::printf("lanes %d\nfma_per_ns %.3f\nwrite_gbs %.2f\ncopy_gbs %.2f\n", LANES, fma_per_ns(), w, c);
    return 0;
  }
  if (argc < 4) { std::fprintf(stderr, "usage: see the top of pin_native.cpp\n"); return 2; }
  Model model = read_model(argv[1]);
  Data data(model);
  long nv, n;
  std::vector<double> x = read_samples(argv[2], nv, n);
  if (nv != model.nv) { std::fprintf(stderr, "samples have nv=%ld, the model %d\n", nv, model.nv); return 2; }
  typedef Eigen::Map<const Eigen::VectorXd> Vec;
  const double *Q = x.data(), *V = Q + nv * n, *A = V + nv * n;
  std::string algo = argv[3];
  if (algo == "check") {
    Eigen::VectorXd tau = rnea(model, data, Vec(Q, nv), Vec(V, nv), Vec(A, nv));
    Eigen::VectorXd qdd = aba(model, data, Vec(Q, nv), Vec(V, nv), Vec(A, nv));
    Eigen::MatrixXd M = crba(model, data, Vec(Q, nv));
    for (long i = 0; i < nv; ++i) std::printf("%.17g ", tau[i]);
    std::printf("\n");
    for (long i = 0; i < nv; ++i) std::printf("%.17g ", qdd[i]);
    std::printf("\n");
    for (long i = 0; i < nv; ++i) for (long j = i; j < nv; ++j) std::printf("%.17g ", M(i, j));
    std::printf("\n");
    return 0;
  }
  int repeats = argc > 4 ? std::atoi(argv[4]) : 1;
  if (derivatives(algo, model, data, Q, V, A, nv, n, repeats)) return 0;
  std::vector<double> times;
  double sink = 0;
  for (int r = 0; r < repeats; ++r) {
    double t0 = now();
    if (algo == "rnea")
      for (long k = 0; k < n; ++k) sink += rnea(model, data, Vec(Q + k * nv, nv), Vec(V + k * nv, nv), Vec(A + k * nv, nv))[0];
    else if (algo == "crba")
      for (long k = 0; k < n; ++k) sink += crba(model, data, Vec(Q + k * nv, nv))(0, 0);
    else if (algo == "aba")
      for (long k = 0; k < n; ++k) sink += aba(model, data, Vec(Q + k * nv, nv), Vec(V + k * nv, nv), Vec(A + k * nv, nv))[0];
    else { std::fprintf(stderr, "unknown algorithm %s\n", algo.c_str()); return 2; }
    times.push_back((now() - t0) / n);
  }
  std::sort(times.begin(), times.end());
  std::printf("%s %.3f %g\n", algo.c_str(), times[times.size() / 2] * 1e9, sink * 0);
  return 0;
}
