/*
 * drucker_prager.c -- Drucker-Prager elasto-plasticity matched to
 * Mohr-Coulomb in plane strain, non-associated, with the softening and the
 * tension cut-off of docs/design.md section 2.
 *
 *   f = alpha I1 + sqrt(J2) - k,  g = alpha_psi I1 + sqrt(J2),
 *   alpha = tan(phi) / sqrt(9 + 12 tan^2 phi),  k = 3 c / sqrt(9 + 12 tan^2 phi),
 *   alpha_psi the same with psi
 * (Drucker & Prager, Q. Appl. Math. 10 (1952) 157-165; the "plane strain
 * match" of de Souza Neto, Peric & Owen, "Computational methods for
 * plasticity" (2008) chapter 6, where eta = 3 alpha and xi = k / c;
 * Wojciechowski, Studia Geotech. Mech. 40 (2018), on its plane-strain
 * equivalence with Mohr-Coulomb.)
 *
 * Why this match: at plastic collapse in plane strain the plastic strain
 * rate has no zz component.  With associated flow that means
 * alpha + s_zz / (2 sqrt J2) = 0, which fixes sigma_zz = sigma_m - tau sin(phi)
 * (tau, sigma_m the radius and centre of the in-plane Mohr circle), and then
 * f reduces exactly to tau + sigma_m sin(phi) - c cos(phi): the same
 * plane-strain limit loads as Mohr-Coulomb (34.64 kPa in the unconfined
 * compression of docs/design.md section 4, reached once sigma_zz has settled).  The
 * plastic dilation rate at collapse, 2 sin(psi) / (1 - sin(psi)) per unit
 * axial strain, also agrees for any psi (alpha_psi matched the same way).
 * Limits: with psi < phi the zz condition becomes alpha_psi + s_zz / (2 sqrt J2)
 * = 0, and the collapse condition is tau = (k - 3 alpha sigma_m) F with
 * F = sqrt(1 - 3 alpha_psi^2) / (1 - 3 alpha alpha_psi) <= 1 / sqrt(1 - 3 alpha^2)
 * (equality only for psi = phi): the non-associated cone is weaker than
 * Mohr-Coulomb in plane strain.  Unconfined compression collapses at
 * q = 2 k F / (1 - 3 alpha F): 34.01 kPa instead of 34.64 kPa for phi = 30,
 * psi = 15 (-1.8 %).  Before collapse (first yield happens while sigma_zz
 * is still the elastic nu (sigma_xx + sigma_yy): 27.2 kPa in that test), and
 * for states that are not plane-strain collapse (triaxial paths, the point
 * driver with other controls), the circular cone and the hexagonal pyramid
 * differ by up to the ratio of their inscribed and circumscribed radii.
 *
 * Integration: always the return mapping.  Radial return onto the cone
 * (closed form: dl = f / (9 K alpha alpha_psi + mu), sqrt J2 decreasing by
 * mu dl, p by 3 K alpha_psi dl), apex return (sigma = c cot(phi) I) when
 * the cone return would give sqrt(J2) < 0, which for non-associated flow
 * is exactly when the plastic strain lies in the apex's cone of potential
 * gradients (for psi = 0 every trial beyond the apex goes there).
 * Softening as in lib/mohr_coulomb.c (the cohesion of the return solves
 * c = c(kappa + dkappa(c))).  Tension cut-off, a simple return: the
 * associated Rankine return in principal space (plane s1 = sigma_t, edge
 * s1 = s2 = sigma_t, apex) alternated with the cone return until both hold
 * (at most 100 passes; for states that violate both it converges to a
 * point of the intersection, not to the Koiter corner return).
 */
#include "drucker_prager.h"

#include <math.h>
#include <string.h>

#include "schema_table.h"

#define DP_MAX_PASSES 100

double dp_alpha(double angle)
{
  double t = tan(angle);
  return t / sqrt(9.0 + 12.0 * t * t);
}

double dp_k(double phi, double c)
{
  double t = tan(phi);
  return 3.0 * c / sqrt(9.0 + 12.0 * t * t);
}

static double dp_sqrt_j2(const double sig[4], double *pm, double s[4])
{
  double m = (sig[0] + sig[1] + sig[2]) / 3.0;
  s[0] = sig[0] - m;
  s[1] = sig[1] - m;
  s[2] = sig[2] - m;
  s[3] = sig[3];
  *pm = m;
  return sqrt(0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) + s[3] * s[3]);
}

double dp_yield_value(const mat_params *p, const double sig[4], double c)
{
  const dp_params *q = p->block;
  double pm, s[4], sq = dp_sqrt_j2(sig, &pm, s);
  return 3.0 * dp_alpha(q->st.phi) * pm + sq - dp_k(q->st.phi, c);
}

double dp_yield(const mat_params *p, const double sig[4], double kappa, unsigned flags)
{
  const dp_params *q = p->block;
  double f = dp_yield_value(p, sig, strength_cohesion(&q->st, kappa, flags));
  if (q->st.tensile_strength >= 0.0) {
    mat_principal pr;
    mat_principal_decompose(sig, &pr);
    f = fmax(f, pr.s[0] - q->st.tensile_strength);
  }
  return f;
}

/* Radial / apex return of sig (in/out) onto the cone of cohesion c; 1 if it moved. */
static int dp_radial(const mat_params *p, double sig[4], double c)
{
  const dp_params *q = p->block;
  double al = dp_alpha(q->st.phi), ap = dp_alpha(q->st.psi), k = dp_k(q->st.phi, c);
  double pm, s[4], sq = dp_sqrt_j2(sig, &pm, s), f = 3.0 * al * pm + sq - k, dl, fac;
  int i;

  if (f <= 0.0)
    return 0;
  dl = f / (9.0 * p->bulk * al * ap + p->mu);
  if (sq - p->mu * dl > 0.0) {
    fac = 1.0 - p->mu * dl / sq;
    pm -= 3.0 * p->bulk * ap * dl;
  } else {
    fac = 0.0; /* apex; alpha = 0 (phi = 0) never gets here but for rounding */
    if (al > 0.0)
      pm = k / (3.0 * al);
  }
  for (i = 0; i < 3; i++)
    sig[i] = pm + fac * s[i];
  sig[3] = fac * s[3];
  return 1;
}

/* Associated Rankine return (s1 <= sigma_t) in principal space; 1 if it moved. */
static int dp_rankine(const mat_params *p, double sig[4])
{
  const dp_params *q = p->block;
  double t = q->st.tensile_strength, L = p->lambda, M = p->lambda + 2.0 * p->mu, s[3];
  mat_principal pr;

  mat_principal_decompose(sig, &pr);
  if (pr.s[0] <= t)
    return 0;
  {
    double d1 = (pr.s[0] - t) / M;
    s[0] = t;
    s[1] = pr.s[1] - L * d1;
    s[2] = pr.s[2] - L * d1;
  }
  if (s[1] > t) { /* edge s1 = s2 = sigma_t */
    double det = M * M - L * L;
    double d1 = (M * (pr.s[0] - t) - L * (pr.s[1] - t)) / det;
    double d2 = (M * (pr.s[1] - t) - L * (pr.s[0] - t)) / det;
    s[0] = s[1] = t;
    s[2] = pr.s[2] - L * (d1 + d2);
    if (s[2] > t) /* apex */
      s[2] = t;
  }
  mat_principal_compose(&pr, s, sig);
  return 1;
}

static double dp_absmax4(const double s[4])
{
  return fmax(fmax(fabs(s[0]), fabs(s[1])), fmax(fabs(s[2]), fabs(s[3])));
}

/* The full return at cohesion c; bit 0: cone, bit 1: tension cut-off. */
static unsigned dp_return(const mat_params *p, double sig[4], double c)
{
  const dp_params *q = p->block;
  unsigned mask = 0;
  double tol = 1e-13 * (fabs(c) + dp_absmax4(sig) + fabs(q->st.tensile_strength));
  int it;
  for (it = 0; it < DP_MAX_PASSES; it++) {
    if (dp_radial(p, sig, c))
      mask |= 1u;
    if (!(q->st.tensile_strength >= 0.0 && dp_rankine(p, sig)))
      break;
    mask |= 2u;
    if (dp_yield_value(p, sig, c) <= tol)
      break;
  }
  return mask;
}

typedef struct dp_ctx {
  const mat_params *p;
  double sb[4];
} dp_ctx;

static double dp_dkappa(void *ctx, double c)
{
  const dp_ctx *x = ctx;
  double s[4], d[4], e[4];
  int i;
  memcpy(s, x->sb, sizeof s);
  dp_return(x->p, s, c);
  for (i = 0; i < 4; i++)
    d[i] = x->sb[i] - s[i];
  mat_elastic_strain(x->p, d, e);
  return mat_plastic_shear_strain(e);
}

int dp_update(const mat_params *p, double sig[4], const double deps[4], double *kappa,
              unsigned *flags, mat_result *res)
{
  const dp_params *q = p->block;
  double sb[4], s[4], d[4], dep[4];
  unsigned fl = *flags & ~(MAT_FLAG_PLASTIC | MAT_FLAG_TENSION), mask = 0;
  int i;

  if (!(isfinite(sig[0]) && isfinite(sig[1]) && isfinite(sig[2]) && isfinite(sig[3]) &&
        isfinite(deps[0]) && isfinite(deps[1]) && isfinite(deps[2]) && isfinite(deps[3]) &&
        isfinite(*kappa)))
    return -1;
  memcpy(sb, sig, sizeof sb);
  mat_elastic_increment(p, sb, deps);
  memcpy(s, sb, sizeof s);
  if (dp_yield(p, sb, *kappa, fl) > 0.0) {
    dp_ctx ctx;
    double c;
    /* only the cone (shear) criterion fails the point and drops the
     * cohesion; exceeding the tensile strength alone cracks it */
    fl |= MAT_FLAG_PLASTIC;
    if (dp_yield_value(p, sb, strength_cohesion(&q->st, *kappa, fl)) > 0.0)
      fl |= MAT_FLAG_FAILED;
    c = strength_cohesion(&q->st, *kappa, fl); /* the residual after a sudden drop */
    ctx.p = p;
    memcpy(ctx.sb, sb, sizeof sb);
    c = strength_softening_cohesion(&q->st, *kappa, c, dp_dkappa, &ctx);
    mask = dp_return(p, s, c);
    if (mask & 2u)
      fl |= MAT_FLAG_TENSION;
  }
  for (i = 0; i < 4; i++)
    d[i] = sb[i] - s[i];
  mat_elastic_strain(p, d, dep);
  if (fl & MAT_FLAG_PLASTIC)
    *kappa += mat_plastic_shear_strain(dep);
  if (res) {
    memcpy(res->deps_p, dep, sizeof dep);
    res->dkappa = (fl & MAT_FLAG_PLASTIC) ? mat_plastic_shear_strain(dep) : 0.0;
    res->plastic = (fl & MAT_FLAG_PLASTIC) != 0;
  }
  memcpy(sig, s, sizeof s);
  *flags = fl;
  return 0;
}

/* ---- the model's keys and table ---- */

/* clang-format off */
static const schema_key dp_keys[] = {STRENGTH_KEYS};
/* clang-format on */

static void dp_parse(void *params, const mat_input *in)
{
  dp_params *q = params;
  strength_parse(&q->st, in);
}

static void dp_prepare(void *params, const mat_params *el, double dx)
{
  dp_params *q = params;
  (void)el;
  strength_prepare(&q->st, dx);
}

static void dp_summary(const void *params, char *buf, size_t len)
{
  const dp_params *q = params;
  strength_summary(&q->st, buf, len);
}

const mat_model dp_model = {
    .name = "drucker_prager",
    .params_size = sizeof(dp_params),
    .keys = dp_keys,
    .nkeys = sizeof dp_keys / sizeof dp_keys[0],
    .rules = STRENGTH_RULES,
    .parse = dp_parse,
    .prepare = dp_prepare,
    .update = dp_update,
    .yield = dp_yield,
    .summary = dp_summary,
};
