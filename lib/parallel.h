/*
 * parallel.h -- the machinery of the particle loops (internal): the
 * threads' spans, the measured split, the schedule of the heavy loops and
 * the fixed-order sums.
 *
 * Every loop over particles writes only each particle's own values, so
 * which thread forms a value changes no bit of it; sums over particles
 * are formed in blocks of PAR_SUM_BLOCK values in index order and then
 * the block sums in order, so they do not depend on the thread count
 * either.  Design measurements: docs/performance_notes.md.
 */
#ifndef SPHSOIL_PARALLEL_H
#define SPHSOIL_PARALLEL_H

#include <stddef.h>

/* Block of the fixed-order sums; a multiple of every lane width of the
 * pair passes, so that a span of whole blocks is also whole lane groups. */
#define PAR_SUM_BLOCK 16

static inline size_t par_nblocks(size_t n)
{
  return (n + PAR_SUM_BLOCK - 1) / PAR_SUM_BLOCK;
}

/* Fixed-order sum of n values: blocks of PAR_SUM_BLOCK in order, then the
 * block sums in order. */
double par_sum(const double *v, size_t n);

/* The particles a0 .. a1 - 1 of thread t of nt in the even split: whole
 * blocks of the sums (the split of schedule(static) over the blocks), so
 * that a thread's block sums take the values it has just written itself
 * (no barrier between, no cache lines to fetch from the other core). */
static inline void par_span(size_t n, size_t nt, size_t t, size_t *a0, size_t *a1)
{
  const size_t nb = par_nblocks(n), q = nb / nt, r = nb % nt;
  const size_t k0 = t * q + (t < r ? t : r), k1 = k0 + q + (t < r ? 1 : 0);
  *a0 = k0 * PAR_SUM_BLOCK < n ? k0 * PAR_SUM_BLOCK : n;
  *a1 = k1 * PAR_SUM_BLOCK < n ? k1 * PAR_SUM_BLOCK : n;
}

/* The static split of the particle loops over the threads, balanced by
 * measurement (par_split_update): on a shared or virtual machine one core
 * may run markedly slower than the other for seconds, and an even split
 * then waits for the slow one at every barrier.  Each thread's share
 * moves towards its measured speed in the heavy loops; the spans stay
 * whole blocks of the sums. */
#define PAR_SPLIT_MAX 64  /* more threads: the even split */
#define PAR_SPLIT_EVERY 8 /* steps between updates */
typedef struct par_split {
  int nt;                        /* threads it is for (0: not yet made) */
  size_t n;                      /* particles it is for */
  int steps;                     /* steps measured since the last update */
  size_t cut[PAR_SPLIT_MAX + 1]; /* thread t: particles cut[t] .. cut[t + 1] - 1 */
  double share[PAR_SPLIT_MAX];   /* smoothed share of the particles */
  double sec[PAR_SPLIT_MAX];     /* s in the heavy loops' spans since the update */
} par_split;

/* The span of thread t in a team of nt over the n particles: the
 * measured split when it is for this team and n, else par_span. */
static inline void par_split_span(const par_split *sp, size_t n, size_t nt, size_t t, size_t *a0,
                                  size_t *a1)
{
  if (sp->nt > 1 && (size_t)sp->nt == nt && sp->n == n) {
    *a0 = sp->cut[t];
    *a1 = sp->cut[t + 1];
  } else {
    par_span(n, nt, t, a0, a1);
  }
}

/* Add thread t's seconds since t0 in its span of a heavy loop to the
 * measurement, when the split is for this team of nt. */
void par_split_time(par_split *sp, size_t nt, size_t t, double t0);

/* Before a step: a new split when the threads or n changed, else every
 * PAR_SPLIT_EVERY steps the shares moved half-way towards the threads'
 * measured speeds (particles per second in sec).  No measurements (the
 * dynamic schedules, one thread): the even split stays. */
void par_split_update(par_split *sp, size_t n, int nt);
/* The split for nt threads and n particles from the shares (summing to
 * 1): cuts at the nearest whole block, in order, the last at n. */
void par_split_cuts(par_split *sp, size_t n, int nt);

/* Schedule of a heavy loop (pair passes, stress update) of an n-particle
 * system over `items` (lane groups or particles): 0 for the static split
 * when n < dynamic_min, else the chunk of a dynamic schedule, about 128
 * chunks and at least `least` items.  Dynamic chunks let one thread take
 * over when the other is held up; the static split keeps each particle's
 * data on one core from pass to pass, which is worth more on small
 * systems. */
static inline size_t par_chunk(size_t n, size_t dynamic_min, size_t items, size_t least)
{
  if (n < dynamic_min)
    return 0;
  return items / 128 > least ? items / 128 : least;
}

/* The block sums of par_sum for nv arrays v[i] of n values each, into
 * part[i * par_nblocks(n) + k], for the blocks of particles a0 .. a1 - 1
 * (a span: whole blocks).  Every thread of a parallel region calls it with
 * its span (after a loop over that same span no barrier is needed before;
 * after any other loop there must be one) and there is no barrier after:
 * read part once the region has ended.  Then par_sum_parts gives
 * par_sum's total, bit for bit. */
void par_block_sums(const double *const *v, int nv, size_t n, size_t a0, size_t a1, double *part);
double par_sum_parts(const double *part, size_t nblocks);

/* The team a run uses (lib/sim.c, each step): at most `max` threads,
 * and between 1 and max the faster as measured now and then.  On a shared
 * machine a thread on a core that another process holds runs a fraction
 * of the time, and every barrier of the step waits for it: 2 threads can
 * be slower than 1.  Results do not depend on the team (parallel.h head),
 * so the run measures: blocks of PAR_TEAM_BLOCK steps and at least
 * PAR_TEAM_BLOCK_SEC of wall time (longer than the time slices of a loaded
 * scheduler, so that a block averages over them), the first step of a
 * block and steps that rebuilt the neighbour list untimed (a new team's
 * first step fetches the other core's data; a rebuild is a spike), the mean
 * of the rest per step.  After each PAR_TEAM_PERIOD_MIN .. _MAX blocks on
 * the current team one block runs on the other, and the faster of the two
 * last blocks is kept (1 thread only when faster by PAR_TEAM_MARGIN: more
 * threads win ties).  A probe that lost by more than PAR_TEAM_CLEAR
 * quadruples the period; a close one sets it back to the least.  What a
 * probe can cost is bounded: it ends as soon as it has lost clearly
 * (par_team_lost), so a probe of 2 threads beside a busy core runs a
 * quarter block, not a whole one.  What staying on a team that became slow
 * can cost is bounded too: a block of the current team slower by
 * PAR_TEAM_CLEAR than its block before (another process started) makes the
 * next block a probe.  The first probe follows the first block. */
#define PAR_TEAM_BLOCK 3
#define PAR_TEAM_BLOCK_SEC 0.05
#define PAR_TEAM_PERIOD_MIN 4
#define PAR_TEAM_PERIOD_MAX 64
#define PAR_TEAM_MARGIN 0.03
#define PAR_TEAM_CLEAR 0.25
typedef struct par_team {
  int max;         /* threads at most (1: nothing to choose) */
  int fixed;       /* 1: always max (tests of a thread count; sphsoil-bench --fixed-threads) */
  int cur;         /* the team between probes: 1 or max */
  int probing;     /* this block runs the other team */
  int step, timed; /* steps in the block; timed ones */
  double sec;      /* seconds of the timed ones */
  double wall;     /* seconds of all the block's steps */
  double last[2];  /* s per step of the last block on 1 thread [0] and on max [1] */
  int period;      /* blocks between probes */
  int blocks;      /* blocks since the last probe */
  long steps[2];   /* steps run on 1 thread [0] and on max [1] */
  long switches;   /* times the team between probes changed */
} par_team;

/* Whether a probe has lost clearly already: timed steps of sec seconds in
 * all, wall seconds of the block so far, against bar s per step of the
 * current team; at least PAR_TEAM_BLOCK timed steps and a quarter of
 * PAR_TEAM_BLOCK_SEC. */
int par_team_lost(int timed, double sec, double wall, double bar);
/* A new measurement for at most max threads (or fixed at max). */
void par_team_init(par_team *tm, int max, int fixed);
/* The threads of the next step. */
static inline int par_team_threads(const par_team *tm)
{
  if (tm->max <= 1 || tm->fixed)
    return tm->max < 1 ? 1 : tm->max;
  const int other = tm->cur == 1 ? tm->max : 1;
  return tm->probing ? other : tm->cur;
}
/* After a step on par_team_threads: its seconds, and whether it rebuilt
 * the neighbour list (untimed). */
void par_team_after(par_team *tm, double sec, int rebuilt);

/* The rule of sphsoil_machine_busy (sphsoil.h): load the last minute's
 * load average (-1 unread), others the most tasks runnable besides the
 * caller in a few readings (-1 unread), cores online.  Busy when the load
 * average is half the cores or more and some other task is runnable now
 * (or that cannot be read); a high load average with nothing else runnable
 * is work that has just ended (the builds before `make bench`), and the
 * measured team (par_team) covers a job that starts later.  Unreadable
 * load: busy. */
#define PAR_BUSY_SAMPLES 5
int par_machine_busy(double load, long others, long cores);

/* The threads for n particles when the caller gives none: 1 per
 * PAR_PARTICLES_PER_THREAD whole particles, at least 1, at most the online
 * cores (docs/performance.md "Threads"): compression case 1 (297
 * particles) on 1, case 2 (1113) on 2. */
#define PAR_PARTICLES_PER_THREAD 500
int par_threads_for(size_t n);

#endif
