/* An outside C master for the road cases of the QuarterCar FMU binary, as a
 * user drives it: dlopen the library, one Co-Simulation instance of the
 * default car per case, start values set before initialization, then
 * STEPS x fmi2DoStep(h = 1 ms) + one fmi2GetReal(y_A); every case in one
 * invocation, in rounds (case order alternating), ns per step of process CPU
 * time (so time the process was not scheduled is not counted) and of wall
 * time, medians over the rounds, and each case's ratio to the flat road.
 * Then the new-h probes: setReal(y_S) + doStep + getReal(y_A) on the flat
 * road at a fixed h and at a never-repeated h = 1e-3 (1 + 1e-4 k), and
 * doStep + getReal(y_A) on ISO B likewise.
 *
 *   cc -O2 -o road_master benches/road_master.c -ldl
 *   ./road_master target/release/libquartercar.so [GUID] [ROUNDS] [STEPS]
 *
 * The GUID defaults to the one of modelDescription.xml at the time of
 * writing; pass the current one (`grep -o 'guid="[^"]*"' modelDescription.xml`).
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *C;
typedef int S;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, int);
    void *env;
} Callbacks;

static C (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
static void (*free_instance)(C);
static S (*setup)(C, int, double, double, int, double);
static S (*enter_init)(C), (*exit_init)(C);
static S (*set_integer)(C, const unsigned *, size_t, const int *);
static S (*set_boolean)(C, const unsigned *, size_t, const int *);
static S (*set_real)(C, const unsigned *, size_t, const double *);
static S (*get_real)(C, const unsigned *, size_t, double *);
static S (*do_step)(C, double, double, int);

static void logger(void *e, const char *n, int s, const char *c, const char *m, ...) {
    (void)e; (void)n; (void)s; (void)c; (void)m;
}
static void *alloc_zeroed(size_t n, size_t size) { return calloc(n, size); }
static Callbacks callbacks = {logger, alloc_zeroed, free, NULL, NULL};
static const char *guid = "{61588c91-2c8a-4da9-9de2-5a5e86ebe334}";

enum { VR_Y_S = 10, VR_Y_A = 20, VR_LIFT = 40, VR_ROAD_TYPE = 50, VR_ROAD_CLASS = 56 };

typedef struct {
    const char *name;
    int road_type, road_class, lift_off;
} Case;

static const Case cases[] = {
    {"flat (roadType 0)", 0, 2, 0},
    {"step (roadType 1)", 1, 2, 0},
    {"half-sine bump (roadType 3)", 3, 2, 0},
    {"sine (roadType 6)", 6, 2, 0},
    {"ISO 8608 class B", 7, 2, 0},
    {"ISO 8608 class B + tireLiftOff", 7, 2, 1},
    {"ISO 8608 class E + tireLiftOff", 7, 5, 1},
};
#define N_CASES (sizeof cases / sizeof cases[0])

static double now(clockid_t id) {
    struct timespec ts;
    clock_gettime(id, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static C make(const Case *c) {
    C inst = instantiate("road", 1, guid, "", &callbacks, 0, 0);
    if (!inst) { fprintf(stderr, "fmi2Instantiate failed\n"); exit(1); }
    unsigned vr[2] = {VR_ROAD_TYPE, VR_ROAD_CLASS};
    int iv[2] = {c->road_type, c->road_class}, one = 1;
    unsigned lift = VR_LIFT;
    S s = set_integer(inst, vr, 2, iv);
    if (c->lift_off) s |= set_boolean(inst, &lift, 1, &one);
    s |= setup(inst, 0, 0.0, 0.0, 0, 0.0) | enter_init(inst) | exit_init(inst);
    if (s) { fprintf(stderr, "%s: initialization failed (%d)\n", c->name, s); exit(1); }
    return inst;
}

/* ns per step (process CPU, wall) of `steps` steps of case c; mode 0: doStep +
 * getReal at h = 1 ms; 1: the same at a new h each step; 2/3: with a setReal(y_S) first. */
static void run(const Case *c, int mode, int steps, double *cpu, double *wall, double *y_end) {
    C inst = make(c);
    unsigned ya = VR_Y_A, ys = VR_Y_S;
    double y = 0.0, t = 0.0;
    S s = 0;
    double c0 = now(CLOCK_PROCESS_CPUTIME_ID), w0 = now(CLOCK_MONOTONIC);
    for (int k = 0; k < steps; k++) {
        double h = (mode & 1) ? 1e-3 * (1.0 + 1e-4 * k) : 1e-3;
        if (mode & 2) {
            double v = 0.01 * (k % 7);
            s |= set_real(inst, &ys, 1, &v);
        }
        s |= do_step(inst, (mode & 1) ? t : k * 1e-3, h, 1);
        s |= get_real(inst, &ya, 1, &y);
        t += h;
    }
    *cpu = (now(CLOCK_PROCESS_CPUTIME_ID) - c0) / steps;
    *wall = (now(CLOCK_MONOTONIC) - w0) / steps;
    *y_end = y;
    if (s) { fprintf(stderr, "%s: a call failed (%d)\n", c->name, s); exit(1); }
    free_instance(inst);
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
static double median(double *v, int n) {
    qsort(v, n, sizeof *v, cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv) {
    if (argc < 2) { fprintf(stderr, "usage: %s LIB.so [GUID] [ROUNDS] [STEPS]\n", argv[0]); return 2; }
    if (argc > 2) guid = argv[2];
    int rounds = argc > 3 ? atoi(argv[3]) : 5, steps = argc > 4 ? atoi(argv[4]) : 20000;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
#define SYM(v, n) *(void **)&v = dlsym(lib, n); if (!v) { fprintf(stderr, "no %s\n", n); return 1; }
    SYM(instantiate, "fmi2Instantiate") SYM(free_instance, "fmi2FreeInstance")
    SYM(setup, "fmi2SetupExperiment") SYM(enter_init, "fmi2EnterInitializationMode")
    SYM(exit_init, "fmi2ExitInitializationMode") SYM(set_integer, "fmi2SetInteger")
    SYM(set_boolean, "fmi2SetBoolean") SYM(set_real, "fmi2SetReal") SYM(get_real, "fmi2GetReal")
    SYM(do_step, "fmi2DoStep")
    /* The road cases, then the probes: flat fixed/new h with setReal, ISO B fixed/new h. */
    enum { N_PROBES = 4 };
    const Case *probe_case[N_PROBES] = {&cases[0], &cases[0], &cases[4], &cases[4]};
    const int probe_mode[N_PROBES] = {2, 3, 0, 1};
    const char *probe_name[N_PROBES] = {"flat: setReal(y_S) + doStep(1 ms) + getReal(y_A)", "  the same at a new h each step",
                                        "ISO B: doStep(1 ms) + getReal(y_A)", "  the same at a new h each step"};
    enum { N = N_CASES + N_PROBES };
    double *cpu = calloc((size_t)N * rounds, sizeof *cpu), *wall = calloc((size_t)N * rounds, sizeof *wall);
    double y_end[N];
    for (int r = 0; r < rounds; r++)
        for (int j = 0; j < N; j++) {
            int i = r % 2 ? N - 1 - j : j;
            const Case *c = i < (int)N_CASES ? &cases[i] : probe_case[i - N_CASES];
            int mode = i < (int)N_CASES ? 0 : probe_mode[i - N_CASES];
            int n = (i >= (int)N_CASES + 2) ? steps / 4 : steps;
            run(c, mode, n, &cpu[i * rounds + r], &wall[i * rounds + r], &y_end[i]);
        }
    double mc[N], mw[N];
    for (int i = 0; i < N; i++) mc[i] = median(&cpu[i * rounds], rounds), mw[i] = median(&wall[i * rounds], rounds);
    printf("%d rounds x %d steps; ns per step, medians (process CPU time | wall time), ratio to flat\n", rounds, steps);
    for (int i = 0; i < (int)N_CASES; i++)
        printf("%-34s %10.1f %6.2fx | %10.1f %6.2fx   y_A(end) = %.17g\n", cases[i].name, mc[i], mc[i] / mc[0], mw[i],
               mw[i] / mw[0], y_end[i]);
    for (int i = 0; i < N_PROBES; i++) {
        int k = N_CASES + i;
        printf("%-50s %10.1f | %10.1f\n", probe_name[i], mc[k], mw[k]);
    }
    printf("new h over fixed h, flat (SetReal + DoStep + GetReal): %.2fx cpu, %.2fx wall\n", mc[N_CASES + 1] / mc[N_CASES],
           mw[N_CASES + 1] / mw[N_CASES]);
    printf("new h over fixed h, ISO B: %.2fx cpu, %.2fx wall\n", mc[N_CASES + 3] / mc[N_CASES + 2],
           mw[N_CASES + 3] / mw[N_CASES + 2]);
    return 0;
}
