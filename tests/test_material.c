/*
 * test_material.c -- lib/material.c (prepared parameters, shared
 * elasticity helpers), lib/strength.c (the softening law), lib/elastic.c,
 * and the registry of models (lib/models.c) with the schema entries it
 * composes (lib/schema.c).
 */
#define _GNU_SOURCE
#include <check.h>
#include <ctype.h>
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mat_testutil.h"
#include "schema.h"
#include "sphsoil.h"
#include "testutil.h"

START_TEST(test_params)
{
  cfg_material m = tu_material("mohr_coulomb", 1.234e4, 31.7, 12.3);
  mat_params *p;
  double E = 2.345e7, nu = 0.2875, rho = 1733.0;
  tu_traps();
  m.young = E, m.poisson = nu, m.density = rho;
  tu_strength(&m)->c_res = 987.0;
  tu_strength(&m)->softening_strain = 0.0123;
  tu_strength(&m)->tensile_strength = 456.0;
  p = mat_prepare(&m, 1, 0.0);
  ck_assert_ptr_nonnull(p);
  ck_assert_ptr_eq(p->model, &mc_model);
  ck_assert_ptr_nonnull(p->block);
  ck_assert_ptr_ne(p->block, m.params); /* a prepared copy */
  ck_assert_double_eq_tol(p->lambda, E * nu / ((1 + nu) * (1 - 2 * nu)), 1e-6);
  ck_assert_double_eq_tol(p->mu, E / (2 * (1 + nu)), 1e-6);
  ck_assert_double_eq_tol(p->bulk, p->lambda + 2.0 * p->mu / 3.0, 1e-6);
  /* P-wave speed sqrt((lambda + 2 mu) / rho) */
  ck_assert_double_eq_tol(p->wave_speed, sqrt((p->lambda + 2.0 * p->mu) / rho), 1e-9);
  ck_assert_double_eq_tol(p->wave_speed, sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho)),
                          1e-9);
  ck_assert_double_eq_tol(tu_pst(p)->phi, 31.7 * 3.14159265358979323846 / 180.0, 1e-15);
  ck_assert_double_eq_tol(tu_pst(p)->sin_psi, sin(12.3 * 3.14159265358979323846 / 180.0), 1e-15);
  ck_assert_double_eq_tol(tu_pst(p)->c_peak, 1.234e4, 1e-12);
  ck_assert_double_eq_tol(tu_pst(p)->c_res, 987.0, 1e-12);
  ck_assert_double_eq_tol(tu_pst(p)->kappa_r, 0.0123, 1e-15);
  ck_assert_double_eq_tol(tu_pst(p)->tensile_strength, 456.0, 1e-12);
  ck_assert_double_eq_tol(p->k0, nu / (1 - nu), 1e-15);
  free(p);
  /* softening regularised for the lattice: kappa_r * reference / dx */
  tu_strength(&m)->reference_dx = 0.05;
  p = mat_prepare(&m, 1, 0.0125);
  ck_assert_double_eq_tol(tu_pst(p)->kappa_r, 0.0123 * 4.0, 1e-15);
  free(p);
  p = mat_prepare(&m, 1, 0.0); /* no lattice (the material point): as given */
  ck_assert_double_eq_tol(tu_pst(p)->kappa_r, 0.0123, 1e-15);
  free(p);
  m.k0 = 0.61;
  tu_strength(&m)->friction_angle = 0.0;
  p = tu_prepare_clear(&m);
  ck_assert_double_eq_tol(p->k0, 0.61, 1e-15);
  ck_assert(tu_pst(p)->sin_phi == 0.0 && tu_pst(p)->cos_phi == 1.0);
  free(p);
}
END_TEST

START_TEST(test_prepare_several)
{
  /* one allocation for several materials, each block its own and aligned */
  cfg_material m[3];
  mat_params *p;
  size_t i;
  tu_traps();
  m[0] = tu_material("drucker_prager", 1.1e4, 27.0, 3.0);
  m[1] = tu_material("elastic", 0.0, 0.0, 0.0);
  m[2] = tu_material("mohr_coulomb", 2.2e4, 33.0, 11.0);
  m[1].young = 4.4e8;
  p = mat_prepare(m, 3, 0.1);
  ck_assert_ptr_nonnull(p);
  ck_assert_ptr_eq(p[0].model, &dp_model);
  ck_assert_ptr_null(p[1].block);
  ck_assert_double_eq(p[1].young, 4.4e8);
  ck_assert_ptr_eq(p[2].model, &mc_model);
  ck_assert_double_eq(tu_pst(&p[0])->c_peak, 1.1e4);
  ck_assert_double_eq(tu_pst(&p[2])->c_peak, 2.2e4);
  ck_assert((uintptr_t)p[0].block % 16 == 0 && (uintptr_t)p[2].block % 16 == 0);
  ck_assert((const char *)p[2].block >= (const char *)p[0].block + sizeof(dp_params));
  free(p);
  /* a material without a model, or with a block of the wrong size, is refused */
  m[1].model = NULL;
  ck_assert_ptr_null(mat_prepare(m, 3, 0.1));
  m[1].model = &mc_model;
  ck_assert_ptr_null(mat_prepare(m, 3, 0.1));
  for (i = 0; i < 3; i++)
    cfg_material_clear(&m[i]);
}
END_TEST

START_TEST(test_cohesion_law)
{
  cfg_material m = tu_material("mohr_coulomb", 2.0e4, 30.0, 10.0);
  mat_params *p;
  tu_traps();
  p = mat_prepare(&m, 1, 0.0);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.7, MAT_FLAG_FAILED), 2.0e4, 1e-12);
  free(p);
  /* the paper's sudden drop 20000 -> 1470 Pa */
  tu_strength(&m)->c_res = 1470.0;
  p = mat_prepare(&m, 1, 0.0);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.0, 0), 2.0e4, 1e-12);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.0, MAT_FLAG_FAILED), 1470.0, 1e-12);
  free(p);
  /* linear */
  tu_strength(&m)->softening_strain = 0.04;
  p = tu_prepare_clear(&m);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.0, 0), 2.0e4, 1e-12);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.01, MAT_FLAG_FAILED),
                          1470.0 + 18530.0 * 0.75, 1e-9);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.04, 0), 1470.0, 1e-9);
  ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), 0.3, 0), 1470.0, 1e-9);
  ck_assert(strength_has_linear_softening(tu_pst(p)));
  free(p);
}
END_TEST

/* dkappa(c) of a fake return: the plastic strain grows as the cohesion
 * falls below the trial's "strength" 1.8e4. */
static double fake_dkappa(void *ctx, double c)
{
  double g = *(const double *)ctx;
  return c < 1.8e4 ? g * (1.8e4 - c) : 0.0;
}

START_TEST(test_softening_root)
{
  cfg_material m = tu_material("mohr_coulomb", 2.0e4, 30.0, 10.0);
  mat_params *p;
  const strength_params *st;
  double g = 3.1e-7, c;
  tu_traps();
  tu_strength(&m)->c_res = 1470.0, tu_strength(&m)->softening_strain = 0.04;
  p = tu_prepare_clear(&m);
  st = tu_pst(p);
  c = strength_softening_cohesion(st, 0.01, strength_cohesion(st, 0.01, 0), fake_dkappa, &g);
  ck_assert_double_eq_tol(c, strength_cohesion_linear(st, 0.01 + fake_dkappa(&g, c)),
                          1e-13 * 2.0e4);
  ck_assert(c < strength_cohesion(st, 0.01, 0) && c > 1470.0);
  /* a steep dkappa drives the cohesion to the residual value */
  g = 1.0;
  c = strength_softening_cohesion(st, 0.01, strength_cohesion(st, 0.01, 0), fake_dkappa, &g);
  ck_assert_double_eq_tol(c, 1470.0, 1e-9);
  free(p);
}
END_TEST

START_TEST(test_elasticity_helpers)
{
  cfg_material m = tu_material("elastic", 0.0, 0.0, 0.0);
  mat_params *p;
  double s[4] = {0, 0, 0, 0}, d[4] = {1.3e-4, -2.1e-4, 0.7e-4, 0.9e-4}, e[4], w, de[4];
  const mat_model *mod;
  double k = 0.0;
  unsigned fl = MAT_FLAG_PLASTIC;
  mat_result res;
  int i;
  tu_traps();
  p = tu_prepare_clear(&m);
  mat_elastic_increment(p, s, d);
  ck_assert_double_eq_tol(s[3], 2.0 * p->mu * d[3], 1e-9);
  mat_elastic_strain(p, s, e);
  for (i = 0; i < 4; i++)
    ck_assert_double_eq_tol(e[i], d[i], 1e-18);
  /* W = 1/2 sigma : eps */
  w = 0.5 * (s[0] * e[0] + s[1] * e[1] + s[2] * e[2] + 2.0 * s[3] * e[3]);
  ck_assert_double_eq_tol(mat_strain_energy_density(p, s), w, 1e-12 * w);
  /* plastic shear strain e1 - e3: of (1, -1/2, -1/2) 1.5; of a simple shear
   * eps_xy = g/2: g; of a Mohr-Coulomb flow lambda (1 + sin psi, -(1 - sin psi))
   * in axes at 30 deg: 2 lambda; of an opening eps_zz = e: e */
  de[0] = 1.0, de[1] = -0.5, de[2] = -0.5, de[3] = 0.0;
  ck_assert_double_eq_tol(mat_plastic_shear_strain(de), 1.5, 1e-15);
  de[0] = de[1] = de[2] = 0.0, de[3] = 0.5 * 0.0237;
  ck_assert_double_eq_tol(mat_plastic_shear_strain(de), 0.0237, 1e-17);
  {
    const double lam = 0.0113, sp = sin(10.0 * M_PI / 180.0), e1 = lam * (1 + sp),
                 e3 = -lam * (1 - sp), co = cos(M_PI / 6), si = sin(M_PI / 6);
    de[0] = e1 * co * co + e3 * si * si, de[1] = e1 * si * si + e3 * co * co, de[2] = 0.0;
    de[3] = (e1 - e3) * co * si;
    ck_assert_double_eq_tol(mat_plastic_shear_strain(de), 2 * lam, 1e-16);
  }
  de[0] = de[1] = de[3] = 0.0, de[2] = 0.0041;
  ck_assert_double_eq_tol(mat_plastic_shear_strain(de), 0.0041, 1e-18);
  /* the elastic model never yields: f = 0, what sphsoil_point_yield
   * documents for an elastic material */
  mod = p->model;
  ck_assert_str_eq(mod->name, "elastic");
  s[0] = s[1] = s[2] = s[3] = 0.0;
  for (i = 0; i < 4; i++)
    d[i] *= 1e3;
  ck_assert_int_eq(mod->update(p, s, d, &k, &fl, &res), 0);
  ck_assert(!res.plastic && res.dkappa == 0.0 && !(fl & MAT_FLAG_PLASTIC));
  ck_assert(mod->yield(p, s, k, fl) == 0.0);
  free(p);
}
END_TEST

/* Every registered model is complete, and its keys are in the schema
 * (allowed exactly for the models that have them) and in the reference. */
START_TEST(test_registry)
{
  const char *md = sphsoil_case_reference_markdown();
  const schema_key *keys;
  size_t i, j, nk;
  int km = schema_find("materials[].model");
  ck_assert_uint_ge(models_count(), 3);
  ck_assert_ptr_null(models_at(models_count()));
  ck_assert_ptr_null(models_find("mohr-coulomb"));
  ck_assert_ptr_null(models_find(NULL));
  ck_assert_int_ge(km, 0);
  keys = schema_keys(&nk);
  for (i = 0; i < models_count(); i++) {
    const mat_model *m = models_at(i);
    char row[160];
    ck_assert_ptr_nonnull(m);
    ck_assert(m->name && m->name[0]);
    ck_assert_ptr_eq(models_find(m->name), m);
    /* its position is its value's in materials[].model */
    ck_assert_int_eq(schema_enum_index(keys[km].values, m->name), (int)i);
    ck_assert(m->parse && m->prepare && m->update && m->yield && m->summary);
    ck_assert_ptr_nonnull(m->rules);
    ck_assert((m->keys != NULL) == (m->nkeys > 0));
    ck_assert(m->nkeys == 0 || m->params_size > 0); /* keys are read into the block */
    if (m->rules[0])
      ck_assert_msg(strstr(md, m->rules) != NULL, "%s: rules not in the reference", m->name);
    for (j = 0; j < m->nkeys; j++) {
      const schema_key *k = &m->keys[j];
      char path[128];
      int e;
      ck_assert_msg(k->path && k->path[0] && !strpbrk(k->path, ".[]"), "%s: key path '%s'", m->name,
                    k->path);
      ck_assert_msg(k->when == NULL, "%s.%s: model keys have no condition", m->name, k->path);
      ck_assert(k->help && k->help[0]);
      snprintf(path, sizeof path, "materials[].%s", k->path);
      snprintf(row, sizeof row, "| `%s` |", path);
      ck_assert_msg(strstr(md, row) != NULL, "%s not in the reference", path);
      /* an entry of the schema with this path allows the model */
      for (e = schema_find(path); e >= 0 && (size_t)e < nk; e++) {
        const char *w = keys[e].when;
        if (strcmp(keys[e].path, path) == 0 && w && strncmp(w, "model=", 6) == 0 &&
            schema_enum_index(w + 6, m->name) >= 0 && keys[e].type == k->type &&
            keys[e].presence == k->presence && strcmp(keys[e].help, k->help) == 0)
          break;
      }
      ck_assert_msg(e >= 0 && (size_t)e < nk, "%s: no schema entry for model %s", path, m->name);
    }
  }
}
END_TEST

/* A file's text (NULL if it cannot be read), for the check below. */
static char *read_all(const char *path)
{
  FILE *f = fopen(path, "rb");
  char *t;
  long n;
  if (!f)
    return NULL;
  fseek(f, 0, SEEK_END);
  n = ftell(f);
  fseek(f, 0, SEEK_SET);
  t = calloc(1, (size_t)n + 1);
  if (t && fread(t, 1, (size_t)n, f) != (size_t)n) {
    free(t);
    t = NULL;
  }
  fclose(f);
  return t;
}

/* Nothing but a model's own file names it: in lib/, its name as a string
 * ("mohr_coulomb") is written in one file, the one that defines its table
 * (.name = "..."), and the table's symbol appears only there, in that
 * file's own header and in the registry line of lib/models.c.  So a new
 * model is its file plus one registry line. */
START_TEST(test_models_named_once)
{
  DIR *d = opendir("lib");
  struct dirent *de;
  char *files[256], *text[256];
  size_t nf = 0, i, f;
  ck_assert_ptr_nonnull(d);
  while ((de = readdir(d)) && nf < 256) {
    size_t l = strlen(de->d_name);
    char path[512];
    if (l < 3 || (strcmp(de->d_name + l - 2, ".c") && strcmp(de->d_name + l - 2, ".h")))
      continue;
    snprintf(path, sizeof path, "lib/%s", de->d_name);
    files[nf] = strdup(de->d_name);
    text[nf] = read_all(path);
    ck_assert_ptr_nonnull(text[nf]);
    nf++;
  }
  closedir(d);
  ck_assert_uint_gt(nf, 20);
  for (i = 0; i < models_count(); i++) {
    const mat_model *m = models_at(i);
    char quoted[80], def[96], sym[64] = "", base[64];
    size_t nquoted = 0, owner = nf;
    snprintf(quoted, sizeof quoted, "\"%s\"", m->name);
    snprintf(def, sizeof def, ".name = \"%s\"", m->name);
    for (f = 0; f < nf; f++)
      if (strstr(text[f], quoted)) {
        nquoted++;
        if (strstr(text[f], def))
          owner = f;
      }
    ck_assert_msg(nquoted == 1 && owner < nf, "\"%s\" is written in %zu files of lib/", m->name,
                  nquoted);
    {
      /* the symbol: "const mat_model SYM = {" before the name */
      const char *t = text[owner], *at = strstr(t, def), *q = NULL, *p;
      for (p = t; (p = strstr(p, "const mat_model ")) && p < at; p++)
        q = p + strlen("const mat_model ");
      ck_assert_ptr_nonnull(q);
      sscanf(q, "%63[A-Za-z0-9_]", sym);
    }
    ck_assert(sym[0]);
    snprintf(base, sizeof base, "%s", files[owner]);
    base[strlen(base) - 2] = '\0'; /* "mohr_coulomb" */
    for (f = 0; f < nf; f++) {
      const char *p = text[f];
      int named = 0;
      while ((p = strstr(p, sym))) {
        char after = p[strlen(sym)], before = p == text[f] ? ' ' : p[-1];
        if (!(isalnum((unsigned char)after) || after == '_') &&
            !(isalnum((unsigned char)before) || before == '_'))
          named = 1;
        p += strlen(sym);
      }
      if (named && f != owner && strcmp(files[f], "models.c") != 0) {
        size_t lb = strlen(base);
        ck_assert_msg(strncmp(files[f], base, lb) == 0 && strcmp(files[f] + lb, ".h") == 0,
                      "%s names %s (model %s)", files[f], sym, m->name);
      }
    }
  }
  for (f = 0; f < nf; f++) {
    free(files[f]);
    free(text[f]);
  }
}
END_TEST

START_TEST(test_principal_roundtrip)
{
  tu_rng r = {0xa54ff53a5f1d36f1ull};
  int i, nz[3] = {0, 0, 0};
  tu_traps();
  for (i = 0; i < 5000; i++) {
    double s[4], t[4], ev[3], V[9];
    mat_principal pr;
    int j;
    tu_random_stress(&r, -3e4, 1e4, s);
    if (i % 7 == 0)
      s[0] = s[1], s[3] = 0.0;
    mat_principal_decompose(s, &pr);
    ck_assert(pr.s[0] >= pr.s[1] && pr.s[1] >= pr.s[2]);
    ck_assert(pr.s[pr.izz] == s[2]);
    nz[pr.izz]++;
    tu_eigen(s, ev, V);
    for (j = 0; j < 3; j++)
      ck_assert_double_eq_tol(pr.s[j], ev[j], 1e-11 * 3e4);
    mat_principal_compose(&pr, pr.s, t);
    for (j = 0; j < 4; j++)
      ck_assert_double_eq_tol(t[j], s[j], 1e-11 * 3e4);
  }
  ck_assert(nz[0] > 100 && nz[1] > 100 && nz[2] > 100);
}
END_TEST

static Suite *mat_suite(void)
{
  Suite *s = suite_create("material");
  TCase *tc = tcase_create("core");
  tcase_add_test(tc, test_params);
  tcase_add_test(tc, test_prepare_several);
  tcase_add_test(tc, test_cohesion_law);
  tcase_add_test(tc, test_softening_root);
  tcase_add_test(tc, test_elasticity_helpers);
  tcase_add_test(tc, test_principal_roundtrip);
  tcase_add_test(tc, test_registry);
  tcase_add_test(tc, test_models_named_once);
  suite_add_tcase(s, tc);
  return s;
}

int main(void)
{
  return tu_run_suite(mat_suite()) ? EXIT_FAILURE : EXIT_SUCCESS;
}
