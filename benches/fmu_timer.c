/* A timing shim for an FMI 2.0 binary: the FMU's share of an end-to-end run
 * (scripts/bench_end_to_end.py) measured the same way in every master.
 *
 * Packaged in place of binaries/linux64/<id>.so, with the real library next
 * to it as <id>.so.real, it exports every FMI 2.0 function, forwards each call
 * to the real library and adds the call's CLOCK_MONOTONIC time to a per-function
 * total (atomic: libcosim steps its slaves on a thread pool). When the shim is
 * unloaded (dlclose or process exit) it appends one JSON line to the file named
 * by QUARTERCAR_FMU_TIMES:
 *
 *   {"lib": "<real library>", "timer_ns": T, "calls": {"fmi2DoStep": [n, ns], ...}}
 *
 * timer_ns is the median of an empty timed interval (two back-to-back clock
 * reads), measured when the shim is loaded: the part of each call's time that
 * is the timer's own.
 *
 *   cc -O2 -shared -fPIC -o target/bench/fmu_timer.so benches/fmu_timer.c -ldl
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef void *P;
typedef unsigned int VR;

/* The FMI 2.0 functions that return a pointer (NULL when the real library lacks
 * one): return type, name, parameters, arguments. fmi2FreeInstance, the one that
 * returns nothing, is written out below. */
#define FMI2_POINTER_FUNCTIONS(X)                                                                   \
    X(const char *, fmi2GetTypesPlatform, (void), ())                                                \
    X(const char *, fmi2GetVersion, (void), ())                                                      \
    X(P, fmi2Instantiate, (const char *name, int type, const char *guid, const char *res, P cb, int vis, int log), \
      (name, type, guid, res, cb, vis, log))
/* The ones that return an fmi2Status (fmi2Error when missing). */
#define FMI2_STATUS_FUNCTIONS(X)                                                                    \
    X(int, fmi2SetDebugLogging, (P c, int on, size_t n, const char *const *cat), (c, on, n, cat))    \
    X(int, fmi2SetupExperiment, (P c, int tol_on, double tol, double start, int stop_on, double stop), \
      (c, tol_on, tol, start, stop_on, stop))                                                        \
    X(int, fmi2EnterInitializationMode, (P c), (c))                                                  \
    X(int, fmi2ExitInitializationMode, (P c), (c))                                                   \
    X(int, fmi2Terminate, (P c), (c))                                                                \
    X(int, fmi2Reset, (P c), (c))                                                                    \
    X(int, fmi2GetReal, (P c, const VR *vr, size_t n, double *v), (c, vr, n, v))                     \
    X(int, fmi2GetInteger, (P c, const VR *vr, size_t n, int *v), (c, vr, n, v))                     \
    X(int, fmi2GetBoolean, (P c, const VR *vr, size_t n, int *v), (c, vr, n, v))                     \
    X(int, fmi2GetString, (P c, const VR *vr, size_t n, const char **v), (c, vr, n, v))              \
    X(int, fmi2SetReal, (P c, const VR *vr, size_t n, const double *v), (c, vr, n, v))               \
    X(int, fmi2SetInteger, (P c, const VR *vr, size_t n, const int *v), (c, vr, n, v))               \
    X(int, fmi2SetBoolean, (P c, const VR *vr, size_t n, const int *v), (c, vr, n, v))               \
    X(int, fmi2SetString, (P c, const VR *vr, size_t n, const char *const *v), (c, vr, n, v))        \
    X(int, fmi2GetFMUstate, (P c, P *s), (c, s))                                                     \
    X(int, fmi2SetFMUstate, (P c, P s), (c, s))                                                      \
    X(int, fmi2FreeFMUstate, (P c, P *s), (c, s))                                                    \
    X(int, fmi2SerializedFMUstateSize, (P c, P s, size_t *n), (c, s, n))                             \
    X(int, fmi2SerializeFMUstate, (P c, P s, char *b, size_t n), (c, s, b, n))                       \
    X(int, fmi2DeSerializeFMUstate, (P c, const char *b, size_t n, P *s), (c, b, n, s))              \
    X(int, fmi2GetDirectionalDerivative, (P c, const VR *u, size_t nu, const VR *z, size_t nz, const double *du, double *dz), \
      (c, u, nu, z, nz, du, dz))                                                                     \
    X(int, fmi2EnterEventMode, (P c), (c))                                                           \
    X(int, fmi2NewDiscreteStates, (P c, P info), (c, info))                                          \
    X(int, fmi2EnterContinuousTimeMode, (P c), (c))                                                  \
    X(int, fmi2CompletedIntegratorStep, (P c, int no_set, int *event, int *term), (c, no_set, event, term)) \
    X(int, fmi2SetTime, (P c, double t), (c, t))                                                     \
    X(int, fmi2SetContinuousStates, (P c, const double *x, size_t n), (c, x, n))                     \
    X(int, fmi2GetDerivatives, (P c, double *dx, size_t n), (c, dx, n))                              \
    X(int, fmi2GetEventIndicators, (P c, double *z, size_t n), (c, z, n))                            \
    X(int, fmi2GetContinuousStates, (P c, double *x, size_t n), (c, x, n))                           \
    X(int, fmi2GetNominalsOfContinuousStates, (P c, double *x, size_t n), (c, x, n))                 \
    X(int, fmi2SetRealInputDerivatives, (P c, const VR *vr, size_t n, const int *o, const double *v), (c, vr, n, o, v)) \
    X(int, fmi2GetRealOutputDerivatives, (P c, const VR *vr, size_t n, const int *o, double *v), (c, vr, n, o, v)) \
    X(int, fmi2DoStep, (P c, double t, double h, int no_prior), (c, t, h, no_prior))                 \
    X(int, fmi2CancelStep, (P c), (c))                                                               \
    X(int, fmi2GetStatus, (P c, int kind, int *v), (c, kind, v))                                     \
    X(int, fmi2GetRealStatus, (P c, int kind, double *v), (c, kind, v))                              \
    X(int, fmi2GetIntegerStatus, (P c, int kind, int *v), (c, kind, v))                              \
    X(int, fmi2GetBooleanStatus, (P c, int kind, int *v), (c, kind, v))                              \
    X(int, fmi2GetStringStatus, (P c, int kind, const char **v), (c, kind, v))

enum {
#define INDEX(ret, name, params, args) I_##name,
    FMI2_POINTER_FUNCTIONS(INDEX) FMI2_STATUS_FUNCTIONS(INDEX) I_fmi2FreeInstance,
    N_FUNCTIONS
};
static const char *const names[N_FUNCTIONS] = {
#define NAME(ret, name, params, args) #name,
    FMI2_POINTER_FUNCTIONS(NAME) FMI2_STATUS_FUNCTIONS(NAME) "fmi2FreeInstance"};

static void *real_lib;
static char real_path[4096];
static void *real_fn[N_FUNCTIONS];
static unsigned long long calls[N_FUNCTIONS], nanos[N_FUNCTIONS];
static double timer_ns;

static unsigned long long now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (unsigned long long)ts.tv_sec * 1000000000ull + (unsigned long long)ts.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    unsigned long long x = *(const unsigned long long *)a, y = *(const unsigned long long *)b;
    return (x > y) - (x < y);
}

__attribute__((constructor)) static void load(void) {
    Dl_info info;
    if (!dladdr((void *)&load, &info) || !info.dli_fname) {
        fprintf(stderr, "fmu_timer: cannot find its own path\n");
        return;
    }
    snprintf(real_path, sizeof real_path, "%s.real", info.dli_fname);
    real_lib = dlopen(real_path, RTLD_NOW | RTLD_LOCAL);
    if (!real_lib) {
        fprintf(stderr, "fmu_timer: %s\n", dlerror());
        return;
    }
    for (int i = 0; i < N_FUNCTIONS; i++) real_fn[i] = dlsym(real_lib, names[i]);
    enum { N = 1001 };
    static unsigned long long empty[N];
    for (int i = 0; i < N; i++) {
        unsigned long long t0 = now();
        empty[i] = now() - t0;
    }
    qsort(empty, N, sizeof *empty, cmp);
    timer_ns = (double)empty[N / 2];
}

__attribute__((destructor)) static void unload(void) {
    const char *out = getenv("QUARTERCAR_FMU_TIMES");
    if (out && *out) {
        FILE *f = fopen(out, "a");
        if (f) {
            fprintf(f, "{\"lib\": \"%s\", \"timer_ns\": %.1f, \"calls\": {", real_path, timer_ns);
            int first = 1;
            for (int i = 0; i < N_FUNCTIONS; i++) {
                if (!calls[i]) continue;
                fprintf(f, "%s\"%s\": [%llu, %llu]", first ? "" : ", ", names[i], calls[i], nanos[i]);
                first = 0;
            }
            fprintf(f, "}}\n");
            fclose(f);
        }
    }
    if (real_lib) dlclose(real_lib);
}

static void missing(int i) { fprintf(stderr, "fmu_timer: %s is not in %s\n", names[i], real_path); }

static void count(int i, unsigned long long t0) {
    __atomic_fetch_add(&nanos[i], now() - t0, __ATOMIC_RELAXED);
    __atomic_fetch_add(&calls[i], 1, __ATOMIC_RELAXED);
}

#define FORWARD(ret, name, params, args, fallback)                                             \
    typedef ret(*T_##name) params;                                                             \
    __attribute__((visibility("default"))) ret name params {                                   \
        T_##name f = (T_##name)real_fn[I_##name];                                              \
        if (!f) {                                                                              \
            missing(I_##name);                                                                 \
            return fallback;                                                                   \
        }                                                                                      \
        unsigned long long began = now();                                                      \
        ret r = f args;                                                                        \
        count(I_##name, began);                                                                \
        return r;                                                                              \
    }
#define FORWARD_POINTER(ret, name, params, args) FORWARD(ret, name, params, args, NULL)
#define FORWARD_STATUS(ret, name, params, args) FORWARD(ret, name, params, args, 3)
FMI2_POINTER_FUNCTIONS(FORWARD_POINTER)
FMI2_STATUS_FUNCTIONS(FORWARD_STATUS)

__attribute__((visibility("default"))) void fmi2FreeInstance(P c) {
    void (*f)(P) = (void (*)(P))real_fn[I_fmi2FreeInstance];
    if (!f) {
        missing(I_fmi2FreeInstance);
        return;
    }
    unsigned long long t0 = now();
    f(c);
    count(I_fmi2FreeInstance, t0);
}
