/*
 * calibrate.c -- the pair passes' variant chosen by measuring them; see
 * calibrate.h.  The measurement is the wall time of the two pair passes
 * (timers PH_GRADIENT + PH_FORCES) in a step, the quickest of the timed
 * steps of a variant's CALIB_ROUNDS blocks: a step slowed by another job
 * on the machine (a time slice lost in it) loses to the same variant's
 * quieter step, not to another variant; a whole block's mean took every
 * slice lost in the block.  A variant
 * slower than the best by more than CALIB_KEEP after the first round is
 * not timed again (on the AMD EPYC measured, avx2 beside avx2t and
 * avx512l: 12 of the 72 steps).  The one
 * lane (level 0) is not measured when a SIMD variant exists: it ran 3 to 5
 * times slower on every CPU measured (docs/performance.md), and its steps
 * would cost a large case seconds.
 */
#include "calibrate.h"

#include <math.h>

#define CALIB_CLASSES 40 /* log2 N up to 2^39 */

/* the choices of this process, by size class and threads (1, or more) */
static int cache_level[CALIB_CLASSES][2];
static int cache_set[CALIB_CLASSES][2];

static int size_class(size_t n)
{
  int k = 0;
  while (n > 1 && k < CALIB_CLASSES - 1) {
    n >>= 1;
    k++;
  }
  return k;
}

static double pair_seconds(const sim_timers *tm)
{
  return tm->sec[PH_GRADIENT] + tm->sec[PH_FORCES];
}

/* The widest level below `below` that the current round times: every
 * level in the first round, then those within CALIB_KEEP of the best
 * so far (a clear loser's later blocks would only cost steps: another
 * job on the machine can slow a step, never speed it up); 0 when none
 * is left. */
static int timed_below(const pair_calib *c, int below)
{
  double least = INFINITY;
  for (int lv = 1; lv <= c->max_level; lv++)
    if (c->best[lv] < least)
      least = c->best[lv];
  for (int lv = below - 1; lv >= 1; lv--)
    if (c->round == 0 || c->best[lv] <= CALIB_KEEP * least)
      return lv;
  return 0;
}

void calib_init(pair_calib *c, int max_level, size_t n, int nthreads)
{
  *c = (pair_calib){0};
  c->ready = 1;
  c->max_level = max_level < 0 ? 0 : max_level >= CALIB_LEVELS ? CALIB_LEVELS - 1 : max_level;
  c->level = c->max_level;
  c->why = "the only variant";
  c->key = -1;
  if (c->max_level <= 1)
    return; /* one SIMD variant at most: nothing to choose */
  const int k = size_class(n), t = nthreads > 1;
  int hit = 0, lv = 0;
#pragma omp critical(sphsoil_calib)
  {
    hit = cache_set[k][t];
    lv = cache_level[k][t];
  }
  if (hit) {
    c->level = lv;
    c->why = "measured earlier in this process";
    return;
  }
  c->key = 2 * k + t;
  c->on = 1;
  c->level = c->max_level;
  for (int i = 0; i < CALIB_LEVELS; i++)
    c->best[i] = INFINITY;
  c->why = "measuring";
}

void calib_force(pair_calib *c, int level)
{
  c->ready = 1;
  c->on = 0;
  c->key = -1;
  c->level = level;
  c->why = "forced";
}

int calib_level(const pair_calib *c)
{
  return c->level;
}

void calib_after_step(pair_calib *c, const sim_timers *tm)
{
  if (!c->on)
    return;
  c->step++;
  if (c->step == 1) { /* the first step of a block lays the list out */
    c->t0 = pair_seconds(tm);
    return;
  }
  const double now = pair_seconds(tm);
  if (now < c->t0) { /* the timers were reset: the block again */
    c->step = 0;
    return;
  }
  if (now - c->t0 < c->best[c->level]) /* the quickest step */
    c->best[c->level] = now - c->t0;
  c->t0 = now;
  if (c->step < CALIB_BLOCK)
    return;
  c->step = 0;
  const int next = timed_below(c, c->level); /* the next variant, widest first, down to AVX2 */
  if (next >= 1) {
    c->level = next;
    return;
  }
  if (++c->round < CALIB_ROUNDS) {
    const int first = timed_below(c, c->max_level + 1);
    if (timed_below(c, first) >= 1) { /* two candidates or more left */
      c->level = first;
      return;
    }
  }
  int pick = c->max_level;
  for (int lv = c->max_level - 1; lv >= 1; lv--)
    if (c->best[lv] < c->best[pick])
      pick = lv;
  c->level = pick;
  c->on = 0;
  c->why = "measured";
  const int k = c->key / 2, t = c->key % 2;
#pragma omp critical(sphsoil_calib)
  {
    cache_level[k][t] = pick;
    cache_set[k][t] = 1;
  }
}
