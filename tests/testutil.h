/*
 * testutil.h -- helpers shared by the test suites (public API only).
 */
#ifndef SPHSOIL_TESTUTIL_H
#define SPHSOIL_TESTUTIL_H

#include <check.h>
#include <stddef.h>

#include "sphsoil.h"

/* Parse a case from JSON text; fails the current test with every error. */
sphsoil_case *tu_case_json(const char *json);
/* Load a case file; fails the current test with every error. */
sphsoil_case *tu_case_file(const char *path);
/* Create a simulation; fails the current test on error. */
sphsoil_sim *tu_sim(const sphsoil_case *c);
/* A whole series (caller frees); *n gets the length. */
double *tu_series(const sphsoil_sim *s, const char *name, size_t *n);
/* A whole field (caller frees). */
double *tu_field(const sphsoil_sim *s, const char *name);
/* Whether c has an error at exactly this JSON path whose message contains
 * sub. */
int tu_has_error(const sphsoil_case *c, const char *path, const char *sub);
/* Uniform random in [0, 1) from a 64-bit LCG state. */
double tu_rand(unsigned long long *state);
/* A temporary path (caller frees); suffix like ".h5". */
char *tu_tmpname(const char *suffix);
/* Run suite s (and free it): the number of tests that failed. */
int tu_run_suite(Suite *s);

#endif
