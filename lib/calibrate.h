/*
 * calibrate.h -- the pair passes' variant chosen by measuring them (internal).
 *
 * Every variant of the pair passes gives the same bits (tests/test_threads.c,
 * make check-scalar), so which one runs is a question of speed alone, and
 * the answer depends on the CPU (AVX-512 gathers are slow on some cores), on
 * the problem's size and on the threads.  The first steps of a simulation
 * therefore run each variant the CPU supports in turn, a few steps at a
 * time, and the rest of the run uses the fastest.  The choice is cached per
 * process by the size class (log2 N) and the thread count, so that the
 * service's later jobs and the Python studies' members do not measure again.
 */
#ifndef SPHSOIL_CALIBRATE_H
#define SPHSOIL_CALIBRATE_H

#include <stddef.h>

#include "timers.h"

#define CALIB_LEVELS 5 /* levels (pairs.h): 0 one lane, 1-2 AVX2, 3-4 AVX-512 */
#define CALIB_BLOCK 6  /* steps per variant and round; the first is not timed */
#define CALIB_ROUNDS 3 /* rounds over the variants; each keeps its quickest step */
#define CALIB_KEEP 1.3 /* after the first round, the variants within this factor of the best */
/* Problems below this many particles calibrate on one thread: their steps
 * are short, so beside a busy core a team of two spends them mostly in
 * barriers (compression case 2 beside a pinned `yes`: 60 calibration steps
 * on 2 threads cost about a quarter of a 3000-step run), and one thread
 * times the variants as well. */
#define CALIB_ONE_THREAD_BELOW 20000

typedef struct pair_calib {
  int ready;                 /* calib_init or calib_force has run */
  int on;                    /* measuring (0: done, forced, or one variant only) */
  int max_level;             /* the widest level the CPU supports */
  int level;                 /* the level of the current block, or the choice */
  int step;                  /* steps taken in the current block */
  int round;                 /* the current round */
  int key;                   /* the cache slot, -1 none */
  double t0;                 /* pair-pass seconds after the last step */
  double best[CALIB_LEVELS]; /* the quickest step of each level, s */
  const char *why;           /* how the level was chosen (static text) */
} pair_calib;

/* Start: measure levels 1 .. max_level for n particles on nthreads, unless
 * the process has measured this size class already; with one SIMD level
 * or none, that level runs. */
void calib_init(pair_calib *c, int max_level, size_t n, int nthreads);
/* The caller fixed the level (the bench's --lanes, the tests). */
void calib_force(pair_calib *c, int level);
/* The level for the next step; calib_after_step after the step with the
 * phase timers (their gradient and forces seconds). */
int calib_level(const pair_calib *c);
void calib_after_step(pair_calib *c, const sim_timers *tm);

#endif
