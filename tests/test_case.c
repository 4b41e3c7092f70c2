/*
 * test_case.c -- case parsing, validation, defaults, setters, compilation
 * and the shipped cases (lib/case*.c, lib/schema.c, lib/config.c).
 *
 * Each validation rule of docs/design.md section 7 and of the case format has its own
 * test: it breaks one rule of an otherwise valid case and checks that the
 * error names the JSON path and the rule.
 */
#include <check.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case.h"
#include "config.h"
#include "geometry.h"
#include "mohr_coulomb.h"
#include "sphsoil.h"
#include "testutil.h"

#define PI 3.14159265358979323846

/* A valid case: 200 + 60 particles, one Mohr-Coulomb and one elastic
 * material.  The bed's top row would be y = 0, which belongs to the layer
 * (half-open rule): no overlap. */
static const char *BASE =
    "{\n"
    "  \"schema_version\": 1,\n"
    "  \"name\": \"base\",\n"
    "  \"lattice\": {\"dx\": 0.1},\n"
    "  \"materials\": [\n"
    "    {\"name\": \"sand\", \"model\": \"mohr_coulomb\", \"density\": 1700, \"young\": 2.385e7,\n"
    "     \"poisson\": 0.31, \"cohesion\": 1500, \"friction_angle\": 33, \"dilatancy_angle\": 3},\n"
    "    {\"name\": \"rock\", \"model\": \"elastic\", \"density\": 2600, \"young\": 5.5e9,\n"
    "     \"poisson\": 0.22}\n"
    "  ],\n"
    "  \"bodies\": [\n"
    "    {\"name\": \"layer\", \"material\": \"sand\",\n"
    "     \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [2, 1]}},\n"
    "    {\"name\": \"bed\", \"material\": \"rock\", \"kind\": \"fixed\",\n"
    "     \"shape\": {\"type\": \"rectangle\", \"min\": [0, -0.3], \"max\": [2, 0]}}\n"
    "  ],\n"
    "  \"stages\": [{\"duration\": 0.5, \"gravity\": [0, -9.81]}],\n"
    "  \"monitors\": [{\"name\": \"settlement\", \"type\": \"displacement\", \"body\": \"layer\",\n"
    "                \"component\": \"y\", \"scale\": -1}]\n"
    "}\n";

static sphsoil_case *parse(const char *json)
{
  sphsoil_case *c = NULL;
  sphsoil_case_from_json(json, strlen(json), NULL, &c);
  ck_assert_ptr_nonnull(c);
  return c;
}

static sphsoil_case *base(void)
{
  sphsoil_case *c = parse(BASE);
  ck_assert_msg(sphsoil_case_is_valid(c), "base case invalid: %s", sphsoil_case_errmsg(c));
  return c;
}

/* Index of the error with exactly this path whose message contains sub. */
static long find_error(const sphsoil_case *c, const char *path, const char *sub)
{
  size_t i;
  for (i = 0; i < sphsoil_case_error_count(c); i++) {
    const char *p, *m;
    ck_assert_int_eq(sphsoil_case_error(c, i, &p, &m), SPHSOIL_OK);
    if (strcmp(p, path) == 0 && strstr(m, sub))
      return (long)i;
  }
  return -1;
}

#define EXPECT_ERROR(c, path, sub)                                                                 \
  ck_assert_msg(find_error((c), (path), (sub)) >= 0, "no error '%s: ...%s...' in:\n%s", (path),    \
                (sub), sphsoil_case_errmsg(c))

#define EXPECT_INVALID(c)                                                                          \
  do {                                                                                             \
    ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE);                                  \
    ck_assert_int_eq(sphsoil_case_is_valid(c), 0);                                                 \
    ck_assert_ptr_null(case_config(c));                                                            \
    ck_assert_uint_eq(sphsoil_case_particle_count(c), 0);                                          \
  } while (0)

/* base + one number set, expected to fail with (path, sub) as its only error */
static void expect_number_error(const char *set_path, double value, const char *err_path,
                                const char *sub)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_number(c, set_path, value), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, err_path, sub);
  ck_assert_msg(sphsoil_case_error_count(c) == 1, "expected 1 error, got:\n%s",
                sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}

static void expect_string_error(const char *set_path, const char *value, const char *err_path,
                                const char *sub)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, set_path, value), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, err_path, sub);
  ck_assert_msg(sphsoil_case_error_count(c) == 1, "expected 1 error, got:\n%s",
                sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}

/* ---------------------------------------------------------- basics */

/* The quadratic correction: off by default, on when asked for, refused
 * where its dual momentum equation is not used (docs/design.md 2.5). */
START_TEST(correction_order)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(case_config(c)->correction_quadratic, 0);
  ck_assert_int_eq(sphsoil_case_set_string(c, "numerics.correction_order", "quadratic"),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  ck_assert_int_eq(case_config(c)->correction_quadratic, 1);
  ck_assert_int_eq(sphsoil_case_set_string(c, "numerics.formulation", "paper"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "numerics.correction_order", "needs numerics.formulation \"consistent\"");
  ck_assert_int_eq(sphsoil_case_set_string(c, "numerics.formulation", "consistent"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_bool(c, "numerics.gradient_correction", 0), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "numerics.correction_order", "numerics.gradient_correction true");
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(base_is_valid)
{
  sphsoil_case *c = base();
  const cfg_case *cfg = case_config(c);
  ck_assert_uint_eq(sphsoil_case_error_count(c), 0);
  ck_assert_str_eq(sphsoil_case_errmsg(c), "");
  ck_assert_uint_eq(sphsoil_case_particle_count(c), 260);
  ck_assert_str_eq(sphsoil_case_name(c), "base");
  ck_assert_double_eq(sphsoil_case_end_time(c), 0.5);
  ck_assert_ptr_nonnull(cfg);
  ck_assert_uint_eq(cfg->nmaterials, 2);
  ck_assert_uint_eq(cfg->nbodies, 2);
  ck_assert_int_eq(cfg->bodies[1].material, 1);
  ck_assert_int_eq(cfg->bodies[1].kind, KIND_FIXED);
  ck_assert_int_eq(cfg->monitors[0].body, 0);
  ck_assert_int_eq(cfg->monitors[0].component, 1);
  ck_assert_double_eq(cfg->monitors[0].scale, -1.0);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_summary(c), "260 particles"));
  ck_assert_ptr_nonnull(strstr(sphsoil_case_summary(c), "body bed: fixed, material rock, 60"));
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(null_arguments)
{
  sphsoil_case *c = NULL;
  const char *p, *m;
  ck_assert_int_eq(sphsoil_case_from_json(NULL, 0, NULL, &c), SPHSOIL_ERR_ARG);
  ck_assert_ptr_null(c);
  ck_assert_int_eq(sphsoil_case_from_json("{}", 2, NULL, NULL), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_from_file(NULL, &c), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_validate(NULL), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(NULL, "a", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_is_valid(NULL), 0);
  ck_assert_uint_eq(sphsoil_case_error_count(NULL), 0);
  ck_assert_int_eq(sphsoil_case_error(NULL, 0, &p, &m), SPHSOIL_ERR_ARG);
  ck_assert_str_eq(sphsoil_case_errmsg(NULL), "");
  ck_assert_str_eq(sphsoil_case_effective_json(NULL), "");
  ck_assert_ptr_null(case_config(NULL));
  sphsoil_case_destroy(NULL);
  c = base();
  ck_assert_int_eq(sphsoil_case_error(c, 0, &p, &m), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_case_set_string(c, "name", NULL), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_array(c, "lattice.offset", NULL, 2), SPHSOIL_ERR_ARG);
  sphsoil_case_destroy(c);
}
END_TEST

/* ----------------------------------------------------- JSON syntax */

START_TEST(malformed_json)
{
  const char *bad = "{\n  \"schema_version\": 1,\n  \"lattice\": {\"dx\": 0.1,, }\n}";
  sphsoil_case *c = NULL;
  ck_assert_int_eq(sphsoil_case_from_json(bad, strlen(bad), NULL, &c), SPHSOIL_ERR_CASE);
  ck_assert_ptr_nonnull(c);
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  {
    /* the second comma is byte 49, line 3, column 25; cJSON stops just
     * after it */
    const char *m = NULL;
    size_t byte = 0, line = 0, col = 0;
    ck_assert_int_eq(sphsoil_case_error(c, 0, NULL, &m), SPHSOIL_OK);
    ck_assert_int_eq(
        sscanf(m, "malformed JSON at byte %zu (line %zu, column %zu)", &byte, &line, &col), 3);
    ck_assert_uint_eq(line, 3);
    ck_assert_msg(byte >= 49 && byte <= 50 && col == byte - 24, "%s", m);
  }
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE); /* the error stays */
  EXPECT_ERROR(c, "", "malformed JSON");
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(malformed_json_end)
{
  const char *cut = "{\"schema_version\": 1, \"lattice\": {\"dx\": 0.1}";
  const char *trailing = "{\"schema_version\": 1}\n x";
  sphsoil_case *c = parse(cut);
  EXPECT_ERROR(c, "", "malformed JSON at byte");
  sphsoil_case_destroy(c);
  c = parse(trailing);
  EXPECT_ERROR(c, "", "at byte 23 (line 2, column 2): text after the end of the document");
  sphsoil_case_destroy(c);
  c = parse("  \n ");
  EXPECT_ERROR(c, "", "empty");
  sphsoil_case_destroy(c);
  c = parse("[1, 2]");
  EXPECT_ERROR(c, "", "must be a JSON object, got an array");
  sphsoil_case_destroy(c);
}
END_TEST

/* Not NUL-terminated: only len bytes are read. */
START_TEST(json_length)
{
  char *buf = malloc(strlen(BASE) + 8);
  sphsoil_case *c = NULL;
  size_t n = strlen(BASE);
  memcpy(buf, BASE, n);
  memcpy(buf + n, "garbage", 7);
  ck_assert_int_eq(sphsoil_case_from_json(buf, n, NULL, &c), SPHSOIL_OK);
  sphsoil_case_destroy(c);
  free(buf);
}
END_TEST

START_TEST(duplicate_key)
{
  sphsoil_case *c = parse("{\"schema_version\": 1, \"schema_version\": 1}");
  EXPECT_ERROR(c, "schema_version", "duplicate key 'schema_version'");
  sphsoil_case_destroy(c);
}
END_TEST

/* ------------------------------------------------ keys and types */

START_TEST(unknown_key)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].yongs", 1e7), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "lattice.spacing", 0.1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_bool(c, "verbose", 1), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "materials[0].yongs", "unknown key 'yongs' (did you mean 'young'?)");
  EXPECT_ERROR(c, "lattice.spacing", "unknown key 'spacing'");
  ck_assert_ptr_null(strstr(sphsoil_case_errmsg(c), "did you mean 'dx'"));
  EXPECT_ERROR(c, "verbose", "unknown key 'verbose'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 3);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(wrong_type)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].young", "2.385e7"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[0].name", 3), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "numerics.gradient_correction", 1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].gravity[1]", 1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "stages[0].gravity[0]", "x"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "materials[0].young", "must be a number, got a string");
  EXPECT_ERROR(c, "bodies[0].name", "must be a string, got a number");
  EXPECT_ERROR(c, "numerics.gradient_correction", "must be true or false, got a number");
  EXPECT_ERROR(c, "stages[0].gravity[0]", "must be a number, got a string");
  sphsoil_case_destroy(c);
  c = parse("{\"schema_version\": 1, \"lattice\": [0.1], \"materials\": {}, \"bodies\": [3],"
            " \"stages\": [{\"duration\": 1, \"gravity\": [0, 1, 2]}]}");
  EXPECT_ERROR(c, "lattice", "must be an object, got an array");
  EXPECT_ERROR(c, "materials", "must be an array of objects, got an object");
  EXPECT_ERROR(c, "bodies[0]", "must be an object, got a number");
  EXPECT_ERROR(c, "stages[0].gravity", "must be an array of 2 numbers, got 3");
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(not_finite)
{
  expect_number_error("materials[0].density", NAN, "materials[0].density",
                      "must be a finite number");
}
END_TEST

START_TEST(missing_required)
{
  sphsoil_case *c =
      parse("{\"lattice\": {}, \"materials\": [{\"name\": \"m\", \"model\": \"elastic\"}],"
            " \"bodies\": [{\"name\": \"b\", \"material\": \"m\"}], \"stages\": [{}]}");
  EXPECT_ERROR(c, "schema_version", "missing required key 'schema_version'");
  EXPECT_ERROR(c, "lattice.dx", "missing required key 'dx'");
  EXPECT_ERROR(c, "materials[0].young", "missing required key 'young'");
  EXPECT_ERROR(c, "materials[0].poisson", "missing required key");
  EXPECT_ERROR(c, "materials[0].density", "missing required key");
  EXPECT_ERROR(c, "bodies[0].shape", "missing required key 'shape'");
  EXPECT_ERROR(c, "stages[0].duration", "missing required key 'duration'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 7);
  sphsoil_case_destroy(c);
  c = parse("{\"schema_version\": 1, \"lattice\": {\"dx\": 1}, \"materials\": [],"
            " \"bodies\": [], \"stages\": []}");
  EXPECT_ERROR(c, "materials", "needs at least 1 entry, got 0");
  EXPECT_ERROR(c, "bodies", "needs at least 1 entry, got 0");
  EXPECT_ERROR(c, "stages", "needs at least 1 entry, got 0");
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(schema_version_rule)
{
  expect_number_error("schema_version", 2, "schema_version", "must be 1, got 2");
  expect_number_error("schema_version", 1.5, "schema_version", "must be an integer, got 1.5");
}
END_TEST

START_TEST(enum_value)
{
  expect_string_error("materials[0].model", "mohr-coulomb", "materials[0].model",
                      "must be one of 'elastic', 'mohr_coulomb', 'drucker_prager', got "
                      "'mohr-coulomb' (did you mean 'mohr_coulomb'?)");
  expect_string_error("kernel", "gaussian", "kernel",
                      "must be one of 'cubic_spline', 'wendland_c2', got 'gaussian'");
}
END_TEST

START_TEST(name_rules)
{
  expect_string_error("name", "my case", "name", "must be 1 to 63 characters");
  expect_string_error("bodies[1].name", "", "bodies[1].name", "must be 1 to 63 characters");
  {
    /* renaming sand also orphans the layer's reference: both reported */
    sphsoil_case *c = base();
    ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].name", "rock"), SPHSOIL_OK);
    EXPECT_INVALID(c);
    EXPECT_ERROR(c, "materials[1].name", "duplicate name 'rock' (also materials[0].name)");
    EXPECT_ERROR(c, "bodies[0].material", "no material named 'sand'");
    ck_assert_uint_eq(sphsoil_case_error_count(c), 2);
    sphsoil_case_destroy(c);
  }
  expect_string_error("bodies[1].name", "layer", "bodies[1].name", "duplicate name 'layer'");
  {
    sphsoil_case *c = base();
    ck_assert_int_eq(sphsoil_case_set_number(c, "stages[1].duration", 1), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_case_set_string(c, "stages[1].name", "stage0"), SPHSOIL_OK);
    EXPECT_INVALID(c);
    EXPECT_ERROR(c, "stages[1].name", "duplicate name 'stage0'"); /* the default of stages[0] */
    sphsoil_case_destroy(c);
  }
}
END_TEST

/* -------------------------------------------------- material rules */

START_TEST(modulus_positive)
{
  expect_number_error("materials[1].young", 0, "materials[1].young", "must be > 0, got 0");
  expect_number_error("materials[0].young", -2.385e7, "materials[0].young", "must be > 0");
  expect_number_error("materials[0].density", 0, "materials[0].density", "must be > 0, got 0");
}
END_TEST

START_TEST(poisson_open_range)
{
  expect_number_error("materials[1].poisson", 0.5, "materials[1].poisson",
                      "must be in (0, 0.5), got 0.5");
  expect_number_error("materials[1].poisson", 0, "materials[1].poisson",
                      "must be in (0, 0.5), got 0");
  expect_number_error("materials[1].poisson", -0.1, "materials[1].poisson", "(0, 0.5)");
}
END_TEST

START_TEST(friction_angle_range)
{
  expect_number_error("materials[0].friction_angle", 90, "materials[0].friction_angle",
                      "must be in [0, 90), got 90");
  expect_number_error("materials[0].friction_angle", -1, "materials[0].friction_angle",
                      "must be in [0, 90)");
  {
    /* drucker_prager too */
    sphsoil_case *c = base();
    ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].model", "drucker_prager"),
                     SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].friction_angle", 95), SPHSOIL_OK);
    EXPECT_INVALID(c);
    EXPECT_ERROR(c, "materials[0].friction_angle", "must be in [0, 90), got 95");
    sphsoil_case_destroy(c);
  }
}
END_TEST

START_TEST(dilatancy_not_above_friction)
{
  expect_number_error("materials[0].dilatancy_angle", 35.5, "materials[0].dilatancy_angle",
                      "must be <= friction_angle (psi > phi: 35.5 > 33 deg)");
  expect_number_error("materials[0].dilatancy_angle", -3, "materials[0].dilatancy_angle",
                      "must be in [0, 90)");
}
END_TEST

START_TEST(residual_not_above_cohesion)
{
  expect_number_error("materials[0].residual_cohesion", 1500.5, "materials[0].residual_cohesion",
                      "must be <= cohesion (1500 Pa), got 1500.5");
}
END_TEST

START_TEST(no_strength)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].cohesion", 0), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].friction_angle", 0), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].dilatancy_angle", 0), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "materials[0].cohesion", "no strength");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(plastic_key_on_elastic)
{
  expect_number_error("materials[1].cohesion", 1000, "materials[1].cohesion",
                      "not used by model 'elastic'");
  expect_number_error("materials[1].tensile_strength", 0, "materials[1].tensile_strength",
                      "not used by model 'elastic'");
}
END_TEST

/* Drucker-Prager has one integration: asking it for the tangent one is an
 * error, not silently ignored. */
START_TEST(integration_only_for_mohr_coulomb)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].model", "drucker_prager"), SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].integration", "tangent"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "materials[0].integration", "not used by model 'drucker_prager'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].model", "mohr_coulomb"), SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(plastic_required)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[1].model", "mohr_coulomb"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "materials[1].cohesion", "missing required key 'cohesion'");
  EXPECT_ERROR(c, "materials[1].friction_angle", "missing required key 'friction_angle'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 2);
  sphsoil_case_destroy(c);
}
END_TEST

/* ----------------------------------------------------- body rules */

START_TEST(material_reference)
{
  expect_string_error("bodies[0].material", "clay", "bodies[0].material",
                      "no material named 'clay' (materials: 'sand', 'rock')");
}
END_TEST

START_TEST(monitor_reference)
{
  expect_string_error("monitors[0].body", "lyer", "monitors[0].body",
                      "no body named 'lyer' (bodys: 'layer', 'bed')");
}
END_TEST

START_TEST(monitor_builtin_name)
{
  expect_string_error("monitors[0].name", "kinetic_energy", "monitors[0].name",
                      "'kinetic_energy' is a built-in series name");
}
END_TEST

/* The dilatancy cut-off: accepted with psi > 0, refused with psi = 0
 * and on a model without it, naming the key; 0 is out of range. */
START_TEST(dilatancy_cutoff_keys)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].critical_dilation", 0.0123),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  ck_assert_double_eq(((const mc_params *)case_config(c)->materials[0].params)->critical_dilation,
                      0.0123);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].dilatancy_angle", 0), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "materials[0].critical_dilation", "needs dilatancy_angle > 0");
  sphsoil_case_destroy(c);
  expect_number_error("materials[0].critical_dilation", 0, "materials[0].critical_dilation", "");
  expect_number_error("materials[1].critical_dilation", 0.01, "materials[1].critical_dilation", "");
}
END_TEST

START_TEST(monitor_keys)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "monitors[1].name", "p"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "monitors[1].type", "point_displacement"),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "monitors[1].width", 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "monitors[2].name", "r"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "monitors[2].type", "reaction"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "monitors[1].point", "missing required key 'point'");
  EXPECT_ERROR(c, "monitors[1].component", "missing required key");
  EXPECT_ERROR(c, "monitors[1].width", "not used by type 'point_displacement'");
  EXPECT_ERROR(c, "monitors[2].body", "missing required key 'body'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 5);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(motion_rules)
{
  sphsoil_case *c = base();
  const double v[2] = {0.0, -0.01};
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[0].motion.type", "constant"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].kind", "prescribed"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[0].motion", "not used by kind 'soil'");
  EXPECT_ERROR(c, "bodies[1].motion", "missing required key 'motion'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 2);
  sphsoil_case_destroy(c);

  c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].kind", "prescribed"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].motion.type", "sinusoid"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].motion.omega", 1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].constraint", "fix_x"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[1].motion.amplitude", "missing required key");
  EXPECT_ERROR(c, "bodies[1].motion.frequency", "missing required key");
  EXPECT_ERROR(c, "bodies[1].motion.omega", "not used by type 'sinusoid'");
  EXPECT_ERROR(c, "bodies[1].constraint", "not used by kind 'prescribed'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 4);
  sphsoil_case_destroy(c);

  c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].kind", "prescribed"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].motion.type", "sinusoid"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[1].motion.amplitude", v, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].motion.frequency", 2.5), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].motion.phase", 90), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  ck_assert_double_eq_tol(case_config(c)->bodies[1].phase, PI / 2, 1e-15); /* radians */
  ck_assert_double_eq(case_config(c)->bodies[1].amplitude[1], -0.01);
  ck_assert_double_eq(case_config(c)->bodies[1].velocity[0], 0.0); /* default */
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(rectangle_rule)
{
  const double mx[2] = {2.0, -0.5};
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[0].shape.max", mx, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[0].shape.max", "must be > min in x and y");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(empty_geometry)
{
  const double lo[2] = {0.52, 0.32}, hi[2] = {0.58, 0.38};
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].name", "sliver"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].material", "sand"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].shape.type", "rectangle"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.min", lo, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.max", hi, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[2].shape", "empty geometry: body 'sliver' holds no lattice node");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(overlap_rule)
{
  const double lo[2] = {1.5, 0.5}, hi[2] = {3.0, 2.0};
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].name", "block"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].material", "rock"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].shape.type", "rectangle"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.min", lo, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.max", hi, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[2]",
               "body 'block' overlaps body 'layer' (bodies[0]): particles at (1.5, 0.5) and "
               "(1.5, 0.5) are closer than dx / 2 = 0.05 m");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(polygon_rules)
{
  const double a[2] = {0.0, 1.0}, b[2] = {2.0, 1.0}, d[2] = {2.0, 2.0}, e[2] = {0.0, 2.0};
  sphsoil_case *c = base();
  /* too few vertices */
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].name", "roof"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].material", "sand"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].shape.type", "polygon"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[0]", a, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[1]", b, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[2].shape.vertices", "needs at least 3 points, got 2");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  /* a bow tie: (0,1) (2,1) (0,2) (2,2) */
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[2]", e, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[3]", d, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[2].shape.vertices",
               "edges vertices[1]-vertices[2] and vertices[3]-vertices[0] intersect");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  /* fixed: (0,1) (2,1) (2,2) (0,2) is valid and sits on the layer's top */
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[2]", d, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[3]", e, 2), SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  ck_assert_uint_eq(sphsoil_case_particle_count(c), 460);
  /* a vertex given twice */
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.vertices[4]", e, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[2].shape.vertices[4]", "repeats the previous vertex");
  sphsoil_case_destroy(c);
  /* a malformed vertex */
  c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[0].shape.type", "polygon"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[0].shape.min", "not used by type 'polygon'");
  EXPECT_ERROR(c, "bodies[0].shape.vertices", "missing required key 'vertices'");
  sphsoil_case_destroy(c);
  c = parse("{\"schema_version\": 1, \"lattice\": {\"dx\": 0.1},"
            " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1,"
            "   \"young\": 1, \"poisson\": 0.2}],"
            " \"bodies\": [{\"name\": \"b\", \"material\": \"m\", \"shape\": {\"type\": "
            "\"polygon\", \"vertices\": [[0, 0], [1, 0], [1, \"x\"], [0, 1]]}}],"
            " \"stages\": [{\"duration\": 1}]}");
  EXPECT_ERROR(c, "bodies[0].shape.vertices[2]", "must be a pair [x, y] of finite numbers");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(points_body)
{
  const double p0[2] = {5.0, 5.0}, p1[2] = {5.05, 5.0};
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].name", "pair"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].material", "rock"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[2].shape.type", "points"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.points[0]", p0, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[2].shape.points[1]", p1, 2), SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  ck_assert_uint_eq(sphsoil_case_particle_count(c), 262);
  ck_assert_double_eq_tol(case_config(c)->bodies[2].particle_volume, 0.01, 1e-15); /* dx^2 */
  ck_assert_uint_eq(case_config(c)->bodies[2].npoints, 2);
  sphsoil_case_destroy(c);
}
END_TEST

/* ------------------------------------------------ numerics, domain */

START_TEST(dt_stable_limit)
{
  /* rock: c = sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho)) = 1554.1 m/s,
   * h = 0.15 m: limit 0.5 h / c = 4.826e-05 s */
  const double c_rock = sqrt(5.5e9 * 0.78 / (1.22 * 0.56 * 2600.0));
  const double limit = 0.5 * 0.15 / c_rock;
  sphsoil_case *c = base();
  ck_assert_double_eq_tol(cfg_stable_dt(case_config(c)), limit, 1e-12);
  ck_assert_int_eq(sphsoil_case_set_number(c, "numerics.dt", 1.0e-4), SPHSOIL_OK);
  EXPECT_INVALID(c);
  {
    char expect[128];
    snprintf(expect, sizeof expect, "must be <= the stable limit %.6g s", limit);
    EXPECT_ERROR(c, "numerics.dt", expect);
  }
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  ck_assert_int_eq(sphsoil_case_set_number(c, "numerics.dt", 4.5e-5), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  ck_assert_double_eq(case_config(c)->dt, 4.5e-5);
  ck_assert_double_eq(sphsoil_case_estimated_steps(c), ceil(0.5 / 4.5e-5));
  ck_assert_ptr_nonnull(strstr(sphsoil_case_summary(c), "fixed"));
  sphsoil_case_destroy(c);
  expect_number_error("numerics.dt", 0, "numerics.dt", "must be > 0, got 0");
}
END_TEST

START_TEST(numerics_ranges)
{
  expect_number_error("numerics.cfl", 0.6, "numerics.cfl", "must be in (0, 0.5], got 0.6");
  expect_number_error("lattice.h_over_dx", 0.5, "lattice.h_over_dx", "must be in [1, 3], got 0.5");
  expect_number_error("lattice.dx", 0, "lattice.dx", "must be > 0, got 0");
  expect_number_error("numerics.viscosity.theta", 0, "numerics.viscosity.theta", "must be > 0");
  expect_number_error("numerics.viscosity.zeta", -1, "numerics.viscosity.zeta", "must be >= 0");
}
END_TEST

START_TEST(periodic_rules)
{
  const double short_period[2] = {0.0, 0.4}, p[2] = {0.0, 2.0}, inverted[2] = {2.0, 0.0};
  const double seam[2] = {0.0, 2.05};
  sphsoil_case *c = base();
  /* period 0.4 m < 3 x 2h = 0.9 m; the layer (x up to 1.9) sticks out */
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.periodic_x", short_period, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "domain.periodic_x",
               "the period 0.4 m must be >= 3 support radii (3 x 2h = 0.9 m)");
  EXPECT_ERROR(c, "bodies[0]",
               "body 'layer': particle at (0.4, 0) lies outside the periodic "
               "domain [0, 0.4)");
  EXPECT_ERROR(c, "bodies[1]", "outside the periodic domain");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 3);
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.periodic_x", p, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  ck_assert_int_eq(case_config(c)->periodic_x, 1);
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.periodic_x", seam, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "domain.periodic_x",
               "must be a whole number of lattice spacings (dx = 0.1 m, "
               "period / dx = 20.5)");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.periodic_x", inverted, 2), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "domain.periodic_x", "xmax > xmin");
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(bounds_rules)
{
  const double small[4] = {0.0, -1.0, 1.0, 2.0}, bad[4] = {0.0, 1.0, 1.0, -1.0};
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.bounds", small, 4), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[0]", "lies outside domain.bounds");
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.bounds", bad, 4), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "domain.bounds", "ymax > ymin");
  ck_assert_int_eq(sphsoil_case_set_array(c, "domain.bounds", small, 3), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "domain.bounds", "must be an array of 4 numbers, got 3");
  sphsoil_case_destroy(c);
}
END_TEST

/* ---------------------------------------------------- stage rules */

START_TEST(stage_rules)
{
  expect_number_error("stages[0].duration", 0, "stages[0].duration", "must be > 0, got 0");
  expect_number_error("stages[0].output.series_interval", 0.02, "stages[0].output.series_interval",
                      "must be <= frame_interval (0.01 s), got 0.02");
  expect_number_error("stages[0].until.min_duration", 0.75, "stages[0].until.min_duration",
                      "must be <= duration (0.5 s), got 0.75");
  expect_number_error("stages[0].until.kinetic_energy_ratio", 1,
                      "stages[0].until.kinetic_energy_ratio", "must be in (0, 1), got 1");
  expect_number_error("stages[0].damping.coefficient", 3, "stages[0].damping.coefficient",
                      "not used by type 'none'");
  expect_string_error("stages[0].damping.type", "viscous", "stages[0].damping.coefficient",
                      "missing required key 'coefficient'");
  {
    sphsoil_case *c = base();
    ck_assert_int_eq(sphsoil_case_set_string(c, "stages[0].acceleration.type", "sinusoid"),
                     SPHSOIL_OK);
    EXPECT_INVALID(c);
    EXPECT_ERROR(c, "stages[0].acceleration.amplitude", "missing required key 'amplitude'");
    EXPECT_ERROR(c, "stages[0].acceleration.frequency", "missing required key 'frequency'");
    ck_assert_uint_eq(sphsoil_case_error_count(c), 2);
    sphsoil_case_destroy(c);
  }
  expect_number_error("stages[0].acceleration.baseline_correction", 1,
                      "stages[0].acceleration.baseline_correction", "unknown key");
}
END_TEST

START_TEST(accel_compile)
{
  sphsoil_case *c = base();
  const cfg_accel *a;
  ck_assert_int_eq(sphsoil_case_set_string(c, "stages[0].acceleration.type", "sinusoid"),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].acceleration.amplitude", 1.5), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].acceleration.frequency", 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].acceleration.phase", 180), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].acceleration.scale", 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "stages[0].base_acceleration.type", "constant"),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].base_acceleration.value", -9.81),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_bool(c, "stages[0].base_acceleration.baseline_correction", 0),
                   SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  a = &case_config(c)->stages[0].body_accel;
  ck_assert_int_eq(a->type, ACCEL_SINUSOID);
  /* the scale is folded into constant and sinusoid histories */
  ck_assert_double_eq(a->amplitude, 3.0);
  ck_assert_double_eq(a->scale, 1.0);
  ck_assert_double_eq_tol(a->phase, PI, 1e-15);
  a = &case_config(c)->stages[0].base_accel;
  ck_assert_int_eq(a->type, ACCEL_CONSTANT);
  ck_assert_double_eq(a->value, -9.81);
  ck_assert_int_eq(a->baseline_correct, 0);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(record_rules)
{
  const double p0[2] = {0.0, 0.0}, p1[2] = {0.2, 1.0}, p2[2] = {0.1, 0.5};
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_string(c, "stages[0].base_acceleration.type", "record"),
                   SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "stages[0].base_acceleration.record", "missing required key 'record'");
  ck_assert_int_eq(sphsoil_case_set_array(c, "stages[0].base_acceleration.record.points[0]", p0, 2),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "stages[0].base_acceleration.record.points[1]", p1, 2),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "stages[0].base_acceleration.record.points[2]", p2, 2),
                   SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "stages[0].base_acceleration.record.points[2]",
               "record times must increase: 0.1 s after 0.2 s");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  /* points and file together */
  ck_assert_int_eq(sphsoil_case_set_string(c, "stages[0].base_acceleration.record.file", "x.txt"),
                   SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "stages[0].base_acceleration.record.points", "not allowed together with 'file'");
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(record_file_unreadable)
{
  sphsoil_case *c = NULL;
  const char *json =
      "{\"schema_version\": 1, \"lattice\": {\"dx\": 0.1},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
      "   \"young\": 1e7, \"poisson\": 0.3}],"
      " \"bodies\": [{\"name\": \"b\", \"material\": \"m\", \"shape\": {\"type\": \"rectangle\","
      "   \"min\": [0, 0], \"max\": [1, 1]}}],"
      " \"stages\": [{\"duration\": 1, \"base_acceleration\": {\"type\": \"record\","
      "   \"record\": {\"file\": \"missing.at2\", \"format\": \"at2\"}}}]}";
  ck_assert_int_eq(sphsoil_case_from_json(json, strlen(json), "tests/data", &c), SPHSOIL_ERR_CASE);
  EXPECT_ERROR(c, "stages[0].base_acceleration.record.file",
               "cannot read 'tests/data/missing.at2'");
  ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
  sphsoil_case_destroy(c);
  /* a readable file in the wrong format: the reader's line message */
  c = NULL;
  {
    char buf[2048];
    const char *at = strstr(json, "missing.at2");
    snprintf(buf, sizeof buf, "%.*srecord.txt%s", (int)(at - json), json,
             at + strlen("missing.at2"));
    ck_assert_int_eq(sphsoil_case_from_json(buf, strlen(buf), "tests/data", &c), SPHSOIL_ERR_CASE);
    EXPECT_ERROR(c, "stages[0].base_acceleration.record.file", "'tests/data/record.txt' line 4");
    sphsoil_case_destroy(c);
  }
}
END_TEST

/* --------------------------------------------- all errors at once */

START_TEST(five_errors)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].poisson", 0.5), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[1].young", -1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[0].material", "clay"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].duration", 0), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "monitors[0].component", "z"), SPHSOIL_OK);
  EXPECT_INVALID(c);
  ck_assert_msg(sphsoil_case_error_count(c) == 5, "expected 5 errors:\n%s", sphsoil_case_errmsg(c));
  EXPECT_ERROR(c, "materials[0].poisson", "must be in (0, 0.5), got 0.5");
  EXPECT_ERROR(c, "materials[1].young", "must be > 0, got -1");
  EXPECT_ERROR(c, "bodies[0].material", "no material named 'clay'");
  EXPECT_ERROR(c, "stages[0].duration", "must be > 0, got 0");
  EXPECT_ERROR(c, "monitors[0].component", "must be one of 'x', 'y', got 'z'");
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(c), "materials[0].poisson: must be in"));
  ck_assert_str_eq(sphsoil_case_effective_json(c), "");
  sphsoil_case_destroy(c);
}
END_TEST

/* ------------------------------------------------------- defaults */

START_TEST(defaults_filled)
{
  sphsoil_case *c = base();
  const char *eff = sphsoil_case_effective_json(c);
  const cfg_case *cfg = case_config(c);
  sphsoil_case *again = NULL;
  ck_assert_ptr_nonnull(strstr(eff, "\"h_over_dx\":\t1.5"));
  ck_assert_ptr_nonnull(strstr(eff, "\"kernel\":\t\"cubic_spline\""));
  ck_assert_ptr_nonnull(strstr(eff, "\"offset\":\t[0, 0]"));
  ck_assert_ptr_nonnull(strstr(eff, "\"cfl\":\t0.2"));
  ck_assert_ptr_nonnull(strstr(eff, "\"residual_cohesion\":\t1500"));
  ck_assert_ptr_nonnull(strstr(eff, "\"integration\":\t\"return_mapping\""));
  ck_assert_ptr_nonnull(strstr(eff, "\"name\":\t\"stage0\""));
  ck_assert_ptr_nonnull(strstr(eff, "\"frame_interval\":\t0.01"));    /* duration / 50 */
  ck_assert_ptr_nonnull(strstr(eff, "\"series_interval\":\t0.0005")); /* frame / 20 */
  ck_assert_ptr_nonnull(strstr(eff, "\"kind\":\t\"soil\""));
  ck_assert_ptr_nonnull(strstr(eff, "\"float32\":\tfalse"));
  ck_assert_ptr_nonnull(strstr(eff, "\"monitors\":"));
  /* optional keys without a default stay out */
  ck_assert_ptr_null(strstr(eff, "\"dt\":"));
  ck_assert_ptr_null(strstr(eff, "\"periodic_x\""));
  ck_assert_ptr_null(strstr(eff, "\"tensile_strength\""));
  ck_assert_ptr_null(strstr(eff, "\"kinetic_energy_ratio\""));
  /* keys of other alternatives stay out: an elastic material has no cohesion,
   * a fixed body no constraint */
  ck_assert_ptr_null(strstr(strstr(eff, "\"rock\""), "cohesion"));
  ck_assert_str_eq(cfg->effective_json, eff);
  /* cfg values */
  ck_assert_double_eq(cfg->dt, 0.0);
  ck_assert_double_eq(cfg->h_over_dx, 1.5);
  ck_assert_double_eq(cfg->visc_theta, 10.0);
  ck_assert_double_eq(cfg->materials[0].k0, -1.0);
  {
    /* the models' absent optional keys: no cut-off; c_r from c */
    const mc_params *q = cfg->materials[0].params;
    ck_assert_ptr_eq(cfg->materials[0].model, &mc_model);
    ck_assert_double_eq(q->st.tensile_strength, -1.0);
    ck_assert_double_eq(q->st.c_res, 1500.0);
    ck_assert_str_eq(cfg->materials[1].model->name, "elastic");
    ck_assert_ptr_null(cfg->materials[1].params);
  }
  ck_assert_double_eq(cfg->stages[0].output_interval, 0.01);
  ck_assert_double_eq_tol(cfg->stages[0].series_interval, 0.0005, 1e-18);
  ck_assert_double_eq(cfg->stages[0].ke_tolerance, 0.0);
  ck_assert_int_eq(cfg->stages[0].base_accel.type, ACCEL_NONE);
  ck_assert_str_eq(cfg->stages[0].name, "stage0");
  ck_assert_str_eq(cfg->description, "");
  /* the effective JSON is itself a valid case with the same effective JSON */
  ck_assert_int_eq(sphsoil_case_from_json(eff, strlen(eff), NULL, &again), SPHSOIL_OK);
  ck_assert_str_eq(sphsoil_case_effective_json(again), eff);
  sphsoil_case_destroy(again);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(computed_defaults)
{
  sphsoil_case *c = base();
  ck_assert_int_eq(
      sphsoil_case_set_string(c, "bodies[0].initial_velocity_profile.type", "plate_mode"),
      SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[0].initial_velocity_profile.length", 2.0),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].output.frame_interval", 0.1), SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  ck_assert_int_eq(case_config(c)->bodies[0].profile, 1);
  ck_assert_double_eq(case_config(c)->bodies[0].profile_k, 1.875 / 2.0);
  ck_assert_double_eq(case_config(c)->bodies[0].profile_amplitude, 0.01);
  ck_assert_double_eq(case_config(c)->bodies[0].profile_x0, 0.0);
  ck_assert_double_eq_tol(case_config(c)->stages[0].series_interval, 0.1 / 20, 1e-15);
  sphsoil_case_destroy(c);
}
END_TEST

/* -------------------------------------------------------- setters */

START_TEST(build_with_setters)
{
  sphsoil_case *c = NULL;
  const double lo[2] = {0.0, 0.0}, hi[2] = {1.0, 0.5}, g[2] = {0.0, -9.81};
  ck_assert_int_eq(sphsoil_case_new(&c), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_is_valid(c), 0);
  EXPECT_ERROR(c, "schema_version", "missing required key");
  EXPECT_ERROR(c, "lattice", "missing required key");
  ck_assert_int_eq(sphsoil_case_set_number(c, "schema_version", SPHSOIL_SCHEMA_VERSION),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "name", "built"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "lattice.dx", 0.05), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].name", "clay"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "materials[0].model", "elastic"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].density", 1900), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].young", 1e6), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].young", 3.3e7), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[0].poisson", 0.35), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[0].name", "block"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[0].material", "clay"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[0].shape.type", "rectangle"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[0].shape.min", lo, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[0].shape.max", hi, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].duration", 0.25), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "stages[0].gravity", g, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_bool(c, "stages[0].reset_displacement", 1), SPHSOIL_OK);
  /* a setter invalidates until the next validation */
  ck_assert_int_eq(sphsoil_case_is_valid(c), 0);
  EXPECT_ERROR(c, "", "call sphsoil_case_validate");
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  ck_assert_uint_eq(sphsoil_case_particle_count(c), 20 * 10);
  ck_assert_str_eq(sphsoil_case_name(c), "built");
  ck_assert_double_eq(case_config(c)->materials[0].young, 3.3e7);
  ck_assert_int_eq(case_config(c)->stages[0].reset_displacement, 1);
  /* a second validation gives the same result */
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(setter_paths)
{
  sphsoil_case *c = base();
  const double v[2] = {1.0, 2.0};
  ck_assert_int_eq(sphsoil_case_set_number(c, "", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "[0]", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a..b", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a.", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a[", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a[x]", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a[-1]", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a]", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "a[0]b", 1), SPHSOIL_ERR_ARG);
  /* an index past the end (the array has 2 entries; 2 appends, 3 does not) */
  ck_assert_int_eq(sphsoil_case_set_number(c, "materials[3].young", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "newlist[1]", 1), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_case_set_number(c, "x.y[0][1]", 1), SPHSOIL_ERR_ARG);
  /* a failed setter changes nothing */
  ck_assert_int_eq(sphsoil_case_is_valid(c), 1);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[0].shape.vertices[0]", v, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "grid[0][0]", 1), SPHSOIL_OK);
  EXPECT_INVALID(c);
  EXPECT_ERROR(c, "bodies[0].shape.vertices", "not used by type 'rectangle'");
  EXPECT_ERROR(c, "grid", "unknown key 'grid'");
  sphsoil_case_destroy(c);
}
END_TEST

/* Nothing crashes: corrupted variants of a case (bytes replaced, deleted
 * or duplicated, by a fixed pseudo-random sequence) parse to a handle that
 * is either valid or says why not.  Run under the sanitizer build too. */
START_TEST(mutations)
{
  static const char alphabet[] = "{}[],:\"0123456789.-eE tfnaxyz_";
  const size_t n = strlen(BASE);
  char *buf = malloc(n + 64);
  unsigned long long state = 2385;
  int iter, valid = 0;
  ck_assert_ptr_nonnull(buf);
  for (iter = 0; iter < 3000; iter++) {
    size_t len = n, k, edits;
    sphsoil_case *c = NULL;
    sphsoil_status st;
    memcpy(buf, BASE, n);
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    edits = 1 + (size_t)(state >> 62);
    for (k = 0; k < edits; k++) {
      size_t at, op;
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      at = (size_t)((state >> 20) % len);
      op = (size_t)((state >> 10) % 3);
      if (op == 0)
        buf[at] = alphabet[(state >> 40) % (sizeof alphabet - 1)];
      else if (op == 1 && len > 1) {
        memmove(buf + at, buf + at + 1, len - at - 1);
        len--;
      } else if (len < n + 60) {
        memmove(buf + at + 1, buf + at, len - at);
        len++;
      }
    }
    st = sphsoil_case_from_json(buf, len, NULL, &c);
    ck_assert_ptr_nonnull(c);
    if (st == SPHSOIL_OK) {
      valid++;
      ck_assert_uint_eq(sphsoil_case_error_count(c), 0);
      ck_assert_ptr_nonnull(case_config(c));
    } else {
      ck_assert_int_eq(st, SPHSOIL_ERR_CASE);
      ck_assert_uint_gt(sphsoil_case_error_count(c), 0);
      ck_assert_uint_gt(strlen(sphsoil_case_errmsg(c)), 0);
    }
    sphsoil_case_destroy(c);
  }
  ck_assert_int_gt(valid, 0); /* some edits land in strings or numbers */
  free(buf);
}
END_TEST

/* ------------------------------------------------ shipped cases */

static size_t count_of(const char *file)
{
  sphsoil_case *c = NULL;
  size_t n;
  sphsoil_status st = sphsoil_case_from_file(file, &c);
  ck_assert_ptr_nonnull(c);
  ck_assert_msg(st == SPHSOIL_OK, "%s: %s", file, sphsoil_case_errmsg(c));
  n = sphsoil_case_particle_count(c);
  sphsoil_case_destroy(c);
  return n;
}

START_TEST(canonical_counts)
{
  /* docs/design.md section 4: 11 x 27 and 21 x 53 particles */
  ck_assert_uint_eq(count_of("cases/compression_case1.json"), 297);
  ck_assert_uint_eq(count_of("cases/compression_case2.json"), 1113);
  /* base 300 x 3, foundation 300 x 17, embankment 62.5 m^2 / 0.01 m^2 */
  ck_assert_uint_eq(count_of("cases/embankment.json"), 900 + 5100 + 6250);
  ck_assert_uint_eq(count_of("cases/gravity_column.json"), 10 * 40 + 10 * 3);
  ck_assert_uint_eq(count_of("cases/oscillating_plate.json"), 100 * 10 + 6 * 10);
}
END_TEST

START_TEST(compression_case1_config)
{
  sphsoil_case *c = NULL;
  const cfg_case *cfg;
  size_t i;
  ck_assert_int_eq(sphsoil_case_from_file("cases/compression_case1.json", &c), SPHSOIL_OK);
  cfg = case_config(c);
  for (i = 0; i < cfg->nbodies; i++)
    ck_assert_uint_eq(geom_count_body(cfg, i), i == 0 ? 231 : 33);
  ck_assert_int_eq(cfg->bodies[2].kind, KIND_PRESCRIBED);
  ck_assert_double_eq(cfg->bodies[2].velocity[1], -0.01);
  ck_assert_str_eq(cfg->materials[0].model->name, "mohr_coulomb");
  ck_assert_double_eq(((const mc_params *)cfg->materials[0].params)->st.dilatancy_angle,
                      15.0); /* degrees */
  ck_assert_double_eq(cfg->monitors[2].width, 0.55);
  ck_assert_int_eq(cfg->monitors[2].type, MONITOR_REACTION);
  ck_assert_double_eq(cfg_end_time(cfg), 5.0);
  ck_assert_ptr_nonnull(strstr(cfg->description, "0.55 m"));
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(plate_config)
{
  sphsoil_case *c = NULL;
  const cfg_case *cfg;
  ck_assert_int_eq(sphsoil_case_from_file("cases/oscillating_plate.json", &c), SPHSOIL_OK);
  cfg = case_config(c);
  ck_assert_int_eq(cfg->bodies[0].profile, 1);
  ck_assert_double_eq(cfg->bodies[0].profile_length, 0.2);
  ck_assert_double_eq_tol(cfg->bodies[0].profile_k * 0.2, 1.875, 1e-12);
  ck_assert_double_eq(cfg->bodies[0].profile_x0, 0.0);
  ck_assert_double_eq(cfg->stages[0].series_interval, 0.0005);
  ck_assert_int_eq(cfg->bodies[1].kind, KIND_FIXED);
  sphsoil_case_destroy(c);
  ck_assert_int_eq(sphsoil_case_from_file("cases/gravity_column.json", &c), SPHSOIL_OK);
  cfg = case_config(c);
  ck_assert_int_eq(cfg->periodic_x, 1);
  ck_assert_int_eq(cfg->stages[0].damping, DAMPING_VISCOUS);
  /* omega1 = pi c / (2 H) with c the P-wave speed, H = 2 m */
  ck_assert_double_eq_tol(cfg->stages[0].damping_coefficient,
                          PI * cfg_wave_speed(&cfg->materials[0]) / 4.0, 0.01);
  ck_assert_double_eq(cfg->stages[0].ke_tolerance, 1e-6);
  ck_assert_double_eq(cfg->stages[0].min_duration, 0.5);
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(shipped_cases_validate)
{
  DIR *d = opendir("cases");
  struct dirent *e;
  int n = 0, have1 = 0, have2 = 0, have_emb = 0;
  ck_assert_ptr_nonnull(d);
  while ((e = readdir(d)) != NULL) {
    char path[512];
    size_t l = strlen(e->d_name);
    sphsoil_case *c = NULL;
    sphsoil_status st;
    if (l < 6 || strcmp(e->d_name + l - 5, ".json") != 0)
      continue;
    snprintf(path, sizeof path, "cases/%s", e->d_name);
    st = sphsoil_case_from_file(path, &c);
    ck_assert_msg(st == SPHSOIL_OK, "%s: %s", path, sphsoil_case_errmsg(c));
    /* each states what it is and its reference */
    ck_assert_msg(strlen(case_config(c)->description) > 80, "%s: no description", path);
    ck_assert_msg(strstr(case_config(c)->description, "eference") != NULL,
                  "%s: the description names no reference", path);
    ck_assert_msg(sphsoil_case_estimated_steps(c) > 0, "%s", path);
    have1 |= strcmp(e->d_name, "compression_case1.json") == 0;
    have2 |= strcmp(e->d_name, "compression_case2.json") == 0;
    have_emb |= strcmp(e->d_name, "embankment.json") == 0;
    sphsoil_case_destroy(c);
    n++;
  }
  closedir(d);
  ck_assert_int_ge(n, 5);
  ck_assert(have1 && have2 && have_emb);
}
END_TEST

START_TEST(file_unreadable)
{
  sphsoil_case *c = NULL;
  ck_assert_int_eq(sphsoil_case_from_file("cases/no_such_case.json", &c), SPHSOIL_ERR_IO);
  ck_assert_ptr_nonnull(c);
  EXPECT_ERROR(c, "", "cannot read 'cases/no_such_case.json'");
  ck_assert_int_eq(sphsoil_case_is_valid(c), 0);
  sphsoil_case_destroy(c);
}
END_TEST

/* ---------------------------------------------------- cfg and docs */

START_TEST(cfg_copy_deep)
{
  sphsoil_case *c = NULL;
  cfg_case *copy;
  const cfg_case *cfg;
  ck_assert_int_eq(sphsoil_case_from_file("tests/data/record_case.json", &c), SPHSOIL_OK);
  cfg = case_config(c);
  copy = cfg_copy(cfg);
  ck_assert_ptr_nonnull(copy);
  ck_assert_ptr_ne(copy->stages, cfg->stages);
  ck_assert_ptr_ne(copy->stages[0].base_accel.record.v, cfg->stages[0].base_accel.record.v);
  ck_assert_double_eq(copy->stages[0].base_accel.record.v[5],
                      cfg->stages[0].base_accel.record.v[5]);
  ck_assert_str_eq(copy->effective_json, cfg->effective_json);
  ck_assert_str_eq(copy->bodies[1].name, "base");
  sphsoil_case_destroy(c); /* the copy outlives the case */
  ck_assert_double_eq(cfg_end_time(copy), 0.12);
  cfg_free(copy);
  cfg_free(NULL);
  ck_assert_ptr_null(cfg_copy(NULL));
}
END_TEST

START_TEST(wave_speed)
{
  cfg_material m;
  memset(&m, 0, sizeof m);
  m.young = 1.0e7;
  m.poisson = 0.3;
  m.density = 1800;
  ck_assert_double_eq_tol(cfg_wave_speed(&m), 86.479087, 1e-6);
}
END_TEST

START_TEST(reference_markdown)
{
  const char *md = sphsoil_case_reference_markdown();
  ck_assert_ptr_eq(md, sphsoil_case_reference_markdown());
  ck_assert_ptr_nonnull(strstr(md, "# Case reference (schema_version 1)"));
  ck_assert_ptr_nonnull(strstr(md, "| `materials[].poisson` | number | required | (0, 0.5) |"));
  ck_assert_ptr_nonnull(strstr(md, "`materials[].cohesion`"));
  ck_assert_ptr_nonnull(strstr(md, "Only when `model` is `mohr_coulomb` or `drucker_prager`."));
  ck_assert_ptr_nonnull(strstr(md, "`stages[].base_acceleration.baseline_correction`"));
  ck_assert_ptr_nonnull(strstr(md, "default: 0.02 x `../duration`"));
  /* not truncated */
  ck_assert_ptr_nonnull(strstr(md, "`output.float32`"));
  ck_assert_ptr_nonnull(strstr(md, "<!-- end of case reference -->\n"));
}
END_TEST

START_TEST(material_from_json)
{
  cfg_material m;
  char err[1024];
  ck_assert_int_eq(case_material_from_json("{\"model\": \"mohr_coulomb\", \"young\": 1e7, "
                                           "\"poisson\": 0.3, \"density\": 1800, \"cohesion\": "
                                           "1e4, \"friction_angle\": 30, \"dilatancy_angle\": 15}",
                                           &m, err, sizeof err),
                   0);
  ck_assert_ptr_eq(m.model, &mc_model);
  ck_assert_uint_eq(m.params_size, 2 * sizeof(mc_params)); /* the material and its twin */
  ck_assert_double_eq(((const mc_params *)m.params)->st.c_res, 1e4);
  ck_assert_double_eq(((const mc_params *)m.params)->st.dilatancy_angle, 15.0);
  ck_assert_double_eq(((const mc_params *)m.params)->st.tensile_strength, -1.0);
  ck_assert_int_eq(((const mc_params *)m.params)->integration, MC_RETURN_MAPPING);
  cfg_material_clear(&m);
  ck_assert_int_eq(case_material_from_json("{\"model\": \"elastic\", \"young\": -1, \"poisson\": "
                                           "0.5, \"density\": 1800, \"cohesion\": 3}",
                                           &m, err, sizeof err),
                   -1);
  ck_assert_msg(strstr(err, "young: must be > 0, got -1") != NULL, "%s", err);
  ck_assert_ptr_nonnull(strstr(err, "poisson: must be in (0, 0.5), got 0.5"));
  ck_assert_ptr_nonnull(strstr(err, "cohesion: not used by model 'elastic'"));
  ck_assert_int_eq(case_material_from_json("{\"model\": ", &m, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "malformed JSON"));
}
END_TEST

/* The case reference in docs/cases.md is the generated one (make case-reference). */
START_TEST(case_reference_is_current)
{
  FILE *f = fopen("docs/cases.md", "rb");
  ck_assert_ptr_nonnull(f);
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *text = malloc((size_t)len + 1);
  ck_assert_uint_eq(fread(text, 1, (size_t)len, f), (size_t)len);
  text[len] = '\0';
  fclose(f);
  char *b = strstr(text, "<!-- reference:begin");
  ck_assert_ptr_nonnull(b);
  b = strchr(b, '\n') + 1;
  char *e = strstr(b, "<!-- reference:end -->");
  ck_assert_ptr_nonnull(e);
  const char *ref = sphsoil_case_reference_markdown();
  ck_assert_msg((size_t)(e - b) == strlen(ref) && memcmp(b, ref, strlen(ref)) == 0,
                "docs/cases.md's case reference is stale: run make case-reference");
  free(text);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("case");
  TCase *basics = tcase_create("basics"), *rules = tcase_create("rules");
  TCase *defaults = tcase_create("defaults"), *cases = tcase_create("shipped");

  tcase_add_test(basics, base_is_valid);
  tcase_add_test(basics, correction_order);
  tcase_add_test(basics, null_arguments);
  tcase_add_test(basics, malformed_json);
  tcase_add_test(basics, malformed_json_end);
  tcase_add_test(basics, json_length);
  tcase_add_test(basics, duplicate_key);
  tcase_add_test(basics, file_unreadable);
  tcase_add_test(basics, build_with_setters);
  tcase_add_test(basics, setter_paths);
  tcase_add_test(basics, mutations);

  tcase_add_test(rules, unknown_key);
  tcase_add_test(rules, wrong_type);
  tcase_add_test(rules, not_finite);
  tcase_add_test(rules, missing_required);
  tcase_add_test(rules, schema_version_rule);
  tcase_add_test(rules, enum_value);
  tcase_add_test(rules, name_rules);
  tcase_add_test(rules, modulus_positive);
  tcase_add_test(rules, poisson_open_range);
  tcase_add_test(rules, friction_angle_range);
  tcase_add_test(rules, dilatancy_not_above_friction);
  tcase_add_test(rules, residual_not_above_cohesion);
  tcase_add_test(rules, no_strength);
  tcase_add_test(rules, plastic_key_on_elastic);
  tcase_add_test(rules, integration_only_for_mohr_coulomb);
  tcase_add_test(rules, plastic_required);
  tcase_add_test(rules, material_reference);
  tcase_add_test(rules, monitor_reference);
  tcase_add_test(rules, monitor_builtin_name);
  tcase_add_test(rules, monitor_keys);
  tcase_add_test(rules, dilatancy_cutoff_keys);
  tcase_add_test(rules, motion_rules);
  tcase_add_test(rules, rectangle_rule);
  tcase_add_test(rules, empty_geometry);
  tcase_add_test(rules, overlap_rule);
  tcase_add_test(rules, polygon_rules);
  tcase_add_test(rules, points_body);
  tcase_add_test(rules, dt_stable_limit);
  tcase_add_test(rules, numerics_ranges);
  tcase_add_test(rules, periodic_rules);
  tcase_add_test(rules, bounds_rules);
  tcase_add_test(rules, stage_rules);
  tcase_add_test(rules, accel_compile);
  tcase_add_test(rules, record_rules);
  tcase_add_test(rules, record_file_unreadable);
  tcase_add_test(rules, five_errors);

  tcase_add_test(defaults, defaults_filled);
  tcase_add_test(defaults, computed_defaults);
  tcase_add_test(defaults, cfg_copy_deep);
  tcase_add_test(defaults, wave_speed);
  tcase_add_test(defaults, reference_markdown);
  tcase_add_test(defaults, material_from_json);

  tcase_add_test(cases, canonical_counts);
  tcase_add_test(cases, compression_case1_config);
  tcase_add_test(cases, plate_config);
  tcase_add_test(cases, shipped_cases_validate);
  tcase_add_test(cases, case_reference_is_current);

  /* Check's default of 4 s is too short for the mutation sweep under the
   * sanitizers on a loaded machine; a timeout is not a speed assertion. */
  tcase_set_timeout(basics, 120);
  tcase_set_timeout(rules, 120);
  tcase_set_timeout(defaults, 120);
  tcase_set_timeout(cases, 120);
  suite_add_tcase(s, basics);
  suite_add_tcase(s, rules);
  suite_add_tcase(s, defaults);
  suite_add_tcase(s, cases);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
