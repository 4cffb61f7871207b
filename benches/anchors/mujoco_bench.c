/* MuJoCo timing anchor for benches/anchors (see README.md).
 *
 * Loads an MJCF model, forces integrator = RK4, timestep = 1 ms, contacts disabled
 * (gravity stays on), and times mj_step in a C loop: N steps timed as a whole with
 * clock_gettime(CLOCK_MONOTONIC), divided by N; one untimed warm-up repetition, then the
 * median of REPS repetitions. The state is propagated (not reset) within a repetition,
 * except that qpos/qvel/time are set back to the initial state every RESET_EVERY steps
 * (1 s simulated; small copies, included in the timing) and at each repetition's start.
 *
 * Initial state: base at 10 m, identity orientation, angular velocity (0.2, -0.1, 0.3)
 * rad/s; joints at 0.3 rad, 0.5 rad/s. Constant generalised forces (qfrc_applied):
 * hover force m g along world z on the base, 0.1 N m on each hinge.
 *
 * Usage: mujoco_bench MODEL.xml [N_STEPS] [REPS]
 */
#define _POSIX_C_SOURCE 199309L
#include <mujoco/mujoco.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define RESET_EVERY 1000
#define MAX_REPS 101

static double now_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

static int cmp(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s MODEL.xml [N_STEPS] [REPS]\n", argv[0]);
    return 2;
  }
  long n = argc > 2 ? atol(argv[2]) : 200000;
  int reps = argc > 3 ? atoi(argv[3]) : 7;
  if (reps > MAX_REPS) reps = MAX_REPS;

  char err[1000] = "";
  mjModel* m = mj_loadXML(argv[1], NULL, err, sizeof(err));
  if (!m) {
    fprintf(stderr, "load error: %s\n", err);
    return 1;
  }
  m->opt.integrator = mjINT_RK4;
  m->opt.timestep = 0.001;
  m->opt.disableflags |= mjDSBL_CONTACT;
  mjData* d = mj_makeData(m);

  double mass = 0;
  for (int b = 0; b < m->nbody; b++) mass += m->body_mass[b];
  int nj = (int)m->nv - 6;

  mj_resetData(m, d);
  mjtNum* q0 = malloc(sizeof(mjtNum) * m->nq);
  mjtNum* v0 = malloc(sizeof(mjtNum) * m->nv);
  memset(v0, 0, sizeof(mjtNum) * m->nv);
  /* free joint: pos (3), quat w x y z (4); qvel: linear world (3), angular body (3) */
  q0[0] = 0; q0[1] = 0; q0[2] = 10;
  q0[3] = 1; q0[4] = 0; q0[5] = 0; q0[6] = 0;
  for (int j = 0; j < nj; j++) { q0[7 + j] = 0.3; v0[6 + j] = 0.5; }
  v0[3] = 0.2; v0[4] = -0.1; v0[5] = 0.3;
  mju_zero(d->qfrc_applied, m->nv);
  d->qfrc_applied[2] = mass * 9.81;
  for (int j = 0; j < nj; j++) d->qfrc_applied[6 + j] = 0.1;

  printf("model %s: nq=%ld nv=%ld nbody=%ld total mass %.4f kg, MuJoCo %s, integrator %d (RK4=%d), "
         "dt %g, disableflags %d, ngeom %ld\n",
         argv[1], (long)m->nq, (long)m->nv, (long)m->nbody, mass, mj_versionString(), m->opt.integrator,
         mjINT_RK4, m->opt.timestep, m->opt.disableflags, (long)m->ngeom);

  double t[MAX_REPS + 1];
  double sink = 0;
  for (int r = 0; r <= reps; r++) {
    double t0 = now_us();
    for (long i = 0; i < n; i++) {
      if (i % RESET_EVERY == 0) {
        mju_copy(d->qpos, q0, m->nq);
        mju_copy(d->qvel, v0, m->nv);
        d->time = 0;
      }
      mj_step(m, d);
    }
    double t1 = now_us();
    for (int k = 0; k < m->nq; k++) sink += d->qpos[k];
    for (int k = 0; k < m->nv; k++) sink += d->qvel[k];
    t[r] = (t1 - t0) / n;  /* t[0] is the warm-up */
  }
  double* s = t + 1;
  qsort(s, reps, sizeof(double), cmp);
  double med = reps % 2 ? s[reps / 2] : 0.5 * (s[reps / 2 - 1] + s[reps / 2]);
  printf("  mj_step (RK4): median %.3f us  (min %.3f, max %.3f; %d reps x %ld steps)\n", med,
         s[0], s[reps - 1], reps, n);
  printf("  (checksum %.6g)\n", sink);

  free(q0);
  free(v0);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
