/*
 * parallel.c -- the fixed-order sums and the measured split of the
 * particle loops; see parallel.h.
 */
#include <math.h>
#include <stdio.h>
#include <time.h>
#include <unistd.h>

#include "parallel.h"
#include "sphsoil.h"

#include "timers.h"

/* Blocked sum with a fixed block size: deterministic and accurate. */
double par_sum(const double *v, size_t n)
{
  double total = 0.0;
  for (size_t i0 = 0; i0 < n; i0 += PAR_SUM_BLOCK) {
    const size_t i1 = i0 + PAR_SUM_BLOCK < n ? i0 + PAR_SUM_BLOCK : n;
    double part = 0.0;
    for (size_t i = i0; i < i1; i++)
      part += v[i];
    total += part;
  }
  return total;
}

/* The sums of blocks k0 .. k1 - 1 (at most 4) of x into out[k0 ..]: each
 * block's sum in index order, as par_sum forms it, but the blocks' chains
 * interleaved, so that the adds are not one long dependency chain (4
 * cycles an add on the machines measured; interleaved, about 1). */
static void block_sums_4(const double *restrict x, size_t n, size_t k0, size_t k1,
                         double *restrict out)
{
  const size_t B = PAR_SUM_BLOCK;
  size_t len[4] = {0, 0, 0, 0};
  const double *xb[4] = {x, x, x, x};
  for (size_t k = k0; k < k1; k++) {
    const size_t i0 = k * B, i1 = i0 + B < n ? i0 + B : n;
    xb[k - k0] = x + i0;
    len[k - k0] = i1 - i0;
  }
  /* only the last block can be short: all four run to its length together */
  const size_t common = len[k1 - k0 - 1];
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  const double *restrict x0 = xb[0], *restrict x1 = xb[1], *restrict x2 = xb[2],
                         *restrict x3 = xb[3];
  const int m = (int)(k1 - k0);
  if (m == 4) {
    for (size_t i = 0; i < common; i++) {
      s0 += x0[i];
      s1 += x1[i];
      s2 += x2[i];
      s3 += x3[i];
    }
  } else if (m == 3) {
    for (size_t i = 0; i < common; i++) {
      s0 += x0[i];
      s1 += x1[i];
      s2 += x2[i];
    }
  } else if (m == 2) {
    for (size_t i = 0; i < common; i++) {
      s0 += x0[i];
      s1 += x1[i];
    }
  } else {
    for (size_t i = 0; i < common; i++)
      s0 += x0[i];
  }
  const double head[4] = {s0, s1, s2, s3};
  for (int b = 0; b < m; b++) {
    double sum = head[b]; /* the rest of a full block before a short last one */
    for (size_t i = common; i < len[b]; i++)
      sum += xb[b][i];
    out[k0 + (size_t)b] = sum;
  }
}

void par_block_sums(const double *const *v, int nv, size_t n, size_t a0, size_t a1, double *part)
{
  const size_t nb = par_nblocks(n);
  if (a0 >= a1)
    return;
  const size_t kb0 = a0 / PAR_SUM_BLOCK, kb1 = par_nblocks(a1);
  for (size_t k0 = kb0; k0 < kb1; k0 += 4) {
    const size_t k1 = k0 + 4 < kb1 ? k0 + 4 : kb1;
    for (int j = 0; j < nv; j++)
      block_sums_4(v[j], n, k0, k1, part + (size_t)j * nb);
  }
}

void par_split_cuts(par_split *sp, size_t n, int nt)
{
  const size_t B = PAR_SUM_BLOCK, nb = par_nblocks(n);
  double cum = 0.0;
  sp->cut[0] = 0;
  for (int t = 1; t < nt; t++) {
    cum += sp->share[t - 1];
    size_t k = (size_t)(cum * (double)nb + 0.5);
    k = k > nb ? nb : k;
    size_t c = k * B < n ? k * B : n;
    sp->cut[t] = c < sp->cut[t - 1] ? sp->cut[t - 1] : c;
  }
  sp->cut[nt] = n;
}

void par_split_update(par_split *sp, size_t n, int nt)
{
  if (nt < 2)
    return; /* one thread (the team's probe, parallel.h): the shares kept for the team */
  if (nt > PAR_SPLIT_MAX) {
    sp->nt = 0;
    return;
  }
  if (sp->nt != nt || sp->n != n) {
    sp->nt = nt;
    sp->n = n;
    for (int t = 0; t < nt; t++) {
      sp->share[t] = 1.0 / nt;
      sp->sec[t] = 0.0;
    }
    sp->steps = 0;
    for (int t = 0; t < nt; t++) /* par_span's even split */
      par_span(n, (size_t)nt, (size_t)t, &sp->cut[t], &sp->cut[t + 1]);
    return;
  }
  if (++sp->steps < PAR_SPLIT_EVERY)
    return;
  sp->steps = 0;
  double speed[PAR_SPLIT_MAX], total = 0.0;
  int ok = 1;
  for (int t = 0; t < nt; t++) {
    const size_t items = sp->cut[t + 1] - sp->cut[t];
    ok &= items > 0 && sp->sec[t] > 0.0;
    speed[t] = ok ? (double)items / sp->sec[t] : 0.0;
    total += speed[t];
  }
  for (int t = 0; t < nt; t++)
    sp->sec[t] = 0.0;
  if (!ok || !(total > 0.0))
    return; /* a thread measured nothing: keep the split */
  double sum = 0.0;
  for (int t = 0; t < nt; t++) {
    /* half-way to the measured share, and no thread below a quarter of
     * the even share (a thread held up for a whole period comes back) */
    double sh = 0.5 * sp->share[t] + 0.5 * speed[t] / total;
    const double lo = 0.25 / nt;
    sp->share[t] = sh < lo ? lo : sh;
    sum += sp->share[t];
  }
  for (int t = 0; t < nt; t++)
    sp->share[t] /= sum;
  par_split_cuts(sp, n, nt);
}

double par_sum_parts(const double *part, size_t nblocks)
{
  double total = 0.0;
  for (size_t k = 0; k < nblocks; k++)
    total += part[k];
  return total;
}

void par_split_time(par_split *sp, size_t nt, size_t t, double t0)
{
  if ((size_t)sp->nt == nt)
    sp->sec[t] += timers_now() - t0;
}

int par_machine_busy(double load, long others, long cores)
{
  if (load < 0.0 || cores <= 0)
    return 1;
  if (load < 0.5 * (double)cores)
    return 0;
  return others != 0;
}

int sphsoil_machine_busy(void)
{
  double load = -1.0;
  long others = -1;
  /* the load average, and the most tasks runnable besides this one in
   * PAR_BUSY_SAMPLES readings 1 ms apart (the fourth field, running/all,
   * counts the reader) */
  for (int k = 0; k < PAR_BUSY_SAMPLES; k++) {
    FILE *f = fopen("/proc/loadavg", "r");
    double l = -1.0;
    long run = -1;
    const int got = f ? fscanf(f, "%lf %*f %*f %ld", &l, &run) : 0;
    if (f)
      fclose(f);
    if (got < 2 || run < 1) { /* the load average alone, if that */
      load = got >= 1 ? l : -1.0;
      others = -1;
      break;
    }
    load = l;
    if (run - 1 > others)
      others = run - 1;
    if (others > 0) /* busy now: no more readings needed */
      break;
    const struct timespec ms = {0, 1000000};
    nanosleep(&ms, NULL);
  }
  return par_machine_busy(load, others, sysconf(_SC_NPROCESSORS_ONLN));
}

int par_team_lost(int timed, double sec, double wall, double bar)
{
  return timed >= PAR_TEAM_BLOCK && wall >= 0.25 * PAR_TEAM_BLOCK_SEC &&
         sec > (1.0 + PAR_TEAM_CLEAR) * bar * timed;
}

void par_team_init(par_team *tm, int max, int fixed)
{
  *tm = (par_team){0};
  tm->max = max < 1 ? 1 : max;
  tm->fixed = fixed;
  tm->cur = tm->max;
  tm->last[0] = tm->last[1] = HUGE_VAL;
  tm->period = 1; /* the first probe after the first block */
}

void par_team_after(par_team *tm, double sec, int rebuilt)
{
  const int nt = par_team_threads(tm);
  tm->steps[nt > 1]++;
  if (tm->max <= 1 || tm->fixed)
    return;
  if (tm->step++ > 0 && !rebuilt) { /* the first step of a block untimed */
    tm->sec += sec;
    tm->timed++;
  }
  tm->wall += sec;
  /* the current team's last block per step, the bar of a probe */
  const double bar = tm->last[tm->cur > 1];
  /* a block ends after PAR_TEAM_BLOCK steps and PAR_TEAM_BLOCK_SEC with at
   * least half of its steps timed, or after 4 times as many steps (every
   * step rebuilding); a probe ends early once it has lost clearly over a
   * quarter of that time (par_team_lost) */
  const int lost = tm->probing && par_team_lost(tm->timed, tm->sec, tm->wall, bar);
  if (!lost && (tm->step < PAR_TEAM_BLOCK || tm->wall < PAR_TEAM_BLOCK_SEC ||
                (tm->timed < tm->step / 2 && tm->step < 4 * PAR_TEAM_BLOCK)))
    return;
  const double prev = tm->last[nt > 1];
  tm->last[nt > 1] = tm->timed > 0 ? tm->sec / tm->timed : tm->wall / tm->step;
  tm->step = tm->timed = 0;
  tm->sec = tm->wall = 0.0;
  if (!tm->probing) {
    /* the next block probes when the period is over, or at once when the
     * current team slowed clearly against its block before (the other
     * process on the machine may have started just now) */
    if (++tm->blocks >= tm->period || tm->last[nt > 1] > (1.0 + PAR_TEAM_CLEAR) * prev) {
      tm->probing = 1;
      tm->period = tm->blocks < tm->period ? PAR_TEAM_PERIOD_MIN : tm->period;
    }
    return;
  }
  /* the probe's block against the last block of the current team */
  const double t1 = tm->last[0], tn = tm->last[1];
  const int pick = t1 < (1.0 - PAR_TEAM_MARGIN) * tn ? 1 : tm->max;
  const double fast = t1 < tn ? t1 : tn, slow = t1 < tn ? tn : t1;
  const int clear = slow > (1.0 + PAR_TEAM_CLEAR) * fast;
  if (pick == tm->cur && clear) {
    tm->period *= 4;
    if (tm->period > PAR_TEAM_PERIOD_MAX)
      tm->period = PAR_TEAM_PERIOD_MAX;
  } else {
    tm->period = PAR_TEAM_PERIOD_MIN;
  }
  if (pick != tm->cur)
    tm->switches++;
  tm->cur = pick;
  tm->probing = 0;
  tm->blocks = 0;
}

int par_threads_for(size_t n)
{
  long cores = sysconf(_SC_NPROCESSORS_ONLN);
  if (cores < 1)
    cores = 1;
  const size_t want = n / PAR_PARTICLES_PER_THREAD > 0 ? n / PAR_PARTICLES_PER_THREAD : 1;
  return want < (size_t)cores ? (int)want : (int)cores;
}
