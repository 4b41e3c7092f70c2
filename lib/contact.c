/*
 * contact.c -- frictional interfaces between two soil bodies (see
 * contact.h; the equations are docs/design.md section 2.11).
 *
 * For a pair of a particle a of the sliding body A and b of the body B
 * below, closer than the support, with W_ab the kernel, W0 the largest
 * sum_b W_ab of an A particle at the start (a full contact row), n the
 * interface's unit normal from B into A, t = e_z x n, r = x_a - x_b and
 * r0 its value at the start:
 *
 *   w_ab  = W_ab / W0
 *   pen   = (r0 - r) . n                 (the pair's approach)
 *   f_n   = k w_ab pen                   (pen > 0; else the pair is open)
 *   f_t   = -k w_ab ((r - r0) . t - s_a) (s_a: a's slip along t)
 *
 * the force on a being f_n n + f_t t and on b its opposite.  Coulomb's
 * bound on a's sums, |sum_b f_t| <= tan(delta) N_a + adhesion A_a (A_a
 * a's share of the interface's length), is kept by moving s_a so that the
 * sum sits on the bound when the trial exceeds it.  N_a follows sum_b f_n
 * over the interface's normal_lag T, dN_a/dt = (sum_b f_n - N_a) / T (the
 * regularisation of Prakash & Clifton 1993, Ranjith & Rice 2001: steady
 * Coulomb sliding of two different elastic bodies is unstable, and with
 * T = 0 the sliding block hops on the interface).  k is the
 * smaller P-wave modulus of the two materials (a traction k pen / dx on a
 * particle's dx of interface), which keeps the pair's frequency at the
 * bodies' own c / dx.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "contact.h"

#include "sim_state.h"

/* per particle in p->contact: x0, y0, the slip s_a, the share A_a, the
 * lagged normal force N_a (particles.h) */
#define CT_N 5
/* at most this many cells in the search for the pairs */
#define CT_CELLS(n) (4 * (n) + 16)

static double pmod(const cfg_material *m)
{
  const double nu = m->poisson;
  return m->young * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
}

int contact_init(sphsoil_sim *s)
{
  const cfg_case *cfg = s->cfg;
  particles *p = &s->p;
  const size_t n = p->n, nb = cfg->nbodies;
  s->ncontact = 0;
  for (size_t i = 0; i < cfg->ninterfaces; i++)
    s->ncontact += cfg->interfaces[i].friction != 0;
  for (size_t a = 0; a < n; a++) {
    p->contact[CT_N * a] = p->pos[2 * a];
    p->contact[CT_N * a + 1] = p->pos[2 * a + 1];
    p->contact[CT_N * a + 2] = p->contact[CT_N * a + 3] = 0.0;
    p->contact[CT_N * a + 4] = -1.0;
  }
  if (!s->ncontact)
    return 0;
  s->ct_sep = calloc(nb * nb, 1);
  /* the cell search's heads (CT_CELLS(n)), links and candidates (n each) */
  s->ct_cell = malloc((CT_CELLS(n) + 2 * n) * sizeof *s->ct_cell);
  if (!s->ct_sep || !s->ct_cell)
    return -1;
  const double sup2 = s->k.support * s->k.support;
  for (size_t i = 0; i < cfg->ninterfaces; i++) {
    const cfg_interface *it = &cfg->interfaces[i];
    if (!it->friction)
      continue;
    const size_t A = (size_t)it->body, B = (size_t)it->on;
    s->ct_sep[A * nb + B] = s->ct_sep[B * nb + A] = 1;
    /* the normal: sum over the pairs of (x_a - x_b) W_ab */
    double nx = 0.0, ny = 0.0, w0 = 0.0;
    for (size_t a = 0; a < n; a++) {
      if ((size_t)p->body[a] != A)
        continue;
      double sw = 0.0;
      for (size_t b = 0; b < n; b++) {
        if ((size_t)p->body[b] != B)
          continue;
        const double rx = nbr_dx(&s->per, p->pos[2 * a], p->pos[2 * b]);
        const double ry = p->pos[2 * a + 1] - p->pos[2 * b + 1], r2 = rx * rx + ry * ry;
        if (r2 >= sup2)
          continue;
        const double wk = kernel_w(&s->k, sqrt(r2));
        nx += rx * wk;
        ny += ry * wk;
        sw += wk;
      }
      p->contact[CT_N * a + 3] = sw; /* for the shares below */
      w0 = fmax(w0, sw);
    }
    const double m = hypot(nx, ny);
    double *g = s->ct_geo + 6 * i;
    g[0] = m > 0.0 ? nx / m : 0.0;
    g[1] = m > 0.0 ? ny / m : 0.0;
    g[2] = fmin(pmod(&cfg->materials[cfg->bodies[A].material]),
                pmod(&cfg->materials[cfg->bodies[B].material]));
    g[3] = w0;
    /* the contact rows: within a support of the other body's front */
    double amin = HUGE_VAL, bmax = -HUGE_VAL;
    for (size_t a = 0; a < n; a++) {
      const double nx0 = g[0] * p->pos[2 * a] + g[1] * p->pos[2 * a + 1];
      if ((size_t)p->body[a] == A)
        amin = fmin(amin, nx0);
      else if ((size_t)p->body[a] == B)
        bmax = fmax(bmax, nx0);
    }
    g[4] = amin + s->k.support;
    g[5] = bmax - s->k.support;
    /* a's share of the interface's length: its kernel sum over B, the
     * shares summing to the extent along t of A's particles in contact
     * plus one spacing */
    double tmin = HUGE_VAL, tmax = -HUGE_VAL, tot = 0.0;
    for (size_t a = 0; a < n; a++)
      if ((size_t)p->body[a] == A && p->contact[CT_N * a + 3] > 0.0) {
        const double tt = -g[1] * p->pos[2 * a] + g[0] * p->pos[2 * a + 1];
        tmin = fmin(tmin, tt);
        tmax = fmax(tmax, tt);
        tot += p->contact[CT_N * a + 3];
      }
    const double len = tot > 0.0 ? tmax - tmin + cfg->dx : 0.0;
    for (size_t a = 0; a < n; a++)
      if ((size_t)p->body[a] == A)
        p->contact[CT_N * a + 3] = tot > 0.0 ? p->contact[CT_N * a + 3] * len / tot : 0.0;
  }
  return 0;
}

void contact_list(sphsoil_sim *s)
{
  if (!s->ncontact)
    return;
  const size_t nb = s->cfg->nbodies;
  /* the walls' separation (walls_list) goes into the matrix */
  if (s->nbr.sep_tag) {
    for (size_t i = 0; i < nb; i++)
      for (size_t j = 0; j < nb; j++)
        if (i != j && s->cfg->bodies[i].wall != WALL_MATERIAL &&
            s->cfg->bodies[j].wall != WALL_MATERIAL)
          s->ct_sep[i * nb + j] = 1;
  }
  s->nbr.sep_pair = s->ct_sep;
  s->nbr.sep_group = s->p.body;
  s->nbr.sep_ngroups = nb;
}

/* Whether particle a takes part: in the contact rows of the sliding body
 * (below = 0) or of the body below it (1), by its reference position. */
static int ct_row(const particles *p, const double *g, size_t a, int below)
{
  const double nx0 = g[0] * p->contact[CT_N * a] + g[1] * p->contact[CT_N * a + 1];
  return below ? nx0 >= g[5] : nx0 <= g[4];
}

/* The pair of a (of A) and b (of B) within the support: w_ab, pen and
 * (r - r0) . t; 0 when out of reach. */
static int ct_pair(const sphsoil_sim *s, const double *g, size_t a, size_t b, double *w,
                   double *pen, double *ut)
{
  const particles *p = &s->p;
  const double rx = nbr_dx(&s->per, p->pos[2 * a], p->pos[2 * b]);
  const double ry = p->pos[2 * a + 1] - p->pos[2 * b + 1], r2 = rx * rx + ry * ry;
  if (r2 >= s->k.support * s->k.support)
    return 0;
  const double *ca = p->contact + CT_N * a, *cb = p->contact + CT_N * b;
  const double dx = rx - nbr_dx(&s->per, ca[0], cb[0]), dy = ry - (ca[1] - cb[1]);
  *w = kernel_w(&s->k, sqrt(r2)) / g[3];
  *pen = -(dx * g[0] + dy * g[1]);
  *ut = -dx * g[1] + dy * g[0];
  return *w > 0.0;
}

/* Whether b, of the body below (index on), is in a closed pair with a:
 * in its contact rows, within the support, approached (ct_pair's w, pen,
 * ut). */
static int ct_closed(const sphsoil_sim *s, const double *g, int on, size_t a, size_t b, double *w,
                     double *pen, double *ut)
{
  return s->p.body[b] == on && ct_row(&s->p, g, b, 1) && ct_pair(s, g, a, b, w, pen, ut) &&
         *pen > 0.0;
}

/* A linked-cell grid of the contact rows of the body below (current
 * positions; cells at least a support wide, so a's pairs are in the 3 x 3
 * cells around a's; periodic in x as the domain). */
typedef struct ct_grid {
  double x0, y0, csx, csy;
  long nx, ny;
  int wrap;
  size_t *head, *next, *cand; /* SIZE_MAX ends a list */
} ct_grid;

static long ct_cell_of(double v, double v0, double cs)
{
  return (long)floor((v - v0) / cs);
}

static void ct_grid_build(const sphsoil_sim *s, const double *g, int on, ct_grid *gr)
{
  const particles *p = &s->p;
  const size_t n = p->n, cap = CT_CELLS(n);
  const double sup = s->k.support;
  double xmin = HUGE_VAL, xmax = -HUGE_VAL, ymin = HUGE_VAL, ymax = -HUGE_VAL;
  for (size_t b = 0; b < n; b++)
    if (p->body[b] == on && ct_row(p, g, b, 1)) {
      xmin = fmin(xmin, p->pos[2 * b]);
      xmax = fmax(xmax, p->pos[2 * b]);
      ymin = fmin(ymin, p->pos[2 * b + 1]);
      ymax = fmax(ymax, p->pos[2 * b + 1]);
    }
  gr->head = s->ct_cell;
  gr->next = s->ct_cell + cap;
  gr->cand = s->ct_cell + cap + n;
  gr->wrap = s->per.on;
  gr->csx = gr->csy = sup;
  gr->x0 = gr->y0 = 0.0;
  if (!(xmin <= xmax)) { /* no particle in the rows */
    gr->nx = gr->ny = 0;
    return;
  }
  if (gr->wrap) {
    /* whole cells over the period: the period holds at least 3 supports
     * (nbr_prepare) */
    const double L = s->per.xmax - s->per.xmin;
    gr->x0 = s->per.xmin;
    gr->nx = (long)floor(L / sup);
    if (gr->nx > (long)(cap / 2))
      gr->nx = (long)(cap / 2);
    gr->nx = gr->nx < 3 ? 3 : gr->nx;
    gr->csx = L / (double)gr->nx;
  } else {
    gr->x0 = xmin;
    gr->nx = ct_cell_of(xmax, xmin, sup) + 1;
  }
  gr->y0 = ymin;
  gr->ny = ct_cell_of(ymax, ymin, sup) + 1;
  /* a body spread far: coarser cells, as many pairs found */
  while ((double)gr->nx * (double)gr->ny > (double)cap) {
    gr->csy *= 2.0;
    gr->ny = ct_cell_of(ymax, ymin, gr->csy) + 1;
    if (!gr->wrap) {
      gr->csx *= 2.0;
      gr->nx = ct_cell_of(xmax, xmin, gr->csx) + 1;
    }
  }
  for (long c = 0; c < gr->nx * gr->ny; c++)
    gr->head[c] = SIZE_MAX;
  /* pushed in descending order, so each list runs in ascending order */
  for (size_t b = n; b-- > 0;) {
    if (p->body[b] != on || !ct_row(p, g, b, 1))
      continue;
    long ix = ct_cell_of(p->pos[2 * b], gr->x0, gr->csx);
    if (gr->wrap)
      ix = ((ix % gr->nx) + gr->nx) % gr->nx;
    const long iy = ct_cell_of(p->pos[2 * b + 1], gr->y0, gr->csy);
    const long c = iy * gr->nx + (ix < gr->nx ? ix : gr->nx - 1);
    gr->next[b] = gr->head[c];
    gr->head[c] = b;
  }
}

/* The particles of the grid in the 3 x 3 cells around a, in ascending
 * order (the order of a scan over all particles); their count. */
static size_t ct_candidates(const sphsoil_sim *s, const ct_grid *gr, size_t a)
{
  const double *x = s->p.pos + 2 * a;
  const long ix = ct_cell_of(x[0], gr->x0, gr->csx), iy = ct_cell_of(x[1], gr->y0, gr->csy);
  size_t m = 0;
  for (long jy = iy - 1; jy <= iy + 1; jy++) {
    if (jy < 0 || jy >= gr->ny)
      continue;
    for (long jx = ix - 1; jx <= ix + 1; jx++) {
      long cx = jx;
      if (gr->wrap)
        cx = ((jx % gr->nx) + gr->nx) % gr->nx;
      else if (jx < 0 || jx >= gr->nx)
        continue;
      for (size_t b = gr->head[jy * gr->nx + cx]; b != SIZE_MAX; b = gr->next[b]) {
        size_t k = m++;
        for (; k > 0 && gr->cand[k - 1] > b; k--)
          gr->cand[k] = gr->cand[k - 1];
        gr->cand[k] = b;
      }
    }
  }
  return m;
}

/* The damping ratio of a pair's springs (CT_ZETA of critical): without
 * it the sticking and sliding of particles that pass over the other
 * body's lattice rings undamped in the contact rows. */
#define CT_ZETA 1.0

/* Pair (a, b)'s normal force (>= 0) and the tangential one at a's slip
 * sl: the springs and their dashpots. */
static void ct_force(const sphsoil_sim *s, const double *g, size_t a, size_t b, double w,
                     double pen, double ut, double sl, double *fn, double *ft)
{
  const particles *p = &s->p;
  const double k = g[2], mr = p->mass[a] * p->mass[b] / (p->mass[a] + p->mass[b]);
  const double c = 2.0 * CT_ZETA * w * sqrt(k * mr);
  const double vx = p->vel[2 * a] - p->vel[2 * b], vy = p->vel[2 * a + 1] - p->vel[2 * b + 1];
  *fn = fmax(0.0, k * w * pen - c * (vx * g[0] + vy * g[1]));
  *ft = -k * w * (ut - sl) - c * (-vx * g[1] + vy * g[0]);
}

void contact_forces(sphsoil_sim *s, double dt)
{
  s->ct_power = 0.0;
  if (!s->ncontact)
    return;
  const cfg_case *cfg = s->cfg;
  particles *p = &s->p;
  const size_t n = p->n;
  double power = 0.0;
  for (size_t i = 0; i < cfg->ninterfaces; i++) {
    const cfg_interface *it = &cfg->interfaces[i];
    if (!it->friction)
      continue;
    const double *g = s->ct_geo + 6 * i, k = g[2];
    /* the lagged normal force's step: N += (1 - exp(-dt / T)) (sum f_n - N) */
    const double lag = it->normal_lag > 0.0 ? -expm1(-dt / it->normal_lag) : 1.0;
    ct_grid gr;
    ct_grid_build(s, g, it->on, &gr);
    for (size_t a = 0; a < n; a++) {
      if (p->body[a] != it->body || !ct_row(p, g, a, 0))
        continue;
      /* the trial sums at the slip so far, then the slip that keeps
       * Coulomb's bound: sum f_t = -k (U - W s) + D, D the dashpots' */
      double *sl = p->contact + CT_N * a + 2;
      double fn_sum = 0.0, ft_sum = 0.0, U = 0.0, W = 0.0;
      const size_t nc = ct_candidates(s, &gr, a);
      for (size_t j = 0; j < nc; j++) {
        const size_t b = gr.cand[j];
        double w, pen, ut, fn, ft;
        if (!ct_closed(s, g, it->on, a, b, &w, &pen, &ut))
          continue;
        ct_force(s, g, a, b, w, pen, ut, sl[0], &fn, &ft);
        fn_sum += fn;
        ft_sum += ft;
        U += w * ut;
        W += w;
      }
      /* the normal force the strength follows (0 while a's pairs are open) */
      double *nl = p->contact + CT_N * a + 4;
      if (*nl < 0.0 || lag == 1.0)
        *nl = fn_sum;
      else
        *nl += lag * (fn_sum - *nl);
      if (!(W > 0.0))
        continue;
      const double cap = *nl * it->tan_delta + it->adhesion * p->contact[CT_N * a + 3];
      if (fabs(ft_sum) > cap) {
        const double D = ft_sum + k * (U - W * sl[0]);
        sl[0] = ((ft_sum > 0.0 ? cap : -cap) - D + k * U) / (k * W);
      }
      /* the pair forces, equal and opposite */
      for (size_t j = 0; j < nc; j++) {
        const size_t b = gr.cand[j];
        double w, pen, ut, fn, ft;
        if (!ct_closed(s, g, it->on, a, b, &w, &pen, &ut))
          continue;
        ct_force(s, g, a, b, w, pen, ut, sl[0], &fn, &ft);
        const double fx = fn * g[0] - ft * g[1], fy = fn * g[1] + ft * g[0];
        p->acc_int[2 * a] += fx / p->mass[a];
        p->acc_int[2 * a + 1] += fy / p->mass[a];
        p->acc_int[2 * b] -= fx / p->mass[b];
        p->acc_int[2 * b + 1] -= fy / p->mass[b];
        power +=
            fx * (p->vel[2 * a] - p->vel[2 * b]) + fy * (p->vel[2 * a + 1] - p->vel[2 * b + 1]);
      }
    }
  }
  s->ct_power = power;
}
