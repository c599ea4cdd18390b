/* SUNDIALS IDA on the index-1 DAEs of the stiff bench, with the protocol and output of
 * shared/peers' CVODE harness (one JSON object per rtol, atol = ETA*rtol).
 *
 * Usage: ida_dae dense PROBLEM ETA RTOLS     PROBLEM: ROBER_DAE | CHEMAKZO | TRANSAMP
 *
 * Each problem M y' = f(t, y) is given to IDA as the residual F = M y' - f with the
 * test set's consistent y(0), y'(0) (no IDACalcIC), IDA's dense LU and its difference-
 * quotient Jacobian dF/dy + cj dF/dy'. Timed region: create + init + solve to t1
 * (IDASetStopTime, IDA_NORMAL) + free, repeated as the CVODE harness repeats it.
 */
#include <ida/ida.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <time.h>

typedef struct {
  const char *name;
  int n;
  double t0, t1;
  void (*f)(double t, const double *y, double *f);
  void (*mass)(const double *v, double *out); /* out = M v */
  void (*init)(double *y, double *yp);
} Dae;

/* ROBER with 0 = y1 + y2 + y3 - 1. */
static void rober_f(double t, const double *y, double *f) {
  (void)t;
  f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
  f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
  f[2] = y[0] + y[1] + y[2] - 1.0;
}
static void rober_m(const double *v, double *o) { o[0] = v[0]; o[1] = v[1]; o[2] = 0.0; }
static void rober_init(double *y, double *yp) {
  y[0] = 1.0; y[1] = 0.0; y[2] = 0.0;
  yp[0] = -0.04; yp[1] = 0.04; yp[2] = 0.0;
}

/* Chemical Akzo Nobel. */
#define K1 18.7
#define K2 0.58
#define K3 0.09
#define K4 0.42
#define KBIG 34.4
#define KLA 3.3
#define KS 115.83
#define PCO2 0.9
#define HEN 737.0
static void akzo_f(double t, const double *y, double *f) {
  (void)t;
  double sq = sqrt(y[1]);
  double r1 = K1 * pow(y[0], 4) * sq, r2 = K2 * y[2] * y[3], r3 = K2 / KBIG * y[0] * y[4];
  double r4 = K3 * y[0] * y[3] * y[3], r5 = K4 * y[5] * y[5] * sq;
  double fin = KLA * (PCO2 / HEN - y[1]);
  f[0] = -2.0 * r1 + r2 - r3 - r4;
  f[1] = -0.5 * r1 - r4 - 0.5 * r5 + fin;
  f[2] = r1 - r2 + r3;
  f[3] = -r2 + r3 - 2.0 * r4;
  f[4] = r2 - r3 + r5;
  f[5] = KS * y[0] * y[3] - y[5];
}
static void akzo_m(const double *v, double *o) {
  for (int i = 0; i < 5; i++) o[i] = v[i];
  o[5] = 0.0;
}
static void akzo_init(double *y, double *yp) {
  double y0[6] = {0.444, 0.00123, 0.0, 0.007, 0.0, KS * 0.444 * 0.007};
  memcpy(y, y0, sizeof y0);
  akzo_f(0.0, y, yp);
  /* y6 = Ks y1 y4, so y6' = Ks (y1' y4 + y1 y4'). */
  yp[5] = KS * (yp[0] * y[3] + y[0] * yp[3]);
}

/* Transistor amplifier. */
#define UB 6.0
#define UF 0.026
#define ALPHA 0.99
#define BETA 1e-6
#define R0 1000.0
#define RR 9000.0
static void amp_f(double t, const double *y, double *f) {
  double ue = 0.1 * sin(200.0 * M_PI * t);
  double g1 = BETA * (exp((y[1] - y[2]) / UF) - 1.0);
  double g2 = BETA * (exp((y[4] - y[5]) / UF) - 1.0);
  f[0] = (y[0] - ue) / R0;
  f[1] = y[1] / RR + (y[1] - UB) / RR + (1.0 - ALPHA) * g1;
  f[2] = y[2] / RR - g1;
  f[3] = (y[3] - UB) / RR + ALPHA * g1;
  f[4] = y[4] / RR + (y[4] - UB) / RR + (1.0 - ALPHA) * g2;
  f[5] = y[5] / RR - g2;
  f[6] = (y[6] - UB) / RR + ALPHA * g2;
  f[7] = y[7] / RR;
}
static void amp_m(const double *v, double *o) {
  const double c1 = 1e-6, c2 = 2e-6, c3 = 3e-6, c4 = 4e-6, c5 = 5e-6;
  o[0] = -c1 * v[0] + c1 * v[1];
  o[1] = c1 * v[0] - c1 * v[1];
  o[2] = -c2 * v[2];
  o[3] = -c3 * v[3] + c3 * v[4];
  o[4] = c3 * v[3] - c3 * v[4];
  o[5] = -c4 * v[5];
  o[6] = -c5 * v[6] + c5 * v[7];
  o[7] = c5 * v[6] - c5 * v[7];
}
static void amp_init(double *y, double *yp) {
  double h = UB / 2.0;
  double y0[8] = {0.0, h, h, UB, h, h, UB, 0.0};
  memcpy(y, y0, sizeof y0);
  /* The test set's consistent y'(0) (transamp.f, init). */
  double yp0[8] = {51.338775, 51.338775, -h / (2e-6 * RR), -24.9757667, -24.9757667,
                   -h / (4e-6 * RR), -10.00564453, -10.00564453};
  memcpy(yp, yp0, sizeof yp0);
}

static const Dae DAES[] = {
    {"ROBER_DAE", 3, 0.0, 1e11, rober_f, rober_m, rober_init},
    {"CHEMAKZO", 6, 0.0, 180.0, akzo_f, akzo_m, akzo_init},
    {"TRANSAMP", 8, 0.0, 0.2, amp_f, amp_m, amp_init},
};

typedef struct {
  long nst, nre, nrels, nje, netf, ncfn, nsetups, nni;
} Stats;

typedef struct {
  const Dae *d;
  double *mv, *fv;
} Ud;

static int res_cb(double t, N_Vector y, N_Vector yp, N_Vector r, void *ud) {
  Ud *u = (Ud *)ud;
  double *rr = N_VGetArrayPointer(r);
  u->d->mass(N_VGetArrayPointer(yp), u->mv);
  u->d->f(t, N_VGetArrayPointer(y), u->fv);
  for (int i = 0; i < u->d->n; i++) rr[i] = u->mv[i] - u->fv[i];
  for (int i = 0; i < u->d->n; i++)
    if (!isfinite(rr[i])) return 1; /* recoverable: IDA retries with a smaller step */
  return 0;
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int solve(const Dae *d, double rtol, double atol, double *yout, Stats *st, char *msg) {
  SUNContext ctx;
  SUNContext_Create(NULL, &ctx);
  N_Vector y = N_VNew_Serial(d->n, ctx), yp = N_VNew_Serial(d->n, ctx);
  d->init(N_VGetArrayPointer(y), N_VGetArrayPointer(yp));
  double mv[16], fv[16];
  Ud u = {d, mv, fv};
  void *mem = IDACreate(ctx);
  SUNMatrix A = SUNDenseMatrix(d->n, d->n, ctx);
  SUNLinearSolver LS = SUNLinSol_Dense(y, A, ctx);
  int flag = IDAInit(mem, res_cb, d->t0, y, yp);
  if (flag >= 0) flag = IDASetUserData(mem, &u);
  if (flag >= 0) flag = IDASStolerances(mem, rtol, atol);
  if (flag >= 0) flag = IDASetMaxNumSteps(mem, 100000000L);
  if (flag >= 0) flag = IDASetStopTime(mem, d->t1);
  if (flag >= 0) flag = IDASetLinearSolver(mem, LS, A);
  double t = d->t0;
  if (flag >= 0) {
    flag = IDASolve(mem, d->t1, &t, y, yp, IDA_NORMAL);
    if (flag < 0) snprintf(msg, 200, "IDASolve flag %d at t=%g", flag, t);
    else if (fabs(t - d->t1) > 1e-12 * fabs(d->t1)) { snprintf(msg, 200, "stopped at t=%g", t); flag = -998; }
  } else {
    snprintf(msg, 200, "setup flag %d", flag);
  }
  memset(st, 0, sizeof *st);
  IDAGetNumSteps(mem, &st->nst);
  IDAGetNumResEvals(mem, &st->nre);
  IDAGetNumLinResEvals(mem, &st->nrels);
  IDAGetNumJacEvals(mem, &st->nje);
  IDAGetNumErrTestFails(mem, &st->netf);
  IDAGetNumNonlinSolvConvFails(mem, &st->ncfn);
  IDAGetNumLinSolvSetups(mem, &st->nsetups);
  IDAGetNumNonlinSolvIters(mem, &st->nni);
  memcpy(yout, N_VGetArrayPointer(y), sizeof(double) * d->n);
  IDAFree(&mem);
  SUNLinSolFree(LS);
  SUNMatDestroy(A);
  N_VDestroy(y);
  N_VDestroy(yp);
  SUNContext_Free(&ctx);
  return flag;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: %s dense PROBLEM ETA RTOLS\n", argv[0]);
    return 2;
  }
  const Dae *d = NULL;
  for (size_t i = 0; i < sizeof DAES / sizeof DAES[0]; i++)
    if (!strcmp(DAES[i].name, argv[2])) d = &DAES[i];
  if (!d) { fprintf(stderr, "unknown problem %s\n", argv[2]); return 2; }
  double eta = atof(argv[3]), budget = 0.2, slow = 0.5, vslow = 2.0, cap = 8.0;
  int min_rep = 5, too_slow = 0;
  double y[16];
  char *rtols = strdup(argv[4]);
  for (char *tok = strtok(rtols, ","); tok; tok = strtok(NULL, ",")) {
    double rtol = atof(tok), atol = eta * rtol;
    printf("{\"harness\": \"ida\", \"solver\": \"ida-dense\", \"problem\": \"%s\", \"n\": %d, "
           "\"t1\": %.17g, \"rtol\": %.17g, \"atol\": %.17g, ", d->name, d->n, d->t1, rtol, atol);
    if (too_slow) {
      printf("\"status\": \"skipped_too_slow\", \"msg\": \"a looser tolerance already took > %g s\"}\n", cap);
      fflush(stdout);
      continue;
    }
    char msg[256] = "";
    Stats st;
    double t = now();
    int flag = solve(d, rtol, atol, y, &st, msg);
    double t0 = now() - t;
    if (flag < 0) {
      printf("\"status\": \"fail\", \"msg\": \"%s\"}\n", msg);
      fflush(stdout);
      continue;
    }
    int reps, ns = 0;
    double samples[256];
    if (t0 >= vslow) { samples[ns++] = t0; reps = 0; }
    else if (t0 >= slow) { samples[ns++] = t0; reps = 1; }
    else {
      reps = (int)ceil(budget / (t0 > 1e-9 ? t0 : 1e-9));
      if (reps < min_rep) reps = min_rep;
      if (reps > 200) reps = 200;
    }
    for (int r = 0; r < reps; r++) {
      t = now();
      solve(d, rtol, atol, y, &st, msg);
      samples[ns++] = now() - t;
    }
    qsort(samples, ns, sizeof(double), cmp_d);
    double med = (ns % 2) ? samples[ns / 2] : 0.5 * (samples[ns / 2 - 1] + samples[ns / 2]);
    if (med > cap) too_slow = 1;
    printf("\"status\": \"ok\", \"t_median_s\": %.9g, \"repeats\": %d, \"nfev\": %ld, "
           "\"nfev_fd_jac\": %ld, \"njev\": %ld, \"nlu\": %ld, \"steps\": %ld, \"rejected\": %ld, "
           "\"conv_fails\": %ld, \"newton_iters\": %ld, \"y\": [",
           med, ns, st.nre + st.nrels, st.nrels, st.nje, st.nsetups, st.nst, st.netf, st.ncfn, st.nni);
    for (int i = 0; i < d->n; i++) printf("%s%.17g", i ? ", " : "", y[i]);
    printf("]}\n");
    fflush(stdout);
  }
  free(rtols);
  return 0;
}
