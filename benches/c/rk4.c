/* A hand-written RK4 on the benchmark's equations (eq. 4, the inertial model), the floor that
 * springsat's Rk4 step is compared with in BENCHMARKS.md: the same right-hand side as
 * `springsat::model::Inertial` (one division for the spring's coefficient, one per body for
 * gravity), the same start (variant A of benches/python/reference.py, as exact doubles), the
 * same 1000 steps of 1 s as `cargo bench -p springsat-benches --bench integrators --
 * steps/rk4` and `benches/examples/profile.rs rk4`. No step recording, no compensated sum, no
 * checks: the plain method, written for the compiler (restrict pointers, the right-hand side
 * forced inline).
 *
 *     gcc -O3 -o target/rk4c benches/c/rk4.c -lm && target/rk4c [rounds]
 *
 * The optimisation level matters more than anything else here: on the machine of BENCHMARKS.md
 * (gcc 12.2) -O3 gives 69-74 ns per step and -O2 114-121 ns (the same results bit for bit);
 * without restrict and the forced inlining, -O2 gives 122 ns and -O3 130 ns.
 *
 * Prints the median over rounds (default 21) of the time per step, each round being 200 runs
 * of 1000 steps, and the final state (so that the compiler keeps the work).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N 12

/* The parameters are read at run time (external linkage: the compiler cannot fold them), as
 * springsat's model reads them from its coefficients. */
double GM = 398600500000000.0, M1 = 10.0, M2 = 10.0, K = 0.001, L = 2.0, MU = 0.0;

static inline __attribute__((always_inline)) void rhs(const double *restrict y, double *restrict f)
{
    const double *r1 = y, *r2 = y + 3, *v1 = y + 6, *v2 = y + 9;
    double d[3], w[3];
    for (int i = 0; i < 3; i++) {
        d[i] = r1[i] - r2[i];
        w[i] = v1[i] - v2[i];
    }
    double rho2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    double rho = sqrt(rho2);
    double coupling = (K * (rho - L) * rho + MU * (w[0] * d[0] + w[1] * d[1] + w[2] * d[2])) / rho2;
    double n1 = sqrt(r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2]);
    double n2 = sqrt(r2[0] * r2[0] + r2[1] * r2[1] + r2[2] * r2[2]);
    double g1 = GM / (n1 * n1 * n1), g2 = GM / (n2 * n2 * n2);
    double c1 = coupling * (1.0 / M1), c2 = coupling * (1.0 / M2);
    for (int i = 0; i < 3; i++) {
        f[i] = v1[i];
        f[3 + i] = v2[i];
        f[6 + i] = -g1 * r1[i] - c1 * d[i];
        f[9 + i] = -g2 * r2[i] + c2 * d[i];
    }
}

static void rk4(double *restrict y, double h, int steps)
{
    double k1[N], k2[N], k3[N], k4[N], s[N];
    for (int n = 0; n < steps; n++) {
        rhs(y, k1);
        for (int i = 0; i < N; i++) s[i] = y[i] + 0.5 * h * k1[i];
        rhs(s, k2);
        for (int i = 0; i < N; i++) s[i] = y[i] + 0.5 * h * k2[i];
        rhs(s, k3);
        for (int i = 0; i < N; i++) s[i] = y[i] + h * k3[i];
        rhs(s, k4);
        for (int i = 0; i < N; i++) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    /* variant A's start [r1, r2, v1, v2] (reference.py's problem("A").absolute0) */
    const double start[N] = {
        0x1.ab3f080000000p+22, 0.0, 0.0, 0x1.ab3effdbaabcep+22, 0.0, 0.0,
        0.0, 0x1.d7a0dedba88f2p+12, 0.0, 0x1.0624dd2f1a9fcp-10, 0x1.d7a0d9f761b0cp+12,
        0x1.0624dd2f1a9fcp-11,
    };
    int rounds = argc > 1 ? atoi(argv[1]) : 21;
    if (rounds < 1) rounds = 1;
    const int runs = 200, steps = 1000;
    double *per_step = malloc(sizeof(double) * rounds);
    double y[N], sink = 0.0;
    for (int r = 0; r < rounds; r++) {
        double t0 = now();
        for (int run = 0; run < runs; run++) {
            for (int i = 0; i < N; i++) y[i] = start[i];
            rk4(y, 1.0, steps);
            sink += y[0];
        }
        per_step[r] = (now() - t0) / ((double)runs * steps);
    }
    qsort(per_step, rounds, sizeof(double), by_value);
    printf("hand-written C RK4, 1000 steps of 1 s: median %.1f ns per step (min %.1f, max %.1f) "
           "over %d rounds of %d runs\n",
           per_step[rounds / 2] * 1e9, per_step[0] * 1e9, per_step[rounds - 1] * 1e9, rounds,
           runs);
    printf("final r1 = (%.9f, %.9f, %.9f) m (checksum %.6e)\n", y[0], y[1], y[2], sink);
    free(per_step);
    return 0;
}
